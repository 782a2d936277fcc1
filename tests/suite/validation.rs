//! Every validation rule: a violating document, the named field, the rule's message.
//! And no input panics the parser.

use crate::support;

use dcr::domain::Limits;
use dcr::input::{Rule, ValidationError, merge_patch};
use dcr::kinds::{AcceptedJob, accept_text};
use proptest::prelude::*;
use serde_json::{Value, json};

/// What `dcr run` and `POST /v1/jobs` do with a document's text.
fn parse_job(text: &str, limits: &Limits) -> Result<AcceptedJob, ValidationError> {
    accept_text(text, limits)
}

fn check(patch: Value) -> ValidationError {
    let mut doc = json!({"kind": "analyze"});
    merge_patch(&mut doc, patch);
    support::rejected(doc)
}

/// Asserts one violation at `pointer` whose message contains `needle`.
fn assert_violation(err: &ValidationError, pointer: &str, needle: &str) {
    assert!(
        err.violations
            .iter()
            .any(|v| v.pointer == pointer && v.message.contains(needle)),
        "no violation at {pointer} containing {needle:?} in:\n{err}"
    );
}

/// Asserts a violation at `pointer` of the cross-field rule `rule`.
fn assert_rule(err: &ValidationError, pointer: &str, rule: Rule) {
    assert!(
        err.violations
            .iter()
            .any(|v| v.pointer == pointer && v.rule == Some(rule)),
        "no {rule:?} violation at {pointer} in:\n{err:?}"
    );
}

#[test]
fn the_preset_is_valid() {
    let job = parse_job(r#"{"preset": "paper"}"#, &Limits::default())
        .unwrap()
        .validated
        .job;
    assert_eq!(job.counterweights.len(), 4);
    assert_eq!(job.vs.sample_count(job.sample_rate), 10_000);
    assert_eq!(job.cs.sample_count(job.sample_rate), 3_000);
}

#[test]
fn non_finite_numbers_are_rejected() {
    // JSON has no NaN or infinity: a literal too large for f64 is what reaches us.
    let text = r#"{"preset": "paper", "mechanism": {"crank_mm": 1e999}}"#;
    let err = parse_job(text, &Limits::default()).unwrap_err();
    assert!(
        err.violations[0].message.contains("malformed JSON"),
        "{err}"
    );
    // A value that would overflow in SI (N/mm → N/m) is out of its range first.
    let err = check(
        json!({"engine": {"mounts": [{"position_mm": [0, 0, 0], "stiffness_n_per_mm": [1.7e308, 1, 1], "damping_n_s_per_mm": [0, 0, 0]}]}}),
    );
    assert_violation(
        &err,
        "/engine/mounts/0/stiffness_n_per_mm/0",
        "must be >= 0 and <= 1e12, got 1.7e308",
    );
}

#[test]
fn non_positive_lengths_and_masses_are_rejected_all_at_once() {
    let err = check(json!({
        "mechanism": {"crank_mm": 0, "coupler_mm": -5, "links": {"rocker": {"mass_kg": 0}}},
        "engine": {"mass_kg": -1}
    }));
    assert_violation(&err, "/mechanism/crank_mm", "must be > 0");
    assert_violation(&err, "/mechanism/coupler_mm", "must be > 0");
    assert_violation(&err, "/mechanism/links/rocker/mass_kg", "must be > 0");
    assert_violation(&err, "/engine/mass_kg", "must be > 0");
    assert_eq!(err.violations.len(), 4, "{err}");
}

#[test]
fn the_papers_literal_geometry_is_not_a_crank_rocker() {
    // The paper's 640.3 mm rocker with the coupler at its tip (docs/decisions.md).
    let err = check(json!({"mechanism": {"rocker_joint_mm": 640.3}}));
    assert_violation(
        &err,
        "/mechanism/rocker_joint_mm",
        "crank_mm + rocker_joint_mm < ground_mm + coupler_mm fails",
    );
    assert_violation(
        &err,
        "/mechanism/rocker_joint_mm",
        "not a Grashof crank-rocker",
    );
    assert_rule(&err, "/mechanism/rocker_joint_mm", Rule::Grashof);
}

#[test]
fn each_grashof_inequality_is_named() {
    let err = check(json!({"mechanism": {"ground_mm": 600}}));
    assert_violation(
        &err,
        "/mechanism/ground_mm",
        "crank_mm + ground_mm < coupler_mm + rocker_joint_mm fails",
    );
    let err = check(json!({"mechanism": {"coupler_mm": 800}}));
    assert_violation(
        &err,
        "/mechanism/coupler_mm",
        "crank_mm + coupler_mm < ground_mm + rocker_joint_mm fails",
    );
    // A crank longer than the coupler cannot turn either.
    let err = check(json!({"mechanism": {"crank_mm": 300}}));
    assert!(
        err.violations.iter().all(|v| v.message.contains("Grashof")),
        "{err}"
    );
}

#[test]
fn counterweight_bounds_are_checked() {
    let err = check(json!({"counterweights": [
        {"name": "a", "mechanism": 1, "link": "crank", "radius_mm": 100, "angle_deg": 0, "min_kg": -1, "initial_kg": 0, "max_kg": 1},
        {"name": "b", "mechanism": 1, "link": "crank", "radius_mm": 100, "angle_deg": 0, "min_kg": 1, "initial_kg": 0.5, "max_kg": 2},
        {"name": "c", "mechanism": 1, "link": "crank", "radius_mm": 100, "angle_deg": 0, "min_kg": 1, "initial_kg": 3, "max_kg": 2},
        {"name": "d", "mechanism": 1, "link": "crank", "radius_mm": 100, "angle_deg": 0, "min_kg": 3, "initial_kg": 3, "max_kg": 2}
    ]}));
    assert_violation(&err, "/counterweights/0/min_kg", "must be >= 0");
    assert_violation(&err, "/counterweights/1/initial_kg", "min_kg <= initial_kg");
    assert_violation(&err, "/counterweights/2/initial_kg", "initial_kg <= max_kg");
    assert_violation(&err, "/counterweights/3/max_kg", "min_kg <= max_kg");
    for pointer in [
        "/counterweights/1/initial_kg",
        "/counterweights/2/initial_kg",
        "/counterweights/3/max_kg",
    ] {
        assert_rule(&err, pointer, Rule::BoundsOrder);
    }
    // A rule on one field alone names no rule.
    assert!(
        err.violations
            .iter()
            .any(|v| v.pointer == "/counterweights/0/min_kg" && v.rule.is_none()),
        "{err:?}"
    );
}

#[test]
fn counterweights_name_a_known_link_and_mechanism() {
    let err = check(json!({"counterweights": [
        {"name": "a", "mechanism": 3, "link": "crank", "radius_mm": 100, "angle_deg": 0},
        {"name": "b", "mechanism": 1, "link": "crank", "radius_mm": 100, "angle_deg": 0},
        {"name": "b", "mechanism": 2, "link": "rocker", "radius_mm": 700, "angle_deg": 0}
    ]}));
    assert_violation(&err, "/counterweights/0/mechanism", "unknown mechanism 3");
    assert_violation(&err, "/counterweights/2/name", "duplicate");
    assert_violation(&err, "/counterweights/2/radius_mm", "rocker_mm");
    assert_rule(&err, "/counterweights/2/name", Rule::UniqueNames);
    assert_rule(
        &err,
        "/counterweights/2/radius_mm",
        Rule::CounterweightOnRocker,
    );
    // An unknown link is named at its pointer, with the value.
    let err = check(json!({"counterweights": [
        {"name": "b", "mechanism": 1, "link": "piston", "radius_mm": 100, "angle_deg": 0}
    ]}));
    assert_violation(&err, "/counterweights/0/link", "piston");
}

/// An unknown link is reported with the other violations of the document, as "unknown
/// link 'piston'" (not as a deserialisation error of the enum that is the only violation
/// reported).
#[test]
fn an_unknown_link_is_reported_with_the_other_violations() {
    let err = check(json!({"counterweights": [
        {"name": "a", "mechanism": 3, "link": "crank", "radius_mm": 100, "angle_deg": 0},
        {"name": "b", "mechanism": 1, "link": "piston", "radius_mm": 100, "angle_deg": 0},
        {"name": "b", "mechanism": 2, "link": "rocker", "radius_mm": 700, "angle_deg": 0}
    ]}));
    assert_violation(&err, "/counterweights/0/mechanism", "unknown mechanism 3");
    assert_violation(&err, "/counterweights/1/link", "unknown link 'piston'");
    assert_violation(&err, "/counterweights/2/name", "duplicate");
    assert_violation(&err, "/counterweights/2/radius_mm", "rocker_mm");
}

#[test]
fn the_sample_cap_is_enforced() {
    let err = check(json!({"sample_rate_hz": 1e6, "speeds": {"vs": {"ramp_s": 3}}}));
    assert_violation(
        &err,
        "/sample_rate_hz",
        "the cap is 2000000 samples per job",
    );
    assert_rule(&err, "/sample_rate_hz", Rule::SampleCap);
}

#[test]
fn a_custom_layout_has_two_placements() {
    let err = check(json!({"mechanism": {"layout": [{"origin_mm": [0, 0]}]}}));
    assert_violation(&err, "/mechanism/layout", "exactly two placements, got 1");
    let err = check(json!({"mechanism": {"layout": "sideways"}}));
    assert!(
        err.violations[0].pointer.starts_with("/mechanism/layout"),
        "{err}"
    );
}

#[test]
fn speed_profiles_and_solver_settings_are_checked() {
    let err = check(json!({
        "speeds": {"vs": {"ramp_s": 0}, "cs": {"rpm": -10}},
        "balance": {"max_iters": 0, "swarm_size": 1, "objective": {"force_weight": 0, "moment_weight": 0}}
    }));
    assert_violation(&err, "/speeds/vs/ramp_s", "must be > 0");
    assert_violation(&err, "/speeds/cs/rpm", "must be > 0");
    assert_violation(&err, "/balance/max_iters", "1..=1000000");
    assert_violation(&err, "/balance/swarm_size", "2..=1000");
    assert_violation(&err, "/balance/objective", "constant");
}

#[test]
fn type_errors_and_unknown_fields_name_their_path() {
    let err = check(json!({"mechanism": {"crank_mm": "long"}}));
    assert_eq!(err.violations[0].pointer, "/mechanism/crank_mm", "{err}");
    let err = check(json!({"mechanism": {"crank_mn": 100}}));
    assert!(
        err.violations[0]
            .message
            .contains("unknown field `crank_mn`"),
        "{err}"
    );
    let err = parse_job(r#"{"preset": "nope"}"#, &Limits::default()).unwrap_err();
    assert_violation(&err, "/preset", "unknown preset 'nope'");
    let err = parse_job("[1, 2]", &Limits::default()).unwrap_err();
    assert!(err.violations[0].message.contains("JSON object"));
}

fn arbitrary_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<f64>()
            .prop_filter("JSON numbers are finite", |x| x.is_finite())
            .prop_map(|x| json!(x)),
        any::<i64>().prop_map(|x| json!(x)),
        "[a-z_]{0,12}".prop_map(Value::String),
        prop::sample::select(vec![
            "paper", "twin_180", "mirrored", "crank", "rocker", "open", "rms"
        ])
        .prop_map(|s| json!(s)),
    ];
    leaf.prop_recursive(4, 64, 8, |inner| {
        let keys = prop::sample::select(vec![
            "preset",
            "kind",
            "engine",
            "mechanism",
            "counterweights",
            "layout",
            "crank_mm",
            "mass_kg",
            "links",
            "speeds",
            "vs",
            "cs",
            "rpm",
            "balance",
            "z_mm",
            "mounts",
            "sample_rate_hz",
            "max_points",
        ]);
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::btree_map(keys, inner, 0..6).prop_map(|m| Value::Object(
                m.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
            )),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Arbitrary JSON, alone or merged over the preset: an error or a job, never a panic.
    #[test]
    fn no_document_panics_the_parser(doc in arbitrary_json(), over_preset in any::<bool>()) {
        let doc = if over_preset {
            let mut base = json!({"preset": "paper"});
            merge_patch(&mut base, doc);
            base
        } else {
            doc
        };
        let _ = parse_job(&doc.to_string(), &Limits::default());
    }
}
