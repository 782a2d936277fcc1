//! Presets, health, readiness, metrics and the OpenAPI document.

use super::AppState;
use super::error::{ApiError, Problem};
use crate::queue::Status;
use axum::Json;
use axum::extract::{Path, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use serde_json::Value;
use std::sync::atomic::Ordering;
use utoipa::ToSchema;

/// A built-in preset: a complete job document.
#[utoipa::path(
    get, path = "/v1/presets/{name}", tag = "presets",
    params(("name" = String, Path, description = "Preset name: `paper`", example = "paper")),
    responses(
        (status = 200, description = "The preset job document", body = crate::input::JobDocument),
        (status = 404, description = "No such preset", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn preset(Path(name): Path<String>) -> Result<Json<Value>, ApiError> {
    let text = crate::input::presets::preset(&name).ok_or_else(|| {
        ApiError::NotFound(format!(
            "no preset '{name}'; known presets: {}",
            crate::input::presets::NAMES.join(", ")
        ))
    })?;
    Ok(Json(
        serde_json::from_str(text).expect("embedded presets are valid JSON"),
    ))
}

/// What `/healthz` and `/readyz` answer when all is well.
#[derive(Debug, Serialize, ToSchema)]
pub struct Health {
    /// `ok` (alive) or `ready` (accepting jobs).
    pub status: &'static str,
}

/// Liveness: the process answers.
#[utoipa::path(get, path = "/healthz", tag = "operations",
    responses((status = 200, description = "Alive", body = Health)))]
pub async fn healthz() -> Json<Health> {
    Json(Health { status: "ok" })
}

/// How long readiness waits for the database: a store that does not answer within it is
/// unreachable as far as a load balancer is concerned.
const READINESS_STORE_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(1);

/// Readiness: the node is not shutting down, at least one of its workers is alive, and
/// the database answers within a second.
#[utoipa::path(get, path = "/readyz", tag = "operations",
    responses(
        (status = 200, description = "Ready", body = Health),
        (status = 503, description = "Not ready: shutting down, no worker alive, or the job store unreachable", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn readyz(State(state): State<AppState>) -> Result<Json<Health>, ApiError> {
    if !state.ready.load(Ordering::SeqCst) {
        return Err(ApiError::Unavailable);
    }
    if state.runtime.workers_alive() == 0 {
        tracing::warn!("readiness: no worker is alive");
        return Err(ApiError::NoWorkers);
    }
    match tokio::time::timeout(READINESS_STORE_TIMEOUT, state.runtime.store.counts()).await {
        Ok(Ok(_)) => Ok(Json(Health { status: "ready" })),
        Ok(Err(e)) => {
            tracing::warn!(error = %e, "readiness: the job store failed");
            Err(ApiError::StoreUnavailable)
        }
        Err(_) => {
            tracing::warn!("readiness: the job store did not answer within 1 s");
            Err(ApiError::StoreUnavailable)
        }
    }
}

/// Prometheus text exposition.
/// With authentication on, any tenant's token is required: the counts cover every tenant.
#[utoipa::path(get, path = "/metrics", tag = "operations",
    responses(
        (status = 200, description = "Metrics", content_type = "text/plain", body = String),
        (status = 401, description = "Missing or invalid token (authentication on)", body = Problem, content_type = "application/problem+json"),
    ))]
pub async fn metrics(
    State(state): State<AppState>,
    _tenant: super::Tenant,
) -> Result<Response, ApiError> {
    let counts = state.runtime.store.counts().await?;
    let by_status: Vec<(&str, i64)> = Status::ALL
        .iter()
        .map(|s| (s.as_str(), counts.of(*s)))
        .collect();
    let durations = *state.runtime.durations.lock().expect("durations lock");
    let transactions = state.runtime.store.submission_transactions();
    let body = state
        .metrics
        .render(&by_status, Some(durations), transactions);
    let mut response = (StatusCode::OK, body).into_response();
    response.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("text/plain; version=0.0.4"),
    );
    Ok(response)
}

/// This document.
#[utoipa::path(get, path = "/openapi.json", tag = "operations",
    responses((status = 200, description = "The OpenAPI 3.1 document (an object of its own schema)", body = Object)))]
pub async fn openapi() -> Json<Value> {
    Json(crate::service::http::openapi::document())
}
