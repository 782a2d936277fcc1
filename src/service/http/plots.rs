//! `/v1/jobs/{id}/plots`: the plots a succeeded job's result can draw, as SVG.

use super::error::{ApiError, Problem};
use super::jobs::stored_result;
use super::{AppState, Tenant};
use crate::plots::{self, MAX_SIZE_PX, MIN_SIZE_PX, Options, PlotError, PlotName, Profile};
use crate::report::ResultDocument;
use axum::Json;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderValue, header};
use axum::response::{IntoResponse, Response};
use serde::{Deserialize, Serialize};
use utoipa::{IntoParams, ToSchema};

/// An SVG document: bytes to a generated client (the `binary` format), text to a browser.
pub struct SvgDocument;

impl utoipa::PartialSchema for SvgDocument {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        use utoipa::openapi::schema::{KnownFormat, ObjectBuilder, SchemaFormat, Type};
        ObjectBuilder::new()
            .schema_type(Type::String)
            .format(Some(SchemaFormat::KnownFormat(KnownFormat::Binary)))
            .into()
    }
}

impl ToSchema for SvgDocument {}

/// One plot of a job.
#[derive(Debug, Serialize, ToSchema)]
pub struct PlotEntry {
    pub name: PlotName,
    pub title: String,
    /// `/v1/jobs/{id}/plots/{name}.svg`
    pub url: String,
}

/// The plots this job's result can draw.
#[derive(Debug, Serialize, ToSchema)]
pub struct PlotList {
    pub plots: Vec<PlotEntry>,
}

/// Taken as text and parsed here, so that a bad value is answered naming its parameter.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct PlotQuery {
    /// `forces` and `moments`: the evaluation profile whose traces are drawn (default `vs`).
    #[param(value_type = Option<Profile>)]
    pub profile: Option<String>,
    /// Width in pixels (default depends on the plot).
    #[param(value_type = Option<u32>, minimum = 200, maximum = 4000)]
    pub width: Option<String>,
    /// Height in pixels (default depends on the plot).
    #[param(value_type = Option<u32>, minimum = 200, maximum = 4000)]
    pub height: Option<String>,
}

fn pixels(name: &str, value: Option<&str>) -> Result<Option<u32>, ApiError> {
    let Some(text) = value else {
        return Ok(None);
    };
    match text.parse::<u32>() {
        Ok(px) if (MIN_SIZE_PX..=MAX_SIZE_PX).contains(&px) => Ok(Some(px)),
        _ => Err(ApiError::bad_parameter(
            name,
            format!(
                "must be a whole number of pixels in {MIN_SIZE_PX}..={MAX_SIZE_PX}, got '{text}'"
            ),
        )),
    }
}

impl PlotQuery {
    fn options(&self) -> Result<Options, ApiError> {
        let profile = match self.profile.as_deref() {
            None | Some("vs") => Profile::Vs,
            Some("cs") => Profile::Cs,
            Some(other) => {
                return Err(ApiError::bad_parameter(
                    "profile",
                    format!("must be 'vs' or 'cs', got '{other}'"),
                ));
            }
        };
        Ok(Options {
            profile,
            width: pixels("width", self.width.as_deref())?,
            height: pixels("height", self.height.as_deref())?,
        })
    }
}

/// Parses the stored result (and draws) off the async runtime: a result holds up to a
/// few MB of arrays.
async fn blocking<T: Send + 'static>(
    work: impl FnOnce() -> Result<T, ApiError> + Send + 'static,
) -> Result<T, ApiError> {
    let span = tracing::Span::current();
    tokio::task::spawn_blocking(move || span.in_scope(work))
        .await
        .map_err(|e| ApiError::Internal(format!("plot task failed: {e}")))?
}

/// The stored result as the typed document. A result stored by an earlier version with
/// another layout cannot be drawn: the job's document can be run again.
fn parse(id: &str, text: &str) -> Result<ResultDocument, ApiError> {
    serde_json::from_str(text).map_err(|e| {
        ApiError::Conflict(format!(
            "the result of job {id} was stored by an earlier version and cannot be drawn ({e}); \
             post GET /v1/jobs/{id}/document again to recompute it"
        ))
    })
}

fn names() -> String {
    PlotName::ALL.map(PlotName::as_str).join(", ")
}

/// The plots this job's result can draw (e.g. no `frf` when the FRF analysis was off).
#[utoipa::path(
    get, path = "/v1/jobs/{id}/plots", tag = "plots", operation_id = "list_plots",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "The plots of this job", body = PlotList),
        (status = 401, description = "Missing or invalid token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Not finished, or finished without a result", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn list(
    State(state): State<AppState>,
    Tenant(tenant): Tenant,
    Path(id): Path<String>,
) -> Result<Json<PlotList>, ApiError> {
    let text = stored_result(&state, &tenant, &id).await?;
    let job = id.clone();
    let available = blocking(move || Ok(plots::available(&parse(&job, &text)?))).await?;
    Ok(Json(PlotList {
        plots: available
            .into_iter()
            .map(|p| PlotEntry {
                name: p,
                title: p.title().into(),
                url: format!("/v1/jobs/{id}/plots/{}.svg", p.as_str()),
            })
            .collect(),
    }))
}

/// One plot as SVG, axes labelled with units.
#[utoipa::path(
    get, path = "/v1/jobs/{id}/plots/{name}.svg", tag = "plots", operation_id = "get_plot",
    params(
        ("id" = String, Path, description = "Job id"),
        ("name" = PlotName, Path, description = "The plot; `GET /v1/jobs/{id}/plots` lists those this job has"),
        PlotQuery,
    ),
    responses(
        (status = 200, description = "The plot, an SVG document", body = SvgDocument, content_type = "image/svg+xml"),
        (status = 400, description = "Bad parameter (named)", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or invalid token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job, no such plot, or no data for it in this job's result", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Not finished, or finished without a result", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn svg(
    State(state): State<AppState>,
    Tenant(tenant): Tenant,
    Path((id, file)): Path<(String, String)>,
    Query(query): Query<PlotQuery>,
) -> Result<Response, ApiError> {
    let options = query.options()?;
    let name = file
        .strip_suffix(".svg")
        .and_then(PlotName::parse)
        .ok_or_else(|| {
            ApiError::NotFound(format!(
                "no plot '{file}': plots are {{name}}.svg with name one of {}",
                names()
            ))
        })?;
    let text = stored_result(&state, &tenant, &id).await?;
    let job = id.clone();
    let svg = blocking(move || {
        let data = parse(&job, &text)?;
        plots::render(name, &data, &options).map_err(|e| match e {
            PlotError::Missing(why) => {
                ApiError::NotFound(format!("job {job} has no {} plot: {why}", name.as_str()))
            }
            PlotError::Draw(e) => {
                ApiError::Internal(format!("plot {} of job {job}: {e}", name.as_str()))
            }
        })
    })
    .await?;
    let mut response = svg.into_response();
    response.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("image/svg+xml"),
    );
    Ok(response)
}
