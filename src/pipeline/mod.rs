//! Runs the computations of a job and returns typed SI outcomes: the evaluated profiles,
//! the optimisations and the vibration analyses. Nothing here converts units, names or
//! decimates; [`crate::report`] turns outcomes into the result document.

pub mod analysis;
pub mod balance;
pub mod mounts;
pub mod tradeoff;

pub use crate::balancing::solvers::DEFAULT_POLISH_ITERS;
pub use crate::balancing::{Control, Progress};
pub use analysis::{CaseResponse, ResponseOutcome, VibrationOutcome, analyse, crank_bearing};
pub use balance::{Optimisation, optimise};
pub use mounts::{MountsOutcome, design_mounts};

use crate::balancing::SolveError;
use crate::vibration::VibrationError;

/// Why a run produced no result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Solve(#[from] SolveError),
    #[error("vibration analysis failed: {0}")]
    Vibration(#[from] VibrationError),
}

impl RunError {
    pub fn is_cancelled(&self) -> bool {
        matches!(self, RunError::Solve(SolveError::Cancelled))
    }
}
