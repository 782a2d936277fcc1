//! The vibration analyses as a job runs them: result paths, switches, excitation from the
//! mechanism, verification of time against frequency domain, and bad input.

use crate::support;

use dcr::domain::Limits;
use dcr::pipeline::Control;
use serde_json::{Value, json};

fn result(patch: Value) -> Value {
    let job = support::accepted(patch);
    serde_json::to_value(job.run(&Control::default()).unwrap()).unwrap()
}

#[test]
fn an_analyze_job_fills_every_vibration_path() {
    let doc = result(json!({"kind": "analyze"}));
    let modes = doc["modal"]["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 6);
    let freqs: Vec<f64> = modes
        .iter()
        .map(|m| m["frequency_hz"].as_f64().unwrap())
        .collect();
    assert!(freqs.windows(2).all(|w| w[0] <= w[1]));
    for m in modes {
        let energy: f64 = m["energy_pct"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e.as_f64().unwrap())
            .sum();
        assert!((energy - 100.0).abs() < 1e-9);
        assert_eq!(m["shape"].as_array().unwrap().len(), 6);
        assert!(m["damping_ratio"].as_f64().unwrap() > 0.0);
        assert!(m["dominant"].is_string());
    }
    // Table 5: every FRF peak within 0.5 % of its mode.
    let frf = &doc["frf"];
    assert_eq!(
        frf["point_mm"],
        json!([-225.0, 0.0, 50.0]),
        "the crank bearing of mechanism 1"
    );
    assert_eq!(frf["frequencies_hz"].as_array().unwrap().len(), 2000);
    for out in ["Yx", "Yy", "Yz"] {
        assert_eq!(
            frf["outputs"][out]["magnitude_db"]
                .as_array()
                .unwrap()
                .len(),
            2000
        );
        assert_eq!(
            frf["outputs"][out]["phase_deg"].as_array().unwrap().len(),
            2000
        );
    }
    for row in frf["table"].as_array().unwrap() {
        assert!(row["diff_pct"].as_f64().unwrap().abs() < 0.5, "{row}");
    }
    assert!(!frf["peaks_hz"].as_array().unwrap().is_empty());
    // Critical speeds: order·rpm/60 = f_n for every crossing.
    for c in doc["critical_speeds"]["crossings"].as_array().unwrap() {
        let (order, mode, rpm) = (
            c["order"].as_f64().unwrap(),
            c["mode"].as_u64().unwrap() as usize,
            c["rpm"].as_f64().unwrap(),
        );
        assert!((order * rpm / 60.0 - freqs[mode - 1]).abs() < 1e-9 * freqs[mode - 1]);
        assert!((0.0..=5000.0).contains(&rpm));
    }
    assert!(
        !doc["critical_speeds"]["safe_bands_rpm"]
            .as_array()
            .unwrap()
            .is_empty()
    );
    // Response: cases, reductions, traces, spectra.
    let r = &doc["response"];
    for case in ["unbalanced", "balanced"] {
        for axis in ["x", "y", "z"] {
            assert!(r[case]["rms_mm_s"][axis].is_f64());
            assert!(
                r[case]["peak_mm_s"][axis].as_f64().unwrap()
                    >= r[case]["rms_mm_s"][axis].as_f64().unwrap()
            );
        }
        assert_eq!(r[case]["mount_force_rms_n"].as_array().unwrap().len(), 4);
        assert!(r[case]["traces"]["time_s"].as_array().unwrap().len() <= 1000);
        assert!(!r[case]["spectrum_peaks_hz"].as_array().unwrap().is_empty());
    }
    assert!(r.get("cs_balanced").is_none());
    let ux = r["unbalanced"]["rms_mm_s"]["x"].as_f64().unwrap();
    let bx = r["balanced"]["rms_mm_s"]["x"].as_f64().unwrap();
    let red = r["reduction_pct"]["balanced"]["velocity"]["x"]
        .as_f64()
        .unwrap();
    assert!((red - (ux - bx) / ux * 100.0).abs() < 1e-9);
    // Verification: time domain against harmonic solution, below 0.5 %.
    let v = &doc["verification"];
    assert_eq!(v["rpm"], json!(2000.0));
    for axis in ["x", "y"] {
        assert!(v["diff_pct"][axis].as_f64().unwrap().abs() < 0.5, "{v}");
        assert!(v["harmonic_rms_mm_s"][axis].as_f64().unwrap() > 0.0);
    }
}

#[test]
fn the_balanced_response_reflects_the_balanced_wrench() {
    // The response is linear in the excitation: in `twin_180` with the preset's rocker
    // masses the force is scaled by (0.39 − 0.2·μ_r)/0.39 (tests/wrench.rs), so with only
    // the rocker counterweights at μ_r the COG translation response scales the same way
    // wherever the moments do not couple into translations (the preset's COG is decoupled).
    let mu = 1.2;
    let doc = result(json!({
        "kind": "analyze",
        "counterweights": [
            {"name": "r1", "mechanism": 1, "link": "rocker", "radius_mm": 200, "angle_deg": 180, "mass_kg": mu},
            {"name": "r2", "mechanism": 2, "link": "rocker", "radius_mm": 200, "angle_deg": 180, "mass_kg": mu}
        ]
    }));
    let expected = 100.0 * (1.0 - (0.39f64 - 0.2 * mu).abs() / 0.39);
    for axis in ["x", "y"] {
        let red = doc["response"]["reduction_pct"]["balanced"]["velocity"][axis]
            .as_f64()
            .unwrap();
        assert!((red - expected).abs() < 1e-9, "{axis}: {red} vs {expected}");
    }
}

#[test]
fn analyses_switch_off_one_by_one_or_all_at_once() {
    let doc = result(json!({"kind": "analyze", "analysis": {"frf": false, "response": false}}));
    assert!(doc.get("frf").is_none() && doc.get("response").is_none());
    assert!(
        doc.get("modal").is_some()
            && doc.get("critical_speeds").is_some()
            && doc.get("verification").is_some()
    );
    let doc = result(json!({"kind": "analyze", "analysis": false}));
    for key in [
        "modal",
        "frf",
        "critical_speeds",
        "response",
        "verification",
    ] {
        assert!(doc.get(key).is_none(), "{key}");
    }
    let doc = result(json!({"kind": "analyze", "analysis": {
        "modal": false, "critical_speeds": false, "response": false, "verification": false,
        "frf": {"f_min_hz": 5, "f_max_hz": 30, "points": 300, "point_mm": [100, 50, -20], "full_matrix": true, "participation_output": "Yy"}
    }}));
    let frf = &doc["frf"];
    assert_eq!(frf["point_mm"], json!([100.0, 50.0, -20.0]));
    assert_eq!(frf["frequencies_hz"].as_array().unwrap().len(), 300);
    assert_eq!(frf["cog_magnitude_db"].as_array().unwrap().len(), 300);
    assert_eq!(frf["participation"]["output"], json!("Yy"));
}

#[test]
fn compare_adds_the_cs_balanced_response() {
    let doc = result(
        json!({"balance": {"compare": true}, "analysis": {"modal": false, "frf": false, "critical_speeds": false, "verification": false}}),
    );
    let r = &doc["response"];
    assert!(r["cs_balanced"]["rms_mm_s"]["x"].is_f64());
    assert!(r["reduction_pct"]["cs_balanced"]["velocity"]["x"].is_f64());
}

/// From rest the preset's slowest mode (ζω ≈ 0.1 1/s) needs ≈ 69 s to decay to 1e-3;
/// with that settle the literal procedure agrees with the periodic steady state.
#[test]
fn verification_from_rest_with_a_long_settle_matches() {
    let doc = result(
        json!({"kind": "analyze", "analysis": {"modal": false, "frf": false, "critical_speeds": false, "response": false,
        "verification": {"rpm": 2000, "window_s": 0.3, "settle_s": 70}}}),
    );
    let v = &doc["verification"];
    assert_eq!(v["start"], json!("rest"));
    // The settle actually integrated: the requested 70 s, to within one revolution.
    let settle = v["settle_s"].as_f64().unwrap();
    assert!((70.0..70.0 + 60.0 / 2000.0).contains(&settle), "{v}");
    for axis in ["x", "y"] {
        assert!(v["diff_pct"][axis].as_f64().unwrap().abs() < 0.5, "{v}");
    }
    let steady = result(
        json!({"kind": "analyze", "analysis": {"modal": false, "frf": false, "critical_speeds": false, "response": false}}),
    );
    let (a, b) = (
        v["time_domain_rms_mm_s"]["x"].as_f64().unwrap(),
        steady["verification"]["time_domain_rms_mm_s"]["x"]
            .as_f64()
            .unwrap(),
    );
    assert!((a - b).abs() < 1e-5 * b, "{a} vs {b}");
}

fn rejected(patch: Value) -> dcr::input::ValidationError {
    let mut doc = json!({"kind": "analyze"});
    dcr::input::merge_patch(&mut doc, patch);
    support::rejected(doc)
}

#[test]
fn bad_analysis_input_names_the_field() {
    let err = rejected(json!({"analysis": {
        "frf": {"f_min_hz": 50, "f_max_hz": 10, "points": 1},
        "critical_speeds": {"max_order": 0, "margin_pct": 150, "rpm_range": [3000, 1000]},
        "response": {"steady_window_s": 5, "profile": {"ramp_s": 0}},
        "verification": {"rpm": -5, "settle_s": -1}
    }}));
    for pointer in [
        "/analysis/frf/f_max_hz",
        "/analysis/frf/points",
        "/analysis/critical_speeds/max_order",
        "/analysis/critical_speeds/margin_pct",
        "/analysis/critical_speeds/rpm_range",
        "/analysis/response/profile/ramp_s",
        "/analysis/verification/rpm",
        "/analysis/verification/settle_s",
    ] {
        assert!(
            err.violations.iter().any(|v| v.pointer == pointer),
            "no violation at {pointer}:\n{err}"
        );
    }
    let err = rejected(json!({"analysis": {"response": {"steady_window_s": 5}}}));
    assert!(err.violations.iter().any(
        |v| v.pointer == "/analysis/response/steady_window_s" && v.message.contains("duration")
    ));
    // Time steps count toward the per-job sample cap.
    let err = rejected(json!({"analysis": {"verification": {"settle_s": 1000}}}));
    assert!(
        err.violations.iter().any(|v| v.message.contains("cap")),
        "{err}"
    );
}

/// An unknown participation output is named at its own pointer, with the other
/// violations of the section (not one violation at `/analysis` that hides the rest, as
/// when the enum failed the whole `analysis` toggle's deserialisation).
#[test]
fn an_unknown_participation_output_is_named_with_the_other_violations() {
    let err = rejected(json!({"analysis": {
        "frf": {"f_min_hz": 50, "f_max_hz": 10, "points": 1, "participation_output": "Yw"},
        "critical_speeds": {"max_order": 0, "margin_pct": 150, "rpm_range": [3000, 1000]},
        "response": {"steady_window_s": 5, "profile": {"ramp_s": 0}},
        "verification": {"rpm": -5, "settle_s": -1}
    }}));
    for pointer in [
        "/analysis/frf/f_max_hz",
        "/analysis/frf/points",
        "/analysis/frf/participation_output",
        "/analysis/critical_speeds/max_order",
        "/analysis/critical_speeds/margin_pct",
        "/analysis/critical_speeds/rpm_range",
        "/analysis/response/profile/ramp_s",
        "/analysis/verification/rpm",
        "/analysis/verification/settle_s",
    ] {
        assert!(
            err.violations.iter().any(|v| v.pointer == pointer),
            "no violation at {pointer}:\n{err}"
        );
    }
}

#[test]
fn a_block_the_mounts_do_not_hold_is_rejected_with_the_free_mode() {
    // One mount at the centre of gravity holds the translations but no rotation.
    let err = rejected(json!({"engine": {"mounts": [
        {"position_mm": [0, 0, 0], "stiffness_n_per_mm": [1900, 1900, 1900], "damping_n_s_per_mm": [0.1, 0.1, 0.1]}
    ]}}));
    assert_eq!(err.violations[0].pointer, "/engine/mounts");
    assert!(
        err.violations[0]
            .message
            .contains("3 rigid-body mode(s) free"),
        "{err}"
    );
    // Without analyses the same block is fine: nothing needs its matrices.
    let mut doc = json!({"preset": "paper", "kind": "analyze", "analysis": false});
    dcr::input::merge_patch(
        &mut doc,
        json!({"engine": {"mounts": [
            {"position_mm": [0, 0, 0], "stiffness_n_per_mm": [1900, 1900, 1900], "damping_n_s_per_mm": [0.1, 0.1, 0.1]}
        ]}}),
    );
    assert!(dcr::kinds::accept_text(&doc.to_string(), &Limits::default()).is_ok());
    let err = rejected(json!({"engine": {"inertia_kg_mm2": {"xy": 200000000.0}}}));
    assert_eq!(err.violations[0].pointer, "/engine/inertia_kg_mm2", "{err}");
}
