//! `/analysis`: which vibration analyses run and with what settings, and the
//! ramp profiles (`/speeds/vs`, the response profile).

use super::super::error::{Checker, Rule};
use super::super::ranges::*;
use super::super::wire::{AnalysisDto, SpeedsDto, Toggle, VsDto};
use super::Limits;
use crate::domain::*;
use crate::units::{MM, rpm_to_rad_s};
use nalgebra::Vector3;

pub const MAX_ORDER: u32 = 64;

pub(crate) fn ramp(ck: &mut Checker, at: &str, v: &VsDto) -> SpeedProfile {
    ck.within(&format!("{at}/from_rpm"), v.from_rpm, &SPEED_RPM);
    ck.within(&format!("{at}/to_rpm"), v.to_rpm, &SPEED_RPM);
    ck.within(&format!("{at}/ramp_s"), v.ramp_s, &DURATION_S);
    ck.within(&format!("{at}/hold_s"), v.hold_s, &WAIT_S);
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
        if ck.within(&format!("{at}/f_min_hz"), f.f_min_hz, &FREQUENCY_HZ)
            & ck.within(&format!("{at}/f_max_hz"), f.f_max_hz, &FREQUENCY_HZ)
            && f.f_max_hz <= f.f_min_hz
        {
            ck.cross(
                Rule::IntervalOrder,
                format!("{at}/f_max_hz"),
                format!("must be > f_min_hz ({}), got {}", f.f_min_hz, f.f_max_hz),
            );
        }
        if !(MIN_FREQUENCY_POINTS..=limits.max_frequency_points).contains(&f.points) {
            ck.fail(
                format!("{at}/points"),
                format!(
                    "must be in {MIN_FREQUENCY_POINTS}..={} (the frequency-point cap), got {}",
                    limits.max_frequency_points, f.points
                ),
            );
        }
        if let Some(p) = &f.point_mm {
            ck.within_all(&format!("{at}/point_mm"), p, &COORDINATE_MM);
        }
        FrfSettings {
            f_min_hz: f.f_min_hz,
            f_max_hz: f.f_max_hz,
            points: f.points,
            point: f.point_mm.map(|p| Vector3::from(p) * MM),
            full_matrix: f.full_matrix,
            participation_output: ck.choice(
                &format!("{at}/participation_output"),
                &f.participation_output,
                "output",
                &Output::ALL,
                Output::Yx,
            ),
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
        ck.within(&format!("{at}/margin_pct"), c.margin_pct, &MARGIN_PCT);
        let vs = &speeds.vs;
        let range = c
            .rpm_range
            .unwrap_or([vs.from_rpm.min(vs.to_rpm), vs.from_rpm.max(vs.to_rpm)]);
        if ck.within_all(&format!("{at}/rpm_range"), &range, &SPEED_RPM) && range[1] <= range[0] {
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
        if ck.within(
            &format!("{at}/steady_window_s"),
            r.steady_window_s,
            &DURATION_S,
        ) && r.steady_window_s > profile.duration()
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
        if r.peaks > MAX_PEAKS {
            ck.fail(
                format!("{at}/peaks"),
                format!("must be in 0..={MAX_PEAKS}, got {}", r.peaks),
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
        ck.within(&format!("{at}/rpm"), rpm, &TURNING_RPM);
        // The default, 10 revolutions, may be too long at a very low speed: the sample
        // cap then names it.
        let window_s = match v.window_s {
            Some(w) => {
                ck.within(&format!("{at}/window_s"), w, &DURATION_S);
                w
            }
            None => 600.0 / rpm,
        };
        if let Some(settle) = v.settle_s {
            ck.within(&format!("{at}/settle_s"), settle, &WAIT_S);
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
