//! The HTTP service in-process on port 0 with a temporary database, talked to like a
//! client would.

use crate::support;

use dcr::service::config::ServeConfig;
use serde_json::{Value, json};
use std::time::{Duration, Instant};
use support::{TempDir, TestApp, sse_frames};

/// The settings these tests run with: two workers, a 2 s lease, and `tweak`.
async fn app(tweak: impl FnOnce(&mut ServeConfig)) -> TestApp {
    app_in(TempDir::new("http"), tweak).await
}

async fn app_in(dir: TempDir, tweak: impl FnOnce(&mut ServeConfig)) -> TestApp {
    TestApp::spawn_in(dir, |c| {
        c.lease_s = 2.0;
        tweak(c);
    })
    .await
}

/// How long a job of these tests may take to finish.
const WITHIN: Duration = Duration::from_secs(60);

fn without_timings(mut v: Value) -> Value {
    for path in ["balance", "comparison"] {
        if let Some(solver) = v.get_mut(path).and_then(|b| b.get_mut("solver")) {
            solver["elapsed_ms"] = Value::Null;
        }
    }
    v
}

/// A job that runs until cancelled (a million swarm iterations without a stall test).
fn long_job() -> Value {
    json!({"preset": "paper", "analysis": false, "balance": {"solver": "particle_swarm", "max_iters": 1_000_000, "tolerance": 0}})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn curl_workflow_gives_what_dcr_run_prints() {
    let s = app(|_| {}).await;
    let doc = json!({"preset": "paper"});
    let id = s.submit(&doc).await;
    let done = s.wait_until_finished(&id, WITHIN).await;
    assert_eq!(done["status"], json!("succeeded"), "{done}");
    assert_eq!(done["attempt"], json!(1));
    assert_eq!(done["progress"]["fraction"], json!(1.0));
    assert_eq!(done["progress"]["phase"], json!("done"));
    assert!(done["started_at"].is_string() && done["finished_at"].is_string());
    let result = s.result(&id).await;
    let local = dcr::kinds::accept_text(&doc.to_string(), &dcr::domain::Limits::default())
        .unwrap()
        .run(&Default::default())
        .unwrap();
    let local = serde_json::to_value(local).unwrap();
    let (a, b) = (without_timings(result), without_timings(local));
    if a != b {
        std::fs::write(
            "/tmp/dcr-served.json",
            serde_json::to_string_pretty(&a).unwrap(),
        )
        .unwrap();
        std::fs::write(
            "/tmp/dcr-local.json",
            serde_json::to_string_pretty(&b).unwrap(),
        )
        .unwrap();
    }
    assert!(
        a == b,
        "served and local results differ: see /tmp/dcr-served.json and /tmp/dcr-local.json"
    );
    s.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_gets_a_problem_naming_the_field_and_never_5xx() {
    let s = app(|c| {
        c.max_body_bytes = 16 * 1024;
        c.max_iters = 5000;
    })
    .await;
    let http = s.http;
    let post_raw = |body: String, ct: &'static str| async move {
        http.request(
            "POST",
            "/v1/jobs",
            &[("content-type", ct)],
            Some(body.as_bytes()),
        )
        .await
        .expect("POST /v1/jobs")
    };
    post_raw("{\"preset\": ".into(), "application/json")
        .await
        .problem(400, "malformed JSON");
    post_raw("{\"preset\": \"paper\"}".into(), "text/plain")
        .await
        .problem(415, "not JSON");
    let big = json!({"preset": "paper", "pad": "x".repeat(20_000)}).to_string();
    post_raw(big, "application/json")
        .await
        .problem(413, "too large");
    let post = |doc: Value| async move { http.post("/v1/jobs", &doc.to_string()).await };
    // Every violation at once, each with its pointer; the Grashof one names its rule.
    let body = post(json!({"preset": "paper", "mechanism": {"rocker_joint_mm": 640.3}, "sample_rate_hz": -1, "counterweights": [
        {"name": "a", "mechanism": 3, "link": "rocker", "radius_mm": 10, "angle_deg": 0}
    ]}))
    .await
    .problem(422, "several violations");
    let pointers: Vec<&str> = body["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["pointer"].as_str().unwrap())
        .collect();
    for p in [
        "/mechanism/rocker_joint_mm",
        "/sample_rate_hz",
        "/counterweights/0/mechanism",
    ] {
        assert!(pointers.contains(&p), "{p} missing in {pointers:?}");
    }
    assert!(
        body["errors"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e["pointer"] == "/mechanism/rocker_joint_mm" && e["rule"] == "grashof"),
        "{body}"
    );
    let body = post(json!({"preset": "nope"}))
        .await
        .problem(422, "unknown preset");
    assert_eq!(body["errors"][0]["pointer"], json!("/preset"));
    let body = post(json!({"preset": "paper", "balance": {"max_iters": 10_000}}))
        .await
        .problem(422, "over the iteration cap");
    assert_eq!(body["errors"][0]["pointer"], json!("/balance/max_iters"));
    assert!(
        body["errors"][0]["detail"]
            .as_str()
            .unwrap()
            .contains("cap")
    );
    let body = post(json!({"preset": "paper", "sample_rate_hz": 1e7}))
        .await
        .problem(422, "over the sample cap");
    assert!(body["detail"].as_str().unwrap().contains("cap"));
    let body = post(json!({"preset": "paper", "speeds": {"vs": {"hold_s": null}}}))
        .await
        .problem(422, "null hold");
    assert_eq!(body["errors"][0]["pointer"], json!("/speeds/vs/hold_s"));
    s.fetch("/v1/nothing").await.problem(404, "unknown route");
    let r = s
        .request("DELETE", "/v1/jobs", &[], None)
        .await
        .expect("DELETE /v1/jobs");
    let allow = r.header("allow").expect("an Allow header").to_string();
    assert!(allow.contains("GET") && allow.contains("POST"), "{allow}");
    r.problem(405, "DELETE /v1/jobs");
    s.fetch("/v1/jobs/unknown-id")
        .await
        .problem(404, "unknown job");
    s.fetch("/v1/jobs?limit=0").await.problem(400, "limit=0");
    let r = s.fetch("/v1/jobs/x?wait_s=abc").await;
    assert!((400..500).contains(&r.status), "wait_s=abc: {}", r.status);
    s.fetch("/v1/presets/other")
        .await
        .problem(404, "unknown preset");
    s.shutdown().await;
}

/// A document with an unknown link *and* other violations gets all of them listed (the
/// unknown link does not hide the rest, as a deserialisation error of its enum would).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_unknown_link_is_listed_with_every_other_violation() {
    let s = app(|_| {}).await;
    let doc = json!({"preset": "paper", "mechanism": {"rocker_joint_mm": 640.3}, "sample_rate_hz": -1, "counterweights": [
        {"name": "a", "mechanism": 3, "link": "piston", "radius_mm": 10, "angle_deg": 0}
    ]});
    let body = s
        .post("/v1/jobs", &doc.to_string())
        .await
        .problem(422, "several violations");
    let pointers: Vec<&str> = body["errors"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["pointer"].as_str().unwrap())
        .collect();
    for p in [
        "/mechanism/rocker_joint_mm",
        "/sample_rate_hz",
        "/counterweights/0/mechanism",
        "/counterweights/0/link",
    ] {
        assert!(pointers.contains(&p), "{p} missing in {pointers:?}");
    }
    s.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tenants_see_only_their_own_jobs() {
    let s = app(|c| c.auth_tokens = "ta=alice,tb=bob".into()).await;
    let doc = json!({"preset": "paper", "analysis": false}).to_string();
    let r = s.post("/v1/jobs", &doc).await;
    assert!(
        r.header("www-authenticate")
            .expect("a WWW-Authenticate header")
            .starts_with("Bearer")
    );
    r.problem(401, "no token");
    s.with_token("wrong")
        .fetch("/v1/jobs")
        .await
        .problem(401, "wrong token");
    let (alice, bob) = (s.with_token("ta"), s.with_token("tb"));
    let id = alice.submit_text(&doc).await;
    for path in [format!("/v1/jobs/{id}"), format!("/v1/jobs/{id}/result")] {
        bob.fetch(&path).await.problem(404, "another tenant's job");
    }
    bob.cancel(&id)
        .await
        .problem(404, "cancel of another tenant's job");
    let (status, list) = bob.get_json("/v1/jobs").await;
    assert_eq!(status, 200);
    assert_eq!(list["jobs"], json!([]));
    let (status, _) = alice.get_json(&format!("/v1/jobs/{id}?wait_s=10")).await;
    assert_eq!(status, 200);
    let (_, list) = alice.get_json("/v1/jobs").await;
    assert_eq!(list["jobs"][0]["id"], json!(id));
    // Operations endpoints stay open for probes.
    assert_eq!(s.fetch("/healthz").await.status, 200);
    s.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn jobs_carry_a_name_that_is_stored_listed_and_searched() {
    let s = app(|_| {}).await;
    let quick = |name: &str| json!({"preset": "paper", "analysis": false, "sample_rate_hz": 2000, "name": name});
    let heavy = s.submit(&quick("Heavy rockers, 5000 rpm")).await;
    let light = s.submit(&quick("light rockers")).await;
    let plain = s
        .submit(&json!({"preset": "paper", "analysis": false, "sample_rate_hz": 2000}))
        .await;
    let record = s.job(&heavy).await;
    assert_eq!(record["name"], json!("Heavy rockers, 5000 rpm"));
    assert!(
        s.job(&plain).await.get("name").is_none(),
        "no name, no field"
    );
    let (_, doc) = s.get_json(&format!("/v1/jobs/{heavy}/document")).await;
    assert_eq!(
        doc["name"],
        json!("Heavy rockers, 5000 rpm"),
        "the canonical document keeps it"
    );
    let ids = |list: &Value| -> Vec<String> {
        list["jobs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j["id"].as_str().unwrap().to_string())
            .collect()
    };
    let (status, list) = s.get_json("/v1/jobs?q=ROCKERS").await;
    assert_eq!(status, 200);
    assert_eq!(ids(&list), [light.as_str(), heavy.as_str()]);
    assert_eq!(list["jobs"][1]["name"], json!("Heavy rockers, 5000 rpm"));
    let (_, list) = s.get_json("/v1/jobs?q=5000%20rpm").await;
    assert_eq!(ids(&list), [heavy.as_str()]);
    // Paging keeps the search.
    let (_, first) = s.get_json("/v1/jobs?q=rockers&limit=1").await;
    assert_eq!(ids(&first), [light.as_str()]);
    let cursor = first["next_cursor"].as_str().unwrap();
    let (_, second) = s
        .get_json(&format!("/v1/jobs?q=rockers&limit=1&cursor={cursor}"))
        .await;
    assert_eq!(ids(&second), [heavy.as_str()]);
    let (_, list) = s.get_json("/v1/jobs?q=%25").await;
    assert_eq!(
        ids(&list),
        Vec::<String>::new(),
        "a % is a character, not a wildcard"
    );
    // Bad names and searches name the field and the rule.
    let (status, body) = s.post_job(&quick("   ")).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(body["errors"][0]["pointer"], json!("/name"), "{body}");
    let (status, body) = s.post_job(&quick(&"n".repeat(201))).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(body["errors"][0]["pointer"], json!("/name"), "{body}");
    let (status, body) = s.post_job(&quick("a\u{0}b")).await;
    assert_eq!(status, 422, "{body}");
    assert_eq!(body["errors"][0]["pointer"], json!("/name"), "{body}");
    let r = s.fetch("/v1/jobs?q=a%00b").await;
    assert_eq!(
        r.problem(400, "NUL in q")["errors"][0]["pointer"],
        json!("q")
    );
    let (status, body) = s.post_job(&json!({"preset": "paper", "name": 5})).await;
    assert_eq!(status, 422, "{body}");
    let r = s.fetch(&format!("/v1/jobs?q={}", "q".repeat(201))).await;
    assert_eq!(r.problem(400, "long q")["errors"][0]["pointer"], json!("q"));
    let r = s.fetch("/v1/jobs?q=").await;
    assert_eq!(
        r.problem(400, "empty q")["errors"][0]["pointer"],
        json!("q")
    );
    s.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_stops_queued_and_running_jobs() {
    let s = app(|c| c.workers = Some(1)).await;
    let running = s.submit(&long_job()).await;
    let queued = s.submit(&json!({"preset": "paper"})).await;
    let record = s.wait_for_status(&running, "running", WITHIN).await;
    assert!(
        ["running", "optimise"].contains(&record["progress"]["phase"].as_str().unwrap()),
        "{record}"
    );
    assert_eq!(s.job(&queued).await["progress"]["phase"], json!("queued"));
    let r = s.cancel(&queued).await;
    assert_eq!(r.status, 202);
    assert_eq!(r.json()["status"], json!("cancelled"));
    let r = s.cancel(&running).await;
    assert_eq!(r.status, 202);
    let reply = r.json();
    // The reply's phase agrees with its status: a running job is never `queued`.
    if reply["status"] == json!("running") {
        assert_ne!(reply["progress"]["phase"], json!("queued"), "{reply}");
    }
    // A million swarm iterations take minutes: finishing at all within the bound means
    // the cancel stopped the run.
    let done = s
        .wait_until_finished(&running, Duration::from_secs(10))
        .await;
    assert_eq!(done["status"], json!("cancelled"));
    // The queued job never ran, and has no result.
    let q = s.job(&queued).await;
    assert_eq!(
        (q["status"].as_str(), q["attempt"].as_i64()),
        (Some("cancelled"), Some(0))
    );
    s.fetch(&format!("/v1/jobs/{queued}/result"))
        .await
        .problem(409, "result of a cancelled job");
    // A finished job cannot be cancelled.
    let ok = s
        .submit(&json!({"preset": "paper", "analysis": false}))
        .await;
    s.wait_until_finished(&ok, WITHIN).await;
    s.cancel(&ok).await.problem(409, "cancel of a finished job");
    s.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn result_is_409_until_finished_and_long_poll_waits() {
    let s = app(|c| c.workers = Some(1)).await;
    let blocker = s.submit(&long_job()).await;
    s.wait_for_status(&blocker, "running", WITHIN).await;
    let id = s
        .submit(&json!({"preset": "paper", "analysis": false}))
        .await;
    s.fetch(&format!("/v1/jobs/{id}/result"))
        .await
        .problem(409, "result of a queued job");
    // The long-poll holds the answer for wait_s while nothing changes.
    let t = Instant::now();
    let (_, r) = s.get_json(&format!("/v1/jobs/{id}?wait_s=0.6")).await;
    assert_eq!(r["status"], json!("queued"));
    assert!(
        t.elapsed() >= Duration::from_millis(550),
        "{:?}",
        t.elapsed()
    );
    let progress = s.job(&blocker).await;
    assert!(
        progress["progress"]["iteration"].as_u64().unwrap() > 0,
        "{progress}"
    );
    assert_eq!(progress["progress"]["phase"], json!("optimise"));
    assert_eq!(s.cancel(&blocker).await.status, 202);
    // Once the blocker stops, the queued ~10 ms job runs.
    let r = s.wait_until_finished(&id, Duration::from_secs(10)).await;
    assert_eq!(r["status"], json!("succeeded"));
    s.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn events_stream_progress_and_the_final_status() {
    let s = app(|_| {}).await;
    let id = s.submit(&json!({"preset": "paper", "balance": {"solver": "particle_swarm", "max_iters": 3000, "tolerance": 0}, "analysis": false})).await;
    let (head, text) = s.events(&id, WITHIN).await;
    assert_eq!(head.status, 200);
    assert!(
        head.header("content-type")
            .is_some_and(|v| v.starts_with("text/event-stream"))
    );
    let events: Vec<Value> = text
        .lines()
        .filter_map(|l| l.strip_prefix("data: "))
        .map(|d| serde_json::from_str(d).unwrap())
        .collect();
    assert!(events.len() >= 2, "{text}");
    assert_eq!(events.last().unwrap()["status"], json!("succeeded"));
    assert!(text.contains("event: status"));
    let frames = sse_frames(&text);
    assert_eq!(frames.last().unwrap().0, "status", "{text}");
    s.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn queue_depth_limit_and_job_timeout() {
    let s = app(|c| {
        c.workers = Some(1);
        c.max_queue_depth = 1;
        c.job_timeout_s = 0.5;
    })
    .await;
    let slow = s.submit(&long_job()).await;
    s.wait_for_status(&slow, "running", WITHIN).await;
    s.submit(&json!({"preset": "paper", "analysis": false}))
        .await;
    let r = s
        .post(
            "/v1/jobs",
            &json!({"preset": "paper", "analysis": false}).to_string(),
        )
        .await;
    assert_eq!(r.header("retry-after"), Some("5"));
    r.problem(429, "queue full");
    let done = s.wait_until_finished(&slow, WITHIN).await;
    assert_eq!(done["status"], json!("failed"));
    assert_eq!(done["error"]["code"], json!("timeout"));
    s.shutdown().await;
}

/// The depth check and the insert are one atomic step, and a replay is answered with its
/// job even when the queue is full.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn queue_depth_holds_under_concurrent_posts_and_replays_still_answer() {
    let s = app(|c| {
        c.workers = Some(1);
        c.max_queue_depth = 2;
    })
    .await;
    let slow = s.submit(&long_job()).await;
    s.wait_for_status(&slow, "running", WITHIN).await;
    let body = long_job().to_string();
    let keyed = s
        .post_json("/v1/jobs", &[("idempotency-key", "k1")], &body)
        .await
        .expect("POST with a key");
    assert_eq!(keyed.status, 202);
    let keyed_id = keyed.json()["id"].clone();
    let posts = (0..20).map(|_| s.post("/v1/jobs", &body));
    let statuses: Vec<u16> = futures_util::future::join_all(posts)
        .await
        .iter()
        .map(|r| r.status)
        .collect();
    let accepted = statuses.iter().filter(|s| **s == 202).count();
    assert_eq!(
        accepted, 1,
        "queue depth 2 with one queued already: {statuses:?}"
    );
    assert!(statuses.iter().all(|s| *s == 202 || *s == 429));
    let replay = s
        .post_json("/v1/jobs", &[("idempotency-key", "k1")], &body)
        .await
        .expect("the replay");
    assert_eq!(replay.status, 202);
    assert_eq!(replay.header("idempotent-replayed"), Some("true"));
    assert_eq!(replay.json()["id"], keyed_id);
    for job in s.list_all("").await {
        s.cancel(job["id"].as_str().unwrap()).await;
    }
    s.shutdown().await;
}

#[tokio::test]
async fn settings_the_service_cannot_run_with_are_refused() {
    for tweak in [
        (|c: &mut ServeConfig| c.lease_s = 0.0) as fn(&mut ServeConfig),
        |c| c.job_timeout_s = -1.0,
        |c| c.max_attempts = 0,
        |c| c.auth_tokens = "no-tenant".into(),
    ] {
        let mut config = ServeConfig::for_database("sqlite::memory:");
        tweak(&mut config);
        let err = TestApp::try_with_config(config, TempDir::new("http-refused"))
            .await
            .err()
            .expect("refused");
        assert!(
            err.to_string().contains("--") || err.to_string().contains("TOKEN=TENANT"),
            "{err}"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_releases_running_jobs_without_costing_an_attempt() {
    let s = app(|c| {
        c.workers = Some(1);
        c.shutdown_grace_s = 0.2;
    })
    .await;
    let id = s.submit(&long_job()).await;
    s.wait_for_status(&id, "running", WITHIN).await;
    s.running().state.shutting_down();
    s.fetch("/readyz")
        .await
        .problem(503, "readiness at shutdown");
    let dir = s.stop().await;
    let s = app_in(dir, |c| c.workers = Some(1)).await;
    let after = s.wait_for_status(&id, "running", WITHIN).await;
    assert_eq!(
        after["attempt"],
        json!(1),
        "the released run must not count: {after}"
    );
    s.cancel(&id).await;
    assert_eq!(
        s.wait_until_finished(&id, WITHIN).await["status"],
        json!("cancelled")
    );
    s.shutdown().await;
}

/// `/metrics` counts the transactions submissions were stored in: one for a lone
/// submission, and never more than one per submission when they arrive together.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn metrics_count_the_transactions_submissions_took() {
    let s = app(|_| {}).await;
    let transactions = |metrics: &str| -> u64 {
        let line = metrics
            .lines()
            .find(|l| l.starts_with("dcr_store_submission_transactions_total "))
            .unwrap_or_else(|| panic!("no transaction count in {metrics}"));
        line.rsplit(' ').next().unwrap().parse().unwrap()
    };
    let before = transactions(&s.fetch("/metrics").await.text());
    assert_eq!(before, 0);
    let body = json!({"preset": "paper", "analysis": false}).to_string();
    assert_eq!(s.post("/v1/jobs", &body).await.status, 202);
    let metrics = s.fetch("/metrics").await.text();
    assert_eq!(transactions(&metrics), 1, "{metrics}");
    let posts = (0..16).map(|_| s.post("/v1/jobs", &body));
    let statuses: Vec<u16> = futures_util::future::join_all(posts)
        .await
        .iter()
        .map(|r| r.status)
        .collect();
    assert!(statuses.iter().all(|s| *s == 202), "{statuses:?}");
    let metrics = s.fetch("/metrics").await.text();
    assert!(
        metrics.contains("dcr_jobs_submitted_total 17\n"),
        "{metrics}"
    );
    let n = transactions(&metrics);
    assert!((2..=17).contains(&n), "{n} transactions for 17 submissions");
    s.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn operations_endpoints_and_the_served_openapi() {
    let s = app(|_| {}).await;
    let id = s
        .submit(&json!({"preset": "paper", "analysis": false}))
        .await;
    s.wait_until_finished(&id, WITHIN).await;
    assert_eq!(s.fetch("/readyz").await.status, 200);
    let metrics = s.fetch("/metrics").await.text();
    assert!(
        metrics.contains("dcr_jobs{status=\"succeeded\"} 1"),
        "{metrics}"
    );
    assert!(metrics.contains("dcr_queue_depth 0"));
    assert!(
        metrics.contains(
            "dcr_http_requests_total{method=\"POST\",route=\"/v1/jobs\",status=\"202\"} 1"
        )
    );
    assert!(metrics.contains("dcr_job_duration_seconds_count 1"));
    let (_, preset) = s.get_json("/v1/presets/paper").await;
    assert_eq!(
        preset,
        serde_json::from_str::<Value>(dcr::input::presets::PAPER).unwrap()
    );
    let (_, served) = s.get_json("/openapi.json").await;
    assert_eq!(
        served,
        serde_json::from_str::<Value>(&dcr::service::http::openapi::document_text()).unwrap()
    );
    assert!(s.fetch("/healthz").await.header("x-request-id").is_some());
    s.shutdown().await;
}

/// Finished jobs are deleted after the retention age, by the periodic sweep; a bad
/// retention setting is refused at start, naming the flag.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn finished_jobs_are_pruned_after_the_retention_age() {
    let s = app(|c| {
        c.lease_s = 0.5;
        // About 0.4 s.
        c.retention_days = 5e-6;
    })
    .await;
    let id = s
        .submit(&json!({"preset": "paper", "analysis": false}))
        .await;
    assert_eq!(
        s.wait_until_finished(&id, WITHIN).await["status"],
        json!("succeeded")
    );
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        if s.fetch(&format!("/v1/jobs/{id}")).await.status == 404 {
            break;
        }
        assert!(Instant::now() < deadline, "job {id} not pruned");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    s.shutdown().await;
    let mut config = ServeConfig::for_database("sqlite::memory:");
    config.retention_days = -1.0;
    let e = config.check().unwrap_err();
    assert!(e.contains("--retention-days"), "{e}");
    // The default keeps a week.
    let week = ServeConfig::for_database("sqlite::memory:").retention();
    assert_eq!(week, Some(Duration::from_secs(7 * 86_400)));
}

/// The committed openapi/openapi.json is what the service serves (clients, the portal's
/// schema checks and scripts/schemathesis.sh read the file).
#[test]
fn the_committed_openapi_is_current() {
    let committed =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json"))
            .unwrap();
    assert!(
        committed == dcr::service::http::openapi::document_text(),
        "openapi/openapi.json is stale: regenerate with `cargo run --release -- openapi > openapi/openapi.json`"
    );
}

/// A finished job's progress shows the phase of its status (`cancelled`, `failed`), as its
/// last event does, not the last `optimise` progress of a job stopped while optimising.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_stopped_while_optimising_shows_its_final_phase() {
    let s = app(|c| {
        c.workers = Some(1);
        c.job_timeout_s = 0.5;
    })
    .await;
    let timed_out = s.submit(&long_job()).await;
    let done = s.wait_until_finished(&timed_out, WITHIN).await;
    assert_eq!(done["error"]["code"], json!("timeout"), "{done}");
    assert_eq!(done["progress"]["phase"], json!("failed"), "{done}");
    s.shutdown().await;
    let s = app(|c| c.workers = Some(1)).await;
    let cancelled = s.submit(&long_job()).await;
    let deadline = Instant::now() + WITHIN;
    while s.job(&cancelled).await["progress"]["phase"] != "optimise" {
        assert!(Instant::now() < deadline, "job {cancelled} never optimised");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert_eq!(s.cancel(&cancelled).await.status, 202);
    let done = s.wait_until_finished(&cancelled, WITHIN).await;
    assert_eq!(done["status"], json!("cancelled"), "{done}");
    assert_eq!(done["progress"]["phase"], json!("cancelled"), "{done}");
    s.shutdown().await;
}
