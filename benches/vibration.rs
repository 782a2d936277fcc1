//! Issue 4 speed targets: modal ≤ 50 µs, FRF on 2000 points ≤ 5 ms, 20 000 time steps
//! ≤ 10 ms, a full `analyze` job on the preset with every analysis ≤ 50 ms.

use criterion::{Criterion, criterion_group, criterion_main};
use dcr::domain::{Limits, Output};
use dcr::kinds::accept_text;
use dcr::pipeline::Control;
use dcr::vibration::{Discretised, FrequencyGrid, System, frf, modal, simulate};
use std::hint::black_box;

fn vibration(c: &mut Criterion) {
    dcr::tune_allocator();
    let accepted = accept_text(
        r#"{"preset": "paper", "kind": "analyze"}"#,
        &Limits::default(),
    )
    .unwrap();
    let job = &accepted.validated.job;
    let system = System::assemble(&job.block).unwrap();
    c.bench_function("modal_analysis_preset", |b| {
        b.iter(|| black_box(modal(black_box(&system)).unwrap()))
    });
    let m = modal(&system).unwrap();
    let point = dcr::pipeline::crank_bearing(job) - job.block.cog;
    let grid = FrequencyGrid::default();
    c.bench_function("frf_2000_points_with_peaks_and_table", |b| {
        b.iter(|| black_box(frf(&system, point, &grid, false, &m, Output::Yx).unwrap()))
    });
    let d = Discretised::new(&system, 1e-4).unwrap();
    let excitation: Vec<[f64; 6]> = (0..20_000)
        .map(|k| {
            let t = k as f64 * 1e-4;
            let (s, c) = (200.0 * t).sin_cos();
            [100.0 * c, 100.0 * s, 0.0, 5.0 * s, 5.0 * c, 1.0]
        })
        .collect();
    c.bench_function("time_response_20000_steps", |b| {
        b.iter(|| black_box(simulate(&d, black_box(&excitation)).unwrap()))
    });
    let text = r#"{"preset": "paper", "kind": "analyze"}"#;
    c.bench_function("analyze_job_preset_all_analyses_end_to_end", |b| {
        b.iter(|| {
            let job = accept_text(black_box(text), &Limits::default()).unwrap();
            let doc = job.run(&Control::default()).unwrap();
            black_box(serde_json::to_string(&doc).unwrap())
        })
    });
}

criterion_group!(benches, vibration);
criterion_main!(benches);
