//! The PostgreSQL job store, for several `dcr` nodes on one database.
//!
//! Every state change is one statement (or one transaction) fenced on the attempt, as in
//! the SQLite store; what PostgreSQL adds:
//! - claims take the oldest queued row with `FOR UPDATE SKIP LOCKED`, so nodes claiming
//!   at once never wait on each other or take the same job;
//! - inserts hold a transaction-scoped advisory lock, so the queue-depth check and the
//!   insert stay atomic across nodes; submissions arriving together on a node share one
//!   transaction (a group commit), so they pass through that lock and the WAL flush once;
//! - each change is announced with `NOTIFY` on a channel named after the schema, and each
//!   node `LISTEN`s: idle workers wake at once, a cancel reaches the node running the job,
//!   long-polls and event streams wake. Polling stays as the fallback for a lost
//!   notification.
//! - migrations run under sqlx's advisory lock, so nodes starting together are safe.

use super::group::{Batch, GroupCommit, Pending};
use super::model::*;
use super::row::{
    ClaimRow, JobRow, KeyedRow, insert_submission, lease_expired_error, like_pattern, now_ms, page,
    record_columns, to_json,
};
use super::store::{Counts, JobStore, Page, Release, Signal, StoreResult, StoredResult};
use async_trait::async_trait;
use sqlx::postgres::{PgConnectOptions, PgListener, PgPool, PgPoolOptions};
use sqlx::{Executor, Postgres};
use std::str::FromStr;
use std::time::Duration;
use tokio::sync::broadcast;

pub struct PgStore {
    pool: PgPool,
    /// Connections with `synchronous_commit = off`, for changes whose loss in a database
    /// crash is harmless and which are fenced anyway: claims (the job is claimed again),
    /// heartbeats, progress, and announcements. Accepting a job and its outcome always
    /// wait for the WAL flush.
    relaxed: PgPool,
    /// The NOTIFY channel of this schema's queue.
    channel: String,
    signals: broadcast::Sender<Signal>,
    listener: tokio::task::JoinHandle<()>,
    /// Submissions, stored in group commits, one at a time on this node.
    submissions: GroupCommit<Submissions>,
}

impl Drop for PgStore {
    fn drop(&mut self) {
        self.listener.abort();
    }
}

/// The channel for a schema: identifiers are case-folded and limited to 63 bytes.
fn channel_for(schema: &str) -> String {
    let clean: String = schema
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    let mut channel = format!("dcr_jobs_{clean}");
    channel.truncate(63);
    channel
}

/// Announces `signal` on `channel`, through `executor` (in its transaction, if it is one:
/// then at its commit).
async fn notify<'e, E: Executor<'e, Database = Postgres>>(
    executor: E,
    channel: &str,
    signal: Signal,
) -> StoreResult<()> {
    sqlx::query("SELECT pg_notify($1, $2)")
        .bind(channel)
        .bind(signal.encode())
        .execute(executor)
        .await?;
    Ok(())
}

/// PostgreSQL's part of a group commit (see [`super::group`]).
struct Submissions {
    pool: PgPool,
    channel: String,
}

#[async_trait]
impl Batch for Submissions {
    /// One transaction under an advisory lock that serialises inserts into this schema's
    /// queue across nodes, so no two queue-depth checks pass at once (released at commit);
    /// each insert sees the ones before it in the transaction. One announcement for all.
    async fn store(&self, batch: &[Pending]) -> StoreResult<Vec<Option<JobRow>>> {
        let mut tx = self.pool.begin().await?;
        sqlx::query("SELECT pg_advisory_xact_lock(hashtext('dcr.insert.' || current_schema()))")
            .execute(&mut *tx)
            .await?;
        let mut rows = Vec::with_capacity(batch.len());
        for p in batch {
            rows.push(insert_submission!(p).fetch_optional(&mut *tx).await?);
        }
        if rows.iter().any(Option::is_some) {
            notify(&mut *tx, &self.channel, Signal::Queued).await?;
        }
        tx.commit().await?;
        Ok(rows)
    }
}

impl PgStore {
    /// Connects to `url` (`postgres://…`; a schema can be chosen with
    /// `?options=-c search_path=NAME`), runs the migrations and starts listening.
    pub async fn connect(url: &str) -> StoreResult<PgStore> {
        PgStore::connect_with(url, Duration::from_secs(10)).await
    }

    /// [`PgStore::connect`], waiting at most `acquire_timeout` for a pooled connection.
    pub async fn connect_with(url: &str, acquire_timeout: Duration) -> StoreResult<PgStore> {
        let options = PgConnectOptions::from_str(url)?;
        let pool = PgPoolOptions::new()
            .max_connections(10)
            .acquire_timeout(acquire_timeout)
            .connect_with(options.clone())
            .await?;
        let relaxed = PgPoolOptions::new()
            .max_connections(6)
            .acquire_timeout(acquire_timeout)
            .connect_with(options.options([("synchronous_commit", "off")]))
            .await?;
        super::migrations::postgres().run(&pool).await?;
        let (schema,): (String,) = sqlx::query_as("SELECT current_schema()")
            .fetch_one(&pool)
            .await?;
        let channel = channel_for(&schema);
        let mut listener = PgListener::connect_with(&pool).await?;
        listener.listen(&channel).await?;
        let signals = broadcast::channel(4096).0;
        let forward = signals.clone();
        let listener = tokio::spawn(async move {
            loop {
                match listener.recv().await {
                    Ok(n) => match Signal::decode(n.payload()) {
                        // No subscriber yet is fine.
                        Some(s) => drop(forward.send(s)),
                        None => tracing::warn!(payload = n.payload(), "unknown notification"),
                    },
                    Err(e) => {
                        // recv reconnects on its next call; polling covers the gap.
                        tracing::warn!(error = %e, "job notifications interrupted");
                        tokio::time::sleep(Duration::from_secs(1)).await;
                    }
                }
            }
        });
        Ok(PgStore {
            submissions: GroupCommit::new(
                Submissions {
                    pool: pool.clone(),
                    channel: channel.clone(),
                },
                Default::default(),
            ),
            pool,
            relaxed,
            channel,
            signals,
            listener,
        })
    }

    async fn notify<'e, E: Executor<'e, Database = Postgres>>(
        &self,
        executor: E,
        signal: Signal,
    ) -> StoreResult<()> {
        notify(executor, &self.channel, signal).await
    }

    /// Announces `signals` when a fenced change took effect; tells whether it did.
    async fn announce_if(&self, moved: bool, signals: &[Signal]) -> StoreResult<bool> {
        if moved {
            for signal in signals {
                self.notify(&self.relaxed, signal.clone()).await?;
            }
        }
        Ok(moved)
    }

    /// running → `status` (failed or cancelled), fenced on the attempt.
    async fn finish(
        &self,
        id: &str,
        attempt: i64,
        status: Status,
        error: Option<&JobError>,
    ) -> StoreResult<bool> {
        let done = sqlx::query(
            "UPDATE jobs SET status = $1, error = COALESCE($2, error), finished_at = $3, updated_at = $3,
                    lease_owner = NULL, lease_expires_at = NULL
             WHERE id = $4 AND attempt = $5 AND status = 'running'",
        )
        .bind(status.as_str())
        .bind(error.map(to_json))
        .bind(now_ms())
        .bind(id)
        .bind(attempt)
        .execute(&self.pool)
        .await?;
        self.announce_if(
            done.rows_affected() == 1,
            &[Signal::Changed(id.into(), status)],
        )
        .await
    }

    async fn fetch(&self, tenant: &str, id: &str) -> StoreResult<Option<JobRecord>> {
        sqlx::query_as::<_, JobRow>(concat!(
            "SELECT ",
            record_columns!(),
            " FROM jobs WHERE id = $1 AND tenant = $2"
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
impl JobStore for PgStore {
    /// A group commit (see [`super::group`]): one transaction, one pass through the
    /// cross-node insert lock and one WAL flush for every submission pending on this node
    /// when it starts.
    async fn insert(&self, job: NewJob, max_queued: i64) -> StoreResult<Inserted> {
        let (tenant, key, hash) = (
            job.tenant.clone(),
            job.idempotency_key.clone(),
            job.request_hash.clone(),
        );
        if let Some(row) = self.submissions.submit(job, max_queued).await? {
            return Ok(Inserted::Created(row.into_record()?));
        }
        if let Some(key) = &key
            && let Some(existing) = self.find_by_key(&tenant, key, &hash).await?
        {
            return Ok(existing);
        }
        let (queued,): (i64,) = sqlx::query_as("SELECT COUNT(*) FROM jobs WHERE status = 'queued'")
            .fetch_one(&self.pool)
            .await?;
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
            ", request_hash FROM jobs WHERE tenant = $1 AND idempotency_key = $2"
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
        let row: Option<(String,)> = sqlx::query_as(
            "SELECT r.result FROM job_results r JOIN jobs j ON j.id = r.id
             WHERE r.id = $1 AND j.tenant = $2 AND j.status = 'succeeded'",
        )
        .bind(id)
        .bind(tenant)
        .fetch_optional(&self.pool)
        .await?;
        Ok(row.map(|(r,)| r))
    }

    async fn document(&self, tenant: &str, id: &str) -> StoreResult<Option<String>> {
        let row: Option<(String,)> =
            sqlx::query_as("SELECT document FROM jobs WHERE id = $1 AND tenant = $2")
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
             WHERE tenant = $1 AND ($2::TEXT IS NULL OR status = $2) AND ($3::TEXT IS NULL OR kind = $3)
               AND (created_at < $4 OR (created_at = $4 AND ($5 = '' OR id < $5)))
               AND ($7::TEXT IS NULL OR name ILIKE $7 ESCAPE '\\')
             ORDER BY created_at DESC, id DESC LIMIT $6"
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
        let now = now_ms();
        let claim_sql = "UPDATE jobs SET status = 'running', attempt = attempt + 1, lease_owner = $1,
                    lease_expires_at = $2, started_at = COALESCE(started_at, $3), updated_at = $3
             WHERE id = (SELECT q.id FROM jobs q WHERE q.status = 'queued'
                           AND ($4 <= 0 OR (SELECT COUNT(*) FROM jobs r
                                            WHERE r.status = 'running' AND r.tenant = q.tenant) < $4)
                         ORDER BY q.created_at, q.id LIMIT 1 FOR UPDATE SKIP LOCKED)
             RETURNING id, attempt, document";
        let query = sqlx::query_as::<_, ClaimRow>(claim_sql)
            .bind(worker)
            .bind(now + lease_ms)
            .bind(now)
            .bind(max_running_per_tenant);
        let row = if max_running_per_tenant > 0 {
            // Claims with a per-tenant cap take a transaction-scoped advisory lock, so two
            // nodes never both count a tenant's running jobs below the cap and overshoot it.
            let mut tx = self.relaxed.begin().await?;
            sqlx::query("SELECT pg_advisory_xact_lock(hashtext($1))")
                .bind(format!("{}:claim", self.channel))
                .execute(&mut *tx)
                .await?;
            let row = query.fetch_optional(&mut *tx).await?;
            tx.commit().await?;
            row
        } else {
            query.fetch_optional(&self.relaxed).await?
        };
        let claim = row.map(Claim::from);
        if let Some(c) = &claim {
            self.notify(
                &self.relaxed,
                Signal::Changed(c.id.clone(), Status::Running),
            )
            .await?;
        }
        Ok(claim)
    }

    async fn heartbeat(&self, id: &str, attempt: i64, lease_ms: i64) -> StoreResult<Heartbeat> {
        let row: Option<(bool,)> = sqlx::query_as(
            "UPDATE jobs SET lease_expires_at = $1 WHERE id = $2 AND attempt = $3 AND status = 'running'
             RETURNING cancel_requested",
        )
        .bind(now_ms() + lease_ms)
        .bind(id)
        .bind(attempt)
        .fetch_optional(&self.relaxed)
        .await?;
        Ok(match row {
            None => Heartbeat::Lost,
            Some((true,)) => Heartbeat::CancelRequested,
            Some((false,)) => Heartbeat::Held,
        })
    }

    async fn progress(&self, id: &str, attempt: i64, progress: &JobProgress) -> StoreResult<bool> {
        let done = sqlx::query(
            "UPDATE jobs SET progress = $1, updated_at = $2 WHERE id = $3 AND attempt = $4 AND status = 'running'",
        )
        .bind(to_json(progress))
        .bind(now_ms())
        .bind(id)
        .bind(attempt)
        .execute(&self.relaxed)
        .await?;
        self.announce_if(
            done.rows_affected() == 1,
            &[Signal::Changed(id.into(), Status::Running)],
        )
        .await
    }

    async fn complete(
        &self,
        id: &str,
        attempt: i64,
        result: StoredResult,
        progress: &JobProgress,
    ) -> StoreResult<bool> {
        // Kept as text (a worker's results come as text: no `prepare_result` here).
        let result = result.text().await?;
        let now = now_ms();
        // The state change, the result and the announcement commit together or not at all.
        let mut tx = self.pool.begin().await?;
        let done = sqlx::query(
            "UPDATE jobs SET status = 'succeeded', progress = $1, finished_at = $2, updated_at = $2,
                    lease_owner = NULL, lease_expires_at = NULL
             WHERE id = $3 AND attempt = $4 AND status = 'running'",
        )
        .bind(to_json(progress))
        .bind(now)
        .bind(id)
        .bind(attempt)
        .execute(&mut *tx)
        .await?;
        if done.rows_affected() != 1 {
            tx.rollback().await?;
            return Ok(false);
        }
        sqlx::query(
            "INSERT INTO job_results (id, result) VALUES ($1, $2)
             ON CONFLICT (id) DO UPDATE SET result = EXCLUDED.result",
        )
        .bind(id)
        .bind(result)
        .execute(&mut *tx)
        .await?;
        self.notify(&mut *tx, Signal::Changed(id.into(), Status::Succeeded))
            .await?;
        tx.commit().await?;
        Ok(true)
    }

    async fn fail(&self, id: &str, attempt: i64, error: &JobError) -> StoreResult<bool> {
        self.finish(id, attempt, Status::Failed, Some(error)).await
    }

    async fn mark_cancelled(&self, id: &str, attempt: i64) -> StoreResult<bool> {
        self.finish(id, attempt, Status::Cancelled, None).await
    }

    async fn release(&self, id: &str, attempt: i64, how: Release) -> StoreResult<bool> {
        let done = sqlx::query(
            "UPDATE jobs SET status = 'queued', attempt = attempt + $4, lease_owner = NULL, lease_expires_at = NULL,
                    started_at = CASE WHEN attempt + $4 = 0 THEN NULL ELSE started_at END, updated_at = $1
             WHERE id = $2 AND attempt = $3 AND status = 'running'",
        )
        .bind(now_ms())
        .bind(id)
        .bind(attempt)
        .bind(how.attempt_change())
        .execute(&self.pool)
        .await?;
        self.announce_if(
            done.rows_affected() == 1,
            &[Signal::Changed(id.into(), Status::Queued), Signal::Queued],
        )
        .await
    }

    async fn cancel(&self, tenant: &str, id: &str) -> StoreResult<Option<JobRecord>> {
        let row: Option<(String,)> = sqlx::query_as(
            "UPDATE jobs SET
                 status = CASE WHEN status = 'queued' THEN 'cancelled' ELSE status END,
                 finished_at = CASE WHEN status = 'queued' THEN $1 ELSE finished_at END,
                 cancel_requested = (status = 'running') OR cancel_requested,
                 updated_at = $1
             WHERE id = $2 AND tenant = $3 AND status IN ('queued', 'running')
             RETURNING status",
        )
        .bind(now_ms())
        .bind(id)
        .bind(tenant)
        .fetch_optional(&self.pool)
        .await?;
        match row.as_ref().map(|(s,)| s.as_str()) {
            Some("running") => {
                self.notify(&self.relaxed, Signal::CancelRequested(id.into()))
                    .await?
            }
            Some(_) => {
                self.notify(&self.relaxed, Signal::Changed(id.into(), Status::Cancelled))
                    .await?
            }
            None => {}
        }
        self.fetch(tenant, id).await
    }

    async fn rescue_expired(&self, max_attempts: i64) -> StoreResult<u64> {
        let now = now_ms();
        let failed: Vec<(String,)> = sqlx::query_as(
            "UPDATE jobs SET status = 'failed', error = $1, finished_at = $2, updated_at = $2,
                    lease_owner = NULL, lease_expires_at = NULL
             WHERE status = 'running' AND lease_expires_at < $2 AND attempt >= $3
             RETURNING id",
        )
        .bind(lease_expired_error(max_attempts))
        .bind(now)
        .bind(max_attempts)
        .fetch_all(&self.pool)
        .await?;
        let requeued: Vec<(String, String)> = sqlx::query_as(
            "UPDATE jobs SET status = CASE WHEN cancel_requested THEN 'cancelled' ELSE 'queued' END,
                    finished_at = CASE WHEN cancel_requested THEN $1 ELSE finished_at END,
                    lease_owner = NULL, lease_expires_at = NULL, updated_at = $1
             WHERE status = 'running' AND lease_expires_at < $1
             RETURNING id, status",
        )
        .bind(now)
        .fetch_all(&self.pool)
        .await?;
        let rescued = (failed.len() + requeued.len()) as u64;
        let changed = failed.into_iter().map(|(id,)| (id, Status::Failed)).chain(
            requeued
                .iter()
                .map(|(id, s)| (id.clone(), Status::parse(s).unwrap_or(Status::Queued))),
        );
        for (id, status) in changed {
            self.notify(&self.relaxed, Signal::Changed(id, status))
                .await?;
        }
        if requeued.iter().any(|(_, s)| s == "queued") {
            self.notify(&self.relaxed, Signal::Queued).await?;
        }
        Ok(rescued)
    }

    async fn counts(&self) -> StoreResult<Counts> {
        let rows: Vec<(String, i64)> =
            sqlx::query_as("SELECT status, COUNT(*) FROM jobs GROUP BY status")
                .fetch_all(&self.pool)
                .await?;
        Ok(Counts {
            by_status: rows
                .into_iter()
                .filter_map(|(s, n)| Status::parse(&s).map(|s| (s, n)))
                .collect(),
        })
    }

    async fn prune(&self, finished_before_ms: i64, batch: i64) -> StoreResult<u64> {
        // Results go with their job (ON DELETE CASCADE).
        let done = sqlx::query(
            "DELETE FROM jobs WHERE id IN (
                 SELECT id FROM jobs WHERE finished_at < $1
                   AND status IN ('succeeded', 'failed', 'cancelled') LIMIT $2)",
        )
        .bind(finished_before_ms)
        .bind(batch)
        .execute(&self.pool)
        .await?;
        Ok(done.rows_affected())
    }

    fn signals(&self) -> Option<broadcast::Receiver<Signal>> {
        Some(self.signals.subscribe())
    }

    fn submission_transactions(&self) -> Option<u64> {
        Some(self.submissions.commits())
    }
}
