//! `dcr serve`: the store, the workers and the HTTP server, started together and shut
//! down in order (readiness 503 → no new claims → running jobs finish or are released →
//! HTTP stops → exit).

use crate::queue::JobStore;
use crate::queue::bounded::Bounded;
use crate::queue::postgres::PgStore;
use crate::queue::sqlite::SqliteStore;
use crate::queue::worker::{Runtime, WorkerConfig};
use crate::service::config::ServeConfig;
use crate::service::http::{AppState, app, metrics::Metrics};
use crate::service::listen;
use anyhow::Context;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;
use tokio::sync::oneshot;

/// A started service.
pub struct Running {
    pub addr: SocketAddr,
    pub state: AppState,
    stop_http: oneshot::Sender<()>,
    http: tokio::task::JoinHandle<std::io::Result<()>>,
    workers: Vec<tokio::task::JoinHandle<()>>,
}

async fn open_store(url: &str, timeout: Duration) -> anyhow::Result<Arc<dyn JobStore>> {
    if let Some(path) = url.strip_prefix("sqlite://") {
        let path = path.split('?').next().unwrap_or(path);
        if let Some(dir) = std::path::Path::new(path)
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
        {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
    }
    if url.starts_with("sqlite:") {
        Ok(Arc::new(
            SqliteStore::connect(url)
                .await
                .with_context(|| format!("opening {url}"))?,
        ))
    } else if url.starts_with("postgres://") || url.starts_with("postgresql://") {
        let store = PgStore::connect_with(url, timeout)
            .await
            .with_context(|| format!("opening {}", redact(url)))?;
        Ok(Arc::new(Bounded::new(Arc::new(store), timeout)))
    } else {
        anyhow::bail!(
            "unsupported database URL '{}': use sqlite://PATH or postgres://USER@HOST/DB",
            redact(url)
        )
    }
}

/// The URL without its password, for messages and logs.
fn redact(url: &str) -> String {
    match (url.find("://"), url.rfind('@')) {
        (Some(scheme), Some(at)) if at > scheme => {
            let credentials = &url[scheme + 3..at];
            match credentials.split_once(':') {
                Some((user, _)) => format!("{}{user}:***{}", &url[..scheme + 3], &url[at..]),
                None => url.to_string(),
            }
        }
        _ => url.to_string(),
    }
}

/// Opens the store, starts the workers and binds the listener (`--bind`, port 0 for any).
pub async fn start(config: ServeConfig) -> anyhow::Result<Running> {
    config.check().map_err(anyhow::Error::msg)?;
    crate::mechanism::cache::set_capacity((config.evaluation_cache_mb << 20) as usize);
    let descriptors =
        listen::raise_descriptor_limit(config.max_connections).map_err(anyhow::Error::msg)?;
    let store = open_store(&config.database, config.db_acquire_timeout()).await?;
    let tokens = config.tokens().map_err(anyhow::Error::msg)?;
    let node = config
        .node
        .clone()
        .unwrap_or_else(|| format!("node-{}", &uuid::Uuid::new_v4().simple().to_string()[..8]));
    let worker_config = WorkerConfig {
        workers: config.workers(),
        lease: ServeConfig::secs(config.lease_s),
        heartbeat: ServeConfig::secs((config.lease_s / 4.0).min(0.5)),
        poll: std::time::Duration::from_millis(500),
        job_timeout: ServeConfig::secs(config.job_timeout_s),
        max_attempts: config.max_attempts,
        shutdown_grace: ServeConfig::secs(config.shutdown_grace_s),
        limits: config.limits(),
        node: node.clone(),
        retention: config.retention(),
        max_running_per_tenant: config.max_running_per_tenant,
    };
    let runtime = Runtime::new(store, worker_config);
    // Jobs left running by a crashed predecessor go back to the queue once their lease
    // expires; the sweeper runs now and then periodically.
    let workers = runtime.spawn();
    let state = AppState {
        runtime,
        limits: config.limits(),
        tokens: tokens.map(Arc::new),
        metrics: Arc::new(Metrics::default()),
        ready: Arc::new(AtomicBool::new(true)),
        config: Arc::new(config.clone()),
    };
    let listener = tokio::net::TcpListener::bind(&config.bind)
        .await
        .with_context(|| format!("binding {}", config.bind))?;
    let addr = listener.local_addr()?;
    let (stop_http, stopped) = oneshot::channel::<()>();
    let router = app(state.clone());
    let limits = listen::Limits {
        max_connections: config.max_connections,
        header_read_timeout: config.header_read_timeout(),
        write_timeout: ServeConfig::secs(config.write_timeout_s),
    };
    let http = tokio::spawn(listen::serve(listener, router, limits, stopped));
    tracing::info!(
        %addr,
        node,
        workers = state.runtime.config.workers,
        max_connections = config.max_connections,
        open_file_limit = descriptors,
        "dcr serving"
    );
    Ok(Running {
        addr,
        state,
        stop_http,
        http,
        workers,
    })
}

impl Running {
    /// Graceful shutdown: readiness 503 and no new jobs accepted, workers stop claiming,
    /// running jobs get the grace period, then the HTTP server stops.
    pub async fn shutdown(self) {
        self.state.shutting_down();
        let _ = self.state.runtime.shutdown.send(true);
        for w in self.workers {
            let _ = w.await;
        }
        let _ = self.stop_http.send(());
        let _ = self.http.await;
        tracing::info!("dcr stopped");
    }
}

/// Runs until SIGTERM or SIGINT, then shuts down gracefully.
pub async fn serve(config: ServeConfig) -> anyhow::Result<()> {
    let running = start(config).await?;
    shutdown_signal().await;
    tracing::info!("shutdown signal received");
    running.shutdown().await;
    Ok(())
}

async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let terminate = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let terminate = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {}
        _ = terminate => {}
    }
}
