//! Runs a validated job to its result document.

use crate::balancing::{self, Bounds, Control, Objective, SolveError};
use crate::evaluation::{Evaluations, PerProfile, ProfileEvaluation};
use crate::model::{Job, JobKind, ModeDto};
use crate::report::{
    self, BalanceSection, ComparisonRow, CounterweightBounds, CounterweightMass, ObjectiveReport,
    ProfileInfo, ResultDocument,
};
use std::collections::BTreeMap;

/// An optimisation over one mode's profile and what it is checked against.
struct Optimised {
    masses: Vec<f64>,
    section: BalanceSection,
}

fn optimise(
    job: &Job,
    eval: &ProfileEvaluation,
    mode: ModeDto,
    control: &Control,
) -> Result<Optimised, SolveError> {
    let settings = &job.balance;
    let objective = Objective::new(eval, settings);
    let bounds = Bounds {
        lower: job.counterweights.iter().map(|c| c.min).collect(),
        upper: job.counterweights.iter().map(|c| c.max).collect(),
    };
    let initial: Vec<f64> = job.counterweights.iter().map(|c| c.initial).collect();
    let solver = balancing::solve(&objective, &bounds, &initial, settings, control)?;
    let certified = balancing::certified_optimum(&objective, &bounds, &initial);
    let unbalanced = objective.value(&vec![0.0; initial.len()]);
    let optimized = objective.value(&solver.masses);
    // Relative to the optimum; an objective that balances to zero has no relative scale,
    // so its gap is taken relative to the unbalanced value instead.
    let denominator = if certified.value > 1e-12 * unbalanced {
        certified.value
    } else {
        unbalanced.max(f64::MIN_POSITIVE)
    };
    let section = BalanceSection {
        mode,
        counterweights: job
            .counterweights
            .iter()
            .zip(&solver.masses)
            .zip(&certified.masses)
            .map(|((c, m), cert)| CounterweightBounds {
                name: c.name.clone(),
                min_kg: c.min,
                initial_kg: c.initial,
                max_kg: c.max,
                optimized_kg: *m,
                certified_kg: *cert,
            })
            .collect(),
        objective: ObjectiveReport {
            metric: settings.metric,
            normalize: settings.normalize,
            force_weight: settings.force_weight,
            moment_weight: settings.moment_weight,
            force_reference: objective.references[0],
            moment_reference: objective.references[1],
            unbalanced,
            initial: objective.value(&initial),
            optimized,
            certified_optimum: certified.value,
            lower_bound: certified.lower_bound,
            gap: (optimized - certified.value) / denominator,
            certificate_iterations: certified.iterations,
        },
        solver,
    };
    Ok(Optimised {
        masses: section.solver.masses.clone(),
        section,
    })
}

fn eval_of(evals: &Evaluations, mode: ModeDto) -> &ProfileEvaluation {
    match mode {
        ModeDto::Vs => &evals.vs,
        ModeDto::Cs => &evals.cs,
    }
}

/// Why a run produced no result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Solve(#[from] SolveError),
    #[error("vibration analysis failed: {0}")]
    Vibration(#[from] crate::vibration::VibrationError),
}

impl RunError {
    pub fn is_cancelled(&self) -> bool {
        matches!(self, RunError::Solve(SolveError::Cancelled))
    }
}

/// `analyze` evaluates the given masses; `balance` optimises them first (and with
/// `compare` in the other mode too); then the switched-on vibration analyses. Stops
/// early with `SolveError::Cancelled` when `control` is cancelled.
pub fn run(job: &Job, control: &Control) -> Result<ResultDocument, RunError> {
    let evals = Evaluations::new(job);
    let mut cs_masses = None;
    let (masses, balance, comparison) = match job.kind {
        JobKind::Analyze => (
            job.counterweights
                .iter()
                .map(|c| c.mass)
                .collect::<Vec<f64>>(),
            None,
            None,
        ),
        JobKind::Balance => {
            let mode = job.balance.mode;
            let main = optimise(job, eval_of(&evals, mode), mode, control)?;
            let comparison = if job.balance.compare {
                let other_mode = match mode {
                    ModeDto::Vs => ModeDto::Cs,
                    ModeDto::Cs => ModeDto::Vs,
                };
                let other = optimise(job, eval_of(&evals, other_mode), other_mode, control)?;
                let (vs, cs) = match mode {
                    ModeDto::Vs => (&main, &other),
                    ModeDto::Cs => (&other, &main),
                };
                cs_masses = Some(cs.masses.clone());
                Some(comparison(&evals, vs, cs))
            } else {
                None
            };
            (main.masses.clone(), Some(main.section), comparison)
        }
    };
    if control.is_cancelled() {
        return Err(SolveError::Cancelled.into());
    }
    let vibration = crate::analysis::analyse(job, &masses, cs_masses.as_deref())?;
    Ok(ResultDocument {
        kind: job.kind,
        counterweights: job
            .counterweights
            .iter()
            .zip(&masses)
            .map(|(c, m)| CounterweightMass {
                name: c.name.clone(),
                mass_kg: *m,
            })
            .collect(),
        profiles: evals.map(ProfileInfo::of),
        rms: evals.map(|e| report::rms_table(&e.unbalanced(), &e.rms(&masses))),
        traces: evals.map(|e| report::traces(e, &masses, job.max_points)),
        balance,
        comparison,
        vibration,
    })
}

/// Table 3: per evaluation profile and component, the RMS with the CS-optimised and
/// the VS-optimised masses and Diff % = (CS − VS)/CS·100 (paper eq. 32).
fn comparison(evals: &Evaluations, vs: &Optimised, cs: &Optimised) -> report::Comparison {
    let table = |e: &ProfileEvaluation| -> BTreeMap<&'static str, ComparisonRow> {
        report::paired_rows(
            &e.rms(&cs.masses),
            &e.rms(&vs.masses),
            |cs_optimized, vs_optimized, diff_pct| ComparisonRow {
                cs_optimized,
                vs_optimized,
                diff_pct,
            },
        )
    };
    report::Comparison {
        vs: table(&evals.vs),
        cs: table(&evals.cs),
        balance: PerProfile {
            vs: vs.section.clone(),
            cs: cs.section.clone(),
        },
    }
}
