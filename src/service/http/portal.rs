//! The design portal: a static page (HTML, CSS, JavaScript from `web/`) compiled into the
//! binary and served at `/`. It talks only to this API, so its Content-Security-Policy
//! allows nothing but the page's own origin (plus `blob:` images: with a bearer token the
//! plots are fetched with `Authorization` and shown from blob URLs). Not part of the
//! OpenAPI document: it is a page for people, not an API operation.

use super::AppState;
use super::error::ApiError;
use axum::Router;
use axum::extract::Path;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use sha2::{Digest, Sha256};
use std::sync::LazyLock;

const CSP: &str = "default-src 'self'; script-src 'self'; style-src 'self'; \
    img-src 'self' blob:; connect-src 'self'; object-src 'none'; base-uri 'none'; \
    form-action 'self'; frame-ancestors 'none'";

/// One embedded file with its content type and an ETag of its bytes.
struct Asset {
    body: &'static str,
    content_type: &'static str,
    etag: String,
}

impl Asset {
    fn new(body: &'static str, content_type: &'static str) -> Asset {
        let digest = Sha256::digest(body.as_bytes());
        let hex: String = digest[..8].iter().map(|b| format!("{b:02x}")).collect();
        Asset {
            body,
            content_type,
            etag: format!("\"{hex}\""),
        }
    }

    /// The file, or 304 when the client's copy is current. `no-cache` makes browsers
    /// revalidate every time, so a new binary's page is never hidden behind a stale copy,
    /// while an unchanged one costs a 304.
    fn serve(&self, request: &HeaderMap) -> Response {
        let fresh = request
            .get(header::IF_NONE_MATCH)
            .and_then(|v| v.to_str().ok())
            .is_some_and(|tags| tags.split(',').any(|t| t.trim() == self.etag));
        let mut response = if fresh {
            StatusCode::NOT_MODIFIED.into_response()
        } else {
            (StatusCode::OK, self.body).into_response()
        };
        let headers = response.headers_mut();
        headers.insert(
            header::CONTENT_TYPE,
            HeaderValue::from_static(self.content_type),
        );
        headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
        headers.insert(
            header::ETAG,
            HeaderValue::from_str(&self.etag).expect("hex ETags are header-safe"),
        );
        headers.insert(
            header::CONTENT_SECURITY_POLICY,
            HeaderValue::from_static(CSP),
        );
        headers.insert(
            header::X_CONTENT_TYPE_OPTIONS,
            HeaderValue::from_static("nosniff"),
        );
        headers.insert(
            header::REFERRER_POLICY,
            HeaderValue::from_static("no-referrer"),
        );
        response
    }
}

const JAVASCRIPT: &str = "text/javascript; charset=utf-8";

static INDEX: LazyLock<Asset> = LazyLock::new(|| {
    Asset::new(
        include_str!("../../../web/index.html"),
        "text/html; charset=utf-8",
    )
});

/// The files under `/portal/`, by name: the page's JavaScript modules, style and icon.
static FILES: LazyLock<[(&str, Asset); 7]> = LazyLock::new(|| {
    [
        (
            "app.js",
            Asset::new(include_str!("../../../web/app.js"), JAVASCRIPT),
        ),
        (
            "api.js",
            Asset::new(include_str!("../../../web/api.js"), JAVASCRIPT),
        ),
        (
            "results.js",
            Asset::new(include_str!("../../../web/results.js"), JAVASCRIPT),
        ),
        (
            "format.js",
            Asset::new(include_str!("../../../web/format.js"), JAVASCRIPT),
        ),
        (
            "compare.js",
            Asset::new(include_str!("../../../web/compare.js"), JAVASCRIPT),
        ),
        (
            "app.css",
            Asset::new(
                include_str!("../../../web/app.css"),
                "text/css; charset=utf-8",
            ),
        ),
        (
            "icon.svg",
            Asset::new(include_str!("../../../web/icon.svg"), "image/svg+xml"),
        ),
    ]
});

fn file(name: &str, headers: &HeaderMap) -> Response {
    match FILES.iter().find(|(n, _)| *n == name) {
        Some((_, asset)) => asset.serve(headers),
        None => ApiError::NotFound(format!("no portal file '{name}'")).into_response(),
    }
}

/// The page and its files; merged into the application router.
pub fn router() -> Router<AppState> {
    Router::new()
        .route("/", get(index))
        .route("/portal/{file}", get(portal_file))
        .route("/favicon.ico", get(favicon))
}

/// `GET /`: the portal page.
async fn index(headers: HeaderMap) -> Response {
    INDEX.serve(&headers)
}

/// `GET /portal/{file}`.
async fn portal_file(Path(name): Path<String>, headers: HeaderMap) -> Response {
    file(&name, &headers)
}

/// `GET /favicon.ico`: the icon, for browsers that ask before reading the page's link.
async fn favicon(headers: HeaderMap) -> Response {
    file("icon.svg", &headers)
}
