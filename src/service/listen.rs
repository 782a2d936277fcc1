//! The HTTP listener: HTTP/1.1 over hyper with the limits `axum::serve` lacks.
//!
//! - A header-read timeout, which is also the idle keep-alive timeout: hyper restarts it
//!   whenever it waits for a request head, so a connection that sends nothing, or trickles
//!   its headers, is closed after it.
//! - A write timeout: a response that makes no progress for that long (a client that does
//!   not read) ends the connection and frees what the response held.
//! - A cap on concurrent connections (`--max-connections`). A connection beyond it gets a
//!   small lane of its own, a few connections wide, with a short header timeout and no
//!   keep-alive, that answers `/healthz` and `/readyz` and 503 otherwise: liveness keeps
//!   answering while the cap is reached, and every other request is refused at once.
//!   Past that lane a connection is closed as soon as it is accepted.
//! - The open-file soft limit raised to the hard limit at start, checked against the cap.

use axum::Router;
use axum::body::Body;
use axum::extract::Request;
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::server::graceful::GracefulShutdown;
use hyper_util::service::TowerToHyperService;
use std::future::Future;
use std::io;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll, ready};
use std::time::Duration;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::TcpListener;
use tokio::sync::{OwnedSemaphorePermit, Semaphore, oneshot};
use tokio::time::Sleep;

/// Connections the overflow lane serves at once.
pub const OVERFLOW_LANE: usize = 16;
/// Descriptors kept free besides the connections: the database pool, the SQLite files and
/// WAL, the listener, the runtime's own.
pub const RESERVED_DESCRIPTORS: u64 = 128;
/// The header-read timeout of the overflow lane.
const OVERFLOW_HEADER_TIMEOUT: Duration = Duration::from_secs(2);
/// Longest wait for open connections to finish at shutdown.
const DRAIN: Duration = Duration::from_secs(10);

#[derive(Debug, Clone)]
pub struct Limits {
    pub max_connections: usize,
    pub header_read_timeout: Duration,
    pub write_timeout: Duration,
}

/// Raises the soft open-file limit to the hard one and checks that `max_connections`, with
/// the descriptors the process needs besides, fits under it. Returns the limit in force.
pub fn raise_descriptor_limit(max_connections: usize) -> Result<u64, String> {
    let soft = rlimit::increase_nofile_limit(u64::MAX)
        .map_err(|e| format!("reading the open-file limit: {e}"))?;
    let needed = max_connections as u64 + OVERFLOW_LANE as u64 + RESERVED_DESCRIPTORS;
    if needed > soft {
        return Err(format!(
            "--max-connections {max_connections} does not fit the open-file limit {soft}: at most {}",
            soft.saturating_sub(OVERFLOW_LANE as u64 + RESERVED_DESCRIPTORS)
        ));
    }
    Ok(soft)
}

/// Serves `app` on `listener` until `stop` fires, then lets open connections finish (for
/// at most [`DRAIN`]).
pub async fn serve(
    listener: TcpListener,
    app: Router,
    limits: Limits,
    mut stop: oneshot::Receiver<()>,
) -> io::Result<()> {
    let slots = Arc::new(Semaphore::new(limits.max_connections));
    let lane = Arc::new(Semaphore::new(OVERFLOW_LANE));
    let overflow_app = app.clone().layer(middleware::from_fn(only_health_checks));
    let graceful = GracefulShutdown::new();
    loop {
        let (stream, _peer) = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok(a) => a,
                Err(e) => {
                    // Out of descriptors or a connection reset before it was accepted: go on.
                    tracing::warn!(error = %e, "accepting a connection failed");
                    tokio::time::sleep(Duration::from_millis(20)).await;
                    continue;
                }
            },
            _ = &mut stop => break,
        };
        let _ = stream.set_nodelay(true);
        let (permit, service, header_timeout, keep_alive) = match slots.clone().try_acquire_owned()
        {
            Ok(p) => (p, app.clone(), limits.header_read_timeout, true),
            Err(_) => match lane.clone().try_acquire_owned() {
                Ok(p) => (p, overflow_app.clone(), OVERFLOW_HEADER_TIMEOUT, false),
                Err(_) => {
                    drop(stream);
                    continue;
                }
            },
        };
        let io = TokioIo::new(WriteTimeout::new(stream, limits.write_timeout));
        let conn = hyper::server::conn::http1::Builder::new()
            .timer(TokioTimer::new())
            .header_read_timeout(header_timeout)
            .keep_alive(keep_alive)
            .serve_connection(io, TowerToHyperService::new(service));
        let watched = graceful.watch(conn);
        tokio::spawn(async move {
            let _permit: OwnedSemaphorePermit = permit;
            if let Err(e) = watched.await {
                tracing::debug!(error = %e, "connection ended");
            }
        });
    }
    drop(listener);
    if tokio::time::timeout(DRAIN, graceful.shutdown())
        .await
        .is_err()
    {
        tracing::warn!("connections still open after {DRAIN:?} at shutdown; closing them");
    }
    Ok(())
}

/// The overflow lane: health checks answer, anything else is 503 at once.
async fn only_health_checks(req: Request, next: Next) -> Response {
    if matches!(req.uri().path(), "/healthz" | "/readyz") {
        return next.run(req).await;
    }
    let mut response = (
        StatusCode::SERVICE_UNAVAILABLE,
        [(header::CONTENT_TYPE, "application/problem+json")],
        Body::from(
            r#"{"type":"https://dcr.invalid/problems/too-many-connections","title":"Too many connections","status":503,"detail":"the server holds as many connections as it serves; retry later"}"#,
        ),
    )
        .into_response();
    let headers = response.headers_mut();
    headers.insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
    headers.insert(header::CONNECTION, HeaderValue::from_static("close"));
    response
}

/// A stream whose writes fail with `TimedOut` once one has made no progress for `limit`.
pub struct WriteTimeout<S> {
    inner: S,
    limit: Duration,
    stalled: Option<Pin<Box<Sleep>>>,
}

impl<S> WriteTimeout<S> {
    pub fn new(inner: S, limit: Duration) -> WriteTimeout<S> {
        WriteTimeout {
            inner,
            limit,
            stalled: None,
        }
    }

    /// Called when the inner write is pending: arms the timer, or fails once it fired.
    fn pending(&mut self, cx: &mut Context<'_>) -> Poll<io::Error> {
        let limit = self.limit;
        let sleep = self
            .stalled
            .get_or_insert_with(|| Box::pin(tokio::time::sleep(limit)));
        ready!(sleep.as_mut().poll(cx));
        Poll::Ready(io::Error::new(
            io::ErrorKind::TimedOut,
            format!("the client read nothing for {limit:?}"),
        ))
    }

    fn progressed<T>(
        &mut self,
        r: Poll<io::Result<T>>,
        cx: &mut Context<'_>,
    ) -> Poll<io::Result<T>> {
        match r {
            Poll::Ready(v) => {
                self.stalled = None;
                Poll::Ready(v)
            }
            Poll::Pending => match self.pending(cx) {
                Poll::Ready(e) => Poll::Ready(Err(e)),
                Poll::Pending => Poll::Pending,
            },
        }
    }
}

impl<S: AsyncRead + Unpin> AsyncRead for WriteTimeout<S> {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        Pin::new(&mut self.inner).poll_read(cx, buf)
    }
}

impl<S: AsyncWrite + Unpin> AsyncWrite for WriteTimeout<S> {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<io::Result<usize>> {
        let r = Pin::new(&mut self.inner).poll_write(cx, buf);
        self.progressed(r, cx)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let r = Pin::new(&mut self.inner).poll_write_vectored(cx, bufs);
        self.progressed(r, cx)
    }

    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let r = Pin::new(&mut self.inner).poll_flush(cx);
        self.progressed(r, cx)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.inner).poll_shutdown(cx)
    }
}
