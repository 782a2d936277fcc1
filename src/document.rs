//! Job documents from JSON text: preset resolution by JSON merge patch (RFC 7396),
//! typed deserialisation with the failing field's path, then validation.

use crate::model::{Job, JobDocument, Limits, ValidationError};
use crate::presets;
use serde_json::Value;

/// Parse, resolve the preset, deserialise and validate one job document, including the
/// block on its mounts when an analysis needs it.
pub fn parse_job(text: &str, limits: &Limits) -> Result<Job, ValidationError> {
    let job = resolve(text)?.validate(limits)?;
    if job.analysis.needs_block() {
        crate::vibration::System::assemble(&job.block).map_err(block_violation)?;
    }
    Ok(job)
}

/// Names the engine field a rejected block points at.
fn block_violation(e: crate::vibration::VibrationError) -> ValidationError {
    use crate::vibration::VibrationError as V;
    let pointer = match e {
        V::NoMounts | V::RigidBodyModeFree { .. } | V::IndefiniteStiffness { .. } => {
            "/engine/mounts"
        }
        V::MassNotPositiveDefinite { .. } => "/engine/inertia_kg_mm2",
        _ => "/engine",
    };
    ValidationError::single(pointer, e.to_string())
}

/// Parse and resolve the preset, without the semantic checks.
pub fn resolve(text: &str) -> Result<JobDocument, ValidationError> {
    let value: Value = serde_json::from_str(text)
        .map_err(|e| ValidationError::single("", format!("malformed JSON: {e}")))?;
    resolve_value(value)
}

/// A document with `"preset": NAME` is the preset with the rest of the document merged
/// over it as a JSON merge patch: objects merge key by key, `null` removes a key, any
/// other value (arrays included) replaces.
pub fn resolve_value(mut value: Value) -> Result<JobDocument, ValidationError> {
    let Some(object) = value.as_object_mut() else {
        return Err(ValidationError::single(
            "",
            "a job document must be a JSON object",
        ));
    };
    let merged = match object.remove("preset") {
        None | Some(Value::Null) => value,
        Some(Value::String(name)) => {
            let text = presets::preset(&name).ok_or_else(|| {
                ValidationError::single(
                    "/preset",
                    format!(
                        "unknown preset '{name}'; known presets: {}",
                        presets::NAMES.join(", ")
                    ),
                )
            })?;
            let mut base: Value =
                serde_json::from_str(text).expect("embedded presets are valid JSON");
            merge_patch(&mut base, value);
            base
        }
        Some(_) => {
            return Err(ValidationError::single(
                "/preset",
                "must be a preset name (string)",
            ));
        }
    };
    serde_path_to_error::deserialize(merged)
        .map_err(|e| ValidationError::single(json_pointer(e.path()), e.inner().to_string()))
}

/// RFC 7396 JSON merge patch.
pub fn merge_patch(target: &mut Value, patch: Value) {
    match patch {
        Value::Object(fields) => {
            if !target.is_object() {
                *target = Value::Object(Default::default());
            }
            let map = target.as_object_mut().expect("made an object above");
            for (key, value) in fields {
                if value.is_null() {
                    map.remove(&key);
                } else {
                    merge_patch(map.entry(key).or_insert(Value::Null), value);
                }
            }
        }
        other => *target = other,
    }
}

fn json_pointer(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut out = String::new();
    for segment in path.iter() {
        match segment {
            Segment::Seq { index } => out.push_str(&format!("/{index}")),
            Segment::Map { key } => {
                out.push_str(&format!("/{}", key.replace('~', "~0").replace('/', "~1")))
            }
            Segment::Enum { variant } => out.push_str(&format!("/{variant}")),
            Segment::Unknown => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn merge_patch_follows_rfc7396() {
        let mut target = json!({"a": {"b": 1, "c": 2}, "d": [1, 2]});
        merge_patch(&mut target, json!({"a": {"b": null, "e": 3}, "d": [9]}));
        assert_eq!(target, json!({"a": {"c": 2, "e": 3}, "d": [9]}));
    }
}
