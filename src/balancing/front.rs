//! The force–moment front over the counterweight masses, traced by the ε-constraint
//! method: for ε evenly spaced between the two ends, minimise T̄ subject to F̄ ≤ ε over
//! the box of masses, each point with a certificate.
//!
//! Both F̄ and T̄ are convex in the masses, so for each ε there is a multiplier λ ≥ 0
//! with the constrained optimum minimising the Lagrangian φ(T̄) + λ·φ(F̄), where φ(v) = v²
//! for `rms` (the squares are quadratics, and each Lagrangian is a bounded least-squares
//! problem solved exactly) and φ(v) = v for `mean` and `peak` (each Lagrangian is the
//! weighted objective of the certified optimum). The least-force end is the norms'
//! Lagrangian T̄ + λ·F̄ at a large λ, whatever the metric: a norm is an exact penalty, and
//! the certified optimum resolves the kink of F̄ = 0 (full force balance) where the
//! squares would need an infinite multiplier. F̄ at the Lagrangian's minimiser falls
//! as λ grows, so λ is found by a safeguarded regula falsi on log λ (each Lagrangian
//! warm-started from the nearer end of the bracket, the bracket's upper end carried
//! from the previous point); the two bracketing minimisers are combined
//! (F̄ and T̄ are convex, so the combination with F̄ = ε has T̄ at most the combination of
//! theirs). Weak duality certifies each point: for any λ ≥ 0,
//!
//!   φ(T̄*(ε)) ≥ min_box [φ(T̄) + λ·φ(F̄)] − λ·φ(ε),
//!
//! and the minimum on the right is bounded from below by the linearisation of the
//! convex Lagrangian at its computed minimiser over the box. Weighted sums alone would
//! not do: on a nearly straight front they jump from one end to the other.
//!
//! Everything here is in ratio space (F̄ and T̄ divided by their unbalanced values), so
//! that λ is dimensionless and the tolerances are relative.

use super::certify::{Bounds, certified_optimum};
use super::objective::{Group, Objective};
use super::solvers::Control;
use crate::domain::{Metric, Normalize, ObjectiveSettings};
use crate::mechanism::ProfileEvaluation;
use nalgebra::{DMatrix, DVector};

/// A point of the front, in ratio space.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontPoint {
    /// The masses (kg).
    pub masses: Vec<f64>,
    /// F̄ / F̄(0) and T̄ / T̄(0).
    pub force: f64,
    pub moment: f64,
    /// The constraint F̄ ≤ ε of this point (ratio).
    pub epsilon: f64,
    /// A lower bound on min{T̄ : F̄ ≤ ε} (ratio): the point is within
    /// `moment − moment_lower_bound` of the constrained optimum.
    pub moment_lower_bound: f64,
    /// The multiplier of the constraint (in φ's terms) the bound came from.
    pub multiplier: f64,
}

impl FrontPoint {
    /// Relative certificate gap (T̄ − bound)/T̄.
    pub fn gap(&self) -> f64 {
        (self.moment - self.moment_lower_bound) / self.moment.max(f64::MIN_POSITIVE)
    }
}

/// The front and what it is measured in.
#[derive(Debug, Clone, PartialEq)]
pub struct Front {
    /// F̄ and T̄ without counterweights (N and N·m).
    pub unbalanced: [f64; 2],
    /// Ascending force, descending moment.
    pub points: Vec<FrontPoint>,
}

/// Why a front was not traced.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FrontError {
    #[error("the front was cancelled")]
    Cancelled,
    #[error("{0}")]
    Degenerate(String),
}

/// Certificate tolerance the points are held to (relative).
pub const CERTIFIED_GAP: f64 = 1e-9;

/// Steps of the multiplier search on log λ, and the bracket of the squared (`rms`) Lagrangian: beyond
/// it a ratio changes by less than rounding.
const BISECTION_STEPS: usize = 100;
const SQUARED_RANGE: [f64; 2] = [1e-16, 1e18];
/// The multiplier of the least-force end, in the norms' terms: T̄ + λ·F̄ with a norm F̄ is
/// an exact penalty, so above the constraint's multiplier its minimiser has the least F̄
/// and, among those, the least T̄. Raised by 100× while its F̄ is above the separately
/// certified least F̄.
const PENALTY: f64 = 1e4;
/// The smallest multiplier of the norms' Lagrangian (`mean`, `peak`): the least-T̄ end.
const NORM_LEAST: f64 = 1e-12;

/// F̄ and T̄ in ratio space: the force and moment groups of an unweighted objective,
/// each divided by its unbalanced value.
#[derive(Debug, Clone)]
struct Ratios {
    groups: [Group; 2],
    metric: Metric,
}

impl Ratios {
    fn new(eval: &ProfileEvaluation, metric: Metric) -> (Ratios, [f64; 2]) {
        let settings = ObjectiveSettings {
            metric,
            normalize: Normalize::Unbalanced,
            force_weight: 1.0,
            moment_weight: 1.0,
        };
        let objective = Objective::new(eval, &settings);
        let mut groups = objective.groups;
        let unbalanced = objective.references;
        for (g, reference) in groups.iter_mut().zip(unbalanced) {
            g.weight = 1.0;
            g.divide_blocks(reference);
        }
        (Ratios { groups, metric }, unbalanced)
    }

    fn values(&self, masses: &[f64]) -> [f64; 2] {
        [self.groups[0].metric(masses), self.groups[1].metric(masses)]
    }

    /// F̄ alone.
    fn only_force(&self) -> Objective {
        let mut o = self.weighted(1.0);
        o.groups[1].weight = 0.0;
        o
    }

    /// The objective λ·F̄ + T̄ (the norms' Lagrangian).
    fn weighted(&self, lambda: f64) -> Objective {
        let mut groups = self.groups.clone();
        groups[0].weight = lambda;
        Objective {
            metric: self.metric,
            groups,
            references: [1.0, 1.0],
        }
    }
}

/// A minimiser of one Lagrangian and the lower bound on its minimum over the box.
struct Scalarised {
    masses: Vec<f64>,
    lower_bound: f64,
}

/// The `rms` Lagrangian T̄² + λ·F̄² = |M x − y|² with M, y the stacked force rows
/// (scaled by √λ, placed first when heavier) and moment rows.
fn least_squares(ratios: &Ratios, lambda: f64, bounds: &Bounds, start: &[f64]) -> Scalarised {
    let j = bounds.dim();
    let [f, t] = &ratios.groups;
    let w = lambda.sqrt();
    let blocks: Vec<(&Group, f64)> = if w >= 1.0 {
        vec![(f, w), (t, 1.0)]
    } else {
        vec![(t, 1.0), (f, w)]
    };
    let rows: usize = blocks.iter().map(|(g, _)| g.dim).sum();
    let mut m = DMatrix::zeros(rows, j);
    let mut y = DVector::zeros(rows);
    let mut row = 0;
    for (g, s) in blocks {
        let b = g.block(0);
        for i in 0..g.dim {
            y[row] = -s * b[i * g.bases];
            for c in 0..j {
                m[(row, c)] = s * b[i * g.bases + c + 1];
            }
            row += 1;
        }
    }
    let x = bounded_least_squares(&m, &y, bounds, start);
    let lower_bound = box_lower_bound(&m, &y, bounds, &x);
    Scalarised {
        masses: x,
        lower_bound,
    }
}

/// min |M x − y|² over the box (projected Newton: least squares on the free variables,
/// the step projected back onto the box with an Armijo search), from `start`.
pub fn bounded_least_squares(
    m: &DMatrix<f64>,
    y: &DVector<f64>,
    bounds: &Bounds,
    start: &[f64],
) -> Vec<f64> {
    let j = bounds.dim();
    let mut x = start.to_vec();
    bounds.project(&mut x);
    let value = |x: &[f64]| (m * DVector::from_column_slice(x) - y).norm_squared();
    for _ in 0..200 {
        let xv = DVector::from_column_slice(&x);
        let g = m.transpose() * (m * &xv - y);
        let free: Vec<usize> = (0..j)
            .filter(|&i| {
                let (lo, hi) = (bounds.lower[i], bounds.upper[i]);
                let span = (hi - lo).max(f64::MIN_POSITIVE);
                let at_lo = x[i] - lo <= 1e-14 * span && g[i] > 0.0;
                let at_hi = hi - x[i] <= 1e-14 * span && g[i] < 0.0;
                hi > lo && !at_lo && !at_hi
            })
            .collect();
        if free.is_empty() {
            break;
        }
        // Least squares on the free columns, the others held.
        let mf = DMatrix::from_fn(m.nrows(), free.len(), |r, c| m[(r, free[c])]);
        let mut rhs = y.clone();
        for i in (0..j).filter(|i| !free.contains(i)) {
            rhs -= m.column(i) * x[i];
        }
        let svd = mf.svd(true, true);
        let Ok(z) = svd.solve(&rhs, 1e-14 * svd.singular_values.amax()) else {
            break;
        };
        let before = value(&x);
        let mut t = 1.0;
        let mut accepted = None;
        for _ in 0..60 {
            let mut trial = x.clone();
            for (a, &i) in free.iter().enumerate() {
                trial[i] = x[i] + t * (z[a] - x[i]);
            }
            bounds.project(&mut trial);
            if value(&trial) <= before {
                accepted = Some(trial);
                break;
            }
            t *= 0.5;
        }
        let Some(next) = accepted else { break };
        let moved = next
            .iter()
            .zip(&x)
            .zip(bounds.lower.iter().zip(&bounds.upper))
            .map(|((a, b), (lo, hi))| (a - b).abs() / (hi - lo).max(f64::MIN_POSITIVE))
            .fold(0.0, f64::max);
        x = next;
        if moved <= 1e-15 {
            break;
        }
    }
    x
}

/// min over the box of |M x − y|² is at least its linearisation at x̄:
/// q(x̄) + Σ_i min(g_i (lo_i − x̄_i), g_i (hi_i − x̄_i)), g = 2Mᵀ(M x̄ − y) (convexity).
fn box_lower_bound(m: &DMatrix<f64>, y: &DVector<f64>, bounds: &Bounds, x: &[f64]) -> f64 {
    let r = m * DVector::from_column_slice(x) - y;
    let g = m.transpose() * &r * 2.0;
    r.norm_squared()
        + (0..bounds.dim())
            .map(|i| {
                let (lo, hi) = (bounds.lower[i], bounds.upper[i]);
                (g[i] * (lo - x[i])).min(g[i] * (hi - x[i]))
            })
            .sum::<f64>()
}

/// The `mean` and `peak` Lagrangian T̄ + λ·F̄ by the certified optimum.
fn certified_lagrangian(
    ratios: &Ratios,
    lambda: f64,
    bounds: &Bounds,
    start: &[f64],
) -> Scalarised {
    let c = certified_optimum(&ratios.weighted(lambda), bounds, start);
    Scalarised {
        masses: c.masses,
        lower_bound: c.lower_bound,
    }
}

/// The front's tracer over one profile.
struct Tracer<'a> {
    ratios: Ratios,
    bounds: &'a Bounds,
    start: Vec<f64>,
    /// The least-force end's multiplier (norms' terms).
    penalty: f64,
}

impl Tracer<'_> {
    fn squared(&self) -> bool {
        self.ratios.metric == Metric::Rms
    }

    fn phi(&self, v: f64) -> f64 {
        if self.squared() { v * v } else { v }
    }

    fn phi_inverse(&self, v: f64) -> f64 {
        if self.squared() { v.max(0.0).sqrt() } else { v }
    }

    /// The Lagrangian's minimiser at λ. The bounded least squares (`rms`) starts from
    /// `warm`; the certified optimum (`mean`, `peak`) from the document's start, since
    /// its smoothing scales come from the start and a warm start at a kink (F̄ = 0)
    /// would leave it none.
    fn scalarise(&self, lambda: f64, warm: &[f64]) -> Scalarised {
        if self.squared() {
            least_squares(&self.ratios, lambda, self.bounds, warm)
        } else {
            certified_lagrangian(&self.ratios, lambda, self.bounds, &self.start)
        }
    }

    /// The bound φ⁻¹(L(λ) − λ·φ(ε)) on min{T̄ : F̄ ≤ ε}.
    fn bound(&self, s: &Scalarised, lambda: f64, epsilon: f64) -> f64 {
        self.phi_inverse(s.lower_bound - lambda * self.phi(epsilon))
    }

    fn point(&self, masses: Vec<f64>, epsilon: f64, bound: f64, lambda: f64) -> FrontPoint {
        let [force, moment] = self.ratios.values(&masses);
        FrontPoint {
            masses,
            force,
            moment,
            epsilon,
            moment_lower_bound: bound.min(moment),
            multiplier: lambda,
        }
    }

    /// The bracket of λ for the intermediate points.
    fn range(&self) -> [f64; 2] {
        if self.squared() {
            SQUARED_RANGE
        } else {
            [NORM_LEAST, self.penalty]
        }
    }

    /// The design of the bracket [low, high] (F̄(low) > ε ≥ F̄(high)): the largest share
    /// t of the low-λ minimiser keeping F̄ ≤ ε (F̄ and T̄ are convex, so the combination's
    /// T̄ is at most the combination of theirs), and the better of the two ends' bounds.
    fn bracketed(&self, low: &Bracket, high: &Bracket, epsilon: f64) -> (Vec<f64>, f64) {
        let mix = |t: f64| -> Vec<f64> {
            low.s
                .masses
                .iter()
                .zip(&high.s.masses)
                .map(|(a, b)| t * a + (1.0 - t) * b)
                .collect()
        };
        let (mut a, mut b) = (0.0, 1.0);
        if self.ratios.values(&mix(1.0))[0] <= epsilon {
            a = 1.0;
        } else {
            for _ in 0..60 {
                let t = 0.5 * (a + b);
                if self.ratios.values(&mix(t))[0] <= epsilon {
                    a = t;
                } else {
                    b = t;
                }
            }
        }
        let bound = self.bound(&low.s, low.log.exp(), epsilon).max(self.bound(
            &high.s,
            high.log.exp(),
            epsilon,
        ));
        (mix(a), bound)
    }

    /// The minimiser at multiplier e^log, from `start`.
    fn bracket(&self, log: f64, start: &[f64]) -> Bracket {
        let s = self.scalarise(log.exp(), start);
        let force = self.ratios.values(&s.masses)[0];
        Bracket { log, s, force }
    }

    /// min T̄ subject to F̄ ≤ ε: the multiplier by a safeguarded regula falsi (Illinois)
    /// on log λ of F̄(λ) − ε, which is decreasing, each Lagrangian warm-started from the
    /// bracket's nearer end; stops when the point's certificate gap is below a tenth of
    /// [`CERTIFIED_GAP`] or the bracket is down to rounding. `high` is a multiplier known
    /// to keep F̄ ≤ ε (the previous point's, the front being traced by ascending ε).
    fn constrained(
        &self,
        epsilon: f64,
        high: Bracket,
        control: &Control,
    ) -> Result<(FrontPoint, Bracket), FrontError> {
        let mut low = self.bracket(self.range()[0].ln(), &high.s.masses);
        let mut high = high;
        // Every design found is feasible and every bound valid for this ε: keep the
        // design of least T̄ and the greatest bound.
        let (mut design, mut bound) = if low.force <= epsilon {
            // Even the least-T̄ minimiser meets the constraint.
            let b = self.bound(&low.s, low.log.exp(), epsilon);
            (low.s.masses.clone(), b)
        } else {
            self.bracketed(&low, &high, epsilon)
        };
        let mut moment = self.ratios.values(&design)[1];
        // Illinois: halve the weight of an end that stays twice in a row.
        let (mut w_low, mut w_high) = (1.0, 1.0);
        let mut last_side = 0i8;
        for step in 0..BISECTION_STEPS {
            if control.is_cancelled() {
                return Err(FrontError::Cancelled);
            }
            let gap = (moment - bound) / moment.max(f64::MIN_POSITIVE);
            if low.force <= epsilon
                || gap <= 0.1 * CERTIFIED_GAP
                || high.log - low.log <= 1e-15 * high.log.abs().max(1.0)
            {
                break;
            }
            let g_low = w_low * (low.force - epsilon);
            let g_high = w_high * (high.force - epsilon);
            let secant = (low.log * g_high - high.log * g_low) / (g_high - g_low);
            // Every fourth step a bisection, and never at the ends: the bracket shrinks
            // geometrically whatever the curve's shape.
            let span = high.log - low.log;
            let mid = if step % 4 == 3 || !secant.is_finite() {
                0.5 * (low.log + high.log)
            } else {
                secant.clamp(low.log + 1e-3 * span, high.log - 1e-3 * span)
            };
            let nearer = if mid - low.log < high.log - mid {
                &low.s.masses
            } else {
                &high.s.masses
            };
            let trial = self.bracket(mid, nearer);
            if trial.force > epsilon {
                low = trial;
                w_low = 1.0;
                if last_side == -1 {
                    w_high *= 0.5;
                }
                last_side = -1;
            } else {
                high = trial;
                w_high = 1.0;
                if last_side == 1 {
                    w_low *= 0.5;
                }
                last_side = 1;
            }
            let (x, b) = self.bracketed(&low, &high, epsilon);
            let t = self.ratios.values(&x)[1];
            if t < moment {
                (design, moment) = (x, t);
            }
            bound = bound.max(b);
        }
        Ok((self.point(design, epsilon, bound, high.log.exp()), high))
    }
}

/// One end of a multiplier bracket: log λ, the Lagrangian's minimiser there and its F̄.
struct Bracket {
    log: f64,
    s: Scalarised,
    force: f64,
}

/// The front of `points` ≥ 2 points over `bounds` (masses only), for `metric` on `eval`.
/// The first point is the least-F̄ design (the Lagrangian at the largest multiplier),
/// the last the least-T̄ design (at the smallest); ε is evenly spaced between their F̄.
pub fn trace_front(
    eval: &ProfileEvaluation,
    metric: Metric,
    bounds: &Bounds,
    start: &[f64],
    points: usize,
    control: &Control,
    mut progress: impl FnMut(usize),
) -> Result<Front, FrontError> {
    let (ratios, unbalanced) = Ratios::new(eval, metric);
    if unbalanced.iter().any(|u| !(u.is_finite() && *u > 0.0)) {
        return Err(FrontError::Degenerate(
            "the mechanism has no unbalanced shaking force or moment to trade".into(),
        ));
    }
    let mut tracer = Tracer {
        ratios,
        bounds,
        start: start.to_vec(),
        penalty: PENALTY,
    };
    // The least-force end by the exact penalty, raised until its F̄ is the least F̄.
    let least = certified_optimum(&tracer.ratios.only_force(), bounds, start).value;
    let mut least_force = certified_lagrangian(&tracer.ratios, tracer.penalty, bounds, start);
    for _ in 0..3 {
        let f = tracer.ratios.values(&least_force.masses)[0];
        if f <= least + 1e-12 * least.max(1.0) {
            break;
        }
        tracer.penalty *= 100.0;
        least_force = certified_lagrangian(&tracer.ratios, tracer.penalty, bounds, start);
    }
    let lambda_min = tracer.range()[0];
    let least_moment = tracer.scalarise(lambda_min, start);
    let f_lo = tracer.ratios.values(&least_force.masses)[0];
    let f_hi = tracer.ratios.values(&least_moment.masses)[0].max(f_lo);
    // The multiplier bracket's upper end, carried from point to point: ε ascends, so
    // each point's multiplier keeps the next one's constraint.
    let mut high = (points > 2).then(|| tracer.bracket(tracer.range()[1].ln(), start));
    let mut out = Vec::with_capacity(points);
    for i in 0..points {
        if control.is_cancelled() {
            return Err(FrontError::Cancelled);
        }
        let point = if i == 0 {
            // In the norms' terms: T̄* ≥ L(λ) − λ·ε.
            let b = least_force.lower_bound - tracer.penalty * f_lo;
            tracer.point(least_force.masses.clone(), f_lo, b, tracer.penalty)
        } else if i + 1 == points {
            let b = tracer.bound(&least_moment, lambda_min, f_hi);
            tracer.point(least_moment.masses.clone(), f_hi, b, lambda_min)
        } else {
            let epsilon = f_lo + (f_hi - f_lo) * i as f64 / (points - 1) as f64;
            let carried = high.take().expect("a bracket for every intermediate point");
            let (point, next) = tracer.constrained(epsilon, carried, control)?;
            high = Some(next);
            point
        };
        out.push(point);
        progress(i + 1);
    }
    Ok(Front {
        unbalanced,
        points: out,
    })
}
