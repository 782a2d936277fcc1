//! A lower bound on the optimum over placement variables, from the convex relaxation in
//! the column coefficients q.
//!
//! With free placements the objective is not convex in (m, r, φ), but it is convex in q
//! (a norm of an affine function). Every design lies in the convex set C, per
//! counterweight with a free placement
//!
//!   m ∈ [m_min, m_max],  r_min²·m ≤ w ≤ r_max²·m,  |u|² ≤ m·w,
//!   u = (m·r·cos φ, m·r·sin φ) in the angle's sector when it spans at most 180°,
//!
//! (w = m·r², and |u|² = m·w holds with equality at a design), and the masses of fixed
//! placements in their box. So min over C bounds the true optimum from below. C is a
//! product of cones cut by boxes, whose linear minimisation has a closed form, so the
//! relaxation is solved by Frank–Wolfe on the smoothed objective; each iterate q and
//! subgradient g give the valid bound f(q) + min_{s ∈ C} g·(s − q) (convexity), and the
//! best of these is reported.

use super::objective::{Aggregate, Objective};
use crate::domain::Counterweight;
use crate::mechanism::{ColumnLayout, Slot};
use std::f64::consts::PI;

/// The relaxed feasible set of one counterweight's coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Cone {
    /// q_column ∈ [lo, hi] (a fixed placement's mass).
    Box { column: usize, lo: f64, hi: f64 },
    Placed {
        slot: [Option<usize>; 4],
        mass: [f64; 2],
        radius: [f64; 2],
        /// [start, end] of the angle's sector (rad, end − start ≤ π), or None for the
        /// whole circle.
        sector: Option<[f64; 2]>,
    },
}

/// The relaxed set C of a job's column coefficients.
#[derive(Debug, Clone, PartialEq)]
pub struct RelaxedSet {
    cones: Vec<Cone>,
    columns: usize,
}

impl RelaxedSet {
    pub fn new(counterweights: &[Counterweight], layout: &ColumnLayout) -> RelaxedSet {
        let cones = counterweights
            .iter()
            .zip(&layout.slots)
            .map(|(c, slot)| match *slot {
                Slot::Fixed { column } => Cone::Box {
                    column,
                    lo: c.min,
                    hi: c.max,
                },
                Slot::Free {
                    mass,
                    arm_x,
                    arm_y,
                    square,
                } => {
                    let p = &c.placement;
                    let sector = match p.angle_bounds {
                        None => Some([p.angle, p.angle]),
                        Some([lo, hi]) if hi - lo <= PI => Some([lo, hi]),
                        Some(_) => None,
                    };
                    Cone::Placed {
                        slot: [mass, Some(arm_x), Some(arm_y), Some(square)],
                        mass: [c.min, c.max],
                        radius: p.radius_bounds.unwrap_or([p.radius, p.radius]),
                        sector,
                    }
                }
            })
            .collect();
        RelaxedSet {
            cones,
            columns: layout.columns,
        }
    }

    /// argmin over C of c·q, and its value.
    pub fn minimise_linear(&self, c: &[f64]) -> (Vec<f64>, f64) {
        let mut q = vec![0.0; self.columns];
        let mut total = 0.0;
        for cone in &self.cones {
            match *cone {
                Cone::Box { column, lo, hi } => {
                    let v = if c[column] >= 0.0 { lo } else { hi };
                    q[column] = v;
                    total += c[column] * v;
                }
                Cone::Placed {
                    slot,
                    mass,
                    radius,
                    sector,
                } => {
                    let at = |k: usize| slot[k].map_or(0.0, |i| c[i]);
                    let (cm, cu, cw) = (at(0), [at(1), at(2)], at(3));
                    // κ = max over the sector's unit directions d of −c_u·d, at least 0.
                    let (kappa, dir) = steepest_direction(cu, sector);
                    let per_mass = |rho: f64| cm + cw * rho * rho - kappa * rho;
                    let mut rho = radius[0];
                    let mut candidates = vec![radius[0], radius[1]];
                    if cw > 0.0 {
                        candidates.push((kappa / (2.0 * cw)).clamp(radius[0], radius[1]));
                    }
                    for r in candidates {
                        if per_mass(r) < per_mass(rho) {
                            rho = r;
                        }
                    }
                    let k = per_mass(rho);
                    let m = if k >= 0.0 { mass[0] } else { mass[1] };
                    let u = if kappa > 0.0 {
                        [m * rho * dir[0], m * rho * dir[1]]
                    } else {
                        [0.0, 0.0]
                    };
                    for (i, v) in [m, u[0], u[1], m * rho * rho].into_iter().enumerate() {
                        if let Some(col) = slot[i] {
                            q[col] = v;
                        }
                    }
                    total += m * k;
                }
            }
        }
        (q, total)
    }
}

/// The unit direction d of the sector (or circle) that maximises −c_u·d, and that
/// maximum clipped at 0 (then u = 0 is best).
fn steepest_direction(cu: [f64; 2], sector: Option<[f64; 2]>) -> (f64, [f64; 2]) {
    let norm = cu[0].hypot(cu[1]);
    if norm == 0.0 {
        return (0.0, [1.0, 0.0]);
    }
    let best = [-cu[0] / norm, -cu[1] / norm];
    let Some([a0, a1]) = sector else {
        return (norm, best);
    };
    let beta = best[1].atan2(best[0]);
    // β inside [a0, a1] modulo a turn.
    let offset = (beta - a0).rem_euclid(2.0 * PI);
    if offset <= a1 - a0 {
        return (norm, best);
    }
    let value = |t: f64| -(cu[0] * t.cos() + cu[1] * t.sin());
    let t = if value(a0) >= value(a1) { a0 } else { a1 };
    (value(t).max(0.0), [t.cos(), t.sin()])
}

/// The relaxation's result: the lower bound and the relaxed point it came with.
#[derive(Debug, Clone, PartialEq)]
pub struct RelaxationBound {
    pub lower_bound: f64,
    /// The best relaxed point found and f there (an upper bound on the relaxed minimum).
    pub point: Vec<f64>,
    pub value: f64,
    pub iterations: usize,
}

/// Exact value and a subgradient of f at q, and the smoothed value and gradient.
fn evaluate(obj: &Objective, q: &[f64], eps: &[f64; 2]) -> (f64, Vec<f64>, f64, Vec<f64>) {
    let j = q.len();
    let (mut fe, mut ge, mut fs, mut gs) = (0.0, vec![0.0; j], 0.0, vec![0.0; j]);
    for (g, eps) in obj.groups.iter().zip(eps) {
        if g.weight == 0.0 {
            continue;
        }
        let mut r = vec![0.0; g.dim];
        let add = |out: &mut [f64], k: usize, r: &[f64], scale: f64| {
            let m = g.block(k);
            for (i, ri) in r.iter().enumerate() {
                let row = &m[i * g.bases + 1..(i + 1) * g.bases];
                for (o, a) in out.iter_mut().zip(row) {
                    *o += scale * ri * a;
                }
            }
        };
        match g.aggregate {
            Aggregate::Sum => {
                for k in 0..g.count() {
                    g.residual_into(k, q, &mut r);
                    let n = r.iter().map(|x| x * x).sum::<f64>().sqrt();
                    let s = (n * n + eps * eps).sqrt();
                    fe += g.weight * n;
                    fs += g.weight * s;
                    if n > 0.0 {
                        add(&mut ge, k, &r, g.weight / n);
                    }
                    if s > 0.0 {
                        add(&mut gs, k, &r, g.weight / s);
                    }
                }
            }
            Aggregate::Max => {
                let (mut top, mut arg) = (f64::MIN, 0);
                for k in 0..g.count() {
                    g.residual_into(k, q, &mut r);
                    let n = r.iter().map(|x| x * x).sum::<f64>().sqrt();
                    if n > top {
                        (top, arg) = (n, k);
                    }
                }
                g.residual_into(arg, q, &mut r);
                fe += g.weight * top;
                fs += g.weight * top;
                if top > 0.0 {
                    add(&mut ge, arg, &r, g.weight / top);
                    add(&mut gs, arg, &r, g.weight / top);
                }
            }
        }
    }
    (fe, ge, fs, gs)
}

/// Frank–Wolfe over `set` from `start` (a design's coefficients, in C) for at most
/// `iterations` steps; the best valid bound on min_C f.
pub fn relaxation_bound(
    obj: &Objective,
    set: &RelaxedSet,
    start: &[f64],
    iterations: usize,
) -> RelaxationBound {
    let scale: [f64; 2] = std::array::from_fn(|i| {
        let g = &obj.groups[i];
        (g.metric(start) / g.count().max(1) as f64).max(f64::MIN_POSITIVE)
    });
    let mut q = start.to_vec();
    let mut best = (obj.value(&q), q.clone());
    let mut lower_bound = f64::MIN;
    let mut done = 0;
    for k in 0..iterations {
        done = k + 1;
        let eps = scale.map(|s| s * (0.1 / (1.0 + k as f64)).max(1e-9));
        let (fe, ge, _, gs) = evaluate(obj, &q, &eps);
        if fe < best.0 {
            best = (fe, q.clone());
        }
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let (_, min_lin) = set.minimise_linear(&ge);
        lower_bound = lower_bound.max(fe + min_lin - dot(&ge, &q));
        // Closed to rounding: the relaxed minimum is known to 1e-12.
        if best.0 - lower_bound <= 1e-12 * best.0.abs() {
            break;
        }
        let (s, _) = set.minimise_linear(&gs);
        let d: Vec<f64> = s.iter().zip(&q).map(|(a, b)| a - b).collect();
        if d.iter().all(|v| *v == 0.0) {
            break;
        }
        // Golden-section search of the smoothed f on [0, 1] along d.
        let at = |t: f64| -> f64 {
            let p: Vec<f64> = q.iter().zip(&d).map(|(a, b)| a + t * b).collect();
            evaluate(obj, &p, &eps).2
        };
        let ratio = (5f64.sqrt() - 1.0) / 2.0;
        let (mut a, mut b) = (0.0, 1.0);
        let (mut x1, mut x2) = (b - ratio * (b - a), a + ratio * (b - a));
        let (mut f1, mut f2) = (at(x1), at(x2));
        for _ in 0..40 {
            if f1 <= f2 {
                b = x2;
                (x2, f2) = (x1, f1);
                x1 = b - ratio * (b - a);
                f1 = at(x1);
            } else {
                a = x1;
                (x1, f1) = (x2, f2);
                x2 = a + ratio * (b - a);
                f2 = at(x2);
            }
        }
        let t = 0.5 * (a + b);
        for (qi, di) in q.iter_mut().zip(&d) {
            *qi += t * di;
        }
    }
    let (fe, ge, _, _) = evaluate(obj, &q, &[0.0; 2]);
    if fe < best.0 {
        best = (fe, q.clone());
    }
    let (_, min_lin) = set.minimise_linear(&ge);
    let dot: f64 = ge.iter().zip(&q).map(|(x, y)| x * y).sum();
    lower_bound = lower_bound.max(fe + min_lin - dot);
    RelaxationBound {
        lower_bound: lower_bound.min(best.0),
        value: best.0,
        point: best.1,
        iterations: done,
    }
}
