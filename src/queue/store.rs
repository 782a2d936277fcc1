//! The job store: the one place job state lives. SQLite is the embedded default; a
//! PostgreSQL backend implements the same trait for several nodes on one database.

use super::model::*;
use async_trait::async_trait;
use tokio::sync::broadcast;

#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("database error: {0}")]
    Database(#[from] sqlx::Error),
    #[error("migration failed: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    #[error("stored data is corrupt: {0}")]
    Corrupt(String),
    #[error("the database did not answer within {0:?}")]
    TimedOut(std::time::Duration),
}

impl StoreError {
    /// Whether the database could not be reached (or did not answer in time), as opposed
    /// to a query that failed: the caller should retry later, not report a bug.
    pub fn is_unavailable(&self) -> bool {
        match self {
            StoreError::TimedOut(_) => true,
            StoreError::Database(e) => match e {
                sqlx::Error::PoolTimedOut
                | sqlx::Error::PoolClosed
                | sqlx::Error::Io(_)
                | sqlx::Error::Tls(_)
                | sqlx::Error::WorkerCrashed => true,
                // SQLSTATE class 08 (connection exception), 57P01–57P03 (the server is
                // shutting down, restarting, or not yet accepting connections), 53300
                // (too many connections).
                sqlx::Error::Database(db) => db.code().is_some_and(|c| {
                    c.starts_with("08") || matches!(&*c, "57P01" | "57P02" | "57P03" | "53300")
                }),
                sqlx::Error::Protocol(_) => true,
                _ => false,
            },
            _ => false,
        }
    }
}

pub type StoreResult<T> = Result<T, StoreError>;

/// A page of `GET /v1/jobs`: the records, and the cursor (created-at ms, id) of the next.
pub type Page = (Vec<JobRecord>, Option<(i64, String)>);

/// Counts for readiness, metrics and back-pressure.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Counts {
    pub by_status: Vec<(Status, i64)>,
}

impl Counts {
    pub fn of(&self, status: Status) -> i64 {
        self.by_status
            .iter()
            .find(|(s, _)| *s == status)
            .map_or(0, |(_, n)| *n)
    }
}

#[async_trait]
pub trait JobStore: Send + Sync + 'static {
    /// Stores a new job, committed before this returns (the 202 is sent after), unless
    /// `max_queued` jobs are already queued: the check and the insert are one atomic step.
    /// A repeated idempotency key is recognised whatever the queue holds.
    async fn insert(&self, job: NewJob, max_queued: i64) -> StoreResult<Inserted>;

    /// The job an idempotency key created, if any, and whether `request_hash` matches it.
    async fn find_by_key(
        &self,
        tenant: &str,
        key: &str,
        request_hash: &str,
    ) -> StoreResult<Option<Inserted>>;

    async fn get(&self, tenant: &str, id: &str) -> StoreResult<Option<JobRecord>>;

    /// The result document of a succeeded job.
    async fn result(&self, tenant: &str, id: &str) -> StoreResult<Option<String>>;

    /// The result document as stored: a backend that keeps it compressed hands over the
    /// compressed bytes, for a client that accepts them as they are.
    async fn stored_result(&self, tenant: &str, id: &str) -> StoreResult<Option<StoredResult>> {
        Ok(self.result(tenant, id).await?.map(StoredResult::Text))
    }

    /// The job document a job runs from (canonical for jobs accepted by this version).
    async fn document(&self, tenant: &str, id: &str) -> StoreResult<Option<String>>;

    /// Newest first; the second value is the cursor of the next page.
    async fn list(&self, query: &ListQuery) -> StoreResult<Page>;

    /// Claims the oldest queued job: running, attempt + 1, leased to `worker` for `lease_ms`.
    async fn claim(&self, worker: &str, lease_ms: i64) -> StoreResult<Option<Claim>> {
        self.claim_within(worker, lease_ms, 0).await
    }

    /// [`JobStore::claim`], passing over the jobs of a tenant that already has
    /// `max_running_per_tenant` jobs running (on any node); 0: no cap.
    async fn claim_within(
        &self,
        worker: &str,
        lease_ms: i64,
        max_running_per_tenant: i64,
    ) -> StoreResult<Option<Claim>>;

    /// Extends the lease of (id, attempt); tells whether a cancel was requested.
    async fn heartbeat(&self, id: &str, attempt: i64, lease_ms: i64) -> StoreResult<Heartbeat>;

    /// Records progress of (id, attempt); false when fenced out.
    async fn progress(&self, id: &str, attempt: i64, progress: &JobProgress) -> StoreResult<bool>;

    /// running → succeeded with its result, fenced on the attempt. The result is best
    /// given as [`JobStore::prepare_result`] made it; any other form is converted here.
    async fn complete(
        &self,
        id: &str,
        attempt: i64,
        result: StoredResult,
        progress: &JobProgress,
    ) -> StoreResult<bool>;

    /// A result document in the form this backend writes it (SQLite: a zstd frame), made
    /// by the caller's thread: a worker calls it on the blocking thread that computed the
    /// document, while its text is still in that core's cache, instead of handing it to
    /// another thread to compress. If the form cannot be made, the text is returned and
    /// [`JobStore::complete`] tries again, reporting what fails.
    fn prepare_result(&self, json: String) -> StoredResult {
        StoredResult::Text(json)
    }

    /// running → failed, fenced on the attempt.
    async fn fail(&self, id: &str, attempt: i64, error: &JobError) -> StoreResult<bool>;

    /// running → cancelled (a cancel the worker honoured), fenced on the attempt.
    async fn mark_cancelled(&self, id: &str, attempt: i64) -> StoreResult<bool>;

    /// running → queued, fenced: at graceful shutdown the attempt is given back
    /// ([`Release::Refunded`]); after a failure that may be transient it stays used
    /// ([`Release::Counted`]).
    async fn release(&self, id: &str, attempt: i64, how: Release) -> StoreResult<bool>;

    /// queued → cancelled at once; running → cancel requested. None for an unknown job.
    async fn cancel(&self, tenant: &str, id: &str) -> StoreResult<Option<JobRecord>>;

    /// Running jobs whose lease expired go back to the queue, or fail once they have
    /// used `max_attempts`. Returns how many were rescued.
    async fn rescue_expired(&self, max_attempts: i64) -> StoreResult<u64>;

    async fn counts(&self) -> StoreResult<Counts>;

    /// Deletes up to `batch` finished jobs (succeeded, failed, cancelled) that finished
    /// before `finished_before_ms`, with their results. Queued and running jobs are never
    /// pruned. Returns how many were deleted.
    async fn prune(&self, finished_before_ms: i64, batch: i64) -> StoreResult<u64>;

    /// Changes made by other nodes on the same database, for a backend that can announce
    /// them (PostgreSQL's LISTEN/NOTIFY). Without it, nodes rely on polling alone.
    fn signals(&self) -> Option<broadcast::Receiver<Signal>> {
        None
    }

    /// Transactions this process committed submissions in, for a backend that groups them
    /// (a group commit: one transaction holds every submission pending when it starts);
    /// against the submissions accepted, it shows how well they batch.
    fn submission_transactions(&self) -> Option<u64> {
        None
    }
}

/// A result document as a backend keeps it.
#[derive(Debug, Clone, PartialEq)]
pub enum StoredResult {
    Text(String),
    /// One zstd frame of the JSON text.
    Zstd(Vec<u8>),
}

impl StoredResult {
    /// The JSON text; decompressing is CPU work: call it on the blocking pool.
    pub fn into_text(self) -> StoreResult<String> {
        match self {
            StoredResult::Text(t) => Ok(t),
            StoredResult::Zstd(bytes) => {
                let text = zstd::decode_all(bytes.as_slice())
                    .map_err(|e| StoreError::Corrupt(format!("stored result: {e}")))?;
                String::from_utf8(text)
                    .map_err(|e| StoreError::Corrupt(format!("stored result: {e}")))
            }
        }
    }

    /// [`StoredResult::into_text`] on the blocking pool.
    pub async fn text(self) -> StoreResult<String> {
        match self {
            StoredResult::Text(t) => Ok(t),
            packed => tokio::task::spawn_blocking(move || packed.into_text())
                .await
                .map_err(|e| StoreError::Corrupt(format!("decompressing the result: {e}")))?,
        }
    }
}

/// Whether a released job's attempt counts toward `--max-attempts`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Release {
    /// The claim does not count: its attempt is given back, and a job it was the first
    /// claim of is left unstarted (no `started_at`).
    Refunded,
    Counted,
}

impl Release {
    /// What the attempt counter changes by.
    pub(crate) fn attempt_change(self) -> i64 {
        match self {
            Release::Refunded => -1,
            Release::Counted => 0,
        }
    }
}

/// A change announced through the database to every node.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Signal {
    /// A job became claimable: wake an idle worker.
    Queued,
    /// A cancel was requested for a running job: the node running it stops it.
    CancelRequested(String),
    /// A job's status or progress changed: wake its long-polls and event streams.
    Changed(String, Status),
}

impl Signal {
    /// The NOTIFY payload: `q`, `c:ID` or `s:STATUS:ID`.
    pub fn encode(&self) -> String {
        match self {
            Signal::Queued => "q".into(),
            Signal::CancelRequested(id) => format!("c:{id}"),
            Signal::Changed(id, status) => format!("s:{}:{id}", status.as_str()),
        }
    }

    pub fn decode(payload: &str) -> Option<Signal> {
        if payload == "q" {
            return Some(Signal::Queued);
        }
        if let Some(id) = payload.strip_prefix("c:") {
            return Some(Signal::CancelRequested(id.to_string()));
        }
        let (status, id) = payload.strip_prefix("s:")?.split_once(':')?;
        Some(Signal::Changed(id.to_string(), Status::parse(status)?))
    }
}
