//! The golden set: job documents under `tests/golden/jobs/` with the result documents the
//! service produced for them before the typed-core redesign (`tests/golden/results/`).
//! Every result of `dcr run` must equal its golden document number for number, with
//! timing fields left out, renamed fields mapped explicitly ([`RENAMED`]), and the few
//! numbers whose last bits moved listed with their reason ([`RECOMPUTED`]).
//!
//! The kernel has an AVX2+FMA build chosen at run time; the golden results come from it.
//! On a CPU without AVX2 and FMA the last bits differ, and numbers are compared to 1e-12
//! relative instead.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// Fields whose value depends on the wall clock.
const TIMING: &[&str] = &["elapsed_ms"];

/// Fields added beside the recorded ones since the golden set was recorded (`*` for any
/// index or key), left out of the new result before comparing: the placement columns'
/// note of where the objective's lower bound comes from, and what the optimum traded.
const ADDED: &[&str] = &[
    "/trade",
    "/verification_unbalanced",
    "/balance/objective/bound",
    "/balance/objective/bound_note",
    "/comparison/balance/*/objective/bound",
    "/comparison/balance/*/objective/bound_note",
];

/// Renames since the golden set was recorded: (old path in the golden document, `*`
/// for any index or key; new path; how the old value maps to the new one).
const RENAMED: &[(&str, &str, Map)] = &[
    // Units in the names, and the moment reference in N·mm like every other moment.
    (
        "/balance/objective/force_reference",
        "/balance/objective/force_reference_n",
        Map::Same,
    ),
    (
        "/balance/objective/moment_reference",
        "/balance/objective/moment_reference_nmm",
        Map::MomentReference,
    ),
    (
        "/comparison/balance/*/objective/force_reference",
        "/comparison/balance/*/objective/force_reference_n",
        Map::Same,
    ),
    (
        "/comparison/balance/*/objective/moment_reference",
        "/comparison/balance/*/objective/moment_reference_nmm",
        Map::MomentReference,
    ),
    // Terminations as a closed set instead of free text.
    (
        "/balance/solver/termination",
        "/balance/solver/termination",
        Map::Termination,
    ),
    (
        "/comparison/balance/*/solver/termination",
        "/comparison/balance/*/solver/termination",
        Map::Termination,
    ),
    // The start as a plain enum; its settle time was and is `settle_s` beside it.
    ("/verification/start", "/verification/start", Map::StartKind),
];

#[derive(Debug, Clone, Copy)]
enum Map {
    Same,
    /// T_ref was in the objective's moment unit: N·m when normalised by the unbalanced
    /// moment, N·mm (the value 1) without normalisation. Now always N·mm.
    MomentReference,
    /// "converged (no improvement for 50 iterations)" → "no_improvement", "all
    /// counterweights fixed (min_kg = max_kg)" → "all_fixed", the rest unchanged.
    Termination,
    /// `{"rest": {"settle_s": s}}` → "rest"; "periodic_steady_state" unchanged.
    StartKind,
}

/// Numbers computed by the same formulas whose conversion moved out of the kernels, so
/// that their last bits differ: (path pattern, tolerance, reason).
const RECOMPUTED: &[(&str, Tolerance, &str)] = &[
    (
        "/critical_speeds/crossings/*/rpm",
        Tolerance::Relative(1e-13),
        "the kernel works in rad/s; the report converts to rpm (was 60·f/k in the kernel)",
    ),
    (
        "/critical_speeds/safe_bands_rpm/*/*",
        Tolerance::Relative(1e-13),
        "as the crossings; band edges at the ends of the range are the document's values",
    ),
    (
        "/response/reduction_pct/*/*/*",
        Tolerance::Absolute(1e-10),
        "one reduction formula, (u − b)/u·100 as Table 4's, instead of 100·(1 − b/u)",
    ),
];

#[derive(Debug, Clone, Copy)]
enum Tolerance {
    Relative(f64),
    /// In the value's unit (percentage points here).
    Absolute(f64),
}

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

fn dcr_run(path: &Path) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_dcr"))
        .arg("run")
        .arg(path)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .output()
        .expect("dcr run starts");
    assert!(
        out.status.success(),
        "dcr run {} failed: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("dcr run prints JSON")
}

fn strip_added(actual: &mut Value) {
    for pattern in ADDED {
        for (path, _) in expand(actual, pattern, pattern) {
            take(actual, &path);
        }
    }
}

fn strip_timing(v: &mut Value) {
    match v {
        Value::Object(map) => {
            for key in TIMING {
                map.remove(*key);
            }
            map.values_mut().for_each(strip_timing);
        }
        Value::Array(items) => items.iter_mut().for_each(strip_timing),
        _ => {}
    }
}

/// Moves every renamed field of the golden document to its new path, with its value mapped.
fn apply_renames(golden: &mut Value) {
    for (old, new, map) in RENAMED {
        for (old_path, new_path) in expand(golden, old, new) {
            let Some(value) = take(golden, &old_path) else {
                continue;
            };
            let parent = &old_path[..old_path.rfind('/').expect("a pointer")];
            let normalize = golden
                .pointer(&format!("{parent}/normalize"))
                .and_then(Value::as_str)
                .map(str::to_string);
            let value = match (map, value) {
                (Map::MomentReference, Value::Number(n))
                    if normalize.as_deref() == Some("unbalanced") =>
                {
                    serde_json::json!(n.as_f64().expect("a number") * 1e3)
                }
                (Map::Termination, Value::String(t)) => Value::String(
                    match t.as_str() {
                        "converged (no improvement for 50 iterations)" => "no_improvement",
                        "all counterweights fixed (min_kg = max_kg)" => "all_fixed",
                        other => other,
                    }
                    .into(),
                ),
                (Map::StartKind, Value::Object(o)) if o.contains_key("rest") => "rest".into(),
                (_, v) => v,
            };
            put(golden, &new_path, value);
        }
    }
}

/// Concrete (old, new) pointer pairs for a pattern whose `*` matches every array index or
/// object key present in `doc`.
fn expand(doc: &Value, old: &str, new: &str) -> Vec<(String, String)> {
    let Some(star) = old.find("/*") else {
        return vec![(old.into(), new.into())];
    };
    let (head, tail) = (&old[..star], &old[star + 2..]);
    let new_star = new.find("/*").expect("renames keep their wildcards");
    let (new_head, new_tail) = (&new[..new_star], &new[new_star + 2..]);
    let keys: Vec<String> = match doc.pointer(head) {
        Some(Value::Array(a)) => (0..a.len()).map(|i| i.to_string()).collect(),
        Some(Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    };
    keys.iter()
        .flat_map(|k| {
            expand(
                doc,
                &format!("{head}/{k}{tail}"),
                &format!("{new_head}/{k}{new_tail}"),
            )
        })
        .collect()
}

fn take(doc: &mut Value, pointer: &str) -> Option<Value> {
    let (parent, key) = pointer.rsplit_once('/')?;
    doc.pointer_mut(parent)?.as_object_mut()?.remove(key)
}

fn put(doc: &mut Value, pointer: &str, value: Value) {
    let (parent, key) = pointer.rsplit_once('/').expect("a pointer");
    doc.pointer_mut(parent)
        .and_then(Value::as_object_mut)
        .expect("the new field's parent exists")
        .insert(key.to_string(), value);
}

/// Whether a concrete pointer matches a pattern whose `*` matches one segment.
fn matches(pattern: &str, pointer: &str) -> bool {
    let (p, q): (Vec<&str>, Vec<&str>) =
        (pattern.split('/').collect(), pointer.split('/').collect());
    p.len() == q.len() && p.iter().zip(&q).all(|(a, b)| *a == "*" || a == b)
}

fn tolerance_at(pointer: &str) -> Option<Tolerance> {
    RECOMPUTED
        .iter()
        .find(|(pattern, _, _)| matches(pattern, pointer))
        .map(|(_, t, _)| *t)
}

fn exact_kernel() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The first difference between two documents, as (pointer, expected, actual).
fn first_difference(expected: &Value, actual: &Value, at: &str, exact: bool) -> Option<String> {
    match (expected, actual) {
        (Value::Object(a), Value::Object(b)) => {
            for key in a.keys().chain(b.keys()) {
                let (x, y) = (a.get(key), b.get(key));
                let here = format!("{at}/{key}");
                match (x, y) {
                    (Some(x), Some(y)) => {
                        if let Some(d) = first_difference(x, y, &here, exact) {
                            return Some(d);
                        }
                    }
                    (Some(_), None) => return Some(format!("{here}: missing in the new result")),
                    (None, Some(_)) => {
                        return Some(format!("{here}: not in the golden result (a new field?)"));
                    }
                    (None, None) => unreachable!(),
                }
            }
            None
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                return Some(format!("{at}: {} items, golden {}", b.len(), a.len()));
            }
            a.iter()
                .zip(b)
                .enumerate()
                .find_map(|(i, (x, y))| first_difference(x, y, &format!("{at}/{i}"), exact))
        }
        (Value::Number(x), Value::Number(y)) if !exact || tolerance_at(at).is_some() => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            let scale = x.abs().max(y.abs()).max(f64::MIN_POSITIVE);
            let close = match tolerance_at(at) {
                Some(Tolerance::Absolute(t)) => (x - y).abs() <= t,
                Some(Tolerance::Relative(t)) => (x - y).abs() <= t * scale,
                None => (x - y).abs() <= 1e-12 * scale,
            };
            (!close).then(|| format!("{at}: {y}, golden {x}"))
        }
        (x, y) => (x != y).then(|| format!("{at}: {y}, golden {x}")),
    }
}

#[test]
fn every_golden_job_reproduces_its_result() {
    let dir = golden_dir();
    let mut jobs: Vec<PathBuf> = std::fs::read_dir(dir.join("jobs"))
        .expect("tests/golden/jobs")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    jobs.sort();
    assert!(jobs.len() >= 10, "the golden set has {} jobs", jobs.len());
    let exact = exact_kernel();
    let mut failures = Vec::new();
    for job in &jobs {
        let name = job.file_name().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(dir.join("results").join(&name))
            .unwrap_or_else(|e| panic!("golden result of {name}: {e}"));
        let mut golden: Value = serde_json::from_str(&text).expect("golden results are JSON");
        let mut actual = dcr_run(job);
        strip_timing(&mut golden);
        strip_timing(&mut actual);
        strip_added(&mut actual);
        apply_renames(&mut golden);
        if let Some(d) = first_difference(&golden, &actual, "", exact) {
            failures.push(format!("{name}: {d}"));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} golden jobs differ:\n{}",
        failures.len(),
        jobs.len(),
        failures.join("\n")
    );
}

#[test]
fn the_recomputed_list_reaches_only_what_it_names() {
    assert!(matches(
        "/critical_speeds/crossings/*/rpm",
        "/critical_speeds/crossings/3/rpm"
    ));
    assert!(!matches(
        "/critical_speeds/crossings/*/rpm",
        "/critical_speeds/crossings/3/order"
    ));
    assert!(tolerance_at("/response/reduction_pct/balanced/velocity/x").is_some());
    assert!(tolerance_at("/response/balanced/rms_mm_s/x").is_none());
    // Outside the list numbers must be equal, and a recomputed one may not drift far.
    let golden = serde_json::json!({"critical_speeds": {"crossings": [{"rpm": 374.0}]}});
    let drifted = serde_json::json!({"critical_speeds": {"crossings": [{"rpm": 374.001}]}});
    assert!(first_difference(&golden, &drifted, "", true).is_some());
}

#[test]
fn the_comparison_catches_a_changed_number_and_a_missing_field() {
    let golden = serde_json::json!({"a": {"b": [1.0, 2.0]}, "c": 3});
    let changed = serde_json::json!({"a": {"b": [1.0, 2.000000001]}, "c": 3});
    let missing = serde_json::json!({"a": {"b": [1.0, 2.0]}});
    assert!(first_difference(&golden, &golden, "", true).is_none());
    assert_eq!(
        first_difference(&golden, &changed, "", false).as_deref(),
        Some("/a/b/1: 2.000000001, golden 2")
    );
    assert!(
        first_difference(&golden, &missing, "", true)
            .unwrap()
            .contains("/c: missing")
    );
}
