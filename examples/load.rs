//! Load generator for `dcr serve` on loopback (the service issue's speed figures).
//!
//!   cargo run --release --example load -- URL[,URL…] [RATE_PER_S] [DURATION_S] [CONCURRENCY]
//!       [MAX_POINTS] [SAMPLE_RATE_HZ] [distinct] [no-traces]
//!
//! Several comma-separated URLs (nodes sharing one database) are used round-robin.
//! Phase 1, unloaded: 30 sequential POST → `GET ?wait_s` → result round trips of the
//! preset VS Nelder–Mead balance job; prints the median and p90 latency.
//! Phase 2, sustained: submits the same job (analyses off) at RATE per second for
//! DURATION seconds from CONCURRENCY client tasks while another task polls
//! `GET /v1/jobs/{id}` of submitted jobs; prints the completion rate and the GET latency
//! percentiles, the steady-state completion rate (jobs finished between 1 s into the
//! submission and its end, per second) with the backlog left when submission ended, and
//! the claim latency (created → started) of the submitted jobs. With `distinct`, each job
//! of phase 2 moves the block's centre of gravity by its own micrometre, so no two share
//! an engine and none finds its decomposition in the server's evaluation cache (the
//! arithmetic per job is the same). With `no-traces`, every job says `traces: false`.
//! Requests are bounded in count and time; it stops by itself.

use serde_json::{Value, json};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::sync::Mutex;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i]
}

async fn submit(client: &reqwest::Client, url: &str, body: &Value) -> Option<String> {
    let r = client
        .post(format!("{url}/v1/jobs"))
        .json(body)
        .send()
        .await
        .ok()?;
    if r.status() != reqwest::StatusCode::ACCEPTED {
        return None;
    }
    Some(r.json::<Value>().await.ok()?["id"].as_str()?.to_string())
}

/// Long-polls job `id` until it is finished (bounded by `deadline`); its final record.
async fn wait_finished(client: &reqwest::Client, url: &str, id: &str, deadline: Instant) -> Value {
    loop {
        let r: Value = client
            .get(format!("{url}/v1/jobs/{id}?wait_s=10"))
            .send()
            .await
            .expect("get")
            .json()
            .await
            .expect("json");
        if ["succeeded", "failed", "cancelled"]
            .iter()
            .any(|s| r["status"] == *s)
        {
            return r;
        }
        assert!(Instant::now() < deadline, "job {id} did not finish");
    }
}

#[tokio::main]
async fn main() {
    let args: Vec<String> = std::env::args().collect();
    let urls: Vec<String> = args
        .get(1)
        .map_or("http://127.0.0.1:8080", String::as_str)
        .split(',')
        .map(|u| u.trim_end_matches('/').to_string())
        .collect();
    let url = urls[0].clone();
    let rate: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(200.0);
    let duration: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let concurrency: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(16);
    let client = reqwest::Client::builder()
        .pool_max_idle_per_host(64)
        .build()
        .expect("client");

    // Phase 1: unloaded round trips.
    let max_points: usize = args.get(5).and_then(|s| s.parse().ok()).unwrap_or(500);
    let sample_rate: f64 = args.get(6).and_then(|s| s.parse().ok()).unwrap_or(10_000.0);
    let flag = |name: &str| args.iter().skip(7).any(|a| a == name);
    let distinct = flag("distinct");
    let job = json!({"preset": "paper", "balance": {"mode": "vs", "solver": "nelder_mead"}, "analysis": false, "max_points": max_points, "sample_rate_hz": sample_rate, "traces": !flag("no-traces")});
    let mut round_trips = Vec::new();
    for _ in 0..30 {
        let t = Instant::now();
        let id = submit(&client, &url, &job).await.expect("submit");
        let done = wait_finished(&client, &url, &id, t + Duration::from_secs(30)).await;
        assert_eq!(done["status"], "succeeded", "job {id}");
        let result = client
            .get(format!("{url}/v1/jobs/{id}/result"))
            .send()
            .await
            .expect("result");
        assert!(result.status().is_success());
        let _ = result.bytes().await;
        round_trips.push(t.elapsed().as_secs_f64() * 1e3);
    }
    round_trips.sort_by(f64::total_cmp);
    println!(
        "unloaded POST → result: median {:.1} ms, p90 {:.1} ms (n = {})",
        percentile(&round_trips, 0.5),
        percentile(&round_trips, 0.9),
        round_trips.len()
    );

    // Phase 2: sustained rate.
    let ids = Arc::new(Mutex::new(Vec::<(String, String)>::new()));
    let total = (rate * duration).round() as usize;
    let started = Instant::now();
    let started_ms = chrono::Utc::now().timestamp_millis();
    let interval = Duration::from_secs_f64(concurrency as f64 / rate);
    let mut submitters = Vec::new();
    for c in 0..concurrency {
        let url = urls[c % urls.len()].clone();
        let (client, ids, job) = (client.clone(), ids.clone(), job.clone());
        submitters.push(tokio::spawn(async move {
            let mut next = started + interval.mul_f64(c as f64 / concurrency as f64);
            let mut rejected = 0usize;
            for n in (c..total).step_by(concurrency) {
                tokio::time::sleep_until(next.into()).await;
                next += interval;
                let own;
                let body = if distinct {
                    let mut b = job.clone();
                    b["engine"] = json!({"cog_mm": [0.0, 0.0, (n + 1) as f64 * 1e-3]});
                    own = b;
                    &own
                } else {
                    &job
                };
                match submit(&client, &url, body).await {
                    Some(id) => ids.lock().await.push((url.clone(), id)),
                    None => rejected += 1,
                }
            }
            rejected
        }));
    }
    let poller = {
        let (client, ids) = (client.clone(), ids.clone());
        tokio::spawn(async move {
            let mut latencies = Vec::new();
            let end = started + Duration::from_secs_f64(duration);
            let mut k = 0usize;
            while Instant::now() < end {
                let id = {
                    let ids = ids.lock().await;
                    if ids.is_empty() {
                        None
                    } else {
                        k = (k + 7919) % ids.len();
                        Some(ids[k].clone())
                    }
                };
                if let Some((url, id)) = id {
                    let t = Instant::now();
                    if let Ok(r) = client.get(format!("{url}/v1/jobs/{id}")).send().await {
                        let _ = r.bytes().await;
                        latencies.push(t.elapsed().as_secs_f64() * 1e3);
                    }
                }
                tokio::time::sleep(Duration::from_millis(5)).await;
            }
            latencies
        })
    };
    let mut rejected = 0;
    for s in submitters {
        rejected += s.await.expect("submitter");
    }
    let submitted_in = started.elapsed().as_secs_f64();
    let mut latencies = poller.await.expect("poller");
    let ids = ids.lock().await.clone();
    // Wait for the backlog to drain (bounded).
    let deadline = Instant::now() + Duration::from_secs(120);
    let mut last_done = started.elapsed();
    let mut claims = Vec::with_capacity(ids.len());
    let mut finished = Vec::with_capacity(ids.len());
    for (url, id) in &ids {
        let done = wait_finished(&client, url, id, deadline).await;
        last_done = last_done.max(started.elapsed());
        if let (Some(created), Some(started)) = (
            done["created_at"].as_str().and_then(ms),
            done["started_at"].as_str().and_then(ms),
        ) {
            claims.push((started - created) as f64);
        }
        if let Some(f) = done["finished_at"].as_str().and_then(ms) {
            finished.push(f - started_ms);
        }
    }
    // Steady state: completions inside the submission window after its first second,
    // per second of that window; and what was still unfinished when submission ended.
    let window_ms = (submitted_in * 1e3) as i64;
    let steady = finished
        .iter()
        .filter(|&&f| f >= 1000 && f < window_ms)
        .count();
    let backlog = ids.len() - finished.iter().filter(|&&f| f < window_ms).count();
    claims.sort_by(f64::total_cmp);
    latencies.sort_by(f64::total_cmp);
    println!(
        "sustained: {} jobs submitted in {:.1} s ({:.0}/s offered, {} rejected), all finished after {:.1} s: {:.0} jobs/s",
        ids.len(),
        submitted_in,
        ids.len() as f64 / submitted_in,
        rejected,
        last_done.as_secs_f64(),
        ids.len() as f64 / last_done.as_secs_f64()
    );
    println!(
        "steady state: {:.0} jobs/s completed from 1 s to the end of submission; {} unfinished when submission ended",
        steady as f64 / ((window_ms - 1000).max(1) as f64 / 1e3),
        backlog
    );
    println!(
        "GET /v1/jobs/{{id}} under load: p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms (n = {})",
        percentile(&latencies, 0.5),
        percentile(&latencies, 0.99),
        latencies.last().copied().unwrap_or(f64::NAN),
        latencies.len()
    );
    println!(
        "claim latency (created → started): p50 {:.0} ms, p90 {:.0} ms, p99 {:.0} ms over {} node(s)",
        percentile(&claims, 0.5),
        percentile(&claims, 0.9),
        percentile(&claims, 0.99),
        urls.len()
    );
}

fn ms(rfc3339: &str) -> Option<i64> {
    Some(
        chrono::DateTime::parse_from_rfc3339(rfc3339)
            .ok()?
            .timestamp_millis(),
    )
}
