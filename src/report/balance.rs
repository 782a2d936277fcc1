//! `balance` and `comparison`: Table 2, the objective with its certified optimum, the
//! solver report, and Table 3 (paper eq. 32).

use super::wrench::{Components, paired_rows};
use crate::balancing::SolverReport;
use crate::domain::{
    BalanceSettings, Counterweight, Metric, Normalize, PerProfile, Profile, Solver, Termination,
};
use crate::mechanism::{Evaluations, ProfileEvaluation};
use crate::pipeline::Optimisation;
use crate::units::{MM, NMM_PER_NM};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Table 2 row, plus the certified optimum's mass for the same counterweight (kg).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CounterweightBounds {
    pub name: String,
    pub min_kg: f64,
    pub initial_kg: f64,
    pub max_kg: f64,
    pub optimized_kg: f64,
    pub certified_kg: f64,
    /// With a free radius: its lower bound (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub radius_min_mm: Option<f64>,
    /// With a free radius: the document's radius, where the solver started (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub initial_radius_mm: Option<f64>,
    /// With a free radius: its upper bound (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub radius_max_mm: Option<f64>,
    /// With a free radius: the optimised radius (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub optimized_radius_mm: Option<f64>,
    /// With a free angle: its lower bound (deg, in the link's body frame).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub angle_min_deg: Option<f64>,
    /// With a free angle: the document's angle (deg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub initial_angle_deg: Option<f64>,
    /// With a free angle: its upper bound (deg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub angle_max_deg: Option<f64>,
    /// With a free angle: the optimised angle (deg).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub optimized_angle_deg: Option<f64>,
}

/// What `lower_bound` is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum BoundKind {
    /// Masses only: the problem is convex, `certified_optimum` is its optimum to 1e-9 and
    /// `lower_bound` the duality bound under it.
    Certified,
    /// With placement variables the problem is not convex: `lower_bound` is the minimum
    /// of its convex relaxation in the generalised coordinates (m, m·r·cos φ, m·r·sin φ,
    /// m·r²), `certified_optimum` the best design found, and `gap` the solver's relative
    /// distance to the bound (an upper limit on how far it is from the true optimum).
    Relaxation,
}

/// The objective at the points that matter, in its own scale (1 = unbalanced with the
/// default normalisation; N + N·mm with `normalize: none`). The true optimum lies
/// between `lower_bound` and `certified_optimum`; `gap` is the solver's relative distance
/// to the certified optimum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ObjectiveReport {
    pub metric: Metric,
    pub normalize: Normalize,
    pub force_weight: f64,
    pub moment_weight: f64,
    /// F_ref the force term is divided by (N): F̄ unbalanced, or 1 without normalisation.
    pub force_reference_n: f64,
    /// T_ref the moment term is divided by (N·mm): T̄ unbalanced, or 1 without
    /// normalisation.
    pub moment_reference_nmm: f64,
    pub unbalanced: f64,
    pub initial: f64,
    pub optimized: f64,
    pub certified_optimum: f64,
    pub lower_bound: f64,
    pub gap: f64,
    /// Newton steps the certificate took (Frank–Wolfe steps of the relaxation with
    /// placement variables).
    pub certificate_iterations: usize,
    /// Where `lower_bound` comes from.
    pub bound: BoundKind,
    /// How the bound was computed, in words.
    pub bound_note: String,
}

/// The best objective after an iteration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct HistoryPoint {
    pub iteration: u64,
    pub objective: f64,
}

/// What the solver did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SolverSection {
    pub method: Solver,
    /// Iterations over every phase (a swarm's polish included).
    pub iterations: u64,
    /// Of `iterations`, those of the Nelder–Mead polish after a particle swarm, and of
    /// the Nelder–Mead phase that resumes a run which stopped more than 1e-6 (relative)
    /// above the certified optimum (masses only).
    pub polish_iterations: u64,
    /// Objective evaluations.
    pub evaluations: u64,
    pub termination: Termination,
    /// The particle swarm's seed (null for Nelder–Mead): the same seed reruns bit for bit.
    pub seed: Option<u64>,
    /// Nelder–Mead restarts from the best point.
    pub restarts: u32,
    /// Wall-clock time of the optimisation (ms).
    pub elapsed_ms: f64,
    /// Best objective at the iterations where it improved, thinned to at most 500 points.
    pub history: Vec<HistoryPoint>,
}

impl SolverSection {
    pub fn of(r: &SolverReport) -> SolverSection {
        SolverSection {
            method: r.method,
            iterations: r.iterations,
            polish_iterations: r.polish_iterations,
            evaluations: r.evaluations,
            termination: r.termination,
            seed: r.seed,
            restarts: r.restarts,
            elapsed_ms: r.elapsed.as_secs_f64() * 1e3,
            history: r
                .history
                .iter()
                .map(|h| HistoryPoint {
                    iteration: h.iteration,
                    objective: h.objective,
                })
                .collect(),
        }
    }
}

/// `balance`: Table 2, the objective and the solver report of one optimisation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct BalanceSection {
    /// The profile optimised over.
    pub mode: Profile,
    pub counterweights: Vec<CounterweightBounds>,
    pub objective: ObjectiveReport,
    pub solver: SolverSection,
}

impl BalanceSection {
    pub fn new(
        counterweights: &[Counterweight],
        settings: &BalanceSettings,
        o: &Optimisation,
    ) -> BalanceSection {
        let objective = &settings.objective;
        BalanceSection {
            mode: o.mode,
            counterweights: counterweights
                .iter()
                .enumerate()
                .zip(o.masses())
                .zip(&o.certified.masses)
                .map(|(((j, c), m), cert)| {
                    let p = &c.placement;
                    CounterweightBounds {
                        name: c.name.clone(),
                        min_kg: c.min,
                        initial_kg: c.initial,
                        max_kg: c.max,
                        optimized_kg: *m,
                        certified_kg: *cert,
                        radius_min_mm: p.radius_bounds.map(|b| b[0] / MM),
                        initial_radius_mm: p.radius_bounds.map(|_| p.radius / MM),
                        radius_max_mm: p.radius_bounds.map(|b| b[1] / MM),
                        optimized_radius_mm: p.radius_bounds.map(|_| o.design.radii[j] / MM),
                        angle_min_deg: p.angle_bounds.map(|b| b[0].to_degrees()),
                        initial_angle_deg: p.angle_bounds.map(|_| p.angle.to_degrees()),
                        angle_max_deg: p.angle_bounds.map(|b| b[1].to_degrees()),
                        optimized_angle_deg: p
                            .angle_bounds
                            .map(|_| o.design.angles[j].to_degrees()),
                    }
                })
                .collect(),
            objective: ObjectiveReport {
                metric: objective.metric,
                normalize: objective.normalize,
                force_weight: objective.force_weight,
                moment_weight: objective.moment_weight,
                force_reference_n: o.references[0],
                moment_reference_nmm: o.references[1] * NMM_PER_NM,
                unbalanced: o.unbalanced,
                initial: o.initial,
                optimized: o.optimized,
                certified_optimum: o.certified.value,
                lower_bound: o.certified.lower_bound,
                gap: o.gap(),
                certificate_iterations: o.certified.iterations,
                bound: if o.relaxation.is_some() {
                    BoundKind::Relaxation
                } else {
                    BoundKind::Certified
                },
                bound_note: match &o.relaxation {
                    None => "masses only: convex, the duality bound of the certified optimum"
                        .to_string(),
                    Some(r) => format!(
                        "placement variables: not convex; the bound is the convex relaxation \
                         in the generalised coordinates after {} Frank-Wolfe steps, the \
                         optimum the best of {} solver start(s)",
                        r.iterations, r.starts
                    ),
                },
            },
            solver: SolverSection::of(&o.solver),
        }
    }
}

/// One Table 3 cell group (N or N·mm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ComparisonRow {
    pub cs_optimized: f64,
    pub vs_optimized: f64,
    /// (CS − VS)/CS·100; null where the CS value is zero within rounding.
    pub diff_pct: Option<f64>,
}

/// `comparison` with `compare: true`: Table 3 per evaluation profile, and both
/// optimisations in full.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Comparison {
    pub vs: Components<ComparisonRow>,
    pub cs: Components<ComparisonRow>,
    pub balance: PerProfile<BalanceSection>,
}

impl Comparison {
    /// Table 3: per evaluation profile and component, the RMS with the CS-optimised and
    /// the VS-optimised masses and Diff % = (CS − VS)/CS·100.
    pub fn new(
        evals: &Evaluations,
        vs: &Optimisation,
        cs: &Optimisation,
        balance: PerProfile<BalanceSection>,
    ) -> Comparison {
        let table = |e: &ProfileEvaluation| {
            paired_rows(
                &e.rms(&cs.coefficients),
                &e.rms(&vs.coefficients),
                |cs_optimized, vs_optimized, diff_pct| ComparisonRow {
                    cs_optimized,
                    vs_optimized,
                    diff_pct,
                },
            )
        };
        Comparison {
            vs: table(&evals.vs),
            cs: table(&evals.cs),
            balance,
        }
    }
}
