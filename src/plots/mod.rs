//! Plots of a result document as SVG (plotters' SVG backend, no font feature: no system
//! libraries; the SVG names a generic `sans-serif` family and the viewer lays out the
//! text). Each plot is a pure function from the [`ResultDocument`] to the SVG text.
//!
//! | name | what | axes |
//! | --- | --- | --- |
//! | `forces` | Fx, Fy, Fz unbalanced vs balanced (Figs. 3–4) | time (s), N |
//! | `moments` | Tx, Ty, Tz unbalanced vs balanced (Figs. 3–4) | time (s), N·mm |
//! | `convergence` | best objective per iteration, certified optimum | iteration, objective |
//! | `frf` | mobility magnitude and phase of Yx, Yy, Yz (Fig. 6) | Hz, dB re 1 (m/s)/N and ° |
//! | `modes` | the mounts' box displaced per mode (Fig. 5) | mm |
//! | `participation` | each mode's part of one output (Fig. 7) | Hz, dB re 1 (m/s)/N |
//! | `velocity` | COG velocities per response case (Figs. 8, 11) | time (s), mm/s |
//! | `spectrum` | their amplitude spectra (Fig. 10) | Hz, mm/s |
//! | `angular_velocity` | the block's angular velocities per response case | time (s), rad/s |
//! | `mount_forces` | the force each mount transmits, per response case | time (s), N |
//! | `campbell` | orders vs speed against f_n, safe bands | rpm, Hz |
//! | `tradeoff` | the force–moment front, unbalanced, 0.5/0.5 optimum, knee | ratios to unbalanced |
//! | `decoupling` | kinetic energy per mode and DOF, initial and optimised mounts | mode, DOF (%) |

pub mod campbell;
pub mod chart;
pub mod convergence;
pub mod decoupling;
pub mod frf;
pub mod modes;
pub mod traces;
pub mod tradeoff;

use crate::domain::Case;
pub use crate::domain::Profile;
use crate::report::{ResponseCase, ResultDocument};
use serde::{Deserialize, Serialize};
use traces::Wrench;
use utoipa::ToSchema;

#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The result holds no data for this plot.
    #[error("{0}")]
    Missing(String),
    #[error("drawing failed: {0}")]
    Draw(String),
}

/// A plot, served as `/v1/jobs/{id}/plots/{name}.svg`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum PlotName {
    Forces,
    Moments,
    Convergence,
    Frf,
    Modes,
    Participation,
    Velocity,
    Spectrum,
    AngularVelocity,
    MountForces,
    Campbell,
    Tradeoff,
    Decoupling,
}

impl PlotName {
    pub const ALL: [PlotName; 13] = [
        PlotName::Forces,
        PlotName::Moments,
        PlotName::Convergence,
        PlotName::Frf,
        PlotName::Modes,
        PlotName::Participation,
        PlotName::Velocity,
        PlotName::Spectrum,
        PlotName::AngularVelocity,
        PlotName::MountForces,
        PlotName::Campbell,
        PlotName::Tradeoff,
        PlotName::Decoupling,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            PlotName::Forces => "forces",
            PlotName::Moments => "moments",
            PlotName::Convergence => "convergence",
            PlotName::Frf => "frf",
            PlotName::Modes => "modes",
            PlotName::Participation => "participation",
            PlotName::Velocity => "velocity",
            PlotName::Spectrum => "spectrum",
            PlotName::AngularVelocity => "angular_velocity",
            PlotName::MountForces => "mount_forces",
            PlotName::Campbell => "campbell",
            PlotName::Tradeoff => "tradeoff",
            PlotName::Decoupling => "decoupling",
        }
    }

    pub fn parse(name: &str) -> Option<PlotName> {
        PlotName::ALL.into_iter().find(|p| p.as_str() == name)
    }

    pub fn title(self) -> &'static str {
        match self {
            PlotName::Forces => "Shaking forces, unbalanced vs balanced",
            PlotName::Moments => "Shaking moments, unbalanced vs balanced",
            PlotName::Convergence => "Solver convergence",
            PlotName::Frf => "Mobility FRF, magnitude and phase",
            PlotName::Modes => "Mode shapes",
            PlotName::Participation => "Modal participation",
            PlotName::Velocity => "Velocity response, unbalanced vs balanced",
            PlotName::Spectrum => "Velocity amplitude spectra",
            PlotName::AngularVelocity => "Angular velocity, unbalanced vs balanced",
            PlotName::MountForces => "Mount forces, unbalanced vs balanced",
            PlotName::Campbell => "Campbell diagram",
            PlotName::Tradeoff => "Force–moment front",
            PlotName::Decoupling => "Mount design: mode decoupling",
        }
    }

    /// Width and height (px) when the request names none.
    pub fn default_size(self) -> (u32, u32) {
        match self {
            PlotName::Forces
            | PlotName::Moments
            | PlotName::Velocity
            | PlotName::Spectrum
            | PlotName::AngularVelocity => (900, 900),
            PlotName::MountForces => (900, 1100),
            PlotName::Frf => (900, 700),
            PlotName::Modes => (1050, 720),
            PlotName::Convergence | PlotName::Participation | PlotName::Campbell => (900, 560),
            PlotName::Tradeoff => (900, 700),
            PlotName::Decoupling => (1100, 460),
        }
    }

    /// Ok when `data` holds what this plot draws; else why not.
    pub fn check(self, data: &ResultDocument) -> Result<(), PlotError> {
        match self {
            PlotName::Forces | PlotName::Moments => traces::profile_traces(data, Profile::Vs)
                .or_else(|_| traces::profile_traces(data, Profile::Cs))
                .map(|_| ()),
            PlotName::Convergence => convergence::check(data),
            PlotName::Frf => frf::check_frf(data),
            PlotName::Modes => modes::check(data),
            PlotName::Participation => frf::check_participation(data),
            PlotName::Velocity => traces::check_velocity(data),
            PlotName::Spectrum => traces::check_spectrum(data),
            PlotName::AngularVelocity | PlotName::MountForces => traces::check_velocity(data),
            PlotName::Campbell => campbell::check(data),
            PlotName::Tradeoff => tradeoff::check(data),
            PlotName::Decoupling => decoupling::check(data),
        }
    }
}

/// Bounds of a requested width or height (px).
pub const MIN_SIZE_PX: u32 = 200;
pub const MAX_SIZE_PX: u32 = 4000;

#[derive(Debug, Clone, Copy, Default)]
pub struct Options {
    pub profile: Profile,
    pub width: Option<u32>,
    pub height: Option<u32>,
}

/// The natural frequencies (Hz) in mode order: from the modal section, else from the
/// FRF's Table 5.
pub fn natural_frequencies_hz(data: &ResultDocument) -> Vec<f64> {
    match (&data.modal, &data.frf) {
        (Some(m), _) if !m.modes.is_empty() => m.modes.iter().map(|m| m.frequency_hz).collect(),
        (_, Some(f)) => f.table.iter().map(|r| r.modal_hz).collect(),
        _ => Vec::new(),
    }
}

/// Every response case present, in drawing order.
pub fn response_cases(data: &ResultDocument) -> Vec<(Case, &ResponseCase)> {
    data.response
        .iter()
        .flat_map(|r| {
            [
                (Case::Unbalanced, Some(&r.unbalanced)),
                (Case::Balanced, Some(&r.balanced)),
                (Case::CsBalanced, r.cs_balanced.as_ref()),
            ]
        })
        .filter_map(|(case, c)| c.map(|c| (case, c)))
        .collect()
}

/// The plots `data` can draw, in [`PlotName::ALL`] order.
pub fn available(data: &ResultDocument) -> Vec<PlotName> {
    PlotName::ALL
        .into_iter()
        .filter(|p| p.check(data).is_ok())
        .collect()
}

/// Draws `name` from `data` as an SVG document.
pub fn render(
    name: PlotName,
    data: &ResultDocument,
    options: &Options,
) -> Result<String, PlotError> {
    let (w, h) = name.default_size();
    let size = (options.width.unwrap_or(w), options.height.unwrap_or(h));
    match name {
        PlotName::Forces => traces::wrench(data, Wrench::Forces, options.profile, size),
        PlotName::Moments => traces::wrench(data, Wrench::Moments, options.profile, size),
        PlotName::Convergence => convergence::convergence(data, size),
        PlotName::Frf => frf::mobility(data, size),
        PlotName::Modes => modes::mode_shapes(data, size),
        PlotName::Participation => frf::participation(data, size),
        PlotName::Velocity => traces::velocity(data, size),
        PlotName::Spectrum => traces::spectrum(data, size),
        PlotName::AngularVelocity => traces::angular_velocity(data, size),
        PlotName::MountForces => traces::mount_forces(data, size),
        PlotName::Campbell => campbell::campbell(data, size),
        PlotName::Tradeoff => tradeoff::front(data, size),
        PlotName::Decoupling => decoupling::decoupling(data, size),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_match_their_serde_form() {
        for p in PlotName::ALL {
            assert_eq!(PlotName::parse(p.as_str()), Some(p));
            assert_eq!(
                serde_json::to_value(p).unwrap(),
                serde_json::Value::String(p.as_str().into())
            );
        }
        assert_eq!(PlotName::parse("Forces"), None);
    }

    #[test]
    fn an_empty_result_can_draw_nothing_and_says_why() {
        let data: ResultDocument =
            serde_json::from_value(serde_json::json!({"kind": "analyze"})).unwrap();
        assert!(available(&data).is_empty());
        for p in PlotName::ALL {
            match render(p, &data, &Options::default()) {
                Err(PlotError::Missing(why)) => assert!(why.contains("no "), "{p:?}: {why}"),
                other => panic!("{p:?}: {other:?}"),
            }
        }
    }
}
