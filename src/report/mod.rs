//! The result document (SPEC §5 table): the paths portal code reads. Units are those of
//! the paper's tables: forces in N, moments in N·mm, time in s.

pub mod vibration;

use crate::balancing::SolverReport;
pub use crate::evaluation::PerProfile;
use crate::evaluation::ProfileEvaluation;
use crate::mechanism::{ROWS, RmsValues};
use crate::model::{JobKind, MetricDto, ModeDto, NormalizeDto};
use crate::units::NMM_PER_NM;
use serde::Serialize;
use std::collections::BTreeMap;

/// One row of Table 4.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct RmsRow {
    pub unbalanced: f64,
    pub balanced: f64,
    /// (unbalanced − balanced)/unbalanced·100; null where the unbalanced value is zero
    /// (e.g. Fz of an untilted engine), where a percentage means nothing.
    pub reduction_pct: Option<f64>,
}

pub type RmsTable = BTreeMap<&'static str, RmsRow>;

/// Converts an SI RMS table to report units: moment rows (T…) from N·m to N·mm.
pub fn report_units(values: &RmsValues) -> RmsValues {
    std::array::from_fn(|i| {
        if ROWS[i].starts_with('T') {
            values[i] * NMM_PER_NM
        } else {
            values[i]
        }
    })
}

pub fn reduction_pct(before: f64, after: f64, scale: f64) -> Option<f64> {
    // Below 1e-12 of its group's norm an RMS value is rounding noise of an exact zero.
    (before > 1e-12 * scale).then(|| (before - after) / before * 100.0)
}

/// Rows of a two-column table in report units: `row(before, after, change %)` per
/// component, the percentage relative to `before` (null where `before` is zero within its
/// group's norm).
pub fn paired_rows<T>(
    before: &RmsValues,
    after: &RmsValues,
    row: impl Fn(f64, f64, Option<f64>) -> T,
) -> BTreeMap<&'static str, T> {
    let (u, b) = (report_units(before), report_units(after));
    ROWS.iter()
        .enumerate()
        .map(|(i, name)| {
            let scale = if i < 3 || i == 6 { u[6] } else { u[7] };
            (*name, row(u[i], b[i], reduction_pct(u[i], b[i], scale)))
        })
        .collect()
}

pub fn rms_table(unbalanced: &RmsValues, balanced: &RmsValues) -> RmsTable {
    paired_rows(
        unbalanced,
        balanced,
        |unbalanced, balanced, reduction_pct| RmsRow {
            unbalanced,
            balanced,
            reduction_pct,
        },
    )
}

/// Shaking traces of one profile, decimated (Figs. 3, 4).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Traces {
    pub time_s: Vec<f64>,
    pub unbalanced: BTreeMap<&'static str, Vec<f64>>,
    pub balanced: BTreeMap<&'static str, Vec<f64>>,
}

/// Indices 0, s, 2s, … with s = ⌈N / max_points⌉, so at most `max_points` samples.
pub fn decimation(samples: usize, max_points: usize) -> impl Iterator<Item = usize> {
    let step = samples.div_ceil(max_points.max(1)).max(1);
    (0..samples).step_by(step)
}

fn series(
    eval: &ProfileEvaluation,
    masses: &[f64],
    picks: &[usize],
) -> BTreeMap<&'static str, Vec<f64>> {
    let d = &eval.decomposition;
    let mut rows: [Vec<f64>; 8] = std::array::from_fn(|_| Vec::with_capacity(picks.len()));
    for &k in picks {
        let w = d.wrench(masses, k);
        let t = [w[3] * NMM_PER_NM, w[4] * NMM_PER_NM, w[5] * NMM_PER_NM];
        let f_norm = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        let t_norm = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
        for (row, v) in rows
            .iter_mut()
            .zip([w[0], w[1], w[2], t[0], t[1], t[2], f_norm, t_norm])
        {
            row.push(v);
        }
    }
    ROWS.iter().copied().zip(rows).collect()
}

pub fn traces(eval: &ProfileEvaluation, masses: &[f64], max_points: usize) -> Traces {
    let d = &eval.decomposition;
    let picks: Vec<usize> = decimation(d.samples(), max_points).collect();
    let zero = vec![0.0; masses.len()];
    Traces {
        time_s: picks.iter().map(|&k| k as f64 / d.sample_rate()).collect(),
        unbalanced: series(eval, &zero, &picks),
        balanced: series(eval, masses, &picks),
    }
}

/// Sampling facts of one profile, so a reader knows what the RMS values average over.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ProfileInfo {
    pub samples: usize,
    pub duration_s: f64,
    pub sample_rate_hz: f64,
}

impl ProfileInfo {
    pub fn of(eval: &ProfileEvaluation) -> ProfileInfo {
        let d = &eval.decomposition;
        ProfileInfo {
            samples: d.samples(),
            duration_s: eval.profile.duration(),
            sample_rate_hz: d.sample_rate(),
        }
    }
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CounterweightMass {
    pub name: String,
    pub mass_kg: f64,
}

/// What `dcr run` prints and `GET /v1/jobs/{id}/result` returns.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ResultDocument {
    pub kind: JobKind,
    /// The masses the `balanced` columns use: given (`analyze`) or optimised (`balance`).
    pub counterweights: Vec<CounterweightMass>,
    pub profiles: PerProfile<ProfileInfo>,
    pub rms: PerProfile<RmsTable>,
    pub traces: PerProfile<Traces>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub balance: Option<BalanceSection>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub comparison: Option<Comparison>,
    /// `modal`, `frf`, `critical_speeds`, `response`, `verification` at the top level.
    #[serde(flatten)]
    pub vibration: vibration::VibrationSections,
}

/// Table 2 row, plus the certified optimum's mass for the same counterweight.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CounterweightBounds {
    pub name: String,
    pub min_kg: f64,
    pub initial_kg: f64,
    pub max_kg: f64,
    pub optimized_kg: f64,
    pub certified_kg: f64,
}

/// The objective at the points that matter. `gap` is the solver's relative distance to
/// the certified optimum; the true optimum lies in [lower_bound, certified_optimum].
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ObjectiveReport {
    pub metric: MetricDto,
    pub normalize: NormalizeDto,
    pub force_weight: f64,
    pub moment_weight: f64,
    /// F_ref (N) and T_ref (N·m) divided by, 1 without normalisation.
    pub force_reference: f64,
    pub moment_reference: f64,
    pub unbalanced: f64,
    pub initial: f64,
    pub optimized: f64,
    pub certified_optimum: f64,
    pub lower_bound: f64,
    pub gap: f64,
    pub certificate_iterations: usize,
}

/// `balance`: Table 2, the objective and the solver report of one optimisation.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct BalanceSection {
    pub mode: ModeDto,
    pub counterweights: Vec<CounterweightBounds>,
    pub objective: ObjectiveReport,
    pub solver: SolverReport,
}

/// One Table 3 cell group.
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct ComparisonRow {
    pub cs_optimized: f64,
    pub vs_optimized: f64,
    /// (CS − VS)/CS·100; null where the CS value is zero.
    pub diff_pct: Option<f64>,
}

/// `comparison` with `compare: true`: Table 3 per evaluation profile, and both
/// optimisations in full.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Comparison {
    pub vs: BTreeMap<&'static str, ComparisonRow>,
    pub cs: BTreeMap<&'static str, ComparisonRow>,
    pub balance: PerProfile<BalanceSection>,
}
