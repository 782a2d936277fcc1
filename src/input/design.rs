//! `mounts_design` on the wire: the design variables by JSON pointer into the document's
//! mounts, and the objective's terms, in the document's units (mm, N/mm, N·s/mm, °, Hz,
//! rpm). [`super::validate`] turns it into [`crate::domain::MountDesign`].

use super::de::Choice;
use crate::domain::{Dof, Solver};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// `mounts_design`: what a `mounts` job varies and what it minimises.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MountsDesignDto {
    /// The design variables, at least one, at most 64.
    #[schema(min_items = 1, max_items = 64)]
    pub variables: Vec<DesignVariableDto>,
    pub objective: DesignObjectiveDto,
    /// `particle_swarm` (default; seeded, polished by Nelder–Mead) or `nelder_mead`.
    #[serde(default = "default_solver")]
    pub solver: Solver,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::integers::max_iters)]
    pub max_iters: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::integers::swarm_size)]
    pub swarm_size: Option<usize>,
    /// Objective evaluations each optimisation may spend (absent: the server's cap,
    /// `--max-evaluations`); it stops there with the best point found
    /// (`termination: max_evaluations`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::integers::max_evaluations)]
    pub max_evaluations: Option<u64>,
    #[serde(default)]
    #[schema(schema_with = crate::input::ranges::seed)]
    pub seed: u64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::tolerance)]
    pub tolerance: Option<f64>,
    /// Polish a particle swarm's result with Nelder–Mead (ignored by `nelder_mead`).
    #[serde(default = "yes")]
    pub polish: bool,
}

impl MountsDesignDto {
    /// Writes out the defaults validation resolved: the solver budget and the
    /// transmitted-force speed (the CS speed as the document gives it).
    pub fn resolve_defaults(&mut self, budget: &crate::domain::SolverBudget, cs_rpm: f64) {
        self.max_iters = Some(budget.max_iters);
        self.swarm_size = Some(budget.swarm_size);
        self.tolerance = Some(budget.tolerance);
        self.max_evaluations = Some(budget.max_evaluations);
        if let Some(t) = self.objective.transmitted_force.as_mut() {
            t.rpm.get_or_insert(cs_rpm);
        }
    }
}

fn default_solver() -> Solver {
    Solver::ParticleSwarm
}

fn yes() -> bool {
    true
}

fn one() -> f64 {
    1.0
}

/// A numeric field of a mount as a design variable. Its value in the document is the
/// initial value; `min` and `max` bound it, in the field's unit (mm, N/mm, N·s/mm, °).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignVariableDto {
    /// `/engine/mounts/{i}/position_mm/{0..2}`, `…/stiffness_n_per_mm/{0..2}`,
    /// `…/damping_n_s_per_mm/{0..2}` or `…/orientation_deg/{0..2}`.
    #[schema(schema_with = crate::input::design::ranges::mount_pointer)]
    pub pointer: String,
    /// Lower bound, in the field's unit.
    pub min: f64,
    /// Upper bound, in the field's unit.
    pub max: f64,
    /// Fields that take this variable's value times their `scale`.
    #[serde(default)]
    #[schema(max_items = 64)]
    pub tied: Vec<TieDto>,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TieDto {
    /// A field of the same kind (unit) as the variable's.
    #[schema(schema_with = crate::input::design::ranges::mount_pointer)]
    pub pointer: String,
    /// The tied field is the variable's value times this (dimensionless; −1 mirrors a
    /// position).
    #[serde(default = "one")]
    #[schema(schema_with = crate::input::design::ranges::tie_scale)]
    pub scale: f64,
}

/// The objective: a weighted sum of the terms present (at least one).
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DesignObjectiveDto {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub decoupling: Option<DecouplingDto>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub frequency_windows: Option<FrequencyWindowsDto>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub order_margin: Option<OrderMarginDto>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub transmitted_force: Option<TransmittedForceDto>,
    #[serde(default, rename = "match", skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub match_frequencies: Option<MatchDto>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub static_deflection: Option<StaticDeflectionDto>,
}

/// Kinetic-energy decoupling: Σ over targets (max(0, target − share)/100)².
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DecouplingDto {
    #[serde(default = "one")]
    #[schema(schema_with = crate::input::ranges::weight)]
    pub weight: f64,
    #[schema(min_items = 1, max_items = 6)]
    pub targets: Vec<DecouplingTargetDto>,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct DecouplingTargetDto {
    /// The DOF; its mode is the one with the largest energy share in it.
    #[schema(value_type = Dof)]
    pub dof: Choice<Dof>,
    /// Required share of that mode's kinetic energy in the DOF (%).
    #[schema(schema_with = crate::input::design::ranges::energy_pct)]
    pub min_energy_pct: f64,
}

/// Frequency windows: Σ (distance outside the window / window centre)².
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FrequencyWindowsDto {
    #[serde(default = "one")]
    #[schema(schema_with = crate::input::ranges::weight)]
    pub weight: f64,
    #[schema(min_items = 1, max_items = 64)]
    pub windows: Vec<FrequencyWindowDto>,
}

/// A window on one mode: named by `dof` (the mode with the largest energy share in it)
/// or by `mode` (its 1-based rank in ascending frequency), exactly one of the two.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FrequencyWindowDto {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(value_type = Option<Dof>, nullable = false)]
    pub dof: Option<Choice<Dof>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::design::ranges::mode_rank)]
    pub mode: Option<usize>,
    #[schema(schema_with = crate::input::ranges::frequency_hz)]
    pub min_hz: f64,
    #[schema(schema_with = crate::input::ranges::frequency_hz)]
    pub max_hz: f64,
}

/// Distance from the excitation orders: Σ over modes and orders (depth inside the
/// forbidden band / f_n)², the band of order k being every frequency within
/// ±`margin_pct` of k·rpm/60 for a speed in `rpm_range`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct OrderMarginDto {
    #[serde(default = "one")]
    #[schema(schema_with = crate::input::ranges::weight)]
    pub weight: f64,
    /// Excitation orders (1 = once per crank revolution).
    #[schema(schema_with = crate::input::design::ranges::orders)]
    pub orders: Vec<u32>,
    /// Operating range [from, to] (rpm).
    #[schema(schema_with = crate::input::ranges::speed_range_rpm)]
    pub rpm_range: [f64; 2],
    #[schema(schema_with = crate::input::ranges::margin_pct)]
    pub margin_pct: f64,
}

/// The force the mounts put on the ground: Σ over mounts of the steady-state RMS force
/// magnitude at `rpm` (counterweights at `mass_kg`), divided by the initial design's.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TransmittedForceDto {
    #[serde(default = "one")]
    #[schema(schema_with = crate::input::ranges::weight)]
    pub weight: f64,
    /// Constant crank speed (rpm); default `speeds.cs.rpm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::turning_rpm)]
    pub rpm: Option<f64>,
}

/// Identification: Σ ((f_r − f*_r)/f*_r)² over the six modes in ascending frequency.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MatchDto {
    #[serde(default = "one")]
    #[schema(schema_with = crate::input::ranges::weight)]
    pub weight: f64,
    /// Measured natural frequencies (Hz), six, ascending.
    #[schema(schema_with = crate::input::design::ranges::six_frequencies_hz)]
    pub frequencies_hz: [f64; 6],
}

/// Static sag as a penalty: Σ over mounts (max(0, |deflection| − max_mm)/max_mm)², the
/// deflection under the block's weight.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct StaticDeflectionDto {
    #[serde(default = "one")]
    #[schema(schema_with = crate::input::ranges::weight)]
    pub weight: f64,
    /// Largest admissible deflection of any mount (mm).
    #[schema(schema_with = crate::input::ranges::length_mm)]
    pub max_mm: f64,
    /// Gravity in the engine frame (m/s²).
    #[serde(default = "default_gravity")]
    #[schema(schema_with = crate::input::design::ranges::gravity3_m_s2)]
    pub gravity_m_s2: [f64; 3],
}

pub fn default_gravity() -> [f64; 3] {
    crate::domain::DEFAULT_GRAVITY
}

/// The ranges of the numbers `mounts_design` holds, stated in its JSON Schema and checked
/// by the validator alike (as [`crate::input::ranges`] does for the rest).
pub mod ranges {
    use crate::input::ranges::{FREQUENCY_HZ, Range};
    use crate::input::validate::analysis::MAX_ORDER;
    use utoipa::openapi::schema::{ArrayBuilder, ObjectBuilder, Type};
    use utoipa::openapi::{RefOr, Schema};

    /// The fields a design variable may address.
    pub const POINTER_PATTERN: &str = "^/engine/mounts/(0|[1-9][0-9]{0,5})/(position_mm|stiffness_n_per_mm|damping_n_s_per_mm|orientation_deg)/[012]$";
    /// A tie's scale (dimensionless).
    pub const TIE_SCALE: Range = Range::closed(-1e6, 1e6);
    /// An energy share (%).
    pub const ENERGY_PCT: Range = Range::closed(0.0, 100.0);
    /// A gravity component (m/s²).
    pub const GRAVITY_M_S2: Range = Range::closed(-1e3, 1e3);
    /// Excitation orders of one order-margin term, at most.
    pub const MAX_ORDERS: usize = 64;
    /// Design variables of one job, at most (the solvers' fixed buffers).
    pub const MAX_VARIABLES: usize = 64;

    pub fn mount_pointer() -> RefOr<Schema> {
        ObjectBuilder::new()
            .schema_type(Type::String)
            .pattern(Some(POINTER_PATTERN))
            .into()
    }

    pub fn tie_scale() -> RefOr<Schema> {
        TIE_SCALE.number().into()
    }

    pub fn energy_pct() -> RefOr<Schema> {
        ENERGY_PCT.number().into()
    }

    pub fn gravity3_m_s2() -> RefOr<Schema> {
        GRAVITY_M_S2.array(3).into()
    }

    pub fn six_frequencies_hz() -> RefOr<Schema> {
        FREQUENCY_HZ.array(6).into()
    }

    pub fn mode_rank() -> RefOr<Schema> {
        Range::closed(1.0, 6.0).integer().into()
    }

    pub fn orders() -> RefOr<Schema> {
        ArrayBuilder::new()
            .items(Range::closed(1.0, f64::from(MAX_ORDER)).integer())
            .min_items(Some(1))
            .max_items(Some(MAX_ORDERS))
            .into()
    }
}
