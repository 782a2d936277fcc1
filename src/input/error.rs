//! Validation errors: every violated rule, each with the JSON pointer of its field.

use serde::{Deserialize, Serialize};
use std::fmt;
use utoipa::ToSchema;

/// One violated rule on one field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Violation {
    /// RFC 6901 JSON pointer into the job document, e.g. `/mechanism/crank_mm`.
    pub pointer: String,
    /// The rule, with the offending value where it helps.
    pub message: String,
    /// For a rule between several fields, which one; None for a rule on the field alone
    /// (those the document's JSON Schema states too).
    pub rule: Option<Rule>,
}

/// The rules that relate several fields of a document, which its JSON Schema cannot
/// state. Stable names: clients and tests tell violations apart by them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Rule {
    /// The four-bar must be a Grashof crank-rocker: crank + any link < the other two.
    Grashof,
    /// The coupler joint lies on the rocker arm: rocker_joint_mm ≤ rocker_mm.
    CouplerJointOnRocker,
    /// A counterweight on the rocker sits on its arm: radius_mm ≤ rocker_mm.
    CounterweightOnRocker,
    /// min ≤ initial ≤ max of a bounded design variable.
    BoundsOrder,
    /// Counterweight names are unique.
    UniqueNames,
    /// force_weight + moment_weight > 0.
    WeightsNotBothZero,
    /// The profiles and time responses together stay within the server's sample cap.
    SampleCap,
    /// Each evaluation profile spans at least 2 samples at sample_rate_hz.
    ProfileSamples,
    /// An interval's end lies after its start (f_max_hz > f_min_hz, rpm_range).
    IntervalOrder,
    /// The spectra's steady window fits in the response profile.
    SteadyWindow,
    /// The block's mass matrix is positive definite (inertia products within bounds).
    MassMatrix,
    /// The mounts hold the block in all six degrees of freedom.
    MountsHoldBlock,
    /// A `balance` job needs a counterweight to optimise.
    CounterweightsRequired,
    /// A value stays finite once converted to SI units.
    SiOverflow,
    /// A placement variable's bounds come in pairs: radius_min_mm with radius_max_mm,
    /// angle_min_deg with angle_max_deg.
    PlacementBoundsPaired,
    /// A counterweight's angle range spans at most 360°: angle_max_deg − angle_min_deg ≤ 360.
    AngleSpan,
    /// A `mounts` job needs a `mounts_design` section.
    MountsDesignRequired,
    /// A design pointer addresses a listed numeric field of an existing mount.
    DesignPointer,
    /// A design variable's bounds (and its ties' scaled bounds) lie within its field's range.
    DesignRange,
    /// A field is set by one variable or tie only.
    DuplicatePointer,
    /// A variable is not tied to itself.
    TieToSelf,
    /// Ties do not lead from a variable back to itself.
    TieCycle,
    /// A tie joins fields of one kind and unit.
    TieUnits,
    /// A design objective has at least one term.
    TermsRequired,
    /// A frequency window names its mode by exactly one of `dof` and `mode`.
    WindowTarget,
    /// Measured frequencies are in ascending order.
    Ascending,
    /// The result document, estimated from the fields that size it, stays within the
    /// server's result cap.
    ResultSizeCap,
    /// The run's memory, estimated from the fields that size it, fits the server's memory
    /// budget.
    MemoryBudget,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let at = if self.pointer.is_empty() {
            "(document)"
        } else {
            &self.pointer
        };
        write!(f, "{at}: {}", self.message)
    }
}

/// All violations of one document, reported together.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct ValidationError {
    pub violations: Vec<Violation>,
}

impl ValidationError {
    pub fn single(pointer: impl Into<String>, message: impl Into<String>) -> Self {
        ValidationError {
            violations: vec![Violation {
                pointer: pointer.into(),
                message: message.into(),
                rule: None,
            }],
        }
    }
}

impl fmt::Display for ValidationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "invalid job document ({} violation{}):",
            self.violations.len(),
            if self.violations.len() == 1 { "" } else { "s" }
        )?;
        for v in &self.violations {
            writeln!(f, "  {v}")?;
        }
        Ok(())
    }
}

/// Collects violations while a document is checked, so that all are reported at once.
#[derive(Debug, Default)]
pub(crate) struct Checker {
    violations: Vec<Violation>,
}

impl Checker {
    /// A rule on one field alone.
    pub fn fail(&mut self, pointer: impl Into<String>, message: impl Into<String>) {
        self.violations.push(Violation {
            pointer: pointer.into(),
            message: message.into(),
            rule: None,
        });
    }

    /// A rule between several fields.
    pub fn cross(&mut self, rule: Rule, pointer: impl Into<String>, message: impl Into<String>) {
        self.violations.push(Violation {
            pointer: pointer.into(),
            message: message.into(),
            rule: Some(rule),
        });
    }

    /// Violations found by another check (e.g. of the assembled block), appended.
    pub fn extend(&mut self, other: ValidationError) {
        self.violations.extend(other.violations);
    }

    /// A number within its range ([`super::ranges`]); returns whether it was, so that
    /// dependent rules can be skipped.
    pub fn within(&mut self, pointer: &str, value: f64, range: &super::ranges::Range) -> bool {
        if range.contains(value) {
            true
        } else {
            let shown = super::ranges::number(value);
            self.fail(pointer, format!("{}, got {shown}", range.rule()));
            false
        }
    }

    /// The value of a name of a closed set, or a violation naming `what` and the names
    /// `options` has (and then `fallback`, so that checking goes on).
    pub fn choice<T: Clone + serde::Serialize>(
        &mut self,
        pointer: &str,
        value: &super::de::Choice<T>,
        what: &str,
        options: &[T],
        fallback: T,
    ) -> T {
        match value {
            super::de::Choice::Known(t) => t.clone(),
            super::de::Choice::Unknown(name) => {
                let names: Vec<String> = options
                    .iter()
                    .filter_map(|o| serde_json::to_value(o).ok()?.as_str().map(String::from))
                    .collect();
                self.fail(
                    pointer,
                    format!(
                        "unknown {what} '{name}': must be one of {}",
                        names.join(", ")
                    ),
                );
                fallback
            }
        }
    }

    /// Every item of an array within `range`, each named by its index.
    pub fn within_all(
        &mut self,
        pointer: &str,
        values: &[f64],
        range: &super::ranges::Range,
    ) -> bool {
        let mut ok = true;
        for (i, v) in values.iter().enumerate() {
            ok &= self.within(&format!("{pointer}/{i}"), *v, range);
        }
        ok
    }

    pub fn is_clean(&self) -> bool {
        self.violations.is_empty()
    }

    pub fn finish<T>(self, value: impl FnOnce() -> T) -> Result<T, ValidationError> {
        if self.violations.is_empty() {
            Ok(value())
        } else {
            Err(ValidationError {
                violations: self.violations,
            })
        }
    }
}
