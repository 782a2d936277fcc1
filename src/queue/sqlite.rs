//! The embedded SQLite job store: WAL, a busy timeout, and single-statement state changes
//! so each is atomic under SQLite's one-writer lock.
//!
//! What a client is told has happened is on disk before the answer; what a worker records
//! on its own may wait for the disk:
//! - a submission's 202 comes after its commit's WAL frames are fsynced, so it survives a
//!   power loss. Submissions that arrive while one commits share the next transaction and
//!   its fsync (a group commit, [`super::group`]); the transaction commits at
//!   `synchronous=NORMAL` and the WAL file is fsynced after the write turn is passed on,
//!   which is the durability of `synchronous=FULL` (its commit is that fsync) without the
//!   next writer waiting for the disk. A cancel commits with `synchronous=FULL`;
//! - what a worker records on its own (claim, heartbeat, progress, result, failure,
//!   release, rescue, prune) commits with `synchronous=NORMAL`: written to the WAL (it
//!   survives the process being killed) but not fsynced. A power loss can undo the last of
//!   these; the job is then `queued` or `running` on an expired lease again and runs again.
//!   Every fsync of the WAL covers the NORMAL frames before it too.
//!
//! Checkpoints (the WAL copied into the database file, both fsynced) run in a task of
//! their own ([`Checkpoints`]), not inside the commit that crosses SQLite's threshold,
//! which held the write turn for all of it.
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
    /// `synchronous=FULL`: cancels, checkpoints and every read.
    pool: SqlitePool,
    /// `synchronous=NORMAL`: submissions (made durable after their commit) and the
    /// workers' own state changes (see the module's notes).
    worker: SqlitePool,
    /// Held by every statement that writes, for its turn at SQLite's one write lock: the
    /// statements queue here, in order, instead of colliding on the lock and retrying
    /// from SQLite's busy handler, which sleeps 1, 2, 5, 10 … ms between tries whether or
    /// not the lock was freed meanwhile.
    writes: Arc<tokio::sync::Mutex<()>>,
    /// Submissions, stored in group commits that take their turn at `writes`.
    submissions: GroupCommit<Submissions>,
    checkpoints: Arc<Checkpoints>,
}

/// SQLite's part of a group commit (see [`super::group`]): one transaction, one
/// statement per submission, so each queue-depth check and its insert are atomic under
/// SQLite's write lock and see the submissions before it. It commits at
/// `synchronous=NORMAL` (the WAL written, not fsynced) and [`Batch::sync`] then fsyncs
/// the WAL file once the turn is passed on: the durability of `synchronous=FULL`, whose
/// commit is exactly that fsync, without the next writer waiting for the disk.
struct Submissions {
    /// The `synchronous=NORMAL` pool.
    pool: SqlitePool,
    /// The database's WAL file; None in memory.
    wal: Option<std::path::PathBuf>,
    checkpoints: Arc<Checkpoints>,
}

#[async_trait]
impl Batch for Submissions {
    async fn store(&self, batch: &[Pending]) -> StoreResult<Vec<Option<JobRow>>> {
        let rows = if let [p] = batch {
            // One statement commits by itself: no BEGIN and COMMIT round trips.
            vec![insert_submission!(p).fetch_optional(&self.pool).await?]
        } else {
            let mut tx = self.pool.begin().await?;
            let mut rows = Vec::with_capacity(batch.len());
            for p in batch {
                rows.push(insert_submission!(p).fetch_optional(&mut *tx).await?);
            }
            tx.commit().await?;
            rows
        };
        let bytes: usize = batch.iter().map(|p| p.job.document.len()).sum();
        self.checkpoints
            .wrote(2 * batch.len() as u64 + pages(bytes));
        Ok(rows)
    }

    async fn sync(&self) -> StoreResult<()> {
        let Some(wal) = self.wal.clone() else {
            return Ok(());
        };
        // fsync flushes every written page of the file, whichever descriptor wrote it. A
        // checkpoint that has copied the commit into the database synced it there before
        // the WAL could be reused, and SQLite removes the WAL only after such a checkpoint
        // (its last connection closing): then the commit is on disk already.
        let synced = tokio::task::spawn_blocking(move || match std::fs::File::open(wal) {
            Ok(file) => file.sync_data(),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(e) => Err(e),
        })
        .await
        .map_err(std::io::Error::other)
        .and_then(|r| r);
        synced.map_err(|e| StoreError::Database(sqlx::Error::Io(e)))
    }
}

/// 4 KiB pages that `bytes` fill, at least one.
fn pages(bytes: usize) -> u64 {
    bytes.div_ceil(4096).max(1) as u64
}

/// The WAL's checkpoints, run by a task of their own instead of by the commit that
/// crosses SQLite's threshold (`wal_autocheckpoint`, off): a checkpoint copies the
/// megabytes written since the last one into the database and fsyncs both files, and the
/// commit that ran it held the write turn all that time, every writer waiting behind it.
///
/// Now a passive checkpoint, which needs no write lock, copies the bulk while the writers
/// go on; then a second one, holding the write turn, copies the few frames they wrote
/// meanwhile. Only a checkpoint that has copied every frame lets the next writer start
/// the WAL over from its beginning: without the second, the WAL of a busy service never
/// stops growing (605 MB after 4 000 jobs at saturation, against 9 MB with it).
struct Checkpoints {
    /// The pool the checkpoint takes a connection from.
    pool: SqlitePool,
    /// The write turn (`SqliteStore::writes`).
    writes: Arc<tokio::sync::Mutex<()>>,
    /// Pages written (estimated) since the last checkpoint started.
    pages: std::sync::atomic::AtomicU64,
    running: Arc<std::sync::atomic::AtomicBool>,
}

impl Checkpoints {
    /// SQLite's own default threshold for an automatic checkpoint.
    const PAGES: u64 = 1000;

    /// Counts pages a commit wrote; starts a checkpoint when they reach [`Self::PAGES`]
    /// and none is running.
    fn wrote(&self, pages: u64) {
        use std::sync::atomic::Ordering;
        if self.pages.fetch_add(pages, Ordering::Relaxed) + pages < Self::PAGES
            || self.running.swap(true, Ordering::AcqRel)
        {
            return;
        }
        self.pages.store(0, Ordering::Relaxed);
        let (pool, writes, running) =
            (self.pool.clone(), self.writes.clone(), self.running.clone());
        tokio::spawn(async move {
            let checkpoint = || sqlx::query("PRAGMA wal_checkpoint(PASSIVE)").execute(&pool);
            let done = match checkpoint().await {
                Ok(_) => {
                    let _turn = writes.lock().await;
                    checkpoint().await
                }
                Err(e) => Err(e),
            };
            if let Err(e) = done {
                tracing::warn!(error = %e, "WAL checkpoint failed; the next one retries");
            }
            running.store(false, Ordering::Release);
        });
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
            return Ok(SqliteStore::with_pools(pool.clone(), pool, None));
        }
        let wal = {
            let mut name = options.get_filename().as_os_str().to_owned();
            name.push("-wal");
            std::path::PathBuf::from(name)
        };
        // Checkpoints run in their own task (`Checkpoints`), not in a committing writer.
        let options = options.pragma("wal_autocheckpoint", "0");
        let pool = pool_of(8, options.clone()).await?;
        super::migrations::sqlite().run(&pool).await?;
        // A migration that rebuilt a table (0005) left its copy in the WAL, which nothing
        // would checkpoint before a thousand more pages are written; an empty WAL costs
        // one call. A reader elsewhere can make it copy less, which is not an error.
        sqlx::query("PRAGMA wal_checkpoint(TRUNCATE)")
            .execute(&pool)
            .await?;
        let worker = pool_of(4, options.synchronous(SqliteSynchronous::Normal)).await?;
        Ok(SqliteStore::with_pools(pool, worker, Some(wal)))
    }

    fn with_pools(
        pool: SqlitePool,
        worker: SqlitePool,
        wal: Option<std::path::PathBuf>,
    ) -> SqliteStore {
        let writes: Arc<tokio::sync::Mutex<()>> = Default::default();
        let checkpoints = Arc::new(Checkpoints {
            pool: pool.clone(),
            writes: writes.clone(),
            pages: Default::default(),
            // In memory there is no WAL to checkpoint.
            running: Arc::new(wal.is_none().into()),
        });
        let submissions = Submissions {
            pool: worker.clone(),
            wal,
            checkpoints: checkpoints.clone(),
        };
        SqliteStore {
            submissions: GroupCommit::new(submissions, writes.clone()),
            pool,
            worker,
            writes,
            checkpoints,
        }
    }

    /// The turn at SQLite's write lock for a statement that writes about `pages` pages,
    /// counted towards the next checkpoint.
    async fn turn(&self, pages: u64) -> tokio::sync::MutexGuard<'_, ()> {
        let turn = self.writes.lock().await;
        self.checkpoints.wrote(pages);
        turn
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
        let _turn = self.turn(2).await;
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
        let _turn = self.turn(2).await;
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
        let _turn = self.turn(2).await;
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
        let _turn = self.turn(2).await;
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
        result: StoredResult,
        progress: &JobProgress,
    ) -> StoreResult<bool> {
        let packed = match result {
            StoredResult::Zstd(packed) => packed,
            StoredResult::Text(text) => tokio::task::spawn_blocking(move || pack_result(&text))
                .await
                .map_err(|e| StoreError::Corrupt(format!("compressing the result: {e}")))??,
        };
        // One statement: the state change and the result commit together or not at all.
        let _turn = self.turn(3 + pages(packed.len())).await;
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

    fn prepare_result(&self, json: String) -> StoredResult {
        match pack_result(&json) {
            Ok(packed) => StoredResult::Zstd(packed),
            Err(_) => StoredResult::Text(json),
        }
    }

    async fn fail(&self, id: &str, attempt: i64, error: &JobError) -> StoreResult<bool> {
        self.finish(id, attempt, Status::Failed, Some(error)).await
    }

    async fn mark_cancelled(&self, id: &str, attempt: i64) -> StoreResult<bool> {
        self.finish(id, attempt, Status::Cancelled, None).await
    }

    async fn release(&self, id: &str, attempt: i64, how: Release) -> StoreResult<bool> {
        let _turn = self.turn(2).await;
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
        let turn = self.turn(2).await;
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
        let _turn = self.turn(2).await;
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
        // Each deleted row frees a page or more.
        let _turn = self.turn(2 + batch.max(0) as u64).await;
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

    /// SQLite checkpoints no longer run in the commit that crosses the threshold: the
    /// store's own task copies the WAL into the database file once about 1 000 pages
    /// were written, while the store stays open (without it the database file keeps its
    /// first few pages and the WAL holds every result until the last connection closes).
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn the_wal_is_checkpointed_into_the_database_while_the_store_is_open() {
        let dir = std::env::temp_dir().join(format!("dcr-checkpoint-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let db = dir.join("jobs.sqlite");
        let store = SqliteStore::connect(&format!("sqlite://{}", db.display()))
            .await
            .unwrap();
        let size = || std::fs::metadata(&db).unwrap().len();
        let fresh = size();
        let wal = || std::fs::metadata(dir.join("jobs.sqlite-wal")).map_or(0, |m| m.len());
        let mut largest_wal = 0;
        // 120 results that zstd cannot shrink much: about 4 500 pages in all.
        let mut x = 0x2545_f491_4f6c_dd1d_u64;
        let mut digits = |n: usize| -> String {
            (0..n)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    char::from(b'0' + (x % 10) as u8)
                })
                .collect()
        };
        for i in 0..120 {
            let id = format!("j{i}");
            store.insert(job(&id), i64::MAX).await.unwrap();
            let claim = store.claim_within("w", 60_000, 0).await.unwrap().unwrap();
            let result = format!("{{\"x\": \"{}\"}}", digits(300_000));
            let progress = JobProgress::at(Phase::Done);
            assert!(
                store
                    .complete(
                        &claim.id,
                        claim.attempt,
                        store.prepare_result(result),
                        &progress
                    )
                    .await
                    .unwrap()
            );
            largest_wal = largest_wal.max(wal());
        }
        // Each checkpoint copied every frame, so the WAL started over: it never held much
        // more than the 1 000 pages between two checkpoints (4 500 if it never did).
        assert!(
            largest_wal < 2_500 * 4096,
            "the WAL grew to {largest_wal} bytes"
        );
        let deadline = std::time::Instant::now() + Duration::from_secs(10);
        while size() < fresh + (2 << 20) && std::time::Instant::now() < deadline {
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        assert!(
            size() >= fresh + (2 << 20),
            "the database file is {} bytes ({fresh} when created): nothing was checkpointed",
            size()
        );
        assert!(store.result("t", "j119").await.unwrap().unwrap().len() > 300_000);
        // Kept as the zstd frame `prepare_result` made, not compressed again.
        assert!(matches!(
            store.stored_result("t", "j119").await.unwrap(),
            Some(StoredResult::Zstd(_))
        ));
        drop(store);
        let _ = std::fs::remove_dir_all(&dir);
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
