//! The plot endpoints against the in-process service: every listed plot is a
//! well-formed SVG (parsed with an XML parser) with labelled axes and the data series it
//! should draw; unknown plots, jobs without the data, bad parameters and unfinished jobs
//! get problem+json.

use crate::support;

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

/// A text element with the box it covers, estimated from its position, anchor, font size
/// and length (the browser lays the text out; a sans-serif digit is about 0.55 em wide).
#[derive(Debug, Clone)]
struct Label {
    text: String,
    /// Left, top, right, bottom (px).
    bounds: [f64; 4],
}

/// What a plot's SVG holds, as an XML parser reads it.
#[derive(Debug)]
struct Svg {
    width: f64,
    height: f64,
    texts: Vec<String>,
    /// Unrotated texts with their boxes.
    labels: Vec<Label>,
    /// Points of each data series (polylines of stroke width 2).
    series: Vec<Vec<(f64, f64)>>,
    circles: usize,
    /// (fill, opacity) of every rect.
    rects: Vec<(String, String)>,
    /// Legend swatches: rects of 14 × 10 px, as left, top, right, bottom.
    swatches: Vec<[f64; 4]>,
}

/// Where a text sits: its box from the SVG attributes plotters writes (`x`, `y`, `dy` in
/// em or ex, `text-anchor`, `font-size`).
fn label_bounds(n: roxmltree::Node, text: &str) -> Option<[f64; 4]> {
    let x: f64 = n.attribute("x")?.parse().ok()?;
    let y: f64 = n.attribute("y")?.parse().ok()?;
    let size: f64 = n
        .attribute("font-size")
        .and_then(|v| v.trim_end_matches("px").parse().ok())
        .unwrap_or(12.0);
    let dy = n.attribute("dy").map_or(0.0, |d| {
        if let Some(em) = d.strip_suffix("em") {
            em.parse::<f64>().unwrap_or(0.0) * size
        } else if let Some(ex) = d.strip_suffix("ex") {
            ex.parse::<f64>().unwrap_or(0.0) * 0.5 * size
        } else {
            d.parse().unwrap_or(0.0)
        }
    });
    let width = 0.55 * size * text.chars().count() as f64;
    let left = match n.attribute("text-anchor") {
        Some("middle") => x - width / 2.0,
        Some("end") => x - width,
        _ => x,
    };
    let baseline = y + dy;
    Some([
        left,
        baseline - 0.72 * size,
        left + width,
        baseline + 0.2 * size,
    ])
}

fn overlap(a: &[f64; 4], b: &[f64; 4]) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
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
        labels: Vec::new(),
        series: Vec::new(),
        circles: 0,
        rects: Vec::new(),
        swatches: Vec::new(),
    };
    for n in doc.descendants().filter(|n| n.is_element()) {
        match n.tag_name().name() {
            "text" => {
                let t = n.text().unwrap_or("").trim().to_string();
                if n.attribute("transform").is_none()
                    && !t.is_empty()
                    && let Some(bounds) = label_bounds(n, &t)
                {
                    svg.labels.push(Label {
                        text: t.clone(),
                        bounds,
                    });
                }
                svg.texts.push(t);
            }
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
            "rect" => {
                svg.rects.push((
                    n.attribute("fill").unwrap_or("").to_string(),
                    n.attribute("opacity").unwrap_or("").to_string(),
                ));
                let dims = ["x", "y", "width", "height"]
                    .map(|a| n.attribute(a).and_then(|v| v.parse::<f64>().ok()));
                if let [Some(x), Some(y), Some(w), Some(h)] = dims
                    && (w - 14.0).abs() < 1.5
                    && (h - 10.0).abs() < 1.5
                {
                    svg.swatches.push([x, y, x + w, y + h]);
                }
            }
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

    /// The legend boxes: each swatch with the label beside it.
    fn legend_boxes(&self) -> Vec<[f64; 4]> {
        self.swatches
            .iter()
            .map(|sw| {
                let label = self.labels.iter().find(|l| {
                    (l.bounds[0] - sw[2]).abs() < 10.0
                        && l.bounds[1] < sw[3] + 4.0
                        && l.bounds[3] > sw[1] - 4.0
                });
                let right = label.map_or(sw[2], |l| l.bounds[2]);
                [sw[0], sw[1], right, sw[3]]
            })
            .collect()
    }

    /// No legend box holds a point of a drawn series.
    fn assert_legends_clear_of_data(&self, what: &str) {
        let boxes = self.legend_boxes();
        for b in &boxes {
            for s in &self.series {
                for &(x, y) in s {
                    assert!(
                        !(b[0] <= x && x <= b[2] && b[1] <= y && y <= b[3]),
                        "{what}: series point ({x}, {y}) under the legend box {b:?}"
                    );
                }
            }
        }
    }

    /// No two texts (tick labels, titles, legend labels, markers) cover each other.
    fn assert_no_overlapping_text(&self, what: &str) {
        for (i, a) in self.labels.iter().enumerate() {
            for b in &self.labels[i + 1..] {
                assert!(
                    !overlap(&a.bounds, &b.bounds),
                    "{what}: {:?} at {:?} overlaps {:?} at {:?}",
                    a.text,
                    a.bounds,
                    b.text,
                    b.bounds
                );
            }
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

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default()
}

/// Which panels have something to draw: a panel (its series' values) is left out when
/// every value is at most 1e-9 of the largest in the whole plot.
fn live_panels(panels: &[Vec<Vec<f64>>]) -> Vec<bool> {
    let magnitude = |p: &Vec<Vec<f64>>| p.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let scale = panels.iter().map(magnitude).fold(0.0, f64::max);
    panels
        .iter()
        .map(|p| scale == 0.0 || magnitude(p) > 1e-9 * scale)
        .collect()
}

/// The response cases present, in drawing order.
fn response_cases(result: &Value) -> Vec<&Value> {
    ["unbalanced", "balanced", "cs_balanced"]
        .iter()
        .filter_map(|c| result["response"].get(*c))
        .collect()
}

/// Per panel of a plot: its title and whether it is drawn; and the series per panel.
fn panels_of(result: &Value, plot: &str) -> (Vec<(String, bool)>, usize) {
    let xyz = ["x", "y", "z"];
    let (titles, values): (Vec<String>, Vec<Vec<Vec<f64>>>) = match plot {
        "forces" | "moments" => {
            let names = if plot == "forces" {
                ["Fx", "Fy", "Fz"]
            } else {
                ["Tx", "Ty", "Tz"]
            };
            let t = &result["traces"]["vs"];
            names
                .iter()
                .map(|c| {
                    (
                        c.to_string(),
                        vec![numbers(&t["unbalanced"][c]), numbers(&t["balanced"][c])],
                    )
                })
                .unzip()
        }
        "velocity" | "spectrum" | "angular_velocity" => xyz
            .iter()
            .map(|a| {
                let series = response_cases(result)
                    .iter()
                    .map(|c| match plot {
                        "velocity" => numbers(&c["traces"]["velocity_mm_s"][a]),
                        "spectrum" => numbers(&c["spectrum"]["amplitude_mm_s"][a]),
                        _ => numbers(&c["traces"]["angular_velocity_rad_s"][a]),
                    })
                    .collect();
                let title = if plot == "angular_velocity" {
                    format!("θ{a}")
                } else {
                    format!("Y{a}")
                };
                (title, series)
            })
            .unzip(),
        "mount_forces" => {
            let n = result["response"]["unbalanced"]["traces"]["mount_force_n"]
                .as_array()
                .unwrap()
                .len();
            (0..n)
                .map(|m| {
                    let series = response_cases(result)
                        .iter()
                        .map(|c| numbers(&c["traces"]["mount_force_n"][m]))
                        .collect();
                    (format!("Mount {}", m + 1), series)
                })
                .unzip()
        }
        other => panic!("{other} has no panels"),
    };
    let live = live_panels(&values);
    let per_panel = values.first().map_or(0, Vec::len);
    (titles.into_iter().zip(live).collect(), per_panel)
}

/// The series a plot of panels draws: those of its live panels.
fn drawn_series(result: &Value, plot: &str) -> usize {
    let (panels, per_panel) = panels_of(result, plot);
    per_panel * panels.iter().filter(|(_, live)| *live).count()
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
        svg.assert_legends_clear_of_data(&what);
        svg.assert_no_overlapping_text(&what);
        let (labels, series): (Vec<&str>, usize) = match name {
            "forces" => (
                vec!["Time (s)", "Fx (N)", "Fy (N)"],
                drawn_series(&result, name),
            ),
            "moments" => (vec!["Time (s)", "Tz (N·mm)"], drawn_series(&result, name)),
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
            "modes" => (vec!["Mode 1: 9.813 Hz (rx)"], modes),
            "participation" => (
                vec!["Frequency (Hz)", "|Yx| (dB re 1 (m/s)/N)"],
                1 + participating_modes(&result),
            ),
            "velocity" => (
                vec!["Time (s)", "Velocity Yx (mm/s)", "Velocity Yy (mm/s)"],
                drawn_series(&result, name),
            ),
            "spectrum" => (
                vec!["Frequency (Hz)", "Amplitude |Yx| (mm/s)"],
                drawn_series(&result, name),
            ),
            "angular_velocity" => (vec!["Time (s)", "θz (rad/s)"], drawn_series(&result, name)),
            "mount_forces" => (
                vec!["Time (s)", "|f| (N)", "Mount 1", "Mount 4"],
                drawn_series(&result, name),
            ),
            "campbell" => (
                vec!["Crank speed (rpm)", "Frequency (Hz)", "1×", "4×"],
                result["critical_speeds"]["max_order"].as_u64().unwrap() as usize + modes,
            ),
            other => panic!("unexpected plot {other}"),
        };
        svg.assert_texts(&labels, &what);
        assert_eq!(svg.series.len(), series, "{what}: data series");
        if [
            "forces",
            "moments",
            "velocity",
            "spectrum",
            "angular_velocity",
            "mount_forces",
        ]
        .contains(&name)
        {
            // A panel of rounding noise is left out, and the caption says which.
            let (panels, _) = panels_of(&result, name);
            for (title, live) in panels {
                assert_eq!(
                    svg.has_text(&title),
                    live,
                    "{what}: panel {title} drawn: {live}"
                );
                if !live {
                    assert!(
                        svg.texts
                            .iter()
                            .any(|t| t.contains(&title) && t.contains("≈ 0 throughout")),
                        "{what}: the caption names the omitted {title}: {:?}",
                        svg.texts
                    );
                }
            }
        }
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
        "angular_velocity",
        "mount_forces",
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
    svg.assert_series_inside("forces cs");
    svg.assert_legends_clear_of_data("forces cs");
    svg.assert_no_overlapping_text("forces cs");
    // A planar engine's Fz is rounding noise: its panel is left out.
    let result = get(&http, &format!("/v1/jobs/{balance}/result"))
        .await
        .json();
    let (panels, _) = panels_of(&result, "forces");
    assert!(
        panels.iter().any(|(t, live)| t == "Fz" && !live),
        "the preset's Fz is noise: {panels:?}"
    );
    assert!(!svg.has_text("Fz (N)"), "{:?}", svg.texts);

    // The plots of the other kinds, at their default size and small.
    let front = http
        .submit(&json!({"preset": "paper", "kind": "tradeoff", "tradeoff": {"points": 9}}))
        .await;
    let mounts = http
        .submit(&json!({"preset": "paper", "kind": "mounts", "analysis": false,
            "mounts_design": {
                "variables": [{"pointer": "/engine/mounts/0/stiffness_n_per_mm/1", "min": 20, "max": 3000}],
                "objective": {"frequency_windows": {"windows": [{"dof": "y", "min_hz": 30, "max_hz": 40}]}},
                "max_iters": 10, "swarm_size": 8}}))
        .await;
    for (id, name) in [(&front, "tradeoff"), (&mounts, "decoupling")] {
        let record = http.wait_until_finished(id, WITHIN).await;
        assert_eq!(record["status"], json!("succeeded"), "{record}");
        for query in ["", "?width=400&height=300", "?width=2000&height=1200"] {
            let r = get(&http, &format!("/v1/jobs/{id}/plots/{name}.svg{query}")).await;
            assert_eq!(r.status, 200, "{name}{query}");
            let what = format!("{name}{query}");
            let svg = parse_svg(&r.text(), &what);
            svg.assert_series_inside(&what);
            svg.assert_legends_clear_of_data(&what);
            svg.assert_no_overlapping_text(&what);
        }
    }

    // Small and large sizes keep their tick labels apart and their legends off the data.
    for (name, w, h) in [
        ("campbell", 420, 320),
        ("modes", 420, 420),
        ("forces", 360, 600),
        ("frf", 2400, 1600),
        ("spectrum", 500, 500),
    ] {
        let r = get(
            &http,
            &format!("/v1/jobs/{balance}/plots/{name}.svg?width={w}&height={h}"),
        )
        .await;
        assert_eq!(r.status, 200, "{name}");
        let what = format!("{name} at {w}×{h}");
        let svg = parse_svg(&r.text(), &what);
        svg.assert_series_inside(&what);
        svg.assert_legends_clear_of_data(&what);
        svg.assert_no_overlapping_text(&what);
    }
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

    // Without the traces (`traces: false`), no wrench plots: listed or drawn.
    let bare = http
        .submit(
            &json!({"preset": "paper", "analysis": false, "sample_rate_hz": 2000, "traces": false}),
        )
        .await;
    assert_eq!(
        http.wait_until_finished(&bare, WITHIN).await["status"],
        json!("succeeded")
    );
    let list = get(&http, &format!("/v1/jobs/{bare}/plots")).await;
    assert_eq!(names(&list.json()), ["convergence"]);
    for name in ["forces", "moments"] {
        let body = problem(
            &get(&http, &format!("/v1/jobs/{bare}/plots/{name}.svg")).await,
            404,
            name,
        );
        let detail = body["detail"].as_str().unwrap();
        assert!(detail.contains("traces: false"), "{name}: {detail}");
    }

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
