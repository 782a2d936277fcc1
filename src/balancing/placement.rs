//! Counterweight placement as design variables: per counterweight its mass m (kg), and
//! its radius r (m) and angle φ (rad) where they are free. A design x maps to the column
//! coefficients q = (m, m·r·cos φ, m·r·sin φ, m·r²) of [`crate::mechanism::coordinates`],
//! so an objective evaluation stays O(columns²) on the precomputed forms for any mix of
//! fixed and free placements.

use super::certify::{Bounds, newton_step};
use super::objective::Objective;
use super::solvers::{Cost, MAX_VARIABLES};
use crate::domain::Counterweight;
use crate::mechanism::{ColumnLayout, Slot};
use nalgebra::{DMatrix, DVector};

/// Where one counterweight's variables sit in a design vector x.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    mass: usize,
    radius: Option<usize>,
    angle: Option<usize>,
    /// The fixed (or initial) radius (m) and angle (rad).
    r: f64,
    phi: f64,
}

/// The design variables of a job's counterweights and their box.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignSpace {
    entries: Vec<Entry>,
    layout: ColumnLayout,
    bounds: Bounds,
    initial: Vec<f64>,
}

/// A design in physical terms: per counterweight its mass (kg), radius (m), angle (rad).
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    pub masses: Vec<f64>,
    pub radii: Vec<f64>,
    pub angles: Vec<f64>,
}

impl Design {
    /// Body-frame positions r·(cos φ, sin φ) (m).
    pub fn positions(&self) -> Vec<[f64; 2]> {
        self.radii
            .iter()
            .zip(&self.angles)
            .map(|(r, phi)| Counterweight::position_at(*r, *phi))
            .collect()
    }
}

impl DesignSpace {
    pub fn new(counterweights: &[Counterweight], layout: &ColumnLayout) -> DesignSpace {
        let (mut lower, mut upper, mut initial) = (Vec::new(), Vec::new(), Vec::new());
        let mut push = |lo: f64, x0: f64, hi: f64| {
            lower.push(lo);
            upper.push(hi);
            initial.push(x0);
            initial.len() - 1
        };
        let entries = counterweights
            .iter()
            .map(|c| {
                let p = &c.placement;
                Entry {
                    mass: push(c.min, c.initial, c.max),
                    radius: p.radius_bounds.map(|[lo, hi]| push(lo, p.radius, hi)),
                    angle: p.angle_bounds.map(|[lo, hi]| push(lo, p.angle, hi)),
                    r: p.radius,
                    phi: p.angle,
                }
            })
            .collect();
        DesignSpace {
            entries,
            layout: layout.clone(),
            bounds: Bounds { lower, upper },
            initial,
        }
    }

    /// The box of x.
    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// The document's design: initial masses, given radii and angles.
    pub fn initial(&self) -> &[f64] {
        &self.initial
    }

    /// Design variables in all.
    pub fn dim(&self) -> usize {
        self.initial.len()
    }

    pub fn layout(&self) -> &ColumnLayout {
        &self.layout
    }

    /// The design x in physical terms.
    pub fn design(&self, x: &[f64]) -> Design {
        Design {
            masses: self.entries.iter().map(|e| x[e.mass]).collect(),
            radii: self
                .entries
                .iter()
                .map(|e| e.radius.map_or(e.r, |i| x[i]))
                .collect(),
            angles: self
                .entries
                .iter()
                .map(|e| e.angle.map_or(e.phi, |i| x[i]))
                .collect(),
        }
    }

    /// The column coefficients q of design x, into `q` (length = columns).
    pub fn fill(&self, x: &[f64], q: &mut [f64]) {
        for (e, slot) in self.entries.iter().zip(&self.layout.slots) {
            let m = x[e.mass];
            match *slot {
                Slot::Fixed { column } => q[column] = m,
                Slot::Free {
                    mass,
                    arm_x,
                    arm_y,
                    square,
                } => {
                    let r = e.radius.map_or(e.r, |i| x[i]);
                    let (s, c) = e.angle.map_or(e.phi, |i| x[i]).sin_cos();
                    if let Some(k) = mass {
                        q[k] = m;
                    }
                    q[arm_x] = m * r * c;
                    q[arm_y] = m * r * s;
                    q[square] = m * r * r;
                }
            }
        }
    }

    pub fn coefficients(&self, x: &[f64]) -> Vec<f64> {
        let mut q = vec![0.0; self.layout.columns];
        self.fill(x, &mut q);
        q
    }
}

/// The objective as a function of the design variables x.
pub struct PlacedObjective<'a> {
    pub objective: &'a Objective,
    pub space: &'a DesignSpace,
}

impl Cost for PlacedObjective<'_> {
    fn value(&self, x: &[f64]) -> f64 {
        let mut buffer = [0.0; 4 * MAX_VARIABLES];
        let q = &mut buffer[..self.space.layout.columns];
        self.space.fill(x, q);
        self.objective.value(q)
    }
}

impl DesignSpace {
    /// ∂q/∂x (columns × dim) at design x.
    pub fn jacobian(&self, x: &[f64]) -> DMatrix<f64> {
        let mut jac = DMatrix::zeros(self.layout.columns, self.dim());
        for (e, slot) in self.entries.iter().zip(&self.layout.slots) {
            let m = x[e.mass];
            match *slot {
                Slot::Fixed { column } => jac[(column, e.mass)] = 1.0,
                Slot::Free {
                    mass,
                    arm_x,
                    arm_y,
                    square,
                } => {
                    let r = e.radius.map_or(e.r, |i| x[i]);
                    let (s, c) = e.angle.map_or(e.phi, |i| x[i]).sin_cos();
                    if let Some(k) = mass {
                        jac[(k, e.mass)] = 1.0;
                    }
                    jac[(arm_x, e.mass)] = r * c;
                    jac[(arm_y, e.mass)] = r * s;
                    jac[(square, e.mass)] = r * r;
                    if let Some(i) = e.radius {
                        jac[(arm_x, i)] = m * c;
                        jac[(arm_y, i)] = m * s;
                        jac[(square, i)] = 2.0 * m * r;
                    }
                    if let Some(i) = e.angle {
                        jac[(arm_x, i)] = -m * r * s;
                        jac[(arm_y, i)] = m * r * c;
                    }
                }
            }
        }
        jac
    }
}

/// Smoothed value, gradient and Gauss–Newton Hessian of f over x: per block
/// s = √(|r|² + ε²), gradient Jᵀr/s and Jᵀ(I/s − r rᵀ/s³)J with J = A·∂q/∂x (the
/// curvature of q(x) itself left out, which costs only the rate near a non-zero
/// residual).
fn smoothed(
    objective: &Objective,
    space: &DesignSpace,
    x: &[f64],
    eps: &[f64; 2],
) -> (f64, DVector<f64>, DMatrix<f64>) {
    let n = space.dim();
    let q = space.coefficients(x);
    let dq = space.jacobian(x);
    let (mut value, mut grad, mut hess) = (0.0, DVector::zeros(n), DMatrix::zeros(n, n));
    for (g, eps) in objective.groups.iter().zip(eps) {
        if g.weight == 0.0 {
            continue;
        }
        let mut r = vec![0.0; g.dim];
        for k in 0..g.count() {
            g.residual_into(k, &q, &mut r);
            let block = g.block(k);
            let a = DMatrix::from_fn(g.dim, g.bases - 1, |i, c| block[i * g.bases + c + 1]);
            let j = a * &dq;
            let rv = DVector::from_column_slice(&r);
            let s = (rv.norm_squared() + eps * eps).sqrt();
            if s == 0.0 {
                continue;
            }
            let jtr = j.transpose() * &rv;
            value += g.weight * s;
            grad += &jtr * (g.weight / s);
            hess += (j.transpose() * &j) * (g.weight / s)
                - (&jtr * jtr.transpose()) * (g.weight / (s * s * s));
        }
    }
    (value, grad, hess)
}

/// A deterministic local polish of a design: projected Gauss–Newton on the smoothed
/// objective with ε driven down by continuation (as the certified optimum does over the
/// masses). The solvers find the basin; this finds the bottom of a kinked valley (a
/// norm that reaches zero, as in full force balance) to rounding. Returns the better of
/// `start` and the polished point.
pub fn polish(objective: &Objective, space: &DesignSpace, start: &[f64]) -> Vec<f64> {
    let bounds = space.bounds();
    let n = space.dim();
    let mut x = start.to_vec();
    bounds.project(&mut x);
    let q0 = space.coefficients(&x);
    let scale: [f64; 2] = std::array::from_fn(|i| {
        let g = &objective.groups[i];
        (g.metric(&q0) / g.count().max(1) as f64).max(1e-300)
    });
    for stage in 1..=7 {
        let eps = scale.map(|s| s * 10f64.powi(-2 * stage));
        for _ in 0..60 {
            let (value, grad, hess) = smoothed(objective, space, &x, &eps);
            let free: Vec<usize> = (0..n)
                .filter(|&i| {
                    let (lo, hi) = (bounds.lower[i], bounds.upper[i]);
                    let span = (hi - lo).max(1e-300);
                    let at_lo = x[i] - lo <= 1e-12 * span && grad[i] > 0.0;
                    let at_hi = hi - x[i] <= 1e-12 * span && grad[i] < 0.0;
                    hi > lo && !at_lo && !at_hi
                })
                .collect();
            if free.is_empty() {
                break;
            }
            let step = newton_step(&hess, &grad, &free, 10, -14);
            let mut t = 1.0;
            let mut accepted = None;
            for _ in 0..50 {
                let mut trial = x.clone();
                for (a, &i) in free.iter().enumerate() {
                    trial[i] += t * step[a];
                }
                bounds.project(&mut trial);
                let decrease: f64 = (0..n).map(|i| grad[i] * (trial[i] - x[i])).sum();
                let v = smoothed(objective, space, &trial, &eps).0;
                if v <= value + 1e-4 * decrease {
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
                .map(|((a, b), (lo, hi))| (a - b).abs() / (hi - lo).max(1e-300))
                .fold(0.0, f64::max);
            x = next;
            if moved <= 1e-15 {
                break;
            }
        }
    }
    let value = |x: &[f64]| objective.value(&space.coefficients(x));
    if value(&x) < value(start) {
        x
    } else {
        start.to_vec()
    }
}
