//! `tradeoff`: the force–moment front in the paper's units (forces in N, moments in
//! N·mm), each point with its design, its ratios to the unbalanced mechanism and its
//! certificate or bound.

use crate::domain::{Counterweight, Metric, Profile};
use crate::pipeline::tradeoff::{TradeoffOutcome, TradeoffPoint};
use crate::units::{MM, NMM_PER_NM};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// F̄ (N) and T̄ (N·mm) of one design.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ForceMoment {
    pub force_n: f64,
    pub moment_n_mm: f64,
}

/// A counterweight of a design on the front.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct PlacedCounterweight {
    pub name: String,
    pub mass_kg: f64,
    /// Distance from its link's body-frame origin (mm).
    pub radius_mm: f64,
    /// Angle in its link's body frame (deg).
    pub angle_deg: f64,
}

/// One point of the front.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FrontPointReport {
    /// F̄ of the design (N).
    pub force_n: f64,
    /// T̄ of the design (N·mm).
    pub moment_n_mm: f64,
    /// F̄ / F̄ unbalanced.
    pub force_ratio: f64,
    /// T̄ / T̄ unbalanced.
    pub moment_ratio: f64,
    /// The constraint F̄ ≤ ε this point minimises T̄ under (N).
    pub epsilon_n: f64,
    pub counterweights: Vec<PlacedCounterweight>,
    /// Masses only: T̄ is within 1e-9 relative of min{T̄ : F̄ ≤ ε} (duality certificate).
    /// Always false with placement variables (no certificate exists there).
    pub certified: bool,
    /// A lower bound on min{T̄ : F̄ ≤ ε} (N·mm): the duality bound (masses only) or the
    /// Lagrangian bound of the convex relaxation (placement variables).
    pub lower_bound_n_mm: f64,
    /// (moment_n_mm − lower_bound_n_mm) / moment_n_mm.
    pub gap: f64,
}

/// An end of the front and the single-objective optimum it equals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Extreme {
    /// Its index in `front`.
    pub index: usize,
    /// F̄ (N) and T̄ (N·mm) of the end's design.
    pub force_n: f64,
    pub moment_n_mm: f64,
    /// The single-objective optimum computed on its own: min F̄ (N) for `least_force`,
    /// min T̄ (N·mm) for `least_moment`; certified over the masses, the solvers' best
    /// with placement variables.
    pub optimum: f64,
}

/// Both ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Extremes {
    pub least_force: Extreme,
    pub least_moment: Extreme,
}

/// The certified optimum of a weighted objective (the paper's 0.5/0.5), for reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct WeightedPoint {
    pub force_weight: f64,
    pub moment_weight: f64,
    pub force_n: f64,
    pub moment_n_mm: f64,
    pub force_ratio: f64,
    pub moment_ratio: f64,
    /// Its masses (kg), one per counterweight in the document's order.
    pub masses_kg: Vec<f64>,
}

/// How the front was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum FrontMethod {
    /// Masses only: ε-constraint, every point certified by weak duality.
    EpsilonConstraint,
    /// Placement variables: the seeded solvers on the ε-constrained problem (an exact
    /// penalty), each point with the Lagrangian bound of the convex relaxation.
    SolverWithRelaxationBound,
}

/// `tradeoff`: the Pareto front between F̄ and T̄ over the design variables.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TradeoffSection {
    pub mode: Profile,
    pub metric: Metric,
    pub method: FrontMethod,
    pub unbalanced: ForceMoment,
    /// Sorted by ascending force (and so descending moment).
    pub front: Vec<FrontPointReport>,
    /// Index of the point nearest the ideal point (least force ratio, least moment
    /// ratio) in ratio space.
    pub knee: usize,
    pub extremes: Extremes,
    /// The paper's 0.5/0.5 weighted optimum (masses only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub weighted_optimum: Option<WeightedPoint>,
}

fn point(
    p: &TradeoffPoint,
    counterweights: &[Counterweight],
    unbalanced: [f64; 2],
) -> FrontPointReport {
    let d = &p.design;
    FrontPointReport {
        force_n: p.force,
        moment_n_mm: p.moment * NMM_PER_NM,
        force_ratio: p.force / unbalanced[0],
        moment_ratio: p.moment / unbalanced[1],
        epsilon_n: p.epsilon,
        counterweights: counterweights
            .iter()
            .enumerate()
            .map(|(j, c)| PlacedCounterweight {
                name: c.name.clone(),
                mass_kg: d.masses[j],
                radius_mm: d.radii[j] / MM,
                angle_deg: d.angles[j].to_degrees(),
            })
            .collect(),
        certified: p.certified,
        lower_bound_n_mm: p.lower_bound * NMM_PER_NM,
        gap: (p.moment - p.lower_bound) / p.moment.max(f64::MIN_POSITIVE),
    }
}

/// The knee: nearest the ideal point in ratio space.
pub fn knee(front: &[FrontPointReport]) -> usize {
    let ideal = [
        front
            .iter()
            .map(|p| p.force_ratio)
            .fold(f64::INFINITY, f64::min),
        front
            .iter()
            .map(|p| p.moment_ratio)
            .fold(f64::INFINITY, f64::min),
    ];
    front
        .iter()
        .enumerate()
        .map(|(i, p)| {
            (
                i,
                (p.force_ratio - ideal[0]).hypot(p.moment_ratio - ideal[1]),
            )
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map_or(0, |(i, _)| i)
}

impl TradeoffSection {
    pub fn new(o: &TradeoffOutcome, counterweights: &[Counterweight]) -> TradeoffSection {
        let front: Vec<FrontPointReport> = o
            .points
            .iter()
            .map(|p| point(p, counterweights, o.unbalanced))
            .collect();
        let last = front.len().saturating_sub(1);
        let extreme = |index: usize, optimum: f64| Extreme {
            index,
            force_n: front[index].force_n,
            moment_n_mm: front[index].moment_n_mm,
            optimum,
        };
        TradeoffSection {
            mode: o.settings.mode,
            metric: o.settings.metric,
            method: if o.placement {
                FrontMethod::SolverWithRelaxationBound
            } else {
                FrontMethod::EpsilonConstraint
            },
            unbalanced: ForceMoment {
                force_n: o.unbalanced[0],
                moment_n_mm: o.unbalanced[1] * NMM_PER_NM,
            },
            knee: knee(&front),
            extremes: Extremes {
                least_force: extreme(0, o.least_force),
                least_moment: extreme(last, o.least_moment * NMM_PER_NM),
            },
            weighted_optimum: o.weighted.as_ref().map(|w| WeightedPoint {
                force_weight: w.force_weight,
                moment_weight: w.moment_weight,
                force_n: w.force,
                moment_n_mm: w.moment * NMM_PER_NM,
                force_ratio: w.force / o.unbalanced[0],
                moment_ratio: w.moment / o.unbalanced[1],
                masses_kg: w.masses.clone(),
            }),
            front,
        }
    }
}
