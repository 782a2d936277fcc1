//! The vibration analyses of one job: the block's matrices once, then each
//! switched-on analysis, with the shaking wrench of the job's masses as excitation.

use crate::domain::{Case, Job, Link, SpeedProfile};
use crate::mechanism::{Decomposition, Frame, ProfileEvaluation};
use crate::vibration::{
    self, CriticalSpeeds, Discretised, FrequencyGrid, Frf, Modal, Start, System, Verification,
    VibrationError,
};
use nalgebra::Vector3;

/// What the switched-on analyses found, in SI; each is None when off.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VibrationOutcome {
    pub modal: Option<Modal>,
    /// The FRF at its driving point, given in the engine frame (m).
    pub frf: Option<(Frf, Vector3<f64>)>,
    pub critical_speeds: Option<CriticalSpeeds>,
    pub response: Option<ResponseOutcome>,
    /// The verification on the job's masses (the balanced excitation).
    pub verification: Option<Verification>,
    /// The same verification on the unbalanced excitation (no counterweights): a balanced
    /// block barely moves, so its verification compares rounding noise.
    pub verification_unbalanced: Option<Verification>,
}

/// The time response of the block to each excitation case, from rest.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseOutcome {
    /// Time step (s) of every series.
    pub dt: f64,
    pub cases: Vec<CaseResponse>,
}

/// One case's response at every time step.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseResponse {
    pub case: Case,
    /// Velocity of the centre of gravity along x, y, z (m/s).
    pub velocity: [Vec<f64>; 3],
    /// Angular velocity about x, y, z (rad/s).
    pub angular_velocity: [Vec<f64>; 3],
    /// The force each mount transmits to the ground, engine frame (N), per mount.
    pub mount_forces: Vec<Vec<Vector3<f64>>>,
}

/// Engine-frame position of mechanism 1's crank bearing O2 (m), the default FRF point.
pub fn crank_bearing(job: &Job) -> Vector3<f64> {
    Frame::new(&job.mechanism, &job.mechanism.placements[0]).position(Link::Crank, [0.0, 0.0])
}

/// Runs every analysis `job.analysis` switches on. `masses` are the balanced masses;
/// `cs_masses` the CS-optimised ones of a `compare` job.
pub fn analyse(
    job: &Job,
    masses: &[f64],
    cs_masses: Option<&[f64]>,
) -> Result<VibrationOutcome, VibrationError> {
    let settings = &job.analysis;
    if !settings.needs_block() {
        return Ok(VibrationOutcome::default());
    }
    let system = System::assemble(&job.block)?;
    let modal = vibration::modal(&system)?;
    let mut out = VibrationOutcome::default();
    if let Some(f) = &settings.frf {
        let point = f.point.unwrap_or_else(|| crank_bearing(job)) - job.block.cog;
        let grid = FrequencyGrid {
            f_min_hz: f.f_min_hz,
            f_max_hz: f.f_max_hz,
            points: f.points,
        };
        let frf = vibration::frf(
            &system,
            point,
            &grid,
            f.full_matrix,
            &modal,
            f.participation_output,
        )?;
        out.frf = Some((frf, point + job.block.cog));
    }
    if let Some(c) = &settings.critical_speeds {
        out.critical_speeds = Some(vibration::critical_speeds(
            &modal,
            c.max_order,
            c.speed_range,
            c.margin_pct,
        )?);
    }
    if let Some(r) = &settings.response {
        out.response = Some(response(job, &system, r.profile, masses, cs_masses)?);
    }
    if let Some(v) = &settings.verification {
        // One revolution sampled at a step that divides it exactly, close to 1/fs.
        let revolution = v.revolution_s;
        let steps = (revolution * job.sample_rate).round().max(8.0);
        let rate = steps / revolution;
        let profile = SpeedProfile::Constant {
            omega: v.omega,
            duration: revolution,
        };
        let d = Decomposition::compute(
            &job.mechanism,
            &job.counterweights,
            &job.block.cog,
            &profile,
            rate,
        );
        let discretised = Discretised::new(&system, 1.0 / rate)?;
        let start = match v.settle_s {
            Some(settle_s) => Start::Rest { settle_s },
            None => Start::PeriodicSteadyState,
        };
        let verify = |masses: &[f64]| {
            vibration::verification(
                &system,
                &discretised,
                &d.wrench_samples(masses),
                revolution,
                start,
                v.window_s,
            )
        };
        out.verification = Some(verify(masses)?);
        out.verification_unbalanced = Some(verify(&vec![0.0; masses.len()])?);
    }
    if settings.modal {
        out.modal = Some(modal);
    }
    Ok(out)
}

/// Simulates each excitation case from rest over the response profile.
fn response(
    job: &Job,
    system: &System,
    profile: SpeedProfile,
    masses: &[f64],
    cs_masses: Option<&[f64]>,
) -> Result<ResponseOutcome, VibrationError> {
    let eval = ProfileEvaluation::new(job, profile);
    let d = &eval.decomposition;
    let dt = 1.0 / job.sample_rate;
    let discretised = Discretised::new(system, dt)?;
    let zero = vec![0.0; masses.len()];
    let mut cases = vec![
        (Case::Unbalanced, zero.as_slice()),
        (Case::Balanced, masses),
    ];
    if let Some(cs) = cs_masses {
        cases.push((Case::CsBalanced, cs));
    }
    let cases = cases
        .into_iter()
        .map(|(case, masses)| {
            let states = vibration::simulate(&discretised, &d.wrench_samples(masses))?;
            Ok(CaseResponse {
                case,
                velocity: std::array::from_fn(|c| states.iter().map(|z| z[6 + c]).collect()),
                angular_velocity: std::array::from_fn(|c| {
                    states.iter().map(|z| z[9 + c]).collect()
                }),
                mount_forces: vibration::mount_forces(system, &states),
            })
        })
        .collect::<Result<_, VibrationError>>()?;
    Ok(ResponseOutcome { dt, cases })
}
