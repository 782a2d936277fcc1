//! The force–moment front of a job's counterweights over one profile: certified by the
//! ε-constraint method over the masses ([`crate::balancing::front`]), or with placement
//! variables the best designs the seeded solvers find for each ε, each with the
//! Lagrangian bound of the convex relaxation.

use crate::balancing::front::{CERTIFIED_GAP, FrontError, trace_front};
use crate::balancing::placement::{Design, DesignSpace, PlacedObjective, polish};
use crate::balancing::relaxation::{RelaxedSet, relaxation_bound};
use crate::balancing::solvers::{Cost, MAX_VARIABLES};
use crate::balancing::{Bounds, Control, Objective, Progress, SolveError, certified_optimum};
use crate::domain::{BalanceSettings, Job, Metric, Normalize, ObjectiveSettings, TradeoffSettings};
use crate::mechanism::ProfileEvaluation;

/// One point of the front, in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct TradeoffPoint {
    pub design: Design,
    /// F̄ (N) and T̄ (N·m) of the design.
    pub force: f64,
    pub moment: f64,
    /// The constraint F̄ ≤ ε it was found under (N).
    pub epsilon: f64,
    /// A lower bound on min{T̄ : F̄ ≤ ε} (N·m).
    pub lower_bound: f64,
    /// Within [`CERTIFIED_GAP`] of the constrained optimum (masses only).
    pub certified: bool,
}

/// A design of the 0.5/0.5 objective, for reference on the front.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightedOptimum {
    pub force_weight: f64,
    pub moment_weight: f64,
    pub masses: Vec<f64>,
    /// F̄ (N) and T̄ (N·m) there.
    pub force: f64,
    pub moment: f64,
}

/// The front and its references.
#[derive(Debug, Clone, PartialEq)]
pub struct TradeoffOutcome {
    pub settings: TradeoffSettings,
    /// F̄ (N) and T̄ (N·m) without counterweights.
    pub unbalanced: [f64; 2],
    /// Sorted by ascending force.
    pub points: Vec<TradeoffPoint>,
    /// The single-objective optima, certified over the masses (min F̄ in N, min T̄ in
    /// N·m), or with placement variables the best the solvers found.
    pub least_force: f64,
    pub least_moment: f64,
    /// With placement variables: whether the front is the solvers' (no certificate).
    pub placement: bool,
    /// The certified optimum of the paper's 0.5/0.5 objective (masses only).
    pub weighted: Option<WeightedOptimum>,
}

fn objective(eval: &ProfileEvaluation, metric: Metric, weights: [f64; 2]) -> Objective {
    Objective::new(
        eval,
        &ObjectiveSettings {
            metric,
            normalize: Normalize::Unbalanced,
            force_weight: weights[0],
            moment_weight: weights[1],
        },
    )
}

fn report(control: &Control, done: usize, points: usize, best: f64, masses: &[f64]) {
    if let Some(p) = &control.progress {
        p(&Progress {
            iteration: done as u64,
            max_iters: points as u64,
            evaluations: done as u64,
            best_objective: best,
            best_masses: masses.to_vec(),
        });
    }
}

/// The design of `masses` with every counterweight at its document placement.
pub(crate) fn fixed_design(job: &Job, masses: &[f64]) -> Design {
    Design {
        masses: masses.to_vec(),
        radii: job
            .counterweights
            .iter()
            .map(|c| c.placement.radius)
            .collect(),
        angles: job
            .counterweights
            .iter()
            .map(|c| c.placement.angle)
            .collect(),
    }
}

/// Traces the front of `job` over `eval` (the profile of `settings.mode`).
pub fn tradeoff(
    job: &Job,
    eval: &ProfileEvaluation,
    settings: &TradeoffSettings,
    solver: &BalanceSettings,
    control: &Control,
) -> Result<TradeoffOutcome, SolveError> {
    if eval.decomposition.layout().has_free_placement() {
        return placement_front(job, eval, settings, solver, control);
    }
    let metric = settings.metric;
    let bounds = Bounds {
        lower: job.counterweights.iter().map(|c| c.min).collect(),
        upper: job.counterweights.iter().map(|c| c.max).collect(),
    };
    let initial: Vec<f64> = job.counterweights.iter().map(|c| c.initial).collect();
    let front = trace_front(
        eval,
        metric,
        &bounds,
        &initial,
        settings.points,
        control,
        |done| report(control, done, settings.points, done as f64, &initial),
    )
    .map_err(|e| match e {
        FrontError::Cancelled => SolveError::Cancelled,
        FrontError::Degenerate(why) => SolveError::Solver(why),
    })?;
    let [f0, t0] = front.unbalanced;
    let single = |weights: [f64; 2]| {
        let o = objective(eval, metric, weights);
        certified_optimum(&o, &bounds, &initial)
    };
    let least_force = single([1.0, 0.0]).value * f0;
    let least_moment = single([0.0, 1.0]).value * t0;
    let half = single([0.5, 0.5]);
    let terms = objective(eval, metric, [0.5, 0.5]).terms(&half.masses);
    let points = front
        .points
        .iter()
        .map(|p| TradeoffPoint {
            design: fixed_design(job, &p.masses),
            force: p.force * f0,
            moment: p.moment * t0,
            epsilon: p.epsilon * f0,
            lower_bound: p.moment_lower_bound * t0,
            certified: p.gap() <= CERTIFIED_GAP,
        })
        .collect();
    Ok(TradeoffOutcome {
        settings: *settings,
        unbalanced: front.unbalanced,
        points,
        least_force,
        least_moment,
        placement: false,
        weighted: Some(WeightedOptimum {
            force_weight: 0.5,
            moment_weight: 0.5,
            masses: half.masses,
            force: terms[0],
            moment: terms[1],
        }),
    })
}

/// T̄/T̄₀ + ρ·max(0, F̄/F̄₀ − ε) over the design variables: an exact penalty of the
/// ε-constraint for ρ above its multiplier.
struct Penalised<'a> {
    terms: &'a Objective,
    space: &'a DesignSpace,
    unbalanced: [f64; 2],
    epsilon: f64,
}

const PENALTY: f64 = 1e3;

impl Cost for Penalised<'_> {
    fn value(&self, x: &[f64]) -> f64 {
        let mut buffer = [0.0; 4 * MAX_VARIABLES];
        let q = &mut buffer[..self.space.layout().columns];
        self.space.fill(x, q);
        let [f, t] = self.terms.terms(q);
        let (f, t) = (f / self.unbalanced[0], t / self.unbalanced[1]);
        t + PENALTY * (f - self.epsilon).max(0.0)
    }
}

/// Multipliers tried for the Lagrangian bound of a placement point (ratio space).
const MULTIPLIERS: [f64; 8] = [0.0, 0.01, 0.1, 0.3, 1.0, 3.0, 10.0, 100.0];
/// Frank–Wolfe steps per multiplier.
const BOUND_STEPS: usize = 150;

/// With placement variables: per ε the seeded solvers on the penalised problem, and the
/// best over a few multipliers λ of min_C (T̄ + λ·F̄) − λ·ε over the relaxation C.
fn placement_front(
    job: &Job,
    eval: &ProfileEvaluation,
    settings: &TradeoffSettings,
    solver: &BalanceSettings,
    control: &Control,
) -> Result<TradeoffOutcome, SolveError> {
    let metric = settings.metric;
    let space = DesignSpace::new(&job.counterweights, eval.decomposition.layout());
    let set = RelaxedSet::new(&job.counterweights, space.layout());
    let terms = objective(eval, metric, [1.0, 1.0]);
    let unbalanced = terms.references;
    let ratios = |x: &[f64]| {
        let t = terms.terms(&space.coefficients(x));
        [t[0] / unbalanced[0], t[1] / unbalanced[1]]
    };
    let run = |cost: &dyn Cost| -> Result<Vec<f64>, SolveError> {
        Ok(
            crate::pipeline::balance::solve_multistart(cost, &space, solver, control)?
                .0
                .masses,
        )
    };
    let by_weights = |w: [f64; 2]| -> Result<Vec<f64>, SolveError> {
        let o = objective(eval, metric, w);
        let x = run(&PlacedObjective {
            objective: &o,
            space: &space,
        })?;
        Ok(polish(&o, &space, &x))
    };
    // Each end the best of its objective and, among those, of the other: a norm's large
    // weight is an exact penalty, a tiny weight a tie-break.
    let least_force_x = by_weights([PENALTY, 1.0])?;
    let least_moment_x = by_weights([1e-6, 1.0])?;
    let f_lo = ratios(&least_force_x)[0];
    let f_hi = ratios(&least_moment_x)[0].max(f_lo);
    let n = settings.points;
    let mut points = Vec::with_capacity(n);
    for i in 0..n {
        if control.is_cancelled() {
            return Err(SolveError::Cancelled);
        }
        let epsilon = f_lo + (f_hi - f_lo) * i as f64 / (n - 1) as f64;
        let x = if i == 0 {
            least_force_x.clone()
        } else if i + 1 == n {
            least_moment_x.clone()
        } else {
            run(&Penalised {
                terms: &terms,
                space: &space,
                unbalanced,
                epsilon,
            })?
        };
        let [f, t] = ratios(&x);
        let q = space.coefficients(&x);
        let bound = MULTIPLIERS
            .iter()
            .map(|&lambda| {
                let o = objective(eval, metric, [lambda, 1.0]);
                // The objective's terms are divided by the unbalanced values: λ·F/F₀ + T/T₀.
                relaxation_bound(&o, &set, &q, BOUND_STEPS).lower_bound - lambda * epsilon
            })
            .fold(f64::MIN, f64::max)
            .min(t);
        points.push(TradeoffPoint {
            design: space.design(&x),
            force: f * unbalanced[0],
            moment: t * unbalanced[1],
            epsilon: epsilon * unbalanced[0],
            lower_bound: bound * unbalanced[1],
            certified: false,
        });
        report(control, i + 1, n, t, &x);
    }
    points.sort_by(|a, b| a.force.total_cmp(&b.force));
    Ok(TradeoffOutcome {
        settings: *settings,
        unbalanced,
        least_force: f_lo * unbalanced[0],
        least_moment: ratios(&least_moment_x)[1] * unbalanced[1],
        points,
        placement: true,
        weighted: None,
    })
}
