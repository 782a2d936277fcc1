-- A job may carry a name (from its document's `name`), listed with it and searched by
-- `GET /v1/jobs?q=`. Jobs stored before have none.
ALTER TABLE jobs ADD COLUMN IF NOT EXISTS name TEXT;
