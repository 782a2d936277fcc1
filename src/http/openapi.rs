//! The OpenAPI 3.1 document, generated from the handlers and types. The committed copy
//! is `openapi/openapi.json`; a test fails when it differs from this.

use super::error::{FieldError, Problem};
use super::jobs::JobList;
use super::plots::{PlotEntry, PlotList};
use crate::jobs::{JobError, JobProgress, JobRecord, Status};
use crate::plots::{PlotName, Profile};
use utoipa::openapi::schema::{Object, Schema, Type};
use utoipa::openapi::{RefOr, security};
use utoipa::{Modify, OpenApi, PartialSchema, ToSchema};

/// The job document (SPEC §5). With `preset`, every field is optional and overrides the
/// preset; without, `engine` and `mechanism` are required in full. Rules that JSON
/// Schema cannot say (Grashof, bounds order, sample caps) are checked by the server
/// and answered with 422 naming the field.
pub type JobDocumentSchema = crate::model::JobDocument;

/// The result document: the paths of SPEC §5's table (`rms`, `balance`, `comparison`,
/// `traces`, `modal`, `frf`, `critical_speeds`, `response`, `verification`).
pub struct ResultDocumentSchema;

impl PartialSchema for ResultDocumentSchema {
    fn schema() -> RefOr<Schema> {
        let mut object = Object::with_type(Type::Object);
        object.description = Some(
            "The result document; see SPEC §5 for its paths. `rms.{vs,cs}.{Fx…T}` are \
             `{unbalanced, balanced, reduction_pct}` rows in N and N·mm."
                .into(),
        );
        RefOr::T(Schema::Object(object))
    }
}

impl ToSchema for ResultDocumentSchema {}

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
    info(title = "dcr", description = "Balancing and vibration analysis of double crank-rocker engines, as durable queued jobs."),
    paths(
        super::jobs::submit, super::jobs::list, super::jobs::get_job, super::jobs::get_result,
        super::jobs::events, super::jobs::cancel, super::plots::list, super::plots::svg,
        super::meta::preset, super::meta::healthz, super::meta::readyz, super::meta::metrics, super::meta::openapi,
    ),
    components(schemas(JobRecord, JobProgress, JobError, Status, JobList, Problem, FieldError, PlotList, PlotEntry, PlotName, Profile)),
    modifiers(&BearerAuth),
    security((), ("bearer" = [])),
)]
struct ApiDoc;

/// The document as JSON.
pub fn document() -> serde_json::Value {
    serde_json::to_value(ApiDoc::openapi()).expect("the OpenAPI document serialises")
}

/// Pretty JSON, as committed under `openapi/`.
pub fn document_text() -> String {
    serde_json::to_string_pretty(&document()).expect("the OpenAPI document serialises") + "\n"
}
