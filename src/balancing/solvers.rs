//! The gradient-free solvers, through argmin 0.11.
//!
//! - `nelder_mead`: argmin's NelderMead has no bounds, so each free μ_j is the image of
//!   an unbounded x_j under μ = lo + (hi − lo)(1 + sin x)/2, a smooth surjection onto the
//!   box. Its simplex collapses on flat stretches, so it is restarted from its best point
//!   with a fresh simplex until a restart no longer improves by the tolerance.
//! - `particle_swarm`: argmin's ParticleSwarm on the box with a Xoshiro256++ generator
//!   seeded from the job, so a job reruns bit for bit. It stops at `max_iters`, or when
//!   the best value has not improved by the relative tolerance for 50 iterations
//!   (`tolerance: 0` turns that test off). A
//!   swarm finds the basin but not the bottom of a kinked valley (the preset's optimum
//!   has F = 0 exactly, where the objective is not differentiable), so by default
//!   (`polish: true`) its best point is polished by the restarted Nelder–Mead above.
//!
//! Counterweights with min = max are fixed and never shown to a solver. Costs are
//! finite by construction (bounded masses, finite precomputed forms); a non-finite value
//! would still be replaced by a large finite one, as argmin cannot cope with it.
//! An observer records progress each iteration and reports it through a callback; the
//! runs end through argmin's own termination ([`Stoppable`]): cancellation and the
//! swarm's no-improvement test are termination criteria, not observer errors.

use super::certify::Bounds;
use super::objective::Objective;

use crate::domain::{Solver, SolverBudget, Termination};
use argmin::core::observers::{Observe, ObserverMode};
use argmin::core::{
    CostFunction, Error, Executor, KV, Problem, State, TerminationReason, TerminationStatus,
};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::{Particle, ParticleSwarm};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// A snapshot of a running optimisation.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    pub iteration: u64,
    pub max_iters: u64,
    pub evaluations: u64,
    pub best_objective: f64,
    pub best_masses: Vec<f64>,
}

pub type ProgressFn = Arc<dyn Fn(&Progress) + Send + Sync>;

/// How the caller watches and stops a run.
#[derive(Clone, Default)]
pub struct Control {
    pub cancel: Arc<AtomicBool>,
    pub progress: Option<ProgressFn>,
}

impl Control {
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct HistoryPoint {
    pub iteration: u64,
    pub objective: f64,
}

/// What the solver did (reported as `balance.solver`).
#[derive(Debug, Clone, PartialEq)]
pub struct SolverReport {
    pub method: Solver,
    pub iterations: u64,
    pub evaluations: u64,
    pub termination: Termination,
    /// The particle swarm's seed.
    pub seed: Option<u64>,
    pub restarts: u32,
    /// Of `iterations`, those of the Nelder–Mead polish after a particle swarm and of the
    /// phase [`solve_toward`] adds when a run stopped short of the known optimum.
    pub polish_iterations: u64,
    /// Wall-clock time of the whole solve.
    pub elapsed: std::time::Duration,
    /// Best objective at the iterations where it improved, thinned to ≤ 500 points.
    pub history: Vec<HistoryPoint>,
    /// The best point found and its value.
    pub masses: Vec<f64>,
    pub objective: f64,
}

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SolveError {
    #[error("the optimisation was cancelled")]
    Cancelled,
    #[error("solver failure: {0}")]
    Solver(String),
}

/// Design variables a solve may have (its stack buffers hold this many).
pub const MAX_VARIABLES: usize = 64;

const HISTORY_CAP: usize = 500;
const STALL_ITERS: u64 = 50;
const MAX_RESTARTS: u32 = 20;
/// Nelder–Mead iterations of the polish after a particle swarm.
pub const DEFAULT_POLISH_ITERS: u64 = 2_000;

/// Solver coordinates ↔ full mass vectors.
#[derive(Debug, Clone)]
struct Mapping {
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// Full mass vector with the fixed masses filled in; free slots are overwritten.
    template: Vec<f64>,
    free: Vec<usize>,
    /// Nelder–Mead works on the sine-mapped unbounded variables.
    sine_mapped: bool,
}

impl Mapping {
    fn masses(&self, x: &[f64]) -> Vec<f64> {
        let mut full = vec![0.0; self.template.len()];
        self.fill_masses(x, &mut full);
        full
    }

    /// Full masses of solver point x into `out`: fixed ones from the template.
    fn fill_masses(&self, x: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&self.template);
        for (k, &i) in self.free.iter().enumerate() {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            out[i] = if self.sine_mapped {
                lo + (hi - lo) * (1.0 + x[k].sin()) / 2.0
            } else {
                x[k].clamp(lo, hi)
            };
        }
    }

    /// x0 and a step of 0.5 rad along each axis (about a quarter of the box near its
    /// centre), toward the interior.
    fn axis_simplex(&self, x0: &[f64]) -> Vec<Vec<f64>> {
        std::iter::once(x0.to_vec())
            .chain((0..x0.len()).map(|k| {
                let mut v = x0.to_vec();
                v[k] += if v[k].sin() > 0.5 { -0.5 } else { 0.5 };
                v
            }))
            .collect()
    }

    /// x0 and a step along each eigenvector of the objective's curvature metric, sized
    /// for a 1 % change of f (½λs² = 0.01 f) within [1e-9, 0.25] of the box, signed
    /// toward the box centre. Used by the polish, which starts where a swarm left off:
    /// often a corner of the box at the end of a kinked valley.
    fn curvature_simplex(&self, x0: &[f64], objective: &dyn Cost, f0: f64) -> Vec<Vec<f64>> {
        let masses = self.masses(x0);
        let n = self.free.len();
        let span = self
            .free
            .iter()
            .map(|&i| self.upper[i] - self.lower[i])
            .fold(0.0, f64::max);
        let eigen = objective.curvature(&masses).and_then(|full| {
            let metric =
                nalgebra::DMatrix::from_fn(n, n, |a, b| full[(self.free[a], self.free[b])]);
            nalgebra::SymmetricEigen::try_new(metric, 1e-14, 1000)
        });
        let Some(eigen) = eigen else {
            return (0..=n)
                .map(|k| {
                    let mut v = x0.to_vec();
                    if k > 0 {
                        v[k - 1] += 0.1 * span;
                    }
                    v
                })
                .collect();
        };
        let mut simplex = vec![x0.to_vec()];
        for k in 0..n {
            let lambda = eigen.eigenvalues[k].max(f64::MIN_POSITIVE);
            let step = (0.02 * f0.abs() / lambda)
                .sqrt()
                .clamp(1e-9 * span, 0.25 * span);
            let dir = eigen.eigenvectors.column(k);
            let toward_centre: f64 = (0..n)
                .map(|a| {
                    let i = self.free[a];
                    dir[a] * (0.5 * (self.lower[i] + self.upper[i]) - x0[a])
                })
                .sum();
            let sign = if toward_centre >= 0.0 { 1.0 } else { -1.0 };
            simplex.push((0..n).map(|a| x0[a] + sign * step * dir[a]).collect());
        }
        simplex
    }

    /// x = asin(2(μ − lo)/(hi − lo) − 1) under the sine map, else μ itself.
    fn to_solver(&self, masses: &[f64]) -> Vec<f64> {
        self.free
            .iter()
            .map(|&i| {
                let (lo, hi) = (self.lower[i], self.upper[i]);
                if self.sine_mapped {
                    (2.0 * (masses[i] - lo) / (hi - lo) - 1.0)
                        .clamp(-1.0, 1.0)
                        .asin()
                } else {
                    masses[i]
                }
            })
            .collect()
    }
}

/// What a solver minimises: the precomputed [`Objective`], or for comparison an
/// evaluator that re-simulates the mechanism every time.
pub trait Cost: Sync {
    fn value(&self, masses: &[f64]) -> f64;

    /// A curvature metric for shaping the polish simplex, when one is cheap.
    fn curvature(&self, _masses: &[f64]) -> Option<nalgebra::DMatrix<f64>> {
        None
    }
}

impl Cost for Objective {
    fn value(&self, masses: &[f64]) -> f64 {
        Objective::value(self, masses)
    }

    fn curvature(&self, masses: &[f64]) -> Option<nalgebra::DMatrix<f64>> {
        Some(Objective::curvature(self, masses))
    }
}

/// The objective restricted to the free counterweights, counting evaluations.
struct Reduced<'a> {
    objective: &'a dyn Cost,
    mapping: Mapping,
    evaluations: Arc<AtomicU64>,
}

impl Reduced<'_> {
    fn cost_of(&self, x: &[f64]) -> f64 {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        // A stack buffer: this runs for every evaluation, an allocation would dominate.
        let mut buffer = [0.0; MAX_VARIABLES];
        let masses = &mut buffer[..self.mapping.template.len()];
        self.mapping.fill_masses(x, masses);
        let v = self.objective.value(masses);
        if v.is_finite() { v } else { f64::MAX / 4.0 }
    }
}

impl CostFunction for Reduced<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Self::Param) -> Result<f64, Error> {
        Ok(self.cost_of(x))
    }
}

/// Shared between the observer (inside argmin) and the driver.
struct Tracker {
    base_iteration: u64,
    iteration: u64,
    best: f64,
    best_masses: Vec<f64>,
    history: Vec<HistoryPoint>,
}

impl Tracker {
    fn record(&mut self, iteration: u64, value: f64, masses: impl FnOnce() -> Vec<f64>) {
        self.iteration = iteration;
        if value < self.best {
            self.best = value;
            self.best_masses = masses();
            self.history.push(HistoryPoint {
                iteration,
                objective: value,
            });
            if self.history.len() > HISTORY_CAP {
                // Keep every other point but always the newest.
                let last = self.history.pop();
                self.history = self.history.iter().step_by(2).cloned().collect();
                self.history.extend(last);
            }
        }
    }
}

struct Watcher {
    tracker: Arc<Mutex<Tracker>>,
    control: Control,
    mapping: Mapping,
    evaluations: Arc<AtomicU64>,
    max_iters: u64,
}

/// The solver-space point inside a state's best parameter.
trait SolverPoint {
    fn point(&self) -> &[f64];
}

impl SolverPoint for Vec<f64> {
    fn point(&self) -> &[f64] {
        self
    }
}

impl SolverPoint for Particle<Vec<f64>, f64> {
    fn point(&self) -> &[f64] {
        &self.position
    }
}

impl<P: SolverPoint, I: State<Param = P, Float = f64>> Observe<I> for Watcher {
    fn observe_iter(&mut self, state: &I, _kv: &KV) -> Result<(), Error> {
        let mut t = self.tracker.lock().expect("tracker lock");
        let iteration = t.base_iteration + state.get_iter() + 1;
        if let Some(x) = state.get_best_param() {
            t.record(iteration, state.get_best_cost(), || {
                self.mapping.masses(x.point())
            });
        }
        if let Some(report) = &self.control.progress {
            report(&Progress {
                iteration,
                max_iters: self.max_iters,
                evaluations: self.evaluations.load(Ordering::Relaxed),
                best_objective: t.best,
                best_masses: t.best_masses.clone(),
            });
        }
        Ok(())
    }
}

/// Why a [`Stoppable`] run ended early, as argmin's `SolverExit` reason.
const CANCELLED: &str = "cancelled";
const NO_IMPROVEMENT: &str = "no improvement";
const OUT_OF_EVALUATIONS: &str = "evaluation budget used up";

/// The swarm's convergence test: no relative improvement of the best value by
/// `tolerance` for [`STALL_ITERS`] iterations (off with `tolerance: 0`).
struct StallTest {
    tolerance: f64,
    best: f64,
    last_improvement: u64,
}

impl StallTest {
    fn stalled(&mut self, iteration: u64, value: f64) -> bool {
        if value < self.best {
            if self.best - value > self.tolerance * value.abs() {
                self.last_improvement = iteration;
            }
            self.best = value;
        }
        self.tolerance > 0.0 && iteration - self.last_improvement >= STALL_ITERS
    }
}

/// An argmin solver that also terminates when the job is cancelled, or when its
/// [`StallTest`] says it stopped improving; it delegates everything else.
struct Stoppable<S> {
    inner: S,
    cancel: Arc<AtomicBool>,
    stall: Option<StallTest>,
    /// Evaluations so far (over every phase) and the budget.
    evaluations: Arc<AtomicU64>,
    max_evaluations: u64,
}

impl<O, I: State<Float = f64>, S: argmin::core::Solver<O, I>> argmin::core::Solver<O, I>
    for Stoppable<S>
{
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn init(&mut self, problem: &mut Problem<O>, state: I) -> Result<(I, Option<KV>), Error> {
        self.inner.init(problem, state)
    }

    fn next_iter(&mut self, problem: &mut Problem<O>, state: I) -> Result<(I, Option<KV>), Error> {
        self.inner.next_iter(problem, state)
    }

    fn terminate(&mut self, state: &I) -> TerminationStatus {
        if self.cancel.load(Ordering::Relaxed) {
            return TerminationStatus::Terminated(TerminationReason::SolverExit(CANCELLED.into()));
        }
        if self.evaluations.load(Ordering::Relaxed) >= self.max_evaluations {
            return TerminationStatus::Terminated(TerminationReason::SolverExit(
                OUT_OF_EVALUATIONS.into(),
            ));
        }
        // Iteration 0 is the state after `init`, before any iteration has been observed.
        if let Some(test) = &mut self.stall
            && state.get_iter() > 0
            && test.stalled(state.get_iter(), state.get_best_cost())
        {
            return TerminationStatus::Terminated(TerminationReason::SolverExit(
                NO_IMPROVEMENT.into(),
            ));
        }
        self.inner.terminate(state)
    }
}

/// A run's termination as the report names it; cancellation is an error.
fn termination(reason: Option<&TerminationReason>) -> Result<Termination, SolveError> {
    match reason {
        Some(TerminationReason::SolverConverged) => Ok(Termination::Converged),
        Some(TerminationReason::MaxItersReached) => Ok(Termination::MaxIters),
        Some(TerminationReason::SolverExit(why)) if why == CANCELLED => Err(SolveError::Cancelled),
        Some(TerminationReason::SolverExit(why)) if why == NO_IMPROVEMENT => {
            Ok(Termination::NoImprovement)
        }
        Some(TerminationReason::SolverExit(why)) if why == OUT_OF_EVALUATIONS => {
            Ok(Termination::MaxEvaluations)
        }
        other => Err(SolveError::Solver(format!(
            "unexpected termination: {}",
            other.map_or("none", |r| r.text())
        ))),
    }
}

/// Minimises `objective` over `bounds` from `initial` with `solver` within `budget`.
pub fn solve(
    objective: &dyn Cost,
    bounds: &Bounds,
    initial: &[f64],
    solver: Solver,
    budget: &SolverBudget,
    control: &Control,
) -> Result<SolverReport, SolveError> {
    solve_toward(objective, bounds, initial, solver, budget, control, None)
}

/// [`solve`] for an objective whose minimum over the box is known (the certified
/// optimum of a convex objective): when the run stops above `resume_above` (the optimum
/// plus the tolerated gap), as Nelder–Mead can on a face of the box or in a kinked
/// valley, it goes on with one more restarted Nelder–Mead phase in the sine-mapped
/// coordinates from its best point, within the iterations and evaluations the run has
/// left (`max_iters`, plus the polish's for a swarm). The report counts them with the
/// polish's iterations and restarts.
pub fn solve_toward(
    objective: &dyn Cost,
    bounds: &Bounds,
    initial: &[f64],
    solver: Solver,
    budget: &SolverBudget,
    control: &Control,
    resume_above: Option<f64>,
) -> Result<SolverReport, SolveError> {
    if bounds.dim() > MAX_VARIABLES || initial.len() != bounds.dim() {
        return Err(SolveError::Solver(format!(
            "{} variables with {} initial values: at most {MAX_VARIABLES}, one initial each",
            bounds.dim(),
            initial.len()
        )));
    }
    let started = Instant::now();
    let free: Vec<usize> = (0..bounds.dim())
        .filter(|&i| bounds.upper[i] > bounds.lower[i])
        .collect();
    let evaluations = Arc::new(AtomicU64::new(0));
    let mapping = |sine_mapped| Mapping {
        lower: bounds.lower.clone(),
        upper: bounds.upper.clone(),
        template: initial.to_vec(),
        free: free.clone(),
        sine_mapped,
    };
    let start_value = objective.value(initial);
    let tracker = Arc::new(Mutex::new(Tracker {
        base_iteration: 0,
        iteration: 0,
        best: start_value,
        best_masses: initial.to_vec(),
        history: vec![HistoryPoint {
            iteration: 0,
            objective: start_value,
        }],
    }));
    // What progress reports as `max_iters`: every iteration the run may take, the swarm's
    // polish included, so that the iteration never passes it.
    let planned = match solver {
        Solver::ParticleSwarm if budget.polish => budget.max_iters + DEFAULT_POLISH_ITERS,
        _ => budget.max_iters,
    };
    let run = Phase {
        objective,
        tracker: &tracker,
        control,
        evaluations: &evaluations,
        budget,
        planned,
    };
    let iteration = || tracker.lock().expect("tracker lock").iteration;
    let (termination, mut restarts, mut polish_iterations) = if free.is_empty() {
        (Termination::AllFixed, 0, 0)
    } else {
        match solver {
            Solver::NelderMead => {
                let (t, r) = run.nelder_mead(mapping(true), budget.max_iters)?;
                (t, r, 0)
            }
            Solver::ParticleSwarm => {
                let t = run.particle_swarm(mapping(false))?;
                if budget.polish {
                    let before = iteration();
                    let (_, r) = run.nelder_mead(mapping(false), before + DEFAULT_POLISH_ITERS)?;
                    (t, r, iteration() - before)
                } else {
                    (t, 0, 0)
                }
            }
        }
    };
    let best = tracker.lock().expect("tracker lock").best;
    // Within what is left of the run's iterations and evaluations: the caps hold.
    if resume_above.is_some_and(|above| best > above)
        && !free.is_empty()
        && iteration() < planned
        && evaluations.load(Ordering::Relaxed) < budget.max_evaluations
    {
        let before = iteration();
        tracing::debug!(
            best,
            ?resume_above,
            "resuming a run that stopped short of the optimum"
        );
        let (_, r) = run.nelder_mead(mapping(true), planned)?;
        restarts += r + 1;
        polish_iterations += iteration() - before;
    }
    let t = tracker.lock().expect("tracker lock");
    Ok(SolverReport {
        method: solver,
        iterations: t.iteration,
        polish_iterations,
        evaluations: evaluations.load(Ordering::Relaxed),
        termination,
        seed: (solver == Solver::ParticleSwarm).then_some(budget.seed),
        restarts,
        elapsed: started.elapsed(),
        history: t.history.clone(),
        masses: t.best_masses.clone(),
        objective: t.best,
    })
}

/// What every solver phase shares.
struct Phase<'a> {
    objective: &'a dyn Cost,
    tracker: &'a Arc<Mutex<Tracker>>,
    control: &'a Control,
    evaluations: &'a Arc<AtomicU64>,
    budget: &'a SolverBudget,
    /// Iterations the whole run may take.
    planned: u64,
}

impl Phase<'_> {
    fn problem(&self, mapping: &Mapping) -> Reduced<'_> {
        Reduced {
            objective: self.objective,
            mapping: mapping.clone(),
            evaluations: self.evaluations.clone(),
        }
    }

    fn watcher(&self, mapping: &Mapping) -> Watcher {
        Watcher {
            tracker: self.tracker.clone(),
            control: self.control.clone(),
            mapping: mapping.clone(),
            evaluations: self.evaluations.clone(),
            max_iters: self.planned,
        }
    }

    fn stoppable<S>(&self, inner: S, stall: Option<StallTest>) -> Stoppable<S> {
        Stoppable {
            inner,
            cancel: self.control.cancel.clone(),
            stall,
            evaluations: self.evaluations.clone(),
            max_evaluations: self.budget.max_evaluations,
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Tracker> {
        self.tracker.lock().expect("tracker lock")
    }

    /// Restarted Nelder–Mead from the tracker's best point until iteration `until`
    /// (counted over all phases). Returns the termination and the restart count.
    fn nelder_mead(&self, mapping: Mapping, until: u64) -> Result<(Termination, u32), SolveError> {
        let mut restarts = 0;
        loop {
            let (used, best_before, best_masses) = {
                let t = self.lock();
                (t.iteration, t.best, t.best_masses.clone())
            };
            if used >= until {
                return Ok((Termination::MaxIters, restarts));
            }
            self.lock().base_iteration = used;
            let x0 = mapping.to_solver(&best_masses);
            let simplex = if mapping.sine_mapped {
                mapping.axis_simplex(&x0)
            } else {
                mapping.curvature_simplex(&x0, self.objective, best_before)
            };
            let solver = NelderMead::new(simplex)
                .with_sd_tolerance(self.budget.tolerance * best_before.abs().max(f64::MIN_POSITIVE))
                .map_err(|e| SolveError::Solver(e.to_string()))?;
            let result = Executor::new(self.problem(&mapping), self.stoppable(solver, None))
                .configure(|s| s.max_iters(until - used))
                .add_observer(self.watcher(&mapping), ObserverMode::Always)
                .run()
                .map_err(|e| SolveError::Solver(e.to_string()))?;
            let termination = termination(result.state().get_termination_reason())?;
            let t = self.lock();
            let improved = best_before - t.best > self.budget.tolerance * t.best.abs();
            if !improved || termination != Termination::Converged || restarts >= MAX_RESTARTS {
                return Ok((termination, restarts));
            }
            restarts += 1;
        }
    }

    fn particle_swarm(&self, mapping: Mapping) -> Result<Termination, SolveError> {
        let lower: Vec<f64> = mapping.free.iter().map(|&i| mapping.lower[i]).collect();
        let upper: Vec<f64> = mapping.free.iter().map(|&i| mapping.upper[i]).collect();
        let solver = ParticleSwarm::new((lower, upper), self.budget.swarm_size)
            .with_rng_generator(Xoshiro256PlusPlus::seed_from_u64(self.budget.seed));
        let stall = StallTest {
            tolerance: self.budget.tolerance,
            best: self.lock().best,
            last_improvement: 0,
        };
        let result = Executor::new(self.problem(&mapping), self.stoppable(solver, Some(stall)))
            .configure(|s| s.max_iters(self.budget.max_iters))
            .add_observer(self.watcher(&mapping), ObserverMode::Always)
            .run()
            .map_err(|e| SolveError::Solver(e.to_string()))?;
        termination(result.state().get_termination_reason())
    }
}
