//! Closed forms of the shaking wrench and the RMS tables.

use crate::support;

use dcr::mechanism::{Decomposition, Evaluations, ProfileEvaluation};
use proptest::prelude::*;
use serde_json::json;

fn cw(name: &str, mechanism: u8, link: &str, radius: f64, angle: f64) -> serde_json::Value {
    json!({"name": name, "mechanism": mechanism, "link": link, "radius_mm": radius, "angle_deg": angle})
}

/// G_j is the wrench of 1 kg at the counterweight; on a crank at constant ω that point
/// mass moves on a circle, so |F| = m r ω² exactly, at every sample.
#[test]
fn lone_crank_mass_gives_m_r_omega_squared() {
    let job = support::preset_job(json!({
        "kind": "analyze",
        "counterweights": [cw("c", 1, "crank", 123.0, 37.0)],
        "speeds": {"cs": {"rpm": 3000, "revolutions": 4}}
    }));
    let d = Decomposition::compute(
        &job.mechanism,
        &job.counterweights,
        &job.block.cog,
        &job.cs,
        job.sample_rate,
    );
    let (m, r, w) = (1.7, 0.123, 3000.0 * std::f64::consts::TAU / 60.0);
    for k in 0..d.samples() {
        let f: f64 = (0..3)
            .map(|c| (m * d.series(1, c)[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            (f - m * r * w * w).abs() < 1e-12 * m * r * w * w,
            "sample {k}: {f}"
        );
    }
}

/// `twin_180`: equal crank masses 180° apart on planes ±P1/2 cancel in force to
/// rounding and leave a rotating couple of magnitude m r ω² · P1. On the ramp the
/// tangential force m r α of each mass adds the couple 2 m r² α about z, so
/// |T|² = (m |a| P1)² + (2 m r² α)² with |a| = r √(ω⁴ + α²).
#[test]
fn twin_180_crank_masses_leave_a_pure_couple() {
    let job = support::preset_job(json!({
        "kind": "analyze",
        "counterweights": [cw("a", 1, "crank", 90.0, 180.0), cw("b", 2, "crank", 90.0, 180.0)]
    }));
    let (m, r, p1) = (2.5, 0.09, 0.1);
    for profile in [job.cs, job.vs] {
        let d = Decomposition::compute(
            &job.mechanism,
            &job.counterweights,
            &job.block.cog,
            &profile,
            job.sample_rate,
        );
        for k in (0..d.samples()).step_by(7) {
            let motion = profile.crank_motion(k as f64 / job.sample_rate);
            let w: Vec<f64> = (0..6)
                .map(|c| m * (d.series(1, c)[k] + d.series(2, c)[k]))
                .collect();
            // On the ramp the point mass also has a tangential acceleration r·α.
            let a = r * (motion.speed.powi(4) + motion.acceleration.powi(2)).sqrt();
            let f = (w[0].powi(2) + w[1].powi(2) + w[2].powi(2)).sqrt();
            let t = (w[3].powi(2) + w[4].powi(2) + w[5].powi(2)).sqrt();
            assert!(f <= 1e-12 * m * a.max(1.0), "force left at sample {k}: {f}");
            let expected = (m * a * p1).hypot(2.0 * m * r * r * motion.acceleration);
            assert!(
                (t - expected).abs() <= 1e-12 * expected.max(1.0),
                "couple {t} vs {expected}"
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// `mirrored`: mechanism 2 is mechanism 1 mirrored through the y–z plane, so with equal
    /// counterweights on both Fx, Tx and Tz cancel to rounding (Fy, Ty double).
    #[test]
    fn mirrored_layout_cancels_fx_tx_tz(
        crank_mass in 0.0f64..5.0,
        rocker_mass in 0.0f64..5.0,
        crank_angle in 0.0f64..360.0,
        rocker_angle in 0.0f64..360.0,
    ) {
        let job = support::preset_job(json!({
            "kind": "analyze",
            "mechanism": {"layout": "mirrored"},
            "counterweights": [
                cw("c1", 1, "crank", 100.0, crank_angle), cw("r1", 1, "rocker", 200.0, rocker_angle),
                cw("c2", 2, "crank", 100.0, crank_angle), cw("r2", 2, "rocker", 200.0, rocker_angle)
            ]
        }));
        let masses = [crank_mass, rocker_mass, crank_mass, rocker_mass];
        let eval = ProfileEvaluation::new(&job, job.cs);
        let rms = eval.rms(&masses);
        for k in 0..eval.decomposition.samples() {
            let w = eval.decomposition.wrench(&masses, k);
            prop_assert!(w[0].abs() <= 1e-12 * rms[6].max(1.0));
            prop_assert!(w[3].abs() <= 1e-12 * rms[7].max(1.0));
            prop_assert!(w[5].abs() <= 1e-12 * rms[7].max(1.0));
        }
        prop_assert!(rms[1] > 0.0 && rms[4] > 0.0);
    }
}

/// The counterweights that hold each linkage's centre of mass still: the coupler's mass
/// split to its joints, m_A = m3(1 − u3/b) and m_B = m3·u3/b (the preset's coupler COG is
/// on the line AB), then the crank balanced about O2 and the rocker about O4 by a mass
/// at radius r opposite the link: μ = (m·u + m_joint·L)/r.
fn full_force_balance_masses() -> [f64; 4] {
    let (a, b, c) = (0.1414, 0.2828, 0.4);
    let (m2, u2, m3, u3, m4, u4) = (0.6, 0.04, 0.35, 0.1414, 1.0, 0.32);
    let (m_a, m_b) = (m3 * (1.0 - u3 / b), m3 * u3 / b);
    let crank = (m2 * u2 + m_a * a) / 0.1;
    let rocker = (m4 * u4 + m_b * c) / 0.2;
    [crank, rocker, crank, rocker]
}

#[test]
fn full_force_balance_removes_the_shaking_force() {
    let job = support::preset_job(json!({"kind": "analyze"}));
    let masses = full_force_balance_masses();
    let evals = Evaluations::new(&job);
    for eval in [&evals.vs, &evals.cs] {
        let (before, after) = (eval.unbalanced(), eval.rms(&masses));
        assert!(
            after[6] < 1e-9 * before[6],
            "RMS |F| {} of {}",
            after[6],
            before[6]
        );
        // The moment is not balanced by this: a trade-off, not a zero.
        assert!(after[7] > 0.1 * before[7]);
        // The same from the samples themselves, not through the QR forms.
        let direct: f64 = (0..eval.decomposition.samples())
            .map(|k| {
                let w = eval.decomposition.wrench(&masses, k);
                w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
            })
            .sum::<f64>()
            / eval.decomposition.samples() as f64;
        assert!(direct.sqrt() < 1e-9 * before[6]);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// The QR forms and the lane-wise direct sum both give the RMS of the samples for
    /// any masses, to rounding; the reference is a plain sequential sum of the series.
    #[test]
    fn rms_forms_match_direct_summation(masses in prop::array::uniform4(0.0f64..10.0)) {
        let job = support::preset_job(json!({"kind": "analyze", "speeds": {"vs": {"ramp_s": 0.2}}}));
        let eval = ProfileEvaluation::new(&job, job.vs);
        let (forms, direct) = (eval.forms().table(&masses), eval.decomposition.rms(&masses));
        let d = &eval.decomposition;
        for c in 0..6 {
            let ms: f64 = d.component(&masses, c).iter().map(|x| x * x).sum::<f64>() / d.samples() as f64;
            let scale = if c < 3 { forms[6] } else { forms[7] };
            prop_assert!((ms.sqrt() - forms[c]).abs() <= 1e-12 * scale.max(1e-300));
            prop_assert!((ms.sqrt() - direct[c]).abs() <= 1e-12 * scale.max(1e-300));
        }
    }
}

/// The bulk readers of the decomposition give exactly (bit for bit) the per-sample sums
/// of `wrench`: every sample at once, and a set of picks.
#[test]
fn bulk_wrench_readers_equal_the_per_sample_sum() {
    let job = support::preset_job(json!({"kind": "analyze"}));
    let d = Decomposition::compute(
        &job.mechanism,
        &job.counterweights,
        &job.block.cog,
        &job.vs,
        job.sample_rate,
    );
    let masses = [0.3, -1.25, 2.5, 0.0][..d.counterweights()].to_vec();
    let all = d.wrench_samples(&masses);
    assert_eq!(all.len(), d.samples());
    let picks: Vec<usize> = (0..d.samples()).step_by(7).collect();
    let at = d.wrench_at(&masses, &picks);
    for (k, got) in all.iter().enumerate() {
        let w = d.wrench(&masses, k);
        assert_eq!(got.map(f64::to_bits), w.map(f64::to_bits), "sample {k}");
    }
    for (i, &k) in picks.iter().enumerate() {
        let w = d.wrench(&masses, k);
        for c in 0..6 {
            assert_eq!(
                at[c][i].to_bits(),
                w[c].to_bits(),
                "pick {k}, component {c}"
            );
        }
    }
}
