//! Validation errors: every violated rule, each with the JSON pointer of its field.

use serde::Serialize;
use std::fmt;

/// One violated rule on one field.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Violation {
    /// RFC 6901 JSON pointer into the job document, e.g. `/mechanism/crank_mm`.
    pub pointer: String,
    /// The rule, with the offending value where it helps.
    pub message: String,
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
    pub fn fail(&mut self, pointer: impl Into<String>, message: impl Into<String>) {
        self.violations.push(Violation {
            pointer: pointer.into(),
            message: message.into(),
        });
    }

    /// Finite; returns whether it was, so dependent rules can be skipped.
    pub fn finite(&mut self, pointer: &str, value: f64) -> bool {
        if value.is_finite() {
            true
        } else {
            self.fail(pointer, format!("must be a finite number, got {value}"));
            false
        }
    }

    pub fn finite_all(&mut self, pointer: &str, values: &[f64]) -> bool {
        let mut ok = true;
        for (i, v) in values.iter().enumerate() {
            ok &= self.finite(&format!("{pointer}/{i}"), *v);
        }
        ok
    }

    pub fn positive(&mut self, pointer: &str, value: f64) -> bool {
        if !self.finite(pointer, value) {
            return false;
        }
        if value > 0.0 {
            true
        } else {
            self.fail(pointer, format!("must be > 0, got {value}"));
            false
        }
    }

    pub fn non_negative(&mut self, pointer: &str, value: f64) -> bool {
        if !self.finite(pointer, value) {
            return false;
        }
        if value >= 0.0 {
            true
        } else {
            self.fail(pointer, format!("must be >= 0, got {value}"));
            false
        }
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
