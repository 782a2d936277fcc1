//! The OpenAPI 3.1 document, generated from the handlers and types. The committed copy
//! is `openapi/openapi.json`; a test fails when it differs from this.
//!
//! The request body of `POST /v1/jobs` is one of two schemas derived from the one
//! [`JobDocument`] type: the complete document, or `PresetJobDocument`, which names a
//! preset and overrides any part of it. The merge is RFC 7396: objects merge key by key
//! and arrays replace whole, so the preset variant is the complete schema with nothing
//! required in the objects it reaches through objects, and array items still complete.

use super::error::{FieldError, Problem};
use super::jobs::{JobList, Validation};
use super::plots::{PlotEntry, PlotList};
use crate::input::JobDocument;
use crate::input::presets;
use crate::queue::{JobError, JobProgress, JobRecord, Status};
use std::collections::BTreeMap;
use utoipa::openapi::schema::{Object, ObjectBuilder, OneOfBuilder, Schema, Type};
use utoipa::openapi::{RefOr, security};
use utoipa::{Modify, OpenApi, PartialSchema, ToSchema};

/// A job document as posted: complete, or a preset with overrides.
pub struct JobRequest;

impl PartialSchema for JobRequest {
    fn schema() -> RefOr<Schema> {
        OneOfBuilder::new()
            .item(RefOr::Ref(utoipa::openapi::Ref::from_schema_name(
                PRESET_DOCUMENT,
            )))
            .item(RefOr::Ref(utoipa::openapi::Ref::from_schema_name(
                JobDocument::name(),
            )))
            .description(Some(
                "A job document: the complete model, or `\"preset\": \"paper\"` with any \
                 fields overriding the preset (JSON merge: objects merge key by key, arrays \
                 replace whole). `null` is rejected anywhere: omit a field instead. Rules \
                 between fields (a Grashof linkage, min ≤ initial ≤ max, the sample cap, …) \
                 are checked by the server and answered with 422 naming the field and the rule.",
            ))
            .into()
    }
}

impl ToSchema for JobRequest {}

const PRESET_DOCUMENT: &str = "PresetJobDocument";
const PARTIAL: &str = "Partial";

/// Adds `PresetJobDocument` and the `Partial…` schemas it reaches.
struct PresetDocument;

impl Modify for PresetDocument {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        let mut partial = BTreeMap::new();
        partial_of(&JobDocument::name(), &components.schemas, &mut partial);
        let root = partial
            .remove(&format!("{PARTIAL}{}", JobDocument::name()))
            .expect("the job document is an object schema");
        let RefOr::T(Schema::Object(mut root)) = root else {
            unreachable!("partial_of only makes objects");
        };
        // A section no preset has (the settings of a kind of its own, such as
        // `mounts_design`) is given whole: nothing of it comes from the preset.
        let original = match components.schemas.get(JobDocument::name().as_ref()) {
            Some(RefOr::T(Schema::Object(o))) => o.properties.clone(),
            _ => Default::default(),
        };
        for (key, schema) in root.properties.iter_mut() {
            let in_a_preset = presets::NAMES.iter().any(|name| {
                presets::preset(name)
                    .and_then(|text| serde_json::from_str::<serde_json::Value>(text).ok())
                    .is_some_and(|v| v.get(key.as_str()).is_some())
            });
            if !in_a_preset && let Some(whole) = original.get(key) {
                *schema = whole.clone();
            }
        }
        root.properties.insert(
            "preset".into(),
            ObjectBuilder::new()
                .schema_type(Type::String)
                .enum_values(Some(presets::NAMES.to_vec()))
                .description(Some("The built-in preset every other field overrides"))
                .into(),
        );
        root.required = vec!["preset".into()];
        root.description = Some(
            "A preset with overrides: every field is optional and replaces the preset's \
             (objects merge key by key, arrays replace whole)."
                .into(),
        );
        components
            .schemas
            .insert(PRESET_DOCUMENT.into(), RefOr::T(Schema::Object(root)));
        // A partial variant equal to its original is not needed: references use the
        // original (see partial_name).
        partial.retain(|name, schema| {
            components.schemas.get(name.trim_start_matches(PARTIAL)) != Some(&*schema)
        });
        components.schemas.extend(partial);
    }
}

/// The partial variant of component `name` (and of every object component it reaches
/// through object properties) into `out`, under `Partial{name}`.
fn partial_of(
    name: &str,
    all: &BTreeMap<String, RefOr<Schema>>,
    out: &mut BTreeMap<String, RefOr<Schema>>,
) {
    let key = format!("{PARTIAL}{name}");
    if out.contains_key(&key) {
        return;
    }
    let Some(RefOr::T(schema)) = all.get(name) else {
        return;
    };
    // Reserve the name first, so that a cycle ends.
    out.insert(key.clone(), RefOr::T(Schema::Object(Object::new())));
    let made = partial_schema(schema, all, out);
    out.insert(key, RefOr::T(made));
}

/// The name a reference to `name` takes in the partial schemas: its partial variant
/// where that differs from it, else itself.
fn partial_name(
    name: &str,
    all: &BTreeMap<String, RefOr<Schema>>,
    out: &BTreeMap<String, RefOr<Schema>>,
) -> String {
    let key = format!("{PARTIAL}{name}");
    match (out.get(&key), all.get(name)) {
        (Some(partial), Some(original)) if partial != original => key,
        _ => name.to_string(),
    }
}

/// A schema with nothing required in its objects, references to object components
/// replaced by their partial variants; array items are left complete.
fn partial_schema(
    schema: &Schema,
    all: &BTreeMap<String, RefOr<Schema>>,
    out: &mut BTreeMap<String, RefOr<Schema>>,
) -> Schema {
    match schema {
        Schema::Object(o) => {
            let mut o = o.clone();
            o.required.clear();
            for value in o.properties.values_mut() {
                *value = partial_ref(value, all, out);
            }
            Schema::Object(o)
        }
        Schema::OneOf(one) => {
            let mut one = one.clone();
            one.items = one.items.iter().map(|i| partial_ref(i, all, out)).collect();
            Schema::OneOf(one)
        }
        Schema::AnyOf(any) => {
            let mut any = any.clone();
            any.items = any.items.iter().map(|i| partial_ref(i, all, out)).collect();
            Schema::AnyOf(any)
        }
        Schema::AllOf(all_of) => {
            let mut all_of = all_of.clone();
            all_of.items = all_of
                .items
                .iter()
                .map(|i| partial_ref(i, all, out))
                .collect();
            Schema::AllOf(all_of)
        }
        other => other.clone(),
    }
}

fn partial_ref(
    item: &RefOr<Schema>,
    all: &BTreeMap<String, RefOr<Schema>>,
    out: &mut BTreeMap<String, RefOr<Schema>>,
) -> RefOr<Schema> {
    match item {
        RefOr::Ref(r) => {
            let name = r.ref_location.trim_start_matches("#/components/schemas/");
            if is_object_like(all.get(name)) {
                partial_of(name, all, out);
                let mut r = r.clone();
                r.ref_location = format!("#/components/schemas/{}", partial_name(name, all, out));
                RefOr::Ref(r)
            } else {
                item.clone()
            }
        }
        RefOr::T(Schema::Array(_)) => item.clone(),
        RefOr::T(s) => RefOr::T(partial_schema(s, all, out)),
    }
}

/// Whether a component is (or may be) an object whose fields a merge patch reaches.
fn is_object_like(schema: Option<&RefOr<Schema>>) -> bool {
    match schema {
        Some(RefOr::T(Schema::Object(o))) => !o.properties.is_empty(),
        Some(RefOr::T(Schema::OneOf(_) | Schema::AnyOf(_) | Schema::AllOf(_))) => true,
        _ => false,
    }
}

struct BearerAuth;

impl Modify for BearerAuth {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            security::SecurityScheme::Http(security::Http::new(security::HttpAuthScheme::Bearer)),
        );
    }
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "dcr",
        description = "Balancing and vibration analysis of double crank-rocker engines, as durable queued jobs.",
        license(name = "MIT", identifier = "MIT"),
    ),
    servers((url = "http://127.0.0.1:8080", description = "`dcr serve` on its default address")),
    paths(
        super::jobs::submit, super::jobs::validate, super::jobs::list, super::jobs::get_job,
        super::jobs::get_result, super::jobs::get_document, super::jobs::events,
        super::jobs::cancel, super::plots::list, super::plots::svg,
        super::meta::preset, super::meta::healthz, super::meta::readyz, super::meta::metrics, super::meta::openapi,
    ),
    components(schemas(
        JobRecord, JobProgress, JobError, Status, JobList, Problem, FieldError, PlotList,
        PlotEntry, crate::plots::PlotName, crate::plots::Profile, Validation, JobDocument,
        crate::report::ResultDocument,
    )),
    modifiers(&BearerAuth, &PresetDocument),
    security((), ("bearer" = [])),
)]
struct ApiDoc;

/// The document as JSON.
pub fn document() -> serde_json::Value {
    let mut doc = serde_json::to_value(ApiDoc::openapi()).expect("the OpenAPI document serialises");
    describe_events(&mut doc);
    doc
}

/// The event stream's events, as OpenAPI 3.2 describes a sequential media type: each event
/// is `{event, data}` with `data` the job record as JSON (`itemSchema`, which utoipa does
/// not model). No `schema` describes the whole stream: a client reads it as bytes.
fn describe_events(doc: &mut serde_json::Value) {
    let content = doc
        .pointer_mut("/paths/~1v1~1jobs~1{id}~1events/get/responses/200/content")
        .and_then(serde_json::Value::as_object_mut)
        .expect("the events operation has a 200 response");
    content.insert(
        "text/event-stream".into(),
        serde_json::json!({
            "itemSchema": {
                "type": "object",
                "required": ["event", "data"],
                "properties": {
                    "event": {
                        "type": "string",
                        "enum": ["progress", "status"],
                        "description": "`progress` while running, `status` for any other state; the last event is final"
                    },
                    "data": {
                        "type": "string",
                        "contentMediaType": "application/json",
                        "contentSchema": {"$ref": "#/components/schemas/JobRecord"}
                    }
                }
            }
        }),
    );
}

/// Pretty JSON, as committed under `openapi/`.
pub fn document_text() -> String {
    serde_json::to_string_pretty(&document()).expect("the OpenAPI document serialises") + "\n"
}
