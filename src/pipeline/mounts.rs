//! A mount design: the excitation's harmonics at the design speed (one crank revolution
//! of the shaking wrench with the counterweights at their `mass_kg`), the optimisation,
//! and the usual vibration analyses on the optimised block.

use super::RunError;
use super::analysis::{VibrationOutcome, analyse};
use crate::balancing::Control;
use crate::domain::{Job, MountDesign, SpeedProfile};
use crate::mechanism::Decomposition;
use crate::mounts::{DesignSpace, Harmonics, MountOptimisation, optimise_mounts};
use std::f64::consts::PI;

/// What a mount design found, in SI.
#[derive(Debug, Clone, PartialEq)]
pub struct MountsOutcome {
    pub space: DesignSpace,
    pub optimisation: MountOptimisation,
    /// The job with the optimised mounts.
    pub optimized_job: Job,
    /// The analyses the job switches on, run on the optimised block.
    pub vibration: VibrationOutcome,
    /// Harmonics of the excitation the transmitted forces sum.
    pub harmonics: usize,
}

/// One revolution of the shaking wrench at the constant crank speed `omega` (rad/s),
/// with `masses` on the counterweights, sampled at a step that divides it exactly, close
/// to 1/`job.sample_rate`; and its duration (s).
pub fn revolution_wrench(job: &Job, omega: f64, masses: &[f64]) -> (Vec<[f64; 6]>, f64) {
    let revolution = 2.0 * PI / omega;
    let steps = (revolution * job.sample_rate).round().max(8.0);
    let rate = steps / revolution;
    let profile = SpeedProfile::Constant {
        omega,
        duration: revolution,
    };
    let d = Decomposition::compute(
        &job.mechanism,
        &job.counterweights,
        &job.block.cog,
        &profile,
        rate,
    );
    let period: Vec<[f64; 6]> = d.wrench_samples(masses);
    let duration = period.len() as f64 / rate;
    (period, duration)
}

/// The design space of `job`'s block under `design`.
pub fn design_space(job: &Job, design: &MountDesign) -> DesignSpace {
    DesignSpace {
        block: job.block.clone(),
        orientations: design.orientations.clone(),
        variables: design.variables.clone(),
    }
}

/// Optimises the mounts, then analyses the block on the optimised mounts.
pub fn design_mounts(
    job: &Job,
    design: &MountDesign,
    control: &Control,
) -> Result<MountsOutcome, RunError> {
    let masses = job.given_masses();
    let (period, duration) = revolution_wrench(job, design.report_omega, &masses);
    let harmonics = Harmonics::new(&period, duration);
    let space = design_space(job, design);
    let optimisation = optimise_mounts(&space, design, &harmonics, control)?;
    let optimized_job = Job {
        block: space.block(&optimisation.optimized.point),
        ..job.clone()
    };
    let vibration = analyse(&optimized_job, &masses, None)?;
    Ok(MountsOutcome {
        space,
        optimisation,
        optimized_job,
        vibration,
        harmonics: harmonics.terms.len(),
    })
}
