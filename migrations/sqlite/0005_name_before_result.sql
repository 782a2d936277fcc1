-- 0004 added `name` after `result`, so reading the record of a named finished job walked
-- its result's overflow pages (a chain of a hundred KB) to reach the name: 47 µs a row
-- instead of 4, and a search by name read every result of the tenant. The table is
-- rebuilt with `result` the last column again. This copies every row once, when a store
-- created before it is first opened.
CREATE TABLE jobs_rebuilt (
    id               TEXT PRIMARY KEY,
    tenant           TEXT NOT NULL,
    kind             TEXT NOT NULL,
    status           TEXT NOT NULL,
    document         TEXT NOT NULL,
    attempt          INTEGER NOT NULL DEFAULT 0,
    lease_owner      TEXT,
    lease_expires_at INTEGER,
    cancel_requested INTEGER NOT NULL DEFAULT 0,
    progress         TEXT,
    error            TEXT,
    idempotency_key  TEXT,
    request_hash     TEXT NOT NULL,
    created_at       INTEGER NOT NULL,
    started_at       INTEGER,
    finished_at      INTEGER,
    updated_at       INTEGER NOT NULL,
    name             TEXT,
    -- Last: a record read stops before its overflow pages. Add new columns before it
    -- (by rebuilding the table), never after.
    result           TEXT
);
INSERT INTO jobs_rebuilt (id, tenant, kind, status, document, attempt, lease_owner,
                          lease_expires_at, cancel_requested, progress, error,
                          idempotency_key, request_hash, created_at, started_at,
                          finished_at, updated_at, name, result)
SELECT id, tenant, kind, status, document, attempt, lease_owner, lease_expires_at,
       cancel_requested, progress, error, idempotency_key, request_hash, created_at,
       started_at, finished_at, updated_at, name, result
  FROM jobs;
DROP TABLE jobs;
ALTER TABLE jobs_rebuilt RENAME TO jobs;
CREATE UNIQUE INDEX jobs_idempotency ON jobs (tenant, idempotency_key) WHERE idempotency_key IS NOT NULL;
CREATE INDEX jobs_queue ON jobs (status, created_at);
CREATE INDEX jobs_tenant_created ON jobs (tenant, created_at DESC, id DESC);
CREATE INDEX jobs_finished ON jobs (finished_at) WHERE finished_at IS NOT NULL;
