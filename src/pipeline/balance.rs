//! One optimisation of the counterweight masses over one evaluation profile:
//! the argmin solver, and the certified optimum it is measured against.

use crate::balancing::{self, Bounds, Certified, Control, Objective, SolveError, SolverReport};
use crate::domain::{BalanceSettings, Job, Profile};
use crate::mechanism::ProfileEvaluation;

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
}

impl Optimisation {
    /// The optimised masses (kg), one per counterweight.
    pub fn masses(&self) -> &[f64] {
        &self.solver.masses
    }

    /// The solver's relative distance to the certified optimum. An objective that
    /// balances to zero has no relative scale: its gap is relative to the unbalanced
    /// value instead.
    pub fn gap(&self) -> f64 {
        let denominator = if self.certified.value > 1e-12 * self.unbalanced {
            self.certified.value
        } else {
            self.unbalanced.max(f64::MIN_POSITIVE)
        };
        (self.optimized - self.certified.value) / denominator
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
    let bounds = Bounds {
        lower: job.counterweights.iter().map(|c| c.min).collect(),
        upper: job.counterweights.iter().map(|c| c.max).collect(),
    };
    let initial: Vec<f64> = job.counterweights.iter().map(|c| c.initial).collect();
    let solver = balancing::solve(
        &objective,
        &bounds,
        &initial,
        settings.solver,
        &settings.budget,
        control,
    )?;
    let certified = balancing::certified_optimum(&objective, &bounds, &initial);
    Ok(Optimisation {
        mode,
        unbalanced: objective.value(&vec![0.0; initial.len()]),
        initial: objective.value(&initial),
        optimized: objective.value(&solver.masses),
        references: objective.references,
        certified,
        solver,
    })
}
