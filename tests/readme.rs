//! The README's curl session, run as a script against a fresh server: what a newcomer
//! pastes must work.

mod support;

use std::time::Duration;
use support::TestApp;

/// The shell block after the `<!-- curl-session -->` marker.
fn curl_session() -> String {
    let readme = include_str!("../README.md");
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
        script.contains("BASE=http://127.0.0.1:8080\n"),
        "the session starts from the default address"
    );
    let app = TestApp::spawn().await;
    let script = script.replace(
        "BASE=http://127.0.0.1:8080",
        &format!("BASE=http://{}", app.addr()),
    );
    let work = app.dir().path().join("session");
    std::fs::create_dir_all(&work).unwrap();
    let run = tokio::process::Command::new("bash")
        .args(["-euo", "pipefail", "-c", &script])
        .current_dir(&work)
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
