//! Job kinds as handlers: each kind checks its own rules on a validated document and runs
//! it to a result document, reporting progress and stopping when cancelled. The queue
//! and the HTTP layer go through [`accept`], [`load`] and [`handler`] and know nothing
//! of any kind; adding one touches its module and the registration in [`handler`].

mod analyze;
mod balance;
pub mod estimate;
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

    /// The result document's size (bytes), estimated from the validated job.
    fn estimated_result_bytes(&self, job: &AcceptedJob) -> u64 {
        estimate::result_bytes(job)
    }

    /// The run's peak memory (bytes), estimated from the validated job.
    fn estimated_memory_bytes(&self, job: &AcceptedJob) -> u64 {
        estimate::memory_bytes(job)
    }

    /// Objective evaluations of the run, at most.
    fn estimated_evaluations(&self, job: &AcceptedJob) -> u64 {
        estimate::evaluations(job)
    }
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

    /// What it will cost, as its kind estimates it.
    pub fn cost(&self) -> Cost {
        let h = handler(self.kind());
        Cost {
            result_bytes: h.estimated_result_bytes(self),
            memory_bytes: h.estimated_memory_bytes(self),
            evaluations: h.estimated_evaluations(self),
        }
    }
}

/// A job's estimated cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cost {
    pub result_bytes: u64,
    pub memory_bytes: u64,
    pub evaluations: u64,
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
    check_cost(&job, limits)?;
    Ok(job)
}

/// Refuses a job whose estimated result or memory exceeds the server's caps, naming the
/// fields that drive the estimate.
fn check_cost(job: &AcceptedJob, limits: &Limits) -> Result<(), ValidationError> {
    use crate::input::{Rule, Violation};
    let cost = job.cost();
    let j = &job.validated.job;
    let mut drivers: Vec<&str> = vec!["/max_points"];
    if let Some(frf) = &j.analysis.frf {
        drivers.push("/analysis/frf/points");
        if frf.full_matrix {
            drivers.push("/analysis/frf/full_matrix");
        }
    }
    if j.analysis.response.is_some() {
        drivers.push("/analysis/response/profile");
    }
    if job.validated.balance.compare {
        drivers.push("/balance/compare");
    }
    let mut violations = Vec::new();
    if cost.result_bytes > limits.max_result_bytes {
        violations.push(Violation {
            pointer: drivers[0].into(),
            message: format!(
                "the result document would be about {} MB, over the server's cap of {} MB;                  it grows with {}",
                cost.result_bytes >> 20,
                limits.max_result_bytes >> 20,
                drivers.join(", ")
            ),
            rule: Some(Rule::ResultSizeCap),
        });
    }
    if cost.memory_bytes > limits.memory_budget_bytes {
        violations.push(Violation {
            pointer: "/sample_rate_hz".into(),
            message: format!(
                "the run would need about {} MB of memory, over the server's budget of {} MB;                  it grows with /sample_rate_hz, the profiles' durations, /counterweights and {}",
                cost.memory_bytes >> 20,
                limits.memory_budget_bytes >> 20,
                drivers.join(", ")
            ),
            rule: Some(Rule::MemoryBudget),
        });
    }
    if violations.is_empty() {
        Ok(())
    } else {
        Err(ValidationError { violations })
    }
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
