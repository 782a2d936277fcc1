//! From the posted JSON to a [`JobDocument`]: preset resolution by JSON merge patch
//! (RFC 7396), typed deserialisation with the failing field's path.

use super::error::{ValidationError, Violation};
use super::presets;
use super::wire::JobDocument;
use serde_json::Value;

/// JSON text as a value; a syntax error, or a key repeated within one object, is a
/// violation of the whole document.
pub fn parse_json(text: &str) -> Result<Value, ValidationError> {
    parse_unique(text).map_err(|e| ValidationError::single("", format!("malformed JSON: {e}")))
}

/// JSON text as a value, refusing a key repeated within one object (RFC 8259 leaves its
/// meaning open; serde_json would keep the last silently). The error names the key and
/// where its repeat is.
pub fn parse_unique(text: &str) -> Result<Value, serde_json::Error> {
    serde_json::from_str::<Unique>(text).map(|u| u.0)
}

/// A JSON value whose objects have unique keys.
struct Unique(Value);

impl<'de> serde::Deserialize<'de> for Unique {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Unique, D::Error> {
        d.deserialize_any(UniqueVisitor).map(Unique)
    }
}

struct UniqueVisitor;

impl<'de> serde::de::Visitor<'de> for UniqueVisitor {
    type Value = Value;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }

    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
        Ok(serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number))
    }

    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_string()))
    }

    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }

    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_some<D: serde::Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        d.deserialize_any(UniqueVisitor)
    }

    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut items = Vec::new();
        while let Some(Unique(v)) = seq.next_element()? {
            items.push(v);
        }
        Ok(Value::Array(items))
    }

    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut object = serde_json::Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if object.contains_key(&key) {
                return Err(serde::de::Error::custom(format!(
                    "duplicate key \"{key}\" in an object"
                )));
            }
            let Unique(value) = map.next_value()?;
            object.insert(key, value);
        }
        Ok(Value::Object(object))
    }
}

/// A document with `"preset": NAME` is the preset with the rest of the document merged
/// over it as a JSON merge patch: objects merge key by key, any other value (arrays
/// included) replaces. **Decision:** `null` is rejected rather than deleting a key (RFC
/// 7396): deleting a preset value only ever yields a default or a missing field, and a
/// null where a number belongs is far more often a client bug.
pub fn resolve(mut value: Value) -> Result<JobDocument, ValidationError> {
    let mut nulls = Vec::new();
    find_nulls(&value, &mut String::new(), &mut nulls);
    if !nulls.is_empty() {
        return Err(ValidationError {
            violations: nulls
                .into_iter()
                .map(|pointer| Violation {
                    pointer,
                    message: "null is not allowed: omit the field to keep the preset's or the default value".into(),
                    rule: None,
                })
                .collect(),
        });
    }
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
            let mut base = preset_value(&name, text);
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
    let mut merged = merged;
    whole_numbers_as_integers(&mut merged);
    serde_path_to_error::deserialize(merged)
        .map_err(|e| ValidationError::single(json_pointer(e.path()), e.inner().to_string()))
}

/// JSON Schema counts 13.0 as an integer; serde does not. Every whole number written with
/// a fraction becomes an integer (a float field reads it back exactly). Negative zero
/// stays a float, as do magnitudes beyond 2⁵³ where a float is no longer exact.
fn whole_numbers_as_integers(value: &mut Value) {
    match value {
        Value::Number(n) if n.is_f64() => {
            let x = n.as_f64().expect("an f64 number");
            let exact = x.fract() == 0.0 && x.abs() <= 9_007_199_254_740_992.0;
            if exact && !(x == 0.0 && x.is_sign_negative()) {
                *value = Value::from(x as i64);
            }
        }
        Value::Array(items) => items.iter_mut().for_each(whole_numbers_as_integers),
        Value::Object(map) => map.values_mut().for_each(whole_numbers_as_integers),
        _ => {}
    }
}

fn find_nulls(value: &Value, at: &mut String, out: &mut Vec<String>) {
    let len = at.len();
    match value {
        Value::Null => out.push(at.clone()),
        Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                at.push_str(&format!("/{i}"));
                find_nulls(v, at, out);
                at.truncate(len);
            }
        }
        Value::Object(map) => {
            for (k, v) in map {
                at.push('/');
                at.push_str(&k.replace('~', "~0").replace('/', "~1"));
                find_nulls(v, at, out);
                at.truncate(len);
            }
        }
        _ => {}
    }
}

/// A preset's parsed document, parsed once per process.
fn preset_value(name: &str, text: &str) -> Value {
    static PAPER: std::sync::OnceLock<Value> = std::sync::OnceLock::new();
    let parse = || serde_json::from_str(text).expect("embedded presets are valid JSON");
    match name {
        "paper" => PAPER.get_or_init(parse).clone(),
        _ => parse(),
    }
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
    fn whole_numbers_read_as_integers_and_others_stay() {
        let mut v = json!({"a": 13.0, "b": [2.5, -0.0, 1e300, -4.0], "c": 7});
        whole_numbers_as_integers(&mut v);
        assert_eq!(v, json!({"a": 13, "b": [2.5, -0.0, 1e300, -4], "c": 7}));
        assert!(v["b"][1].is_f64() && v["b"][2].is_f64());
    }

    #[test]
    fn merge_patch_follows_rfc7396() {
        let mut target = json!({"a": {"b": 1, "c": 2}, "d": [1, 2]});
        merge_patch(&mut target, json!({"a": {"b": null, "e": 3}, "d": [9]}));
        assert_eq!(target, json!({"a": {"c": 2, "e": 3}, "d": [9]}));
    }
}
