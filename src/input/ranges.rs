//! The range of every number a job document holds, declared once: the validator checks
//! these ([`super::error::Checker::within`]) and the JSON Schema states them
//! (`#[schema(schema_with = …)]` on the wire fields), so that the two cannot disagree.
//!
//! The upper limits keep every computation finite in SI (a 1e308 mm link would overflow
//! when squared); they are far beyond any engine: 1 km, 1000 t, 1e6 rpm.

use utoipa::openapi::schema::{ArrayBuilder, ObjectBuilder, Type};
use utoipa::openapi::{RefOr, Schema};

/// An interval of admissible values; ±∞ for an open end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub lo: f64,
    /// The lower end itself is excluded.
    pub lo_open: bool,
    pub hi: f64,
    pub hi_open: bool,
}

impl Range {
    /// [lo, hi].
    pub const fn closed(lo: f64, hi: f64) -> Range {
        Range {
            lo,
            lo_open: false,
            hi,
            hi_open: false,
        }
    }

    /// (lo, hi].
    pub const fn above(lo: f64, hi: f64) -> Range {
        Range {
            lo,
            lo_open: true,
            hi,
            hi_open: false,
        }
    }

    /// [lo, hi).
    pub const fn below(lo: f64, hi: f64) -> Range {
        Range {
            lo,
            lo_open: false,
            hi,
            hi_open: true,
        }
    }

    pub fn contains(&self, v: f64) -> bool {
        let above = if self.lo_open {
            v > self.lo
        } else {
            v >= self.lo
        };
        let below = if self.hi_open {
            v < self.hi
        } else {
            v <= self.hi
        };
        v.is_finite() && above && below
    }

    /// The rule in words, e.g. "must be > 0 and <= 1000000".
    pub fn rule(&self) -> String {
        let lo = (self.lo > f64::NEG_INFINITY).then(|| {
            format!(
                "{} {}",
                if self.lo_open { ">" } else { ">=" },
                number(self.lo)
            )
        });
        let hi = (self.hi < f64::INFINITY).then(|| {
            format!(
                "{} {}",
                if self.hi_open { "<" } else { "<=" },
                number(self.hi)
            )
        });
        match (lo, hi) {
            (Some(lo), Some(hi)) => format!("must be {lo} and {hi}"),
            (Some(one), None) | (None, Some(one)) => format!("must be {one}"),
            (None, None) => "must be a finite number".into(),
        }
    }

    fn bounds(&self, b: ObjectBuilder) -> ObjectBuilder {
        let lo = (self.lo > f64::NEG_INFINITY).then_some(self.lo);
        let hi = (self.hi < f64::INFINITY).then_some(self.hi);
        let b = if self.lo_open {
            b.exclusive_minimum(lo)
        } else {
            b.minimum(lo)
        };
        if self.hi_open {
            b.exclusive_maximum(hi)
        } else {
            b.maximum(hi)
        }
    }

    /// A JSON Schema number in this range.
    pub fn number(&self) -> ObjectBuilder {
        self.bounds(ObjectBuilder::new().schema_type(Type::Number))
    }

    /// A JSON Schema integer in this range.
    pub fn integer(&self) -> ObjectBuilder {
        self.bounds(ObjectBuilder::new().schema_type(Type::Integer))
    }

    /// An array of exactly `n` numbers in this range.
    pub fn array(&self, n: usize) -> ArrayBuilder {
        ArrayBuilder::new()
            .items(self.number())
            .min_items(Some(n))
            .max_items(Some(n))
    }
}

/// A number as a message shows it: plain up to 1e6, with an exponent beyond (Rust's `{}`
/// would print 1.7e308 with 308 digits).
pub fn number(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-4..1e7).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

const KM_IN_MM: f64 = 1e6;
const UNBOUNDED: f64 = f64::INFINITY;

/// Lengths of links and radii (mm).
pub const LENGTH_MM: Range = Range::above(0.0, KM_IN_MM);
/// Lengths that may be zero (mm).
pub const SPACING_MM: Range = Range::closed(0.0, KM_IN_MM);
/// Coordinates in the engine or a link frame (mm).
pub const COORDINATE_MM: Range = Range::closed(-KM_IN_MM, KM_IN_MM);
/// Angles (°): any finite value.
pub const ANGLE_DEG: Range = Range::closed(f64::NEG_INFINITY, UNBOUNDED);
/// Bounds of a counterweight's angle as a design variable (deg): a few turns either way.
pub const PLACEMENT_ANGLE_DEG: Range = Range::closed(-3600.0, 3600.0);
/// Masses of bodies (kg).
pub const MASS_KG: Range = Range::above(0.0, 1e6);
/// Counterweight masses and their bounds (kg).
pub const COUNTERWEIGHT_KG: Range = Range::closed(0.0, 1e6);
/// Principal moments of inertia (kg·mm²).
pub const INERTIA_KG_MM2: Range = Range::above(0.0, 1e15);
/// A link's moment of inertia, which may be zero (kg·mm²).
pub const LINK_INERTIA_KG_MM2: Range = Range::closed(0.0, 1e15);
/// Products of inertia (kg·mm²).
pub const INERTIA_PRODUCT_KG_MM2: Range = Range::closed(-1e15, 1e15);
/// Mount stiffness per axis (N/mm).
pub const STIFFNESS_N_PER_MM: Range = Range::closed(0.0, 1e12);
/// Mount damping per axis (N·s/mm).
pub const DAMPING_N_S_PER_MM: Range = Range::closed(0.0, 1e12);
/// Crank speeds that may be zero, e.g. the start of a ramp (rpm).
pub const SPEED_RPM: Range = Range::closed(0.0, 1e6);
/// Crank speeds that must turn the crank (rpm).
pub const TURNING_RPM: Range = Range::above(0.0, 1e6);
/// Durations that must be positive (s).
pub const DURATION_S: Range = Range::above(0.0, UNBOUNDED);
/// Durations that may be zero (s).
pub const WAIT_S: Range = Range::closed(0.0, UNBOUNDED);
/// Revolutions of the CS profile.
pub const REVOLUTIONS: Range = Range::above(0.0, UNBOUNDED);
/// Sampling rates (Hz).
pub const RATE_HZ: Range = Range::above(0.0, UNBOUNDED);
/// Frequencies of the FRF grid (Hz).
pub const FREQUENCY_HZ: Range = Range::above(0.0, 1e6);
/// Objective weights σ1, σ2 (dimensionless).
pub const WEIGHT: Range = Range::closed(0.0, 1e6);
/// A relative solver tolerance (dimensionless).
pub const TOLERANCE: Range = Range::closed(0.0, UNBOUNDED);
/// A margin around a natural frequency (%).
pub const MARGIN_PCT: Range = Range::below(0.0, 100.0);
/// Seeds: integers every JSON client represents exactly (< 2⁵³).
pub const SEED: Range = Range::closed(0.0, 9_007_199_254_740_991.0);

macro_rules! schemas {
    ($($(#[$doc:meta])* $name:ident = $range:ident.$how:ident($($arg:expr)?);)*) => {
        $(
            $(#[$doc])*
            pub fn $name() -> RefOr<Schema> {
                $range.$how($($arg)?).into()
            }
        )*
    };
}

// The schemas the wire fields name with `schema_with`.
schemas! {
    length_mm = LENGTH_MM.number();
    spacing_mm = SPACING_MM.number();
    coordinates2_mm = COORDINATE_MM.array(2);
    coordinates3_mm = COORDINATE_MM.array(3);
    coordinate_mm = COORDINATE_MM.number();
    angles3_deg = ANGLE_DEG.array(3);
    placement_angle_deg = PLACEMENT_ANGLE_DEG.number();
    mass_kg = MASS_KG.number();
    counterweight_kg = COUNTERWEIGHT_KG.number();
    inertia_kg_mm2 = INERTIA_KG_MM2.number();
    link_inertia_kg_mm2 = LINK_INERTIA_KG_MM2.number();
    inertia_product_kg_mm2 = INERTIA_PRODUCT_KG_MM2.number();
    stiffness3_n_per_mm = STIFFNESS_N_PER_MM.array(3);
    damping3_n_s_per_mm = DAMPING_N_S_PER_MM.array(3);
    speed_rpm = SPEED_RPM.number();
    turning_rpm = TURNING_RPM.number();
    speed_range_rpm = SPEED_RPM.array(2);
    duration_s = DURATION_S.number();
    wait_s = WAIT_S.number();
    revolutions = REVOLUTIONS.number();
    rate_hz = RATE_HZ.number();
    frequency_hz = FREQUENCY_HZ.number();
    weight = WEIGHT.number();
    tolerance = TOLERANCE.number();
    margin_pct = MARGIN_PCT.number();
    seed = SEED.integer();
}

/// The integer fields, bounded by the default [`crate::domain::Limits`] where a server
/// limit applies (a server started with other limits answers for itself).
pub mod integers {
    use super::Range;
    use crate::domain::{Limits, MAX_COUNTERWEIGHTS};
    use crate::input::validate::analysis::MAX_ORDER;
    use utoipa::openapi::{RefOr, Schema};

    fn int(lo: usize, hi: usize) -> RefOr<Schema> {
        Range::closed(lo as f64, hi as f64).integer().into()
    }

    pub fn max_points() -> RefOr<Schema> {
        int(2, Limits::default().max_points)
    }
    pub fn frequency_points() -> RefOr<Schema> {
        int(
            super::MIN_FREQUENCY_POINTS,
            Limits::default().max_frequency_points,
        )
    }
    pub fn max_iters() -> RefOr<Schema> {
        int(1, Limits::default().max_iters as usize)
    }
    pub fn max_evaluations() -> RefOr<Schema> {
        int(1, Limits::default().max_evaluations as usize)
    }
    pub fn swarm_size() -> RefOr<Schema> {
        int(2, Limits::default().max_swarm)
    }
    pub fn max_order() -> RefOr<Schema> {
        int(1, MAX_ORDER as usize)
    }
    pub fn peaks() -> RefOr<Schema> {
        int(0, super::MAX_PEAKS)
    }
    pub fn mechanism() -> RefOr<Schema> {
        int(1, 2)
    }
    pub fn tradeoff_points() -> RefOr<Schema> {
        int(
            crate::domain::MIN_TRADEOFF_POINTS,
            crate::domain::MAX_TRADEOFF_POINTS,
        )
    }
    pub const COUNTERWEIGHTS: usize = MAX_COUNTERWEIGHTS;
}

/// FRF grid points at least: a peak needs a point on each side.
pub const MIN_FREQUENCY_POINTS: usize = 3;

/// Spectral peaks a response may report per component.
pub const MAX_PEAKS: usize = 100;

/// Longest counterweight name (characters).
pub const MAX_NAME_CHARS: usize = 200;

/// A name: 1–200 characters, not only spaces, tabs or line breaks (the same test in the
/// schema's pattern and in [`is_blank`], whatever the regex engine's idea of `\s`).
pub fn name() -> RefOr<Schema> {
    ObjectBuilder::new()
        .schema_type(Type::String)
        .min_length(Some(1))
        .max_length(Some(MAX_NAME_CHARS))
        .pattern(Some("[^ \t\r\n]"))
        .into()
}

/// The pattern of a job's name: no control characters (U+0000–U+001F, U+007F–U+009F; a
/// name is a column of the job store, and PostgreSQL's text holds no U+0000), and not only
/// spaces.
pub const JOB_NAME_PATTERN: &str = "^[^\\u0000-\\u001f\\u007f-\\u009f]*[^\\u0000-\\u0020\\u007f-\\u009f][^\\u0000-\\u001f\\u007f-\\u009f]*$";

/// A job's name: 1–200 characters of [`JOB_NAME_PATTERN`], as [`job_name_problem`] checks.
pub fn job_name() -> RefOr<Schema> {
    ObjectBuilder::new()
        .schema_type(Type::String)
        .min_length(Some(1))
        .max_length(Some(MAX_NAME_CHARS))
        .pattern(Some(JOB_NAME_PATTERN))
        .into()
}

/// What is wrong with a job's name (or a search for one), if anything.
pub fn job_name_problem(name: &str) -> Option<String> {
    if name.chars().any(char::is_control) {
        Some("must not contain control characters (tabs, line breaks, U+0000, …)".into())
    } else if name.chars().all(|c| c == ' ') {
        Some("must not be empty or only spaces".into())
    } else if name.chars().count() > MAX_NAME_CHARS {
        Some(format!("must be at most {MAX_NAME_CHARS} characters"))
    } else {
        None
    }
}

/// Whether a name holds nothing but spaces, tabs and line breaks.
pub fn is_blank(name: &str) -> bool {
    name.chars().all(|c| matches!(c, ' ' | '\t' | '\r' | '\n'))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blank_names_are_spaces_tabs_and_line_breaks_only() {
        assert!(is_blank("") && is_blank(" \t\r\n"));
        assert!(!is_blank(" m1 ") && !is_blank("\u{a0}"));
    }

    #[test]
    fn ends_are_open_or_closed_as_declared() {
        assert!(!LENGTH_MM.contains(0.0) && LENGTH_MM.contains(1e6) && !LENGTH_MM.contains(1.1e6));
        assert!(MARGIN_PCT.contains(0.0) && !MARGIN_PCT.contains(100.0));
        assert!(!ANGLE_DEG.contains(f64::NAN) && ANGLE_DEG.contains(-1e300));
        assert_eq!(LENGTH_MM.rule(), "must be > 0 and <= 1000000");
        assert_eq!(STIFFNESS_N_PER_MM.rule(), "must be >= 0 and <= 1e12");
        assert_eq!(number(1.7e308), "1.7e308");
        assert_eq!(number(5e-324), "5e-324");
        assert_eq!(number(-2.5), "-2.5");
        assert_eq!(DURATION_S.rule(), "must be > 0");
        assert_eq!(ANGLE_DEG.rule(), "must be a finite number");
    }

    #[test]
    fn the_schema_states_the_same_bounds() {
        let v = serde_json::to_value(LENGTH_MM.number().build()).unwrap();
        assert_eq!(v["exclusiveMinimum"], 0.0);
        assert_eq!(v["maximum"], 1e6);
        let a = serde_json::to_value(COORDINATE_MM.array(3).build()).unwrap();
        assert_eq!(
            (a["minItems"].clone(), a["maxItems"].clone()),
            (3.into(), 3.into())
        );
        assert_eq!(a["items"]["minimum"], -1e6);
        let open = serde_json::to_value(ANGLE_DEG.number().build()).unwrap();
        assert!(open.get("minimum").is_none() && open.get("maximum").is_none());
    }
}
