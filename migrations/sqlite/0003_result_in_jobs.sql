-- The result moves into its job's row, so that recording success is one statement (one
-- round trip to SQLite instead of a transaction of four). It is the last column, so a
-- record read stops before its overflow pages; a finished row is never updated again.
-- New results are stored zstd-compressed (a BLOB); moved ones stay plain TEXT, and the
-- reader tells them apart by the zstd magic number.
ALTER TABLE jobs ADD COLUMN result TEXT;
UPDATE jobs SET result = (SELECT r.result FROM job_results r WHERE r.id = jobs.id)
 WHERE id IN (SELECT id FROM job_results);
DROP TABLE job_results;
