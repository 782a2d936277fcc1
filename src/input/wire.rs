//! The job document as it travels: serde types named exactly as the specification and the
//! `paper` preset name them, with the unit in every field name. Nothing here is
//! validated beyond its JSON type (and the ranges its schema states); [`super::validate`]
//! turns it into domain types.
//!
//! An optional field is absent or has a value: `null` is rejected before these types
//! see the document ([`super::merge`]), so no field is declared nullable.

pub use super::de::Choice;
use crate::domain::{Branch, JobKind, Link, Metric, Normalize, Output, Profile, Solver};
use serde::{Deserialize, Serialize};
use utoipa::openapi::schema::{ArrayBuilder, OneOfBuilder};
use utoipa::openapi::{Ref, RefOr, Schema};
use utoipa::{PartialSchema, ToSchema};

/// A whole job document, after the preset (if any) has been merged in. Its canonical
/// form (every default filled in) is what the service stores and runs, and what
/// `GET /v1/jobs/{id}/document` returns.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct JobDocument {
    /// A name for the job, to find it again (`GET /v1/jobs?q=`); it changes nothing
    /// that is computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false, schema_with = crate::input::ranges::job_name)]
    pub name: Option<String>,
    #[serde(default)]
    pub kind: JobKind,
    pub engine: EngineDto,
    pub mechanism: MechanismDto,
    /// At most 8 (the solvers keep masses in fixed buffers of that size).
    #[serde(default)]
    #[schema(max_items = 8)]
    pub counterweights: Vec<CounterweightDto>,
    #[serde(default = "default_sample_rate")]
    #[schema(schema_with = crate::input::ranges::rate_hz)]
    pub sample_rate_hz: f64,
    #[serde(default)]
    pub speeds: SpeedsDto,
    #[serde(default)]
    pub balance: BalanceDto,
    /// `false` switches every analysis off, `true` (default) runs them all with defaults.
    #[serde(default)]
    pub analysis: Toggle<AnalysisDto>,
    /// Every trace series in the result is decimated to at most this many points.
    #[serde(default = "default_max_points")]
    #[schema(schema_with = crate::input::ranges::integers::max_points)]
    pub max_points: usize,
    /// `false` leaves the shaking-wrench traces (the result's `traces`, Figs. 3–4, and
    /// their `forces` and `moments` plots) out of the result; every other section is the
    /// same, number for number. A balance job's result then shrinks from about 300 KB to
    /// about 12 KB and costs the service about half the CPU. The response's traces follow
    /// the response analysis. Default `true`.
    #[serde(default = "yes")]
    pub traces: bool,
    /// `true` adds to every trace its series decimated by their extremes (`extrema`: per
    /// series the least and greatest sample of each of max_points/2 buckets, at their own
    /// times), so a plot keeps every peak the stride of `time_s` steps over. About three
    /// times the traces' size; off by default.
    #[serde(default)]
    pub trace_extrema: bool,
    /// `kind: "tradeoff"`: the force–moment front (ignored by the other kinds).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub tradeoff: Option<TradeoffDto>,
    /// The design variables and objective of a `mounts` job.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub mounts_design: Option<super::design::MountsDesignDto>,
}

/// `tradeoff`: which front to trace.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct TradeoffDto {
    /// The profile F̄ and T̄ are evaluated over.
    #[serde(default)]
    pub mode: Profile,
    /// How the samples of |F| and |T| aggregate into F̄ (N) and T̄ (N·mm).
    #[serde(default)]
    pub metric: Metric,
    /// Points of the front, its two ends included.
    #[serde(default = "default_tradeoff_points")]
    #[schema(schema_with = crate::input::ranges::integers::tradeoff_points)]
    pub points: usize,
}

fn default_tradeoff_points() -> usize {
    crate::domain::DEFAULT_TRADEOFF_POINTS
}

impl Default for TradeoffDto {
    fn default() -> Self {
        TradeoffDto {
            mode: Profile::default(),
            metric: Metric::default(),
            points: default_tradeoff_points(),
        }
    }
}

pub fn default_sample_rate() -> f64 {
    10_000.0
}

/// Enough for a plot of the traces (the VS ramp's last revolutions still get ~6 points
/// each) while a balance result stays near 300 KB.
pub fn default_max_points() -> usize {
    500
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct EngineDto {
    #[schema(schema_with = crate::input::ranges::mass_kg)]
    pub mass_kg: f64,
    #[serde(default)]
    #[schema(schema_with = crate::input::ranges::coordinates3_mm)]
    pub cog_mm: [f64; 3],
    pub inertia_kg_mm2: InertiaDto,
    #[schema(min_items = 1)]
    pub mounts: Vec<MountDto>,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct InertiaDto {
    #[schema(schema_with = crate::input::ranges::inertia_kg_mm2)]
    pub xx: f64,
    #[schema(schema_with = crate::input::ranges::inertia_kg_mm2)]
    pub yy: f64,
    #[schema(schema_with = crate::input::ranges::inertia_kg_mm2)]
    pub zz: f64,
    #[serde(default)]
    #[schema(schema_with = crate::input::ranges::inertia_product_kg_mm2)]
    pub xy: f64,
    #[serde(default)]
    #[schema(schema_with = crate::input::ranges::inertia_product_kg_mm2)]
    pub yz: f64,
    #[serde(default)]
    #[schema(schema_with = crate::input::ranges::inertia_product_kg_mm2)]
    pub zx: f64,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MountDto {
    #[schema(schema_with = crate::input::ranges::coordinates3_mm)]
    pub position_mm: [f64; 3],
    #[schema(schema_with = crate::input::ranges::stiffness3_n_per_mm)]
    pub stiffness_n_per_mm: [f64; 3],
    #[schema(schema_with = crate::input::ranges::damping3_n_s_per_mm)]
    pub damping_n_s_per_mm: [f64; 3],
    #[serde(default)]
    #[schema(schema_with = crate::input::ranges::angles3_deg)]
    pub orientation_deg: [f64; 3],
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct MechanismDto {
    #[schema(schema_with = crate::input::ranges::length_mm)]
    pub crank_mm: f64,
    #[schema(schema_with = crate::input::ranges::length_mm)]
    pub coupler_mm: f64,
    #[schema(schema_with = crate::input::ranges::length_mm)]
    pub rocker_mm: f64,
    #[schema(schema_with = crate::input::ranges::length_mm)]
    pub rocker_joint_mm: f64,
    #[schema(schema_with = crate::input::ranges::length_mm)]
    pub ground_mm: f64,
    #[schema(schema_with = crate::input::ranges::spacing_mm)]
    pub plane_spacing_mm: f64,
    #[serde(default)]
    pub branch: Branch,
    #[serde(default)]
    pub layout: LayoutDto,
    #[serde(default)]
    #[schema(schema_with = crate::input::ranges::angles3_deg)]
    pub orientation_deg: [f64; 3],
    pub links: LinksDto,
}

/// `layout`: a preset name or a list of placements (read by [`super::de`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum LayoutDto {
    Preset(LayoutPreset),
    /// Exactly two placements, one per mechanism.
    Placements(Vec<PlacementDto>),
}

/// Written out: the placements' length is a rule derives cannot state on a variant.
impl utoipa::PartialSchema for LayoutDto {
    fn schema() -> RefOr<Schema> {
        OneOfBuilder::new()
            .item(RefOr::Ref(Ref::from_schema_name(LayoutPreset::name())))
            .item(
                ArrayBuilder::new()
                    .items(RefOr::Ref(Ref::from_schema_name(PlacementDto::name())))
                    .min_items(Some(2))
                    .max_items(Some(2)),
            )
            .description(Some(
                "A preset layout, or exactly two placements (one per mechanism)",
            ))
            .into()
    }
}

impl ToSchema for LayoutDto {
    fn schemas(schemas: &mut Vec<(String, RefOr<Schema>)>) {
        for (name, schema) in [
            (LayoutPreset::name(), LayoutPreset::schema()),
            (PlacementDto::name(), PlacementDto::schema()),
        ] {
            schemas.push((name.into(), schema));
        }
        LayoutPreset::schemas(schemas);
        PlacementDto::schemas(schemas);
    }
}

impl Default for LayoutDto {
    fn default() -> Self {
        LayoutDto::Preset(LayoutPreset::Twin180)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
pub enum LayoutPreset {
    #[serde(rename = "twin_180")]
    Twin180,
    #[serde(rename = "mirrored")]
    Mirrored,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct PlacementDto {
    #[serde(default)]
    #[schema(schema_with = crate::input::ranges::coordinates2_mm)]
    pub origin_mm: [f64; 2],
    #[serde(default)]
    pub rotation_deg: f64,
    #[serde(default)]
    pub mirror: bool,
    #[serde(default)]
    pub z_mm: PlanesDto,
    #[serde(default)]
    pub phase_deg: f64,
}

/// `z_mm`: one plane for the whole mechanism or one per link (read by [`super::de`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum PlanesDto {
    Uniform(f64),
    PerLink(LinkPlanesDto),
}

/// Written out: the uniform plane's range is a rule derives cannot state on a variant.
impl utoipa::PartialSchema for PlanesDto {
    fn schema() -> RefOr<Schema> {
        OneOfBuilder::new()
            .item(crate::input::ranges::coordinate_mm())
            .item(RefOr::Ref(Ref::from_schema_name(LinkPlanesDto::name())))
            .description(Some(
                "One z plane (mm) for the whole mechanism, or one per link",
            ))
            .into()
    }
}

impl ToSchema for PlanesDto {
    fn schemas(schemas: &mut Vec<(String, RefOr<Schema>)>) {
        schemas.push((LinkPlanesDto::name().into(), LinkPlanesDto::schema()));
        LinkPlanesDto::schemas(schemas);
    }
}

/// One plane per link (mm).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LinkPlanesDto {
    #[schema(schema_with = crate::input::ranges::coordinate_mm)]
    pub crank: f64,
    #[schema(schema_with = crate::input::ranges::coordinate_mm)]
    pub coupler: f64,
    #[schema(schema_with = crate::input::ranges::coordinate_mm)]
    pub rocker: f64,
}

impl Default for PlanesDto {
    fn default() -> Self {
        PlanesDto::Uniform(0.0)
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LinksDto {
    pub crank: LinkDto,
    pub coupler: LinkDto,
    pub rocker: LinkDto,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct LinkDto {
    #[schema(schema_with = crate::input::ranges::mass_kg)]
    pub mass_kg: f64,
    #[schema(schema_with = crate::input::ranges::coordinates2_mm)]
    pub cog_mm: [f64; 2],
    #[schema(schema_with = crate::input::ranges::link_inertia_kg_mm2)]
    pub inertia_kg_mm2: f64,
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CounterweightDto {
    #[schema(schema_with = crate::input::ranges::name)]
    pub name: String,
    /// 1 or 2.
    #[schema(schema_with = crate::input::ranges::integers::mechanism)]
    pub mechanism: i64,
    #[schema(value_type = Link)]
    pub link: Choice<Link>,
    #[schema(schema_with = crate::input::ranges::length_mm)]
    pub radius_mm: f64,
    pub angle_deg: f64,
    #[serde(default = "default_min_kg")]
    #[schema(schema_with = crate::input::ranges::counterweight_kg)]
    pub min_kg: f64,
    #[serde(default = "default_max_kg")]
    #[schema(schema_with = crate::input::ranges::counterweight_kg)]
    pub max_kg: f64,
    #[serde(default = "default_initial_kg")]
    #[schema(schema_with = crate::input::ranges::counterweight_kg)]
    pub initial_kg: f64,
    /// Fixed mass for `analyze` jobs; defaults to `initial_kg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::counterweight_kg)]
    pub mass_kg: Option<f64>,
    /// With `radius_max_mm`: the radius is a design variable of `balance` and `tradeoff`
    /// jobs within [radius_min_mm, radius_max_mm], starting from `radius_mm` (mm, ≥ 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::spacing_mm)]
    pub radius_min_mm: Option<f64>,
    /// Upper bound of the radius as a design variable (mm); given with `radius_min_mm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::spacing_mm)]
    pub radius_max_mm: Option<f64>,
    /// With `angle_max_deg`: the angle is a design variable within [angle_min_deg,
    /// angle_max_deg] (deg, a span of at most 360°), starting from `angle_deg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::placement_angle_deg)]
    pub angle_min_deg: Option<f64>,
    /// Upper bound of the angle as a design variable (deg); given with `angle_min_deg`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::placement_angle_deg)]
    pub angle_max_deg: Option<f64>,
}

fn default_min_kg() -> f64 {
    0.01
}

fn default_max_kg() -> f64 {
    10.0
}

fn default_initial_kg() -> f64 {
    2.0
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SpeedsDto {
    #[serde(default)]
    pub vs: VsDto,
    #[serde(default)]
    pub cs: CsDto,
}

/// Variable-speed ramp (paper eq. 31).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct VsDto {
    #[serde(default)]
    #[schema(schema_with = crate::input::ranges::speed_rpm)]
    pub from_rpm: f64,
    #[serde(default = "default_to_rpm")]
    #[schema(schema_with = crate::input::ranges::speed_rpm)]
    pub to_rpm: f64,
    #[serde(default = "default_ramp_s")]
    #[schema(schema_with = crate::input::ranges::duration_s)]
    pub ramp_s: f64,
    #[serde(default)]
    #[schema(schema_with = crate::input::ranges::wait_s)]
    pub hold_s: f64,
}

fn default_to_rpm() -> f64 {
    5000.0
}

fn default_ramp_s() -> f64 {
    1.0
}

impl Default for VsDto {
    fn default() -> Self {
        VsDto {
            from_rpm: 0.0,
            to_rpm: default_to_rpm(),
            ramp_s: default_ramp_s(),
            hold_s: 0.0,
        }
    }
}

/// Constant speed.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CsDto {
    #[serde(default = "default_cs_rpm")]
    #[schema(schema_with = crate::input::ranges::turning_rpm)]
    pub rpm: f64,
    #[serde(default = "default_revolutions")]
    #[schema(schema_with = crate::input::ranges::revolutions)]
    pub revolutions: f64,
}

fn default_cs_rpm() -> f64 {
    2000.0
}

fn default_revolutions() -> f64 {
    10.0
}

impl Default for CsDto {
    fn default() -> Self {
        CsDto {
            rpm: default_cs_rpm(),
            revolutions: default_revolutions(),
        }
    }
}

/// `balance`: what to optimise and how.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct BalanceDto {
    #[serde(default)]
    pub mode: Profile,
    #[serde(default)]
    pub solver: Solver,
    #[serde(default)]
    pub objective: ObjectiveDto,
    #[serde(default)]
    pub compare: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::integers::max_iters)]
    pub max_iters: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::tolerance)]
    pub tolerance: Option<f64>,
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
    /// Polish a particle swarm's result with Nelder–Mead (ignored by `nelder_mead`).
    #[serde(default = "yes")]
    pub polish: bool,
}

fn yes() -> bool {
    true
}

impl Default for BalanceDto {
    fn default() -> Self {
        BalanceDto {
            mode: Profile::default(),
            solver: Solver::default(),
            objective: ObjectiveDto::default(),
            compare: false,
            max_iters: None,
            tolerance: None,
            swarm_size: None,
            max_evaluations: None,
            seed: 0,
            polish: true,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveDto {
    #[serde(default)]
    pub metric: Metric,
    #[serde(default)]
    pub normalize: Normalize,
    #[serde(default = "half")]
    #[schema(schema_with = crate::input::ranges::weight)]
    pub force_weight: f64,
    #[serde(default = "half")]
    #[schema(schema_with = crate::input::ranges::weight)]
    pub moment_weight: f64,
}

fn half() -> f64 {
    0.5
}

impl Default for ObjectiveDto {
    fn default() -> Self {
        ObjectiveDto {
            metric: Metric::default(),
            normalize: Normalize::default(),
            force_weight: half(),
            moment_weight: half(),
        }
    }
}

/// An analysis switch: `false` turns it off, `true` runs it with defaults, an object
/// runs it with those settings.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
#[serde(untagged)]
pub enum Toggle<T> {
    Switch(bool),
    With(T),
}

impl<T: Default + Clone> Toggle<T> {
    /// The settings to run with, or None when switched off.
    pub fn settings(&self) -> Option<T> {
        match self {
            Toggle::Switch(false) => None,
            Toggle::Switch(true) => Some(T::default()),
            Toggle::With(t) => Some(t.clone()),
        }
    }
}

impl<T> Default for Toggle<T> {
    fn default() -> Self {
        Toggle::Switch(true)
    }
}

/// `analysis`: the vibration analyses of the block on its mounts, all on by
/// default.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct AnalysisDto {
    #[serde(default)]
    pub modal: Toggle<ModalDto>,
    #[serde(default)]
    pub frf: Toggle<FrfDto>,
    #[serde(default)]
    pub critical_speeds: Toggle<CriticalSpeedsDto>,
    #[serde(default)]
    pub response: Toggle<ResponseDto>,
    #[serde(default)]
    pub verification: Toggle<VerificationDto>,
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ModalDto {}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct FrfDto {
    #[serde(default = "default_f_min")]
    #[schema(schema_with = crate::input::ranges::frequency_hz)]
    pub f_min_hz: f64,
    #[serde(default = "default_f_max")]
    #[schema(schema_with = crate::input::ranges::frequency_hz)]
    pub f_max_hz: f64,
    #[serde(default = "default_frf_points")]
    #[schema(schema_with = crate::input::ranges::integers::frequency_points)]
    pub points: usize,
    /// Driving point in the engine frame (mm); default the crank bearing of mechanism 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::coordinates3_mm)]
    pub point_mm: Option<[f64; 3]>,
    /// Also return the 6×6 COG mobility magnitudes.
    #[serde(default)]
    pub full_matrix: bool,
    /// The output the modal participation is computed for.
    #[serde(default)]
    #[schema(value_type = Output)]
    pub participation_output: Choice<Output>,
}

fn default_f_min() -> f64 {
    0.5
}
fn default_f_max() -> f64 {
    100.0
}
fn default_frf_points() -> usize {
    2000
}

impl Default for FrfDto {
    fn default() -> Self {
        FrfDto {
            f_min_hz: default_f_min(),
            f_max_hz: default_f_max(),
            points: default_frf_points(),
            point_mm: None,
            full_matrix: false,
            participation_output: Choice::default(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CriticalSpeedsDto {
    #[serde(default = "default_max_order")]
    #[schema(schema_with = crate::input::ranges::integers::max_order)]
    pub max_order: u32,
    #[serde(default = "default_margin")]
    #[schema(schema_with = crate::input::ranges::margin_pct)]
    pub margin_pct: f64,
    /// Operating range [from, to] (rpm); default the VS profile's range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::speed_range_rpm)]
    pub rpm_range: Option<[f64; 2]>,
}

fn default_max_order() -> u32 {
    4
}
fn default_margin() -> f64 {
    10.0
}

impl Default for CriticalSpeedsDto {
    fn default() -> Self {
        CriticalSpeedsDto {
            max_order: default_max_order(),
            margin_pct: default_margin(),
            rpm_range: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ResponseDto {
    /// Default: the paper's §3.3, 0 → 5000 rpm in 1 s, then hold until 2 s.
    #[serde(default = "default_response_profile")]
    pub profile: VsDto,
    /// Spectra over the last this many seconds.
    #[serde(default = "default_steady_window")]
    #[schema(schema_with = crate::input::ranges::duration_s)]
    pub steady_window_s: f64,
    /// Dominant spectral peaks per velocity component.
    #[serde(default = "default_peaks")]
    #[schema(schema_with = crate::input::ranges::integers::peaks)]
    pub peaks: usize,
}

fn default_response_profile() -> VsDto {
    VsDto {
        hold_s: 1.0,
        ..VsDto::default()
    }
}
fn default_steady_window() -> f64 {
    1.0
}
fn default_peaks() -> usize {
    5
}

impl Default for ResponseDto {
    fn default() -> Self {
        ResponseDto {
            profile: default_response_profile(),
            steady_window_s: default_steady_window(),
            peaks: default_peaks(),
        }
    }
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct VerificationDto {
    /// Constant crank speed (rpm); default `speeds.cs.rpm`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::turning_rpm)]
    pub rpm: Option<f64>,
    /// Comparison window (s), rounded to whole revolutions; default 10 revolutions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::duration_s)]
    pub window_s: Option<f64>,
    /// Integrate from rest for this long before the window. Default: start from the
    /// periodic steady state of the discretised system (no transient to wait for).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(schema_with = crate::input::ranges::wait_s)]
    pub settle_s: Option<f64>,
}
