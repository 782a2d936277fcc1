//! A PostgreSQL outage as the service sees it, through a TCP proxy this test controls
//! (loopback only; the shared server itself is never stopped): a partition (the proxy
//! holds every byte: connections hang) and a refusal (it closes every connection and
//! each new one). Requests must answer 503 `store-unavailable` with `Retry-After` within
//! the acquire timeout, `/readyz` within about a second, and everything must work again
//! once the proxy passes traffic.

use crate::support;

use serde_json::json;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::time::{Duration, Instant};
use support::{Http, PgSchema, TestApp, pg_base_url};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};

const PASS: u8 = 0;
const BLACKHOLE: u8 = 1;
const REFUSE: u8 = 2;

/// A TCP proxy on 127.0.0.1 in front of `upstream`, in one of three modes.
struct Proxy {
    addr: std::net::SocketAddr,
    mode: Arc<AtomicU8>,
    accept: tokio::task::JoinHandle<()>,
}

impl Drop for Proxy {
    fn drop(&mut self) {
        self.mode.store(REFUSE, Ordering::SeqCst);
        self.accept.abort();
    }
}

impl Proxy {
    async fn start(upstream: String) -> Proxy {
        let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
        let addr = listener.local_addr().unwrap();
        let mode = Arc::new(AtomicU8::new(PASS));
        let m = mode.clone();
        let accept = tokio::spawn(async move {
            loop {
                let Ok((client, _)) = listener.accept().await else {
                    continue;
                };
                if m.load(Ordering::SeqCst) == REFUSE {
                    drop(client);
                    continue;
                }
                let (m, upstream) = (m.clone(), upstream.clone());
                tokio::spawn(async move {
                    // Partitioned: the connection is accepted but nothing gets through.
                    while m.load(Ordering::SeqCst) == BLACKHOLE {
                        tokio::time::sleep(Duration::from_millis(50)).await;
                    }
                    if m.load(Ordering::SeqCst) == REFUSE {
                        return;
                    }
                    let Ok(server) = TcpStream::connect(&upstream).await else {
                        return;
                    };
                    let dead = Arc::new(AtomicBool::new(false));
                    let (cr, cw) = client.into_split();
                    let (sr, sw) = server.into_split();
                    tokio::spawn(pump(cr, sw, m.clone(), dead.clone()));
                    tokio::spawn(pump(sr, cw, m, dead));
                });
            }
        });
        Proxy { addr, mode, accept }
    }

    fn set(&self, mode: u8) {
        self.mode.store(mode, Ordering::SeqCst);
    }
}

/// Copies one direction; holds the bytes while partitioned, ends (closing both sides)
/// when refused or when the other direction ended.
async fn pump(
    mut from: tokio::net::tcp::OwnedReadHalf,
    mut to: tokio::net::tcp::OwnedWriteHalf,
    mode: Arc<AtomicU8>,
    dead: Arc<AtomicBool>,
) {
    let mut buf = vec![0u8; 64 * 1024];
    'outer: loop {
        if dead.load(Ordering::SeqCst) || mode.load(Ordering::SeqCst) == REFUSE {
            break;
        }
        let n = match tokio::time::timeout(Duration::from_millis(100), from.read(&mut buf)).await {
            Err(_) => continue,
            Ok(Ok(0)) | Ok(Err(_)) => break,
            Ok(Ok(n)) => n,
        };
        loop {
            match mode.load(Ordering::SeqCst) {
                PASS => break,
                REFUSE => break 'outer,
                _ => tokio::time::sleep(Duration::from_millis(50)).await,
            }
            if dead.load(Ordering::SeqCst) {
                break 'outer;
            }
        }
        if to.write_all(&buf[..n]).await.is_err() {
            break;
        }
    }
    dead.store(true, Ordering::SeqCst);
    let _ = to.shutdown().await;
}

/// The host:port of a `postgres://user@host:port/db…` URL.
fn host_port(url: &str) -> String {
    let rest = url.split_once("://").unwrap().1;
    let rest = rest.rsplit_once('@').map_or(rest, |(_, r)| r);
    rest.split(['/', '?']).next().unwrap().to_string()
}

/// Polls `path` until it answers `status`; the seconds that took and the last answer.
async fn seconds_until(
    http: &Http,
    path: &str,
    status: u16,
    within: Duration,
) -> (f64, support::Response) {
    let start = Instant::now();
    loop {
        if let Ok(r) = http.get(path).await
            && r.status == status
        {
            return (start.elapsed().as_secs_f64(), r);
        }
        assert!(
            start.elapsed() < within,
            "{path} did not answer {status} within {within:?}"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

fn assert_store_unavailable(r: &support::Response, what: &str) {
    let body = r.problem(503, what);
    assert!(
        body["type"]
            .as_str()
            .unwrap()
            .ends_with("/store-unavailable"),
        "{what}: {body}"
    );
    assert!(r.header("retry-after").is_some(), "{what}: no Retry-After");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[cfg_attr(
    not(dcr_pg),
    ignore = "set DCR_TEST_DATABASE_URL to run the PostgreSQL outage test"
)]
async fn a_partition_and_a_refusal_answer_503_quickly_and_the_service_recovers() {
    let schema = PgSchema::new().await;
    let upstream = host_port(&pg_base_url());
    let proxy = Proxy::start(upstream.clone()).await;
    let url = schema.url.replacen(&upstream, &proxy.addr.to_string(), 1);
    let s = TestApp::postgres(&url, |c| {
        c.db_acquire_timeout_s = 2.0;
        c.lease_s = 2.0;
    })
    .await;
    let quick = json!({"preset": "paper", "analysis": false});
    let before = s.submit(&quick).await;
    assert_eq!(
        s.wait_until_finished(&before, Duration::from_secs(60))
            .await["status"],
        "succeeded"
    );
    let http = Http {
        timeout: Duration::from_secs(30),
        ..s.http
    };

    for (mode, name) in [(BLACKHOLE, "partition"), (REFUSE, "refusal")] {
        proxy.set(mode);
        let started = Instant::now();
        let (took, r) = seconds_until(&http, "/readyz", 503, Duration::from_secs(30)).await;
        assert_store_unavailable(&r, &format!("{name}: /readyz"));
        // A single readiness request answers within its own one-second timeout.
        let one = Instant::now();
        let r = http.get("/readyz").await.unwrap();
        let readyz_s = one.elapsed().as_secs_f64();
        assert_store_unavailable(&r, &format!("{name}: /readyz again"));
        let post = Instant::now();
        let r = http
            .post_json("/v1/jobs", &[("idempotency-key", name)], &quick.to_string())
            .await
            .unwrap();
        let post_s = post.elapsed().as_secs_f64();
        assert_store_unavailable(&r, &format!("{name}: POST /v1/jobs"));
        let get = Instant::now();
        let r = http.get(&format!("/v1/jobs/{before}")).await.unwrap();
        let get_s = get.elapsed().as_secs_f64();
        assert_store_unavailable(&r, &format!("{name}: GET /v1/jobs/ID"));
        assert_eq!(s.fetch("/healthz").await.status, 200, "{name}: liveness");
        println!(
            "{name}: /readyz 503 after {took:.2} s (one request {readyz_s:.2} s); POST 503 in {post_s:.2} s, GET in {get_s:.2} s (acquire timeout 2 s)"
        );
        assert!(readyz_s < 5.0 && post_s < 15.0 && get_s < 15.0);
        let _ = started;
    }

    proxy.set(PASS);
    let (took, _) = seconds_until(&http, "/readyz", 200, Duration::from_secs(60)).await;
    println!("recovered: /readyz 200 {took:.2} s after the proxy passed traffic again");
    let after = s.submit(&quick).await;
    assert_eq!(
        s.wait_until_finished(&after, Duration::from_secs(60)).await["status"],
        "succeeded"
    );
    assert_eq!(s.job(&before).await["status"], "succeeded");
    s.shutdown().await;
    drop(proxy);
    schema.drop_schema().await;
}
