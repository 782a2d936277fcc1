//! The ablation the precomputation is measured against: an objective that re-runs the
//! kinematics over every sample for every evaluation, as a direct implementation of the
//! paper would. Same value as [`Objective`] with `metric: rms` (to rounding), hundreds of
//! times the cost; used by the benchmarks and tests only.

use super::objective::{Objective, group_scales};
use super::solvers::Cost;
use crate::domain::{Counterweight, Job, Mechanism, Normalize, SpeedProfile};
use crate::mechanism::Decomposition;
use nalgebra::Vector3;

pub struct ResimulatedRms {
    mechanism: Mechanism,
    counterweights: Vec<Counterweight>,
    cog: Vector3<f64>,
    profile: SpeedProfile,
    sample_rate: f64,
    /// σ1/F_ref and σ2/T_ref of the precomputed objective (moment in its unit).
    weights: [f64; 2],
    moment_unit: f64,
}

impl ResimulatedRms {
    /// Mirrors `objective`, which must use `metric: rms` and `normalize`, on the job's
    /// mechanism.
    pub fn new(
        job: &Job,
        profile: SpeedProfile,
        objective: &Objective,
        normalize: Normalize,
    ) -> Self {
        ResimulatedRms {
            mechanism: job.mechanism.clone(),
            counterweights: job.counterweights.clone(),
            cog: job.block.cog,
            profile,
            sample_rate: job.sample_rate,
            weights: [objective.groups[0].weight, objective.groups[1].weight],
            moment_unit: group_scales(normalize)[1],
        }
    }
}

impl Cost for ResimulatedRms {
    fn value(&self, masses: &[f64]) -> f64 {
        let d = Decomposition::compute(
            &self.mechanism,
            &self.counterweights,
            &self.cog,
            &self.profile,
            self.sample_rate,
        );
        let n = d.samples().max(1) as f64;
        let (mut f2, mut t2) = (0.0, 0.0);
        for k in 0..d.samples() {
            let w = d.wrench(masses, k);
            f2 += w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
            t2 += w[3] * w[3] + w[4] * w[4] + w[5] * w[5];
        }
        self.weights[0] * (f2 / n).sqrt() + self.weights[1] * self.moment_unit * (t2 / n).sqrt()
    }
}
