//! The certified optimum over the box: a deterministic method, independent of
//! the argmin solvers, with a duality certificate.
//!
//! f(μ) = Σ_g w_g · agg_k |r_gk(μ)|, r_gk = b_gk + A_gk μ, is convex. It is minimised by
//! projected Newton (Bertsekas 1982) on a smoothed f_ε — |r| → √(|r|² + ε²) and, for
//! `peak`, max → τ·log Σ exp(·/τ) — with ε and τ driven to ~1e-14 of the objective's
//! scale by continuation, each stage warm-started from the last.
//!
//! Certificate: f(μ) = max over dual vectors y with |y_gk| ≤ w_g (Σ_k |y_gk| ≤ w_g for a
//! max) of Σ y·r(μ), so for any such y and every μ' in the box
//!   f(μ') ≥ Σ y·b + Σ_j min(c_j lo_j, c_j hi_j),  c = Σ A_gkᵀ y_gk.
//! The y of the smoothed gradient at the final point gives a lower bound L; the true
//! optimum lies in [L, f(μ*)], and `gap = f(μ*) − L` is what "certified" means here.

use super::objective::{Aggregate, Group, LANES, Objective, Shape, with_shape};
use nalgebra::{DMatrix, DVector};
use wide::{CmpGt, f64x4};

/// The box [lo_j, hi_j] of the counterweight masses.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl Bounds {
    pub fn project(&self, x: &mut [f64]) {
        for ((v, lo), hi) in x.iter_mut().zip(&self.lower).zip(&self.upper) {
            *v = v.clamp(*lo, *hi);
        }
    }

    pub fn dim(&self) -> usize {
        self.lower.len()
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Certified {
    pub masses: Vec<f64>,
    /// f at `masses`: an upper bound on the optimum.
    pub value: f64,
    /// The duality lower bound: the optimum is in [lower_bound, value].
    pub lower_bound: f64,
    /// Newton iterations over all continuation stages.
    pub iterations: usize,
}

/// Smoothed value, gradient and Hessian of one group, plus its dual lower-bound parts.
struct GroupModel {
    value: f64,
    grad: DVector<f64>,
    hess: DMatrix<f64>,
    /// Σ y·b and c = Σ Aᵀy for the certificate.
    dual_offset: f64,
    dual_slope: DVector<f64>,
}

/// Per-block smoothed norm s = √(|r|² + ε²), its gradient Aᵀr/s and Hessian
/// Aᵀ(I/s − r rᵀ/s³)A, evaluated on demand.
fn block_terms(
    g: &Group,
    k: usize,
    masses: &[f64],
    eps: f64,
    r: &mut [f64],
) -> (f64, DVector<f64>, DMatrix<f64>) {
    let j = g.bases - 1;
    let s = smoothed_norm(g, k, masses, eps, r);
    let mut atr = DVector::zeros(j);
    let mut ata = DMatrix::zeros(j, j);
    block_products(g, k, r, atr.as_mut_slice(), &mut ata);
    let grad = &atr / s;
    let hess = if s > 0.0 {
        ata / s - (&atr * atr.transpose()) / (s * s * s)
    } else {
        DMatrix::zeros(j, j)
    };
    (s, grad, hess)
}

/// Aᵀr and AᵀA of block k at its residual `r`, straight from the row-major block (A is
/// its columns 1…J), into `atr` and `ata` (overwritten).
fn block_products(g: &Group, k: usize, r: &[f64], atr: &mut [f64], ata: &mut DMatrix<f64>) {
    let j = g.bases - 1;
    let m = g.block(k);
    atr.fill(0.0);
    ata.fill(0.0);
    for (i, ri) in r.iter().enumerate() {
        let row = &m[i * g.bases + 1..(i + 1) * g.bases];
        for (c, ac) in row.iter().enumerate() {
            atr[c] += ac * ri;
            for (d, ad) in row.iter().enumerate().skip(c) {
                ata[(c, d)] += ac * ad;
            }
        }
    }
    for c in 0..j {
        for d in 0..c {
            ata[(c, d)] = ata[(d, c)];
        }
    }
}

/// The soft-max of a `peak` group's norms at temperature τ: the largest norm, the
/// weights exp((s − top)/τ) and their sum (the value is w·(top + τ·ln sum)).
fn soft_max(norms: &[f64], tau: f64) -> (f64, Vec<f64>, f64) {
    let top = norms.iter().copied().fold(f64::MIN, f64::max);
    let weights: Vec<f64> = norms.iter().map(|s| ((s - top) / tau).exp()).collect();
    let total = weights.iter().sum();
    (top, weights, total)
}

/// s = √(|r|² + ε²) of block k, its residual left in `r`.
fn smoothed_norm(g: &Group, k: usize, masses: &[f64], eps: f64, r: &mut [f64]) -> f64 {
    g.residual_into(k, masses, r);
    (r.iter().map(|x| x * x).sum::<f64>() + eps * eps).sqrt()
}

fn block_offset(g: &Group, k: usize, r: &[f64]) -> f64 {
    // Σ_i r_i b_i with b the block's first column, for y ∝ r.
    let m = g.block(k);
    r.iter()
        .enumerate()
        .map(|(i, ri)| ri * m[i * g.bases])
        .sum()
}

/// One run's terms, lane l being the run's block l: s = √(|r|² + ε²) and Σ_i r_i b_i, and
/// with `products` also Aᵀr/s and the Hessian entries of the upper triangle (c ≤ d, row by
/// row): for each block the numbers [`smoothed_norm`], [`block_offset`] and
/// [`block_terms`] give it, the same operations in the same order (an entry is
/// AᵀA/s − (Aᵀr)(Aᵀr)ᵀ/s³, 0 where s = 0).
struct RunTerms {
    s: f64x4,
    offset: f64x4,
    dim: usize,
    j: usize,
    /// r (dim), Aᵀr (J), AᵀA (J(J+1)/2), the gradient (J), the Hessian (J(J+1)/2): one
    /// allocation for a group's model.
    parts: Vec<f64x4>,
}

impl RunTerms {
    fn new(dim: usize, j: usize) -> RunTerms {
        RunTerms {
            s: f64x4::ZERO,
            offset: f64x4::ZERO,
            dim,
            j,
            parts: vec![f64x4::ZERO; dim + 2 * j + j * (j + 1)],
        }
    }

    fn grad(&self) -> &[f64x4] {
        let start = self.dim + self.j + self.j * (self.j + 1) / 2;
        &self.parts[start..start + self.j]
    }

    fn hess(&self) -> &[f64x4] {
        &self.parts[self.dim + 2 * self.j + self.j * (self.j + 1) / 2..]
    }
}

/// A [`RunTerms`]'s `parts` of a `dim` × (J + 1) block: (r, Aᵀr, AᵀA, gradient,
/// Hessian).
#[allow(clippy::type_complexity)]
fn split_parts(
    parts: &mut [f64x4],
    dim: usize,
    j: usize,
) -> (
    &mut [f64x4],
    &mut [f64x4],
    &mut [f64x4],
    &mut [f64x4],
    &mut [f64x4],
) {
    let (r, rest) = parts.split_at_mut(dim);
    let (atr, rest) = rest.split_at_mut(j);
    let (ata, rest) = rest.split_at_mut(j * (j + 1) / 2);
    let (grad, hess) = rest.split_at_mut(j);
    (r, atr, ata, grad, hess)
}

/// [`RunTerms`] of one interleaved run (`Group::runs`) of `dim` × `bases` blocks, its
/// lanes side by side in vector operations: each a separate multiply, add or divide, none
/// fused or reordered, so each lane is its block's numbers (a zero block padding a run
/// gives numbers nobody reads).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn run_terms(
    dim: usize,
    bases: usize,
    run: &[f64],
    masses: &[f64],
    eps: f64,
    products: bool,
    t: &mut RunTerms,
) {
    with_shape!(dim, bases, masses.len(), |shape| shape_terms(
        shape, run, masses, eps, products, t
    ))
}

#[inline(always)]
fn shape_terms<S: Shape>(
    shape: S,
    run: &[f64],
    masses: &[f64],
    eps: f64,
    products: bool,
    t: &mut RunTerms,
) {
    let (rows, bases) = (shape.rows(), shape.bases());
    let j = bases - 1;
    let masses = &masses[..shape.terms(masses.len())];
    // Entry (i, c) of the run's blocks, lane by lane.
    let cells = &run.as_chunks::<LANES>().0[..rows * bases];
    let cell = |i: usize, c: usize| f64x4::new(cells[i * bases + c]);
    let (r, atr, ata, grad, hess) = split_parts(&mut t.parts, t.dim, t.j);
    let r = &mut r[..rows];
    // r_i = M_i0 + Σ_j M_ij μ_j left to right, as `Group::residual_into`.
    for (i, r) in r.iter_mut().enumerate() {
        let mut v = cell(i, 0);
        for (c, &mu) in masses.iter().enumerate() {
            v += cell(i, c + 1) * mu;
        }
        *r = v;
    }
    // Σ_i r_i² from the first row (0 + r_0² is what `sum`'s first step gives r_0², a
    // square being never −0), and Σ_i r_i b_i from `sum`'s own start.
    let start: f64 = std::iter::empty::<f64>().sum();
    let (mut squares, mut offset) = (f64x4::ZERO, f64x4::splat(start));
    for (i, &r) in r.iter().enumerate() {
        squares += r * r;
        offset += r * cell(i, 0);
    }
    let s = (squares + eps * eps).sqrt();
    t.s = s;
    t.offset = offset;
    if !products {
        return;
    }
    // Aᵀr and AᵀA, each summed over the rows from a zero as `block_products` does.
    let (atr, ata) = (&mut atr[..j], &mut ata[..j * (j + 1) / 2]);
    let mut e = 0;
    for (c, atr) in atr.iter_mut().enumerate() {
        let mut sum = f64x4::ZERO;
        for (i, &r) in r.iter().enumerate() {
            sum += cell(i, c + 1) * r;
        }
        *atr = sum;
        for d in c..j {
            let mut sum = f64x4::ZERO;
            for i in 0..rows {
                sum += cell(i, c + 1) * cell(i, d + 1);
            }
            ata[e] = sum;
            e += 1;
        }
    }
    let s3 = s * s * s;
    let positive = s.cmp_gt(f64x4::ZERO);
    for (grad, &atr) in grad[..j].iter_mut().zip(atr.iter()) {
        *grad = atr / s;
    }
    let mut e = 0;
    for c in 0..j {
        for d in c..j {
            let entry = ata[e] / s - atr[c] * atr[d] / s3;
            hess[e] = positive.blend(entry, f64x4::ZERO);
            e += 1;
        }
    }
}

/// A group's running sums over its blocks, in block order: the smoothed value, the
/// gradient (for `peak` the soft-max mean of the blocks' gradients), the Hessian's upper
/// triangle and the dual offset.
struct Sums {
    value: f64,
    /// The gradient (J), then the Hessian's upper triangle (J(J+1)/2).
    sums: Vec<f64>,
    j: usize,
    offset: f64,
}

impl Sums {
    fn new(j: usize) -> Sums {
        Sums {
            value: 0.0,
            sums: vec![0.0; j + j * (j + 1) / 2],
            j,
            offset: 0.0,
        }
    }

    /// The Hessian, its lower triangle mirrored from the upper one: every entry (d, c)
    /// below the diagonal is a sum of the same terms in the same order as (c, d) (AᵀA is
    /// symmetric and a product commutes), so the copy is the number that sum gives.
    fn hessian(&self) -> DMatrix<f64> {
        let j = self.j;
        let mut hess = DMatrix::zeros(j, j);
        let mut upper = self.sums[j..].iter();
        for c in 0..j {
            for d in c..j {
                let h = *upper.next().expect("j(j+1)/2 entries");
                hess[(c, d)] = h;
                hess[(d, c)] = h;
            }
        }
        hess
    }
}

/// A `mean` group's terms of the first `real` blocks of a run added to `sums`, block by
/// block: w·s, w·Aᵀr/s, w·H and w·(Σ r_i b_i)/s (y = w r/s, inside the ball |y| ≤ w).
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn add_summed(t: &RunTerms, real: usize, w: f64, sums: &mut Sums) {
    let (s, offset) = (t.s.as_array_ref(), t.offset.as_array_ref());
    for l in 0..real {
        sums.value += w * s[l];
        sums.offset += w * offset[l] / s[l].max(f64::MIN_POSITIVE);
    }
    for (acc, grad) in sums.sums[..sums.j].iter_mut().zip(t.grad()) {
        for g in &grad.as_array_ref()[..real] {
            *acc += g * w;
        }
    }
    for (acc, hess) in sums.sums[sums.j..].iter_mut().zip(t.hess()) {
        for h in &hess.as_array_ref()[..real] {
            *acc += h * w;
        }
    }
}

/// A `peak` group's terms of the first `real` blocks of a run added to `sums`, block by
/// block, each weighted by its soft-max share p = weight / `total` (`weights` and
/// `offsets` are the run's): p·Aᵀr/s into the mean gradient, w·p·H + (w·p/τ)·g gᵀ into
/// the Hessian, w·p times the block's dual offset (already divided by s; y_k = w π_k
/// r_k / s_k, Σ_k |y_k| ≤ w).
#[multiversion::multiversion(targets("x86_64+avx2"))]
#[allow(clippy::too_many_arguments)]
fn add_soft_max(
    t: &RunTerms,
    real: usize,
    weights: &[f64],
    offsets: &[f64],
    total: f64,
    w: f64,
    tau: f64,
    sums: &mut Sums,
) {
    let mut p = [0.0; LANES];
    for (p, weight) in p.iter_mut().zip(&weights[..real]) {
        *p = weight / total;
    }
    for (acc, grad) in sums.sums[..sums.j].iter_mut().zip(t.grad()) {
        let grad = grad.as_array_ref();
        for l in 0..real {
            *acc += grad[l] * p[l];
        }
    }
    let mut upper = sums.sums[sums.j..].iter_mut().zip(t.hess());
    let grad = t.grad();
    for (c, gc) in grad.iter().enumerate() {
        for (gd, (acc, hess)) in grad[c..].iter().zip(upper.by_ref()) {
            let (gc, gd, hess) = (gc.as_array_ref(), gd.as_array_ref(), hess.as_array_ref());
            for l in 0..real {
                *acc += hess[l] * (w * p[l]);
                *acc += gc[l] * gd[l] * (w * p[l] / tau);
            }
        }
    }
    for (p, off) in p.iter().zip(&offsets[..real]) {
        sums.offset += w * p * off;
    }
}

/// A group's smoothed value, gradient, Hessian and dual parts: for every block the
/// numbers [`block_terms`] gives, summed (`mean`) or soft-max weighted (`peak`) in block
/// order, element for element the same operations. The blocks are taken four at a time
/// ([`run_terms`]) and the Hessian summed over its upper triangle, then mirrored
/// ([`Sums::hessian`]).
fn group_model(g: &Group, masses: &[f64], eps: f64, tau: f64) -> GroupModel {
    let j = g.bases - 1;
    let mut model = GroupModel {
        value: 0.0,
        grad: DVector::zeros(j),
        hess: DMatrix::zeros(j, j),
        dual_offset: 0.0,
        dual_slope: DVector::zeros(j),
    };
    if g.weight == 0.0 {
        return model;
    }
    let w = g.weight;
    let mut t = RunTerms::new(g.dim, j);
    let mut sums = Sums::new(j);
    match g.aggregate {
        Aggregate::Sum => {
            for (run, real) in g.runs() {
                run_terms(g.dim, g.bases, run, masses, eps, true, &mut t);
                add_summed(&t, real, w, &mut sums);
            }
            model.value = sums.value;
            model.grad = DVector::from_column_slice(&sums.sums[..j]);
            model.dual_slope = model.grad.clone();
            model.hess = sums.hessian();
            model.dual_offset = sums.offset;
        }
        Aggregate::Max => {
            // The norms and dual offsets first (the soft-max weights need them all), then
            // each block's gradient and Hessian again.
            let mut norms = Vec::with_capacity(g.count());
            let mut offsets = Vec::with_capacity(g.count());
            for (run, real) in g.runs() {
                run_terms(g.dim, g.bases, run, masses, eps, false, &mut t);
                let (s, offset) = (t.s.as_array_ref(), t.offset.as_array_ref());
                for l in 0..real {
                    norms.push(s[l]);
                    offsets.push(offset[l] / s[l].max(f64::MIN_POSITIVE));
                }
            }
            let (top, weights, total) = soft_max(&norms, tau);
            let mut first = 0;
            for (run, real) in g.runs() {
                run_terms(g.dim, g.bases, run, masses, eps, true, &mut t);
                let blocks = first..first + real;
                add_soft_max(
                    &t,
                    real,
                    &weights[blocks.clone()],
                    &offsets[blocks],
                    total,
                    w,
                    tau,
                    &mut sums,
                );
                first += real;
            }
            let mean_grad = DVector::from_column_slice(&sums.sums[..j]);
            model.hess = sums.hessian();
            model.hess -= (&mean_grad * mean_grad.transpose()) * (w / tau);
            model.value = w * (top + tau * total.ln());
            model.grad = &mean_grad * w;
            model.dual_slope = mean_grad * w;
            model.dual_offset = sums.offset;
        }
    }
    model
}

/// The smoothed value of one group alone: [`group_model`]'s `value`, the same operations
/// in the same order (so the same number), without the gradient, Hessian and dual parts
/// a line search's trial points do not need.
///
/// Each block's s = √(|r|² + ε²) as [`smoothed_norm`] takes it, from
/// [`Group::squared_norms`] (a `mean` or `peak` group's blocks four at a time).
fn group_value(g: &Group, masses: &[f64], eps: f64, tau: f64, norms: &mut Vec<f64>) -> f64 {
    if g.weight == 0.0 {
        return 0.0;
    }
    let w = g.weight;
    // Each block's |r|², then its s in place.
    g.squared_norms(masses, norms);
    for sq in norms.iter_mut() {
        *sq = (*sq + eps * eps).sqrt();
    }
    match g.aggregate {
        Aggregate::Sum => {
            let mut value = 0.0;
            for s in norms.iter() {
                value += w * s;
            }
            value
        }
        Aggregate::Max => {
            let (top, _, total) = soft_max(norms, tau);
            w * (top + tau * total.ln())
        }
    }
}

/// [`model`]'s `value` alone (see [`group_value`]).
fn model_value(obj: &Objective, masses: &[f64], eps: &[f64; 2], tau: &[f64; 2]) -> f64 {
    let mut value = 0.0;
    let mut norms = Vec::new();
    for (i, g) in obj.groups.iter().enumerate() {
        value += group_value(g, masses, eps[i], tau[i], &mut norms);
    }
    value
}

struct Model {
    value: f64,
    grad: DVector<f64>,
    hess: DMatrix<f64>,
    lower_bound: f64,
}

fn model(
    obj: &Objective,
    bounds: &Bounds,
    masses: &[f64],
    eps: &[f64; 2],
    tau: &[f64; 2],
) -> Model {
    let j = bounds.dim();
    let mut out = Model {
        value: 0.0,
        grad: DVector::zeros(j),
        hess: DMatrix::zeros(j, j),
        lower_bound: 0.0,
    };
    let mut offset = 0.0;
    let mut slope = DVector::zeros(j);
    for (i, g) in obj.groups.iter().enumerate() {
        let m = group_model(g, masses, eps[i], tau[i]);
        out.value += m.value;
        out.grad += m.grad;
        out.hess += m.hess;
        offset += m.dual_offset;
        slope += m.dual_slope;
    }
    out.lower_bound = offset
        + slope
            .iter()
            .zip(bounds.lower.iter().zip(&bounds.upper))
            .map(|(c, (lo, hi))| (c * lo).min(c * hi))
            .sum::<f64>();
    out
}

/// The Newton step −H⁻¹g on the `free` variables: H restricted to them, factored by
/// Cholesky, undamped first and then with damping 10^(`first_power` + k) times H's
/// largest diagonal entry for k = 1 … `attempts` − 1, until a factor exists; a gradient
/// step scaled by that entry when none does.
pub(crate) fn newton_step(
    hess: &DMatrix<f64>,
    grad: &DVector<f64>,
    free: &[usize],
    attempts: i32,
    first_power: i32,
) -> DVector<f64> {
    let hf = DMatrix::from_fn(free.len(), free.len(), |a, b| hess[(free[a], free[b])]);
    let gf = DVector::from_fn(free.len(), |a, _| grad[free[a]]);
    let scale = hf.diagonal().amax().max(1e-300);
    (0..attempts)
        .find_map(|k| {
            let damping = if k == 0 {
                0.0
            } else {
                scale * 10f64.powi(first_power + k)
            };
            let mut h = hf.clone();
            for d in 0..free.len() {
                h[(d, d)] += damping;
            }
            h.cholesky().map(|c| -c.solve(&gf))
        })
        .unwrap_or_else(|| -&gf / scale)
}

/// Projected Newton on the smoothed objective from `start`, at most `max_iters` steps.
fn projected_newton(
    obj: &Objective,
    bounds: &Bounds,
    start: Vec<f64>,
    eps: &[f64; 2],
    tau: &[f64; 2],
    max_iters: usize,
) -> (Vec<f64>, usize) {
    let j = bounds.dim();
    let mut x = start;
    let mut iters = 0;
    for _ in 0..max_iters {
        iters += 1;
        let m = model(obj, bounds, &x, eps, tau);
        // Bound-active variables whose gradient pushes outward stay fixed this step.
        let active: Vec<bool> = (0..j)
            .map(|i| {
                let span = (bounds.upper[i] - bounds.lower[i]).max(1e-300);
                let at_lo = x[i] - bounds.lower[i] <= 1e-12 * span && m.grad[i] > 0.0;
                let at_hi = bounds.upper[i] - x[i] <= 1e-12 * span && m.grad[i] < 0.0;
                at_lo || at_hi || bounds.upper[i] <= bounds.lower[i]
            })
            .collect();
        let free: Vec<usize> = (0..j).filter(|i| !active[*i]).collect();
        if free.is_empty() {
            break;
        }
        let step = newton_step(&m.hess, &m.grad, &free, 8, -12);
        // Armijo search along the projection arc.
        let mut t = 1.0;
        let mut accepted = None;
        for _ in 0..60 {
            let mut trial = x.clone();
            for (a, &i) in free.iter().enumerate() {
                trial[i] += t * step[a];
            }
            bounds.project(&mut trial);
            let decrease: f64 = (0..j).map(|i| m.grad[i] * (trial[i] - x[i])).sum();
            let value = model_value(obj, &trial, eps, tau);
            if value <= m.value + 1e-4 * decrease || value <= m.value && decrease.abs() < 1e-30 {
                accepted = Some(trial);
                break;
            }
            t *= 0.5;
        }
        let Some(next) = accepted else { break };
        let moved = next
            .iter()
            .zip(&x)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let span = bounds
            .upper
            .iter()
            .zip(&bounds.lower)
            .map(|(a, b)| a - b)
            .fold(0.0, f64::max);
        x = next;
        if moved <= 1e-15 * span.max(1e-300) {
            break;
        }
    }
    (x, iters)
}

/// The certified minimiser of `obj` over `bounds`, from `start` (e.g. the initial masses).
pub fn certified_optimum(obj: &Objective, bounds: &Bounds, start: &[f64]) -> Certified {
    let mut x = start.to_vec();
    bounds.project(&mut x);
    // Smoothing scales from the objective at the start: one group's value there.
    let scale: [f64; 2] = std::array::from_fn(|i| {
        let g = &obj.groups[i];
        let typical = match g.aggregate {
            Aggregate::Sum => g.metric(&x) / g.count().max(1) as f64,
            Aggregate::Max => g.metric(&x),
        };
        typical.max(f64::MIN_POSITIVE)
    });
    let mut iterations = 0;
    let mut lower_bound = f64::MIN;
    for stage in 1..=7 {
        let eps = scale.map(|s| s * 10f64.powi(-2 * stage));
        // The soft-max temperature of `peak` follows the same schedule as ε.
        let (next, n) = projected_newton(obj, bounds, x, &eps, &eps, 100);
        x = next;
        iterations += n;
        // Every stage's dual vectors give a valid bound; rounding limits the late
        // stages (curvature 1/ε meets residual noise), so keep the best.
        let m = model(obj, bounds, &x, &eps, &eps);
        lower_bound = lower_bound.max(m.lower_bound);
        tracing::debug!(
            stage,
            newton_steps = n,
            value = m.value,
            lower_bound = m.lower_bound,
            "certificate stage"
        );
    }
    snap_to_kink(obj, bounds, &mut x);
    let value = obj.value(&x);
    let kink = kink_dual_bound(obj, bounds, &x);
    tracing::debug!(kink, value, "kink dual bound");
    lower_bound = lower_bound.max(kink);
    Certified {
        value,
        lower_bound: lower_bound.min(value),
        masses: x,
        iterations,
    }
}

/// Smoothing leaves a kinked residual at ~ε instead of 0, and its 1/ε curvature drowns
/// the gradient along the kink in rounding. So for a single-block group whose residual
/// is nearly zero: the least-norm step δ = −A⁺r zeroes it (the residual is affine), then
/// Newton on the remaining groups over the null space of A (where it stays zero) finds
/// the optimum along the kink. Each move is kept only if f drops.
fn snap_to_kink(obj: &Objective, bounds: &Bounds, x: &mut Vec<f64>) {
    let j = bounds.dim();
    let zero = vec![0.0; j];
    for (gi, g) in obj.groups.iter().enumerate() {
        if g.weight == 0.0 || g.count() != 1 {
            continue;
        }
        let mut r = vec![0.0; g.dim];
        g.residual_into(0, x, &mut r);
        let norm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm > 1e-6 * g.metric(&zero) {
            continue;
        }
        let free = free_variables(bounds, x);
        let m = g.block(0);
        let a = DMatrix::from_fn(g.dim, free.len(), |row, c| m[row * g.bases + free[c] + 1]);
        let svd = a.svd(true, true);
        if let Ok(step) = svd.solve(
            &DVector::from_column_slice(&r),
            1e-10 * svd.singular_values.amax(),
        ) {
            let mut trial = x.clone();
            for (c, &i) in free.iter().enumerate() {
                trial[i] -= step[c];
            }
            bounds.project(&mut trial);
            if obj.value(&trial) <= obj.value(x) {
                *x = trial;
            }
        }
        // Null space of A on the free variables: the directions along the kink.
        let (Some(v_t), top) = (svd.v_t.as_ref(), svd.singular_values.amax()) else {
            continue;
        };
        let null: Vec<DVector<f64>> = (0..free.len())
            .filter(|&k| k >= svd.singular_values.len() || svd.singular_values[k] <= 1e-10 * top)
            .filter(|&k| k < v_t.nrows())
            .map(|k| v_t.row(k).transpose())
            .collect();
        if null.is_empty() {
            continue;
        }
        let basis = DMatrix::from_fn(j, null.len(), |i, c| {
            free.iter()
                .position(|&f| f == i)
                .map_or(0.0, |a| null[c][a])
        });
        for _ in 0..50 {
            let (mut grad, mut hess) = (DVector::zeros(j), DMatrix::zeros(j, j));
            for (hi, h) in obj.groups.iter().enumerate() {
                if hi == gi || h.weight == 0.0 {
                    continue;
                }
                let mut rr = vec![0.0; h.dim];
                for k in 0..h.count() {
                    let (_, gk, hk) = block_terms(h, k, x, 0.0, &mut rr);
                    grad += gk * h.weight;
                    hess += hk * h.weight;
                }
            }
            let reduced_h = basis.transpose() * &hess * &basis;
            let reduced_g = basis.transpose() * &grad;
            let Some(chol) = reduced_h.cholesky() else {
                break;
            };
            let dz = -chol.solve(&reduced_g);
            let mut trial: Vec<f64> = (DVector::from_column_slice(x) + &basis * dz)
                .iter()
                .copied()
                .collect();
            bounds.project(&mut trial);
            let (now, next) = (obj.value(x), obj.value(&trial));
            if next >= now {
                break;
            }
            *x = trial;
            if now - next <= 1e-16 * now {
                break;
            }
        }
    }
}

/// Variables strictly inside their bounds.
fn free_variables(bounds: &Bounds, x: &[f64]) -> Vec<usize> {
    let span = |i: usize| (bounds.upper[i] - bounds.lower[i]).max(1e-300);
    (0..bounds.dim())
        .filter(|&i| {
            x[i] - bounds.lower[i] > 1e-9 * span(i) && bounds.upper[i] - x[i] > 1e-9 * span(i)
        })
        .collect()
}

/// A single-block group (`rms`) whose residual vanishes at the optimum sits on a kink:
/// its smoothed dual y = w r/√(|r|² + ε²) is then set by rounding. The right multiplier
/// makes the free gradient vanish, A_Fᵀ y_F = −Σ_other A_gᵀ y_g on the free variables;
/// its least-norm solution, scaled into the ball |y_F| ≤ w_F, gives the tight bound.
fn kink_dual_bound(obj: &Objective, bounds: &Bounds, x: &[f64]) -> f64 {
    let j = bounds.dim();
    let zero = vec![0.0; j];
    let mut kinked = Vec::new();
    let mut offset = 0.0;
    let mut slope = DVector::zeros(j);
    for (i, g) in obj.groups.iter().enumerate() {
        if g.weight == 0.0 {
            continue;
        }
        if g.count() != 1 {
            return f64::MIN;
        }
        let mut r = vec![0.0; g.dim];
        g.residual_into(0, x, &mut r);
        let norm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm <= 1e-7 * g.metric(&zero) {
            kinked.push(i);
        } else {
            let (_, grad, _) = block_terms(g, 0, x, 0.0, &mut r);
            offset += g.weight * block_offset(g, 0, &r) / norm;
            slope += grad * g.weight;
        }
    }
    match kinked.as_slice() {
        [] => f64::MIN,
        // Every weighted norm can vanish together: f ≥ 0 is the tight bound.
        [_, _] => 0.0,
        [k] => {
            let g = &obj.groups[*k];
            let free = free_variables(bounds, x);
            let m = g.block(0);
            let at = DMatrix::from_fn(free.len(), g.dim, |a, row| m[row * g.bases + free[a] + 1]);
            let rhs = DVector::from_fn(free.len(), |a, _| -slope[free[a]]);
            let svd = at.clone().svd(true, true);
            // nalgebra's threshold is absolute: make it relative to the largest value.
            let Ok(mut y) = svd.solve(&rhs, 1e-10 * svd.singular_values.amax()) else {
                return f64::MIN;
            };
            if y.norm() > g.weight {
                y *= g.weight / y.norm();
            }
            offset += (0..g.dim).map(|row| y[row] * m[row * g.bases]).sum::<f64>();
            let full_at = DMatrix::from_fn(j, g.dim, |c, row| m[row * g.bases + c + 1]);
            slope += full_at * y;
            offset
                + slope
                    .iter()
                    .zip(bounds.lower.iter().zip(&bounds.upper))
                    .map(|(c, (lo, hi))| (c * lo).min(c * hi))
                    .sum::<f64>()
        }
        _ => f64::MIN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Metric;

    /// Blocks of a deterministic pseudo-random sequence in [−1, 1).
    fn group(aggregate: Aggregate, dim: usize, count: usize, weight: f64, seed: u64) -> Group {
        shaped_group(aggregate, dim, 5, count, weight, seed)
    }

    fn shaped_group(
        aggregate: Aggregate,
        dim: usize,
        bases: usize,
        count: usize,
        weight: f64,
        seed: u64,
    ) -> Group {
        let mut state = seed;
        let blocks = (0..dim * bases * count)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
            })
            .collect();
        Group::new(weight, aggregate, dim, bases, blocks)
    }

    fn objective(metric: Metric, force: Group, moment: Group) -> Objective {
        Objective {
            metric,
            groups: [force, moment],
            references: [1.0, 1.0],
        }
    }

    /// The objectives of each metric's shape: `rms` one tall block per group, `mean`
    /// many small summed blocks, `peak` many small blocks under a max; a group of weight 0;
    /// block counts that fill whole runs of four, leave a remainder, or fill none.
    fn objectives() -> Vec<Objective> {
        vec![
            objective(
                Metric::Rms,
                group(Aggregate::Sum, 15, 1, 1.0, 1),
                group(Aggregate::Sum, 15, 1, 0.7, 2),
            ),
            objective(
                Metric::Mean,
                group(Aggregate::Sum, 3, 200, 0.01, 3),
                group(Aggregate::Sum, 3, 200, 0.0, 4),
            ),
            objective(
                Metric::Peak,
                group(Aggregate::Max, 3, 50, 1.0, 5),
                group(Aggregate::Max, 3, 50, 2.5, 6),
            ),
            // One run of four and three blocks after it; three blocks alone (a padded run).
            objective(
                Metric::Mean,
                group(Aggregate::Sum, 3, 7, 0.3, 7),
                group(Aggregate::Sum, 3, 3, 1.5, 8),
            ),
            objective(
                Metric::Peak,
                group(Aggregate::Max, 3, 7, 1.0, 9),
                group(Aggregate::Max, 3, 3, 0.5, 10),
            ),
        ]
    }

    /// Every group of [`objectives`], and three-row groups of one to eight counterweights
    /// (each its own compiled shape; the four points' masses are then more or fewer than
    /// J, and for J > 4 the residual takes the first four columns alone).
    fn groups() -> Vec<Group> {
        let mut groups: Vec<Group> = objectives().into_iter().flat_map(|o| o.groups).collect();
        for bases in 2..=9 {
            for aggregate in [Aggregate::Sum, Aggregate::Max] {
                let seed = 20 + bases as u64;
                groups.push(shaped_group(aggregate, 3, bases, 9, 0.8, seed));
            }
        }
        groups
    }

    fn bounds() -> Bounds {
        Bounds {
            lower: vec![-1.0; 4],
            upper: vec![1.0; 4],
        }
    }

    const POINTS: [[f64; 4]; 3] = [[0.0; 4], [0.3, -0.2, 0.9, -1.0], [1e-3, 0.5, -0.25, 0.75]];

    #[test]
    fn the_line_search_value_is_the_models_value_bit_for_bit() {
        for obj in objectives() {
            for x in POINTS {
                for smoothing in [0.0f64, 1e-14, 1e-6, 0.1] {
                    let (eps, tau) = ([smoothing; 2], [smoothing.max(1e-3); 2]);
                    let full = model(&obj, &bounds(), &x, &eps, &tau).value;
                    let alone = model_value(&obj, &x, &eps, &tau);
                    assert_eq!(
                        alone.to_bits(),
                        full.to_bits(),
                        "{:?} at {x:?}, ε {smoothing}: {alone} against {full}",
                        obj.metric
                    );
                }
            }
        }
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn a_soft_max_group_is_its_blocks_terms_weighted_bit_for_bit() {
        for g in groups().iter().filter(|g| g.aggregate == Aggregate::Max) {
            for x in POINTS {
                for (eps, tau) in [(1e-14, 1e-3), (1e-6, 0.05), (0.1, 1.0)] {
                    let m = group_model(g, &x, eps, tau);
                    // The soft-max as it was before it was done in place.
                    let (w, j) = (g.weight, g.bases - 1);
                    let mut r = vec![0.0; g.dim];
                    let terms: Vec<_> = (0..g.count())
                        .map(|k| {
                            let t = block_terms(g, k, &x, eps, &mut r);
                            let off = block_offset(g, k, &r) / t.0.max(f64::MIN_POSITIVE);
                            (t, off)
                        })
                        .collect();
                    let top = terms
                        .iter()
                        .map(|((s, _, _), _)| *s)
                        .fold(f64::MIN, f64::max);
                    let weights: Vec<f64> = terms
                        .iter()
                        .map(|((s, _, _), _)| ((s - top) / tau).exp())
                        .collect();
                    let total: f64 = weights.iter().sum();
                    let mut mean_grad = DVector::zeros(j);
                    let (mut hess, mut offset) = (DMatrix::zeros(j, j), 0.0);
                    for (((_, grad, h), off), p) in terms.iter().zip(&weights) {
                        let p = p / total;
                        mean_grad += grad * p;
                        hess += h * (w * p);
                        hess += (grad * grad.transpose()) * (w * p / tau);
                        offset += w * p * off;
                    }
                    hess -= (&mean_grad * mean_grad.transpose()) * (w / tau);
                    let value = w * (top + tau * total.ln());
                    assert_eq!(m.value.to_bits(), value.to_bits());
                    assert_eq!(m.dual_offset.to_bits(), offset.to_bits());
                    assert_eq!(bits(m.grad.as_slice()), bits((&mean_grad * w).as_slice()));
                    assert_eq!(
                        bits(m.dual_slope.as_slice()),
                        bits((mean_grad * w).as_slice())
                    );
                    assert_eq!(bits(m.hess.as_slice()), bits(hess.as_slice()));
                }
            }
        }
    }

    #[test]
    fn a_summed_group_is_its_blocks_terms_summed_bit_for_bit() {
        for g in groups().iter().filter(|g| g.aggregate == Aggregate::Sum) {
            for x in POINTS {
                for eps in [1e-14, 1e-6, 0.1] {
                    let m = group_model(g, &x, eps, 1.0);
                    // What the sum was before it was done in place: each block's
                    // terms as vectors and matrices, then added.
                    let (w, j) = (g.weight, g.bases - 1);
                    let (mut value, mut offset) = (0.0, 0.0);
                    let (mut grad, mut slope) = (DVector::zeros(j), DVector::zeros(j));
                    let mut hess = DMatrix::zeros(j, j);
                    let mut r = vec![0.0; g.dim];
                    if w != 0.0 {
                        for k in 0..g.count() {
                            let (s, gk, hk) = block_terms(g, k, &x, eps, &mut r);
                            value += w * s;
                            grad += &gk * w;
                            hess += hk * w;
                            offset += w * block_offset(g, k, &r) / s.max(f64::MIN_POSITIVE);
                            slope += gk * w;
                        }
                    }
                    assert_eq!(m.value.to_bits(), value.to_bits());
                    assert_eq!(m.dual_offset.to_bits(), offset.to_bits());
                    assert_eq!(bits(m.grad.as_slice()), bits(grad.as_slice()));
                    assert_eq!(bits(m.dual_slope.as_slice()), bits(slope.as_slice()));
                    assert_eq!(bits(m.hess.as_slice()), bits(hess.as_slice()));
                }
            }
        }
    }
}
