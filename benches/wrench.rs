//! Issue 2 speed targets: wrench precompute ≤ 5 ms, RMS table ≤ 50 µs.

use criterion::{Criterion, criterion_group, criterion_main};
use dcr::domain::Limits;
use dcr::mechanism::{Decomposition, ProfileEvaluation, RmsForms};
use std::hint::black_box;

fn preset() -> dcr::domain::Job {
    dcr::kinds::accept_text(
        r#"{"preset": "paper", "kind": "analyze"}"#,
        &Limits::default(),
    )
    .unwrap()
    .validated
    .job
}

fn wrench(c: &mut Criterion) {
    dcr::tune_allocator();
    let job = preset();
    // The whole precompute of a profile that is optimised over: decomposition and QR forms.
    c.bench_function("wrench_precompute_vs_10k_samples_4_cw", |b| {
        b.iter(|| {
            let eval = ProfileEvaluation::new(black_box(&job), job.vs);
            eval.forms();
            black_box(eval)
        })
    });
    c.bench_function("wrench_decomposition_only_vs", |b| {
        b.iter(|| {
            black_box(Decomposition::compute(
                &job.mechanism,
                &job.counterweights,
                &job.block.cog,
                &job.vs,
                job.sample_rate,
            ))
        })
    });
    let d = Decomposition::compute(
        &job.mechanism,
        &job.counterweights,
        &job.block.cog,
        &job.vs,
        job.sample_rate,
    );
    c.bench_function("rms_qr_factors_only_vs", |b| {
        b.iter(|| black_box(RmsForms::new(&d)))
    });
    let eval = ProfileEvaluation::new(&job, job.vs);
    eval.forms();
    let masses = [0.5, 1.9, 0.5, 1.9];
    c.bench_function("rms_table_from_forms", |b| {
        b.iter(|| black_box(eval.rms(black_box(&masses))))
    });
    // A table of a profile nobody optimises over: summed over the 10 000 samples.
    c.bench_function("rms_table_direct_summation", |b| {
        b.iter(|| black_box(d.rms(black_box(&masses))))
    });
}

criterion_group!(benches, wrench);
criterion_main!(benches);
