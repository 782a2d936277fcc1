//! `trace_extrema`: every trace series decimated by its extremes keeps the peaks the
//! stride of `time_s` steps over. Checked against the statistics computed on the
//! full-rate series (`peak_mm_s`, `mount_force_peak_n`), against the same job with a
//! stride of 1 (`max_points` above the sample count), and in the plots, whose drawn
//! extremes must be those of the full-rate series.

use dcr::domain::Limits;
use dcr::kinds::accept_text;
use dcr::pipeline::Control;
use dcr::plots::{Options, PlotName, Profile, render};
use dcr::report::ResultDocument;

fn run(document: &str) -> ResultDocument {
    accept_text(document, &Limits::default())
        .unwrap_or_else(|e| panic!("{document}: {e:?}"))
        .run(&Control::default())
        .unwrap()
}

/// The preset's analyze job with `extra` merged into its top level.
fn analyze(extra: &str) -> ResultDocument {
    run(&format!(
        r#"{{"preset": "paper", "kind": "analyze"{extra}}}"#
    ))
}

fn range(values: &[f64]) -> (f64, f64) {
    values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        })
}

/// Per drawn series (polylines of stroke width 2, in drawing order), the least and the
/// greatest value it reaches in data units, read back through its panel's y tick labels
/// (numbers anchored at their end, left of the axis): the plots scale each panel to its
/// data, so pixels alone cannot tell a clipped peak from a full one. Also the size of one
/// pixel in data units there.
fn drawn_ranges(svg: &str) -> Vec<(f64, f64, f64)> {
    let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
    let mut ticks: Vec<(f64, f64)> = doc
        .descendants()
        .filter(|n| {
            n.has_tag_name("text")
                && n.attribute("text-anchor") == Some("end")
                && n.attribute("transform").is_none()
        })
        .filter_map(|n| {
            let value: f64 = n.text()?.trim().parse().ok()?;
            Some((n.attribute("y")?.parse().ok()?, value))
        })
        .collect();
    ticks.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Down a panel the values fall; a value that rises starts the next panel.
    let mut panels: Vec<Vec<(f64, f64)>> = Vec::new();
    for t in ticks {
        match panels.last_mut() {
            Some(p) if p.last().unwrap().1 > t.1 => p.push(t),
            _ => panels.push(vec![t]),
        }
    }
    // value = a + b·y, from the panel's first and last tick.
    let scales: Vec<(f64, f64, f64, f64)> = panels
        .iter()
        .filter(|p| p.len() >= 2)
        .map(|p| {
            let ((y0, v0), (y1, v1)) = (p[0], *p.last().unwrap());
            let b = (v1 - v0) / (y1 - y0);
            (v0 - b * y0, b, y0, y1)
        })
        .collect();
    doc.descendants()
        .filter(|n| n.has_tag_name("polyline") && n.attribute("stroke-width") == Some("2"))
        .map(|n| {
            let ys: Vec<f64> = n
                .attribute("points")
                .unwrap_or("")
                .split_whitespace()
                .map(|p| p.split_once(',').unwrap().1.parse().unwrap())
                .collect();
            let (top, bottom) = range(&ys);
            let middle = 0.5 * (top + bottom);
            let &(a, b, _, _) = scales
                .iter()
                .min_by(|p, q| {
                    let d = |s: &&(f64, f64, f64, f64)| (middle - 0.5 * (s.2 + s.3)).abs();
                    d(p).total_cmp(&d(q))
                })
                .expect("a panel with tick labels");
            (a + b * bottom, a + b * top, b.abs())
        })
        .collect()
}

#[test]
fn extrema_hold_the_full_rate_peaks_and_stay_within_max_points() {
    let max_points = 500;
    let with = analyze(r#", "trace_extrema": true"#);
    let without = analyze("");
    // The default document is unchanged by the option's existence.
    assert!(without.traces.as_ref().unwrap().vs.extrema.is_none());
    assert!(
        without
            .response
            .as_ref()
            .unwrap()
            .unbalanced
            .traces
            .extrema
            .is_none()
    );
    let rms = |d: &ResultDocument| serde_json::to_value(d).unwrap()["rms"].clone();
    assert_eq!(rms(&with), rms(&without));

    let response = with.response.as_ref().unwrap();
    let mut stride_missed = false;
    for case in [&response.unbalanced, &response.balanced] {
        let e = case.traces.extrema.as_ref().expect("extrema asked for");
        for (series, peak, stride) in [
            (
                &e.velocity_mm_s.x,
                case.peak_mm_s.x,
                &case.traces.velocity_mm_s.x,
            ),
            (
                &e.velocity_mm_s.y,
                case.peak_mm_s.y,
                &case.traces.velocity_mm_s.y,
            ),
            (
                &e.velocity_mm_s.z,
                case.peak_mm_s.z,
                &case.traces.velocity_mm_s.z,
            ),
        ] {
            assert!(series.values.len() <= max_points);
            assert_eq!(series.values.len(), series.time_s.len());
            assert!(series.time_s.windows(2).all(|w| w[0] < w[1]));
            // peak_mm_s is max |v| over the full-rate series, computed apart from it.
            let (lo, hi) = range(&series.values);
            assert_eq!(lo.abs().max(hi.abs()), peak);
            let (slo, shi) = range(stride);
            stride_missed |= slo.abs().max(shi.abs()) < peak * (1.0 - 1e-3);
        }
        for (m, series) in e.mount_force_n.iter().enumerate() {
            assert_eq!(range(&series.values).1, case.mount_force_peak_n[m]);
        }
    }
    assert!(
        stride_missed,
        "the stride kept every peak: the test shows nothing"
    );

    // The wrench traces: the same job at a stride of 1 holds every sample.
    let full = analyze(r#", "max_points": 100000"#);
    let traces = with.traces.as_ref().unwrap();
    let full_traces = full.traces.as_ref().unwrap();
    for profile in [Profile::Vs, Profile::Cs] {
        let (t, f) = (traces.get(profile), full_traces.get(profile));
        let e = t.extrema.as_ref().unwrap();
        assert!(f.time_s.len() > 2 * max_points, "a stride of 1");
        for c in dcr::domain::Component::ALL {
            for (kept, every) in [
                (e.unbalanced.get(c), f.unbalanced.get(c)),
                (e.balanced.get(c), f.balanced.get(c)),
            ] {
                assert!(kept.values.len() <= max_points);
                assert_eq!(range(&kept.values), range(every), "{profile:?} {c:?}");
                // Each kept value is the series' own sample at its time.
                for (time, v) in kept.time_s.iter().zip(&kept.values) {
                    let k = f.time_s.iter().position(|x| x == time).unwrap();
                    assert_eq!(every[k], *v);
                }
            }
        }
    }
}

#[test]
fn plots_of_extrema_draw_the_full_rate_extremes() {
    let with = analyze(r#", "trace_extrema": true"#);
    let strided = analyze("");
    let full = analyze(r#", "max_points": 100000"#);
    let options = Options {
        profile: Profile::Vs,
        width: None,
        height: None,
    };
    for plot in [
        PlotName::Forces,
        PlotName::Velocity,
        PlotName::AngularVelocity,
        PlotName::MountForces,
    ] {
        let draw = |data: &ResultDocument| drawn_ranges(&render(plot, data, &options).unwrap());
        let (w, s, f) = (draw(&with), draw(&strided), draw(&full));
        assert_eq!(w.len(), f.len(), "{plot:?}: series drawn");
        // Tick labels sit on whole pixels: allow a pixel and a half of reading error.
        let same = |a: &(f64, f64, f64), b: &(f64, f64, f64)| {
            let px = a.2.max(b.2);
            (a.0 - b.0).abs() <= 1.5 * px && (a.1 - b.1).abs() <= 1.5 * px
        };
        for (i, (a, b)) in w.iter().zip(&f).enumerate() {
            assert!(
                same(a, b),
                "{plot:?} series {i}: extrema drawn over {a:?}, the full-rate series over {b:?}"
            );
        }
        // The stride draws lower peaks somewhere (else the check shows nothing).
        if plot == PlotName::Velocity || plot == PlotName::Forces {
            assert!(
                s.iter().zip(&f).any(|(a, b)| !same(a, b)),
                "{plot:?}: the strided plot already drew the full-rate extremes: {s:?} vs {f:?}"
            );
        }
    }
}
