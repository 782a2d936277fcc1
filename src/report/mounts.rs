//! `mounts` (`kind: "mounts"`): the design variables, every term initial and optimised,
//! and both designs (mounts, modes with their energy table, static deflection,
//! transmitted force per mount), in the document's units.

use super::balance::SolverSection;
use crate::domain::{DesignTerms, Dof, MountDesign, MountQuantity};
use crate::input::JobDocument;
use crate::input::design::MountsDesignDto;
use crate::input::validate::design::{document_value, parse_pointer, to_si};
use crate::input::wire::MountDto;
use crate::mounts::terms::{decoupling_status, depth_inside, forbidden_band};
use crate::mounts::{DesignOutcome, INFEASIBLE, TermValues};
use crate::pipeline::MountsOutcome;
use crate::units::{MM, rad_s_to_rpm};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// A design variable: its bounds, initial and optimised value, in its field's unit (mm,
/// N/mm, N·s/mm or °, as the pointer's field name says).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct VariableReport {
    pub pointer: String,
    pub min: f64,
    /// The document's value.
    pub initial: f64,
    pub max: f64,
    pub optimized: f64,
    /// The pointers tied to it, each taking its value times `scale`.
    pub tied: Vec<TieReport>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TieReport {
    pub pointer: String,
    /// Dimensionless factor.
    pub scale: f64,
}

/// A term's weight and its dimensionless value on each design (1e12 on a design that
/// does not hold the block).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TermReport {
    pub weight: f64,
    pub initial: f64,
    pub optimized: f64,
}

/// The terms present in the objective.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct TermsReport {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub decoupling: Option<TermReport>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub frequency_windows: Option<TermReport>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub order_margin: Option<TermReport>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub transmitted_force: Option<TermReport>,
    #[serde(default, rename = "match", skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub match_frequencies: Option<TermReport>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub static_deflection: Option<TermReport>,
}

/// The objective Σ weight·term (dimensionless) on both designs, and each term.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DesignObjectiveReport {
    pub initial: f64,
    pub optimized: f64,
    pub terms: TermsReport,
}

/// One mode of a design: its frequency and kinetic-energy distribution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DesignModeReport {
    /// 1-based, in ascending frequency.
    pub number: usize,
    pub frequency_hz: f64,
    /// Kinetic energy share of x, y, z, rx, ry, rz (%); sums to 100.
    pub energy_pct: [f64; 6],
    pub dominant: Dof,
}

/// How one decoupling target fares on a design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DecouplingReport {
    pub dof: Dof,
    pub min_energy_pct: f64,
    /// The mode (1-based) with the largest energy share in `dof`.
    pub mode: usize,
    /// That mode's share in `dof` (%).
    pub energy_pct: f64,
    /// How far the share falls short of the target (percentage points; 0 when met).
    pub shortfall_pct: f64,
    pub met: bool,
}

/// A forbidden band of one excitation order (Hz).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ForbiddenBand {
    pub order: u32,
    pub from_hz: f64,
    pub to_hz: f64,
}

/// A natural frequency inside a forbidden band.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct BandIntrusion {
    /// 1-based mode.
    pub mode: usize,
    pub order: u32,
    pub frequency_hz: f64,
    /// Distance to the band's nearer end (Hz).
    pub depth_hz: f64,
}

/// The order-margin term's bands and the modes inside them, on one design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct OrderMarginReport {
    pub bands: Vec<ForbiddenBand>,
    /// Empty when every natural frequency is clear of every band.
    pub inside: Vec<BandIntrusion>,
}

/// One design: its mounts and what they do.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct DesignReport {
    /// The mounts as a job document gives them (mm, N/mm, N·s/mm, °).
    pub mounts: Vec<MountDto>,
    /// Whether the mounts hold the block in all six DOF (else no modes, deflection or
    /// forces).
    pub holds_block: bool,
    pub modes: Vec<DesignModeReport>,
    /// Each mount's deflection magnitude under the block's weight (mm).
    pub static_deflection_mm: Vec<f64>,
    /// Each mount's deflection vector in the engine frame (mm).
    pub static_deflection_vector_mm: Vec<[f64; 3]>,
    /// Each mount's RMS force magnitude on the ground in the periodic steady state (N).
    pub transmitted_force_rms_n: Vec<f64>,
    /// Σ over mounts of `transmitted_force_rms_n` (N).
    pub transmitted_force_total_n: f64,
    /// Per decoupling target of the objective.
    pub decoupling: Vec<DecouplingReport>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub order_margin: Option<OrderMarginReport>,
}

/// `mounts`: the design variables, the objective, both designs and the solver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct MountsSection {
    pub variables: Vec<VariableReport>,
    pub objective: DesignObjectiveReport,
    pub initial: DesignReport,
    pub optimized: DesignReport,
    pub solver: SolverSection,
    /// The crank speed of the transmitted forces (rpm).
    pub transmitted_force_rpm: f64,
    /// Harmonics of the excitation the transmitted forces sum (the others are below
    /// 1e-10 of the largest).
    pub transmitted_force_harmonics: usize,
    /// The gravity of the static deflections (m/s²).
    pub gravity_m_s2: [f64; 3],
}

impl MountsSection {
    pub fn new(
        outcome: &MountsOutcome,
        design: &MountDesign,
        document: &JobDocument,
    ) -> MountsSection {
        let dto = document
            .mounts_design
            .as_ref()
            .expect("a mounts job has a mounts_design section");
        let o = &outcome.optimisation;
        let variables = dto
            .variables
            .iter()
            .zip(&design.variables)
            .zip(&o.optimized.point)
            .map(|((v, d), x)| VariableReport {
                pointer: v.pointer.clone(),
                min: v.min,
                initial: document_value(&document.engine, d.field),
                max: v.max,
                optimized: x / to_si(d.field.quantity),
                tied: v
                    .tied
                    .iter()
                    .map(|t| TieReport {
                        pointer: t.pointer.clone(),
                        scale: t.scale,
                    })
                    .collect(),
            })
            .collect::<Vec<VariableReport>>();
        let initial_values: Vec<f64> = variables.iter().map(|v| v.initial).collect();
        let optimized_values: Vec<f64> = variables.iter().map(|v| v.optimized).collect();
        let terms = &design.terms;
        MountsSection {
            objective: DesignObjectiveReport {
                initial: o.initial.objective,
                optimized: o.optimized.objective,
                terms: terms_report(terms, o.initial.terms, o.optimized.terms),
            },
            initial: design_report(dto, document, &initial_values, &o.initial, terms),
            optimized: design_report(dto, document, &optimized_values, &o.optimized, terms),
            variables,
            solver: SolverSection::of(&o.solver),
            transmitted_force_rpm: rad_s_to_rpm(design.report_omega),
            transmitted_force_harmonics: outcome.harmonics,
            gravity_m_s2: design.report_gravity,
        }
    }
}

fn terms_report(
    terms: &DesignTerms,
    initial: Option<TermValues>,
    optimized: Option<TermValues>,
) -> TermsReport {
    let pair = |weight: Option<f64>, get: fn(&TermValues) -> Option<f64>| {
        weight.map(|weight| TermReport {
            weight,
            initial: initial.as_ref().and_then(get).unwrap_or(INFEASIBLE),
            optimized: optimized.as_ref().and_then(get).unwrap_or(INFEASIBLE),
        })
    };
    TermsReport {
        decoupling: pair(terms.decoupling.as_ref().map(|t| t.0), |t| t.decoupling),
        frequency_windows: pair(terms.frequency_windows.as_ref().map(|t| t.0), |t| {
            t.frequency_windows
        }),
        order_margin: pair(terms.order_margin.as_ref().map(|t| t.0), |t| t.order_margin),
        transmitted_force: pair(terms.transmitted_force.as_ref().map(|t| t.0), |t| {
            t.transmitted_force
        }),
        match_frequencies: pair(terms.match_frequencies.as_ref().map(|t| t.0), |t| {
            t.match_frequencies
        }),
        static_deflection: pair(terms.static_deflection.as_ref().map(|t| t.0), |t| {
            t.static_deflection
        }),
    }
}

/// The document's mounts with the variables at `values` (document units) and their ties.
fn design_mounts(dto: &MountsDesignDto, document: &JobDocument, values: &[f64]) -> Vec<MountDto> {
    let mut mounts = document.engine.mounts.clone();
    for (v, &x) in dto.variables.iter().zip(values) {
        let fields = std::iter::once((v.pointer.as_str(), x))
            .chain(v.tied.iter().map(|t| (t.pointer.as_str(), x * t.scale)));
        for (p, value) in fields {
            let Some(f) = parse_pointer(p) else { continue };
            let m = &mut mounts[f.mount];
            let slot = match f.quantity {
                MountQuantity::Position => &mut m.position_mm,
                MountQuantity::Stiffness => &mut m.stiffness_n_per_mm,
                MountQuantity::Damping => &mut m.damping_n_s_per_mm,
                MountQuantity::Orientation => &mut m.orientation_deg,
            };
            slot[f.axis] = value;
        }
    }
    mounts
}

fn design_report(
    dto: &MountsDesignDto,
    document: &JobDocument,
    values: &[f64],
    d: &DesignOutcome,
    terms: &DesignTerms,
) -> DesignReport {
    let modes = d.modes.as_deref().unwrap_or(&[]);
    let deflections = d.static_deflection.as_deref().unwrap_or(&[]);
    let forces = d.transmitted_force.clone().unwrap_or_default();
    let decoupling = match (&terms.decoupling, d.modes.as_deref()) {
        (Some((_, targets)), Some(modes)) => targets
            .iter()
            .map(|t| {
                let (r, share, shortfall) = decoupling_status(modes, t);
                DecouplingReport {
                    dof: t.dof,
                    min_energy_pct: t.min_energy_pct,
                    mode: r + 1,
                    energy_pct: share,
                    shortfall_pct: shortfall,
                    met: shortfall == 0.0,
                }
            })
            .collect(),
        _ => Vec::new(),
    };
    let order_margin = terms.order_margin.as_ref().map(|(_, margin)| {
        let bands: Vec<ForbiddenBand> = margin
            .orders
            .iter()
            .map(|&order| {
                let (from_hz, to_hz) = forbidden_band(margin, order);
                ForbiddenBand {
                    order,
                    from_hz,
                    to_hz,
                }
            })
            .collect();
        let inside = modes
            .iter()
            .enumerate()
            .flat_map(|(r, m)| {
                bands.iter().filter_map(move |b| {
                    let depth = depth_inside(m.frequency_hz, (b.from_hz, b.to_hz));
                    (depth > 0.0).then_some(BandIntrusion {
                        mode: r + 1,
                        order: b.order,
                        frequency_hz: m.frequency_hz,
                        depth_hz: depth,
                    })
                })
            })
            .collect();
        OrderMarginReport { bands, inside }
    });
    DesignReport {
        mounts: design_mounts(dto, document, values),
        holds_block: d.modes.is_some(),
        modes: modes
            .iter()
            .enumerate()
            .map(|(r, m)| DesignModeReport {
                number: r + 1,
                frequency_hz: m.frequency_hz,
                energy_pct: m.energy_pct,
                dominant: m.dominant,
            })
            .collect(),
        static_deflection_mm: deflections.iter().map(|u| u.norm() / MM).collect(),
        static_deflection_vector_mm: deflections.iter().map(|u| (u / MM).into()).collect(),
        transmitted_force_total_n: forces.iter().sum(),
        transmitted_force_rms_n: forces,
        decoupling,
        order_margin,
    }
}
