//! The job resource and its state machine.
//!
//! queued ──claim──▶ running ──complete──▶ succeeded
//!   │                 │ ├──fail──────────▶ failed
//!   │                 │ ├──cancelled─────▶ cancelled
//!   │                 │ └──lease expired / released──▶ queued (next attempt)
//!   └──cancel──▶ cancelled
//!
//! Only the holder of a running job's lease moves it on, and every such move is fenced on
//! the attempt it claimed: a stale worker changes nothing.

use crate::domain::{ErrorCode, JobKind};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    Queued,
    Running,
    Succeeded,
    Failed,
    Cancelled,
}

impl Status {
    pub const ALL: [Status; 5] = [
        Status::Queued,
        Status::Running,
        Status::Succeeded,
        Status::Failed,
        Status::Cancelled,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            Status::Queued => "queued",
            Status::Running => "running",
            Status::Succeeded => "succeeded",
            Status::Failed => "failed",
            Status::Cancelled => "cancelled",
        }
    }

    pub fn parse(s: &str) -> Option<Status> {
        Status::ALL.into_iter().find(|x| x.as_str() == s)
    }

    pub fn is_finished(self) -> bool {
        matches!(self, Status::Succeeded | Status::Failed | Status::Cancelled)
    }
}

/// Where a job is in its life, as its progress shows it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// Waiting for a worker.
    #[default]
    Queued,
    /// Claimed; no progress reported yet.
    Running,
    /// A solver is iterating.
    Optimise,
    Done,
    Failed,
    Cancelled,
}

/// Progress of a running job, as last reported by its worker.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct JobProgress {
    /// Fraction of the iteration budget used, 0…1 (1 when finished).
    pub fraction: f64,
    pub iteration: u64,
    pub max_iters: u64,
    pub evaluations: u64,
    /// Best objective so far (null before the first iteration).
    pub best_objective: Option<f64>,
    pub phase: Phase,
}

impl JobProgress {
    /// A job's progress in `phase` with nothing counted.
    pub fn at(phase: Phase) -> JobProgress {
        JobProgress {
            phase,
            ..JobProgress::default()
        }
    }
}

/// Why a job failed, kept with it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct JobError {
    pub code: ErrorCode,
    pub message: String,
}

/// A stored job, as the API shows it (the document and result are fetched apart).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct JobRecord {
    pub id: String,
    pub kind: JobKind,
    pub status: Status,
    /// Claims so far; a job rescued after a crash runs as attempt 2.
    pub attempt: i64,
    pub progress: JobProgress,
    pub error: Option<JobError>,
    pub created_at: String,
    pub started_at: Option<String>,
    pub finished_at: Option<String>,
    pub updated_at: String,
    /// Set when a cancel was requested while running; the worker stops at its next
    /// iteration.
    pub cancel_requested: bool,
    /// The name its document gave it, if any (`GET /v1/jobs?q=` searches it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub name: Option<String>,
    #[serde(skip)]
    pub tenant: String,
}

/// A job to store: validated before it is accepted.
#[derive(Debug, Clone, PartialEq)]
pub struct NewJob {
    pub id: String,
    pub tenant: String,
    pub kind: JobKind,
    /// The canonical job document, to run from.
    pub document: String,
    pub idempotency_key: Option<String>,
    /// SHA-256 of the request body, to tell a replay from a different request.
    pub request_hash: String,
    /// The document's `name`, stored apart so the list can search it.
    pub name: Option<String>,
}

/// A job claimed by a worker: its document and the attempt every update is fenced on.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    pub id: String,
    pub attempt: i64,
    pub document: String,
}

/// What `insert` did.
#[derive(Debug, Clone, PartialEq)]
pub enum Inserted {
    Created(JobRecord),
    /// The same idempotency key with the same body: the job it created before.
    Replayed(JobRecord),
    /// The same key with a different body.
    KeyConflict,
    /// Not stored: the queue already holds this many jobs, its limit.
    QueueFull(i64),
}

/// What a heartbeat learned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Heartbeat {
    Held,
    /// The lease is still ours but a cancel was requested.
    CancelRequested,
    /// The job was reclaimed or finished by someone else: stop, write nothing.
    Lost,
}

/// Filter and page of `GET /v1/jobs`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ListQuery {
    pub tenant: String,
    pub status: Option<Status>,
    pub kind: Option<JobKind>,
    /// Only jobs whose name contains this text, ignoring ASCII case.
    pub name_contains: Option<String>,
    /// Jobs created strictly before this cursor (from the previous page).
    pub cursor: Option<(i64, String)>,
    pub limit: usize,
}
