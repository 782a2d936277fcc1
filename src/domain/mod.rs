//! The domain: validated SI types of a job ([`model`], [`job`]) and the closed sets every
//! layer shares (this file). Each enum has one spelling on the wire (serde, snake_case
//! unless the paper's symbol is the name) and in the OpenAPI document; no layer matches
//! on their names as strings.

pub mod design;
pub mod job;
pub mod model;

pub use design::*;
pub use job::*;
pub use model::*;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A value per evaluation profile: the VS ramp and the CS profile.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PerProfile<T> {
    pub vs: T,
    pub cs: T,
}

impl<T> PerProfile<T> {
    pub fn map<U>(&self, mut f: impl FnMut(&T) -> U) -> PerProfile<U> {
        PerProfile {
            vs: f(&self.vs),
            cs: f(&self.cs),
        }
    }

    pub fn get(&self, profile: Profile) -> &T {
        match profile {
            Profile::Vs => &self.vs,
            Profile::Cs => &self.cs,
        }
    }
}

/// What a job does (each kind is a handler in `crate::kinds`).
#[derive(
    Debug,
    Clone,
    Copy,
    Default,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum JobKind {
    /// Optimise the counterweights, then analyse the block with them.
    #[default]
    Balance,
    /// Analyse with the given `counterweights[].mass_kg`.
    Analyze,
    /// Trace the force–moment front of the counterweight designs.
    Tradeoff,
    /// Design or identify the mounts (`mounts_design`), then analyse the optimised block.
    Mounts,
}

impl JobKind {
    pub const ALL: [JobKind; 4] = [
        JobKind::Balance,
        JobKind::Analyze,
        JobKind::Tradeoff,
        JobKind::Mounts,
    ];

    /// The wire name (`balance`, …), as stored and filtered on.
    pub fn as_str(self) -> &'static str {
        match self {
            JobKind::Balance => "balance",
            JobKind::Analyze => "analyze",
            JobKind::Tradeoff => "tradeoff",
            JobKind::Mounts => "mounts",
        }
    }

    pub fn parse(name: &str) -> Option<JobKind> {
        JobKind::ALL.into_iter().find(|k| k.as_str() == name)
    }
}

/// An evaluation profile of the shaking wrench: the variable-speed ramp or the constant
/// speed. Also the mode a balance optimises over.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    #[default]
    Vs,
    Cs,
}

impl Profile {
    pub const ALL: [Profile; 2] = [Profile::Vs, Profile::Cs];

    pub fn other(self) -> Profile {
        match self {
            Profile::Vs => Profile::Cs,
            Profile::Cs => Profile::Vs,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Profile::Vs => "vs",
            Profile::Cs => "cs",
        }
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Solver {
    /// argmin's Nelder–Mead on sine-mapped variables, restarted until it stops improving.
    #[default]
    NelderMead,
    /// argmin's particle swarm over the box, seeded; polished by Nelder–Mead by default.
    ParticleSwarm,
}

/// Why a solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// The solver's own convergence test passed (Nelder–Mead: the spread of the simplex's
    /// values fell below the tolerance) and a restart no longer improved.
    Converged,
    /// The best value did not improve by the relative tolerance for 50 iterations (the
    /// particle swarm's convergence test).
    NoImprovement,
    /// The iteration budget was used up.
    MaxIters,
    /// Every variable is fixed (min = max): there was nothing to optimise.
    AllFixed,
    /// The evaluation budget (`max_evaluations`) was used up.
    MaxEvaluations,
}

/// Where the verification's time integration starts (paper §3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum VerificationStart {
    /// From rest, integrated for `settle_s` before the window: the literal procedure,
    /// which on a lightly damped block needs a long settle (≈ 69 s for the preset).
    Rest,
    /// From the periodic steady state of the discretised system, z₀ = (I − Φᴾ)⁻¹ d: still
    /// a pure time-domain result, with no transient left to decay.
    PeriodicSteadyState,
}

/// How the samples of |F(t)| (and |T(t)|) aggregate into F̄ (and T̄).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// sqrt(mean of squares).
    #[default]
    Rms,
    /// Mean of the norms (the paper's eqs. 13 and 17 divided by N).
    Mean,
    /// Largest norm.
    Peak,
}

/// What the objective's terms are divided by.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Normalize {
    /// By F̄ and T̄ of the mechanism without counterweights: f = σ1 + σ2 unbalanced.
    #[default]
    Unbalanced,
    /// Not at all: F̄ in N and T̄ in N·mm, as the paper (the moment term dominates).
    None,
}

/// A row of the shaking-wrench tables: the six components of F_sh and T_sh in the engine
/// frame, then the norms |F| and |T|.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Component {
    Fx,
    Fy,
    Fz,
    Tx,
    Ty,
    Tz,
    /// |F| = sqrt(Fx² + Fy² + Fz²).
    F,
    /// |T|.
    T,
}

impl Component {
    /// All eight rows, in the order of the kernels' arrays.
    pub const ALL: [Component; 8] = [
        Component::Fx,
        Component::Fy,
        Component::Fz,
        Component::Tx,
        Component::Ty,
        Component::Tz,
        Component::F,
        Component::T,
    ];
    /// The six wrench components, in the order of a wrench sample.
    pub const WRENCH: [Component; 6] = [
        Component::Fx,
        Component::Fy,
        Component::Fz,
        Component::Tx,
        Component::Ty,
        Component::Tz,
    ];

    pub fn index(self) -> usize {
        self as usize
    }

    /// A moment (Tx, Ty, Tz, |T|): N·m in the kernels, N·mm in the report.
    pub fn is_moment(self) -> bool {
        matches!(
            self,
            Component::Tx | Component::Ty | Component::Tz | Component::T
        )
    }

    /// The norm row of this component's group: |F| for forces, |T| for moments.
    pub fn norm(self) -> Component {
        if self.is_moment() {
            Component::T
        } else {
            Component::F
        }
    }
}

/// An axis of the engine frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    pub fn index(self) -> usize {
        self as usize
    }
}

/// The driving-point mobility outputs Yx, Yy, Yz (paper Figs. 6–7): velocity at a point
/// per unit force at the same point, along one axis.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
pub enum Output {
    #[default]
    Yx,
    Yy,
    Yz,
}

impl Output {
    pub const ALL: [Output; 3] = [Output::Yx, Output::Yy, Output::Yz];

    pub fn axis(self) -> Axis {
        Axis::ALL[self as usize]
    }

    pub fn of(axis: Axis) -> Output {
        Output::ALL[axis.index()]
    }
}

/// A degree of freedom of the block at its centre of gravity, in the order of the state
/// vector x = [δx, δy, δz, θx, θy, θz].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Dof {
    X,
    Y,
    Z,
    Rx,
    Ry,
    Rz,
}

impl Dof {
    pub const ALL: [Dof; 6] = [Dof::X, Dof::Y, Dof::Z, Dof::Rx, Dof::Ry, Dof::Rz];

    pub fn index(self) -> usize {
        self as usize
    }
}

/// The wire name, for messages.
impl std::fmt::Display for Dof {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Dof::X => "x",
            Dof::Y => "y",
            Dof::Z => "z",
            Dof::Rx => "rx",
            Dof::Ry => "ry",
            Dof::Rz => "rz",
        })
    }
}

/// An excitation case of the block: the mechanism without counterweights, with the
/// job's (given or optimised) masses, or with the CS-optimised masses of a comparison.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, ToSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Case {
    Unbalanced,
    Balanced,
    CsBalanced,
}

/// How a job ended without a result. Stable codes: clients and the queue act on them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum ErrorCode {
    /// The stored document no longer passes validation (a limit was lowered since).
    Invalid,
    /// An optimiser failed.
    Solver,
    /// A vibration analysis failed (e.g. a singular dynamic stiffness).
    Analysis,
    /// The job ran past the server's wall-clock limit.
    Timeout,
    /// Its worker stopped responding on every allowed attempt.
    LeaseExpired,
    /// The computation failed unexpectedly (a defect; the log has the cause).
    Internal,
}

impl ErrorCode {
    /// Whether the queue runs the job again (up to `--max-attempts`) instead of ending it.
    /// Only an unexpected failure is: it may be transient (a thread that could not start,
    /// memory that ran out). The other codes come from deterministic computations or from
    /// the attempts already being used up, and are final.
    pub fn is_retryable(self) -> bool {
        match self {
            ErrorCode::Internal => true,
            ErrorCode::Invalid
            | ErrorCode::Solver
            | ErrorCode::Analysis
            | ErrorCode::Timeout
            | ErrorCode::LeaseExpired => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_round_trip_through_their_wire_names() {
        for k in JobKind::ALL {
            assert_eq!(JobKind::parse(k.as_str()), Some(k));
            assert_eq!(
                serde_json::to_value(k).unwrap(),
                serde_json::Value::String(k.as_str().into())
            );
        }
        assert_eq!(JobKind::parse("bogus"), None);
    }

    #[test]
    fn component_groups_and_indices() {
        for (i, c) in Component::ALL.iter().enumerate() {
            assert_eq!(c.index(), i);
        }
        assert_eq!(Component::Ty.norm(), Component::T);
        assert_eq!(Component::Fz.norm(), Component::F);
        assert_eq!(Output::Yz.axis(), Axis::Z);
    }
}
