//! `kind: "tradeoff"`: the certified force–moment front over the masses against a dense
//! random sample of the box and the single-objective optima, its result document and
//! plot, progress and cancellation, and the placement front's bounds.

use crate::support;

use dcr::balancing::front::trace_front;
use dcr::balancing::{Bounds, Control, Objective, Progress, certified_optimum};
use dcr::domain::{Metric, Normalize, ObjectiveSettings};
use dcr::input::Rule;
use dcr::kinds::Failure;
use dcr::mechanism::ProfileEvaluation;
use dcr::plots::{self, PlotName};
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde_json::json;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};

fn preset_bounds(job: &dcr::domain::Job) -> (Bounds, Vec<f64>) {
    (
        Bounds {
            lower: job.counterweights.iter().map(|c| c.min).collect(),
            upper: job.counterweights.iter().map(|c| c.max).collect(),
        },
        job.counterweights.iter().map(|c| c.initial).collect(),
    )
}

fn single(eval: &ProfileEvaluation, metric: Metric, w: [f64; 2], b: &Bounds, x0: &[f64]) -> f64 {
    let o = Objective::new(
        eval,
        &ObjectiveSettings {
            metric,
            normalize: Normalize::Unbalanced,
            force_weight: w[0],
            moment_weight: w[1],
        },
    );
    certified_optimum(&o, b, x0).value
}

/// The preset at 1 kHz (so that 10⁵ designs summed over every sample stay quick): every
/// point certified to 1e-9 and feasible, no design of the sample below any point's
/// bound under its constraint nor dominating it by more than 1e-9, the ends the
/// separately certified single-objective optima, force ascending and moment descending.
#[test]
fn the_masses_only_front_is_certified_against_a_dense_sample() {
    let job = support::preset_job(json!({"sample_rate_hz": 1000}));
    let eval = ProfileEvaluation::new(&job, job.vs);
    let (bounds, start) = preset_bounds(&job);
    let front = trace_front(
        &eval,
        Metric::Rms,
        &bounds,
        &start,
        21,
        &Control::default(),
        |_| {},
    )
    .expect("front");
    let p = &front.points;
    assert_eq!(p.len(), 21);
    for (i, pt) in p.iter().enumerate() {
        assert!(pt.gap() <= 1e-9, "point {i}: gap {}", pt.gap());
        assert!(
            pt.force <= pt.epsilon * (1.0 + 1e-12) + 1e-15,
            "point {i} infeasible"
        );
        for (m, (lo, hi)) in pt.masses.iter().zip(bounds.lower.iter().zip(&bounds.upper)) {
            assert!(lo <= m && m <= hi);
        }
    }
    for w in p.windows(2) {
        assert!(
            w[1].force >= w[0].force && w[1].moment <= w[0].moment,
            "{:?}",
            (w[0].force, w[0].moment, w[1].force, w[1].moment)
        );
    }
    // The ends against single-objective optima certified on their own (ratios).
    let least_force = single(&eval, Metric::Rms, [1.0, 0.0], &bounds, &start);
    let least_moment = single(&eval, Metric::Rms, [0.0, 1.0], &bounds, &start);
    assert!(
        (p[0].force - least_force).abs() <= 1e-9,
        "{} vs {least_force}",
        p[0].force
    );
    assert!(
        (p[20].moment - least_moment).abs() <= 1e-9 * least_moment,
        "{} vs {least_moment}",
        p[20].moment
    );
    // 10⁵ random designs, each summed directly over the samples (no QR forms).
    let d = &eval.decomposition;
    let zero = vec![0.0; 4];
    let unbalanced = d.rms(&zero);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    for _ in 0..100_000 {
        let x: Vec<f64> = bounds
            .lower
            .iter()
            .zip(&bounds.upper)
            .map(|(lo, hi)| lo + (hi - lo) * rng.random::<f64>())
            .collect();
        let rms = d.rms(&x);
        let (f, t) = (rms[6] / unbalanced[6], rms[7] / unbalanced[7]);
        for (i, pt) in p.iter().enumerate() {
            // Dominance by more than 1e-9 relative to the unbalanced values.
            assert!(
                !(f < pt.force - 1e-9 && t < pt.moment - 1e-9),
                "sample ({f}, {t}) dominates point {i}"
            );
            if f <= pt.epsilon {
                assert!(
                    t >= pt.moment_lower_bound - 1e-9 * pt.moment,
                    "sample ({f}, {t}) under point {i}'s bound"
                );
            }
        }
    }
}

/// `mean` and `peak` are traced by the certified weighted objective instead of least
/// squares: the same invariants on a short profile.
#[test]
fn mean_and_peak_fronts_are_certified_too() {
    let job =
        support::preset_job(json!({"sample_rate_hz": 500, "speeds": {"cs": {"revolutions": 2}}}));
    let eval = ProfileEvaluation::new(&job, job.cs);
    let (bounds, start) = preset_bounds(&job);
    for metric in [Metric::Mean, Metric::Peak] {
        let front = trace_front(
            &eval,
            metric,
            &bounds,
            &start,
            5,
            &Control::default(),
            |_| {},
        )
        .unwrap();
        let p = &front.points;
        for w in p.windows(2) {
            assert!(
                w[1].force >= w[0].force - 1e-12 && w[1].moment <= w[0].moment + 1e-9,
                "{metric:?}"
            );
        }
        for pt in p {
            assert!(pt.moment_lower_bound <= pt.moment, "{metric:?}");
            assert!(pt.gap() <= 1e-6, "{metric:?}: gap {}", pt.gap());
        }
        let least_moment = single(&eval, metric, [0.0, 1.0], &bounds, &start);
        assert!(
            (p[4].moment - least_moment).abs() <= 1e-6 * least_moment,
            "{metric:?}"
        );
    }
}

#[test]
fn a_tradeoff_job_gives_the_front_at_its_result_paths_and_a_plot() {
    let job =
        support::accepted(json!({"kind": "tradeoff", "tradeoff": {"mode": "cs", "points": 11}}));
    assert_eq!(job.document.tradeoff.as_ref().unwrap().points, 11);
    let seen = Arc::new(Mutex::new(Vec::<Progress>::new()));
    let sink = seen.clone();
    let control = Control {
        progress: Some(Arc::new(move |p: &Progress| {
            sink.lock().unwrap().push(p.clone())
        })),
        ..Control::default()
    };
    let doc = job.run(&control).expect("tradeoff runs");
    let done: Vec<u64> = seen.lock().unwrap().iter().map(|p| p.iteration).collect();
    assert_eq!(
        done,
        (1..=11).collect::<Vec<u64>>(),
        "progress counts points done"
    );
    let v = serde_json::to_value(&doc).unwrap();
    let t = &v["tradeoff"];
    assert_eq!(t["mode"], "cs");
    assert_eq!(t["metric"], "rms");
    let front = t["front"].as_array().unwrap();
    assert_eq!(front.len(), 11);
    let unbalanced = (
        t["unbalanced"]["force_n"].as_f64().unwrap(),
        t["unbalanced"]["moment_n_mm"].as_f64().unwrap(),
    );
    for p in front {
        for key in [
            "force_n",
            "moment_n_mm",
            "force_ratio",
            "moment_ratio",
            "lower_bound_n_mm",
        ] {
            assert!(p[key].is_f64(), "{key}");
        }
        assert_eq!(p["certified"], true);
        assert!(
            support::rel(
                p["force_ratio"].as_f64().unwrap() * unbalanced.0,
                p["force_n"].as_f64().unwrap(),
                unbalanced.0
            ) < 1e-12
        );
        assert!(
            support::rel(
                p["moment_ratio"].as_f64().unwrap() * unbalanced.1,
                p["moment_n_mm"].as_f64().unwrap(),
                unbalanced.1
            ) < 1e-12
        );
        let cws = p["counterweights"].as_array().unwrap();
        assert_eq!(cws.len(), 4);
        assert_eq!(cws[0]["name"], "mu1");
        assert_eq!(cws[0]["radius_mm"], 100.0);
        assert!(cws[0]["angle_deg"].as_f64().is_some() && cws[0]["mass_kg"].as_f64().is_some());
    }
    let knee = t["knee"].as_u64().unwrap() as usize;
    assert!(knee < 11);
    assert_eq!(t["extremes"]["least_force"]["index"], 0);
    assert_eq!(t["extremes"]["least_moment"]["index"], 10);
    let least_moment = t["extremes"]["least_moment"]["optimum"].as_f64().unwrap();
    assert!(
        support::rel(
            front[10]["moment_n_mm"].as_f64().unwrap(),
            least_moment,
            least_moment
        ) < 1e-9
    );
    // The knee is nearest the ideal point in ratio space.
    let ideal = (
        front[0]["force_ratio"].as_f64().unwrap(),
        front[10]["moment_ratio"].as_f64().unwrap(),
    );
    let dist = |p: &serde_json::Value| {
        (p["force_ratio"].as_f64().unwrap() - ideal.0)
            .hypot(p["moment_ratio"].as_f64().unwrap() - ideal.1)
    };
    assert!(front.iter().all(|p| dist(p) >= dist(&front[knee])));
    // The 0.5/0.5 optimum lies on (or above) the front: no front point dominates it by
    // more than the certificates' tolerance, and it is not below the front's chord.
    let w = &t["weighted_optimum"];
    let (wf, wt) = (
        w["force_ratio"].as_f64().unwrap(),
        w["moment_ratio"].as_f64().unwrap(),
    );
    for p in front {
        let (f, m) = (
            p["force_ratio"].as_f64().unwrap(),
            p["moment_ratio"].as_f64().unwrap(),
        );
        if f <= wf + 1e-9 {
            assert!(
                m >= wt - 1e-7 || f >= wf - 1e-9,
                "front point ({f}, {m}) vs 0.5/0.5 ({wf}, {wt})"
            );
        }
    }
    // Only the tradeoff plot (and nothing that needs traces) is available.
    assert_eq!(plots::available(&doc), [PlotName::Tradeoff]);
    let svg = plots::render(PlotName::Tradeoff, &doc, &plots::Options::default()).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("knee") && svg.contains("unbalanced"));
    assert!(svg.contains("0.5/0.5 weighted optimum"));
    // The document round-trips through the one result type.
    let back: dcr::report::ResultDocument = serde_json::from_value(v).unwrap();
    assert_eq!(back, doc);
}

#[test]
fn a_tradeoff_job_stops_when_cancelled_between_and_within_points() {
    let job = support::accepted(json!({"kind": "tradeoff"}));
    let control = Control::default();
    control.cancel.store(true, Ordering::SeqCst);
    assert_eq!(job.run(&control).unwrap_err(), Failure::Cancelled);
    // Raised from the progress callback after the third point.
    let control = Control::default();
    let flag = control.cancel.clone();
    let control = Control {
        progress: Some(Arc::new(move |p: &Progress| {
            if p.iteration == 3 {
                flag.store(true, Ordering::SeqCst);
            }
        })),
        ..control
    };
    assert_eq!(job.run(&control).unwrap_err(), Failure::Cancelled);
}

#[test]
fn tradeoff_settings_are_validated() {
    for points in [1, 202] {
        let e = support::rejected(json!({"kind": "tradeoff", "tradeoff": {"points": points}}));
        assert_eq!(e.violations.len(), 1);
        assert_eq!(e.violations[0].pointer, "/tradeoff/points");
    }
    let e = support::rejected(json!({"kind": "tradeoff", "counterweights": []}));
    assert_eq!(e.violations[0].rule, Some(Rule::CounterweightsRequired));
    // The defaults are written into the canonical document.
    let job = support::accepted(json!({"kind": "tradeoff"}));
    let t = job.document.tradeoff.as_ref().unwrap();
    assert_eq!((t.points, t.metric), (21, Metric::Rms));
}

/// With placement variables the front is the solvers': each point's bound lies under
/// it, no point is claimed certified, and the points are sorted by force.
#[test]
fn a_placement_front_reports_relaxation_bounds() {
    let cw = |name: &str, m: u8, link: &str, r: f64| {
        json!({"name": name, "mechanism": m, "link": link, "radius_mm": r, "angle_deg": 180,
               "angle_min_deg": 90, "angle_max_deg": 270})
    };
    let job = support::accepted(json!({
        "kind": "tradeoff",
        "sample_rate_hz": 1000,
        "tradeoff": {"mode": "cs", "points": 4},
        "balance": {"solver": "particle_swarm", "max_iters": 60, "swarm_size": 20},
        "counterweights": [cw("mu1", 1, "crank", 100.0), cw("mu2", 1, "rocker", 200.0),
                           cw("mu3", 2, "crank", 100.0), cw("mu4", 2, "rocker", 200.0)]
    }));
    let doc = job.run(&Control::default()).unwrap();
    let t = doc.tradeoff.as_ref().unwrap();
    assert_eq!(t.front.len(), 4);
    assert_eq!(
        t.method,
        dcr::report::tradeoff::FrontMethod::SolverWithRelaxationBound
    );
    for p in &t.front {
        assert!(!p.certified);
        assert!(p.lower_bound_n_mm <= p.moment_n_mm);
        for c in &p.counterweights {
            assert!((90.0..=270.0).contains(&c.angle_deg));
        }
    }
    assert!(t.front.windows(2).all(|w| w[0].force_n <= w[1].force_n));
    assert!(t.weighted_optimum.is_none());
}
