//! The plot endpoints against the in-process service: every listed plot is a
//! well-formed SVG (parsed with an XML parser) with labelled axes and the data series it
//! should draw; unknown plots, jobs without the data, bad parameters and unfinished jobs
//! get problem+json.

mod support;

use serde_json::{Value, json};
use std::time::Duration;
use support::{Http, Response, TestApp, truncate};

/// How long a job of these tests may take to finish.
const WITHIN: Duration = Duration::from_secs(180);

async fn get(http: &Http, path: &str) -> Response {
    http.fetch(path).await
}

/// A problem+json answer with this status; its body.
fn problem(r: &Response, status: u16, what: &str) -> Value {
    r.problem(status, what)
}

/// What a plot's SVG holds, as an XML parser reads it.
#[derive(Debug)]
struct Svg {
    width: f64,
    height: f64,
    texts: Vec<String>,
    /// Points of each data series (polylines of stroke width 2).
    series: Vec<Vec<(f64, f64)>>,
    circles: usize,
    /// (fill, opacity) of every rect.
    rects: Vec<(String, String)>,
}

fn parse_svg(text: &str, what: &str) -> Svg {
    let doc = roxmltree::Document::parse(text)
        .unwrap_or_else(|e| panic!("{what}: not well-formed XML: {e}"));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg", "{what}: root element");
    assert_eq!(
        root.tag_name().namespace(),
        Some("http://www.w3.org/2000/svg"),
        "{what}: SVG namespace"
    );
    let number = |n: roxmltree::Node, a: &str| -> f64 {
        n.attribute(a)
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("{what}: <{}> without numeric {a}", n.tag_name().name()))
    };
    let mut svg = Svg {
        width: number(root, "width"),
        height: number(root, "height"),
        texts: Vec::new(),
        series: Vec::new(),
        circles: 0,
        rects: Vec::new(),
    };
    for n in doc.descendants().filter(|n| n.is_element()) {
        match n.tag_name().name() {
            "text" => svg.texts.push(n.text().unwrap_or("").trim().to_string()),
            "polyline" if n.attribute("stroke-width") == Some("2") => {
                let points = n
                    .attribute("points")
                    .unwrap_or("")
                    .split_whitespace()
                    .map(|p| {
                        let (x, y) = p
                            .split_once(',')
                            .unwrap_or_else(|| panic!("{what}: bad point {p}"));
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect();
                svg.series.push(points);
            }
            "circle" => svg.circles += 1,
            "rect" => svg.rects.push((
                n.attribute("fill").unwrap_or("").to_string(),
                n.attribute("opacity").unwrap_or("").to_string(),
            )),
            _ => {}
        }
    }
    svg
}

impl Svg {
    fn has_text(&self, wanted: &str) -> bool {
        self.texts.iter().any(|t| t == wanted)
    }

    fn assert_texts(&self, wanted: &[&str], what: &str) {
        for w in wanted {
            assert!(
                self.has_text(w),
                "{what}: no text {w:?} in {:?}",
                self.texts
            );
        }
    }

    /// Every series point is a finite pixel inside the picture.
    fn assert_series_inside(&self, what: &str) {
        for s in &self.series {
            assert!(s.len() >= 2, "{what}: a series of {} points", s.len());
            for &(x, y) in s {
                assert!(
                    (0.0..=self.width).contains(&x) && (0.0..=self.height).contains(&y),
                    "{what}: point ({x}, {y}) outside {}×{}",
                    self.width,
                    self.height
                );
            }
        }
    }
}

fn names(list: &Value) -> Vec<String> {
    list["plots"]
        .as_array()
        .expect("plots array")
        .iter()
        .map(|p| p["name"].as_str().expect("name").to_string())
        .collect()
}

/// The number of response cases (unbalanced, balanced, cs_balanced) in a result.
fn cases(result: &Value) -> usize {
    ["unbalanced", "balanced", "cs_balanced"]
        .iter()
        .filter(|c| result["response"].get(**c).is_some())
        .count()
}

/// Modes whose participation curve reaches the drawn range (the highest curve minus
/// `PARTICIPATION_RANGE_DB`); a mode that does not move the output sits at the
/// result's −6000 dB floor.
fn participating_modes(result: &Value) -> usize {
    let p = &result["frf"]["participation"];
    let output = p["output"].as_str().unwrap();
    let curves: Vec<Vec<f64>> = p["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            m["magnitude_db"]
                .as_array()
                .unwrap()
                .iter()
                .filter_map(Value::as_f64)
                .collect()
        })
        .collect();
    let total: Vec<f64> = result["frf"]["outputs"][output]["magnitude_db"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_f64)
        .collect();
    let top = curves
        .iter()
        .flatten()
        .chain(&total)
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let floor = top - dcr::plots::frf::PARTICIPATION_RANGE_DB;
    curves
        .iter()
        .filter(|c| c.iter().any(|v| *v > floor))
        .count()
}

/// Fetches and checks every plot the job lists against its result.
async fn check_every_plot(http: &Http, id: &str, expected: &[&str]) {
    let list = get(http, &format!("/v1/jobs/{id}/plots")).await;
    assert_eq!(list.status, 200, "{}", truncate(&list.text(), 400));
    assert_eq!(list.header("content-type"), Some("application/json"));
    let list = list.json();
    assert_eq!(names(&list), expected, "plots of job {id}");
    let result = get(http, &format!("/v1/jobs/{id}/result")).await.json();
    let modes = result["modal"]["modes"].as_array().unwrap().len();
    for entry in list["plots"].as_array().unwrap() {
        let name = entry["name"].as_str().unwrap();
        assert!(entry["title"].as_str().is_some_and(|t| !t.is_empty()));
        let url = entry["url"].as_str().unwrap();
        assert_eq!(url, format!("/v1/jobs/{id}/plots/{name}.svg"));
        let r = get(http, url).await;
        let what = format!("{name} of {id}");
        assert_eq!(r.status, 200, "{what}: {}", truncate(&r.text(), 400));
        assert_eq!(r.header("content-type"), Some("image/svg+xml"), "{what}");
        let svg = parse_svg(&r.text(), &what);
        svg.assert_series_inside(&what);
        let (labels, series): (Vec<&str>, usize) = match name {
            "forces" => (vec!["Time (s)", "Fx (N)", "Fy (N)", "Fz (N)"], 6),
            "moments" => (vec!["Time (s)", "Tx (N·mm)", "Ty (N·mm)", "Tz (N·mm)"], 6),
            "convergence" => (vec!["Iteration (count)", "Objective f (1 = unbalanced)"], 2),
            "frf" => (
                vec![
                    "Frequency (Hz)",
                    "Mobility |Y| (dB re 1 (m/s)/N)",
                    "Phase (°)",
                    "f1",
                    "f2",
                ],
                6,
            ),
            "modes" => (vec!["x (mm)", "y (mm)", "z (mm)"], modes),
            "participation" => (
                vec!["Frequency (Hz)", "|Yx| (dB re 1 (m/s)/N)"],
                1 + participating_modes(&result),
            ),
            "velocity" => (
                vec![
                    "Time (s)",
                    "Velocity Yx (mm/s)",
                    "Velocity Yy (mm/s)",
                    "Velocity Yz (mm/s)",
                ],
                3 * cases(&result),
            ),
            "spectrum" => (
                vec![
                    "Frequency (Hz)",
                    "Amplitude |Yx| (mm/s)",
                    "Amplitude |Yz| (mm/s)",
                ],
                3 * cases(&result),
            ),
            "campbell" => (
                vec!["Crank speed (rpm)", "Frequency (Hz)", "1×", "4×"],
                result["critical_speeds"]["max_order"].as_u64().unwrap() as usize + modes,
            ),
            other => panic!("unexpected plot {other}"),
        };
        svg.assert_texts(&labels, &what);
        assert_eq!(svg.series.len(), series, "{what}: data series");
        match name {
            "modes" => {
                for s in &svg.series {
                    assert_eq!(s.len(), 16, "{what}: one path over the box's 12 edges");
                }
            }
            "campbell" => {
                let cs = &result["critical_speeds"];
                assert_eq!(
                    svg.circles,
                    cs["crossings"].as_array().unwrap().len(),
                    "{what}: one circle per critical speed"
                );
                let bands = svg
                    .rects
                    .iter()
                    .filter(|(fill, opacity)| fill == "#A0DCA0" && opacity == "0.45")
                    .count();
                assert_eq!(bands, cs["safe_bands_rpm"].as_array().unwrap().len());
            }
            "participation" => assert!(svg.has_text("Yx (all modes)")),
            _ => {}
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_listed_plot_is_an_svg_with_labelled_axes_and_its_series() {
    let app = TestApp::spawn().await;
    let http = app.http;
    let analyze = http
        .submit(&json!({"preset": "paper", "kind": "analyze"}))
        .await;
    let balance = http
        .submit(&json!({"preset": "paper", "kind": "balance", "balance": {"compare": true}}))
        .await;
    for id in [&analyze, &balance] {
        let record = http.wait_until_finished(id, WITHIN).await;
        assert_eq!(record["status"], json!("succeeded"), "{record}");
    }
    let all = [
        "forces",
        "moments",
        "convergence",
        "frf",
        "modes",
        "participation",
        "velocity",
        "spectrum",
        "campbell",
    ];
    let without_solver: Vec<&str> = all.into_iter().filter(|n| *n != "convergence").collect();
    check_every_plot(&http, &analyze, &without_solver).await;
    check_every_plot(&http, &balance, &all).await;

    // The CS profile's traces, at a requested size.
    let r = get(
        &http,
        &format!("/v1/jobs/{balance}/plots/forces.svg?profile=cs&width=640&height=480"),
    )
    .await;
    assert_eq!(r.status, 200);
    let svg = parse_svg(&r.text(), "forces cs");
    assert_eq!((svg.width, svg.height), (640.0, 480.0));
    assert!(
        svg.texts.iter().any(|t| t.contains("CS profile")),
        "{:?}",
        svg.texts
    );
    assert_eq!(svg.series.len(), 6);
    svg.assert_series_inside("forces cs");
    app.shutdown().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn unknown_plots_missing_data_bad_parameters_and_unfinished_jobs_are_problems() {
    let app = TestApp::spawn().await;
    let http = app.http;
    // A balance job without analyses draws the wrench and the solver only.
    let quick = http
        .submit(&json!({"preset": "paper", "analysis": false, "sample_rate_hz": 2000}))
        .await;
    assert_eq!(
        http.wait_until_finished(&quick, WITHIN).await["status"],
        json!("succeeded")
    );
    let list = get(&http, &format!("/v1/jobs/{quick}/plots")).await;
    assert_eq!(names(&list.json()), ["forces", "moments", "convergence"]);

    let base = format!("/v1/jobs/{quick}/plots");
    let body = problem(
        &get(&http, &format!("{base}/bogus.svg")).await,
        404,
        "unknown plot",
    );
    let detail = body["detail"].as_str().unwrap();
    assert!(detail.contains("bogus"), "{detail}");
    assert!(
        detail.contains("forces") && detail.contains("campbell"),
        "{detail}"
    );
    problem(
        &get(&http, &format!("{base}/forces")).await,
        404,
        "name without .svg",
    );
    for (name, says) in [
        ("frf", "analysis.frf"),
        ("modes", "analysis.modal"),
        ("campbell", "analysis.critical_speeds"),
        ("velocity", "analysis.response"),
    ] {
        let body = problem(&get(&http, &format!("{base}/{name}.svg")).await, 404, name);
        let detail = body["detail"].as_str().unwrap();
        assert!(
            detail.contains(name) && detail.contains(says),
            "{name}: {detail}"
        );
    }
    for (query, parameter) in [
        ("width=5", "width"),
        ("width=abc", "width"),
        ("width=4001", "width"),
        ("height=199", "height"),
        ("height=-3", "height"),
        ("profile=xs", "profile"),
    ] {
        let body = problem(
            &get(&http, &format!("{base}/forces.svg?{query}")).await,
            400,
            query,
        );
        assert_eq!(
            body["errors"][0]["pointer"],
            json!(parameter),
            "{query}: {body}"
        );
    }
    let at_bounds = get(&http, &format!("{base}/forces.svg?width=200&height=4000")).await;
    assert_eq!(at_bounds.status, 200, "the bounds are inclusive");

    // Unknown job.
    let ghost = "00000000-0000-0000-0000-000000000000";
    problem(
        &get(&http, &format!("/v1/jobs/{ghost}/plots")).await,
        404,
        "unknown job list",
    );
    problem(
        &get(&http, &format!("/v1/jobs/{ghost}/plots/forces.svg")).await,
        404,
        "unknown job plot",
    );

    // A job that runs until cancelled: 409 while queued or running, and once cancelled.
    let long = http
        .submit(&json!({"preset": "paper", "analysis": false,
                "balance": {"solver": "particle_swarm", "max_iters": 1_000_000, "tolerance": 0}}))
        .await;
    problem(
        &get(&http, &format!("/v1/jobs/{long}/plots")).await,
        409,
        "unfinished list",
    );
    problem(
        &get(&http, &format!("/v1/jobs/{long}/plots/forces.svg")).await,
        409,
        "unfinished plot",
    );
    let r = http
        .post_json(&format!("/v1/jobs/{long}/cancel"), &[], "")
        .await
        .expect("cancel");
    assert_eq!(r.status, 202, "{}", truncate(&r.text(), 300));
    assert_eq!(
        http.wait_until_finished(&long, WITHIN).await["status"],
        json!("cancelled")
    );
    problem(
        &get(&http, &format!("/v1/jobs/{long}/plots/forces.svg")).await,
        409,
        "cancelled plot",
    );
    app.shutdown().await;
}
