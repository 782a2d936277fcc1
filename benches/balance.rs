//! Issue 3 speed targets: a full VS balancing job end to end (parse, precompute,
//! optimise, certify, report, serialise; analyses off) ≤ 20 ms with Nelder–Mead and ≤ 50 ms with a
//! 40 × 200 particle swarm; and the ratio against re-simulating the mechanism for every
//! objective evaluation.

use criterion::{Criterion, criterion_group, criterion_main};
use dcr::balancing::ablation::ResimulatedRms;
use dcr::balancing::{Bounds, Control, Objective, certified_optimum, solve};
use dcr::domain::Limits;
use dcr::kinds::accept_text;
use dcr::mechanism::ProfileEvaluation;
use std::hint::black_box;
use std::time::Duration;

fn job_text(solver: &str) -> String {
    format!(
        r#"{{"preset": "paper", "balance": {{"mode": "vs", "solver": "{solver}", "swarm_size": 40, "max_iters": 200}}}}"#
    )
}

fn end_to_end(c: &mut Criterion) {
    dcr::tune_allocator();
    for (name, text) in [
        (
            "balance_job_vs_nelder_mead_end_to_end",
            r#"{"preset": "paper", "analysis": false, "balance": {"mode": "vs"}}"#.to_string(),
        ),
        (
            "balance_job_vs_particle_swarm_40x200_end_to_end",
            job_text("particle_swarm"),
        ),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| {
                let job = accept_text(black_box(&text), &Limits::default()).unwrap();
                let doc = job.run(&Control::default()).unwrap();
                black_box(serde_json::to_string(&doc).unwrap())
            })
        });
    }
    // The same Nelder–Mead job as `dcr serve` runs it for an engine a recent job used:
    // the decomposition and its QR forms come from the evaluation cache; with and
    // without the traces (what they cost: their decimation and their JSON).
    dcr::mechanism::cache::set_capacity(64 << 20);
    for (name, text) in [
        (
            "balance_job_vs_nelder_mead_engine_cached",
            r#"{"preset": "paper", "analysis": false, "balance": {"mode": "vs"}}"#,
        ),
        (
            "balance_job_vs_nelder_mead_engine_cached_without_traces",
            r#"{"preset": "paper", "analysis": false, "balance": {"mode": "vs"}, "traces": false}"#,
        ),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| {
                let job = accept_text(black_box(text), &Limits::default()).unwrap();
                let doc = job.run(&Control::default()).unwrap();
                black_box(serde_json::to_string(&doc).unwrap())
            })
        });
    }
    dcr::mechanism::cache::set_capacity(0);
}

fn ablation(c: &mut Criterion) {
    dcr::tune_allocator();
    let accepted = accept_text(r#"{"preset": "paper"}"#, &Limits::default()).unwrap();
    let (job, settings) = (&accepted.validated.job, &accepted.validated.balance);
    let bounds = Bounds {
        lower: vec![0.01; 4],
        upper: vec![10.0; 4],
    };
    let initial = [2.0; 4];
    let mut group = c.benchmark_group("nelder_mead_solve_vs");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(20));
    group.bench_function("precomputed_forms", |b| {
        b.iter(|| {
            let eval = ProfileEvaluation::new(job, job.vs);
            let objective = Objective::new(&eval, &settings.objective);
            black_box(
                solve(
                    &objective,
                    &bounds,
                    &initial,
                    settings.solver,
                    &settings.budget,
                    &Control::default(),
                )
                .unwrap(),
            )
        })
    });
    let eval = ProfileEvaluation::new(job, job.vs);
    let objective = Objective::new(&eval, &settings.objective);
    let slow = ResimulatedRms::new(job, job.vs, &objective, settings.objective.normalize);
    group.bench_function("resimulated_per_evaluation", |b| {
        b.iter(|| {
            black_box(
                solve(
                    &slow,
                    &bounds,
                    &initial,
                    settings.solver,
                    &settings.budget,
                    &Control::default(),
                )
                .unwrap(),
            )
        })
    });
    group.finish();
}

/// The parts of a `mean` / `peak` job (a 3 × (J+1) block per sample, four blocks at a
/// time): one objective evaluation, as Nelder–Mead makes about a thousand, and the
/// certified optimum from the optimiser's point, on the preset's VS profile.
fn per_sample_metrics(c: &mut Criterion) {
    dcr::tune_allocator();
    for metric in ["mean", "peak"] {
        let text = format!(
            r#"{{"preset": "paper", "balance": {{"objective": {{"metric": "{metric}"}}}}}}"#
        );
        let accepted = accept_text(&text, &Limits::default()).unwrap();
        let (job, settings) = (&accepted.validated.job, &accepted.validated.balance);
        let eval = ProfileEvaluation::new(job, job.vs);
        let objective = Objective::new(&eval, &settings.objective);
        let bounds = Bounds {
            lower: vec![0.01; 4],
            upper: vec![10.0; 4],
        };
        let point = [0.53, 1.95, 0.53, 1.95];
        c.bench_function(&format!("objective_{metric}_vs_one_evaluation"), |b| {
            b.iter(|| black_box(objective.value(black_box(&point))))
        });
        let mut group = c.benchmark_group(format!("objective_{metric}_vs"));
        group.sample_size(20);
        group.bench_function("certified_optimum", |b| {
            b.iter(|| black_box(certified_optimum(&objective, &bounds, black_box(&point))))
        });
        group.finish();
    }
}

criterion_group!(benches, end_to_end, ablation, per_sample_metrics);
criterion_main!(benches);
