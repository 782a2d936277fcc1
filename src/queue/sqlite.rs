//! The embedded SQLite job store: WAL, a busy timeout, and single-statement state changes
//! so each is atomic under SQLite's one-writer lock.
//!
//! Two pools on one database, differing in when a commit waits for the disk:
//! - what a client is told has happened (a submission's 202, a cancel's reply) commits with
//!   `synchronous=FULL`: the WAL is fsynced before the answer, so it survives a power loss;
//! - what a worker records on its own (claim, heartbeat, progress, result, failure,
//!   release, rescue, prune) commits with `synchronous=NORMAL`: written to the WAL (it
//!   survives the process being killed) but not fsynced. A power loss can undo the last of
//!   these; the job is then `queued` or `running` on an expired lease again and runs again.
//!   Every FULL commit fsyncs the WAL up to itself, the NORMAL frames before it included.
//!
//! An fsync costs about 0.3 ms of this machine's disk and a job made three of them; it
//! now makes at most one: submissions that arrive while one commits share the next
//! transaction and its fsync (a group commit, [`super::group`]).
//!
//! Every writing statement first takes its turn at an in-process lock, so statements
//! queue in order instead of colliding on SQLite's write lock and retrying from its busy
//! handler.

use super::group::{Batch, GroupCommit, Pending};
use super::model::*;
use super::row::{
    ClaimRow, JobRow, KeyedRow, insert_submission, lease_expired_error, like_pattern, now_ms, page,
    record_columns, to_json,
};
use super::store::{Counts, JobStore, Page, Release, StoreError, StoreResult, StoredResult};
use async_trait::async_trait;
use sqlx::Row;
use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};
use std::str::FromStr;
use std::sync::Arc;
use std::time::Duration;

/// zstd level of stored results: a 300 KB result document shrinks about 3×, which cuts
/// the bytes written under SQLite's write lock (WAL, then checkpoint) by as much.
const RESULT_ZSTD_LEVEL: i32 = 1;
const ZSTD_MAGIC: [u8; 4] = [0x28, 0xB5, 0x2F, 0xFD];

/// The stored form of a result: zstd-compressed JSON.
fn pack_result(json: &str) -> StoreResult<Vec<u8>> {
    zstd::bulk::compress(json.as_bytes(), RESULT_ZSTD_LEVEL)
        .map_err(|e| StoreError::Corrupt(format!("compressing the result: {e}")))
}

/// A stored result as it is: zstd frames, or plain text written before results were
/// compressed.
fn stored(bytes: Vec<u8>) -> StoreResult<StoredResult> {
    if bytes.starts_with(&ZSTD_MAGIC) {
        Ok(StoredResult::Zstd(bytes))
    } else {
        String::from_utf8(bytes)
            .map(StoredResult::Text)
            .map_err(|e| StoreError::Corrupt(format!("stored result: {e}")))
    }
}

/// A stored result back to JSON text (for tests; the service decompresses on the
/// blocking pool).
#[cfg(test)]
fn unpack_result(bytes: Vec<u8>) -> StoreResult<String> {
    stored(bytes)?.into_text()
}

pub struct SqliteStore {
    /// `synchronous=FULL`: submissions, cancels, and every read.
    pool: SqlitePool,
    /// `synchronous=NORMAL`: the workers' own state changes (see the module's notes).
    worker: SqlitePool,
    /// Held by every statement that writes, for its turn at SQLite's one write lock: the
    /// statements queue here, in order, instead of colliding on the lock and retrying
    /// from SQLite's busy handler, which sleeps 1, 2, 5, 10 … ms between tries whether or
    /// not the lock was freed meanwhile.
    writes: Arc<tokio::sync::Mutex<()>>,
    /// Submissions, stored in group commits that take their turn at `writes`.
    submissions: GroupCommit<Submissions>,
}

/// SQLite's part of a group commit (see [`super::group`]): one transaction, one
/// statement per submission, so each queue-depth check and its insert are atomic under
/// SQLite's write lock and see the submissions before it.
struct Submissions {
    pool: SqlitePool,
}

#[async_trait]
impl Batch for Submissions {
    async fn store(&self, batch: &[Pending]) -> StoreResult<Vec<Option<JobRow>>> {
        let mut tx = self.pool.begin().await?;
        let mut rows = Vec::with_capacity(batch.len());
        for p in batch {
            rows.push(insert_submission!(p).fetch_optional(&mut *tx).await?);
        }
        tx.commit().await?;
        Ok(rows)
    }
}

impl SqliteStore {
    /// Opens (creating if needed) the database at `url` (`sqlite://path` or
    /// `sqlite::memory:`) and runs the migrations.
    pub async fn connect(url: &str) -> StoreResult<SqliteStore> {
        SqliteStore::connect_with(url, Duration::from_secs(30)).await
    }

    /// [`SqliteStore::connect`], waiting at most `acquire_timeout` for a pooled connection.
    pub async fn connect_with(url: &str, acquire_timeout: Duration) -> StoreResult<SqliteStore> {
        let options = SqliteConnectOptions::from_str(url)?
            .create_if_missing(true)
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Full)
            .busy_timeout(Duration::from_secs(10));
        let pool_of = |max: u32, options: SqliteConnectOptions| {
            SqlitePoolOptions::new()
                .max_connections(max)
                .test_before_acquire(false)
                .acquire_timeout(acquire_timeout)
                .connect_with(options)
        };
        // An in-memory database exists per connection: keep one, for both roles.
        if url.contains(":memory:") {
            let pool = pool_of(1, options).await?;
            super::migrations::sqlite().run(&pool).await?;
            return Ok(SqliteStore::with_pools(pool.clone(), pool));
        }
        let pool = pool_of(8, options.clone()).await?;
        super::migrations::sqlite().run(&pool).await?;
        let worker = pool_of(4, options.synchronous(SqliteSynchronous::Normal)).await?;
        Ok(SqliteStore::with_pools(pool, worker))
    }

    fn with_pools(pool: SqlitePool, worker: SqlitePool) -> SqliteStore {
        let writes: Arc<tokio::sync::Mutex<()>> = Default::default();
        SqliteStore {
            submissions: GroupCommit::new(Submissions { pool: pool.clone() }, writes.clone()),
            pool,
            worker,
            writes,
        }
    }

    /// Group commits of submissions so far: fewer than the submissions when they arrive
    /// while one commits.
    pub fn submit_commits(&self) -> u64 {
        self.submissions.commits()
    }

    /// running → `status` (failed or cancelled), fenced on the attempt.
    async fn finish(
        &self,
        id: &str,
        attempt: i64,
        status: Status,
        error: Option<&JobError>,
    ) -> StoreResult<bool> {
        let _turn = self.writes.lock().await;
        let now = now_ms();
        let done = sqlx::query(
            "UPDATE jobs SET status = ?1, error = COALESCE(?2, error), finished_at = ?3, updated_at = ?3,
                    lease_owner = NULL, lease_expires_at = NULL
             WHERE id = ?4 AND attempt = ?5 AND status = 'running'",
        )
        .bind(status.as_str())
        .bind(error.map(to_json))
        .bind(now)
        .bind(id)
        .bind(attempt)
        .execute(&self.worker)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    async fn fetch(&self, tenant: &str, id: &str) -> StoreResult<Option<JobRecord>> {
        sqlx::query_as::<_, JobRow>(concat!(
            "SELECT ",
            record_columns!(),
            " FROM jobs WHERE id = ? AND tenant = ?"
        ))
        .bind(id)
        .bind(tenant)
        .fetch_optional(&self.pool)
        .await?
        .map(JobRow::into_record)
        .transpose()
    }
}

#[async_trait]
impl JobStore for SqliteStore {
    /// A group commit at `synchronous=FULL` (see [`super::group`]): one fsync for every
    /// submission pending when it starts.
    async fn insert(&self, job: NewJob, max_queued: i64) -> StoreResult<Inserted> {
        let (tenant, key, hash) = (
            job.tenant.clone(),
            job.idempotency_key.clone(),
            job.request_hash.clone(),
        );
        let inserted = self.submissions.submit(job, max_queued).await?;
        if let Some(row) = inserted {
            return Ok(Inserted::Created(row.into_record()?));
        }
        if let Some(key) = &key
            && let Some(existing) = self.find_by_key(&tenant, key, &hash).await?
        {
            return Ok(existing);
        }
        let queued: i64 = sqlx::query("SELECT COUNT(*) AS n FROM jobs WHERE status = 'queued'")
            .fetch_one(&self.pool)
            .await?
            .try_get("n")?;
        Ok(Inserted::QueueFull(queued))
    }

    async fn find_by_key(
        &self,
        tenant: &str,
        key: &str,
        request_hash: &str,
    ) -> StoreResult<Option<Inserted>> {
        sqlx::query_as::<_, KeyedRow>(concat!(
            "SELECT ",
            record_columns!(),
            ", request_hash FROM jobs WHERE tenant = ? AND idempotency_key = ?"
        ))
        .bind(tenant)
        .bind(key)
        .fetch_optional(&self.pool)
        .await?
        .map(|row| row.replay_of(request_hash))
        .transpose()
    }

    async fn get(&self, tenant: &str, id: &str) -> StoreResult<Option<JobRecord>> {
        self.fetch(tenant, id).await
    }

    async fn result(&self, tenant: &str, id: &str) -> StoreResult<Option<String>> {
        match self.stored_result(tenant, id).await? {
            Some(s) => s.text().await.map(Some),
            None => Ok(None),
        }
    }

    async fn stored_result(&self, tenant: &str, id: &str) -> StoreResult<Option<StoredResult>> {
        let row = sqlx::query(
            "SELECT result FROM jobs WHERE id = ? AND tenant = ? AND status = 'succeeded'",
        )
        .bind(id)
        .bind(tenant)
        .fetch_optional(&self.pool)
        .await?;
        let stored: Option<Vec<u8>> = row.map(|r| r.try_get("result")).transpose()?.flatten();
        stored.map(self::stored).transpose()
    }

    async fn document(&self, tenant: &str, id: &str) -> StoreResult<Option<String>> {
        let row: Option<(String,)> =
            sqlx::query_as("SELECT document FROM jobs WHERE id = ? AND tenant = ?")
                .bind(id)
                .bind(tenant)
                .fetch_optional(&self.pool)
                .await?;
        Ok(row.map(|(d,)| d))
    }

    async fn list(&self, q: &ListQuery) -> StoreResult<Page> {
        let (before_ms, before_id) = q.cursor.clone().unwrap_or((i64::MAX, String::new()));
        let rows = sqlx::query_as::<_, JobRow>(concat!(
            "SELECT ",
            record_columns!(),
            " FROM jobs
             WHERE tenant = ?1 AND (?2 IS NULL OR status = ?2) AND (?3 IS NULL OR kind = ?3)
               AND (created_at < ?4 OR (created_at = ?4 AND (?5 = '' OR id < ?5)))
               AND (?7 IS NULL OR name LIKE ?7 ESCAPE '\\')
             ORDER BY created_at DESC, id DESC LIMIT ?6"
        ))
        .bind(&q.tenant)
        .bind(q.status.map(Status::as_str))
        .bind(q.kind.map(crate::domain::JobKind::as_str))
        .bind(before_ms)
        .bind(&before_id)
        .bind(q.limit as i64 + 1)
        .bind(q.name_contains.as_deref().map(like_pattern))
        .fetch_all(&self.pool)
        .await?;
        page(rows, q.limit)
    }

    async fn claim_within(
        &self,
        worker: &str,
        lease_ms: i64,
        max_running_per_tenant: i64,
    ) -> StoreResult<Option<Claim>> {
        // One statement: the per-tenant count and the claim are atomic under the write lock.
        let _turn = self.writes.lock().await;
        let now = now_ms();
        let row = sqlx::query_as::<_, ClaimRow>(
            "UPDATE jobs SET status = 'running', attempt = attempt + 1, lease_owner = ?1,
                    lease_expires_at = ?2, started_at = COALESCE(started_at, ?3), updated_at = ?3
             WHERE id = (SELECT q.id FROM jobs q WHERE q.status = 'queued'
                           AND (?4 <= 0 OR (SELECT COUNT(*) FROM jobs r
                                            WHERE r.status = 'running' AND r.tenant = q.tenant) < ?4)
                         ORDER BY q.created_at, q.id LIMIT 1)
               AND status = 'queued'
             RETURNING id, attempt, document",
        )
        .bind(worker)
        .bind(now + lease_ms)
        .bind(now)
        .bind(max_running_per_tenant)
        .fetch_optional(&self.worker)
        .await?;
        Ok(row.map(Claim::from))
    }

    async fn heartbeat(&self, id: &str, attempt: i64, lease_ms: i64) -> StoreResult<Heartbeat> {
        let _turn = self.writes.lock().await;
        let now = now_ms();
        let row = sqlx::query(
            "UPDATE jobs SET lease_expires_at = ?1 WHERE id = ?2 AND attempt = ?3 AND status = 'running'
             RETURNING cancel_requested",
        )
        .bind(now + lease_ms)
        .bind(id)
        .bind(attempt)
        .fetch_optional(&self.worker)
        .await?;
        Ok(match row {
            None => Heartbeat::Lost,
            Some(r) if r.try_get::<i64, _>("cancel_requested")? != 0 => Heartbeat::CancelRequested,
            Some(_) => Heartbeat::Held,
        })
    }

    async fn progress(&self, id: &str, attempt: i64, progress: &JobProgress) -> StoreResult<bool> {
        let _turn = self.writes.lock().await;
        let done = sqlx::query(
            "UPDATE jobs SET progress = ?1, updated_at = ?2 WHERE id = ?3 AND attempt = ?4 AND status = 'running'",
        )
        .bind(to_json(progress))
        .bind(now_ms())
        .bind(id)
        .bind(attempt)
        .execute(&self.worker)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    async fn complete(
        &self,
        id: &str,
        attempt: i64,
        result: &str,
        progress: &JobProgress,
    ) -> StoreResult<bool> {
        let result = result.to_owned();
        let packed = tokio::task::spawn_blocking(move || pack_result(&result))
            .await
            .map_err(|e| StoreError::Corrupt(format!("compressing the result: {e}")))??;
        // One statement: the state change and the result commit together or not at all.
        let _turn = self.writes.lock().await;
        let done = sqlx::query(
            "UPDATE jobs SET status = 'succeeded', progress = ?1, result = ?2, finished_at = ?3,
                    updated_at = ?3, lease_owner = NULL, lease_expires_at = NULL
             WHERE id = ?4 AND attempt = ?5 AND status = 'running'",
        )
        .bind(to_json(progress))
        .bind(packed)
        .bind(now_ms())
        .bind(id)
        .bind(attempt)
        .execute(&self.worker)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    async fn fail(&self, id: &str, attempt: i64, error: &JobError) -> StoreResult<bool> {
        self.finish(id, attempt, Status::Failed, Some(error)).await
    }

    async fn mark_cancelled(&self, id: &str, attempt: i64) -> StoreResult<bool> {
        self.finish(id, attempt, Status::Cancelled, None).await
    }

    async fn release(&self, id: &str, attempt: i64, how: Release) -> StoreResult<bool> {
        let _turn = self.writes.lock().await;
        let done = sqlx::query(
            "UPDATE jobs SET status = 'queued', attempt = attempt + ?4, lease_owner = NULL, lease_expires_at = NULL,
                    started_at = CASE WHEN attempt + ?4 = 0 THEN NULL ELSE started_at END, updated_at = ?1
             WHERE id = ?2 AND attempt = ?3 AND status = 'running'",
        )
        .bind(now_ms())
        .bind(id)
        .bind(attempt)
        .bind(how.attempt_change())
        .execute(&self.worker)
        .await?;
        Ok(done.rows_affected() == 1)
    }

    async fn cancel(&self, tenant: &str, id: &str) -> StoreResult<Option<JobRecord>> {
        let turn = self.writes.lock().await;
        let now = now_ms();
        sqlx::query(
            "UPDATE jobs SET
                 status = CASE WHEN status = 'queued' THEN 'cancelled' ELSE status END,
                 finished_at = CASE WHEN status = 'queued' THEN ?1 ELSE finished_at END,
                 cancel_requested = CASE WHEN status = 'running' THEN 1 ELSE cancel_requested END,
                 updated_at = ?1
             WHERE id = ?2 AND tenant = ?3 AND status IN ('queued', 'running')",
        )
        .bind(now)
        .bind(id)
        .bind(tenant)
        .execute(&self.pool)
        .await?;
        drop(turn);
        self.fetch(tenant, id).await
    }

    async fn rescue_expired(&self, max_attempts: i64) -> StoreResult<u64> {
        let _turn = self.writes.lock().await;
        let now = now_ms();
        let failed = sqlx::query(
            "UPDATE jobs SET status = 'failed', error = ?1, finished_at = ?2, updated_at = ?2,
                    lease_owner = NULL, lease_expires_at = NULL
             WHERE status = 'running' AND lease_expires_at < ?2 AND attempt >= ?3",
        )
        .bind(lease_expired_error(max_attempts))
        .bind(now)
        .bind(max_attempts)
        .execute(&self.worker)
        .await?;
        let requeued = sqlx::query(
            "UPDATE jobs SET status = CASE WHEN cancel_requested = 1 THEN 'cancelled' ELSE 'queued' END,
                    finished_at = CASE WHEN cancel_requested = 1 THEN ?1 ELSE finished_at END,
                    lease_owner = NULL, lease_expires_at = NULL, updated_at = ?1
             WHERE status = 'running' AND lease_expires_at < ?1",
        )
        .bind(now)
        .execute(&self.worker)
        .await?;
        Ok(failed.rows_affected() + requeued.rows_affected())
    }

    async fn counts(&self) -> StoreResult<Counts> {
        let rows = sqlx::query("SELECT status, COUNT(*) AS n FROM jobs GROUP BY status")
            .fetch_all(&self.pool)
            .await?;
        let mut by_status = Vec::new();
        for r in rows {
            let s: String = r.try_get("status")?;
            if let Some(status) = Status::parse(&s) {
                by_status.push((status, r.try_get("n")?));
            }
        }
        Ok(Counts { by_status })
    }

    async fn prune(&self, finished_before_ms: i64, batch: i64) -> StoreResult<u64> {
        let _turn = self.writes.lock().await;
        let done = sqlx::query(
            "DELETE FROM jobs WHERE id IN (
                 SELECT id FROM jobs WHERE finished_at < ?1
                   AND status IN ('succeeded', 'failed', 'cancelled') LIMIT ?2)",
        )
        .bind(finished_before_ms)
        .bind(batch)
        .execute(&self.worker)
        .await?;
        Ok(done.rows_affected())
    }

    fn submission_transactions(&self) -> Option<u64> {
        Some(self.submit_commits())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::ErrorCode;
    use crate::queue::group::tests::job;
    use std::future::Future;

    /// Runs `op` while another statement holds the write turn for 50 ms, and returns the
    /// time the turn was handed over: every time `op` records must be at least that.
    async fn behind_a_held_turn<F, Fut>(store: &Arc<SqliteStore>, op: F) -> i64
    where
        F: FnOnce(Arc<SqliteStore>) -> Fut,
        Fut: Future<Output = ()> + Send + 'static,
    {
        let held = store.writes.clone().lock_owned().await;
        let waiting = tokio::spawn(op(store.clone()));
        tokio::time::sleep(Duration::from_millis(50)).await;
        let handed_over = now_ms();
        drop(held);
        waiting.await.unwrap();
        handed_over
    }

    async fn times(store: &SqliteStore, id: &str) -> [Option<i64>; 4] {
        let row = sqlx::query(
            "SELECT created_at, started_at, lease_expires_at, finished_at FROM jobs WHERE id = ?",
        )
        .bind(id)
        .fetch_one(&store.pool)
        .await
        .unwrap();
        [
            "created_at",
            "started_at",
            "lease_expires_at",
            "finished_at",
        ]
        .map(|c| row.try_get::<Option<i64>, _>(c).unwrap())
    }

    /// A statement that waited for its turn records the time it ran, not the time it began
    /// to wait: a claim that waited behind a submission's commit cannot start the job
    /// before it was created, a heartbeat that waited keeps its whole lease, and a failure,
    /// a cancellation or a rescue is timed when it happened.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn state_changes_are_timed_after_their_write_turn() {
        let store = Arc::new(SqliteStore::connect("sqlite::memory:").await.unwrap());
        const LEASE: i64 = 60_000;
        for id in ["a", "b", "c"] {
            assert!(matches!(
                store.insert(job(id), i64::MAX).await.unwrap(),
                Inserted::Created(_)
            ));
        }

        let claimed = behind_a_held_turn(&store, |s| async move {
            let claim = s.claim_within("w", LEASE, 0).await.unwrap().unwrap();
            assert_eq!((claim.id.as_str(), claim.attempt), ("a", 1));
        })
        .await;
        let [created, started, lease, _] = times(&store, "a").await;
        assert!(started.unwrap() >= claimed.max(created.unwrap()));
        assert!(lease.unwrap() >= claimed + LEASE);

        let beat = behind_a_held_turn(&store, |s| async move {
            assert_eq!(s.heartbeat("a", 1, LEASE).await.unwrap(), Heartbeat::Held);
        })
        .await;
        assert!(times(&store, "a").await[2].unwrap() >= beat + LEASE);

        let failed = behind_a_held_turn(&store, |s| async move {
            let error = JobError {
                code: ErrorCode::Internal,
                message: "test".into(),
            };
            assert!(s.fail("a", 1, &error).await.unwrap());
        })
        .await;
        assert!(times(&store, "a").await[3].unwrap() >= failed);

        let cancelled = behind_a_held_turn(&store, |s| async move {
            let record = s.cancel("t", "b").await.unwrap().unwrap();
            assert_eq!(record.status, Status::Cancelled);
        })
        .await;
        assert!(times(&store, "b").await[3].unwrap() >= cancelled);

        // A lease that has run out, on the last allowed attempt: the rescue fails the job.
        let claim = store.claim_within("w", 1, 0).await.unwrap().unwrap();
        assert_eq!((claim.id.as_str(), claim.attempt), ("c", 1));
        tokio::time::sleep(Duration::from_millis(5)).await;
        let rescued = behind_a_held_turn(&store, |s| async move {
            assert_eq!(s.rescue_expired(1).await.unwrap(), 1);
        })
        .await;
        assert_eq!(
            store.get("t", "c").await.unwrap().unwrap().status,
            Status::Failed
        );
        assert!(times(&store, "c").await[3].unwrap() >= rescued);
    }

    #[test]
    fn results_round_trip_compressed_and_legacy_text_reads_as_is() {
        let json = format!(
            "{{\"x\": [{}]}}",
            vec!["1.2345678901234567"; 2000].join(", ")
        );
        let packed = pack_result(&json).unwrap();
        assert!(packed.starts_with(&ZSTD_MAGIC));
        assert!(
            packed.len() * 3 < json.len(),
            "{} of {}",
            packed.len(),
            json.len()
        );
        assert_eq!(unpack_result(packed).unwrap(), json);
        assert_eq!(unpack_result(json.clone().into_bytes()).unwrap(), json);
    }

    #[test]
    fn a_damaged_stored_result_is_a_corrupt_error() {
        let mut packed = pack_result("{\"a\": 1}").unwrap();
        packed.truncate(6);
        assert!(matches!(unpack_result(packed), Err(StoreError::Corrupt(_))));
        assert!(matches!(
            unpack_result(vec![b'{', 0xFF, 0xFE]),
            Err(StoreError::Corrupt(_))
        ));
    }
}
