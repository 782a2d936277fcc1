//! The service as a hostile or unlucky client finds it: settings that must be refused,
//! idle and trickling connections, a crowd beyond the connection cap, a tenant that would
//! take every worker, and the small things (the bearer scheme's case, duplicate keys,
//! the metrics token, `nosniff`, progress past `max_iters`, the level of shutdown 503s).
//! The database outage is in `store_outage.rs`. Each test prints what it measured.

use crate::support;

use dcr::service::config::ServeConfig;
use serde_json::{Value, json};
use std::io::{Read, Write};
use std::net::TcpStream;
use std::process::Command;
use std::time::{Duration, Instant};
use support::{Http, Server, TempDir, TestApp};

const WITHIN: Duration = Duration::from_secs(60);

/// A job that runs until cancelled (a million swarm iterations without a stall test).
fn long_job() -> Value {
    json!({"preset": "paper", "analysis": false, "balance": {"solver": "particle_swarm", "max_iters": 1_000_000, "tolerance": 0}})
}

// ---------------------------------------------------------------------------------------
// Defect 5: configuration

/// Each setting that used to panic (or start a node whose workers all panic) is refused
/// before anything starts: exit code 2, one line naming the flag.
#[test]
fn out_of_range_settings_exit_2_with_one_line_naming_the_flag() {
    let cases: [(&[&str], &str); 14] = [
        (&["--cors-origins", "*,http://a.example"], "--cors-origins"),
        (&["--cors-origins", "not an origin"], "--cors-origins"),
        (&["--lease-s", "1e300"], "--lease-s"),
        (&["--lease-s", "1e-300"], "--lease-s"),
        (&["--job-timeout-s", "1e300"], "--job-timeout-s"),
        (&["--shutdown-grace-s", "1e300"], "--shutdown-grace-s"),
        (
            &["--retention-days", "18446744073709551615"],
            "--retention-days",
        ),
        (&["--max-wait-s", "inf"], "--max-wait-s"),
        (&["--auth-tokens", "t=A,t=B"], "--auth-tokens"),
        (&["--max-connections", "0"], "--max-connections"),
        (&["--header-read-timeout-s", "0"], "--header-read-timeout-s"),
        (&["--db-acquire-timeout-s", "1e9"], "--db-acquire-timeout-s"),
        (&["--workers", "0"], "--workers"),
        (&["--max-running-per-tenant=-1"], "--max-running-per-tenant"),
    ];
    for (flags, flag) in cases {
        let out = Command::new(env!("CARGO_BIN_EXE_dcr"))
            .args([
                "serve",
                "--bind",
                "127.0.0.1:0",
                "--database",
                "sqlite::memory:",
            ])
            .args(flags)
            .env_remove("DCR_AUTH_TOKENS")
            .output()
            .expect("dcr runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{flags:?}: {stderr}");
        assert!(
            stderr.contains(flag) && !stderr.contains("panicked"),
            "{flags:?}: {stderr}"
        );
    }
}

/// `--cors-origins '*'` (tower-http panicked on it) allows any origin.
#[tokio::test]
async fn cors_star_allows_any_origin() {
    let s = TestApp::spawn_with(|c| c.cors_origins = "*".into()).await;
    let r = s
        .request(
            "GET",
            "/healthz",
            &[("origin", "https://anywhere.example")],
            None,
        )
        .await
        .unwrap();
    assert_eq!(r.status, 200);
    assert_eq!(r.header("access-control-allow-origin"), Some("*"));
    s.shutdown().await;
}

/// A node whose workers are all gone (they ended, or panicked) is not ready.
#[tokio::test]
async fn readiness_is_503_when_no_worker_is_alive() {
    let s = TestApp::spawn().await;
    assert_eq!(s.fetch("/readyz").await.status, 200);
    // The workers stop (as after a panic in each); the node is not shutting down.
    let _ = s.running().state.runtime.shutdown.send(true);
    let deadline = Instant::now() + Duration::from_secs(30);
    while s.running().state.runtime.workers_alive() > 0 {
        assert!(Instant::now() < deadline, "the workers did not stop");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let body = s.fetch("/readyz").await.problem(503, "no worker alive");
    assert!(
        body["type"].as_str().unwrap().ends_with("/no-workers"),
        "{body}"
    );
    assert!(s.fetch("/healthz").await.status == 200);
    s.shutdown().await;
}

// ---------------------------------------------------------------------------------------
// Defect 7: the smaller ones

#[tokio::test]
async fn the_bearer_scheme_is_case_insensitive_and_metrics_need_a_token() {
    let s = TestApp::spawn_with(|c| c.auth_tokens = "tok-a=A".into()).await;
    for scheme in ["Bearer", "bearer", "BEARER"] {
        let r = s
            .request(
                "GET",
                "/v1/jobs",
                &[("authorization", &format!("{scheme} tok-a"))],
                None,
            )
            .await
            .unwrap();
        assert_eq!(r.status, 200, "{scheme}: {}", r.text());
    }
    s.fetch("/metrics")
        .await
        .problem(401, "metrics without a token");
    let with = s.with_token("tok-a").fetch("/metrics").await;
    assert_eq!(with.status, 200);
    assert!(with.text().contains("dcr_queue_depth"));
    s.shutdown().await;
}

#[tokio::test]
async fn a_repeated_json_key_is_400_naming_it() {
    let s = TestApp::spawn().await;
    let body = r#"{"preset": "paper", "max_points": 100, "analysis": false, "max_points": 200}"#;
    for path in ["/v1/jobs", "/v1/validate"] {
        let r = s.post(path, body).await;
        let p = r.problem(400, path);
        assert!(
            p["detail"].as_str().unwrap().contains("\"max_points\""),
            "{p}"
        );
    }
    // Nested objects too.
    let nested =
        r#"{"preset": "paper", "balance": {"solver": "nelder_mead", "solver": "particle_swarm"}}"#;
    let p = s.post("/v1/jobs", nested).await.problem(400, "nested");
    assert!(p["detail"].as_str().unwrap().contains("\"solver\""), "{p}");
    assert!(s.list_all("").await.is_empty());
    s.shutdown().await;
}

/// `nosniff` on API answers, problems and plots; a swarm's progress (its polish included)
/// never reports more iterations than `max_iters`.
#[tokio::test]
async fn nosniff_everywhere_and_progress_within_max_iters() {
    let s = TestApp::spawn().await;
    let id = s
        .submit(&json!({"preset": "paper", "analysis": false,
            "balance": {"solver": "particle_swarm", "max_iters": 60, "swarm_size": 12, "tolerance": 0}}))
        .await;
    let job = s.wait_until_finished(&id, WITHIN).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let p = &job["progress"];
    println!("progress at the end: {p}");
    assert!(
        p["iteration"].as_u64().unwrap() <= p["max_iters"].as_u64().unwrap(),
        "{p}"
    );
    for path in [
        format!("/v1/jobs/{id}"),
        format!("/v1/jobs/{id}/result"),
        format!("/v1/jobs/{id}/plots/forces.svg"),
        "/v1/jobs/nope".to_string(),
        "/healthz".to_string(),
    ] {
        let r = s.fetch(&path).await;
        assert!(r.status == 200 || r.status == 404, "{path}: {}", r.status);
        assert_eq!(
            r.header("x-content-type-options"),
            Some("nosniff"),
            "{path}"
        );
    }
    s.shutdown().await;
}

/// The 503s a draining node answers are logged at warn at most, never at error.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_503s_are_not_logged_as_errors() {
    let dir = TempDir::new("shutdown-log");
    let mut server = Server::start(
        dir.path(),
        &dir.database_url(),
        "node",
        &["--workers", "1", "--shutdown-grace-s", "3"],
    );
    server.wait_healthy(WITHIN).await;
    let id = server.submit(&long_job()).await;
    server.wait_for_status(&id, "running", WITHIN).await;
    let pid = server.child.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success()
    );
    let quick = Http {
        timeout: Duration::from_secs(5),
        ..server.http
    };
    let mut unavailable = 0;
    let deadline = Instant::now() + Duration::from_secs(30);
    while Instant::now() < deadline {
        match quick.get("/readyz").await {
            Ok(r) if r.status == 503 => {
                unavailable += 1;
                let post = quick
                    .post_json("/v1/jobs", &[], r#"{"preset": "paper"}"#)
                    .await;
                if let Ok(p) = post {
                    assert!(p.status == 503 || p.status == 202, "{}", p.status);
                }
            }
            Ok(_) => {}
            Err(_) => break,
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let _ = server.child.wait();
    let log = std::fs::read_to_string(&server.log).unwrap();
    println!("503s answered while draining: {unavailable}");
    assert!(unavailable > 0, "{log}");
    assert!(!log.contains("ERROR"), "{log}");
}

// ---------------------------------------------------------------------------------------
// Defect 1: connections

fn raw_get(addr: std::net::SocketAddr, path: &str) -> std::io::Result<String> {
    let mut c = TcpStream::connect(addr)?;
    c.set_read_timeout(Some(Duration::from_secs(20)))?;
    write!(
        c,
        "GET {path} HTTP/1.1\r\nhost: x\r\nconnection: close\r\n\r\n"
    )?;
    let mut out = String::new();
    c.read_to_string(&mut out)?;
    Ok(out)
}

/// Seconds until the server closes `c` (reads EOF or an error), at most `within`.
fn seconds_until_closed(c: &mut TcpStream, within: Duration) -> Option<f64> {
    let start = Instant::now();
    c.set_read_timeout(Some(within)).unwrap();
    let mut buf = [0u8; 1024];
    loop {
        match c.read(&mut buf) {
            Ok(0) => return Some(start.elapsed().as_secs_f64()),
            Ok(_) => continue,
            Err(e)
                if e.kind() == std::io::ErrorKind::WouldBlock
                    || e.kind() == std::io::ErrorKind::TimedOut =>
            {
                return None;
            }
            Err(_) => return Some(start.elapsed().as_secs_f64()),
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idle_and_trickling_connections_are_closed_and_the_cap_keeps_healthz_answering() {
    let cap = 40;
    let s = TestApp::spawn_with(|c| {
        c.max_connections = cap;
        c.header_read_timeout_s = 1.0;
    })
    .await;
    let addr = s.addr();
    // The soft open-file limit was raised to the hard one.
    let (soft, hard) = rlimit::getrlimit(rlimit::Resource::NOFILE).unwrap();
    assert_eq!(soft, hard);
    let results = tokio::task::spawn_blocking(move || {
        // A connection that sends nothing, and one that trickles a header byte a second.
        let mut idle = TcpStream::connect(addr).unwrap();
        let idle_closed = seconds_until_closed(&mut idle, Duration::from_secs(20));
        let mut trickle = TcpStream::connect(addr).unwrap();
        let writer = trickle.try_clone().unwrap();
        let trickler = std::thread::spawn(move || {
            let mut w = writer;
            let head = b"GET /healthz HTTP/1.1\r\nhost: x\r\nx-slow: ";
            for b in head.iter().chain([b'a'; 40].iter()) {
                if w.write_all(&[*b]).is_err() {
                    return;
                }
                std::thread::sleep(Duration::from_millis(300));
            }
        });
        let trickle_closed = seconds_until_closed(&mut trickle, Duration::from_secs(20));
        let _ = trickler.join();
        // Fill the cap and the overflow lane with connections that send nothing.
        let crowd: Vec<TcpStream> = (0..cap + 2 * dcr::service::listen::OVERFLOW_LANE)
            .filter_map(|_| TcpStream::connect(addr).ok())
            .collect();
        std::thread::sleep(Duration::from_millis(200));
        (idle_closed, trickle_closed, crowd)
    })
    .await
    .unwrap();
    let (idle_closed, trickle_closed, crowd) = results;
    println!(
        "idle connection closed after {idle_closed:?} s, trickling one after {trickle_closed:?} s (header-read timeout 1 s)"
    );
    assert!(idle_closed.is_some_and(|t| t < 15.0), "{idle_closed:?}");
    assert!(
        trickle_closed.is_some_and(|t| t < 15.0),
        "{trickle_closed:?}"
    );
    // The crowd holds every slot: health checks still answer (until the crowd's own
    // header timeout frees the lane, a new connection may be closed at once instead).
    let started = Instant::now();
    let mut healthz = None;
    while healthz.is_none() && started.elapsed() < Duration::from_secs(20) {
        if let Ok(r) = tokio::task::spawn_blocking(move || raw_get(addr, "/healthz"))
            .await
            .unwrap()
            && r.starts_with("HTTP/1.1 200")
        {
            healthz = Some(started.elapsed().as_secs_f64());
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    println!(
        "{} connections held against a cap of {cap}; /healthz answered after {healthz:?} s",
        crowd.len()
    );
    assert!(healthz.is_some(), "/healthz never answered under the crowd");
    drop(crowd);
    // Once the crowd is gone everything answers again.
    assert_eq!(s.fetch("/readyz").await.status, 200);
    s.shutdown().await;
}

/// Beyond the cap, a request other than a health check is refused at once with 503.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn beyond_the_cap_a_request_is_refused_fast() {
    let cap = 8;
    let s = TestApp::spawn_with(|c| {
        c.max_connections = cap;
        c.header_read_timeout_s = 30.0;
    })
    .await;
    let addr = s.addr();
    let (held, answer, healthz, took) = tokio::task::spawn_blocking(move || {
        let held: Vec<TcpStream> = (0..cap)
            .map(|_| TcpStream::connect(addr).unwrap())
            .collect();
        std::thread::sleep(Duration::from_millis(300));
        let started = Instant::now();
        let answer = raw_get(addr, "/v1/jobs").unwrap_or_default();
        let took = started.elapsed().as_secs_f64();
        let healthz = raw_get(addr, "/healthz").unwrap_or_default();
        (held, answer, healthz, took)
    })
    .await
    .unwrap();
    println!(
        "{} connections held; GET /v1/jobs refused in {took:.3} s",
        held.len()
    );
    assert!(answer.starts_with("HTTP/1.1 503"), "{answer}");
    assert!(
        answer.to_ascii_lowercase().contains("retry-after"),
        "{answer}"
    );
    assert!(healthz.starts_with("HTTP/1.1 200"), "{healthz}");
    assert!(took < 5.0);
    drop(held);
    s.shutdown().await;
}

// ---------------------------------------------------------------------------------------
// Defect 6: fairness

/// With `--max-running-per-tenant 1`, a tenant with two long jobs holds one worker: the
/// other tenant's job runs on the second and finishes.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_tenant_cannot_take_every_worker() {
    let s = TestApp::spawn_with(|c| {
        c.workers = Some(2);
        c.max_running_per_tenant = 1;
        c.auth_tokens = "tok-a=A,tok-b=B".into();
    })
    .await;
    let a = s.with_token("tok-a");
    let b = s.with_token("tok-b");
    let a1 = a.submit(&long_job()).await;
    let a2 = a.submit(&long_job()).await;
    a.wait_for_status(&a1, "running", WITHIN).await;
    let quick = b
        .submit(&json!({"preset": "paper", "analysis": false}))
        .await;
    let done = b.wait_until_finished(&quick, WITHIN).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    // A's second job waited the whole time.
    assert_eq!(a.job(&a2).await["status"], "queued");
    let running = a.list_all("&status=running").await.len();
    println!("tenant A: {running} running of 2 submitted while B's job ran and finished");
    assert_eq!(running, 1);
    for id in [&a1, &a2] {
        a.cancel(id).await;
    }
    s.shutdown().await;
}

#[test]
fn the_default_configuration_passes_its_own_checks() {
    ServeConfig::for_database("sqlite::memory:")
        .check()
        .unwrap();
}

// ---------------------------------------------------------------------------------------
// Defect 2: results

/// A job whose result is a few MB: a 100 000-point FRF (its grid and per-mode curves).
fn big_result_job() -> Value {
    json!({"preset": "paper", "kind": "analyze",
        "analysis": {"modal": true, "frf": {"points": 100000}, "critical_speeds": false,
            "response": false, "verification": false}})
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn results_are_served_compressed_and_a_reader_that_stalls_is_cut_off() {
    let s = TestApp::spawn_with(|c| c.write_timeout_s = 1.0).await;
    let id = s.submit(&big_result_job()).await;
    assert_eq!(
        s.wait_until_finished(&id, WITHIN).await["status"],
        "succeeded"
    );
    let path = format!("/v1/jobs/{id}/result");
    let plain = s.fetch(&path).await;
    assert_eq!(plain.status, 200);
    assert_eq!(plain.header("content-encoding"), None);
    // zstd: the stored bytes as they are.
    let zstd = s
        .request("GET", &path, &[("accept-encoding", "zstd, gzip")], None)
        .await
        .unwrap();
    assert_eq!(zstd.header("content-encoding"), Some("zstd"));
    assert_eq!(zstd::decode_all(zstd.body.as_slice()).unwrap(), plain.body);
    // gzip (or br) when zstd is not accepted.
    let gzip = s
        .request("GET", &path, &[("accept-encoding", "gzip")], None)
        .await
        .unwrap();
    assert_eq!(gzip.header("content-encoding"), Some("gzip"));
    println!(
        "result {} bytes; zstd {} bytes, gzip {} bytes",
        plain.body.len(),
        zstd.body.len(),
        gzip.body.len()
    );
    assert!(zstd.body.len() * 2 < plain.body.len() && gzip.body.len() * 2 < plain.body.len());
    // A client that requests the result and never reads is cut off by the write timeout.
    let addr = s.addr();
    let total = plain.body.len();
    let (got, closed) = tokio::task::spawn_blocking(move || {
        let mut c = TcpStream::connect(addr).unwrap();
        write!(c, "GET {path} HTTP/1.1\r\nhost: x\r\n\r\n").unwrap();
        std::thread::sleep(Duration::from_secs(6));
        c.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
        let mut got = 0usize;
        let mut buf = vec![0u8; 1 << 16];
        let closed = loop {
            match c.read(&mut buf) {
                Ok(0) => break true,
                Ok(n) => got += n,
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break false,
                Err(_) => break true,
            }
        };
        (got, closed)
    })
    .await
    .unwrap();
    println!("stalled reader: {got} of {total} bytes before the server closed (write timeout 1 s)");
    assert!(closed && got < total, "{got} of {total}, closed {closed}");
    s.shutdown().await;
}

#[tokio::test]
async fn a_result_over_the_cap_is_refused_at_submit_naming_what_drives_it() {
    let s = TestApp::spawn().await;
    // The largest document the limits allowed: about 160 MB of result.
    let huge = json!({"preset": "paper", "max_points": 100000, "balance": {"compare": true},
        "analysis": {"frf": {"points": 100000, "full_matrix": true}}});
    let p = s
        .post("/v1/jobs", &huge.to_string())
        .await
        .problem(422, "huge result");
    let e = p["errors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["rule"] == "result_size_cap")
        .unwrap_or_else(|| panic!("{p}"));
    let detail = e["detail"].as_str().unwrap();
    for field in [
        "/max_points",
        "/analysis/frf/points",
        "/analysis/frf/full_matrix",
        "/balance/compare",
    ] {
        assert!(detail.contains(field), "{detail}");
    }
    println!("{detail}");
    // The default job is far below it.
    assert_eq!(
        s.post_job(&json!({"preset": "paper", "analysis": false}))
            .await
            .0,
        202
    );
    s.shutdown().await;
}

// ---------------------------------------------------------------------------------------
// Defect 3: memory

fn resident_mb() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let kb: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
        .unwrap();
    kb / 1024.0
}

/// A job with a large kinematic sample set (the memory a run takes grows with it).
fn big_memory_job() -> Value {
    json!({"preset": "paper", "kind": "analyze", "analysis": false, "sample_rate_hz": 200000})
}

/// A `mean` or `peak` objective keeps a block per sample of the optimised profile, for
/// the force and the moment (3 rows × (J + 1) each), twice (as built, and interleaved
/// four blocks side by side): the memory estimate holds them beside what an `rms` job needs.
#[test]
fn a_per_sample_objective_is_in_the_memory_estimate() {
    let base = json!({"analysis": false});
    let rms = support::accepted(base.clone()).cost().memory_bytes;
    for metric in ["mean", "peak"] {
        let job = support::accepted(
            json!({"analysis": false, "balance": {"objective": {"metric": metric}}}),
        );
        let j = &job.validated.job;
        let samples = j
            .profile(dcr::domain::Profile::Vs)
            .sample_count(j.sample_rate) as u64;
        let columns = j.counterweights.len() as u64 + 1;
        let blocks = 2 * samples * 3 * columns * 8 * 2;
        let estimate = job.cost().memory_bytes;
        assert!(
            estimate >= rms + blocks,
            "{metric}: {estimate} B against {rms} B for rms and {blocks} B of blocks"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn running_jobs_share_a_memory_budget_and_give_memory_back() {
    let job = support::accepted(big_memory_job());
    let estimate_mb = job.cost().memory_bytes >> 20;
    // Room for one such job at a time, not two.
    let budget = estimate_mb * 3 / 2;
    let s = TestApp::spawn_with(|c| {
        c.workers = Some(2);
        c.memory_budget_mb = budget;
    })
    .await;
    let before = resident_mb();
    // Four, so the hand-over from one to the next happens three times.
    let mut ids = Vec::new();
    for _ in 0..4 {
        ids.push(s.submit(&big_memory_job()).await);
    }
    let mut most_running = 0;
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let running = s.list_all("&status=running").await.len();
        most_running = most_running.max(running);
        let done = s.list_all("&status=succeeded").await.len();
        if done == ids.len() {
            break;
        }
        assert!(Instant::now() < deadline, "the jobs did not finish");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    for id in &ids {
        assert_eq!(s.job(id).await["status"], "succeeded");
    }
    tokio::time::sleep(Duration::from_secs(1)).await;
    let after = resident_mb();
    println!(
        "estimate {estimate_mb} MB per job, budget {budget} MB: at most {most_running} running; resident {before:.0} MB before, {after:.0} MB after all"
    );
    // The guarantee: the two jobs never computed at the same time. A worker learns a job's
    // estimate by claiming it, so a job that does not fit shows `running` for the moment
    // between its claim and its return to the queue (`most_running` may read 2); that
    // claim is refunded and leaves the job unstarted, so each record's started_at is the
    // claim it ran under.
    let mut spans = Vec::new();
    for id in &ids {
        let record = s.job(id).await;
        let at = |field: &str| {
            chrono::DateTime::parse_from_rfc3339(
                record[field]
                    .as_str()
                    .unwrap_or_else(|| panic!("{field} of {record}")),
            )
            .unwrap()
        };
        spans.push((at("started_at"), at("finished_at")));
    }
    spans.sort();
    assert!(
        spans.windows(2).all(|w| w[0].1 <= w[1].0),
        "jobs computed at the same time: {spans:?}"
    );
    assert!(after < before + estimate_mb as f64, "{before} → {after}");
    // A job that could never fit is refused at submit.
    let p = s
        .post(
            "/v1/jobs",
            &json!({"preset": "paper", "kind": "analyze", "analysis": false, "sample_rate_hz": 400000})
                .to_string(),
        )
        .await
        .problem(422, "over the budget");
    assert!(
        p["errors"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e["rule"] == "memory_budget"),
        "{p}"
    );
    s.shutdown().await;
}

// ---------------------------------------------------------------------------------------
// Defect 6: the evaluation budget

#[tokio::test]
async fn an_evaluation_budget_bounds_a_swarm_and_its_cap_is_checked_at_submit() {
    let s = TestApp::spawn_with(|c| c.max_evaluations = 50_000).await;
    let job = json!({"preset": "paper", "analysis": false,
        "balance": {"solver": "particle_swarm", "swarm_size": 1000, "max_iters": 1000000, "tolerance": 0}});
    let id = s.submit(&job).await;
    let done = s.wait_until_finished(&id, WITHIN).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    let solver = &s.result(&id).await["balance"]["solver"];
    println!("swarm 1000 x 10^6 iterations under a 50 000 budget: {solver:#}");
    assert_eq!(solver["termination"], "max_evaluations");
    assert!(solver["evaluations"].as_u64().unwrap() <= 50_000 + 2_000);
    let over = json!({"preset": "paper", "balance": {"max_evaluations": 60_000}});
    let p = s
        .post("/v1/jobs", &over.to_string())
        .await
        .problem(422, "over the cap");
    assert_eq!(p["errors"][0]["pointer"], "/balance/max_evaluations", "{p}");
    s.shutdown().await;
}
