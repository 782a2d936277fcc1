//! The balancing objective (paper eq. 30):
//!
//!   f(μ) = σ1·F̄(μ)/F_ref + σ2·T̄(μ)/T_ref,
//!
//! with F̄ the RMS, mean or peak over the samples of |F_sh(t; μ)| and T̄ likewise.
//!
//! Every metric is a weighted aggregate of Euclidean norms of affine functions of μ:
//! f(μ) = Σ_g w_g · agg_k |M_gk μ̃|, μ̃ = [1, μ]. For `rms` each group has one block, the
//! stacked QR factors R_x, R_y, R_z scaled by 1/√N, so an evaluation is O(J²) whatever the
//! sample count. For `mean` the blocks are the N per-sample 3×(J+1) matrices scaled by
//! 1/N and summed; for `peak` the same unscaled blocks aggregated by the maximum. The
//! solvers and the certified optimum evaluate this one representation.

use crate::domain::{Metric, Normalize, ObjectiveSettings};
use crate::mechanism::ProfileEvaluation;
use wide::f64x4;

/// F_ref (N) and T_ref (N·m) of `normalize: none`: the paper's units, 1 N and 1 N·mm, so
/// that the objective adds newtons to newton-millimetres as eq. (30) does.
pub const PAPER_REFERENCES: [f64; 2] = [1.0, 1e-3];

/// How a group's block norms combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Aggregate {
    Sum,
    Max,
}

/// One term σ·F̄/F_ref of the objective: blocks of `dim` rows and `bases` = J + 1
/// columns, row-major, one after the other.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    pub weight: f64,
    pub aggregate: Aggregate,
    pub dim: usize,
    pub bases: usize,
    blocks: Vec<f64>,
    /// The blocks again, [`LANES`] at a time side by side, for [`Group::metric`]: for
    /// each run of `LANES` consecutive blocks, entry e of each (row-major), then entry e+1.
    /// Only whole runs; empty when the group has fewer blocks than that.
    lanes: Vec<f64>,
    /// The blocks after the whole runs, interleaved into one more run padded with zero
    /// blocks; empty when the count is a multiple of [`LANES`].
    tail: Vec<f64>,
}

/// Blocks [`Group::metric`] evaluates at once (four f64 lanes of AVX2).
pub(super) const LANES: usize = 4;

impl Group {
    /// A group of `blocks.len() / (dim · bases)` blocks.
    pub fn new(
        weight: f64,
        aggregate: Aggregate,
        dim: usize,
        bases: usize,
        blocks: Vec<f64>,
    ) -> Group {
        assert!(
            dim > 0 && bases > 0 && blocks.len().is_multiple_of(dim * bases),
            "whole blocks of {dim} × {bases}"
        );
        let mut g = Group {
            weight,
            aggregate,
            dim,
            bases,
            blocks,
            lanes: Vec::new(),
            tail: Vec::new(),
        };
        g.interleave();
        g
    }

    /// Every block's entries divided by `d` (and their interleaved copy with them).
    pub fn divide_blocks(&mut self, d: f64) {
        for v in &mut self.blocks {
            *v /= d;
        }
        self.interleave();
    }

    fn interleave(&mut self) {
        // Whole runs only: an `rms` group's one block leaves it empty.
        let size = self.dim * self.bases;
        self.lanes = Vec::with_capacity(self.count() / LANES * LANES * size);
        let runs = self.blocks.chunks_exact(LANES * size);
        let rest = runs.remainder();
        self.tail = if rest.is_empty() {
            Vec::new()
        } else {
            let mut run = vec![0.0; LANES * size];
            for (l, block) in rest.chunks_exact(size).enumerate() {
                for (e, v) in block.iter().enumerate() {
                    run[e * LANES + l] = *v;
                }
            }
            run
        };
        for run in runs {
            for e in 0..size {
                self.lanes.extend((0..LANES).map(|l| run[l * size + e]));
            }
        }
    }

    pub fn count(&self) -> usize {
        self.blocks.len() / (self.dim * self.bases)
    }

    /// Every block in runs of [`LANES`], interleaved as `lanes` holds them, each with the
    /// number of real blocks in it: the whole runs, then `tail`.
    pub(super) fn runs(&self) -> impl Iterator<Item = (&[f64], usize)> {
        let size = self.dim * self.bases;
        let rest = self.count() % LANES;
        self.lanes
            .chunks_exact(LANES * size)
            .map(|run| (run, LANES))
            .chain((rest > 0).then_some((self.tail.as_slice(), rest)))
    }

    pub fn block(&self, k: usize) -> &[f64] {
        let size = self.dim * self.bases;
        &self.blocks[k * size..(k + 1) * size]
    }

    /// r = M μ̃ of block k, written into `out` (length `dim`).
    pub fn residual_into(&self, k: usize, masses: &[f64], out: &mut [f64]) {
        let m = self.block(k);
        for (i, o) in out.iter_mut().enumerate() {
            let row = &m[i * self.bases..(i + 1) * self.bases];
            let mut s = row[0];
            for (a, mu) in row[1..].iter().zip(masses) {
                s += a * mu;
            }
            *o = s;
        }
    }

    /// agg_k |M_k μ̃| without the weight: F̄ or T̄ in the group's units.
    ///
    /// Runs of [`LANES`] blocks are evaluated side by side (the `mean` and `peak` groups,
    /// a block per sample), each lane with the operations [`Group::blockwise_metric`]
    /// applies to one block, and their norms are aggregated one by one in block order:
    /// the same number bit for bit.
    pub fn metric(&self, masses: &[f64]) -> f64 {
        if self.lanes.is_empty() {
            // An `rms` group's one block: no run to dispatch.
            return self.blockwise_metric(0..self.count(), masses, 0.0);
        }
        let side_by_side = self.lanes.len() / (self.dim * self.bases);
        let acc = lane_metric(
            self.dim,
            self.bases,
            &self.lanes,
            masses,
            self.aggregate,
            0.0,
        );
        self.blockwise_metric(side_by_side..self.count(), masses, acc)
    }

    /// |M_k μ̃|² of every block k in block order into `out` (cleared first): runs of
    /// [`LANES`] blocks side by side, the rest one at a time, each with the operations of
    /// [`Group::residual_into`] and the sum of squares from the first row, bit for bit.
    pub fn squared_norms(&self, masses: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.reserve(self.count());
        if !self.lanes.is_empty() {
            lane_squares(self.dim, self.bases, &self.lanes, masses, out);
        }
        with_scratch(self.dim, |r| {
            for k in out.len()..self.count() {
                self.residual_into(k, masses, r);
                out.push(r.iter().map(|x| x * x).sum::<f64>());
            }
        });
    }

    /// The aggregate of blocks `range` continued from `acc`, one block at a time.
    fn blockwise_metric(&self, range: std::ops::Range<usize>, masses: &[f64], acc: f64) -> f64 {
        with_scratch(self.dim, |r| {
            let mut acc = acc;
            for k in range {
                self.residual_into(k, masses, r);
                let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
                acc = aggregate(self.aggregate, acc, norm);
            }
            acc
        })
    }
}

/// `f` with a residual buffer of `dim` numbers. The solvers evaluate for every point: no
/// allocation for the usual sizes (an `rms` block has 3(J+1) ≤ 27 rows).
#[inline(always)]
fn with_scratch<T>(dim: usize, f: impl FnOnce(&mut [f64]) -> T) -> T {
    let mut stack = [0.0; 32];
    if dim <= stack.len() {
        f(&mut stack[..dim])
    } else {
        f(&mut vec![0.0; dim])
    }
}

#[inline(always)]
fn aggregate(how: Aggregate, acc: f64, norm: f64) -> f64 {
    match how {
        Aggregate::Sum => acc + norm,
        Aggregate::Max => acc.max(norm),
    }
}

/// The shape of a group's blocks: `rows` × `bases` (J + 1), and how many of the J
/// columns a residual takes (`residual_into` zips a row's J entries with the masses, the
/// shorter deciding). A [`Fixed`] shape is known when the code is compiled, so the loops
/// over a block unroll into straight vector code; [`Sized`] is any other.
pub(super) trait Shape: Copy {
    fn rows(self) -> usize;
    fn bases(self) -> usize;
    fn terms(self, masses: usize) -> usize;
}

/// A block of `ROWS` × `BASES` and masses at least `BASES − 1` long.
#[derive(Clone, Copy)]
pub(super) struct Fixed<const ROWS: usize, const BASES: usize>;

impl<const ROWS: usize, const BASES: usize> Shape for Fixed<ROWS, BASES> {
    #[inline(always)]
    fn rows(self) -> usize {
        ROWS
    }
    #[inline(always)]
    fn bases(self) -> usize {
        BASES
    }
    #[inline(always)]
    fn terms(self, _masses: usize) -> usize {
        BASES - 1
    }
}

#[derive(Clone, Copy)]
pub(super) struct Sized {
    pub rows: usize,
    pub bases: usize,
}

impl Shape for Sized {
    #[inline(always)]
    fn rows(self) -> usize {
        self.rows
    }
    #[inline(always)]
    fn bases(self) -> usize {
        self.bases
    }
    #[inline(always)]
    fn terms(self, masses: usize) -> usize {
        (self.bases - 1).min(masses)
    }
}

/// `$body` with `$shape` bound to the [`Shape`] of blocks of `$rows` × `$bases` for a
/// residual of `$masses` masses: [`Fixed`] for the three rows of a `mean` or `peak`
/// block (a force or moment per sample) of one to eight counterweights, [`Sized`]
/// otherwise. Each arm is its own copy of `$body`.
macro_rules! with_shape {
    ($rows:expr, $bases:expr, $masses:expr, |$shape:ident| $body:expr) => {{
        use $crate::balancing::objective::{Fixed, Sized};
        let (rows, bases, masses): (usize, usize, usize) = ($rows, $bases, $masses);
        match (rows, bases) {
            (3, 2) if masses >= 1 => {
                let $shape = Fixed::<3, 2>;
                $body
            }
            (3, 3) if masses >= 2 => {
                let $shape = Fixed::<3, 3>;
                $body
            }
            (3, 4) if masses >= 3 => {
                let $shape = Fixed::<3, 4>;
                $body
            }
            (3, 5) if masses >= 4 => {
                let $shape = Fixed::<3, 5>;
                $body
            }
            (3, 6) if masses >= 5 => {
                let $shape = Fixed::<3, 6>;
                $body
            }
            (3, 7) if masses >= 6 => {
                let $shape = Fixed::<3, 7>;
                $body
            }
            (3, 8) if masses >= 7 => {
                let $shape = Fixed::<3, 8>;
                $body
            }
            (3, 9) if masses >= 8 => {
                let $shape = Fixed::<3, 9>;
                $body
            }
            _ => {
                let $shape = Sized { rows, bases };
                $body
            }
        }
    }};
}
pub(super) use with_shape;

/// |r|² of each of the [`LANES`] interleaved blocks of `run`: per lane r_i = M_i0 +
/// Σ_j M_ij μ_j left to right over the shape's terms, then Σ_i r_i² from the first row
/// (0 + r_0² is r_0², a square being never −0, as the first step of `sum` gives). No
/// operation is fused or reordered, so a lane is one block's numbers in any build.
#[inline(always)]
fn run_squares<S: Shape>(shape: S, run: &[f64], masses: &[f64]) -> f64x4 {
    let bases = shape.bases();
    let masses = &masses[..shape.terms(masses.len())];
    let cells = &run.as_chunks::<LANES>().0[..shape.rows() * bases];
    let mut squares = f64x4::ZERO;
    for row in cells.chunks_exact(bases) {
        let mut r = f64x4::new(row[0]);
        for (column, &mu) in row[1..].iter().zip(masses) {
            r += f64x4::new(*column) * mu;
        }
        squares += r * r;
    }
    squares
}

/// [`Group::blockwise_metric`] over the interleaved runs, continued from `acc`: each
/// lane's norm aggregated in block order. Compiled also for AVX2, where a run's lanes
/// fill one register.
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn lane_metric(
    dim: usize,
    bases: usize,
    lanes: &[f64],
    masses: &[f64],
    how: Aggregate,
    mut acc: f64,
) -> f64 {
    with_shape!(dim, bases, masses.len(), |shape| {
        for run in lanes.chunks_exact(dim * bases * LANES) {
            // Each lane's square root: correctly rounded, so four at once are the same.
            for norm in run_squares(shape, run, masses).sqrt().to_array() {
                acc = aggregate(how, acc, norm);
            }
        }
        acc
    })
}

/// The interleaved runs' |r|², in block order, onto `out`; built like [`lane_metric`].
#[multiversion::multiversion(targets("x86_64+avx2"))]
fn lane_squares(dim: usize, bases: usize, lanes: &[f64], masses: &[f64], out: &mut Vec<f64>) {
    with_shape!(dim, bases, masses.len(), |shape| {
        for run in lanes.chunks_exact(dim * bases * LANES) {
            out.extend(run_squares(shape, run, masses).to_array());
        }
    })
}

/// The objective over one evaluation profile, ready to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct Objective {
    pub metric: Metric,
    /// [force, moment]. Without normalisation the groups are scaled to the paper's units
    /// (moments in N·mm); normalised by the unbalanced values they are in N and N·m.
    pub groups: [Group; 2],
    /// F_ref (N) and T_ref (N·m) the terms are divided by.
    pub references: [f64; 2],
}

impl Objective {
    pub fn new(eval: &ProfileEvaluation, settings: &ObjectiveSettings) -> Objective {
        let scales = group_scales(settings.normalize);
        let mut groups = [0usize, 3].map(|first| {
            let scale = if first == 0 { scales[0] } else { scales[1] };
            build_group(eval, settings.metric, first, scale)
        });
        let zero = vec![0.0; eval.forms().counterweights()];
        let mut references = match settings.normalize {
            Normalize::Unbalanced => [1.0, 1.0],
            Normalize::None => PAPER_REFERENCES,
        };
        for (g, sigma) in groups
            .iter_mut()
            .zip([settings.force_weight, settings.moment_weight])
        {
            g.weight = sigma;
        }
        if settings.normalize == Normalize::Unbalanced {
            for (g, reference) in groups.iter_mut().zip(references.iter_mut()) {
                // A mechanism with no unbalanced force (or moment) has nothing to
                // normalise by: that term is then taken in its own unit.
                let unbalanced = g.metric(&zero);
                if unbalanced > 0.0 {
                    *reference = unbalanced;
                    g.weight /= unbalanced;
                }
            }
        }
        Objective {
            metric: settings.metric,
            groups,
            references,
        }
    }

    pub fn counterweights(&self) -> usize {
        self.groups[0].bases - 1
    }

    /// f(μ).
    pub fn value(&self, masses: &[f64]) -> f64 {
        self.groups
            .iter()
            .filter(|g| g.weight != 0.0)
            .map(|g| g.weight * g.metric(masses))
            .sum()
    }

    /// A curvature metric of f at μ: Σ_g w_g Σ_k A_kᵀA_k/|r_k| (J×J), the Hessian of the
    /// norms without their radial correction. Its eigenvectors are the objective's
    /// natural axes: a kinked valley (a norm that can reach zero) is a small-eigenvalue
    /// direction, which an axis-aligned simplex would have to discover.
    pub fn curvature(&self, masses: &[f64]) -> nalgebra::DMatrix<f64> {
        let j = self.counterweights();
        let mut out = nalgebra::DMatrix::zeros(j, j);
        for g in self.groups.iter().filter(|g| g.weight != 0.0) {
            let mut r = vec![0.0; g.dim];
            let floor = 1e-12 * g.metric(&vec![0.0; j]).max(f64::MIN_POSITIVE);
            for k in 0..g.count() {
                g.residual_into(k, masses, &mut r);
                let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt().max(floor);
                let m = g.block(k);
                let a = nalgebra::DMatrix::from_fn(g.dim, j, |i, c| m[i * g.bases + c + 1]);
                out += (a.transpose() * a) * (g.weight / norm);
            }
        }
        out
    }

    /// [F̄, T̄] at μ in the groups' units (N and N·m, or N·mm without normalisation).
    pub fn terms(&self, masses: &[f64]) -> [f64; 2] {
        [self.groups[0].metric(masses), self.groups[1].metric(masses)]
    }
}

/// The factors the force and moment groups are scaled by from N and N·m: to the paper's
/// units without normalisation, none otherwise (the reference divides the weight).
pub fn group_scales(normalize: Normalize) -> [f64; 2] {
    match normalize {
        Normalize::Unbalanced => [1.0, 1.0],
        Normalize::None => PAPER_REFERENCES.map(|r| 1.0 / r),
    }
}

fn build_group(eval: &ProfileEvaluation, metric: Metric, first: usize, scale: f64) -> Group {
    let bases = eval.forms().counterweights() + 1;
    match metric {
        Metric::Rms => {
            let rows: Vec<_> = (first..first + 3).map(|c| eval.forms().factor(c)).collect();
            let dim: usize = rows.iter().map(|r| r.nrows()).sum();
            let s = scale / (eval.forms().samples().max(1) as f64).sqrt();
            let mut blocks = Vec::with_capacity(dim * bases);
            for r in rows {
                for i in 0..r.nrows() {
                    blocks.extend((0..bases).map(|b| r[(i, b)] * s));
                }
            }
            Group::new(1.0, Aggregate::Sum, dim, bases, blocks)
        }
        Metric::Mean | Metric::Peak => {
            let d = &eval.decomposition;
            let n = d.samples();
            let s = match metric {
                Metric::Mean => scale / n.max(1) as f64,
                _ => scale,
            };
            let mut blocks = Vec::with_capacity(n * 3 * bases);
            for k in 0..n {
                for c in first..first + 3 {
                    blocks.extend((0..bases).map(|b| d.series(b, c)[k] * s));
                }
            }
            let aggregate = if metric == Metric::Mean {
                Aggregate::Sum
            } else {
                Aggregate::Max
            };
            Group::new(1.0, aggregate, 3, bases, blocks)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn group_strategy() -> impl Strategy<Value = (Group, Vec<f64>)> {
        // Shapes of `rms` (one block of up to 3(J+1) rows) and of `mean` / `peak` (three
        // rows a block, each J of 1…8 its own compiled shape, and J = 9 beyond them), with
        // block counts on both sides of whole runs of four; entries of every sign and
        // size, exact zeros among them.
        let entry =
            prop_oneof![6 => -1e3..1e3f64, 1 => -1e-9..1e-9f64, 1 => Just(0.0), 1 => Just(-0.0)];
        (1usize..8, 1usize..11, 0usize..23, any::<bool>()).prop_flat_map(
            move |(dim, bases, count, max)| {
                (
                    prop::collection::vec(entry.clone(), dim * bases * count),
                    prop::collection::vec(0.0..12.0f64, bases.saturating_sub(2)..bases + 1),
                )
                    .prop_map(move |(blocks, masses)| {
                        let how = if max { Aggregate::Max } else { Aggregate::Sum };
                        (Group::new(0.7, how, dim, bases, blocks), masses)
                    })
            },
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// The side-by-side evaluation is the one-block-at-a-time one, bit for bit, for
        /// either aggregate, any shape, and masses one fewer than the blocks' J, as many or
        /// one more (the zip of a row with the masses stops at the shorter); and so it
        /// stays after the blocks are divided.
        #[test]
        fn metric_is_the_blockwise_metric_bit_for_bit((mut g, masses) in group_strategy()) {
            let blockwise = g.blockwise_metric(0..g.count(), &masses, 0.0);
            prop_assert_eq!(g.metric(&masses).to_bits(), blockwise.to_bits());
            g.divide_blocks(3.7);
            let blockwise = g.blockwise_metric(0..g.count(), &masses, 0.0);
            prop_assert_eq!(g.metric(&masses).to_bits(), blockwise.to_bits());
            // Each block's |r|², as one block alone gives it.
            let mut squares = vec![f64::NAN; 3];
            g.squared_norms(&masses, &mut squares);
            prop_assert_eq!(squares.len(), g.count());
            let mut r = vec![0.0; g.dim];
            for (k, sq) in squares.iter().enumerate() {
                g.residual_into(k, &masses, &mut r);
                let alone: f64 = r.iter().map(|x| x * x).sum();
                prop_assert_eq!(sq.to_bits(), alone.to_bits(), "block {}", k);
            }
        }
    }

    /// A sample-per-block group of the preset's shape goes through the runs of four (the
    /// case the interleaving is for) and gives the blockwise sum and maximum.
    #[test]
    fn a_group_of_many_blocks_is_evaluated_side_by_side() {
        let (dim, bases, count) = (3, 5, 1_003);
        let blocks: Vec<f64> = (0..dim * bases * count)
            .map(|i| ((i * 7919) % 1000) as f64 / 137.0 - 3.5)
            .collect();
        let masses = [0.4, 1.9, 2.7, 0.05];
        for how in [Aggregate::Sum, Aggregate::Max] {
            let g = Group::new(1.0, how, dim, bases, blocks.clone());
            assert_eq!(g.lanes.len(), 1_000 * dim * bases);
            let blockwise = g.blockwise_metric(0..count, &masses, 0.0);
            assert_eq!(g.metric(&masses).to_bits(), blockwise.to_bits(), "{how:?}");
            assert!(blockwise > 0.0);
        }
    }
}
