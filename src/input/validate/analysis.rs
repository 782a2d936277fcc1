//! `/analysis`: which vibration analyses run and with what settings (SPEC §4), and the
//! ramp profiles (`/speeds/vs`, the response profile).

use super::super::error::{Checker, Rule};
use super::super::wire::{AnalysisDto, SpeedsDto, Toggle, VsDto};
use super::Limits;
use crate::domain::*;
use crate::units::{MM, rpm_to_rad_s};
use nalgebra::Vector3;

pub const MAX_ORDER: u32 = 64;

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
    limits: &Limits,
) -> AnalysisSettings {
    let Some(a) = a.settings() else {
        return AnalysisSettings::none();
    };
    let frf = a.frf.settings().map(|f| {
        let at = "/analysis/frf";
        if ck.positive(&format!("{at}/f_min_hz"), f.f_min_hz)
            && ck.finite(&format!("{at}/f_max_hz"), f.f_max_hz)
            && f.f_max_hz <= f.f_min_hz
        {
            ck.cross(
                Rule::IntervalOrder,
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
        FrfSettings {
            f_min_hz: f.f_min_hz,
            f_max_hz: f.f_max_hz,
            points: f.points,
            point: f.point_mm.map(|p| Vector3::from(p) * MM),
            full_matrix: f.full_matrix,
            participation_output: f.participation_output,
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
            ck.cross(
                Rule::IntervalOrder,
                format!("{at}/rpm_range"),
                format!("must be [from, to] with to > from, got {range:?}"),
            );
        }
        CriticalSettings {
            max_order: c.max_order,
            margin_pct: c.margin_pct,
            speed_range: (rpm_to_rad_s(range[0]), rpm_to_rad_s(range[1])),
        }
    });
    let response = a.response.settings().map(|r| {
        let at = "/analysis/response";
        let profile = ramp(ck, &format!("{at}/profile"), &r.profile);
        if ck.positive(&format!("{at}/steady_window_s"), r.steady_window_s)
            && r.steady_window_s > profile.duration()
            && profile.duration().is_finite()
        {
            ck.cross(
                Rule::SteadyWindow,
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
            omega: rpm_to_rad_s(rpm),
            revolution_s: 60.0 / rpm,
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
