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
    pub blocks: Vec<f64>,
}

impl Group {
    pub fn count(&self) -> usize {
        self.blocks.len() / (self.dim * self.bases)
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
    pub fn metric(&self, masses: &[f64]) -> f64 {
        // The solvers call this for every evaluation: no allocation for the usual sizes
        // (an `rms` block has 3(J+1) ≤ 27 rows).
        let mut stack = [0.0; 32];
        let mut heap = Vec::new();
        let r: &mut [f64] = if self.dim <= stack.len() {
            &mut stack[..self.dim]
        } else {
            heap.resize(self.dim, 0.0);
            &mut heap
        };
        let mut acc: f64 = 0.0;
        for k in 0..self.count() {
            self.residual_into(k, masses, r);
            let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
            acc = match self.aggregate {
                Aggregate::Sum => acc + norm,
                Aggregate::Max => acc.max(norm),
            };
        }
        acc
    }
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
            Group {
                weight: 1.0,
                aggregate: Aggregate::Sum,
                dim,
                bases,
                blocks,
            }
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
            Group {
                weight: 1.0,
                aggregate: if metric == Metric::Mean {
                    Aggregate::Sum
                } else {
                    Aggregate::Max
                },
                dim: 3,
                bases,
                blocks,
            }
        }
    }
}
