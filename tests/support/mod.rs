//! Helpers for the service tests: a small client over reqwest that returns whole
//! responses (status, headers, body) with every request bounded by a timeout, temporary
//! directories, result comparison.
#![allow(dead_code)]

use dcr::config::ServeConfig;
use serde_json::Value;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Duration;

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

/// A client for one server address.
#[derive(Debug, Clone, Copy)]
pub struct Http {
    pub addr: SocketAddr,
    /// Longest time one request may take (connect, send, read to the end).
    pub timeout: Duration,
}

impl Http {
    pub fn new(addr: SocketAddr) -> Http {
        Http {
            addr,
            timeout: Duration::from_secs(30),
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
}

/// The service in-process on port 0 with two workers, its database in `dir`.
pub async fn start(dir: &TempDir) -> dcr::server::Running {
    let mut config = ServeConfig::for_database(&dir.database_url());
    config.bind = "127.0.0.1:0".into();
    config.workers = Some(2);
    dcr::server::start(config)
        .await
        .expect("the in-process server starts")
}

pub async fn shutdown(running: dcr::server::Running) {
    tokio::time::timeout(Duration::from_secs(60), running.shutdown())
        .await
        .expect("the server shuts down within 60 s");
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

/// Checks that a stored result equals the CLI's for the same document, save elapsed_ms.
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
            "{what}: the stored result differs from `dcr run -` at byte {at} (lengths {} and {}):\n  service: {}\n  cli:     {}",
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
    use std::process::{Command, Stdio};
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

/// Every job of the default tenant via `GET /v1/jobs`, following `next_cursor`.
pub async fn list_all(http: &Http, query: &str) -> Vec<Value> {
    let mut jobs = Vec::new();
    let mut cursor: Option<String> = None;
    for _page in 0..1000 {
        let mut path = format!("/v1/jobs?limit=200{query}");
        if let Some(c) = &cursor {
            path.push_str(&format!("&cursor={c}"));
        }
        let r = http.get(&path).await.expect("GET /v1/jobs");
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
