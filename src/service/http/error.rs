//! Every error the API sends: RFC 9457 `application/problem+json`, one table from error
//! to status. 5xx bodies say nothing internal; the log has the cause.

use crate::input::ValidationError;
use crate::queue::StoreError;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa::ToSchema;

pub const PROBLEM_JSON: &str = "application/problem+json";

/// One violated rule of a request, located by JSON pointer.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct FieldError {
    /// RFC 6901 pointer into the request body (or the parameter name).
    pub pointer: String,
    pub detail: String,
    /// For a rule between several fields (which the JSON Schema cannot state), its name.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schema(nullable = false)]
    pub rule: Option<crate::input::Rule>,
}

/// RFC 9457 problem details.
#[derive(Debug, Clone, Serialize, ToSchema)]
pub struct Problem {
    /// A URI reference naming the problem type.
    #[serde(rename = "type")]
    pub kind: String,
    pub title: String,
    pub status: u16,
    pub detail: String,
    /// Every violation, for validation problems.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    #[schema(required = false)]
    pub errors: Vec<FieldError>,
}

#[derive(Debug, thiserror::Error)]
pub enum ApiError {
    #[error("{0}")]
    Invalid(ValidationError),
    #[error("malformed JSON: {0}")]
    MalformedJson(String),
    #[error("{0}")]
    BadRequest(String, Vec<FieldError>),
    #[error("the request body must be application/json")]
    UnsupportedMediaType,
    #[error("the request body exceeds {0} bytes")]
    PayloadTooLarge(usize),
    #[error("no job {0}")]
    JobNotFound(String),
    #[error("{0}")]
    NotFound(String),
    #[error("{0}")]
    Conflict(String),
    #[error("the Idempotency-Key was used before with a different request body")]
    IdempotencyMismatch,
    #[error("the queue holds {0} jobs, its limit; retry later")]
    QueueFull(i64),
    #[error("a valid bearer token is required")]
    Unauthorized,
    #[error("method not allowed")]
    MethodNotAllowed,
    #[error("the service is shutting down")]
    Unavailable,
    #[error("the job store is unavailable; retry later")]
    StoreUnavailable,
    #[error("no worker is running on this node")]
    NoWorkers,
    #[error("internal error")]
    Internal(String),
}

impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        if e.is_unavailable() {
            tracing::warn!(error = %e, "the job store is unavailable");
            ApiError::StoreUnavailable
        } else {
            ApiError::Internal(e.to_string())
        }
    }
}

impl From<ValidationError> for ApiError {
    fn from(e: ValidationError) -> Self {
        ApiError::Invalid(e)
    }
}

impl ApiError {
    /// A bad query or header parameter: 400 naming it and the rule it breaks.
    pub fn bad_parameter(name: &str, detail: impl Into<String>) -> ApiError {
        let detail = detail.into();
        ApiError::BadRequest(
            format!("{name}: {detail}"),
            vec![FieldError {
                pointer: name.into(),
                detail,
                rule: None,
            }],
        )
    }

    fn parts(&self) -> (StatusCode, &'static str, &'static str) {
        match self {
            ApiError::Invalid(_) => (
                StatusCode::UNPROCESSABLE_ENTITY,
                "invalid-job",
                "Invalid job document",
            ),
            ApiError::MalformedJson(_) => {
                (StatusCode::BAD_REQUEST, "malformed-json", "Malformed JSON")
            }
            ApiError::BadRequest(..) => (StatusCode::BAD_REQUEST, "bad-request", "Bad request"),
            ApiError::UnsupportedMediaType => (
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "unsupported-media-type",
                "Unsupported media type",
            ),
            ApiError::PayloadTooLarge(_) => (
                StatusCode::PAYLOAD_TOO_LARGE,
                "payload-too-large",
                "Payload too large",
            ),
            ApiError::JobNotFound(_) | ApiError::NotFound(_) => {
                (StatusCode::NOT_FOUND, "not-found", "Not found")
            }
            ApiError::Conflict(_) => (StatusCode::CONFLICT, "conflict", "Conflict"),
            ApiError::IdempotencyMismatch => (
                StatusCode::UNPROCESSABLE_ENTITY,
                "idempotency-key-reused",
                "Idempotency key reused",
            ),
            ApiError::QueueFull(_) => (StatusCode::TOO_MANY_REQUESTS, "queue-full", "Queue full"),
            ApiError::Unauthorized => (StatusCode::UNAUTHORIZED, "unauthorized", "Unauthorized"),
            ApiError::MethodNotAllowed => (
                StatusCode::METHOD_NOT_ALLOWED,
                "method-not-allowed",
                "Method not allowed",
            ),
            ApiError::Unavailable => (
                StatusCode::SERVICE_UNAVAILABLE,
                "unavailable",
                "Service unavailable",
            ),
            ApiError::StoreUnavailable => (
                StatusCode::SERVICE_UNAVAILABLE,
                "store-unavailable",
                "Job store unavailable",
            ),
            ApiError::NoWorkers => (
                StatusCode::SERVICE_UNAVAILABLE,
                "no-workers",
                "No worker alive",
            ),
            ApiError::Internal(_) => (
                StatusCode::INTERNAL_SERVER_ERROR,
                "internal",
                "Internal error",
            ),
        }
    }

    pub fn problem(&self) -> Problem {
        let (status, kind, title) = self.parts();
        let errors = match self {
            ApiError::Invalid(v) => v
                .violations
                .iter()
                .map(|v| FieldError {
                    pointer: v.pointer.clone(),
                    detail: v.message.clone(),
                    rule: v.rule,
                })
                .collect(),
            ApiError::BadRequest(_, errors) => errors.clone(),
            _ => Vec::new(),
        };
        let detail = match self {
            ApiError::Invalid(v) => {
                let first = v
                    .violations
                    .first()
                    .map(|v| v.to_string())
                    .unwrap_or_default();
                match v.violations.len() {
                    1 => first,
                    n => format!("{first} (and {} more; see errors)", n - 1),
                }
            }
            ApiError::Internal(_) => "the server could not complete the request".into(),
            other => other.to_string(),
        };
        Problem {
            kind: format!("https://dcr.invalid/problems/{kind}"),
            title: title.into(),
            status: status.as_u16(),
            detail,
            errors,
        }
    }
}

pub fn problem_response(status: StatusCode, problem: &Problem) -> Response {
    let body = serde_json::to_vec(problem).expect("problems serialise");
    let mut response = (status, body).into_response();
    response
        .headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(PROBLEM_JSON));
    response
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        if let ApiError::Internal(cause) = &self {
            tracing::error!(cause, "internal error");
        }
        let status = self.parts().0;
        let mut response = problem_response(status, &self.problem());
        match self {
            ApiError::QueueFull(_) => {
                response
                    .headers_mut()
                    .insert(header::RETRY_AFTER, HeaderValue::from_static("5"));
            }
            ApiError::Unauthorized => {
                response.headers_mut().insert(
                    header::WWW_AUTHENTICATE,
                    HeaderValue::from_static("Bearer realm=\"dcr\""),
                );
            }
            ApiError::Unavailable | ApiError::StoreUnavailable | ApiError::NoWorkers => {
                response
                    .headers_mut()
                    .insert(header::RETRY_AFTER, HeaderValue::from_static("5"));
            }
            _ => {}
        }
        response
    }
}
