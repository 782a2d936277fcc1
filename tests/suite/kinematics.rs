//! Analytic kinematics against finite differences of the analytic positions, and the
//! shaking wrench against the momentum it is the rate of change of.

use crate::support;

use dcr::domain::{Branch, Link, Linkage};
use dcr::mechanism::bodies::{body_states, momenta, shaking_wrench};
use dcr::mechanism::{CrankMotion, Decomposition, FourBarState, ProfileEvaluation};
use nalgebra::Complex;
use proptest::prelude::*;
use serde_json::json;

/// A random Grashof crank-rocker: b, c, d in [0.1, 1] m and the crank a strictly below
/// both bounds d − |b − c| and b + c − d that keep |O4 − A| reachable.
fn linkage() -> impl Strategy<Value = Linkage> {
    (
        0.1f64..1.0,
        0.1f64..1.0,
        0.1f64..1.0,
        0.05f64..0.95,
        any::<bool>(),
    )
        .prop_filter_map("not a crank-rocker", |(b, c, d, frac, open)| {
            let room = (d - (b - c).abs()).min(b + c - d);
            (room > 0.02).then_some(Linkage {
                crank: frac * room,
                coupler: b,
                rocker_joint: c,
                ground: d,
                branch: if open { Branch::Open } else { Branch::Crossed },
            })
        })
}

/// θ2(t) = θ0 + ω t + α t²/2, so that ω and α are the exact crank derivatives at t = 0.
fn at(link: &Linkage, theta0: f64, omega: f64, alpha: f64, t: f64) -> FourBarState {
    FourBarState::solve(
        link,
        theta0 + omega * t + 0.5 * alpha * t * t,
        omega + alpha * t,
        alpha,
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Central differences with step h: truncation error h²/6·|x'''| for the first
    /// derivative and h²/12·|x''''| for the second, rounding ε·|x|/h². Each time
    /// derivative brings a factor of at most ~ω·κ (κ the linkage's kinematic ratio, up to
    /// ~10 near its limits), so with ωh = 1e-4 truncation is ~1e-8·κ² and rounding
    /// ε/(ωh)² ≈ 2e-8 of the natural scale (ω² + |α|)·L of an acceleration. A bound of
    /// 1e-5 of that scale (or of the value itself, when κ makes it larger) keeps a margin
    /// without hiding an analytic error, which is of the order of the scale itself.
    #[test]
    fn accelerations_match_finite_differences(
        link in linkage(),
        theta0 in 0.0f64..std::f64::consts::TAU,
        omega in 1.0f64..600.0,
        alpha in -2000.0f64..2000.0,
        u in -0.3f64..0.3,
        v in -0.3f64..0.3,
    ) {
        let h = 1e-4 / omega;
        let (m, z, p) = (at(&link, theta0, omega, alpha, -h), at(&link, theta0, omega, alpha, 0.0), at(&link, theta0, omega, alpha, h));
        let scale_l = link.coupler.max(link.rocker_joint).max(link.ground) + u.abs() + v.abs();
        let acc_scale = (omega * omega + alpha.abs()) * scale_l;
        let (tm, tz, tp) = (m.angles(), z.angles(), p.angles());
        for (i, which) in Link::ALL.into_iter().enumerate() {
            // Unwrapped angle differences: a link never turns by π within 2h.
            let wrap = |x: f64| (x + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
            let d1 = (wrap(tp[i] - tz[i]) + wrap(tz[i] - tm[i])) / (2.0 * h);
            let d2 = (wrap(tp[i] - tz[i]) - wrap(tz[i] - tm[i])) / (h * h);
            let (w_scale, a_scale) = ((omega + alpha.abs() / omega).max(z.omega[i].abs()), (omega * omega + alpha.abs()).max(z.alpha[i].abs()));
            prop_assert!((d1 - z.omega[i]).abs() <= 1e-5 * w_scale, "ω of {which:?}: fd {d1} vs {}", z.omega[i]);
            prop_assert!((d2 - z.alpha[i]).abs() <= 1e-5 * a_scale, "α of {which:?}: fd {d2} vs {}", z.alpha[i]);
            let (pm, pz, pp) = (m.point(&link, which, [u, v]), z.point(&link, which, [u, v]), p.point(&link, which, [u, v]));
            let vel: Complex<f64> = (pp.position - pm.position) / (2.0 * h);
            let acc: Complex<f64> = (pp.position - pz.position * 2.0 + pm.position) / (h * h);
            prop_assert!((vel - pz.velocity).norm() <= 1e-5 * (acc_scale / omega).max(pz.velocity.norm()), "v of {which:?}");
            prop_assert!((acc - pz.acceleration).norm() <= 1e-5 * acc_scale.max(pz.acceleration.norm()), "a of {which:?}: fd {acc} vs {}", pz.acceleration);
        }
    }
}

/// F_sh = −dP/dt and T_sh = −dL/dt (L about the COG) on the VS ramp, with the momenta
/// from the analytic velocities and their derivative by central differences. The
/// crank's time scale is 1/(ω + √|α|) (α dominates at the start of the ramp); with the
/// step h = 1e-3 of it and one Richardson extrapolation of the h and h/2 quotients the
/// truncation is O((ωh)⁴κ⁴) ≈ 1e-10 and rounding ε·|P|/h ≈ 1e-12 of |F|; a bound of 1e-8
/// leaves a margin and is far below any missing term of the wrench.
#[test]
fn wrench_is_minus_rate_of_momentum_on_a_ramp() {
    let job = support::preset_job(json!({
        "kind": "analyze",
        "mechanism": {"layout": [
            {"origin_mm": [-200, 30], "rotation_deg": 20, "z_mm": {"crank": 60, "coupler": 45, "rocker": 30}, "phase_deg": 0},
            {"origin_mm": [180, -40], "rotation_deg": 160, "mirror": true, "z_mm": -50, "phase_deg": 77}
        ], "orientation_deg": [7, -12, 25]},
        "engine": {"cog_mm": [15, -20, 5]}
    }));
    let masses = [0.7, 1.9, 0.4, 2.6];
    let profile = job.vs;
    let motion = |t: f64| profile.crank_motion(t);
    let mom = |t: f64| {
        momenta(
            &body_states(&job.mechanism, &job.counterweights, &masses, motion(t)),
            &job.block.cog,
        )
    };
    let d = Decomposition::compute(
        &job.mechanism,
        &job.counterweights,
        &job.block.cog,
        &profile,
        job.sample_rate,
    );
    let mut checked = 0;
    for k in (50..d.samples()).step_by(397) {
        let t = k as f64 / job.sample_rate;
        let h = 1e-3 / (motion(t).speed + motion(t).acceleration.abs().sqrt());
        let quotient = |h: f64| {
            let ((p1, l1), (p0, l0)) = (mom(t + h), mom(t - h));
            ((p1 - p0) / (2.0 * h), (l1 - l0) / (2.0 * h))
        };
        let ((dp1, dl1), (dp2, dl2)) = (quotient(h), quotient(h / 2.0));
        let dp = (dp2 * 4.0 - dp1) / 3.0;
        let dl = (dl2 * 4.0 - dl1) / 3.0;
        let w = d.wrench(&masses, k);
        let direct = shaking_wrench(
            &body_states(&job.mechanism, &job.counterweights, &masses, motion(t)),
            &job.block.cog,
        );
        let (fs, ts) = (dp.norm().max(1.0), dl.norm().max(1.0));
        for c in 0..3 {
            assert!(
                (w[c] + dp[c]).abs() < 1e-8 * fs,
                "F{c} at t={t}: {} vs {}",
                w[c],
                -dp[c]
            );
            assert!(
                (w[c + 3] + dl[c]).abs() < 1e-8 * ts,
                "T{c} at t={t}: {} vs {}",
                w[c + 3],
                -dl[c]
            );
            // The fast local-frame route and the body-by-body sum agree to rounding.
            assert!((w[c] - direct[c]).abs() < 1e-12 * fs);
            assert!((w[c + 3] - direct[c + 3]).abs() < 1e-12 * ts);
        }
        checked += 1;
    }
    assert!(checked >= 20);
}

#[test]
fn constant_speed_motion_has_no_angular_acceleration() {
    let job = support::preset_job(json!({"kind": "analyze"}));
    let m: CrankMotion = job.cs.crank_motion(0.1);
    assert_eq!(m.acceleration, 0.0);
    assert!((m.speed - 2000.0 * std::f64::consts::TAU / 60.0).abs() < 1e-12);
}

/// The blocked, vectorised wrench kernel against the body-by-body sum at every sample,
/// with a sample count that leaves a partial last block and a ramp that ends mid-block.
#[test]
fn decomposition_matches_the_body_sum_at_every_sample() {
    let job = support::preset_job(json!({
        "kind": "analyze",
        "sample_rate_hz": 997,
        "speeds": {"vs": {"from_rpm": 300, "to_rpm": 4000, "ramp_s": 0.3111, "hold_s": 0.2}},
        "mechanism": {"layout": [
            {"origin_mm": [-150, 10], "rotation_deg": 35, "z_mm": {"crank": 40, "coupler": 20, "rocker": 0}, "phase_deg": 10},
            {"origin_mm": [150, -10], "rotation_deg": 200, "mirror": true, "z_mm": -60, "phase_deg": 250}
        ]}
    }));
    let masses = [1.3, 0.2, 2.2, 0.9];
    let profile = job.vs;
    let d = ProfileEvaluation::new(&job, profile).decomposition;
    assert!(!d.samples().is_multiple_of(64), "{} samples", d.samples());
    for k in 0..d.samples() {
        let t = k as f64 / job.sample_rate;
        let direct = shaking_wrench(
            &body_states(
                &job.mechanism,
                &job.counterweights,
                &masses,
                profile.crank_motion(t),
            ),
            &job.block.cog,
        );
        let w = d.wrench(&masses, k);
        let scale = direct.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        for c in 0..6 {
            assert!(
                (w[c] - direct[c]).abs() < 1e-12 * scale,
                "component {c} at sample {k}: {} vs {}",
                w[c],
                direct[c]
            );
        }
    }
}
