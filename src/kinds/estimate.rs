//! What a job will cost, from its validated document alone, so that the service can refuse
//! at submit what it could never afford and schedule the rest: the size of its result
//! document, the peak memory of its run, and the objective evaluations of its solver. The
//! [`super::JobHandler`] methods default to these; a kind with a different shape of work
//! overrides them.
//!
//! Each is an upper estimate, fitted on measured runs (the numbers below say what they
//! count); none needs to be exact, only never far below the truth.

use super::AcceptedJob;
use crate::domain::{JobKind, Metric, Profile, Solver, SolverBudget};

/// Bytes of one number in the result document's JSON: `-123.45678901234567,` at worst.
const BYTES_PER_NUMBER: u64 = 22;
/// The fixed part of a result: tables, settings, RMS values, solver histories.
const RESULT_BASE_BYTES: u64 = 256 * 1024;
/// Series of a trace profile: time and 8 components, unbalanced and balanced.
const TRACE_SERIES: u64 = 17;
/// With `trace_extrema`: each of the 16 component series again, with its own times.
const TRACE_EXTREMA_SERIES: u64 = 32;
/// Per FRF point: the frequency, magnitude and phase of 3 outputs, and one participation
/// curve per mode (6).
const FRF_NUMBERS_PER_POINT: u64 = 13;
/// Per FRF point with `full_matrix`: the 6×6 mobility magnitudes.
const FULL_MATRIX_NUMBERS_PER_POINT: u64 = 36;

fn decimated(samples: usize, max_points: usize) -> u64 {
    samples.min(max_points) as u64
}

/// Optimisations a job runs: one, two with `compare`, none for `analyze`.
fn optimisations(job: &AcceptedJob) -> u64 {
    match job.kind() {
        JobKind::Analyze => 0,
        _ if job.validated.balance.compare => 2,
        _ => 1,
    }
}

/// The result document's size (bytes).
pub fn result_bytes(job: &AcceptedJob) -> u64 {
    let j = &job.validated.job;
    let rate = j.sample_rate;
    let points = j.max_points;
    let series = TRACE_SERIES
        + if j.trace_extrema {
            TRACE_EXTREMA_SERIES
        } else {
            0
        };
    let mut numbers: u64 = if j.traces {
        [Profile::Vs, Profile::Cs]
            .iter()
            .map(|&p| series * decimated(j.profile(p).sample_count(rate), points))
            .sum()
    } else {
        0
    };
    if let Some(frf) = &j.analysis.frf {
        let per_point = FRF_NUMBERS_PER_POINT
            + if frf.full_matrix {
                FULL_MATRIX_NUMBERS_PER_POINT
            } else {
                0
            };
        numbers += per_point * frf.points as u64;
    }
    if let Some(response) = &j.analysis.response {
        let cases = if job.validated.balance.compare { 3 } else { 2 };
        let steps = decimated(response.profile.sample_count(rate), points);
        // Time, 3 velocities, 3 angular velocities, a force per mount; then a spectrum of
        // frequency and 3 amplitudes.
        // With `trace_extrema`, each of those series but time again, with its own times.
        let series = 6 + j.block.mounts.len() as u64;
        let per_step = 1 + series + if j.trace_extrema { 2 * series } else { 0 };
        numbers += cases * (per_step * steps + 4 * steps);
    }
    RESULT_BASE_BYTES.saturating_add(numbers.saturating_mul(BYTES_PER_NUMBER))
}

/// The run's peak memory (bytes): the kinematic samples of both profiles with a column per
/// counterweight and the factorisation's copy of them, a `mean` or `peak` objective's
/// blocks, the time integration's states, the FRF grid, and the result document built in
/// memory twice (typed, then as text).
pub fn memory_bytes(job: &AcceptedJob) -> u64 {
    let j = &job.validated.job;
    let rate = j.sample_rate;
    let columns = j.counterweights.len() as u64 + 1;
    let samples: u64 = [Profile::Vs, Profile::Cs]
        .iter()
        .map(|&p| j.profile(p).sample_count(rate) as u64)
        .sum();
    // 6 wrench components × (J + 1) columns × 8 bytes, the samples and the QR's copy, and
    // the kinematics of 2 mechanisms × 3 links per sample (positions, velocities,
    // accelerations: 9 numbers each).
    let kinematics = samples * (6 * columns * 8 * 2 + 2 * 3 * 9 * 8);
    // A `mean` or `peak` objective has a block per sample (6 components × (J + 1)) and
    // keeps them a second time interleaved, four blocks side by side.
    let metric = match job.kind() {
        JobKind::Balance => Some(job.validated.balance.objective.metric),
        JobKind::Tradeoff => Some(job.validated.tradeoff.metric),
        _ => None,
    };
    let objective = match metric {
        Some(Metric::Mean | Metric::Peak) => samples * 6 * columns * 8 * 2,
        _ => 0,
    };
    let steps = j.analysis.time_steps(rate) as u64;
    // 12 states and 6 accelerations per step, per case, kept for the spectra and traces.
    let cases = if job.validated.balance.compare { 3 } else { 2 };
    let integration = steps * cases * 18 * 8;
    let frf = j.analysis.frf.as_ref().map_or(0, |f| {
        f.points as u64 * (FRF_NUMBERS_PER_POINT + FULL_MATRIX_NUMBERS_PER_POINT) * 16
    });
    let result = 2 * result_bytes(job);
    // The process's share of a job beyond its data: the solver, buffers, allocator slack.
    const BASE: u64 = 16 << 20;
    BASE.saturating_add(kinematics)
        .saturating_add(objective)
        .saturating_add(integration)
        .saturating_add(frf)
        .saturating_add(result)
}

/// Objective evaluations of the job's optimisations, at most: its iteration budget times
/// the evaluations per iteration, capped by its evaluation budget.
pub fn evaluations(job: &AcceptedJob) -> u64 {
    let b = &job.validated.balance;
    let free = job.validated.job.counterweights.len() as u64;
    optimisations(job).saturating_mul(solver_evaluations(b.solver, &b.budget, free))
}

/// Objective evaluations of one optimisation over `free` variables, at most.
pub fn solver_evaluations(solver: Solver, budget: &SolverBudget, free: u64) -> u64 {
    let per_run = match solver {
        // A simplex of n + 1 points, then at most n + 2 evaluations per iteration (a
        // shrink), over its restarts.
        Solver::NelderMead => (free + 1) + budget.max_iters.saturating_mul(free + 2),
        Solver::ParticleSwarm => {
            let swarm = budget.swarm_size as u64;
            let polish = if budget.polish {
                crate::pipeline::DEFAULT_POLISH_ITERS * (free + 2)
            } else {
                0
            };
            swarm + budget.max_iters.saturating_mul(swarm) + polish
        }
    };
    per_run.min(budget.max_evaluations)
}
