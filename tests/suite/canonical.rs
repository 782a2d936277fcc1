//! Canonical documents and the endpoints around them, against the in-process service:
//! `GET /v1/jobs/{id}/document` (the preset merged in, every default written out; posting
//! it again runs the same job), `POST /v1/validate`, the `kind` filter of `GET /v1/jobs`,
//! and jobs stored before documents were canonical (a raw document naming a preset).

use crate::support;

use dcr::domain::JobKind;
use dcr::queue::{Inserted, NewJob};
use serde_json::{Value, json};
use std::time::Duration;
use support::{TestApp, assert_same_result};

const WITHIN: Duration = Duration::from_secs(60);

/// Asserts what makes a document canonical: no preset, every default written out.
fn assert_canonical(doc: &Value, what: &str) {
    assert!(doc.is_object(), "{what}: {doc}");
    assert!(doc.get("preset").is_none(), "{what} names a preset: {doc}");
    for pointer in [
        "/kind",
        "/sample_rate_hz",
        "/max_points",
        "/balance/mode",
        "/balance/solver",
        "/balance/seed",
        "/balance/objective/metric",
        "/balance/objective/normalize",
        "/speeds/vs/ramp_s",
        "/speeds/cs/rpm",
        "/engine/mass_kg",
        "/mechanism/crank_mm",
    ] {
        assert!(
            doc.pointer(pointer).is_some_and(|v| !v.is_null()),
            "{what}: {pointer} not written out: {doc}"
        );
    }
    for pointer in [
        "/balance/max_iters",
        "/balance/tolerance",
        "/balance/swarm_size",
    ] {
        assert!(
            doc.pointer(pointer).is_some_and(Value::is_number),
            "{what}: {pointer} not resolved to a number: {doc}"
        );
    }
    let counterweights = doc["counterweights"].as_array().expect("counterweights");
    assert!(!counterweights.is_empty(), "{what}");
    for (i, c) in counterweights.iter().enumerate() {
        assert!(
            c["mass_kg"].is_number(),
            "{what}: counterweight {i} has no mass_kg: {c}"
        );
        for key in ["min_kg", "initial_kg", "max_kg"] {
            assert!(c[key].is_number(), "{what}: counterweight {i} has no {key}");
        }
    }
}

/// The document of a job, posted again, runs to the same result; and it is its own
/// canonical document.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_stored_document_is_canonical_and_reruns_to_the_same_result() {
    let app = TestApp::spawn().await;
    for original in [
        json!({"preset": "paper", "max_points": 100}),
        json!({"preset": "paper", "balance": {"solver": "particle_swarm", "seed": 3}, "analysis": false, "max_points": 50}),
        json!({"preset": "paper", "kind": "analyze", "max_points": 100,
               "analysis": {"frf": {"points": 200}, "response": false}}),
    ] {
        let first = app.submit(&original).await;
        let record = app.wait_until_finished(&first, WITHIN).await;
        assert_eq!(record["status"], "succeeded", "{record}");
        let document = app.document(&first).await;
        assert_canonical(&document, &format!("document of {original}"));
        assert_eq!(document["kind"], record["kind"]);
        // The settings the post gave are kept, the rest filled in from the preset.
        assert_eq!(document["max_points"], original["max_points"]);
        if let Some(seed) = original.pointer("/balance/seed") {
            assert_eq!(document["balance"]["seed"], *seed);
            assert_eq!(document["balance"]["solver"], "particle_swarm");
        }

        let again = app.submit(&document).await;
        let record = app.wait_until_finished(&again, WITHIN).await;
        assert_eq!(record["status"], "succeeded", "{record}");
        assert_eq!(
            app.document(&again).await,
            document,
            "the canonical document of a canonical document is itself"
        );
        let (a, b) = (app.result_text(&first).await, app.result_text(&again).await);
        if original["kind"] == "analyze" {
            // No solver ran: the results are identical as text.
            assert_eq!(a, b, "results of {original} and of its document");
        } else {
            assert_same_result(&b, &a, &format!("the rerun of {original}"));
        }
    }
    // An unknown job has no document.
    app.fetch("/v1/jobs/00000000-0000-0000-0000-000000000000/document")
        .await
        .problem(404, "document of an unknown job");
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn validate_answers_the_canonical_document_or_every_violation() {
    let app = TestApp::spawn().await;
    let original = json!({"preset": "paper", "analysis": false});
    let r = app.post("/v1/validate", &original.to_string()).await;
    assert_eq!(r.status, 200, "{}", r.text());
    let answer = r.json();
    assert_eq!(answer["kind"], "balance");
    assert_canonical(&answer["document"], "validated document");
    // What validate answers is what the job then stores.
    let id = app.submit(&original).await;
    assert_eq!(app.document(&id).await, answer["document"]);
    let analyze = app
        .post(
            "/v1/validate",
            &json!({"preset": "paper", "kind": "analyze", "analysis": false}).to_string(),
        )
        .await;
    assert_eq!(analyze.status, 200, "{}", analyze.text());
    assert_eq!(analyze.json()["kind"], "analyze");

    // The paper's literal 640.3 mm rocker is no Grashof crank-rocker: the problem names
    // the field and the cross-field rule.
    let body = app
        .post(
            "/v1/validate",
            &json!({"preset": "paper", "mechanism": {"rocker_joint_mm": 640.3}}).to_string(),
        )
        .await
        .problem(422, "validate of a non-Grashof linkage");
    let errors = body["errors"].as_array().expect("errors");
    assert!(
        errors
            .iter()
            .any(|e| e["pointer"] == "/mechanism/rocker_joint_mm"
                && e["rule"] == "grashof"
                && e["detail"].as_str().is_some_and(|d| d.contains("Grashof"))),
        "{body}"
    );
    // A rule on one field alone names no rule.
    let body = app
        .post(
            "/v1/validate",
            &json!({"preset": "paper", "sample_rate_hz": -1}).to_string(),
        )
        .await
        .problem(422, "validate of a negative rate");
    assert_eq!(body["errors"][0]["pointer"], "/sample_rate_hz", "{body}");
    assert!(body["errors"][0].get("rule").is_none(), "{body}");
    // Malformed JSON and other media types as for POST /v1/jobs.
    app.post("/v1/validate", "{\"preset\": ")
        .await
        .problem(400, "validate of malformed JSON");
    app.request(
        "POST",
        "/v1/validate",
        &[("content-type", "text/plain")],
        Some(b"{}"),
    )
    .await
    .expect("POST /v1/validate")
    .problem(415, "validate of text/plain");
    // Validating stores nothing: the one job is the one submitted above.
    assert_eq!(app.list_all("").await.len(), 1);
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_list_filters_by_kind_and_names_a_bad_filter() {
    let app = TestApp::spawn().await;
    let balance = app
        .submit(&json!({"preset": "paper", "analysis": false}))
        .await;
    let analyze = app
        .submit(&json!({"preset": "paper", "kind": "analyze", "analysis": false}))
        .await;
    for id in [&balance, &analyze] {
        app.wait_until_finished(id, WITHIN).await;
    }
    let ids = |jobs: Vec<Value>| -> Vec<String> {
        jobs.iter()
            .map(|j| j["id"].as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(ids(app.list_all("&kind=analyze").await), [analyze.as_str()]);
    assert_eq!(ids(app.list_all("&kind=balance").await), [balance.as_str()]);
    assert_eq!(app.list_all("").await.len(), 2);
    assert_eq!(
        ids(app.list_all("&kind=analyze&status=succeeded").await),
        [analyze.as_str()]
    );
    for (query, parameter) in [("kind=bogus", "kind"), ("status=bogus", "status")] {
        let body = app
            .fetch(&format!("/v1/jobs?{query}"))
            .await
            .problem(400, query);
        assert_eq!(body["errors"][0]["pointer"], parameter, "{query}: {body}");
        assert!(
            body["detail"].as_str().unwrap().contains("bogus"),
            "{query}: {body}"
        );
    }
    app.shutdown().await;
}

/// A raw document naming a preset, stored as before documents were canonical: it still
/// runs, to the result the same document gets when posted now, and its document is
/// served canonical.
async fn a_legacy_document_still_runs(app: &TestApp) {
    const LEGACY: &str = r#"{"preset": "paper", "analysis": false, "max_points": 50}"#;
    let id = uuid::Uuid::new_v4().to_string();
    let inserted = app
        .store()
        .insert(
            NewJob {
                id: id.clone(),
                tenant: "default".into(),
                kind: JobKind::Balance,
                document: LEGACY.into(),
                idempotency_key: None,
                request_hash: "legacy".into(),
                name: None,
            },
            i64::MAX,
        )
        .await
        .expect("inserting the legacy job");
    assert!(matches!(inserted, Inserted::Created(_)), "{inserted:?}");
    // No wake-up from the insert: a worker finds it when it polls.
    let record = app.wait_until_finished(&id, WITHIN).await;
    assert_eq!(record["status"], "succeeded", "{record}");
    assert_eq!(record["attempt"], 1, "{record}");
    let document = app.document(&id).await;
    assert_canonical(&document, "document of the legacy job");

    let posted = app
        .submit(&serde_json::from_str::<Value>(LEGACY).unwrap())
        .await;
    assert_eq!(
        app.wait_until_finished(&posted, WITHIN).await["status"],
        "succeeded"
    );
    assert_eq!(app.document(&posted).await, document);
    assert_same_result(
        &app.result_text(&id).await,
        &app.result_text(&posted).await,
        "the legacy job against the same document posted now",
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_legacy_document_naming_a_preset_still_runs() {
    let app = TestApp::spawn().await;
    a_legacy_document_still_runs(&app).await;
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(
    not(dcr_pg),
    ignore = "set DCR_TEST_DATABASE_URL to run the PostgreSQL tests"
)]
async fn a_legacy_document_naming_a_preset_still_runs_on_postgres() {
    let schema = support::PgSchema::new().await;
    let app = TestApp::postgres(&schema.url, |_| {}).await;
    a_legacy_document_still_runs(&app).await;
    app.shutdown().await;
    schema.drop_schema().await;
}
