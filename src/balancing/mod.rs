//! Counterweight optimisation: the objective, the argmin solvers, and the
//! certified optimum they are measured against.

pub mod ablation;
pub mod certify;
pub mod front;
pub mod objective;
pub mod placement;
pub mod relaxation;
pub mod solvers;

pub use certify::{Bounds, Certified, certified_optimum};
pub use objective::Objective;
pub use solvers::{Control, Cost, Progress, SolveError, SolverReport, solve, solve_toward};
