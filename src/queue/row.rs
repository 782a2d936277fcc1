//! The stored form of a job record, shared by the backends: both keep timestamps as Unix
//! milliseconds and progress and error as JSON text.

use super::model::*;
use super::store::{Page, StoreError, StoreResult};

/// The columns of a [`JobRow`], as a literal so queries stay static strings.
macro_rules! record_columns {
    () => {
        "id, tenant, kind, status, attempt, cancel_requested, progress, error, created_at, started_at, \
         finished_at, updated_at, name"
    };
}
pub(crate) use record_columns;

/// The query that stores one submission and returns its row, or none when the queue is full
/// or its tenant already used its idempotency key. Both backends read `$N` by number (SQLite
/// as it reads `?N`), so they share the text; `$p` is a group commit's `Pending`.
macro_rules! insert_submission {
    ($p:expr) => {
        sqlx::query_as::<_, $crate::queue::row::JobRow>(concat!(
            "INSERT INTO jobs (id, tenant, kind, status, document, idempotency_key, request_hash, created_at, updated_at, name)
             SELECT $1, $2, $3, 'queued', $4, $5, $6, $7, $7, $9
             WHERE (SELECT COUNT(*) FROM jobs WHERE status = 'queued') < $8
             ON CONFLICT (tenant, idempotency_key) WHERE idempotency_key IS NOT NULL DO NOTHING
             RETURNING ",
            $crate::queue::row::record_columns!()
        ))
        .bind(&$p.job.id)
        .bind(&$p.job.tenant)
        .bind($p.job.kind.as_str())
        .bind(&$p.job.document)
        .bind(&$p.job.idempotency_key)
        .bind(&$p.job.request_hash)
        .bind($p.created_at)
        .bind($p.max_queued)
        .bind(&$p.job.name)
    };
}
pub(crate) use insert_submission;

#[derive(Debug)]
pub(crate) struct JobRow {
    id: String,
    tenant: String,
    kind: String,
    status: String,
    attempt: i64,
    cancel_requested: bool,
    progress: Option<String>,
    error: Option<String>,
    /// Kept raw: the list cursor is built from it.
    pub created_at: i64,
    started_at: Option<i64>,
    finished_at: Option<i64>,
    updated_at: i64,
    name: Option<String>,
}

/// A job's row with the hash of the request that created it, for idempotency keys.
#[derive(Debug)]
pub(crate) struct KeyedRow {
    row: JobRow,
    request_hash: String,
}

impl KeyedRow {
    /// A replay when the request matches the one that created the job, else a conflict.
    pub fn replay_of(self, request_hash: &str) -> StoreResult<Inserted> {
        if self.request_hash == request_hash {
            Ok(Inserted::Replayed(self.row.into_record()?))
        } else {
            Ok(Inserted::KeyConflict)
        }
    }
}

/// A claimed job's row.
#[derive(Debug)]
pub(crate) struct ClaimRow {
    id: String,
    attempt: i64,
    document: String,
}

impl From<ClaimRow> for Claim {
    fn from(r: ClaimRow) -> Claim {
        Claim {
            id: r.id,
            attempt: r.attempt,
            document: r.document,
        }
    }
}

/// Decodes the columns a row type reads, on either backend (what `#[derive(sqlx::FromRow)]`
/// writes; without the derive, sqlx's proc-macro crate and its host copy of the drivers are
/// not built).
macro_rules! from_row {
    ($ty:ident { $($field:ident),* $(,)? } $(with $inner:ident: $inner_ty:ty)?) => {
        impl<'r, R> sqlx::FromRow<'r, R> for $ty
        where
            R: sqlx::Row,
            &'r str: sqlx::ColumnIndex<R>,
            String: sqlx::Decode<'r, R::Database> + sqlx::Type<R::Database>,
            i64: sqlx::Decode<'r, R::Database> + sqlx::Type<R::Database>,
            bool: sqlx::Decode<'r, R::Database> + sqlx::Type<R::Database>,
        {
            fn from_row(row: &'r R) -> Result<Self, sqlx::Error> {
                Ok($ty {
                    $($inner: <$inner_ty as sqlx::FromRow<'r, R>>::from_row(row)?,)?
                    $($field: row.try_get(stringify!($field))?,)*
                })
            }
        }
    };
}

from_row!(JobRow {
    id,
    tenant,
    kind,
    status,
    attempt,
    cancel_requested,
    progress,
    error,
    created_at,
    started_at,
    finished_at,
    updated_at,
    name,
});
from_row!(KeyedRow { request_hash } with row: JobRow);
from_row!(ClaimRow {
    id,
    attempt,
    document
});

pub(crate) fn now_ms() -> i64 {
    chrono::Utc::now().timestamp_millis()
}

pub(crate) fn rfc3339(ms: i64) -> String {
    chrono::DateTime::from_timestamp_millis(ms)
        .unwrap_or_default()
        .to_rfc3339_opts(chrono::SecondsFormat::Millis, true)
}

pub(crate) fn to_json<T: serde::Serialize>(value: &T) -> String {
    serde_json::to_string(value).expect("job metadata serialises")
}

/// The error recorded on a job whose worker kept dying.
/// A `LIKE` pattern matching names that contain `text`: its `%`, `_` and `\\` escaped
/// (with `ESCAPE '\\'`), so a search matches the characters typed.
pub(crate) fn like_pattern(text: &str) -> String {
    let mut pattern = String::with_capacity(text.len() + 2);
    pattern.push('%');
    for c in text.chars() {
        if matches!(c, '%' | '_' | '\\') {
            pattern.push('\\');
        }
        pattern.push(c);
    }
    pattern.push('%');
    pattern
}

pub(crate) fn lease_expired_error(max_attempts: i64) -> String {
    to_json(&JobError {
        code: crate::domain::ErrorCode::LeaseExpired,
        message: format!("the job's worker stopped responding on each of {max_attempts} attempts"),
    })
}

impl JobRow {
    pub fn into_record(self) -> StoreResult<JobRecord> {
        let corrupt =
            |what: &str, e: serde_json::Error| StoreError::Corrupt(format!("{what}: {e}"));
        let status = Status::parse(&self.status)
            .ok_or_else(|| StoreError::Corrupt(format!("status '{}'", self.status)))?;
        // The phase its status implies: only a running job's worker reports finer ones,
        // and progress a stopped job last reported stays as it was. A claimed job whose
        // worker has reported nothing yet still holds the progress stored at submit: its
        // phase says `running`, as its status does.
        let implied = match status {
            Status::Queued => Phase::Queued,
            Status::Running => Phase::Running,
            Status::Succeeded => Phase::Done,
            Status::Failed => Phase::Failed,
            Status::Cancelled => Phase::Cancelled,
        };
        let progress = match &self.progress {
            Some(p) => {
                let mut p: JobProgress =
                    serde_json::from_str(p).map_err(|e| corrupt("progress", e))?;
                if status != Status::Running || p.phase == Phase::Queued {
                    p.phase = implied;
                }
                p
            }
            None => JobProgress::at(implied),
        };
        Ok(JobRecord {
            status,
            progress,
            error: match &self.error {
                Some(e) => Some(serde_json::from_str(e).map_err(|e| corrupt("error", e))?),
                None => None,
            },
            created_at: rfc3339(self.created_at),
            started_at: self.started_at.map(rfc3339),
            finished_at: self.finished_at.map(rfc3339),
            updated_at: rfc3339(self.updated_at),
            id: self.id,
            tenant: self.tenant,
            name: self.name,
            kind: crate::domain::JobKind::parse(&self.kind)
                .ok_or_else(|| StoreError::Corrupt(format!("kind '{}'", self.kind)))?,
            attempt: self.attempt,
            cancel_requested: self.cancel_requested,
        })
    }
}

/// One page of `GET /v1/jobs` from `limit + 1` rows: the records and the next cursor.
pub(crate) fn page(rows: Vec<JobRow>, limit: usize) -> StoreResult<Page> {
    let more = rows.len() > limit;
    let mut next = None;
    let mut out = Vec::with_capacity(rows.len().min(limit));
    for row in rows.into_iter().take(limit) {
        next = Some((row.created_at, row.id.clone()));
        out.push(row.into_record()?);
    }
    Ok((out, if more { next } else { None }))
}
