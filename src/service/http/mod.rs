//! The HTTP API: routers, the tenant extractor, cross-cutting layers. Nothing here knows a
//! job kind: documents go through [`crate::kinds`].

pub mod error;
pub mod jobs;
pub mod meta;
pub mod metrics;
pub mod openapi;
pub mod plots;
pub mod portal;

use crate::domain::Limits;
use crate::queue::worker::Runtime;
use crate::service::config::{Cors, ServeConfig};
use axum::extract::{FromRequestParts, Request, State};
use axum::http::request::Parts;
use axum::http::{HeaderName, HeaderValue, Method, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::Response;
use axum::routing::{get, post};
use axum::{Router, body::Body};
use error::{ApiError, PROBLEM_JSON, problem_response};
use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use tower_http::compression::CompressionLayer;
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::limit::RequestBodyLimitLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::set_header::SetResponseHeaderLayer;
use tower_http::trace::{DefaultOnFailure, TraceLayer};

/// What every handler can reach.
#[derive(Clone)]
pub struct AppState {
    pub runtime: Arc<Runtime>,
    pub config: Arc<ServeConfig>,
    pub limits: Limits,
    /// Token → tenant; None: authentication off, everyone is tenant `default`.
    pub tokens: Option<Arc<HashMap<String, String>>>,
    pub metrics: Arc<metrics::Metrics>,
    /// False once shutdown began: readiness answers 503.
    pub ready: Arc<AtomicBool>,
}

/// The caller's tenant, from its bearer token (or `default` without authentication).
pub struct Tenant(pub String);

impl FromRequestParts<AppState> for Tenant {
    type Rejection = ApiError;

    async fn from_request_parts(
        parts: &mut Parts,
        state: &AppState,
    ) -> Result<Self, Self::Rejection> {
        let Some(tokens) = &state.tokens else {
            return Ok(Tenant("default".into()));
        };
        let token = parts
            .headers
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(bearer_token);
        token
            .and_then(|t| tokens.get(t))
            .map(|tenant| Tenant(tenant.clone()))
            .ok_or(ApiError::Unauthorized)
    }
}

/// The token of an `Authorization: Bearer TOKEN` value; the scheme is case-insensitive
/// (RFC 9110 §11.1).
fn bearer_token(value: &str) -> Option<&str> {
    let (scheme, token) = value.trim_start().split_once(' ')?;
    let token = token.trim();
    (scheme.eq_ignore_ascii_case("bearer") && !token.is_empty()).then_some(token)
}

const REQUEST_ID: HeaderName = HeaderName::from_static("x-request-id");

/// axum's own rejections (unknown route, wrong method, body limit) come as plain text;
/// re-render them as problem+json, keeping their headers (`Allow` on a 405).
async fn problem_for_plain_errors(req: Request, next: Next) -> Response {
    let response = next.run(req).await;
    let status = response.status();
    let is_problem = response
        .headers()
        .get(header::CONTENT_TYPE)
        .is_some_and(|v| v.as_bytes().starts_with(PROBLEM_JSON.as_bytes()));
    if !(status.is_client_error() || status.is_server_error()) || is_problem {
        return response;
    }
    let error = match status {
        StatusCode::NOT_FOUND => ApiError::NotFound("no such resource".into()),
        StatusCode::METHOD_NOT_ALLOWED => ApiError::MethodNotAllowed,
        StatusCode::PAYLOAD_TOO_LARGE => ApiError::PayloadTooLarge(0),
        StatusCode::UNSUPPORTED_MEDIA_TYPE => ApiError::UnsupportedMediaType,
        s if s.is_server_error() => ApiError::Internal(format!("unhandled {s}")),
        _ => ApiError::BadRequest(
            status.canonical_reason().unwrap_or("bad request").into(),
            Vec::new(),
        ),
    };
    let mut problem = error.problem();
    problem.status = status.as_u16();
    if status == StatusCode::PAYLOAD_TOO_LARGE {
        problem.detail = "the request body is larger than the server accepts".into();
    }
    let (parts, _) = response.into_parts();
    let mut rendered = problem_response(status, &problem);
    for (name, value) in parts.headers.iter() {
        if name != header::CONTENT_TYPE && name != header::CONTENT_LENGTH {
            rendered.headers_mut().insert(name.clone(), value.clone());
        }
    }
    rendered
}

async fn count_requests(State(state): State<AppState>, req: Request, next: Next) -> Response {
    let method = req.method().clone();
    let route = req
        .extensions()
        .get::<axum::extract::MatchedPath>()
        .map_or_else(|| "unmatched".to_string(), |p| p.as_str().to_string());
    let started = std::time::Instant::now();
    let response = next.run(req).await;
    state.metrics.http_request(
        method.as_str(),
        &route,
        response.status().as_u16(),
        started.elapsed(),
    );
    response
}

/// The whole application: API routes, layers, fallbacks.
pub fn app(state: AppState) -> Router {
    let api = Router::new()
        .route("/v1/jobs", post(jobs::submit).get(jobs::list))
        .route("/v1/jobs/{id}", get(jobs::get_job))
        // Only here: compressing an event stream would hold its events back.
        .route(
            "/v1/jobs/{id}/result",
            get(jobs::get_result).layer(CompressionLayer::new().gzip(true).br(true)),
        )
        .route("/v1/jobs/{id}/document", get(jobs::get_document))
        .route("/v1/validate", post(jobs::validate))
        .route("/v1/jobs/{id}/events", get(jobs::events))
        .route("/v1/jobs/{id}/cancel", post(jobs::cancel))
        .route("/v1/jobs/{id}/plots", get(plots::list))
        .route("/v1/jobs/{id}/plots/{file}", get(plots::svg))
        .route("/v1/presets/{name}", get(meta::preset))
        .route("/healthz", get(meta::healthz))
        .route("/readyz", get(meta::readyz))
        .route("/metrics", get(meta::metrics))
        .route("/openapi.json", get(meta::openapi))
        .merge(portal::router())
        .fallback(|| async { ApiError::NotFound("no such resource".into()) })
        .route_layer(middleware::from_fn_with_state(
            state.clone(),
            count_requests,
        ));
    // Checked when the configuration was: an invalid list never gets here.
    let allow_origin = match state.config.cors() {
        Ok(Cors::Any) => AllowOrigin::any(),
        Ok(Cors::List(origins)) => AllowOrigin::list(origins),
        Err(_) => AllowOrigin::list(Vec::<HeaderValue>::new()),
    };
    let cors = CorsLayer::new()
        .allow_origin(allow_origin)
        .allow_methods([Method::GET, Method::POST])
        .allow_headers([
            header::CONTENT_TYPE,
            header::AUTHORIZATION,
            HeaderName::from_static("idempotency-key"),
        ])
        .expose_headers([header::LOCATION, REQUEST_ID]);
    let trace = TraceLayer::new_for_http().make_span_with(|req: &Request<Body>| {
        let id = req.headers().get(REQUEST_ID).and_then(|v| v.to_str().ok()).unwrap_or("-");
        tracing::info_span!("http", method = %req.method(), path = %req.uri().path(), request_id = %id)
    })
    // A 5xx is logged at warn: the 503s of a shutdown or a store outage are expected, and
    // an internal error is logged at error where it happens, with its cause.
    .on_failure(DefaultOnFailure::new().level(tracing::Level::WARN));
    api.layer(RequestBodyLimitLayer::new(state.config.max_body_bytes))
        .layer(middleware::from_fn(problem_for_plain_errors))
        .layer(cors)
        .layer(SetResponseHeaderLayer::if_not_present(
            header::X_CONTENT_TYPE_OPTIONS,
            HeaderValue::from_static("nosniff"),
        ))
        .layer(trace)
        .layer(PropagateRequestIdLayer::new(REQUEST_ID))
        .layer(SetRequestIdLayer::new(REQUEST_ID, MakeRequestUuid))
        .with_state(state)
}

impl AppState {
    pub fn shutting_down(&self) {
        self.ready.store(false, Ordering::SeqCst);
    }
}
