//! `/v1/jobs`: submit, inspect, wait for, stream, cancel and list jobs.

use super::error::{ApiError, FieldError, Problem};
use super::{AppState, Tenant};
use crate::domain::JobKind;
use crate::queue::{Inserted, JobRecord, ListQuery, NewJob, Status, StoredResult};
use axum::Json;
use axum::body::Bytes;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::sse::{Event, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use futures_util::stream::Stream;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::convert::Infallible;
use std::time::Duration;
use utoipa::{IntoParams, ToSchema};

/// A page of jobs, newest first.
#[derive(Debug, Serialize, ToSchema)]
pub struct JobList {
    pub jobs: Vec<JobRecord>,
    /// Pass as `cursor` for the next page; absent on the last page.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(required = false, nullable = false)]
    pub next_cursor: Option<String>,
}

/// The answer to `POST /v1/validate`.
#[derive(Debug, Serialize, ToSchema)]
pub struct Validation {
    pub kind: JobKind,
    /// The canonical document: the preset merged in and every default written out,
    /// exactly what `POST /v1/jobs` would store and run.
    pub document: crate::input::JobDocument,
}

#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct WaitQuery {
    /// Long-poll: answer when the status changes or after this many seconds (capped).
    #[param(minimum = 0)]
    pub wait_s: Option<f64>,
}

/// Taken as text and parsed here, so that a bad value is answered naming its parameter.
#[derive(Debug, Deserialize, IntoParams)]
#[into_params(parameter_in = Query)]
pub struct ListParams {
    #[param(value_type = Option<Status>)]
    pub status: Option<String>,
    #[param(value_type = Option<JobKind>)]
    pub kind: Option<String>,
    /// From `next_cursor` of the previous page: the creation time (ms) and id of the
    /// last job seen, `MS_ID`.
    #[param(pattern = "^[0-9]{1,18}_")]
    pub cursor: Option<String>,
    /// Page size, 1…200 (default 50).
    #[param(minimum = 1, maximum = 200)]
    pub limit: Option<i64>,
    /// Only jobs whose `name` contains this text (ASCII letters in any case): 1–200
    /// characters, no control characters, not only spaces.
    #[param(
        min_length = 1,
        max_length = 200,
        pattern = "^[^\\u0000-\\u001f\\u007f-\\u009f]*[^\\u0000-\\u0020\\u007f-\\u009f][^\\u0000-\\u001f\\u007f-\\u009f]*$"
    )]
    pub q: Option<String>,
}

/// 1–255 printable ASCII characters, not all spaces: the header's pattern in the OpenAPI
/// document, `^[ -~]*[!-~][ -~]*$`.
fn is_idempotency_key(k: &str) -> bool {
    k.len() <= 255 && k.bytes().all(|b| (0x20..=0x7e).contains(&b)) && k.bytes().any(|b| b != b' ')
}

fn location(id: &str) -> HeaderValue {
    HeaderValue::from_str(&format!("/v1/jobs/{id}")).expect("job ids are header-safe")
}

fn is_json(headers: &HeaderMap) -> bool {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .is_some_and(|m| {
            let m = m.trim().to_ascii_lowercase();
            m == "application/json" || (m.starts_with("application/") && m.ends_with("+json"))
        })
}

/// Submit a job. It is stored before the 202, so an accepted job is never lost.
#[utoipa::path(
    post, path = "/v1/jobs", tag = "jobs",
    request_body(content = crate::service::http::openapi::JobRequest, content_type = "application/json",
        description = "A job document: the model, or `\"preset\": \"paper\"` with overriding fields (JSON merge)",
        example = json!({"preset": "paper", "analysis": false})),
    params(("Idempotency-Key" = Option<String>, Header, nullable = false, min_length = 1, max_length = 255,
        pattern = "^[ -~]*[!-~][ -~]*$",
        description = "1–255 printable ASCII characters, not all spaces. A repeat with the same body returns the first job (`idempotent-replayed: true`); with another body it is 422")),
    responses(
        (status = 202, description = "Accepted and queued", body = JobRecord,
            headers(("Location" = String, description = "The job's URL")),
            links(
                ("GetJob" = (operation_id = "get_job", parameters(("id" = "$response.body#/id")))),
                ("GetResult" = (operation_id = "get_result", parameters(("id" = "$response.body#/id")))),
                ("Events" = (operation_id = "events", parameters(("id" = "$response.body#/id")))),
                ("Cancel" = (operation_id = "cancel", parameters(("id" = "$response.body#/id")))),
                ("Plots" = (operation_id = "list_plots", parameters(("id" = "$response.body#/id")))),
            )),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or invalid token", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid job document (every violation listed)", body = Problem, content_type = "application/problem+json"),
        (status = 429, description = "Queue full; see Retry-After", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "Shutting down, or the job store is unavailable (`store-unavailable`); see Retry-After", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn submit(
    State(state): State<AppState>,
    Tenant(tenant): Tenant,
    headers: HeaderMap,
    body: Bytes,
) -> Result<Response, ApiError> {
    let value = json_body(&headers, &body)?;
    let key = match headers.get("idempotency-key") {
        None => None,
        Some(v) => match v.to_str() {
            Ok(k) if is_idempotency_key(k) => Some(k.to_string()),
            _ => {
                return Err(ApiError::BadRequest(
                    "the Idempotency-Key header must be 1–255 printable ASCII characters, not all spaces".into(),
                    vec![FieldError {
                        pointer: "Idempotency-Key".into(),
                        detail: "1–255 printable ASCII characters, not all spaces".into(),
                        rule: None,
                    }],
                ));
            }
        },
    };
    let job = crate::kinds::accept(value, &state.limits)?;
    let request_hash: String = Sha256::digest(&body)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    // A replay answers with the job it created, whatever the queue or the node's state.
    let replay = match &key {
        Some(k) => {
            state
                .runtime
                .store
                .find_by_key(&tenant, k, &request_hash)
                .await?
        }
        None => None,
    };
    let inserted = match replay {
        Some(found) => found,
        None => {
            if state.runtime.is_shutting_down() {
                return Err(ApiError::Unavailable);
            }
            let new = NewJob {
                id: uuid::Uuid::new_v4().to_string(),
                tenant,
                kind: job.kind(),
                document: serde_json::to_string(&job.document).expect("job documents serialise"),
                idempotency_key: key,
                request_hash,
                name: job.document.name.clone(),
            };
            state
                .runtime
                .store
                .insert(new, state.config.max_queue_depth)
                .await?
        }
    };
    let (record, replayed) = match inserted {
        Inserted::Created(r) => (r, false),
        Inserted::Replayed(r) => (r, true),
        Inserted::KeyConflict => return Err(ApiError::IdempotencyMismatch),
        Inserted::QueueFull(n) => return Err(ApiError::QueueFull(n)),
    };
    if !replayed {
        state.metrics.job_submitted();
        state.runtime.wake.notify_one();
        tracing::info!(id = %record.id, kind = record.kind.as_str(), "job accepted");
    }
    let mut response = (StatusCode::ACCEPTED, Json(&record)).into_response();
    response
        .headers_mut()
        .insert(header::LOCATION, location(&record.id));
    if replayed {
        response
            .headers_mut()
            .insert("idempotent-replayed", HeaderValue::from_static("true"));
    }
    Ok(response)
}

async fn load(state: &AppState, tenant: &str, id: &str) -> Result<JobRecord, ApiError> {
    state
        .runtime
        .store
        .get(tenant, id)
        .await?
        .ok_or_else(|| ApiError::JobNotFound(id.to_string()))
}

/// Waits until the job's status differs from `seen` or `wait` passes. Events from this
/// node wake it at once; a poll every 250 ms catches changes made elsewhere.
async fn wait_for_change(
    state: &AppState,
    tenant: &str,
    record: JobRecord,
    wait: Duration,
) -> Result<JobRecord, ApiError> {
    let deadline = tokio::time::Instant::now() + wait;
    let mut events = state.runtime.events.subscribe();
    let seen = record.status;
    let mut current = record;
    while !current.status.is_finished() && current.status == seen {
        let poll = tokio::time::sleep(Duration::from_millis(250));
        tokio::select! {
            _ = tokio::time::sleep_until(deadline) => break,
            _ = poll => {}
            event = events.recv() => {
                if matches!(&event, Ok(e) if e.id != current.id) {
                    continue;
                }
            }
        }
        current = load(state, tenant, &current.id).await?;
    }
    Ok(current)
}

/// A job's status, progress, timestamps, attempt and error.
#[utoipa::path(
    get, path = "/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id"), WaitQuery),
    responses(
        (status = 200, description = "The job", body = JobRecord),
        (status = 400, description = "Bad parameter", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or invalid token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The job store is unavailable (`store-unavailable`); see Retry-After", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn get_job(
    State(state): State<AppState>,
    Tenant(tenant): Tenant,
    Path(id): Path<String>,
    Query(q): Query<WaitQuery>,
) -> Result<Json<JobRecord>, ApiError> {
    let record = load(&state, &tenant, &id).await?;
    let Some(wait) = q.wait_s else {
        return Ok(Json(record));
    };
    if !(wait.is_finite() && wait >= 0.0) {
        return Err(ApiError::BadRequest(
            format!("wait_s must be a number of seconds >= 0, got {wait}"),
            vec![FieldError {
                pointer: "wait_s".into(),
                detail: "must be >= 0".into(),
                rule: None,
            }],
        ));
    }
    let wait = Duration::from_secs_f64(wait.min(state.config.max_wait_s));
    Ok(Json(wait_for_change(&state, &tenant, record, wait).await?))
}

/// The result document of a succeeded job. A client that accepts `zstd` gets the stored
/// compressed bytes as they are (`Content-Encoding: zstd`); otherwise the document is
/// compressed with `br` or `gzip` when accepted, and sent as is when not.
#[utoipa::path(
    get, path = "/v1/jobs/{id}/result", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "The result document", body = crate::report::ResultDocument),
        (status = 401, description = "Missing or invalid token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Not finished, or finished without a result", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The job store is unavailable (`store-unavailable`); see Retry-After", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn get_result(
    State(state): State<AppState>,
    Tenant(tenant): Tenant,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, ApiError> {
    let stored = packed_result(&state, &tenant, &id).await?;
    if let StoredResult::Zstd(bytes) = stored {
        if accepts_encoding(&headers, "zstd") {
            let mut response = bytes.into_response();
            let h = response.headers_mut();
            h.insert(
                header::CONTENT_TYPE,
                HeaderValue::from_static("application/json"),
            );
            h.insert(header::CONTENT_ENCODING, HeaderValue::from_static("zstd"));
            h.insert(header::VARY, HeaderValue::from_static("accept-encoding"));
            return Ok(response);
        }
        return Ok(json_text(StoredResult::Zstd(bytes).text().await?));
    }
    Ok(json_text(stored.text().await?))
}

/// Whether `Accept-Encoding` accepts `coding` (listed, or `*`, with a q-value above 0).
fn accepts_encoding(headers: &HeaderMap, coding: &str) -> bool {
    headers
        .get_all(header::ACCEPT_ENCODING)
        .iter()
        .filter_map(|v| v.to_str().ok())
        .flat_map(|v| v.split(','))
        .any(|item| {
            let mut parts = item.split(';');
            let name = parts.next().unwrap_or("").trim();
            let q = parts
                .find_map(|p| p.trim().strip_prefix("q="))
                .map_or(1.0, |q| q.trim().parse::<f64>().unwrap_or(0.0));
            (name.eq_ignore_ascii_case(coding) || name == "*") && q > 0.0
        })
}

/// The stored result document of a succeeded job as text (decompressed on the blocking
/// pool); 404 for an unknown job, 409 for any other state.
pub(super) async fn stored_result(
    state: &AppState,
    tenant: &str,
    id: &str,
) -> Result<String, ApiError> {
    Ok(packed_result(state, tenant, id).await?.text().await?)
}

/// The result document as the store keeps it; 404 for an unknown job, 409 for any other
/// state.
async fn packed_result(state: &AppState, tenant: &str, id: &str) -> Result<StoredResult, ApiError> {
    let record = load(state, tenant, id).await?;
    match record.status {
        Status::Succeeded => state
            .runtime
            .store
            .stored_result(tenant, id)
            .await?
            .ok_or_else(|| ApiError::Internal(format!("succeeded job {id} has no result"))),
        Status::Failed => Err(ApiError::Conflict(format!(
            "job {id} failed: {}",
            record.error.map(|e| e.message).unwrap_or_default()
        ))),
        Status::Cancelled => Err(ApiError::Conflict(format!(
            "job {id} was cancelled; it has no result"
        ))),
        s => Err(ApiError::Conflict(format!(
            "job {id} is {}; its result is not ready",
            s.as_str()
        ))),
    }
}

/// The job's canonical document: the preset merged in and every default written out,
/// exactly what runs. Posting it again runs the same job.
#[utoipa::path(
    get, path = "/v1/jobs/{id}/document", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "The canonical job document", body = crate::input::JobDocument),
        (status = 401, description = "Missing or invalid token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The job store is unavailable (`store-unavailable`); see Retry-After", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn get_document(
    State(state): State<AppState>,
    Tenant(tenant): Tenant,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let stored = state
        .runtime
        .store
        .document(&tenant, &id)
        .await?
        .ok_or_else(|| ApiError::JobNotFound(id.clone()))?;
    let text = if crate::kinds::is_canonical(&stored) {
        stored
    } else {
        // Accepted before documents were canonical: resolved as when it was posted.
        let job = crate::kinds::load(&stored, &state.limits).map_err(|e| {
            ApiError::Internal(format!(
                "the stored document of job {id} no longer validates: {e}"
            ))
        })?;
        serde_json::to_string(&job.document).expect("job documents serialise")
    };
    Ok(json_text(text))
}

/// A JSON body that is already text.
pub(super) fn json_text(text: String) -> Response {
    let mut response = text.into_response();
    response.headers_mut().insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    response
}

/// Validates a job document without submitting it: the same rules as `POST /v1/jobs`,
/// and the canonical document it would run.
#[utoipa::path(
    post, path = "/v1/validate", tag = "jobs",
    request_body(content = crate::service::http::openapi::JobRequest, content_type = "application/json",
        description = "A job document, as for `POST /v1/jobs`"),
    responses(
        (status = 200, description = "Valid: its kind and canonical document", body = Validation),
        (status = 400, description = "Malformed JSON", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or invalid token", body = Problem, content_type = "application/problem+json"),
        (status = 413, description = "Body too large", body = Problem, content_type = "application/problem+json"),
        (status = 415, description = "Not JSON", body = Problem, content_type = "application/problem+json"),
        (status = 422, description = "Invalid job document (every violation listed)", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn validate(
    State(state): State<AppState>,
    Tenant(_tenant): Tenant,
    headers: HeaderMap,
    body: Bytes,
) -> Result<Json<Validation>, ApiError> {
    let value = json_body(&headers, &body)?;
    let job = crate::kinds::accept(value, &state.limits)?;
    Ok(Json(Validation {
        kind: job.kind(),
        document: job.document,
    }))
}

/// The JSON value of a request body declared as JSON.
fn json_body(headers: &HeaderMap, body: &Bytes) -> Result<serde_json::Value, ApiError> {
    if !is_json(headers) {
        return Err(ApiError::UnsupportedMediaType);
    }
    let text = std::str::from_utf8(body).map_err(|e| ApiError::MalformedJson(e.to_string()))?;
    crate::input::merge::parse_unique(text).map_err(|e| ApiError::MalformedJson(e.to_string()))
}

/// Cancel a job: a queued job never runs; a running one stops at its next iteration.
#[utoipa::path(
    post, path = "/v1/jobs/{id}/cancel", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 202, description = "Cancelled, or cancel requested", body = JobRecord),
        (status = 401, description = "Missing or invalid token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 409, description = "Already finished", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The job store is unavailable (`store-unavailable`); see Retry-After", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn cancel(
    State(state): State<AppState>,
    Tenant(tenant): Tenant,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let before = load(&state, &tenant, &id).await?;
    if matches!(before.status, Status::Succeeded | Status::Failed) {
        return Err(ApiError::Conflict(format!(
            "job {id} already {}",
            before.status.as_str()
        )));
    }
    let record = state
        .runtime
        .store
        .cancel(&tenant, &id)
        .await?
        .ok_or_else(|| ApiError::JobNotFound(id.clone()))?;
    state.runtime.cancel_local(&id);
    if record.status == Status::Cancelled && before.status != Status::Cancelled {
        state
            .runtime
            .publish(&id, Status::Cancelled, record.progress.clone());
    }
    Ok((StatusCode::ACCEPTED, Json(record)).into_response())
}

/// Jobs of the caller, newest first, filtered by status, kind and name.
#[utoipa::path(
    get, path = "/v1/jobs", tag = "jobs",
    params(ListParams),
    responses(
        (status = 200, description = "A page of jobs", body = JobList),
        (status = 400, description = "Bad parameter", body = Problem, content_type = "application/problem+json"),
        (status = 401, description = "Missing or invalid token", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The job store is unavailable (`store-unavailable`); see Retry-After", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn list(
    State(state): State<AppState>,
    Tenant(tenant): Tenant,
    Query(p): Query<ListParams>,
) -> Result<Json<JobList>, ApiError> {
    let limit = p.limit.unwrap_or(50);
    if !(1..=200).contains(&limit) {
        return Err(ApiError::bad_parameter("limit", "must be in 1..=200"));
    }
    let cursor = match p.cursor.as_deref() {
        None => None,
        Some(c) => {
            // The pattern `^[0-9]{1,18}_`: 18 digits always fit an i64.
            let parsed = c.split_once('_').and_then(|(ms, id)| {
                let digits = (1..=18).contains(&ms.len()) && ms.bytes().all(|b| b.is_ascii_digit());
                Some((ms.parse::<i64>().ok().filter(|_| digits)?, id.to_string()))
            });
            Some(parsed.ok_or_else(|| {
                ApiError::bad_parameter("cursor", "not a cursor from next_cursor")
            })?)
        }
    };
    let status = match p.status.as_deref() {
        None => None,
        Some(s) => Some(Status::parse(s).ok_or_else(|| {
            ApiError::bad_parameter(
                "status",
                format!(
                    "must be one of {}, got '{s}'",
                    Status::ALL.map(Status::as_str).join(", ")
                ),
            )
        })?),
    };
    let kind = match p.kind.as_deref() {
        None => None,
        Some(k) => Some(JobKind::parse(k).ok_or_else(|| {
            ApiError::bad_parameter(
                "kind",
                format!(
                    "must be one of {}, got '{k}'",
                    JobKind::ALL.map(JobKind::as_str).join(", ")
                ),
            )
        })?),
    };
    let name_contains = match p.q {
        None => None,
        Some(q) => match crate::input::ranges::job_name_problem(&q) {
            Some(problem) => return Err(ApiError::bad_parameter("q", problem)),
            None => Some(q),
        },
    };
    let query = ListQuery {
        tenant,
        status,
        kind,
        name_contains,
        cursor,
        limit: limit as usize,
    };
    let (jobs, next) = state.runtime.store.list(&query).await?;
    Ok(Json(JobList {
        jobs,
        next_cursor: next.map(|(ms, id)| format!("{ms}_{id}")),
    }))
}

/// Server-sent events: the job's state now, then each progress report and status change,
/// ending with the final status.
#[utoipa::path(
    get, path = "/v1/jobs/{id}/events", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses(
        (status = 200, description = "Server-sent events: `event: progress` while running, `event: status` for any other state (the last event is final); each `data:` line is the job record (`JobRecord`) as JSON", content_type = "text/event-stream", body = String),
        (status = 401, description = "Missing or invalid token", body = Problem, content_type = "application/problem+json"),
        (status = 404, description = "No such job", body = Problem, content_type = "application/problem+json"),
        (status = 503, description = "The job store is unavailable (`store-unavailable`); see Retry-After", body = Problem, content_type = "application/problem+json"),
    )
)]
pub async fn events(
    State(state): State<AppState>,
    Tenant(tenant): Tenant,
    Path(id): Path<String>,
) -> Result<Sse<impl Stream<Item = Result<Event, Infallible>>>, ApiError> {
    let first = load(&state, &tenant, &id).await?;
    let stream = futures_util::stream::unfold(
        EventCursor {
            last: first,
            emit: true,
            done: false,
            updates: state.runtime.events.subscribe(),
        },
        move |mut cur| {
            let state = state.clone();
            let tenant = tenant.clone();
            async move {
                if cur.done {
                    return None;
                }
                if !cur.emit {
                    cur.last = next_change(&state, &tenant, &mut cur).await?;
                }
                cur.emit = false;
                cur.done = cur.last.status.is_finished();
                let name = if cur.last.status == Status::Running {
                    "progress"
                } else {
                    "status"
                };
                let event = Event::default()
                    .event(name)
                    .json_data(&cur.last)
                    .expect("records serialise");
                Some((Ok(event), cur))
            }
        },
    );
    Ok(Sse::new(stream).keep_alive(KeepAlive::default()))
}

struct EventCursor {
    last: JobRecord,
    emit: bool,
    done: bool,
    updates: tokio::sync::broadcast::Receiver<crate::queue::worker::JobEvent>,
}

/// The job's record once its status or progress differs from the last one sent: woken
/// by this node's events, or by a 500 ms poll for changes made by other nodes.
async fn next_change(state: &AppState, tenant: &str, cur: &mut EventCursor) -> Option<JobRecord> {
    use tokio::sync::broadcast::error::RecvError;
    loop {
        let poll = tokio::time::sleep(Duration::from_millis(500));
        tokio::pin!(poll);
        loop {
            tokio::select! {
                _ = &mut poll => break,
                r = cur.updates.recv() => match r {
                    Ok(e) if e.id == cur.last.id => break,
                    Ok(_) => continue,
                    Err(RecvError::Lagged(_)) => break,
                    Err(RecvError::Closed) => { (&mut poll).await; break }
                },
            }
        }
        let now = state
            .runtime
            .store
            .get(tenant, &cur.last.id)
            .await
            .ok()
            .flatten()?;
        if now.status != cur.last.status || now.progress != cur.last.progress {
            return Some(now);
        }
    }
}
