//! The README's curl session, run as a script against a fresh server: what a newcomer
//! pastes must work.

use crate::support;

use std::time::Duration;
use support::TestApp;

/// The shell block after the `<!-- curl-session -->` marker.
fn curl_session() -> String {
    let readme = include_str!("../../README.md");
    let (_, after) = readme
        .split_once("<!-- curl-session -->\n```sh\n")
        .expect("README.md has a curl session block after its marker");
    let (script, _) = after.split_once("\n```").expect("the block is closed");
    script.to_string()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_readme_curl_session_works_as_pasted() {
    let script = curl_session();
    assert!(
        script.contains("BASE=${BASE:-http://127.0.0.1:8080}\n"),
        "the session takes BASE from the environment, with the default address"
    );
    assert!(
        !script.contains("grep"),
        "the session needs only curl and sed"
    );
    assert!(
        script.contains("cd \"$(mktemp -d)\""),
        "the session writes its files into a temporary directory"
    );
    let app = TestApp::spawn().await;
    // The session runs unchanged: the address comes from BASE, its files go to a new
    // directory under TMPDIR, and the working directory stays as it was.
    let tmp = app.dir().path().join("tmp");
    let here = app.dir().path().join("here");
    std::fs::create_dir_all(&tmp).unwrap();
    std::fs::create_dir_all(&here).unwrap();
    let run = tokio::process::Command::new("bash")
        .args(["-c", &script])
        .env("BASE", format!("http://{}", app.addr()))
        .env("TMPDIR", &tmp)
        .current_dir(&here)
        .kill_on_drop(true)
        .output();
    let out = tokio::time::timeout(Duration::from_secs(180), run)
        .await
        .expect("the session finishes within 180 s")
        .expect("bash runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "the session failed ({}):\nstdout: {}\nstderr: {stderr}",
        out.status,
        support::truncate(&stdout, 3000)
    );
    assert_eq!(
        std::fs::read_dir(&here).unwrap().count(),
        0,
        "nothing written into the working directory"
    );
    let dirs: Vec<_> = std::fs::read_dir(&tmp)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(dirs.len(), 1, "one temporary directory: {dirs:?}");
    let work = &dirs[0];
    // What it fetched is what it says.
    let result: serde_json::Value =
        serde_json::from_slice(&std::fs::read(work.join("result.json")).unwrap()).unwrap();
    assert!(result["rms"]["vs"]["F"]["reduction_pct"].as_f64().unwrap() > 90.0);
    assert!(result["modal"]["modes"].as_array().unwrap().len() == 6);
    for svg in ["forces.svg", "campbell.svg"] {
        let text = std::fs::read_to_string(work.join(svg)).unwrap();
        roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{svg} is not XML: {e}"));
        assert!(text.contains("<svg"), "{svg}");
    }
    assert!(stdout.contains("\"plots\":["), "the plot list was printed");
    assert!(
        stdout.contains("event: status"),
        "the event stream was printed"
    );
    assert!(
        stdout.contains("\"status\":\"cancelled\"") || stdout.contains("\"cancel_requested\":true")
    );
    // Each JSON answer printed ends its line: no run-together documents.
    assert!(
        !stdout.contains("}{"),
        "{}",
        support::truncate(&stdout, 3000)
    );
    // The bad document's answer names the field.
    assert!(
        stdout.contains("\"status\":422"),
        "{}",
        support::truncate(&stdout, 3000)
    );
    assert!(
        stdout.contains("/counterweights/0/"),
        "the 422 names the field"
    );
    app.shutdown().await;
}

/// A POST that fails stops the session at once, rather than waiting on an empty id.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_readme_curl_session_stops_when_the_server_is_not_there() {
    let script = curl_session();
    let dir = support::TempDir::new("readme-down");
    // A port nothing listens on: bind one, note it, let it go.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let run = tokio::process::Command::new("bash")
        .args(["-c", &script])
        .env("BASE", format!("http://127.0.0.1:{port}"))
        .env("TMPDIR", dir.path())
        .current_dir(dir.path())
        .kill_on_drop(true)
        .output();
    let out = tokio::time::timeout(Duration::from_secs(30), run)
        .await
        .expect("the session stops within 30 s")
        .expect("bash runs");
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("the POST failed"), "{stderr}");
}
