//! Balancing optimisation: solvers against the certified optimum, the
//! certified optimum against independent checks, reproducibility, cancellation and
//! degenerate inputs.

use crate::support;

use dcr::balancing::{Bounds, Control, Objective, certified_optimum};
use dcr::domain::{Component, Limits, Profile, Solver, Termination};
use dcr::kinds::{AcceptedJob, Failure};
use dcr::mechanism::ProfileEvaluation;
use dcr::report::ResultDocument;
use dcr::report::balance::BalanceSection;
use proptest::prelude::*;
use serde_json::{Value, json};
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

fn run(job: &AcceptedJob) -> ResultDocument {
    job.run(&Control::default()).expect("balance job runs")
}

fn solver(name: &str) -> Solver {
    serde_json::from_value(json!(name)).unwrap()
}

fn balance(doc: &ResultDocument) -> &BalanceSection {
    doc.balance.as_ref().expect("a balance section")
}

/// The objective by direct summation over the samples: no QR forms, no `Objective`.
fn direct_objective(eval: &ProfileEvaluation, masses: &[f64], weights: [f64; 2]) -> f64 {
    let d = &eval.decomposition;
    let (mut f2, mut t2) = (0.0, 0.0);
    for k in 0..d.samples() {
        let w = d.wrench(masses, k);
        f2 += w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
        t2 += w[3] * w[3] + w[4] * w[4] + w[5] * w[5];
    }
    let n = d.samples() as f64;
    let zero = vec![0.0; masses.len()];
    let (mut f0, mut t0) = (0.0, 0.0);
    for k in 0..d.samples() {
        let w = d.wrench(&zero, k);
        f0 += w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
        t0 += w[3] * w[3] + w[4] * w[4] + w[5] * w[5];
    }
    weights[0] * (f2 / n).sqrt() / (f0 / n).sqrt() + weights[1] * (t2 / n).sqrt() / (t0 / n).sqrt()
}

#[test]
fn both_solvers_reach_the_certified_optimum_on_the_preset() {
    for mode in ["vs", "cs"] {
        for solver in ["nelder_mead", "particle_swarm"] {
            let job = support::accepted(json!({"balance": {"mode": mode, "solver": solver}}));
            let b = run(&job).balance.unwrap();
            let o = &b.objective;
            let rel = (o.optimized - o.certified_optimum) / o.certified_optimum;
            assert!(
                rel.abs() <= 1e-6,
                "{mode} {solver}: {} vs certified {} ({rel:e})",
                o.optimized,
                o.certified_optimum
            );
            assert!((o.gap - rel).abs() < 1e-15);
            // The certificate is tight: the optimum is pinned to 1e-9 relative.
            assert!(
                (o.certified_optimum - o.lower_bound) / o.certified_optimum <= 1e-9,
                "{mode}: {o:?}"
            );
            for c in &b.counterweights {
                assert!(c.min_kg <= c.optimized_kg && c.optimized_kg <= c.max_kg);
            }
            assert_eq!(b.solver.method, self::solver(solver));
            assert!(b.solver.evaluations > 0 && b.solver.iterations > 0);
            assert!(
                b.solver
                    .history
                    .windows(2)
                    .all(|w| w[1].objective <= w[0].objective)
            );
        }
    }
}

/// Independent of the certifier: (a) a 9⁴ grid over the box never beats it; (b) steps
/// from it along coordinate axes, pairwise diagonals (the preset's kink valley is
/// μ1 = μ3) and random directions, from 10 % of the box down to 1e-7, never improve it by
/// more than rounding. For a convex objective a lower value anywhere would show as a
/// descent direction; (b) bounds the certified value to 1e-6 with margin. Both evaluate
/// by direct summation over the samples.
#[test]
fn certified_optimum_survives_grid_and_perturbation_checks() {
    let accepted = support::accepted(json!({"speeds": {"vs": {"ramp_s": 0.3}}}));
    let job = &accepted.validated.job;
    let eval = ProfileEvaluation::new(job, job.vs);
    let objective = Objective::new(&eval, &accepted.validated.balance.objective);
    let bounds = Bounds {
        lower: vec![0.01; 4],
        upper: vec![10.0; 4],
    };
    let cert = certified_optimum(&objective, &bounds, &[2.0; 4]);
    let weights = [0.5, 0.5];
    let best = direct_objective(&eval, &cert.masses, weights);
    assert!(
        (best - cert.value).abs() <= 1e-12 * best,
        "{best} vs {}",
        cert.value
    );
    let grid: Vec<f64> = (0..9).map(|i| 0.01 + 9.99 * i as f64 / 8.0).collect();
    let forms_best = (0..9usize.pow(4))
        .map(|n| {
            let m = [
                grid[n % 9],
                grid[n / 9 % 9],
                grid[n / 81 % 9],
                grid[n / 729],
            ];
            objective.value(&m)
        })
        .fold(f64::MAX, f64::min);
    assert!(
        forms_best >= cert.value,
        "grid point {forms_best} below certified {}",
        cert.value
    );

    let mut directions: Vec<[f64; 4]> = Vec::new();
    for i in 0..4 {
        let mut e = [0.0; 4];
        e[i] = 1.0;
        directions.push(e);
        for j in i + 1..4 {
            for s in [1.0, -1.0] {
                let mut d = [0.0; 4];
                d[i] = std::f64::consts::FRAC_1_SQRT_2;
                d[j] = s * std::f64::consts::FRAC_1_SQRT_2;
                directions.push(d);
            }
        }
    }
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    for _ in 0..40 {
        let mut d = [0.0; 4];
        for x in d.iter_mut() {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            *x = (state as f64 / u64::MAX as f64) - 0.5;
        }
        let n = d.iter().map(|x| x * x).sum::<f64>().sqrt();
        directions.push(d.map(|x| x / n));
    }
    for d in &directions {
        for sign in [1.0, -1.0] {
            for scale in [1.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7] {
                let mut m = cert.masses.clone();
                for i in 0..4 {
                    m[i] = (m[i] + sign * scale * d[i]).clamp(0.01, 10.0);
                }
                let v = direct_objective(&eval, &m, weights);
                assert!(
                    v >= best - 1e-12 * best,
                    "step {scale} along {d:?}: {v} < {best}"
                );
            }
        }
    }
    // The lower bound is a bound: no point of the box is below it.
    assert!(cert.lower_bound <= forms_best && cert.lower_bound <= best);
}

#[test]
fn force_only_objective_recovers_the_full_force_balance() {
    // Masses that hold each linkage's centre of mass still (see tests/wrench.rs).
    let (crank, rocker) = (
        (0.6 * 0.04 + 0.175 * 0.1414) / 0.1,
        (1.0 * 0.32 + 0.175 * 0.4) / 0.2,
    );
    // A 90° crank offset makes the two mechanisms' forces independent, so the balance is unique.
    let job = support::accepted(json!({
        "mechanism": {"layout": [
            {"origin_mm": [-225, 0], "z_mm": 50, "phase_deg": 0},
            {"origin_mm": [-225, 0], "z_mm": -50, "phase_deg": 90}
        ]},
        "balance": {"objective": {"force_weight": 1, "moment_weight": 0}}
    }));
    for solver in ["nelder_mead", "particle_swarm"] {
        let mut job = job.clone();
        job.validated.balance.solver = self::solver(solver);
        let doc = run(&job);
        for (c, want) in balance(&doc)
            .counterweights
            .iter()
            .zip([crank, rocker, crank, rocker])
        {
            assert!(
                (c.optimized_kg - want).abs() < 1e-4,
                "{solver} {}: {} vs {want}",
                c.name,
                c.optimized_kg
            );
            assert!(
                (c.certified_kg - want).abs() < 1e-6,
                "certified {}: {} vs {want}",
                c.name,
                c.certified_kg
            );
        }
        assert!(doc.rms.as_ref().unwrap().vs.F.reduction_pct.unwrap() > 99.999);
    }
    // On `twin_180` the two crank counterweights cancel in force whenever they are equal:
    // the rockers are recovered and the cranks only tied to each other.
    let doc = run(&support::accepted(
        json!({"balance": {"objective": {"force_weight": 1, "moment_weight": 0}}}),
    ));
    let c = &balance(&doc).counterweights;
    assert!((c[1].optimized_kg - rocker).abs() < 1e-4 && (c[3].optimized_kg - rocker).abs() < 1e-4);
    assert!((c[0].optimized_kg - c[2].optimized_kg).abs() < 1e-4);
}

/// A random Grashof crank-rocker in mm (see tests/kinematics.rs for the inequalities).
fn random_job() -> impl Strategy<Value = Value> {
    (
        (150.0f64..400.0, 200.0f64..500.0, 200.0f64..500.0, 0.2f64..0.9),
        (0.0f64..360.0, any::<bool>(), 0.0f64..90.0, 0.0f64..0.5),
        (0.0f64..2.0, 2.5f64..8.0, 0u64..1000),
    )
        .prop_filter_map("not a crank-rocker", |((b, c, d, frac), (phase, mirror, rot, lo), (lo2, hi, seed))| {
            let room = (d - (b - c).abs()).min(b + c - d);
            (room > 30.0).then(|| {
                let a = frac * room;
                let cw = |name: &str, m: u8, link: &str, r: f64, min: f64, max: f64| {
                    json!({"name": name, "mechanism": m, "link": link, "radius_mm": r, "angle_deg": 180,
                           "min_kg": min, "max_kg": max, "initial_kg": (min + max) / 2.0})
                };
                json!({
                    "preset": "paper",
                    "sample_rate_hz": 2000,
                    "speeds": {"vs": {"ramp_s": 0.25}, "cs": {"revolutions": 3}},
                    "mechanism": {
                        "crank_mm": a, "coupler_mm": b, "rocker_joint_mm": c, "ground_mm": d, "rocker_mm": c * 1.5,
                        "links": {"crank": {"cog_mm": [a / 3.0, 0]}, "coupler": {"cog_mm": [b / 2.0, 10]}, "rocker": {"cog_mm": [c * 0.7, 0]}},
                        "layout": [
                            {"origin_mm": [-d / 2.0, 0], "z_mm": 50, "phase_deg": 0},
                            {"origin_mm": [d / 2.0, 20], "rotation_deg": 180.0 + rot, "mirror": mirror, "z_mm": -50, "phase_deg": phase}
                        ]
                    },
                    "counterweights": [
                        cw("c1", 1, "crank", a * 0.8, lo, hi), cw("r1", 1, "rocker", c * 0.5, lo2, hi),
                        cw("c2", 2, "crank", a * 0.8, lo, hi), cw("r2", 2, "rocker", c * 0.5, lo2, hi)
                    ],
                    "balance": {"seed": seed, "max_iters": 400, "swarm_size": 40}
                })
            })
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    #[test]
    fn solvers_reach_the_certified_optimum_on_random_engines(doc in random_job(), mode in prop::sample::select(vec!["vs", "cs"])) {
        let mut doc = doc;
        doc["balance"]["mode"] = json!(mode);
        let base = dcr::kinds::accept_text(&doc.to_string(), &Limits::default()).unwrap();
        for solver in ["nelder_mead", "particle_swarm"] {
            let mut job = base.clone();
            job.validated.balance.solver = self::solver(solver);
            if solver == "nelder_mead" {
                job.validated.balance.budget.max_iters = 4000;
            }
            let b = run(&job).balance.unwrap();
            let o = &b.objective;
            prop_assert!(o.gap <= 1e-4, "{solver}: gap {} (optimized {}, certified {})", o.gap, o.optimized, o.certified_optimum);
            prop_assert!(o.lower_bound <= o.certified_optimum);
            for (c, w) in b.counterweights.iter().zip(&job.validated.job.counterweights) {
                prop_assert!(w.min <= c.optimized_kg && c.optimized_kg <= w.max, "{} outside its bounds", c.name);
            }
        }
    }
}

fn without_timings(doc: &ResultDocument) -> Value {
    let mut v = serde_json::to_value(doc).unwrap();
    v["balance"]["solver"]["elapsed_ms"] = Value::Null;
    v
}

#[test]
fn the_same_seed_reproduces_the_result_bit_for_bit() {
    for solver in ["nelder_mead", "particle_swarm"] {
        let job = support::accepted(json!({"balance": {"solver": solver, "seed": 42}}));
        assert_eq!(
            without_timings(&run(&job)),
            without_timings(&run(&job)),
            "{solver}"
        );
    }
    let a = run(&support::accepted(
        json!({"balance": {"solver": "particle_swarm", "seed": 1}}),
    ));
    let b = run(&support::accepted(
        json!({"balance": {"solver": "particle_swarm", "seed": 2}}),
    ));
    let (a, b) = (&balance(&a).objective, &balance(&b).objective);
    assert_eq!(
        balance_seed(&run(&support::accepted(
            json!({"balance": {"solver": "particle_swarm", "seed": 7}})
        ))),
        Some(7)
    );
    assert!((a.optimized - b.optimized).abs() <= 1e-6 * a.certified_optimum);
}

fn balance_seed(doc: &ResultDocument) -> Option<u64> {
    balance(doc).solver.seed
}

#[test]
fn cancellation_from_another_thread_stops_a_long_run() {
    for solver in ["nelder_mead", "particle_swarm"] {
        let job = support::accepted(
            json!({"balance": {"solver": solver, "max_iters": 1_000_000, "tolerance": 0, "swarm_size": 100}}),
        );
        let control = Control::default();
        let flag = control.cancel.clone();
        let raised = Arc::new(std::sync::Mutex::new(None::<Instant>));
        let raised_in = raised.clone();
        let canceller = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(150));
            *raised_in.lock().unwrap() = Some(Instant::now());
            flag.store(true, Ordering::SeqCst);
        });
        let started = Instant::now();
        let outcome = job.run(&control);
        let stopped = Instant::now();
        canceller.join().unwrap();
        assert_eq!(outcome.unwrap_err(), Failure::Cancelled, "{solver}");
        let raised = raised
            .lock()
            .unwrap()
            .expect("flag raised before the run ended");
        // A million iterations take minutes: stopping within the bound means the flag
        // stopped the run (how fast is measured by the benches, not here).
        assert!(
            stopped - raised < Duration::from_secs(5),
            "{solver}: stopped {:?} after the flag",
            stopped - raised
        );
        assert!(stopped - started > Duration::from_millis(150));
    }
}

#[test]
fn progress_is_reported_while_running() {
    let job = support::accepted(json!({}));
    let seen = Arc::new(std::sync::Mutex::new(Vec::new()));
    let sink = seen.clone();
    let control = Control {
        progress: Some(Arc::new(move |p: &dcr::balancing::Progress| {
            sink.lock().unwrap().push(p.clone())
        })),
        ..Control::default()
    };
    let doc = job.run(&control).unwrap();
    let seen = seen.lock().unwrap();
    assert!(seen.len() > 10);
    assert!(
        seen.windows(2)
            .all(|w| w[1].iteration > w[0].iteration && w[1].best_objective <= w[0].best_objective)
    );
    assert_eq!(
        seen.last().unwrap().best_objective,
        balance(&doc).objective.optimized
    );
}

#[test]
fn degenerate_inputs_give_well_defined_results() {
    // A counterweight with min = max stays there; the others are optimised.
    let cw = |name: &str, m: u8, link: &str, r: f64, min: f64, max: f64| json!({"name": name, "mechanism": m, "link": link, "radius_mm": r, "angle_deg": 180, "min_kg": min, "max_kg": max, "initial_kg": min});
    let doc = run(&support::accepted(json!({"counterweights": [
        cw("fixed", 1, "crank", 100.0, 1.0, 1.0), cw("r1", 1, "rocker", 200.0, 0.0, 10.0),
        cw("c2", 2, "crank", 100.0, 0.0, 10.0), cw("r2", 2, "rocker", 200.0, 0.0, 10.0)
    ]})));
    let b = balance(&doc);
    assert_eq!(b.counterweights[0].optimized_kg, 1.0);
    assert!(b.objective.gap.abs() <= 1e-6 && b.objective.optimized.is_finite());
    // All fixed: nothing to optimise, still a result.
    for solver in ["nelder_mead", "particle_swarm"] {
        let doc = run(&support::accepted(
            json!({"balance": {"solver": solver}, "counterweights": [cw("a", 1, "crank", 100.0, 0.5, 0.5), cw("b", 2, "rocker", 200.0, 2.0, 2.0)]}),
        ));
        let b = balance(&doc);
        assert_eq!(b.solver.termination, Termination::AllFixed);
        assert_eq!(b.objective.optimized, b.objective.certified_optimum);
        assert_eq!(b.objective.gap, 0.0);
    }
    // An objective flat along a direction (twin cranks, force only): finite, no hang.
    let doc = run(&support::accepted(json!({
        "balance": {"objective": {"force_weight": 1, "moment_weight": 0}},
        "counterweights": [cw("a", 1, "crank", 100.0, 0.0, 5.0), cw("b", 2, "crank", 100.0, 0.0, 5.0)]
    })));
    let o = &balance(&doc).objective;
    assert!(
        o.optimized.is_finite() && o.certified_optimum.is_finite() && o.gap.abs() < 1e-6,
        "{o:?}"
    );
    // Zero weights are rejected before any solver runs.
    let mut patch = json!({"preset": "paper", "balance": {"objective": {"force_weight": 0, "moment_weight": 0}}});
    let err = dcr::kinds::accept(patch.take(), &Limits::default()).unwrap_err();
    assert!(
        err.violations
            .iter()
            .any(|v| v.pointer == "/balance/objective")
    );
    // One iteration is a valid budget.
    let doc = run(&support::accepted(json!({"balance": {"max_iters": 1}})));
    assert_eq!(balance(&doc).solver.termination, Termination::MaxIters);
}

#[test]
fn compare_gives_table_3() {
    let doc = run(&support::accepted(json!({"balance": {"compare": true}})));
    let cmp = doc
        .comparison
        .as_ref()
        .expect("comparison with compare: true");
    for (profile, table) in [("vs", &cmp.vs), ("cs", &cmp.cs)] {
        for row in Component::ALL {
            let r = table.get(row);
            if let Some(d) = r.diff_pct {
                assert!(
                    (d - (r.cs_optimized - r.vs_optimized) / r.cs_optimized * 100.0).abs() < 1e-9,
                    "{profile} {row:?}"
                );
            }
        }
    }
    // Each mode's optimum is best on its own profile.
    let (vs_b, cs_b) = (&cmp.balance.vs, &cmp.balance.cs);
    assert_eq!(vs_b.mode, Profile::Vs);
    assert_eq!(cs_b.mode, Profile::Cs);
    assert!(
        cmp.vs.F.vs_optimized <= cmp.vs.F.cs_optimized * (1.0 + 1e-6)
            || cmp.vs.T.vs_optimized <= cmp.vs.T.cs_optimized * (1.0 + 1e-6)
    );
    // The main result is the VS (default mode) optimisation.
    assert_eq!(balance(&doc).objective, vs_b.objective);
}

/// The ablation (kinematics re-run per evaluation) is the same objective, so the same
/// solver reaches the same optimum through it.
#[test]
fn ablation_objective_matches_and_reaches_the_same_optimum() {
    use dcr::balancing::{Cost, ablation::ResimulatedRms, solve};
    let accepted =
        support::accepted(json!({"sample_rate_hz": 2000, "speeds": {"vs": {"ramp_s": 0.25}}}));
    let (job, settings) = (&accepted.validated.job, &accepted.validated.balance);
    let eval = ProfileEvaluation::new(job, job.vs);
    let objective = Objective::new(&eval, &settings.objective);
    let slow = ResimulatedRms::new(job, job.vs, &objective, settings.objective.normalize);
    for m in [[0.0; 4], [2.0; 4], [0.3, 4.0, 7.0, 1.0]] {
        let (a, b) = (Cost::value(&objective, &m), slow.value(&m));
        assert!((a - b).abs() <= 1e-12 * a, "{a} vs {b}");
    }
    let bounds = Bounds {
        lower: vec![0.01; 4],
        upper: vec![10.0; 4],
    };
    let fast = solve(
        &objective,
        &bounds,
        &[2.0; 4],
        settings.solver,
        &settings.budget,
        &Control::default(),
    )
    .unwrap();
    let ablated = solve(
        &slow,
        &bounds,
        &[2.0; 4],
        settings.solver,
        &settings.budget,
        &Control::default(),
    )
    .unwrap();
    assert!((fast.objective - ablated.objective).abs() <= 1e-9 * fast.objective);
    for (a, b) in fast.masses.iter().zip(&ablated.masses) {
        assert!((a - b).abs() < 1e-3, "{a} vs {b}");
    }
}
