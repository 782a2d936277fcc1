//! Speed targets of the placement variables and the front: a 21-point masses-only front
//! on the preset's VS profile in-process (precompute included) ≤ 30 ms, and a balance
//! job with the four counterweight angles free (particle swarm + polish, analyses off,
//! end to end) ≤ 100 ms.

use criterion::{Criterion, criterion_group, criterion_main};
use dcr::balancing::Bounds;
use dcr::balancing::Control;
use dcr::balancing::front::trace_front;
use dcr::domain::{Limits, Metric};
use dcr::kinds::accept_text;
use dcr::mechanism::ProfileEvaluation;
use std::hint::black_box;

fn front(c: &mut Criterion) {
    dcr::tune_allocator();
    let accepted = accept_text(
        r#"{"preset": "paper", "kind": "tradeoff"}"#,
        &Limits::default(),
    )
    .unwrap();
    let job = &accepted.validated.job;
    let bounds = Bounds {
        lower: job.counterweights.iter().map(|c| c.min).collect(),
        upper: job.counterweights.iter().map(|c| c.max).collect(),
    };
    let initial: Vec<f64> = job.counterweights.iter().map(|c| c.initial).collect();
    c.bench_function("front_21_points_vs_masses_only", |b| {
        b.iter(|| {
            let eval = ProfileEvaluation::new(job, job.vs);
            black_box(
                trace_front(
                    &eval,
                    Metric::Rms,
                    &bounds,
                    &initial,
                    21,
                    &Control::default(),
                    |_| {},
                )
                .unwrap(),
            )
        })
    });
    let eval = ProfileEvaluation::new(job, job.vs);
    c.bench_function("front_21_points_vs_masses_only_precomputed", |b| {
        b.iter(|| {
            black_box(
                trace_front(
                    &eval,
                    Metric::Rms,
                    &bounds,
                    &initial,
                    21,
                    &Control::default(),
                    |_| {},
                )
                .unwrap(),
            )
        })
    });
}

fn free_angles(c: &mut Criterion) {
    dcr::tune_allocator();
    let cw = |name: &str, m: u8, link: &str, r: f64| {
        format!(
            r#"{{"name": "{name}", "mechanism": {m}, "link": "{link}", "radius_mm": {r}, "angle_deg": 180, "angle_min_deg": 0, "angle_max_deg": 360}}"#
        )
    };
    let text = format!(
        r#"{{"preset": "paper", "analysis": false, "balance": {{"mode": "vs", "solver": "particle_swarm"}}, "counterweights": [{}, {}, {}, {}]}}"#,
        cw("mu1", 1, "crank", 100.0),
        cw("mu2", 1, "rocker", 200.0),
        cw("mu3", 2, "crank", 100.0),
        cw("mu4", 2, "rocker", 200.0)
    );
    c.bench_function(
        "balance_job_vs_four_angles_free_swarm_polish_end_to_end",
        |b| {
            b.iter(|| {
                let job = accept_text(black_box(&text), &Limits::default()).unwrap();
                let doc = job.run(&Control::default()).unwrap();
                black_box(serde_json::to_string(&doc).unwrap())
            })
        },
    );
}

criterion_group!(benches, front, free_angles);
criterion_main!(benches);
