//! The `dcr` binary as a user runs it.

use serde_json::{Value, json};
use std::io::Write;
use std::process::{Command, Output, Stdio};

fn dcr(args: &[&str], stdin: Option<&str>) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_dcr"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("dcr starts");
    let mut pipe = child.stdin.take().unwrap();
    if let Some(text) = stdin {
        pipe.write_all(text.as_bytes()).unwrap();
    }
    drop(pipe);
    child.wait_with_output().unwrap()
}

#[test]
fn preset_paper_prints_the_reference_preset() {
    let out = dcr(&["preset", "paper"], None);
    assert!(out.status.success());
    let printed: Value = serde_json::from_slice(&out.stdout).unwrap();
    let shipped: Value = serde_json::from_str(dcr::input::presets::PAPER).unwrap();
    assert_eq!(printed, shipped);
    assert_eq!(printed["mechanism"]["rocker_joint_mm"], json!(400.0));
}

#[test]
fn run_analyze_from_stdin_prints_the_result_document() {
    let job = json!({"preset": "paper", "kind": "analyze", "max_points": 50,
        "counterweights": [{"name": "m1", "mechanism": 1, "link": "crank", "radius_mm": 100, "angle_deg": 180, "mass_kg": 0.5}]});
    let out = dcr(&["run", "-"], Some(&job.to_string()));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    for profile in ["vs", "cs"] {
        for row in ["Fx", "Fy", "Fz", "Tx", "Ty", "Tz", "F", "T"] {
            let r = &doc["rms"][profile][row];
            assert!(
                r["unbalanced"].is_f64() && r["balanced"].is_f64(),
                "{profile} {row}: {r}"
            );
        }
        let traces = &doc["traces"][profile];
        let n = traces["time_s"].as_array().unwrap().len();
        assert!((25..=50).contains(&n), "{n} points");
        assert_eq!(traces["balanced"]["Fx"].as_array().unwrap().len(), n);
        assert_eq!(traces["unbalanced"]["T"].as_array().unwrap().len(), n);
    }
    // Fz of an untilted engine is an exact zero, and so no reduction is claimed.
    assert_eq!(doc["rms"]["vs"]["Fz"]["unbalanced"], json!(0.0));
    assert_eq!(doc["rms"]["vs"]["Fz"]["reduction_pct"], Value::Null);
    assert_eq!(doc["counterweights"][0]["mass_kg"], json!(0.5));
}

#[test]
fn run_reads_a_file_and_applies_overrides() {
    let dir = std::env::temp_dir().join(format!("dcr-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("job.json");
    std::fs::write(&path, json!({"preset": "paper", "kind": "analyze", "speeds": {"cs": {"rpm": 1000, "revolutions": 2}}}).to_string()).unwrap();
    let out = dcr(&["run", path.to_str().unwrap()], None);
    assert!(out.status.success());
    let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["profiles"]["cs"]["samples"], json!(1200));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn invalid_input_exits_non_zero_with_every_error_on_stderr() {
    let job = json!({"preset": "paper", "kind": "analyze", "mechanism": {"crank_mm": -1, "rocker_joint_mm": 640.3}, "sample_rate_hz": 0});
    let out = dcr(&["run", "-"], Some(&job.to_string()));
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/mechanism/crank_mm: must be > 0"), "{err}");
    assert!(err.contains("/sample_rate_hz: must be > 0"), "{err}");
    let out = dcr(&["run", "-"], Some("{not json"));
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("malformed JSON"));
    let out = dcr(&["preset", "other"], None);
    assert_eq!(out.status.code(), Some(2));
}

/// `traces: false` leaves out the shaking-wrench traces and nothing else: every other
/// figure is the default run's, and the result's size estimate drops with them but still
/// holds the document.
#[test]
fn run_without_traces_prints_the_same_result_less_its_traces() {
    let run = |extra: &str| {
        let job = format!(r#"{{"preset": "paper", "analysis": false{extra}}}"#);
        let out = dcr(&["run", "-"], Some(&job));
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let estimate = dcr::kinds::accept_text(&job, &dcr::domain::Limits::default())
            .expect("a valid job")
            .cost()
            .result_bytes;
        let mut result: Value = serde_json::from_slice(&out.stdout).unwrap();
        result["balance"]["solver"]
            .as_object_mut()
            .unwrap()
            .remove("elapsed_ms");
        (result, out.stdout.len() as u64, estimate)
    };
    let (mut with, with_bytes, with_estimate) = run("");
    let (without, without_bytes, without_estimate) = run(r#", "traces": false"#);
    assert!(without.get("traces").is_none(), "{without}");
    assert!(with["traces"]["vs"]["time_s"].as_array().unwrap().len() > 100);
    with.as_object_mut().unwrap().remove("traces");
    assert_eq!(with, without);
    assert!(
        without_bytes * 10 < with_bytes,
        "{without_bytes} of {with_bytes} bytes"
    );
    assert!(without_bytes <= without_estimate && with_bytes <= with_estimate);
    assert!(without_estimate < with_estimate);
}
