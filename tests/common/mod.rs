//! Shared helpers for the integration tests.
#![allow(dead_code)]

use dcr::model::{Job, Limits};
use serde_json::{Value, json};

/// The paper preset merged with `patch`, validated.
pub fn preset_job(patch: Value) -> Job {
    let mut doc = json!({"preset": "paper"});
    dcr::document::merge_patch(&mut doc, patch);
    dcr::document::parse_job(&doc.to_string(), &Limits::default()).expect("valid job")
}

/// Relative difference against a scale that is never zero.
pub fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(f64::MIN_POSITIVE)
}
