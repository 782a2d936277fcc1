-- The job queue shared by every node on this database. Timestamps are Unix milliseconds,
-- as in the SQLite store, so both backends map rows the same way.
CREATE TABLE IF NOT EXISTS jobs (
    id               TEXT PRIMARY KEY,
    tenant           TEXT NOT NULL,
    kind             TEXT NOT NULL,
    status           TEXT NOT NULL CHECK (status IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
    document         TEXT NOT NULL,
    attempt          BIGINT NOT NULL DEFAULT 0,
    lease_owner      TEXT,
    lease_expires_at BIGINT,
    cancel_requested BOOLEAN NOT NULL DEFAULT FALSE,
    progress         TEXT,
    error            TEXT,
    idempotency_key  TEXT,
    request_hash     TEXT NOT NULL,
    created_at       BIGINT NOT NULL,
    started_at       BIGINT,
    finished_at      BIGINT,
    updated_at       BIGINT NOT NULL
);
CREATE UNIQUE INDEX IF NOT EXISTS jobs_idempotency ON jobs (tenant, idempotency_key) WHERE idempotency_key IS NOT NULL;
-- Claims scan only the queued jobs, oldest first.
CREATE INDEX IF NOT EXISTS jobs_queued ON jobs (created_at, id) WHERE status = 'queued';
-- The lease sweep scans only the running jobs.
CREATE INDEX IF NOT EXISTS jobs_running ON jobs (lease_expires_at) WHERE status = 'running';
CREATE INDEX IF NOT EXISTS jobs_tenant_created ON jobs (tenant, created_at DESC, id DESC);
CREATE INDEX IF NOT EXISTS jobs_finished ON jobs (finished_at) WHERE finished_at IS NOT NULL;
-- Results live apart so a job row stays small; they go with their job.
CREATE TABLE IF NOT EXISTS job_results (
    id     TEXT PRIMARY KEY REFERENCES jobs (id) ON DELETE CASCADE,
    result TEXT NOT NULL
);
-- lz4 compresses a result of a few hundred kilobytes several times faster than the
-- default pglz; a server built without lz4 keeps the default.
DO $$
BEGIN
    ALTER TABLE job_results ALTER COLUMN result SET COMPRESSION lz4;
EXCEPTION WHEN OTHERS THEN
    RAISE NOTICE 'lz4 unavailable, results use the default compression';
END
$$;
