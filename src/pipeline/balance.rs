//! One optimisation of the counterweight masses over one evaluation profile:
//! the argmin solver, and the certified optimum it is measured against.

use crate::balancing::placement::{Design, DesignSpace, PlacedObjective, polish};
use crate::balancing::relaxation::{RelaxedSet, relaxation_bound};
use crate::balancing::{
    self, Bounds, Certified, Control, Cost, Objective, SolveError, SolverReport,
};
use crate::domain::{BalanceSettings, Job, Metric, Profile, Solver};
use crate::mechanism::ProfileEvaluation;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// An optimisation and what it is checked against. Objective values are in the
/// objective's own scale (1 = unbalanced with the default normalisation).
#[derive(Debug, Clone, PartialEq)]
pub struct Optimisation {
    pub mode: Profile,
    /// f at μ = 0, at the initial masses and at the solver's optimum.
    pub unbalanced: f64,
    pub initial: f64,
    pub optimized: f64,
    /// F_ref (N) and T_ref (N·m) the terms were divided by.
    pub references: [f64; 2],
    pub certified: Certified,
    pub solver: SolverReport,
    /// The optimised design: masses (kg), radii (m) and angles (rad).
    pub design: Design,
    /// The column coefficients of `design` on the profile's decomposition (the masses
    /// themselves when every placement is fixed): what the RMS tables, traces and
    /// responses of the balanced case are evaluated at.
    pub coefficients: Vec<f64>,
    /// With placement variables: the convex relaxation's bound (`certified` then holds
    /// the best design and that bound; there is no certified optimum).
    pub relaxation: Option<Relaxation>,
}

/// What the placement problem was measured against.
#[derive(Debug, Clone, PartialEq)]
pub struct Relaxation {
    /// Frank–Wolfe steps on the relaxation.
    pub iterations: usize,
    /// Solver runs (the document's design, then seeded random starts).
    pub starts: usize,
}

impl Optimisation {
    /// The optimised masses (kg), one per counterweight.
    pub fn masses(&self) -> &[f64] {
        &self.design.masses
    }

    /// The solver's relative distance to the certified optimum. An objective that
    /// balances to zero has no relative scale: its gap is relative to the unbalanced
    /// value instead.
    pub fn gap(&self) -> f64 {
        if self.relaxation.is_some() {
            // No certified optimum: the distance to the relaxation's lower bound.
            let scale = self.optimized.abs().max(1e-12 * self.unbalanced);
            return (self.optimized - self.certified.lower_bound) / scale.max(f64::MIN_POSITIVE);
        }
        (self.optimized - self.certified.value)
            / gap_denominator(self.certified.value, self.unbalanced)
    }
}

/// What the gap is relative to: the certified optimum, or the unbalanced value when the
/// optimum balances to zero (below 1e-12 of it) and has no relative scale.
fn gap_denominator(certified: f64, unbalanced: f64) -> f64 {
    if certified > 1e-12 * unbalanced {
        certified
    } else {
        unbalanced.max(f64::MIN_POSITIVE)
    }
}

/// A solver run that stops more than this gap above the certified optimum resumes
/// ([`balancing::solve_toward`]); the golden preset runs all stop below 2e-8.
pub const RESUME_GAP: f64 = 1e-6;

/// Nelder–Mead starts over placement variables beside the document's design: the
/// problem is not convex there, so a few seeded random starts guard against a local
/// minimum (a particle swarm explores the box itself).
pub const PLACEMENT_STARTS: usize = 4;

/// Frank–Wolfe steps of the relaxation bound: `rms` forms cost O(columns²) per
/// evaluation, `mean` and `peak` one pass over the samples.
fn relaxation_steps(metric: Metric) -> usize {
    match metric {
        Metric::Rms => 400,
        Metric::Mean | Metric::Peak => 20,
    }
}

/// Optimises `job`'s counterweights over `eval` (the profile of `mode`) with `settings`.
pub fn optimise(
    job: &Job,
    settings: &BalanceSettings,
    eval: &ProfileEvaluation,
    mode: Profile,
    control: &Control,
) -> Result<Optimisation, SolveError> {
    let objective = Objective::new(eval, &settings.objective);
    if eval.decomposition.layout().has_free_placement() {
        return optimise_placement(job, settings, eval, mode, control, objective);
    }
    let bounds = Bounds {
        lower: job.counterweights.iter().map(|c| c.min).collect(),
        upper: job.counterweights.iter().map(|c| c.max).collect(),
    };
    let initial: Vec<f64> = job.counterweights.iter().map(|c| c.initial).collect();
    // The certificate first: the solver resumes when it stops more than RESUME_GAP (the
    // report's gap) above it.
    let certified = balancing::certified_optimum(&objective, &bounds, &initial);
    let unbalanced = objective.value(&vec![0.0; initial.len()]);
    let resume_above = certified.value + RESUME_GAP * gap_denominator(certified.value, unbalanced);
    let solver = balancing::solve_toward(
        &objective,
        &bounds,
        &initial,
        settings.solver,
        &settings.budget,
        control,
        Some(resume_above),
    )?;
    let design = super::tradeoff::fixed_design(job, &solver.masses);
    Ok(Optimisation {
        mode,
        unbalanced,
        initial: objective.value(&initial),
        optimized: objective.value(&solver.masses),
        references: objective.references,
        certified,
        coefficients: solver.masses.clone(),
        design,
        solver,
        relaxation: None,
    })
}

/// Over masses, radii and angles: the seeded solvers (multi-start for Nelder–Mead), then
/// the relaxation's lower bound from the best design.
fn optimise_placement(
    job: &Job,
    settings: &BalanceSettings,
    eval: &ProfileEvaluation,
    mode: Profile,
    control: &Control,
    objective: Objective,
) -> Result<Optimisation, SolveError> {
    let space = DesignSpace::new(&job.counterweights, eval.decomposition.layout());
    let cost = PlacedObjective {
        objective: &objective,
        space: &space,
    };
    let (mut solver, starts) = solve_multistart(&cost, &space, settings, control)?;
    // The solvers find the basin, the polish its bottom; the report keeps the solver's
    // counts and gives the polished point.
    let polished = polish(&objective, &space, &solver.masses);
    let polished_value = cost.value(&polished);
    if polished_value < solver.objective {
        solver.masses = polished;
        solver.objective = polished_value;
    }
    let best = &solver.masses;
    let coefficients = space.coefficients(best);
    let optimized = objective.value(&coefficients);
    let set = RelaxedSet::new(&job.counterweights, space.layout());
    let bound = relaxation_bound(
        &objective,
        &set,
        &coefficients,
        relaxation_steps(settings.objective.metric),
    );
    if control.is_cancelled() {
        return Err(SolveError::Cancelled);
    }
    let design = space.design(best);
    tracing::debug!(
        optimized,
        lower_bound = bound.lower_bound,
        relaxed = bound.value,
        steps = bound.iterations,
        "placement relaxation bound"
    );
    Ok(Optimisation {
        mode,
        unbalanced: objective.value(&vec![0.0; coefficients.len()]),
        initial: objective.value(&space.coefficients(space.initial())),
        optimized,
        references: objective.references,
        certified: Certified {
            masses: design.masses.clone(),
            value: optimized,
            lower_bound: bound.lower_bound.min(optimized),
            iterations: bound.iterations,
        },
        design,
        coefficients,
        solver,
        relaxation: Some(Relaxation {
            iterations: bound.iterations,
            starts,
        }),
    })
}

/// The solver from the document's design and, for Nelder–Mead, from
/// [`PLACEMENT_STARTS`] seeded random points of the box; the best run's report with the
/// iterations and evaluations of all. Its `masses` are the design variables x.
pub fn solve_multistart(
    cost: &dyn Cost,
    space: &DesignSpace,
    settings: &BalanceSettings,
    control: &Control,
) -> Result<(SolverReport, usize), SolveError> {
    let bounds = space.bounds();
    let mut best = balancing::solve(
        cost,
        bounds,
        space.initial(),
        settings.solver,
        &settings.budget,
        control,
    )?;
    let mut starts = 1;
    if settings.solver == Solver::NelderMead {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(settings.budget.seed);
        for _ in 0..PLACEMENT_STARTS {
            let start: Vec<f64> = bounds
                .lower
                .iter()
                .zip(&bounds.upper)
                .map(|(lo, hi)| lo + (hi - lo) * rng.random::<f64>())
                .collect();
            let run = balancing::solve(
                cost,
                bounds,
                &start,
                settings.solver,
                &settings.budget,
                control,
            )?;
            starts += 1;
            let (iterations, evaluations, elapsed) = (
                best.iterations + run.iterations,
                best.evaluations + run.evaluations,
                best.elapsed + run.elapsed,
            );
            if run.objective < best.objective {
                best = run;
            }
            best.iterations = iterations;
            best.evaluations = evaluations;
            best.elapsed = elapsed;
        }
    }
    Ok((best, starts))
}
