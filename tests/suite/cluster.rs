//! Several `dcr serve` nodes on one PostgreSQL queue (child processes of the real
//! binary, each test on a fresh schema). Needs `DCR_TEST_DATABASE_URL`; without it these
//! tests are reported as ignored.

use crate::support;

use serde_json::Value;
use std::collections::{BTreeMap, HashSet};
use std::time::{Duration, Instant};
use support::{PgSchema, Server, TempDir, sse_frames};

/// ~6 ms: the preset VS Nelder–Mead balance, analyses off.
const FAST: &str = r#"{"preset": "paper", "analysis": false}"#;
/// ~250 ms: a long particle swarm, so jobs are running when a node dies.
const SLOW: &str = r#"{"preset": "paper", "balance": {"solver": "particle_swarm", "max_iters": 8000, "tolerance": 0}, "analysis": false}"#;
/// Runs for minutes unless cancelled.
const ENDLESS: &str = r#"{"preset": "paper", "balance": {"solver": "particle_swarm", "max_iters": 1000000, "tolerance": 0}, "analysis": false}"#;

const LEASE_S: f64 = 2.0;

fn node(dir: &TempDir, schema: &PgSchema, name: &str) -> Server {
    let lease = LEASE_S.to_string();
    Server::start(
        dir.path(),
        &schema.url,
        name,
        &["--workers", "2", "--lease-s", &lease, "--node", name],
    )
}

async fn pool(schema: &PgSchema) -> sqlx::PgPool {
    sqlx::postgres::PgPoolOptions::new()
        .max_connections(2)
        .connect(&schema.url)
        .await
        .expect("connecting to the test schema")
}

/// Status → count, read from the database.
async fn statuses(db: &sqlx::PgPool) -> BTreeMap<String, i64> {
    sqlx::query_as::<_, (String, i64)>("SELECT status, COUNT(*) FROM jobs GROUP BY status")
        .fetch_all(db)
        .await
        .expect("counting jobs")
        .into_iter()
        .collect()
}

/// Waits until no job is queued or running (bounded); the final counts.
async fn drained(db: &sqlx::PgPool, total: i64, within: Duration) -> BTreeMap<String, i64> {
    let deadline = Instant::now() + within;
    loop {
        let counts = statuses(db).await;
        let finished: i64 = ["succeeded", "failed", "cancelled"]
            .iter()
            .filter_map(|s| counts.get(*s))
            .sum();
        if finished == total {
            return counts;
        }
        assert!(
            Instant::now() < deadline,
            "jobs still unfinished after {within:?}: {counts:?}"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
}

/// Every job succeeded with exactly one stored result; attempt by job id.
async fn exactly_once(db: &sqlx::PgPool, ids: &[String]) -> BTreeMap<String, i64> {
    let rows: Vec<(String, String, i64, i64)> = sqlx::query_as(
        "SELECT j.id, j.status, j.attempt, (SELECT COUNT(*) FROM job_results r WHERE r.id = j.id)
         FROM jobs j",
    )
    .fetch_all(db)
    .await
    .expect("reading jobs");
    assert_eq!(rows.len(), ids.len(), "every accepted job is stored once");
    let known: HashSet<&String> = ids.iter().collect();
    let mut attempts = BTreeMap::new();
    for (id, status, attempt, results) in rows {
        assert!(known.contains(&id), "unexpected job {id}");
        assert_eq!((status.as_str(), results), ("succeeded", 1), "job {id}");
        attempts.insert(id, attempt);
    }
    attempts
}

/// Jobs this node finished, from its metrics.
async fn finished_here(server: &Server) -> u64 {
    let text = server.fetch("/metrics").await.text();
    text.lines()
        .find_map(|l| l.strip_prefix("dcr_job_duration_seconds_count "))
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or(0)
}

/// Submits `documents[i % len]` `n` times, round-robin over `nodes`, from 16 tasks, as a
/// careful client does: each submission under an idempotency key of its own, and a 503
/// (the store did not answer in time; "retry later") sent again after its `Retry-After`,
/// a bounded number of times. The key makes a retry safe even when the first try was
/// stored after all. The accepted ids, and how many retries it took.
async fn submit_round_robin(
    nodes: &[&Server],
    documents: &[&'static str],
    n: usize,
) -> (Vec<String>, usize) {
    const TRIES: usize = 10;
    let clients: Vec<_> = nodes.iter().map(|s| s.http).collect();
    let tasks: Vec<_> = (0..16)
        .map(|t| {
            let clients = clients.clone();
            let documents = documents.to_vec();
            tokio::spawn(async move {
                let (mut ids, mut retries) = (Vec::new(), 0);
                for i in (t..n).step_by(16) {
                    let key = format!("submission-{i}");
                    let mut tries = 0;
                    let r = loop {
                        tries += 1;
                        let r = clients[(i + tries - 1) % clients.len()]
                            .post_json(
                                "/v1/jobs",
                                &[("idempotency-key", &key)],
                                documents[i % documents.len()],
                            )
                            .await
                            .expect("POST /v1/jobs");
                        if r.status != 503 || tries == TRIES {
                            break r;
                        }
                        retries += 1;
                        let wait: u64 = r.header("retry-after").unwrap().parse().unwrap();
                        tokio::time::sleep(Duration::from_secs(wait.min(5))).await;
                    };
                    assert_eq!(r.status, 202, "after {tries} tries: {}", r.text());
                    ids.push(r.json()["id"].as_str().unwrap().to_string());
                }
                (ids, retries)
            })
        })
        .collect();
    let (mut ids, mut retries) = (Vec::with_capacity(n), 0);
    for t in tasks {
        let (some, r) = t.await.unwrap();
        ids.extend(some);
        retries += r;
    }
    (ids, retries)
}

async fn start_nodes(dir: &TempDir, schema: &PgSchema, names: &[&str]) -> Vec<Server> {
    // Started together: their migrations race, and must not fail.
    let mut nodes: Vec<Server> = names.iter().map(|n| node(dir, schema, n)).collect();
    for n in &mut nodes {
        n.wait_healthy(Duration::from_secs(30)).await;
    }
    nodes
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(
    not(dcr_pg),
    ignore = "set DCR_TEST_DATABASE_URL to run the multi-node tests"
)]
async fn three_nodes_share_a_thousand_jobs() {
    let (dir, schema) = (TempDir::new("cluster"), PgSchema::new().await);
    let nodes = start_nodes(&dir, &schema, &["n0", "n1", "n2"]).await;
    let db = pool(&schema).await;
    let started = Instant::now();
    let (ids, retries) = submit_round_robin(&nodes.iter().collect::<Vec<_>>(), &[FAST], 1000).await;
    let counts = drained(&db, 1000, Duration::from_secs(180)).await;
    let elapsed = started.elapsed();
    assert_eq!(counts.get("succeeded"), Some(&1000), "{counts:?}");
    let attempts = exactly_once(&db, &ids).await;
    assert!(attempts.values().all(|&a| a == 1), "no job ran twice");
    let mut shares = Vec::new();
    for n in &nodes {
        shares.push(finished_here(n).await);
    }
    eprintln!(
        "1000 jobs on 3 nodes in {:.1} s ({retries} retries after a 503); finished per node: {shares:?}",
        elapsed.as_secs_f64()
    );
    assert_eq!(shares.iter().sum::<u64>(), 1000, "{shares:?}");
    assert!(
        shares.iter().all(|&s| s >= 100),
        "work not spread: {shares:?}"
    );
    // Any node serves any job: a job's record and result read the same everywhere.
    for id in ids.iter().take(10) {
        let mut seen = Vec::new();
        for n in &nodes {
            let record = n.job(id).await;
            let result = n.result_text(id).await;
            seen.push((record["status"].clone(), result));
        }
        assert!(
            seen.windows(2).all(|w| w[0] == w[1]),
            "nodes disagree on {id}"
        );
    }
    db.close().await;
    drop(nodes);
    schema.drop_schema().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(
    not(dcr_pg),
    ignore = "set DCR_TEST_DATABASE_URL to run the multi-node tests"
)]
async fn a_killed_node_loses_no_job() {
    let (dir, schema) = (TempDir::new("cluster-kill"), PgSchema::new().await);
    let mut nodes = start_nodes(&dir, &schema, &["n0", "n1", "n2"]).await;
    let db = pool(&schema).await;
    let (ids, retries) =
        submit_round_robin(&nodes.iter().collect::<Vec<_>>(), &[SLOW, FAST, FAST], 300).await;
    eprintln!("300 jobs submitted to 3 nodes, {retries} retries after a 503");
    // Kill n1 once the run is under way and its workers hold jobs.
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let counts = statuses(&db).await;
        if counts.get("succeeded").copied().unwrap_or(0) >= 60 {
            break;
        }
        assert!(Instant::now() < deadline, "no progress: {counts:?}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    nodes[1].kill9();
    let killed_at = Instant::now();
    let orphans: Vec<(String,)> =
        sqlx::query_as("SELECT id FROM jobs WHERE status = 'running' AND lease_owner LIKE 'n1-%'")
            .fetch_all(&db)
            .await
            .unwrap();
    assert!(!orphans.is_empty(), "n1 held no job when it was killed");
    // The other nodes take them over once the lease expires, at the next sweep (every half
    // lease): within 3 s, plus 3 s of slack for a loaded machine.
    let bound = Duration::from_secs_f64(LEASE_S * 1.5 + 3.0);
    loop {
        let (still,): (i64,) = sqlx::query_as(
            "SELECT COUNT(*) FROM jobs WHERE status = 'running' AND lease_owner LIKE 'n1-%'",
        )
        .fetch_one(&db)
        .await
        .unwrap();
        if still == 0 {
            break;
        }
        assert!(
            killed_at.elapsed() < bound,
            "{still} of n1's jobs not rescued within {bound:?}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let rescued_in = killed_at.elapsed();
    drained(&db, 300, Duration::from_secs(180)).await;
    let attempts = exactly_once(&db, &ids).await;
    for (id,) in &orphans {
        assert_eq!(attempts[id], 2, "orphan {id} ran again as attempt 2");
    }
    let reruns = attempts.values().filter(|&&a| a > 1).count();
    assert_eq!(
        reruns,
        orphans.len(),
        "only the killed node's jobs ran twice"
    );
    eprintln!(
        "killed n1 holding {} jobs; rescued by the other nodes in {:.2} s (bound {:.1} s)",
        orphans.len(),
        rescued_in.as_secs_f64(),
        bound.as_secs_f64()
    );
    db.close().await;
    drop(nodes);
    schema.drop_schema().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(
    not(dcr_pg),
    ignore = "set DCR_TEST_DATABASE_URL to run the multi-node tests"
)]
async fn a_cancel_sent_to_one_node_stops_a_job_on_another() {
    let (dir, schema) = (TempDir::new("cluster-cancel"), PgSchema::new().await);
    // The job must run on B: B starts alone and claims it before A exists.
    let mut b = start_nodes(&dir, &schema, &["b"]).await.remove(0);
    let on_b = b.http;
    let id = on_b.submit_text(ENDLESS).await;
    on_b.wait_for_status(&id, "running", Duration::from_secs(10))
        .await;
    let a = start_nodes(&dir, &schema, &["a"]).await.remove(0);
    let on_a = a.http;
    // A long-poll and an event stream on A, for a job running on B.
    let poll = {
        let id = id.clone();
        tokio::spawn(async move {
            let started = Instant::now();
            let (status, record) = on_a.get_json(&format!("/v1/jobs/{id}?wait_s=20")).await;
            assert_eq!(status, 200, "{record}");
            (record, started.elapsed())
        })
    };
    let stream = {
        let id = id.clone();
        tokio::spawn(async move { on_a.events(&id, Duration::from_secs(20)).await.1 })
    };
    tokio::time::sleep(Duration::from_millis(300)).await;
    let sent = Instant::now();
    let r = on_a.cancel(&id).await;
    assert!(r.status == 200 || r.status == 202, "{}", r.text());
    // An endless job: finishing at all within the bound means the cancel stopped it.
    let done = on_b.wait_until_finished(&id, Duration::from_secs(10)).await;
    assert_eq!(done["status"], "cancelled", "{done}");
    let stopped_in = sent.elapsed();
    let (polled, waited) = poll.await.unwrap();
    assert_eq!(polled["status"], "cancelled", "{polled}");
    // Well before its wait_s of 20 s: the change on B woke the long-poll on A.
    assert!(
        waited < Duration::from_secs(10),
        "long-poll returned after {waited:?}"
    );
    let events = sse_frames(&stream.await.unwrap());
    let last = events.last().expect("at least one event");
    assert_eq!(
        (last.0.as_str(), &last.1["status"]),
        ("status", &Value::from("cancelled"))
    );
    eprintln!("cancel via node a stopped the job on node b in {stopped_in:?}");
    b.kill9();
    drop(a);
    schema.drop_schema().await;
}
