//! The design optimisation: the weighted terms as a [`Cost`] for the balancing solvers
//! (particle swarm polished by Nelder–Mead, or Nelder–Mead), on the unit box.
//!
//! The solvers see each variable scaled to [0, 1] (v = min + u·(max − min)): stiffnesses
//! in N/m and positions in m differ by six orders of magnitude, and the swarm's
//! velocities and the polish's first simplex are sized by the box. Every evaluation
//! re-assembles K and C and solves the eigenproblem; nothing is cached between points.

use super::harmonic::Harmonics;
use super::space::{DesignSpace, stiffness_damping};
use super::terms::{DesignMode, Evaluator, TermValues, design_modes, static_deflections};
use crate::balancing::{self, Bounds, Control, Cost, SolveError, SolverReport};
use crate::domain::{Mount, MountDesign};
use nalgebra::Vector3;

/// The cost of a design that does not hold the block (a free rigid-body mode, a
/// singular K): finite, as the solvers need, and far above any design that does.
pub const INFEASIBLE: f64 = 1e12;

/// One design and everything the result reports about it, in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignOutcome {
    /// The variables' values (SI).
    pub point: Vec<f64>,
    pub mounts: Vec<Mount>,
    /// Every mount's Euler angles [rx, ry, rz] (rad).
    pub angles: Vec<[f64; 3]>,
    /// None when the design does not hold the block.
    pub modes: Option<Vec<DesignMode>>,
    /// Each mount's deflection under the block's weight (m).
    pub static_deflection: Option<Vec<Vector3<f64>>>,
    /// Each mount's steady-state RMS transmitted force (N).
    pub transmitted_force: Option<Vec<f64>>,
    pub terms: Option<TermValues>,
    /// Σ weight·term, or [`INFEASIBLE`].
    pub objective: f64,
}

/// The optimisation's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct MountOptimisation {
    pub initial: DesignOutcome,
    pub optimized: DesignOutcome,
    /// The solver's report; its best point is in unit-box coordinates.
    pub solver: SolverReport,
}

/// The objective on the unit box.
struct DesignCost<'a> {
    evaluator: Evaluator<'a>,
}

impl DesignCost<'_> {
    fn point(&self, unit: &[f64]) -> Vec<f64> {
        self.evaluator
            .space
            .variables
            .iter()
            .zip(unit)
            .map(|(v, u)| (v.min + u * (v.max - v.min)).clamp(v.min, v.max))
            .collect()
    }
}

impl Cost for DesignCost<'_> {
    fn value(&self, unit: &[f64]) -> f64 {
        let point = self.point(unit);
        objective(&self.evaluator, &point)
    }
}

fn objective(evaluator: &Evaluator, point: &[f64]) -> f64 {
    evaluator
        .terms_at(point)
        .map(|t| t.total(evaluator.terms))
        .filter(|v| v.is_finite())
        .unwrap_or(INFEASIBLE)
}

/// Everything about the design at `point`: modes, static deflection under `gravity`,
/// transmitted forces through `harmonics`, the terms and the objective.
pub fn describe(
    evaluator: &Evaluator,
    harmonics: &Harmonics,
    gravity: [f64; 3],
    point: &[f64],
) -> DesignOutcome {
    let space = evaluator.space;
    let mounts = space.mounts(point);
    let (k, c) = stiffness_damping(&mounts);
    let modes = design_modes(&evaluator.m, &k);
    let held = modes.is_some();
    DesignOutcome {
        point: point.to_vec(),
        angles: space.angles(point),
        static_deflection: held
            .then(|| static_deflections(&k, space.block.mass, gravity, &mounts))
            .flatten(),
        transmitted_force: held
            .then(|| harmonics.mount_force_rms(&evaluator.m, &k, &c, &mounts))
            .flatten(),
        modes,
        terms: evaluator.terms_at(point),
        objective: objective(evaluator, point),
        mounts,
    }
}

/// Optimises `design` over `space`. `harmonics` are the excitation's at the design's
/// transmitted-force speed (the term's, else the report speed).
pub fn optimise_mounts(
    space: &DesignSpace,
    design: &MountDesign,
    harmonics: &Harmonics,
    control: &Control,
) -> Result<MountOptimisation, SolveError> {
    let evaluator = Evaluator::new(space, &design.terms, Some(harmonics));
    let initial_point = space.initial();
    let initial = describe(&evaluator, harmonics, design.report_gravity, &initial_point);
    let unit_start: Vec<f64> = space
        .variables
        .iter()
        .map(|v| {
            if v.max > v.min {
                ((v.initial - v.min) / (v.max - v.min)).clamp(0.0, 1.0)
            } else {
                0.0
            }
        })
        .collect();
    let bounds = Bounds {
        lower: space.variables.iter().map(|_| 0.0).collect(),
        upper: space
            .variables
            .iter()
            .map(|v| if v.max > v.min { 1.0 } else { 0.0 })
            .collect(),
    };
    let cost = DesignCost { evaluator };
    let solver = balancing::solve(
        &cost,
        &bounds,
        &unit_start,
        design.solver,
        &design.budget,
        control,
    )?;
    let best = cost.point(&solver.masses);
    // The solver's best may be its start, whose unit-box round trip can move the last
    // bit: the initial point itself is reported then.
    let best = if solver.objective >= initial.objective {
        initial_point
    } else {
        best
    };
    let optimized = describe(&cost.evaluator, harmonics, design.report_gravity, &best);
    tracing::debug!(
        initial = initial.objective,
        optimized = optimized.objective,
        iterations = solver.iterations,
        "mount design optimised"
    );
    Ok(MountOptimisation {
        initial,
        optimized,
        solver,
    })
}
