//! The one harness of the integration tests.
//!
//! - [`TestApp`]: the service in-process on 127.0.0.1:0 with a temporary SQLite store (or
//!   a given [`ServeConfig`], or a PostgreSQL URL); it owns its directory and derefs to
//!   its client.
//! - [`Server`]: a `dcr serve` child process, for the tests that must `kill -9` one
//!   (durability, cluster); it derefs to the same client.
//! - [`Http`]: that client, over reqwest, every request bounded by a timeout, with the
//!   helpers every test uses to submit, wait for and read jobs: there is one way to wait,
//!   [`Http::wait_until_finished`] (a bounded `?wait_s` long-poll).
//! - For the library tests: [`accepted`] and [`preset_job`] (the paper preset merged with
//!   a patch, accepted as `POST /v1/jobs` would), and result comparison.
#![allow(dead_code)]

use dcr::domain::{Job, Limits};
use dcr::kinds::AcceptedJob;
use dcr::queue::JobStore;
use dcr::service::config::ServeConfig;
use dcr::service::server::Running;
use serde_json::{Value, json};
use std::net::SocketAddr;
use std::ops::Deref;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

// ---------------------------------------------------------------------------------------
// Library tests

/// The paper preset merged with `patch` (RFC 7386), accepted: validated, the kind's rules
/// checked, every default resolved.
pub fn accepted(patch: Value) -> AcceptedJob {
    let mut doc = json!({"preset": "paper"});
    dcr::input::merge_patch(&mut doc, patch);
    dcr::kinds::accept(doc, &Limits::default()).unwrap_or_else(|e| panic!("a valid job: {e}"))
}

/// The engine of [`accepted`]`(patch)` in SI.
pub fn preset_job(patch: Value) -> Job {
    accepted(patch).validated.job
}

/// The paper preset merged with `patch`, and why it is rejected.
pub fn rejected(patch: Value) -> dcr::input::ValidationError {
    let mut doc = json!({"preset": "paper"});
    dcr::input::merge_patch(&mut doc, patch);
    dcr::kinds::accept(doc, &Limits::default()).expect_err("the document must be rejected")
}

/// Relative difference against a scale that is never zero.
pub fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(f64::MIN_POSITIVE)
}

// ---------------------------------------------------------------------------------------
// The client

/// An HTTP response, read to the end.
#[derive(Debug, Clone)]
pub struct Response {
    pub status: u16,
    /// Header names lower-cased, in order.
    pub headers: Vec<(String, String)>,
    pub body: Vec<u8>,
}

impl Response {
    pub fn header(&self, name: &str) -> Option<&str> {
        let name = name.to_ascii_lowercase();
        self.headers
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v.as_str())
    }

    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }

    pub fn json(&self) -> Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| {
            panic!(
                "response body is not JSON ({e}); status {}: {}",
                self.status,
                truncate(&self.text(), 500)
            )
        })
    }

    /// Asserts an RFC 9457 problem with this status (`application/problem+json`, with
    /// type, title, status and detail); its body.
    pub fn problem(&self, status: u16, what: &str) -> Value {
        assert_eq!(
            self.status,
            status,
            "{what}: {}",
            truncate(&self.text(), 400)
        );
        assert_eq!(
            self.header("content-type"),
            Some("application/problem+json"),
            "{what}"
        );
        let body = self.json();
        assert_eq!(body["status"], json!(status), "{what}: {body}");
        assert!(
            body["title"].is_string() && body["detail"].is_string() && body["type"].is_string(),
            "{what}: {body}"
        );
        body
    }
}

pub fn truncate(s: &str, n: usize) -> String {
    if s.len() <= n {
        s.to_string()
    } else {
        let mut end = n;
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        format!("{}…", &s[..end])
    }
}

fn client() -> &'static reqwest::Client {
    static CLIENT: OnceLock<reqwest::Client> = OnceLock::new();
    CLIENT.get_or_init(reqwest::Client::new)
}

/// The statuses a job does not leave.
pub const FINISHED: [&str; 3] = ["succeeded", "failed", "cancelled"];

/// A client for one server address, as one tenant (its bearer token) or without a token.
#[derive(Debug, Clone, Copy)]
pub struct Http {
    pub addr: SocketAddr,
    /// Longest time one request may take (connect, send, read to the end).
    pub timeout: Duration,
    /// Sent as `Authorization: Bearer TOKEN` with every request.
    pub token: Option<&'static str>,
}

impl Http {
    pub fn new(addr: SocketAddr) -> Http {
        Http {
            addr,
            timeout: Duration::from_secs(30),
            token: None,
        }
    }

    /// The same client with a bearer token.
    pub fn with_token(self, token: &'static str) -> Http {
        Http {
            token: Some(token),
            ..self
        }
    }

    pub async fn get(&self, path: &str) -> std::io::Result<Response> {
        self.request("GET", path, &[], None).await
    }

    pub async fn post_json(
        &self,
        path: &str,
        headers: &[(&str, &str)],
        body: &str,
    ) -> std::io::Result<Response> {
        let mut all = vec![("content-type", "application/json")];
        all.extend_from_slice(headers);
        self.request("POST", path, &all, Some(body.as_bytes()))
            .await
    }

    pub async fn request(
        &self,
        method: &str,
        path: &str,
        headers: &[(&str, &str)],
        body: Option<&[u8]>,
    ) -> std::io::Result<Response> {
        let io = |e: reqwest::Error| std::io::Error::other(e.to_string());
        let method =
            reqwest::Method::from_bytes(method.as_bytes()).map_err(std::io::Error::other)?;
        let mut req = client()
            .request(method, format!("http://{}{path}", self.addr))
            .timeout(self.timeout);
        if let Some(token) = self.token {
            req = req.bearer_auth(token);
        }
        for (n, v) in headers {
            req = req.header(*n, *v);
        }
        if let Some(b) = body {
            req = req.body(b.to_vec());
        }
        let r = req.send().await.map_err(io)?;
        let status = r.status().as_u16();
        let headers = r
            .headers()
            .iter()
            .map(|(n, v)| {
                (
                    n.as_str().to_ascii_lowercase(),
                    v.to_str().unwrap_or_default().to_string(),
                )
            })
            .collect();
        let body = r.bytes().await.map_err(io)?.to_vec();
        Ok(Response {
            status,
            headers,
            body,
        })
    }

    /// `GET path`, panicking when the request itself fails.
    pub async fn fetch(&self, path: &str) -> Response {
        self.get(path)
            .await
            .unwrap_or_else(|e| panic!("GET {path}: {e}"))
    }

    /// `GET path`: status and JSON body.
    pub async fn get_json(&self, path: &str) -> (u16, Value) {
        let r = self.fetch(path).await;
        (r.status, r.json())
    }

    /// `POST path` with a JSON body (and no other header), panicking when the request
    /// itself fails.
    pub async fn post(&self, path: &str, body: &str) -> Response {
        self.post_json(path, &[], body)
            .await
            .unwrap_or_else(|e| panic!("POST {path}: {e}"))
    }

    /// `POST /v1/jobs`: status and JSON body (the job record, or a problem).
    pub async fn post_job(&self, document: &Value) -> (u16, Value) {
        let r = self.post("/v1/jobs", &document.to_string()).await;
        (r.status, r.json())
    }

    /// `POST /v1/jobs` of a document that must be accepted: its id.
    pub async fn submit(&self, document: &Value) -> String {
        self.submit_text(&document.to_string()).await
    }

    /// [`Http::submit`] of a document given as text.
    pub async fn submit_text(&self, document: &str) -> String {
        let r = self.post("/v1/jobs", document).await;
        assert_eq!(r.status, 202, "POST /v1/jobs: {}", truncate(&r.text(), 500));
        let id = r.json()["id"].as_str().expect("an id").to_string();
        assert_eq!(
            r.header("location"),
            Some(format!("/v1/jobs/{id}").as_str())
        );
        id
    }

    /// The job record (`GET /v1/jobs/{id}`, which must answer 200).
    pub async fn job(&self, id: &str) -> Value {
        let r = self.fetch(&format!("/v1/jobs/{id}")).await;
        assert_eq!(r.status, 200, "GET job {id}: {}", truncate(&r.text(), 300));
        r.json()
    }

    /// Long-polls (`?wait_s`, at most 5 s a request) until the job is finished; its
    /// record. Panics with the last record seen after `within`.
    pub async fn wait_until_finished(&self, id: &str, within: Duration) -> Value {
        let done = |r: &Value| FINISHED.contains(&r["status"].as_str().unwrap_or(""));
        let deadline = Instant::now() + within;
        let mut last = Value::Null;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            // The first request answers at once, so a finished job costs no wait.
            let wait = if last.is_null() {
                0.0
            } else {
                left.as_secs_f64().min(5.0)
            };
            let path = format!("/v1/jobs/{id}?wait_s={wait:.3}");
            let r = self.fetch(&path).await;
            assert_eq!(r.status, 200, "GET {path}: {}", truncate(&r.text(), 300));
            last = r.json();
            if done(&last) {
                return last;
            }
            assert!(
                Instant::now() < deadline,
                "job {id} not finished within {within:?}; last record: {last}"
            );
        }
    }

    /// Polls (every 20 ms) until the job's status is `status`; its record. Panics with
    /// the last record after `within`, or as soon as the job finished in another status.
    /// (A long-poll cannot wait for a passing status: it answers when the status differs
    /// from the one at the time of the request, which may already be past `status`.)
    pub async fn wait_for_status(&self, id: &str, status: &str, within: Duration) -> Value {
        let deadline = Instant::now() + within;
        loop {
            let r = self.job(id).await;
            let now = r["status"].as_str().unwrap_or("");
            if now == status {
                return r;
            }
            assert!(
                !FINISHED.contains(&now),
                "job {id} finished {now} while waiting for {status}: {r}"
            );
            assert!(
                Instant::now() < deadline,
                "job {id} not {status} within {within:?}; last record: {r}"
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }

    /// The result document of a succeeded job, as text (`GET /v1/jobs/{id}/result`).
    pub async fn result_text(&self, id: &str) -> String {
        let r = self.fetch(&format!("/v1/jobs/{id}/result")).await;
        assert_eq!(
            r.status,
            200,
            "GET result of {id}: {}",
            truncate(&r.text(), 300)
        );
        assert!(
            r.header("content-type")
                .is_some_and(|v| v.starts_with("application/json")),
            "result content type {:?}",
            r.header("content-type")
        );
        r.text()
    }

    /// The result document of a succeeded job.
    pub async fn result(&self, id: &str) -> Value {
        serde_json::from_str(&self.result_text(id).await)
            .unwrap_or_else(|e| panic!("the result of {id} is not JSON: {e}"))
    }

    /// The job's canonical document (`GET /v1/jobs/{id}/document`).
    pub async fn document(&self, id: &str) -> Value {
        let r = self.fetch(&format!("/v1/jobs/{id}/document")).await;
        assert_eq!(
            r.status,
            200,
            "GET document of {id}: {}",
            truncate(&r.text(), 300)
        );
        r.json()
    }

    /// `POST /v1/jobs/{id}/cancel`.
    pub async fn cancel(&self, id: &str) -> Response {
        let path = format!("/v1/jobs/{id}/cancel");
        self.request("POST", &path, &[], None)
            .await
            .unwrap_or_else(|e| panic!("POST {path}: {e}"))
    }

    /// Every job of this client's tenant via `GET /v1/jobs`, following `next_cursor`;
    /// `query` is appended (`&status=…`).
    pub async fn list_all(&self, query: &str) -> Vec<Value> {
        let mut jobs = Vec::new();
        let mut cursor: Option<String> = None;
        for _page in 0..1000 {
            let mut path = format!("/v1/jobs?limit=200{query}");
            if let Some(c) = &cursor {
                path.push_str(&format!("&cursor={c}"));
            }
            let r = self.fetch(&path).await;
            assert_eq!(r.status, 200, "GET {path}: {}", truncate(&r.text(), 300));
            let page = r.json();
            let items = page["jobs"].as_array().expect("jobs array").clone();
            assert!(items.len() <= 200, "a page holds at most the limit");
            jobs.extend(items);
            match page.get("next_cursor").and_then(Value::as_str) {
                Some(c) => cursor = Some(c.to_string()),
                None => return jobs,
            }
        }
        panic!("GET /v1/jobs pagination did not end after 1000 pages");
    }

    /// Reads `GET /v1/jobs/{id}/events` to its end (the stream closes once the job is
    /// finished), bounded by `within`; the response and the whole text.
    pub async fn events(&self, id: &str, within: Duration) -> (Response, String) {
        let path = format!("/v1/jobs/{id}/events");
        let mut req = client()
            .get(format!("http://{}{path}", self.addr))
            .timeout(within);
        if let Some(token) = self.token {
            req = req.bearer_auth(token);
        }
        let mut r = req
            .send()
            .await
            .unwrap_or_else(|e| panic!("GET {path}: {e}"));
        let head = Response {
            status: r.status().as_u16(),
            headers: r
                .headers()
                .iter()
                .map(|(n, v)| {
                    (
                        n.as_str().to_ascii_lowercase(),
                        v.to_str().unwrap_or_default().to_string(),
                    )
                })
                .collect(),
            body: Vec::new(),
        };
        let mut text = String::new();
        while let Some(chunk) = r
            .chunk()
            .await
            .unwrap_or_else(|e| panic!("reading {path} within {within:?}: {e}; so far: {text}"))
        {
            text.push_str(&String::from_utf8_lossy(&chunk));
        }
        (head, text)
    }
}

/// The frames of a server-sent event stream: (event name, JSON data) of each.
pub fn sse_frames(text: &str) -> Vec<(String, Value)> {
    text.split("\n\n")
        .filter_map(|frame| {
            let name = frame.lines().find_map(|l| l.strip_prefix("event: "))?;
            let data = frame.lines().find_map(|l| l.strip_prefix("data: "))?;
            let data = serde_json::from_str(data)
                .unwrap_or_else(|e| panic!("event data is not JSON ({e}): {data}"));
            Some((name.to_string(), data))
        })
        .collect()
}

// ---------------------------------------------------------------------------------------
// The service in-process

/// The service in-process on 127.0.0.1:0, with its own temporary directory (the SQLite
/// database lives there). Derefs to its client; [`TestApp::shutdown`] stops it.
pub struct TestApp {
    running: Option<Running>,
    pub http: Http,
    dir: TempDir,
}

impl Deref for TestApp {
    type Target = Http;
    fn deref(&self) -> &Http {
        &self.http
    }
}

impl TestApp {
    /// Two workers, the default settings, a fresh SQLite database.
    pub async fn spawn() -> TestApp {
        TestApp::spawn_with(|_| {}).await
    }

    /// [`TestApp::spawn`] with settings changed by `tweak`.
    pub async fn spawn_with(tweak: impl FnOnce(&mut ServeConfig)) -> TestApp {
        TestApp::spawn_in(TempDir::new("app"), tweak).await
    }

    /// The service on the SQLite database in `dir` (a fresh one, or one a previous
    /// [`TestApp::stop`] handed back).
    pub async fn spawn_in(dir: TempDir, tweak: impl FnOnce(&mut ServeConfig)) -> TestApp {
        let mut config = ServeConfig::for_database(&dir.database_url());
        config.workers = Some(2);
        tweak(&mut config);
        TestApp::with_config(config, dir).await
    }

    /// The service on a PostgreSQL database (a [`PgSchema`]'s URL), two workers.
    pub async fn postgres(url: &str, tweak: impl FnOnce(&mut ServeConfig)) -> TestApp {
        let mut config = ServeConfig::for_database(url);
        config.workers = Some(2);
        tweak(&mut config);
        TestApp::with_config(config, TempDir::new("app-pg")).await
    }

    /// The service with `config` as given, except that it listens on 127.0.0.1:0;
    /// `dir` is kept as long as the app.
    pub async fn with_config(config: ServeConfig, dir: TempDir) -> TestApp {
        TestApp::try_with_config(config, dir)
            .await
            .expect("the in-process server starts")
    }

    /// [`TestApp::with_config`], or why the service refused to start.
    pub async fn try_with_config(mut config: ServeConfig, dir: TempDir) -> anyhow::Result<TestApp> {
        config.bind = "127.0.0.1:0".into();
        let running =
            tokio::time::timeout(Duration::from_secs(60), dcr::service::server::start(config))
                .await
                .expect("the in-process server starts (or refuses to) within 60 s")?;
        Ok(TestApp {
            http: Http::new(running.addr),
            running: Some(running),
            dir,
        })
    }

    pub fn addr(&self) -> SocketAddr {
        self.http.addr
    }

    /// The started service (its state: the store, readiness).
    pub fn running(&self) -> &Running {
        self.running.as_ref().expect("the app is running")
    }

    /// The job store the service runs on.
    pub fn store(&self) -> Arc<dyn JobStore> {
        self.running().state.runtime.store.clone()
    }

    pub fn dir(&self) -> &TempDir {
        &self.dir
    }

    /// Graceful shutdown (bounded), then the directory is removed.
    pub async fn shutdown(self) {
        drop(self.stop().await);
    }

    /// Graceful shutdown (bounded); the directory with the database, to start again on.
    pub async fn stop(mut self) -> TempDir {
        let running = self.running.take().expect("the app is running");
        tokio::time::timeout(Duration::from_secs(60), running.shutdown())
            .await
            .expect("the server shuts down within 60 s");
        self.dir
    }
}

/// A fresh directory under the system temp dir, removed on drop.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static N: AtomicUsize = AtomicUsize::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let dir = std::env::temp_dir().join(format!(
            "dcr-{tag}-{}-{nanos}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::SeqCst)
        ));
        std::fs::create_dir_all(&dir).expect("creating the temporary directory");
        TempDir(dir)
    }

    pub fn path(&self) -> &Path {
        &self.0
    }

    pub fn database_url(&self) -> String {
        format!("sqlite://{}", self.0.join("dcr.sqlite").display())
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

// ---------------------------------------------------------------------------------------
// Results

/// A result document as text with every `"elapsed_ms":NUMBER` member removed (the one
/// field that differs between runs), and how many were removed. Comparing these texts
/// compares every other number bit for bit (serde_json prints the shortest round-trip
/// form of each f64).
pub fn strip_elapsed(text: &str) -> (String, usize) {
    const KEY: &str = "\"elapsed_ms\":";
    let mut out = String::with_capacity(text.len());
    let mut rest = text.trim_end();
    let mut count = 0;
    while let Some(at) = rest.find(KEY) {
        out.push_str(&rest[..at]);
        let after = &rest[at + KEY.len()..];
        let end = after
            .find([',', '}'])
            .expect("elapsed_ms is followed by , or }");
        // Drop the member and its trailing comma (or the preceding one before a '}').
        if after.as_bytes()[end] == b',' {
            rest = &after[end + 1..];
        } else {
            if out.ends_with(',') {
                out.pop();
            }
            rest = &after[end..];
        }
        count += 1;
    }
    out.push_str(rest);
    (out, count)
}

/// Checks that a stored result equals a reference (the CLI's, or another job's) for the
/// same document, save elapsed_ms.
pub fn assert_same_result(stored: &str, reference: &str, what: &str) {
    let stored_value: Value = serde_json::from_str(stored)
        .unwrap_or_else(|e| panic!("{what}: stored result is not JSON: {e}"));
    assert!(
        stored_value
            .pointer("/balance/solver/elapsed_ms")
            .is_some_and(Value::is_number),
        "{what}: the result has no balance.solver.elapsed_ms"
    );
    let (a, na) = strip_elapsed(stored);
    let (b, nb) = strip_elapsed(reference);
    assert_eq!(na, nb, "{what}: elapsed_ms members differ in number");
    if a != b {
        let at = a
            .bytes()
            .zip(b.bytes())
            .position(|(x, y)| x != y)
            .unwrap_or(a.len().min(b.len()));
        let from = at.saturating_sub(80);
        panic!(
            "{what}: the results differ at byte {at} (lengths {} and {}):\n  stored:    {}\n  reference: {}",
            a.len(),
            b.len(),
            &a[from..(at + 80).min(a.len())],
            &b[from..(at + 80).min(b.len())],
        );
    }
}

/// `dcr run -` on a document: its stdout, trimmed.
pub fn dcr_run(bin: &str, document: &str) -> String {
    use std::io::Write;
    let mut child = Command::new(bin)
        .args(["run", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting dcr run");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(document.as_bytes())
        .expect("writing the document");
    let out = child.wait_with_output().expect("dcr run finishes");
    assert!(
        out.status.success(),
        "dcr run - failed on {document}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .expect("utf-8 output")
        .trim_end()
        .to_string()
}

// ---------------------------------------------------------------------------------------
// PostgreSQL

/// A fresh schema on the test PostgreSQL server (`DCR_TEST_DATABASE_URL`), and the URL
/// that selects it: tests running at once never see each other's jobs. `drop_schema`
/// removes it; schemas left by a test that panicked are removed by a later run after an
/// hour.
pub struct PgSchema {
    base: String,
    pub name: String,
    pub url: String,
}

pub fn pg_base_url() -> String {
    std::env::var("DCR_TEST_DATABASE_URL").expect(
        "these tests were compiled with DCR_TEST_DATABASE_URL set; set it when running them too",
    )
}

impl PgSchema {
    pub async fn new() -> PgSchema {
        use sqlx::Connection;
        let base = pg_base_url();
        let secs = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        let name = format!(
            "dcr_t_{secs}_{}",
            &uuid::Uuid::new_v4().simple().to_string()[..8]
        );
        let mut conn = sqlx::PgConnection::connect(&base)
            .await
            .expect("connecting to DCR_TEST_DATABASE_URL");
        let stale: Vec<(String,)> = sqlx::query_as(
            "SELECT nspname::TEXT FROM pg_namespace WHERE nspname LIKE 'dcr\\_t\\_%'",
        )
        .fetch_all(&mut conn)
        .await
        .expect("listing test schemas");
        for (schema,) in stale {
            let created: u64 = schema
                .split('_')
                .nth(2)
                .and_then(|s| s.parse().ok())
                .unwrap_or(0);
            if created + 3600 < secs {
                let _ = sqlx::query(sqlx::AssertSqlSafe(format!(
                    "DROP SCHEMA IF EXISTS \"{schema}\" CASCADE"
                )))
                .execute(&mut conn)
                .await;
            }
        }
        sqlx::query(sqlx::AssertSqlSafe(format!("CREATE SCHEMA \"{name}\"")))
            .execute(&mut conn)
            .await
            .expect("creating the test schema");
        let sep = if base.contains('?') { '&' } else { '?' };
        let url = format!("{base}{sep}options=-c%20search_path%3D{name}");
        PgSchema { base, name, url }
    }

    pub async fn drop_schema(&self) {
        use sqlx::Connection;
        let mut conn = sqlx::PgConnection::connect(&self.base)
            .await
            .expect("connecting to DCR_TEST_DATABASE_URL");
        sqlx::query(sqlx::AssertSqlSafe(format!(
            "DROP SCHEMA IF EXISTS \"{}\" CASCADE",
            self.name
        )))
        .execute(&mut conn)
        .await
        .expect("dropping the test schema");
    }
}

// ---------------------------------------------------------------------------------------
// The service as a child process

/// A `dcr serve` child process, SIGKILLed when dropped. Derefs to its client.
pub struct Server {
    pub child: Child,
    pub http: Http,
    pub log: PathBuf,
}

impl Deref for Server {
    type Target = Http;
    fn deref(&self) -> &Http {
        &self.http
    }
}

/// A loopback port free now and never handed out before by this process: a port is free
/// again once the probe closes it, so two servers started one after the other could get
/// the same one, the second fail to bind it, and its `/healthz` be answered by the first
/// (the cluster test once counted one node twice that way).
pub fn free_port() -> u16 {
    static GIVEN: std::sync::Mutex<Vec<u16>> = std::sync::Mutex::new(Vec::new());
    let mut given = GIVEN.lock().unwrap_or_else(|e| e.into_inner());
    loop {
        let l = std::net::TcpListener::bind("127.0.0.1:0").expect("binding a free port");
        let port = l.local_addr().expect("local addr").port();
        if !given.contains(&port) {
            given.push(port);
            return port;
        }
    }
}

impl Server {
    /// Starts `dcr serve` on a free port with `database` and `flags`, logging to
    /// `dir/TAG.log`; no `DCR_*` variable of the test's environment reaches it.
    pub fn start(dir: &Path, database: &str, tag: &str, flags: &[&str]) -> Server {
        let addr: SocketAddr = format!("127.0.0.1:{}", free_port()).parse().unwrap();
        let log = dir.join(format!("{tag}.log"));
        let out = std::fs::File::create(&log).expect("creating the log file");
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_dcr"));
        // Only the flags below configure the server.
        for (k, _) in std::env::vars() {
            if k.starts_with("DCR_") {
                cmd.env_remove(k);
            }
        }
        cmd.args(["serve", "--bind", &addr.to_string(), "--database", database])
            .args(flags)
            .stdin(Stdio::null())
            .stdout(out.try_clone().expect("log handle"))
            .stderr(out);
        let child = cmd.spawn().expect("starting dcr serve");
        Server {
            child,
            http: Http::new(addr),
            log,
        }
    }

    pub fn addr(&self) -> SocketAddr {
        self.http.addr
    }

    pub fn log_tail(&self) -> String {
        let text = std::fs::read_to_string(&self.log).unwrap_or_default();
        let start = text.len().saturating_sub(3000);
        let mut s = start;
        while !text.is_char_boundary(s) {
            s += 1;
        }
        text[s..].to_string()
    }

    /// Waits until `GET /healthz` answers 200 (bounded).
    pub async fn wait_healthy(&mut self, within: Duration) {
        let http = Http {
            timeout: Duration::from_secs(2),
            ..self.http
        };
        let deadline = Instant::now() + within;
        loop {
            if let Some(status) = self.child.try_wait().expect("polling the child") {
                panic!("dcr serve exited with {status}:\n{}", self.log_tail());
            }
            // Answered, and by this child: its log names the address it serves.
            if let Ok(r) = http.get("/healthz").await
                && r.status == 200
                && std::fs::read_to_string(&self.log)
                    .is_ok_and(|log| log.contains(&self.http.addr.to_string()))
            {
                assert_eq!(r.json()["status"], "ok");
                return;
            }
            assert!(
                Instant::now() < deadline,
                "dcr serve did not answer /healthz within {within:?}:\n{}",
                self.log_tail()
            );
            tokio::time::sleep(Duration::from_millis(25)).await;
        }
    }

    /// SIGKILL (std's `Child::kill` on unix) and reap.
    pub fn kill9(&mut self) {
        self.child.kill().expect("SIGKILL");
        self.child.wait().expect("reaping the child");
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
