//! Mount design speed targets: a 40 × 200 particle swarm plus its Nelder–Mead polish on
//! modal-only terms (every evaluation re-assembles K and solves the 6×6 eigenproblem)
//! ≤ 100 ms, and with the transmitted-force term (every evaluation solves the block's
//! dynamic stiffness at each harmonic of the excitation) ≤ 1 s. The optimisation alone:
//! the design space, the harmonics and the solver, as the pipeline runs them.

use criterion::{Criterion, criterion_group, criterion_main};
use dcr::domain::Limits;
use dcr::kinds::accept_text;
use dcr::mounts::{Harmonics, optimise_mounts};
use dcr::pipeline::Control;
use dcr::pipeline::mounts::{design_space, revolution_wrench};
use std::hint::black_box;
use std::time::Duration;

fn stiffness(axis: usize) -> String {
    let ties: Vec<String> = (1..4)
        .map(|m| format!(r#"{{"pointer": "/engine/mounts/{m}/stiffness_n_per_mm/{axis}"}}"#))
        .collect();
    format!(
        r#"{{"pointer": "/engine/mounts/0/stiffness_n_per_mm/{axis}", "min": 10, "max": 5000, "tied": [{}]}}"#,
        ties.join(", ")
    )
}

fn job(objective: &str) -> String {
    format!(
        r#"{{"preset": "paper", "kind": "mounts", "analysis": false, "mounts_design": {{
            "variables": [{}, {}, {}],
            "objective": {objective},
            "solver": "particle_swarm", "swarm_size": 40, "max_iters": 200, "tolerance": 0}}}}"#,
        stiffness(0),
        stiffness(1),
        stiffness(2)
    )
}

fn optimisation(c: &mut Criterion) {
    dcr::tune_allocator();
    let modal = r#"{"order_margin": {"orders": [1, 2], "rpm_range": [800, 5000], "margin_pct": 10},
        "decoupling": {"targets": [{"dof": "rz", "min_energy_pct": 90}]},
        "static_deflection": {"max_mm": 3}}"#;
    let force = r#"{"order_margin": {"orders": [1, 2], "rpm_range": [800, 5000], "margin_pct": 10},
        "transmitted_force": {"rpm": 2000}, "static_deflection": {"max_mm": 3}}"#;
    let mut group = c.benchmark_group("mounts");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    for (name, objective) in [
        ("swarm_40x200_polish_modal_terms", modal),
        ("swarm_40x200_polish_with_transmitted_force", force),
    ] {
        let accepted = accept_text(&job(objective), &Limits::default()).unwrap();
        let job = &accepted.validated.job;
        let design = accepted.validated.mounts.as_ref().unwrap();
        let (period, duration) = revolution_wrench(job, design.report_omega, &job.given_masses());
        let harmonics = Harmonics::new(&period, duration);
        let space = design_space(job, design);
        group.bench_function(name, |b| {
            b.iter(|| {
                black_box(optimise_mounts(&space, design, &harmonics, &Control::default()).unwrap())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, optimisation);
criterion_main!(benches);
