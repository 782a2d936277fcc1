//! The vibration analyses of one job (SPEC §4): the block's matrices once, then each
//! switched-on analysis, with the shaking wrench of the job's masses as excitation.

use crate::evaluation::ProfileEvaluation;
use crate::mechanism::{Decomposition, Frame};
use crate::model::{Job, Link, SpeedProfile};
use crate::report::vibration::*;
use crate::units::MM;
use crate::vibration::{
    self, Direction, Discretised, FrequencyGrid, Start, SummaryOptions, System, VibrationError,
};
use std::collections::BTreeMap;

/// The wrench samples F0 + Σ μ_j G_j of a decomposition.
fn excitation(d: &Decomposition, masses: &[f64]) -> Vec<[f64; 6]> {
    (0..d.samples()).map(|k| d.wrench(masses, k)).collect()
}

/// Engine-frame position of mechanism 1's crank bearing O2 (m), the default FRF point.
pub fn crank_bearing(job: &Job) -> nalgebra::Vector3<f64> {
    Frame::new(&job.mechanism, &job.mechanism.placements[0]).position(Link::Crank, [0.0, 0.0])
}

/// Runs every analysis `job.analysis` switches on. `masses` are the balanced masses;
/// `cs_masses` the CS-optimised ones of a `compare` job.
pub fn analyse(
    job: &Job,
    masses: &[f64],
    cs_masses: Option<&[f64]>,
) -> Result<VibrationSections, VibrationError> {
    let settings = &job.analysis;
    if !settings.needs_block() {
        return Ok(VibrationSections::default());
    }
    let system = System::assemble(&job.block)?;
    let modal = vibration::modal(&system)?;
    let mut out = VibrationSections::default();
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
            Direction::ALL[f.participation_output],
        )?;
        let engine_point = (point + job.block.cog) / MM;
        out.frf = Some(FrfSection::new(frf, engine_point.into()));
    }
    if let Some(c) = &settings.critical_speeds {
        let cs = vibration::critical_speeds(&modal, c.max_order, c.rpm_range, c.margin_pct)?;
        out.critical_speeds = Some(CriticalSpeedsSection {
            rpm_range: [c.rpm_range.0, c.rpm_range.1],
            max_order: c.max_order,
            margin_pct: c.margin_pct,
            crossings: cs.crossings,
            safe_bands_rpm: cs.safe_bands_rpm,
        });
    }
    let dt = 1.0 / job.sample_rate;
    if let Some(r) = &settings.response {
        let eval = ProfileEvaluation::new(job, r.profile);
        let d = &eval.decomposition;
        let discretised = Discretised::new(&system, dt)?;
        let zero = vec![0.0; masses.len()];
        let mut cases: Vec<(&str, Vec<[f64; 6]>)> = vec![
            ("unbalanced", excitation(d, &zero)),
            ("balanced", excitation(d, masses)),
        ];
        if let Some(cs) = cs_masses {
            cases.push(("cs_balanced", excitation(d, cs)));
        }
        let refs: Vec<(&str, &[[f64; 6]])> =
            cases.iter().map(|(n, e)| (*n, e.as_slice())).collect();
        let options = SummaryOptions {
            steady_window_s: r.steady_window_s,
            max_points: job.max_points,
            peaks: r.peaks,
            spectrum_max_hz: SummaryOptions::default()
                .spectrum_max_hz
                .min(0.5 * job.sample_rate),
        };
        let summaries = vibration::response_cases(&system, &discretised, &refs, &options)?;
        let mut reduction_pct = BTreeMap::new();
        let mut by_name: BTreeMap<&'static str, ResponseCase> = BTreeMap::new();
        for case in summaries {
            let name: &'static str = match case.name.as_str() {
                "unbalanced" => "unbalanced",
                "balanced" => "balanced",
                _ => "cs_balanced",
            };
            if let Some(red) = &case.reduction {
                reduction_pct.insert(
                    name,
                    ResponseReduction {
                        velocity: Xyz::from_array(red.velocity_pct),
                        angular_velocity: Xyz::from_array(red.angular_velocity_pct),
                        mount_force: red.mount_force_pct.clone(),
                    },
                );
            }
            by_name.insert(name, ResponseCase::new(case));
        }
        out.response = Some(ResponseSection {
            profile: r.profile_rpm.clone(),
            dt_s: dt,
            unbalanced: by_name.remove("unbalanced").expect("unbalanced case"),
            balanced: by_name.remove("balanced").expect("balanced case"),
            cs_balanced: by_name.remove("cs_balanced"),
            reduction_pct,
        });
    }
    if let Some(v) = &settings.verification {
        // One revolution sampled at a step that divides it exactly, close to 1/fs.
        let revolution = 60.0 / v.rpm;
        let steps = (revolution * job.sample_rate).round().max(8.0);
        let rate = steps / revolution;
        let profile = SpeedProfile::Constant {
            omega: crate::units::rpm_to_rad_s(v.rpm),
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
        let result = vibration::verification(
            &system,
            &discretised,
            &excitation(&d, masses),
            v.rpm,
            start,
            v.window_s,
        )?;
        out.verification = Some(VerificationSection::new(result));
    }
    if settings.modal {
        out.modal = Some(ModalSection {
            modes: modal.modes,
            mount_positions_mm: job
                .block
                .mounts
                .iter()
                .map(|m| (m.position / MM).into())
                .collect(),
        });
    }
    Ok(out)
}
