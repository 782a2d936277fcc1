//! The shaking wrench in the paper's units: Table 4 (RMS per component, unbalanced and
//! balanced) and the decimated traces of Figs. 3–4. Forces in N, moments in N·mm.

use super::decimate::{Extrema, decimation, extrema};
use super::reduction_pct;
use crate::domain::Component;
use crate::mechanism::{ProfileEvaluation, RmsValues};
use crate::units::NMM_PER_NM;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// One value per row of the wrench tables: the components Fx, Fy, Fz (N) and Tx, Ty, Tz
/// (N·mm) in the engine frame, and the norms F = |F| and T = |T|.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize, ToSchema)]
#[allow(non_snake_case)]
pub struct Components<T> {
    pub F: T,
    pub Fx: T,
    pub Fy: T,
    pub Fz: T,
    pub T: T,
    pub Tx: T,
    pub Ty: T,
    pub Tz: T,
}

impl<T> Components<T> {
    /// Builds the table row by row.
    pub fn from_fn(mut f: impl FnMut(Component) -> T) -> Components<T> {
        Components {
            F: f(Component::F),
            Fx: f(Component::Fx),
            Fy: f(Component::Fy),
            Fz: f(Component::Fz),
            T: f(Component::T),
            Tx: f(Component::Tx),
            Ty: f(Component::Ty),
            Tz: f(Component::Tz),
        }
    }

    pub fn get(&self, c: Component) -> &T {
        match c {
            Component::F => &self.F,
            Component::Fx => &self.Fx,
            Component::Fy => &self.Fy,
            Component::Fz => &self.Fz,
            Component::T => &self.T,
            Component::Tx => &self.Tx,
            Component::Ty => &self.Ty,
            Component::Tz => &self.Tz,
        }
    }
}

/// One row of Table 4 (N or N·mm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct RmsRow {
    pub unbalanced: f64,
    pub balanced: f64,
    /// (unbalanced − balanced)/unbalanced·100, signed: negative where the balanced value
    /// rose. Null where the unbalanced value is zero within rounding (below 1e-12 of its
    /// group's norm, e.g. Fz of an untilted engine): there a percentage means nothing.
    pub reduction_pct: Option<f64>,
}

/// A value in report units: moments from N·m to N·mm.
pub fn in_report_units(component: Component, value: f64) -> f64 {
    if component.is_moment() {
        value * NMM_PER_NM
    } else {
        value
    }
}

/// A two-column table in report units: `row(before, after, change %)` per component,
/// the percentage relative to `before` (None where `before` is zero within its group).
pub fn paired_rows<T>(
    before: &RmsValues,
    after: &RmsValues,
    row: impl Fn(f64, f64, Option<f64>) -> T,
) -> Components<T> {
    let unit = |v: &RmsValues, c: Component| in_report_units(c, v[c.index()]);
    Components::from_fn(|c| {
        let (u, b) = (unit(before, c), unit(after, c));
        let scale = unit(before, c.norm());
        row(u, b, reduction_pct(u, b, scale))
    })
}

/// Table 4 of one profile from its SI RMS values.
pub fn rms_table(unbalanced: &RmsValues, balanced: &RmsValues) -> Components<RmsRow> {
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

/// The shaking wrench of one profile, decimated (Figs. 3–4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Traces {
    pub time_s: Vec<f64>,
    pub unbalanced: Components<Vec<f64>>,
    pub balanced: Components<Vec<f64>>,
    /// With `trace_extrema`: every series decimated by its extremes, at its own times.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub extrema: Option<WrenchExtrema>,
}

/// Per case and row, the series' least and greatest samples per bucket (see `extrema`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct WrenchExtrema {
    pub unbalanced: Components<Extrema>,
    pub balanced: Components<Extrema>,
}

/// The eight rows at the picked samples for masses μ, in report units.
fn series(eval: &ProfileEvaluation, masses: &[f64], picks: &[usize]) -> Components<Vec<f64>> {
    let [fx, fy, fz, mut tx, mut ty, mut tz] = eval.decomposition.wrench_at(masses, picks);
    for t in [&mut tx, &mut ty, &mut tz] {
        t.iter_mut().for_each(|v| *v *= NMM_PER_NM);
    }
    let norm = |a: &[f64], b: &[f64], c: &[f64]| -> Vec<f64> {
        (0..a.len())
            .map(|i| (a[i] * a[i] + b[i] * b[i] + c[i] * c[i]).sqrt())
            .collect()
    };
    let f_norm = norm(&fx, &fy, &fz);
    let t_norm = norm(&tx, &ty, &tz);
    let mut rows = [fx, fy, fz, tx, ty, tz, f_norm, t_norm].map(Some);
    Components::from_fn(|c| rows[c.index()].take().expect("each row once"))
}

pub fn traces(
    eval: &ProfileEvaluation,
    masses: &[f64],
    max_points: usize,
    with_extrema: bool,
) -> Traces {
    let d = &eval.decomposition;
    let picks: Vec<usize> = decimation(d.samples(), max_points).collect();
    let zero = vec![0.0; masses.len()];
    let time = |k: usize| k as f64 / d.sample_rate();
    let extrema = with_extrema.then(|| {
        let every: Vec<usize> = (0..d.samples()).collect();
        let of = |masses: &[f64]| {
            let full = series(eval, masses, &every);
            Components::from_fn(|c| extrema(full.get(c), max_points, time))
        };
        WrenchExtrema {
            unbalanced: of(&zero),
            balanced: of(masses),
        }
    });
    Traces {
        time_s: picks.iter().map(|&k| time(k)).collect(),
        unbalanced: series(eval, &zero, &picks),
        balanced: series(eval, masses, &picks),
        extrema,
    }
}
