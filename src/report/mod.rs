//! The result document: its types, declared once with `Serialize`,
//! `Deserialize` and `ToSchema`, and the one place where outcomes become it. `dcr run`
//! prints it, `GET /v1/jobs/{id}/result` returns it, the plots read it and the OpenAPI
//! document describes it. This layer converts units (N·m → N·mm, m/s → mm/s, rad/s →
//! rpm, magnitudes → dB), names things and decimates traces; the kernels do none of it.
//!
//! Units are those of the paper's tables: forces in N, moments in N·mm, velocities in
//! mm/s, time in s, frequencies in Hz, crank speeds in rpm, mobility in dB re 1 (m/s)/N.

pub mod balance;
pub mod decimate;
pub mod mounts;
pub mod trade;
pub mod tradeoff;
pub mod vibration;
pub mod wrench;

pub use balance::{
    BalanceSection, Comparison, CounterweightBounds, ObjectiveReport, SolverSection,
};
pub use decimate::Extrema;
pub use mounts::MountsSection;
pub use vibration::*;
pub use wrench::{Components, RmsRow, Traces, WrenchExtrema, rms_table};

use crate::domain::{JobKind, PerProfile};
use crate::mechanism::Evaluations;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// (before − after)/before·100: positive where the value fell, negative where it rose.
/// None when `before` is rounding noise of an exact zero (at most 1e-12 of `scale`, the
/// largest value of its group), where a percentage means nothing.
pub fn reduction_pct(before: f64, after: f64, scale: f64) -> Option<f64> {
    (before > 1e-12 * scale).then(|| (before - after) / before * 100.0)
}

/// A value per axis of the engine frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Xyz<T> {
    pub x: T,
    pub y: T,
    pub z: T,
}

impl<T> Xyz<T> {
    pub fn from_array([x, y, z]: [T; 3]) -> Xyz<T> {
        Xyz { x, y, z }
    }

    pub fn map<U>(self, f: impl Fn(T) -> U) -> Xyz<U> {
        Xyz {
            x: f(self.x),
            y: f(self.y),
            z: f(self.z),
        }
    }
}

/// Sampling facts of one evaluation profile: what its RMS values average over.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ProfileInfo {
    pub samples: usize,
    pub duration_s: f64,
    pub sample_rate_hz: f64,
}

impl ProfileInfo {
    pub fn of(eval: &crate::mechanism::ProfileEvaluation) -> ProfileInfo {
        let d = &eval.decomposition;
        ProfileInfo {
            samples: d.samples(),
            duration_s: eval.profile.duration(),
            sample_rate_hz: d.sample_rate(),
        }
    }
}

/// A counterweight's mass in the `balanced` columns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct CounterweightMass {
    pub name: String,
    pub mass_kg: f64,
}

/// What `dcr run` prints and `GET /v1/jobs/{id}/result` returns. Sections a kind does
/// not produce (or an analysis switched off) are absent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ResultDocument {
    pub kind: JobKind,
    /// The masses the `balanced` columns use: given (`analyze`) or optimised (`balance`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub counterweights: Option<Vec<CounterweightMass>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub profiles: Option<PerProfile<ProfileInfo>>,
    /// Table 4: RMS of the shaking forces (N) and moments (N·mm), unbalanced and balanced.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub rms: Option<PerProfile<Components<RmsRow>>>,
    /// Figs. 3–4: the shaking wrench over each profile, decimated to `max_points`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub traces: Option<PerProfile<Traces>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub balance: Option<BalanceSection>,
    /// With `balance.compare`: Table 3 and both optimisations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub comparison: Option<Comparison>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub modal: Option<ModalSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub frf: Option<FrfSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub critical_speeds: Option<CriticalSpeedsSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub response: Option<ResponseSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub verification: Option<VerificationSection>,
    /// The same verification on the unbalanced excitation, whose velocities are not
    /// rounding noise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub verification_unbalanced: Option<VerificationSection>,
    /// `balance`: per evaluation profile, which of RMS |F| and |T| the optimum raised.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub trade: Option<PerProfile<trade::Trade>>,
    /// `tradeoff`: the force–moment front.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub tradeoff: Option<tradeoff::TradeoffSection>,
    /// `kind: "mounts"`: the design variables, the objective and both designs; the
    /// vibration sections beside it are those of the optimised design.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub mounts: Option<MountsSection>,
}

impl ResultDocument {
    /// The document as compact JSON, written into a buffer of `capacity` bytes (the job's
    /// estimate of its result): grown by doubling instead, a 300 KB document was copied
    /// about twenty times over.
    pub fn to_json(&self, capacity: u64) -> serde_json::Result<String> {
        let capacity = usize::try_from(capacity).unwrap_or(usize::MAX).min(1 << 30);
        let mut out = Vec::with_capacity(capacity);
        serde_json::to_writer(&mut out, self)?;
        Ok(String::from_utf8(out).expect("serde_json writes UTF-8"))
    }

    /// The engine sections every balance and analyze result has: the masses, the
    /// profiles' sampling, Table 4 and the traces, with `masses` as the balanced case.
    pub fn engine(
        kind: JobKind,
        job: &crate::domain::Job,
        evals: &Evaluations,
        masses: &[f64],
    ) -> ResultDocument {
        ResultDocument::engine_at(kind, job, evals, masses, masses)
    }

    /// [`ResultDocument::engine`] for a design whose column coefficients differ from its
    /// masses (free placements): the masses are listed, the tables and traces are
    /// evaluated at `coefficients`.
    pub fn engine_at(
        kind: JobKind,
        job: &crate::domain::Job,
        evals: &Evaluations,
        masses: &[f64],
        coefficients: &[f64],
    ) -> ResultDocument {
        ResultDocument {
            kind,
            counterweights: Some(
                job.counterweights
                    .iter()
                    .zip(masses)
                    .map(|(c, m)| CounterweightMass {
                        name: c.name.clone(),
                        mass_kg: *m,
                    })
                    .collect(),
            ),
            profiles: Some(evals.map(ProfileInfo::of)),
            rms: Some(evals.map(|e| rms_table(&e.unbalanced(), &e.rms(coefficients)))),
            traces: job.traces.then(|| {
                evals.map(|e| wrench::traces(e, coefficients, job.max_points, job.trace_extrema))
            }),
            ..ResultDocument::empty(kind)
        }
    }

    /// A document of `kind` with no section yet.
    pub fn empty(kind: JobKind) -> ResultDocument {
        ResultDocument {
            kind,
            counterweights: None,
            profiles: None,
            rms: None,
            traces: None,
            balance: None,
            comparison: None,
            modal: None,
            frf: None,
            critical_speeds: None,
            response: None,
            verification: None,
            verification_unbalanced: None,
            trade: None,
            tradeoff: None,
            mounts: None,
        }
    }

    /// This document with the vibration sections filled in.
    pub fn with_vibration(self, v: VibrationSections) -> ResultDocument {
        ResultDocument {
            modal: v.modal,
            frf: v.frf,
            critical_speeds: v.critical_speeds,
            response: v.response,
            verification: v.verification,
            verification_unbalanced: v.verification_unbalanced,
            ..self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reduction_is_signed_and_a_zero_baseline_gives_none() {
        assert_eq!(reduction_pct(10.0, 2.0, 10.0), Some(80.0));
        assert_eq!(reduction_pct(10.0, 15.0, 10.0), Some(-50.0));
        assert_eq!(reduction_pct(0.0, 2.0, 10.0), None);
        // Rounding noise of an exact zero, against its group's scale.
        assert_eq!(reduction_pct(1e-13, 1e-14, 1.0), None);
        assert_eq!(reduction_pct(1e-11, 1e-12, 1.0).map(f64::round), Some(90.0));
    }
}
