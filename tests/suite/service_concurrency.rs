//! Concurrency of the in-process service: many clients, each job runs exactly once;
//! concurrent submissions with one idempotency key create one job.

use crate::support;

use serde_json::Value;
use sha2::{Digest, Sha256};
use std::collections::{BTreeSet, HashMap};
use std::time::{Duration, Instant};
use support::{TestApp, strip_elapsed, truncate};

/// A quick balancing job (2000 Hz sampling, analyses off).
const QUICK: &str = r#"{"preset": "paper", "analysis": false, "sample_rate_hz": 2000}"#;

/// What a client learned about one of its jobs.
struct Finished {
    id: String,
    record: Value,
    /// SHA-256 of the result text without elapsed_ms.
    result_hash: Vec<u8>,
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn five_hundred_jobs_from_sixteen_clients_all_finish_once() {
    const JOBS: usize = 500;
    const CLIENTS: usize = 16;
    let began = Instant::now();
    let app = TestApp::spawn().await;
    let http = app.http;

    let mut tasks = Vec::new();
    for c in 0..CLIENTS {
        let share = JOBS / CLIENTS + usize::from(c < JOBS % CLIENTS);
        tasks.push(tokio::spawn(async move {
            let mut ids = Vec::with_capacity(share);
            for k in 0..share {
                let r = http
                    .post_json("/v1/jobs", &[], QUICK)
                    .await
                    .unwrap_or_else(|e| panic!("client {c} job {k}: POST failed: {e}"));
                assert_eq!(
                    r.status,
                    202,
                    "client {c} job {k}: {}",
                    truncate(&r.text(), 300)
                );
                let record = r.json();
                let id = record["id"].as_str().expect("id").to_string();
                assert_eq!(
                    r.header("location"),
                    Some(format!("/v1/jobs/{id}").as_str())
                );
                assert!(
                    r.header("idempotent-replayed").is_none(),
                    "no key, no replay"
                );
                ids.push(id);
            }
            let deadline = Instant::now() + Duration::from_secs(150);
            let mut done = Vec::with_capacity(share);
            for id in ids {
                let left = deadline.saturating_duration_since(Instant::now());
                let record = http.wait_until_finished(&id, left).await;
                assert_eq!(
                    record["status"], "succeeded",
                    "client {c}: job {id} has no result: {record}"
                );
                let result = http.result_text(&id).await;
                let (stripped, n) = strip_elapsed(&result);
                assert_eq!(n, 1, "job {id}: one elapsed_ms in the result");
                done.push(Finished {
                    id,
                    record,
                    result_hash: Sha256::digest(stripped.as_bytes()).to_vec(),
                });
            }
            done
        }));
    }
    let mut finished = Vec::with_capacity(JOBS);
    for t in tasks {
        let part = tokio::time::timeout(Duration::from_secs(240), t)
            .await
            .expect("every client finishes within 240 s")
            .expect("client task");
        finished.extend(part);
    }
    let clients_done = began.elapsed();

    assert_eq!(finished.len(), JOBS);
    let ids: BTreeSet<String> = finished.iter().map(|f| f.id.clone()).collect();
    assert_eq!(ids.len(), JOBS, "500 distinct job ids");
    for f in &finished {
        assert_eq!(
            f.record["status"], "succeeded",
            "job {}: {}",
            f.id, f.record
        );
        assert_eq!(
            f.record["attempt"], 1,
            "job {} ran once: {}",
            f.id, f.record
        );
        assert!(f.record["error"].is_null());
        assert!(f.record["finished_at"].is_string());
    }
    // The same document gives the same result, bit for bit, on every run.
    let hashes: BTreeSet<&Vec<u8>> = finished.iter().map(|f| &f.result_hash).collect();
    assert_eq!(
        hashes.len(),
        1,
        "every result of the same document is identical"
    );

    // Pagination lists exactly these jobs, each once, newest first.
    let listed = http.list_all("").await;
    assert_eq!(listed.len(), JOBS, "the pages hold 500 jobs in all");
    let mut seen: HashMap<String, usize> = HashMap::new();
    for j in &listed {
        *seen
            .entry(j["id"].as_str().expect("id").to_string())
            .or_default() += 1;
        assert_eq!(j["status"], "succeeded");
        assert_eq!(j["attempt"], 1);
    }
    assert!(seen.values().all(|&n| n == 1), "a job listed twice");
    assert_eq!(seen.keys().cloned().collect::<BTreeSet<_>>(), ids);
    let created: Vec<&str> = listed
        .iter()
        .map(|j| j["created_at"].as_str().unwrap())
        .collect();
    assert!(
        created.windows(2).all(|w| w[0] >= w[1]),
        "the list is newest first"
    );
    // Filters agree.
    assert_eq!(http.list_all("&status=succeeded").await.len(), JOBS);
    assert_eq!(http.list_all("&status=queued").await.len(), 0);
    assert_eq!(http.list_all("&kind=balance").await.len(), JOBS);

    app.shutdown().await;
    eprintln!(
        "500 jobs from 16 clients finished in {:.1} s; test took {:.1} s",
        clients_done.as_secs_f64(),
        began.elapsed().as_secs_f64()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn twenty_concurrent_posts_with_one_key_create_one_job() {
    let app = TestApp::spawn().await;
    let http = app.http;
    let key = format!("key-{}", uuid::Uuid::new_v4());

    let barrier = std::sync::Arc::new(tokio::sync::Barrier::new(20));
    let tasks: Vec<_> = (0..20)
        .map(|i| {
            let key = key.clone();
            let barrier = barrier.clone();
            tokio::spawn(async move {
                barrier.wait().await;
                let r = http
                    .post_json("/v1/jobs", &[("idempotency-key", &key)], QUICK)
                    .await
                    .unwrap_or_else(|e| panic!("POST {i}: {e}"));
                assert_eq!(r.status, 202, "POST {i}: {}", truncate(&r.text(), 300));
                r
            })
        })
        .collect();
    let mut responses = Vec::new();
    for t in tasks {
        responses.push(
            tokio::time::timeout(Duration::from_secs(60), t)
                .await
                .expect("every POST answers within 60 s")
                .expect("POST task"),
        );
    }
    let ids: BTreeSet<String> = responses
        .iter()
        .map(|r| r.json()["id"].as_str().expect("id").to_string())
        .collect();
    assert_eq!(ids.len(), 1, "all 20 answers name one job: {ids:?}");
    let id = ids.into_iter().next().unwrap();
    for r in &responses {
        assert_eq!(
            r.header("location"),
            Some(format!("/v1/jobs/{id}").as_str())
        );
    }
    let fresh = responses
        .iter()
        .filter(|r| r.header("idempotent-replayed").is_none())
        .count();
    assert_eq!(fresh, 1, "exactly one answer is not a replay");
    assert!(
        responses
            .iter()
            .filter_map(|r| r.header("idempotent-replayed"))
            .all(|v| v == "true")
    );

    let listed = http.list_all("").await;
    assert_eq!(listed.len(), 1, "one job stored: {listed:?}");
    assert_eq!(listed[0]["id"], id.as_str());

    // The same key with another body is refused as a problem document.
    let other = r#"{"preset": "paper", "analysis": false, "sample_rate_hz": 3000}"#;
    let r = http
        .post_json("/v1/jobs", &[("idempotency-key", &key)], other)
        .await
        .expect("POST with a reused key");
    assert_eq!(r.status, 422, "{}", truncate(&r.text(), 300));
    assert!(
        r.header("content-type")
            .is_some_and(|v| v.starts_with("application/problem+json")),
        "content type {:?}",
        r.header("content-type")
    );
    let problem = r.json();
    assert_eq!(problem["status"], 422, "{problem}");

    // Once the job has run, a replay still names it and creates nothing.
    let record = http.wait_until_finished(&id, Duration::from_secs(60)).await;
    assert_eq!(record["status"], "succeeded", "the job ended {record}");
    let r = http
        .post_json("/v1/jobs", &[("idempotency-key", &key)], QUICK)
        .await
        .expect("replay after the run");
    assert_eq!(r.status, 202);
    assert_eq!(r.header("idempotent-replayed"), Some("true"));
    let record = r.json();
    assert_eq!(record["id"], id.as_str());
    assert_eq!(record["status"], "succeeded");
    assert_eq!(record["attempt"], 1);
    assert_eq!(http.list_all("").await.len(), 1, "still one job");

    app.shutdown().await;
}
