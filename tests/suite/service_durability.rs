//! Durability of `dcr serve`: a SIGKILL loses no accepted job, and the jobs it
//! interrupted run again (attempt 2) to the same result as `dcr run -`.

use crate::support;

use serde_json::Value;
use sqlx::Row;
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::str::FromStr;
use std::time::{Duration, Instant};
use support::{Server, TempDir, assert_same_result, dcr_run, truncate};

const BIN: &str = env!("CARGO_BIN_EXE_dcr");
const FLAGS: [&str; 4] = ["--workers", "2", "--lease-s", "2"];

/// ~10 ms: balancing only.
const FAST: &str = r#"{"preset": "paper", "analysis": false}"#;
/// ~40 ms: balancing and every analysis.
const FULL: &str = r#"{"preset": "paper"}"#;
/// ~250 ms: a long particle swarm.
const SLOW: &str = r#"{"preset": "paper", "balance": {"solver": "particle_swarm", "max_iters": 8000, "tolerance": 0}, "analysis": false}"#;
const DOCUMENTS: [&str; 3] = [SLOW, FAST, FULL];

fn millis_since(rfc3339: &str, now: chrono::DateTime<chrono::Utc>) -> i64 {
    let t = chrono::DateTime::parse_from_rfc3339(rfc3339).expect("RFC 3339 timestamp");
    (now - t.with_timezone(&chrono::Utc)).num_milliseconds()
}

/// Status and attempt of every job, read straight from the database file.
async fn database_state(url: &str) -> BTreeMap<String, (String, i64)> {
    let options = sqlx::sqlite::SqliteConnectOptions::from_str(url).expect("database URL");
    let pool = sqlx::sqlite::SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(options)
        .await
        .expect("opening the killed server's database");
    let rows = sqlx::query("SELECT id, status, attempt FROM jobs")
        .fetch_all(&pool)
        .await
        .expect("reading the jobs");
    pool.close().await;
    rows.iter()
        .map(|r| {
            (
                r.get::<String, _>("id"),
                (r.get::<String, _>("status"), r.get::<i64, _>("attempt")),
            )
        })
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn kill_9_loses_no_accepted_job() {
    let started = Instant::now();
    let dir = TempDir::new("durability");
    let database = dir.database_url();

    // The reference results, computed by the CLI while the service works.
    let references = tokio::task::spawn_blocking(|| {
        DOCUMENTS
            .iter()
            .map(|d| dcr_run(BIN, d))
            .collect::<Vec<String>>()
    });

    let mut first = Server::start(dir.path(), &database, "first", &FLAGS);
    first.wait_healthy(Duration::from_secs(30)).await;
    let http = first.http;

    // Submit 50 jobs, slow ones first in every three so the queue backs up.
    let mut accepted: Vec<(String, usize)> = Vec::new();
    for i in 0..50 {
        let doc = i % DOCUMENTS.len();
        let r = http
            .post_json("/v1/jobs", &[], DOCUMENTS[doc])
            .await
            .expect("POST /v1/jobs");
        assert_eq!(r.status, 202, "job {i}: {}", truncate(&r.text(), 400));
        let record = r.json();
        let id = record["id"].as_str().expect("id").to_string();
        assert_eq!(
            r.header("location"),
            Some(format!("/v1/jobs/{id}").as_str())
        );
        assert_eq!(record["kind"], "balance");
        let status = record["status"].as_str().unwrap();
        assert!(
            status == "queued" || status == "running",
            "a new job is {status}"
        );
        accepted.push((id, doc));
    }
    let doc_of: HashMap<String, usize> = accepted.iter().cloned().collect();
    assert_eq!(doc_of.len(), 50, "50 distinct ids");

    // Wait for a moment with ≥ 10 queued and a slow job that started < 100 ms ago (it has
    // ≥ 150 ms left, so it is still running when the kill lands a few ms later). On a
    // machine too loaded for that, any running job will do after 1 s; the database read
    // after the kill tells which jobs really were running.
    let watching = Instant::now();
    let deadline = watching + Duration::from_secs(30);
    let (running_snapshot, queued_snapshot) = loop {
        let jobs = http.list_all("").await;
        let now = chrono::Utc::now();
        assert_eq!(jobs.len(), 50, "the list holds every accepted job");
        let of = |s: &str| -> Vec<&Value> { jobs.iter().filter(|j| j["status"] == s).collect() };
        let running = of("running");
        let queued = of("queued");
        let fresh_slow = running.iter().any(|j| {
            doc_of[j["id"].as_str().unwrap()] == 0
                && j["started_at"]
                    .as_str()
                    .is_some_and(|t| millis_since(t, now) < 100)
        });
        let patient = watching.elapsed() < Duration::from_secs(1);
        if (fresh_slow || (!patient && !running.is_empty())) && queued.len() >= 10 {
            let ids = |v: Vec<&Value>| -> BTreeSet<String> {
                v.iter()
                    .map(|j| j["id"].as_str().unwrap().to_string())
                    .collect()
            };
            break (ids(running), ids(queued));
        }
        assert!(
            Instant::now() < deadline && queued.len() >= 10,
            "no moment with a freshly started slow job and >= 10 queued (now {} running, {} queued)",
            running.len(),
            queued.len()
        );
        tokio::time::sleep(Duration::from_millis(5)).await;
    };
    first.kill9();
    let killed_at = Instant::now();

    // The database as the kill left it: every accepted job is there.
    let at_kill = database_state(&database).await;
    let ids: BTreeSet<String> = doc_of.keys().cloned().collect();
    assert_eq!(
        at_kill.keys().cloned().collect::<BTreeSet<_>>(),
        ids,
        "the database holds exactly the accepted jobs after kill -9"
    );
    let in_state = |s: &str| -> BTreeSet<String> {
        at_kill
            .iter()
            .filter(|(_, (st, _))| st == s)
            .map(|(id, _)| id.clone())
            .collect()
    };
    let running_at_kill = in_state("running");
    let queued_at_kill = in_state("queued");
    let succeeded_at_kill = in_state("succeeded");
    assert!(
        !running_at_kill.is_empty(),
        "a job was running at the kill (snapshot: {running_snapshot:?})"
    );
    assert!(
        running_at_kill.len() + queued_at_kill.len() >= 10,
        "at least ten jobs were unfinished at the kill"
    );
    assert_eq!(
        running_at_kill.len() + queued_at_kill.len() + succeeded_at_kill.len(),
        50,
        "no job failed or was cancelled before the kill: {at_kill:?}"
    );
    for id in &running_snapshot {
        assert!(
            running_at_kill.contains(id) || succeeded_at_kill.contains(id),
            "job {id} was running just before the kill but is {:?} after it",
            at_kill[id]
        );
    }
    for id in &queued_snapshot {
        assert!(
            at_kill[id].0 != "failed" && at_kill[id].0 != "cancelled",
            "queued job {id} ended {:?}",
            at_kill[id]
        );
    }
    for id in &running_at_kill {
        assert_eq!(at_kill[id].1, 1, "job {id} was on its first attempt");
    }

    // Restart on the same database and wait for every job.
    let mut second = Server::start(dir.path(), &database, "second", &FLAGS);
    second.wait_healthy(Duration::from_secs(30)).await;
    let http = second.http;
    assert_eq!(
        http.list_all("").await.len(),
        50,
        "the restarted server lists every accepted job"
    );
    let deadline = Instant::now() + Duration::from_secs(120);
    for (id, _) in &accepted {
        let left = deadline.saturating_duration_since(Instant::now());
        let record = http.wait_until_finished(id, left).await;
        assert_eq!(
            record["status"],
            "succeeded",
            "job {id} ended badly after the restart: {record}\n{}",
            second.log_tail()
        );
    }
    let recovered_in = killed_at.elapsed();

    let references = references.await.expect("dcr run - for each document");
    for (id, doc) in &accepted {
        let r = http.get(&format!("/v1/jobs/{id}")).await.expect("GET job");
        assert_eq!(r.status, 200);
        let record = r.json();
        assert_eq!(record["id"], id.as_str());
        assert_eq!(record["status"], "succeeded", "job {id}");
        assert!(record["error"].is_null(), "job {id}: {}", record["error"]);
        let attempt = record["attempt"].as_i64().expect("attempt");
        assert!(attempt <= 2, "job {id} ran {attempt} times");
        let expected = if running_at_kill.contains(id) { 2 } else { 1 };
        assert_eq!(
            attempt, expected,
            "job {id} (status at kill {:?}) has attempt {attempt}",
            at_kill[id]
        );
        let result = http
            .get(&format!("/v1/jobs/{id}/result"))
            .await
            .expect("GET result");
        assert_eq!(
            result.status,
            200,
            "job {id}: {}",
            truncate(&result.text(), 300)
        );
        assert_same_result(
            &result.text(),
            &references[*doc],
            &format!("job {id} (document {doc})"),
        );
    }

    let r = http.get("/v1/jobs?limit=200").await.expect("GET /v1/jobs");
    assert_eq!(r.status, 200);
    let page = r.json();
    let listed: Vec<String> = page["jobs"]
        .as_array()
        .expect("jobs")
        .iter()
        .map(|j| j["id"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(listed.len(), 50, "GET /v1/jobs?limit=200 lists 50 jobs");
    assert_eq!(listed.iter().cloned().collect::<BTreeSet<_>>(), ids);
    assert!(page.get("next_cursor").is_none(), "one page holds them all");

    second.kill9();
    eprintln!(
        "kill -9 with {} running ({:?}), {} queued, {} succeeded; all 50 succeeded {:.1} s after the kill; test took {:.1} s",
        running_at_kill.len(),
        running_at_kill,
        queued_at_kill.len(),
        succeeded_at_kill.len(),
        recovered_in.as_secs_f64(),
        started.elapsed().as_secs_f64()
    );
    drop(second);
    drop(first);
    drop(dir);
}
