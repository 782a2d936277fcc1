//! Errors of the vibration kernels. Each names the rejected value.

use crate::domain::Dof;
use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum VibrationError {
    #[error("the block has no mounts; at least one is needed")]
    NoMounts,
    #[error("{name} is not finite")]
    NonFinite { name: String },
    #[error("{name} = {value} must not be negative")]
    Negative { name: String, value: f64 },
    #[error("{name} is not symmetric (largest asymmetry {asymmetry})")]
    NotSymmetric { name: &'static str, asymmetry: f64 },
    /// M must be symmetric positive definite: m > 0 and a positive definite inertia tensor.
    #[error(
        "the mass matrix M is singular or indefinite: smallest eigenvalue {min_eigenvalue} \
         (kg or kg·m²) along {dof}"
    )]
    MassNotPositiveDefinite { min_eigenvalue: f64, dof: Dof },
    /// K must be positive semi-definite; a negative generalised eigenvalue means an
    /// unstable (negative-stiffness) direction.
    #[error(
        "the stiffness matrix K is indefinite: smallest ω² = {min_omega_sq} 1/s², mostly {dof}"
    )]
    IndefiniteStiffness { min_omega_sq: f64, dof: Dof },
    /// K φ = 0 for some φ ≠ 0: the mounts let the block move freely. `dof` is the degree of
    /// freedom holding most of the kinetic energy of the first such mode.
    #[error(
        "the mounts leave {count} rigid-body mode(s) free; the first moves mostly in {dof} \
         (shape {shape:?})"
    )]
    RigidBodyModeFree {
        count: usize,
        dof: Dof,
        shape: [f64; 6],
    },
    #[error("the symmetric eigen solver did not converge within {max_iter} iterations")]
    EigenNotConverged { max_iter: usize },
    #[error("{name} = {value} is invalid: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error("excitation sample {index} is not finite")]
    NonFiniteExcitation { index: usize },
    #[error("the dynamic stiffness K − ω²M + iωC is singular at ω = {omega} rad/s")]
    SingularDynamicStiffness { omega: f64 },
}
