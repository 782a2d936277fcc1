//! The `analysis` section: which vibration analyses run and with what settings (SPEC §4),
//! validated and in SI.

use super::domain::SpeedProfile;
use super::error::Checker;
use super::wire::{AnalysisDto, SpeedsDto, Toggle, VsDto};
use crate::units::{MM, rpm_to_rad_s};
use nalgebra::Vector3;

#[derive(Debug, Clone, PartialEq)]
pub struct FrfSettings {
    pub f_min_hz: f64,
    pub f_max_hz: f64,
    pub points: usize,
    /// Driving point in the engine frame (m); None: the crank bearing of mechanism 1.
    pub point: Option<Vector3<f64>>,
    pub full_matrix: bool,
    /// 0, 1, 2 for Yx, Yy, Yz.
    pub participation_output: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct CriticalSettings {
    pub max_order: u32,
    pub margin_pct: f64,
    pub rpm_range: (f64, f64),
}

#[derive(Debug, Clone, PartialEq)]
pub struct ResponseSettings {
    pub profile: SpeedProfile,
    /// The profile as given, for the report.
    pub profile_rpm: VsDto,
    pub steady_window_s: f64,
    pub peaks: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct VerificationSettings {
    pub rpm: f64,
    pub window_s: f64,
    /// None: start from the periodic steady state.
    pub settle_s: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisSettings {
    pub modal: bool,
    pub frf: Option<FrfSettings>,
    pub critical_speeds: Option<CriticalSettings>,
    pub response: Option<ResponseSettings>,
    pub verification: Option<VerificationSettings>,
}

pub const MAX_ORDER: u32 = 64;

impl AnalysisSettings {
    /// Whether anything needs the block's mass, stiffness and damping matrices.
    pub fn needs_block(&self) -> bool {
        self.modal
            || self.frf.is_some()
            || self.critical_speeds.is_some()
            || self.response.is_some()
            || self.verification.is_some()
    }

    /// Time steps the response and verification integrate at `sample_rate`.
    pub fn time_steps(&self, sample_rate: f64) -> usize {
        let response = self
            .response
            .as_ref()
            .map_or(0, |r| r.profile.sample_count(sample_rate));
        let verification = self.verification.as_ref().map_or(0, |v| {
            ((v.settle_s.unwrap_or(0.0) + v.window_s) * sample_rate).round() as usize
        });
        response + verification
    }
}

pub(crate) fn ramp(ck: &mut Checker, at: &str, v: &VsDto) -> SpeedProfile {
    ck.non_negative(&format!("{at}/from_rpm"), v.from_rpm);
    ck.non_negative(&format!("{at}/to_rpm"), v.to_rpm);
    ck.positive(&format!("{at}/ramp_s"), v.ramp_s);
    ck.non_negative(&format!("{at}/hold_s"), v.hold_s);
    SpeedProfile::Ramp {
        omega_from: rpm_to_rad_s(v.from_rpm),
        omega_to: rpm_to_rad_s(v.to_rpm),
        ramp: v.ramp_s,
        hold: v.hold_s,
    }
}

pub(crate) fn check_analysis(
    ck: &mut Checker,
    a: &Toggle<AnalysisDto>,
    speeds: &SpeedsDto,
    limits: &super::validate::Limits,
) -> AnalysisSettings {
    let Some(a) = a.settings() else {
        return AnalysisSettings {
            modal: false,
            frf: None,
            critical_speeds: None,
            response: None,
            verification: None,
        };
    };
    let frf = a.frf.settings().map(|f| {
        let at = "/analysis/frf";
        if ck.positive(&format!("{at}/f_min_hz"), f.f_min_hz)
            && ck.finite(&format!("{at}/f_max_hz"), f.f_max_hz)
            && f.f_max_hz <= f.f_min_hz
        {
            ck.fail(
                format!("{at}/f_max_hz"),
                format!("must be > f_min_hz ({}), got {}", f.f_min_hz, f.f_max_hz),
            );
        }
        if !(2..=limits.max_frequency_points).contains(&f.points) {
            ck.fail(
                format!("{at}/points"),
                format!(
                    "must be in 2..={} (the frequency-point cap), got {}",
                    limits.max_frequency_points, f.points
                ),
            );
        }
        if let Some(p) = &f.point_mm {
            ck.finite_all(&format!("{at}/point_mm"), p);
        }
        let participation_output = ["Yx", "Yy", "Yz"]
            .iter()
            .position(|n| *n == f.participation_output);
        if participation_output.is_none() {
            ck.fail(
                format!("{at}/participation_output"),
                format!(
                    "must be one of Yx, Yy, Yz, got '{}'",
                    f.participation_output
                ),
            );
        }
        FrfSettings {
            f_min_hz: f.f_min_hz,
            f_max_hz: f.f_max_hz,
            points: f.points,
            point: f.point_mm.map(|p| Vector3::from(p) * MM),
            full_matrix: f.full_matrix,
            participation_output: participation_output.unwrap_or(0),
        }
    });
    let critical_speeds = a.critical_speeds.settings().map(|c| {
        let at = "/analysis/critical_speeds";
        if !(1..=MAX_ORDER).contains(&c.max_order) {
            ck.fail(
                format!("{at}/max_order"),
                format!("must be in 1..={MAX_ORDER}, got {}", c.max_order),
            );
        }
        if ck.non_negative(&format!("{at}/margin_pct"), c.margin_pct) && c.margin_pct >= 100.0 {
            ck.fail(
                format!("{at}/margin_pct"),
                format!("must be < 100, got {}", c.margin_pct),
            );
        }
        let vs = &speeds.vs;
        let range = c
            .rpm_range
            .unwrap_or([vs.from_rpm.min(vs.to_rpm), vs.from_rpm.max(vs.to_rpm)]);
        if ck.non_negative(&format!("{at}/rpm_range/0"), range[0])
            && ck.finite(&format!("{at}/rpm_range/1"), range[1])
            && range[1] <= range[0]
        {
            ck.fail(
                format!("{at}/rpm_range"),
                format!("must be [from, to] with to > from, got {range:?}"),
            );
        }
        CriticalSettings {
            max_order: c.max_order,
            margin_pct: c.margin_pct,
            rpm_range: (range[0], range[1]),
        }
    });
    let response = a.response.settings().map(|r| {
        let at = "/analysis/response";
        let profile = ramp(ck, &format!("{at}/profile"), &r.profile);
        if ck.positive(&format!("{at}/steady_window_s"), r.steady_window_s)
            && r.steady_window_s > profile.duration()
            && profile.duration().is_finite()
        {
            ck.fail(
                format!("{at}/steady_window_s"),
                format!(
                    "must not exceed the profile's duration ({} s), got {}",
                    profile.duration(),
                    r.steady_window_s
                ),
            );
        }
        if r.peaks > 100 {
            ck.fail(
                format!("{at}/peaks"),
                format!("must be in 0..=100, got {}", r.peaks),
            );
        }
        ResponseSettings {
            profile,
            profile_rpm: r.profile.clone(),
            steady_window_s: r.steady_window_s,
            peaks: r.peaks,
        }
    });
    let verification = a.verification.settings().map(|v| {
        let at = "/analysis/verification";
        let rpm = v.rpm.unwrap_or(speeds.cs.rpm);
        ck.positive(&format!("{at}/rpm"), rpm);
        let window_s = v
            .window_s
            .unwrap_or(if rpm > 0.0 { 600.0 / rpm } else { 0.0 });
        ck.positive(&format!("{at}/window_s"), window_s);
        if let Some(settle) = v.settle_s {
            ck.non_negative(&format!("{at}/settle_s"), settle);
        }
        VerificationSettings {
            rpm,
            window_s,
            settle_s: v.settle_s,
        }
    });
    AnalysisSettings {
        modal: a.modal.settings().is_some(),
        frf,
        critical_speeds,
        response,
        verification,
    }
}
