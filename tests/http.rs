//! The HTTP service in-process on port 0 with a temporary database, talked to like a
//! client would.

use dcr::config::ServeConfig;
use dcr::server::{Running, start};
use reqwest::{Client, StatusCode};
use serde_json::{Value, json};
use std::time::{Duration, Instant};

struct Server {
    running: Option<Running>,
    base: String,
    dir: std::path::PathBuf,
    client: Client,
}

fn temp_dir() -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("dcr-http-{}", uuid::Uuid::new_v4()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

async fn server_in(dir: std::path::PathBuf, tweak: impl FnOnce(&mut ServeConfig)) -> Server {
    let mut config = ServeConfig::for_database(&format!("sqlite://{}/dcr.sqlite", dir.display()));
    config.bind = "127.0.0.1:0".into();
    config.workers = Some(2);
    config.lease_s = 2.0;
    tweak(&mut config);
    let running = start(config).await.expect("server starts");
    Server {
        base: format!("http://{}", running.addr),
        running: Some(running),
        dir,
        client: Client::new(),
    }
}

async fn server(tweak: impl FnOnce(&mut ServeConfig)) -> Server {
    server_in(temp_dir(), tweak).await
}

impl Server {
    fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    async fn post(&self, body: &Value) -> reqwest::Response {
        self.client
            .post(self.url("/v1/jobs"))
            .json(body)
            .send()
            .await
            .unwrap()
    }

    async fn submit(&self, body: &Value) -> String {
        let r = self.post(body).await;
        assert_eq!(r.status(), StatusCode::ACCEPTED);
        r.json::<Value>().await.unwrap()["id"]
            .as_str()
            .unwrap()
            .to_string()
    }

    async fn job(&self, id: &str) -> Value {
        self.client
            .get(self.url(&format!("/v1/jobs/{id}")))
            .send()
            .await
            .unwrap()
            .json()
            .await
            .unwrap()
    }

    /// Long-polls until the job is finished (bounded).
    async fn finished(&self, id: &str) -> Value {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            let r: Value = self
                .client
                .get(self.url(&format!("/v1/jobs/{id}?wait_s=5")))
                .send()
                .await
                .unwrap()
                .json()
                .await
                .unwrap();
            if ["succeeded", "failed", "cancelled"].contains(&r["status"].as_str().unwrap()) {
                return r;
            }
            assert!(Instant::now() < deadline, "job {id} did not finish: {r}");
        }
    }

    async fn wait_status(&self, id: &str, status: &str) -> Value {
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            let r = self.job(id).await;
            if r["status"] == json!(status) {
                return r;
            }
            assert!(
                Instant::now() < deadline,
                "job {id} never became {status}: {r}"
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    async fn stop(mut self) {
        if let Some(r) = self.running.take() {
            r.shutdown().await;
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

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

async fn assert_problem(r: reqwest::Response, status: StatusCode) -> Value {
    assert_eq!(r.status(), status);
    assert_eq!(r.headers()["content-type"], "application/problem+json");
    let body: Value = r.json().await.unwrap();
    assert_eq!(body["status"], json!(status.as_u16()));
    assert!(body["title"].is_string() && body["detail"].is_string() && body["type"].is_string());
    body
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn curl_workflow_gives_what_dcr_run_prints() {
    let s = server(|_| {}).await;
    let doc = json!({"preset": "paper"});
    let r = s.post(&doc).await;
    assert_eq!(r.status(), StatusCode::ACCEPTED);
    let location = r.headers()["location"].to_str().unwrap().to_string();
    let id = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    assert_eq!(location, format!("/v1/jobs/{id}"));
    let done = s.finished(&id).await;
    assert_eq!(done["status"], json!("succeeded"), "{done}");
    assert_eq!(done["attempt"], json!(1));
    assert_eq!(done["progress"]["fraction"], json!(1.0));
    assert!(done["started_at"].is_string() && done["finished_at"].is_string());
    let result: Value = s
        .client
        .get(s.url(&format!("/v1/jobs/{id}/result")))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let job = dcr::document::parse_job(&doc.to_string(), &dcr::model::Limits::default()).unwrap();
    let local = serde_json::to_value(dcr::run::run(&job, &Default::default()).unwrap()).unwrap();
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
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_gets_a_problem_naming_the_field_and_never_5xx() {
    let s = server(|c| {
        c.max_body_bytes = 16 * 1024;
        c.max_iters = 5000;
    })
    .await;
    let post_raw = |body: &'static str, ct: &'static str| {
        s.client
            .post(s.url("/v1/jobs"))
            .header("content-type", ct)
            .body(body)
            .send()
    };
    assert_problem(
        post_raw("{\"preset\": ", "application/json").await.unwrap(),
        StatusCode::BAD_REQUEST,
    )
    .await;
    assert_problem(
        post_raw("{\"preset\": \"paper\"}", "text/plain")
            .await
            .unwrap(),
        StatusCode::UNSUPPORTED_MEDIA_TYPE,
    )
    .await;
    let big = json!({"preset": "paper", "pad": "x".repeat(20_000)}).to_string();
    let r = s
        .client
        .post(s.url("/v1/jobs"))
        .header("content-type", "application/json")
        .body(big)
        .send()
        .await
        .unwrap();
    assert_problem(r, StatusCode::PAYLOAD_TOO_LARGE).await;
    let body = assert_problem(
        s.post(&json!({"preset": "paper", "mechanism": {"rocker_joint_mm": 640.3}, "sample_rate_hz": -1, "counterweights": [
            {"name": "a", "mechanism": 3, "link": "piston", "radius_mm": 10, "angle_deg": 0}
        ]}))
        .await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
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
    let body = assert_problem(
        s.post(&json!({"preset": "nope"})).await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert_eq!(body["errors"][0]["pointer"], json!("/preset"));
    let body = assert_problem(
        s.post(&json!({"preset": "paper", "balance": {"max_iters": 10_000}}))
            .await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert_eq!(body["errors"][0]["pointer"], json!("/balance/max_iters"));
    assert!(
        body["errors"][0]["detail"]
            .as_str()
            .unwrap()
            .contains("cap")
    );
    let body = assert_problem(
        s.post(&json!({"preset": "paper", "sample_rate_hz": 1e7}))
            .await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert!(body["detail"].as_str().unwrap().contains("cap"));
    let body = assert_problem(
        s.post(&json!({"preset": "paper", "speeds": {"vs": {"hold_s": null}}}))
            .await,
        StatusCode::UNPROCESSABLE_ENTITY,
    )
    .await;
    assert_eq!(body["errors"][0]["pointer"], json!("/speeds/vs/hold_s"));
    let r = s.client.get(s.url("/v1/nothing")).send().await.unwrap();
    assert_problem(r, StatusCode::NOT_FOUND).await;
    let r = s.client.delete(s.url("/v1/jobs")).send().await.unwrap();
    let allow = r.headers()["allow"].to_str().unwrap().to_string();
    assert!(allow.contains("GET") && allow.contains("POST"), "{allow}");
    assert_problem(r, StatusCode::METHOD_NOT_ALLOWED).await;
    let r = s
        .client
        .get(s.url("/v1/jobs/unknown-id"))
        .send()
        .await
        .unwrap();
    assert_problem(r, StatusCode::NOT_FOUND).await;
    let r = s
        .client
        .get(s.url("/v1/jobs?limit=0"))
        .send()
        .await
        .unwrap();
    assert_problem(r, StatusCode::BAD_REQUEST).await;
    let r = s
        .client
        .get(s.url("/v1/jobs/x?wait_s=abc"))
        .send()
        .await
        .unwrap();
    assert!(r.status().is_client_error());
    let r = s
        .client
        .get(s.url("/v1/presets/other"))
        .send()
        .await
        .unwrap();
    assert_problem(r, StatusCode::NOT_FOUND).await;
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tenants_see_only_their_own_jobs() {
    let s = server(|c| c.auth_tokens = "ta=alice,tb=bob".into()).await;
    let r = s.post(&json!({"preset": "paper", "analysis": false})).await;
    assert!(
        r.headers()["www-authenticate"]
            .to_str()
            .unwrap()
            .starts_with("Bearer")
    );
    assert_problem(r, StatusCode::UNAUTHORIZED).await;
    let r = s
        .client
        .get(s.url("/v1/jobs"))
        .bearer_auth("wrong")
        .send()
        .await
        .unwrap();
    assert_problem(r, StatusCode::UNAUTHORIZED).await;
    let r = s
        .client
        .post(s.url("/v1/jobs"))
        .bearer_auth("ta")
        .json(&json!({"preset": "paper", "analysis": false}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::ACCEPTED);
    let id = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    for path in [format!("/v1/jobs/{id}"), format!("/v1/jobs/{id}/result")] {
        let r = s
            .client
            .get(s.url(&path))
            .bearer_auth("tb")
            .send()
            .await
            .unwrap();
        assert_problem(r, StatusCode::NOT_FOUND).await;
    }
    let r = s
        .client
        .post(s.url(&format!("/v1/jobs/{id}/cancel")))
        .bearer_auth("tb")
        .send()
        .await
        .unwrap();
    assert_problem(r, StatusCode::NOT_FOUND).await;
    let list: Value = s
        .client
        .get(s.url("/v1/jobs"))
        .bearer_auth("tb")
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(list["jobs"], json!([]));
    let r = s
        .client
        .get(s.url(&format!("/v1/jobs/{id}?wait_s=10")))
        .bearer_auth("ta")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    let list: Value = s
        .client
        .get(s.url("/v1/jobs"))
        .bearer_auth("ta")
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(list["jobs"][0]["id"], json!(id));
    // Operations endpoints stay open for probes.
    assert_eq!(
        s.client
            .get(s.url("/healthz"))
            .send()
            .await
            .unwrap()
            .status(),
        StatusCode::OK
    );
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_stops_queued_and_running_jobs() {
    let s = server(|c| c.workers = Some(1)).await;
    let running = s.submit(&long_job()).await;
    let queued = s.submit(&json!({"preset": "paper"})).await;
    s.wait_status(&running, "running").await;
    let r = s
        .client
        .post(s.url(&format!("/v1/jobs/{queued}/cancel")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::ACCEPTED);
    assert_eq!(
        r.json::<Value>().await.unwrap()["status"],
        json!("cancelled")
    );
    let asked = Instant::now();
    let r = s
        .client
        .post(s.url(&format!("/v1/jobs/{running}/cancel")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::ACCEPTED);
    let done = s.finished(&running).await;
    assert_eq!(done["status"], json!("cancelled"));
    assert!(
        asked.elapsed() < Duration::from_secs(1),
        "{:?}",
        asked.elapsed()
    );
    // The queued job never ran, and has no result.
    let q = s.job(&queued).await;
    assert_eq!(
        (q["status"].as_str(), q["attempt"].as_i64()),
        (Some("cancelled"), Some(0))
    );
    assert_problem(
        s.client
            .get(s.url(&format!("/v1/jobs/{queued}/result")))
            .send()
            .await
            .unwrap(),
        StatusCode::CONFLICT,
    )
    .await;
    // A finished job cannot be cancelled.
    let ok = s
        .submit(&json!({"preset": "paper", "analysis": false}))
        .await;
    s.finished(&ok).await;
    assert_problem(
        s.client
            .post(s.url(&format!("/v1/jobs/{ok}/cancel")))
            .send()
            .await
            .unwrap(),
        StatusCode::CONFLICT,
    )
    .await;
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn result_is_409_until_finished_and_long_poll_waits() {
    let s = server(|c| c.workers = Some(1)).await;
    let blocker = s.submit(&long_job()).await;
    s.wait_status(&blocker, "running").await;
    let id = s
        .submit(&json!({"preset": "paper", "analysis": false}))
        .await;
    assert_problem(
        s.client
            .get(s.url(&format!("/v1/jobs/{id}/result")))
            .send()
            .await
            .unwrap(),
        StatusCode::CONFLICT,
    )
    .await;
    let t = Instant::now();
    let r: Value = s
        .client
        .get(s.url(&format!("/v1/jobs/{id}?wait_s=0.6")))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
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
    s.client
        .post(s.url(&format!("/v1/jobs/{blocker}/cancel")))
        .send()
        .await
        .unwrap();
    let t = Instant::now();
    let r = s.finished(&id).await;
    assert_eq!(r["status"], json!("succeeded"));
    assert!(t.elapsed() < Duration::from_secs(5));
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn events_stream_progress_and_the_final_status() {
    let s = server(|_| {}).await;
    let id = s.submit(&json!({"preset": "paper", "balance": {"solver": "particle_swarm", "max_iters": 3000, "tolerance": 0}, "analysis": false})).await;
    let mut r = s
        .client
        .get(s.url(&format!("/v1/jobs/{id}/events")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), StatusCode::OK);
    assert!(
        r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/event-stream")
    );
    let mut text = String::new();
    let deadline = Instant::now() + Duration::from_secs(60);
    while let Some(chunk) = tokio::time::timeout(Duration::from_secs(30), r.chunk())
        .await
        .unwrap()
        .unwrap()
    {
        text.push_str(&String::from_utf8_lossy(&chunk));
        assert!(Instant::now() < deadline);
    }
    let events: Vec<Value> = text
        .lines()
        .filter_map(|l| l.strip_prefix("data: "))
        .map(|d| serde_json::from_str(d).unwrap())
        .collect();
    assert!(events.len() >= 2, "{text}");
    assert_eq!(events.last().unwrap()["status"], json!("succeeded"));
    assert!(text.contains("event: status"));
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn queue_depth_limit_and_job_timeout() {
    let s = server(|c| {
        c.workers = Some(1);
        c.max_queue_depth = 1;
        c.job_timeout_s = 0.5;
    })
    .await;
    let slow = s.submit(&long_job()).await;
    s.wait_status(&slow, "running").await;
    s.submit(&json!({"preset": "paper", "analysis": false}))
        .await;
    let r = s.post(&json!({"preset": "paper", "analysis": false})).await;
    assert_eq!(r.headers()["retry-after"], "5");
    assert_problem(r, StatusCode::TOO_MANY_REQUESTS).await;
    let done = s.finished(&slow).await;
    assert_eq!(done["status"], json!("failed"));
    assert_eq!(done["error"]["code"], json!("timeout"));
    s.stop().await;
}

/// The depth check and the insert are one atomic step, and a replay is answered with its
/// job even when the queue is full.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn queue_depth_holds_under_concurrent_posts_and_replays_still_answer() {
    let s = server(|c| {
        c.workers = Some(1);
        c.max_queue_depth = 2;
    })
    .await;
    let slow = s.submit(&long_job()).await;
    s.wait_status(&slow, "running").await;
    let keyed = s
        .client
        .post(s.url("/v1/jobs"))
        .header("idempotency-key", "k1")
        .json(&long_job())
        .send()
        .await
        .unwrap();
    assert_eq!(keyed.status(), StatusCode::ACCEPTED);
    let keyed_id = keyed.json::<Value>().await.unwrap()["id"].clone();
    let body = long_job();
    let posts = (0..20).map(|_| s.post(&body));
    let statuses: Vec<StatusCode> = futures_util::future::join_all(posts)
        .await
        .iter()
        .map(|r| r.status())
        .collect();
    let accepted = statuses
        .iter()
        .filter(|s| **s == StatusCode::ACCEPTED)
        .count();
    assert_eq!(
        accepted, 1,
        "queue depth 2 with one queued already: {statuses:?}"
    );
    assert!(
        statuses
            .iter()
            .all(|s| *s == StatusCode::ACCEPTED || *s == StatusCode::TOO_MANY_REQUESTS)
    );
    let replay = s
        .client
        .post(s.url("/v1/jobs"))
        .header("idempotency-key", "k1")
        .json(&long_job())
        .send()
        .await
        .unwrap();
    assert_eq!(replay.status(), StatusCode::ACCEPTED);
    assert_eq!(replay.headers()["idempotent-replayed"], "true");
    assert_eq!(replay.json::<Value>().await.unwrap()["id"], keyed_id);
    let list: Value = s
        .client
        .get(s.url("/v1/jobs?limit=200"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    for job in list["jobs"].as_array().unwrap() {
        s.client
            .post(s.url(&format!("/v1/jobs/{}/cancel", job["id"].as_str().unwrap())))
            .send()
            .await
            .unwrap();
    }
    s.stop().await;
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
        config.bind = "127.0.0.1:0".into();
        tweak(&mut config);
        let err = start(config).await.err().expect("refused");
        assert!(
            err.to_string().contains("--") || err.to_string().contains("TOKEN=TENANT"),
            "{err}"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_releases_running_jobs_without_costing_an_attempt() {
    let dir = temp_dir();
    let s = server_in(dir.clone(), |c| {
        c.workers = Some(1);
        c.shutdown_grace_s = 0.2;
    })
    .await;
    let id = s.submit(&long_job()).await;
    s.wait_status(&id, "running").await;
    let running = s.running.as_ref().unwrap();
    running.state.shutting_down();
    let ready = s.client.get(s.url("/readyz")).send().await.unwrap();
    assert_problem(ready, StatusCode::SERVICE_UNAVAILABLE).await;
    let Server {
        mut running,
        client,
        ..
    } = s;
    running.take().unwrap().shutdown().await;
    let s = server_in(dir, |c| c.workers = Some(1)).await;
    let _ = client;
    let after = s.wait_status(&id, "running").await;
    assert_eq!(
        after["attempt"],
        json!(1),
        "the released run must not count: {after}"
    );
    s.client
        .post(s.url(&format!("/v1/jobs/{id}/cancel")))
        .send()
        .await
        .unwrap();
    assert_eq!(s.finished(&id).await["status"], json!("cancelled"));
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn operations_endpoints_and_the_committed_openapi() {
    let s = server(|_| {}).await;
    let id = s
        .submit(&json!({"preset": "paper", "analysis": false}))
        .await;
    s.finished(&id).await;
    assert_eq!(
        s.client
            .get(s.url("/readyz"))
            .send()
            .await
            .unwrap()
            .status(),
        StatusCode::OK
    );
    let metrics = s
        .client
        .get(s.url("/metrics"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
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
    let preset: Value = s
        .client
        .get(s.url("/v1/presets/paper"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    assert_eq!(
        preset,
        serde_json::from_str::<Value>(dcr::presets::PAPER).unwrap()
    );
    let served: Value = s
        .client
        .get(s.url("/openapi.json"))
        .send()
        .await
        .unwrap()
        .json()
        .await
        .unwrap();
    let committed =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/openapi/openapi.json"))
            .unwrap();
    assert_eq!(
        committed,
        dcr::http::openapi::document_text(),
        "openapi/openapi.json is stale: regenerate with `cargo run --release -- openapi > openapi/openapi.json`"
    );
    assert_eq!(served, serde_json::from_str::<Value>(&committed).unwrap());
    assert!(
        s.client
            .get(s.url("/healthz"))
            .send()
            .await
            .unwrap()
            .headers()
            .contains_key("x-request-id")
    );
    s.stop().await;
}

/// Finished jobs are deleted after the retention age, by the periodic sweep; a bad
/// retention setting is refused at start, naming the flag.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn finished_jobs_are_pruned_after_the_retention_age() {
    let s = server(|c| {
        c.lease_s = 0.5;
        // About 0.4 s.
        c.retention_days = 5e-6;
    })
    .await;
    let id = s
        .submit(&json!({"preset": "paper", "analysis": false}))
        .await;
    assert_eq!(s.finished(&id).await["status"], json!("succeeded"));
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let r = s
            .client
            .get(s.url(&format!("/v1/jobs/{id}")))
            .send()
            .await
            .unwrap();
        if r.status() == StatusCode::NOT_FOUND {
            break;
        }
        assert!(Instant::now() < deadline, "job {id} not pruned");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    s.stop().await;
    let mut config = ServeConfig::for_database("sqlite::memory:");
    config.retention_days = -1.0;
    let e = config.check().unwrap_err();
    assert!(e.contains("--retention-days"), "{e}");
    // The default keeps a week.
    let week = ServeConfig::for_database("sqlite::memory:").retention();
    assert_eq!(week, Some(Duration::from_secs(7 * 86_400)));
}
