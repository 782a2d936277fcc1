//! Mount design and identification: the block's mounts as design variables (numeric
//! fields set by a point, with ties), the objective's terms on a design (kinetic-energy
//! decoupling, frequency windows, distance from the excitation orders, the force the
//! mounts transmit, a match to measured frequencies, static deflection), and their
//! optimisation with the balancing solvers. SI throughout.
//!
//! - [`space`]: a point of the design space to mounts, and their K and C;
//! - [`terms`]: the modes and energy table of a design, and each term;
//! - [`harmonic`]: the transmitted forces in the periodic steady state, through the FRF;
//! - [`optimise`]: the terms as a cost on the unit box, solved and described.

pub mod harmonic;
pub mod optimise;
pub mod space;
pub mod terms;

pub use harmonic::Harmonics;
pub use optimise::{DesignOutcome, INFEASIBLE, MountOptimisation, describe, optimise_mounts};
pub use space::{DesignSpace, rotation, stiffness_damping};
pub use terms::{DesignMode, Evaluator, TermValues, design_modes};
