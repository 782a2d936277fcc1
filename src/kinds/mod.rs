//! Job kinds as handlers: each kind checks its own rules on a validated document and runs
//! it to a result document, reporting progress and stopping when cancelled. The queue
//! and the HTTP layer go through [`accept`], [`load`] and [`handler`] and know nothing
//! of any kind; adding one touches its module and the registration in [`handler`].

mod analyze;
mod balance;
mod mounts;
mod tradeoff;

use crate::domain::{ErrorCode, JobKind, Limits};
use crate::input::{self, JobDocument, Validated, ValidationError};
use crate::pipeline::{Control, RunError};
use crate::report::ResultDocument;
use serde_json::Value;

/// What every kind implements.
pub trait JobHandler: Sync {
    fn kind(&self) -> JobKind;

    /// The kind's own rules, on top of the common validation of every section.
    fn check(&self, job: &AcceptedJob) -> Result<(), ValidationError>;

    /// Runs the job: progress through `control`, and stops with [`Failure::Cancelled`]
    /// once `control` is cancelled.
    fn run(&self, job: &AcceptedJob, control: &Control) -> Result<ResultDocument, Failure>;
}

/// The registry: the handler of each kind.
pub fn handler(kind: JobKind) -> &'static dyn JobHandler {
    match kind {
        JobKind::Balance => &balance::Balance,
        JobKind::Analyze => &analyze::Analyze,
        JobKind::Tradeoff => &tradeoff::Tradeoff,
        JobKind::Mounts => &mounts::Mounts,
    }
}

/// A job that passed every rule: its canonical document (what is stored and run) and
/// the document in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct AcceptedJob {
    pub document: JobDocument,
    pub validated: Validated,
}

impl AcceptedJob {
    pub fn kind(&self) -> JobKind {
        self.validated.kind
    }

    /// Runs it with its kind's handler.
    pub fn run(&self, control: &Control) -> Result<ResultDocument, Failure> {
        handler(self.kind()).run(self, control)
    }
}

/// Why a run ended without a result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Failure {
    #[error("the job was cancelled")]
    Cancelled,
    #[error("{message}")]
    Failed { code: ErrorCode, message: String },
}

impl From<RunError> for Failure {
    fn from(e: RunError) -> Failure {
        if e.is_cancelled() {
            return Failure::Cancelled;
        }
        let code = match e {
            RunError::Solve(_) => ErrorCode::Solver,
            RunError::Vibration(_) => ErrorCode::Analysis,
        };
        Failure::Failed {
            code,
            message: e.to_string(),
        }
    }
}

/// A posted document: the preset merged in, every section validated, the kind's rules
/// checked, and every default resolved into the canonical document.
pub fn accept(value: Value, limits: &Limits) -> Result<AcceptedJob, ValidationError> {
    let merged = input::resolve(value)?;
    let validated = input::validate(&merged, limits)?;
    let job = AcceptedJob {
        document: input::canonical(&merged, &validated),
        validated,
    };
    handler(job.kind()).check(&job)?;
    Ok(job)
}

/// Whether a stored document is canonical (stored by this version: it names no preset).
pub fn is_canonical(stored: &str) -> bool {
    input::parse_json(stored).is_ok_and(|v| v.get("preset").is_none())
}

/// A stored document back to a job. Canonical documents are only deserialised and
/// converted to SI; a document stored before documents were canonical (it may name a
/// preset) goes through [`accept`] as when it was posted.
pub fn load(stored: &str, limits: &Limits) -> Result<AcceptedJob, ValidationError> {
    let value = input::parse_json(stored)?;
    if value.get("preset").is_some() {
        return accept(value, limits);
    }
    let document: JobDocument = serde_json::from_value(value)
        .map_err(|e| ValidationError::single("", format!("the stored document: {e}")))?;
    let validated = input::validate(&document, limits)?;
    let job = AcceptedJob {
        document,
        validated,
    };
    handler(job.kind()).check(&job)?;
    Ok(job)
}

/// Parses JSON text and accepts it (`dcr run`).
pub fn accept_text(text: &str, limits: &Limits) -> Result<AcceptedJob, ValidationError> {
    accept(input::parse_json(text)?, limits)
}
