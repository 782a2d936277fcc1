//! `dcr serve` configuration: every flag has a `DCR_*` environment variable.

use crate::domain::Limits;
use clap::Args;
use std::collections::HashMap;
use std::time::Duration;

#[derive(Debug, Clone, Args)]
pub struct ServeConfig {
    /// Address to listen on.
    #[arg(long, env = "DCR_BIND", default_value = "127.0.0.1:8080")]
    pub bind: String,
    /// Job database: `sqlite://PATH` (default, created if missing), `sqlite::memory:`, or
    /// `postgres://USER@HOST:PORT/DB` to share one queue between several nodes (a schema
    /// other than `public` with `?options=-c%20search_path%3DNAME`).
    #[arg(
        long,
        env = "DCR_DATABASE_URL",
        default_value = "sqlite://data/dcr.sqlite"
    )]
    pub database: String,
    /// Worker tasks running jobs (default: the number of cores).
    #[arg(long, env = "DCR_WORKERS")]
    pub workers: Option<usize>,
    /// Largest accepted request body (bytes); larger gets 413.
    #[arg(long, env = "DCR_MAX_BODY_BYTES", default_value_t = 1 << 20)]
    pub max_body_bytes: usize,
    /// Queued jobs beyond which POST /v1/jobs answers 429 with Retry-After.
    #[arg(long, env = "DCR_MAX_QUEUE_DEPTH", default_value_t = 10_000)]
    pub max_queue_depth: i64,
    /// Kinematic and time-integration samples per job.
    #[arg(long, env = "DCR_MAX_SAMPLES", default_value_t = 2_000_000)]
    pub max_samples: usize,
    /// Solver iterations per job.
    #[arg(long, env = "DCR_MAX_ITERS", default_value_t = 1_000_000)]
    pub max_iters: u64,
    /// Particles per swarm.
    #[arg(long, env = "DCR_MAX_PARTICLES", default_value_t = 1_000)]
    pub max_particles: usize,
    /// FRF frequency points per job.
    #[arg(long, env = "DCR_MAX_FREQUENCY_POINTS", default_value_t = 100_000)]
    pub max_frequency_points: usize,
    /// Objective evaluations per optimisation: a job's default `max_evaluations` (of its
    /// optimisation settings) and its cap: what a job may cost is known when accepted.
    #[arg(long, env = "DCR_MAX_EVALUATIONS", default_value_t = 100_000_000)]
    pub max_evaluations: u64,
    /// Largest result document a job may produce (bytes), estimated at submit from the
    /// fields that size it; a larger one is refused with 422 naming them.
    #[arg(long, env = "DCR_MAX_RESULT_BYTES", default_value_t = 64 << 20)]
    pub max_result_bytes: u64,
    /// Memory the running jobs of this node may take together (MB, estimated per job): a
    /// worker claims a job only when its estimate fits what is left, and a job that could
    /// never fit is refused at submit.
    #[arg(long, env = "DCR_MEMORY_BUDGET_MB", default_value_t = 4096)]
    pub memory_budget_mb: u64,
    /// Memory kept for the wrench decompositions of recently used engines (MB; 0: off):
    /// a job on an engine, profile and sample rate a recent job used skips the
    /// kinematics and the QR and gives the same result. Held beside the memory budget;
    /// an engine over a quarter of it is not kept.
    #[arg(long, env = "DCR_EVALUATION_CACHE_MB", default_value_t = 64)]
    pub evaluation_cache_mb: u64,
    /// Wall-clock limit per job (s); a job past it fails with a timeout error.
    #[arg(long, env = "DCR_JOB_TIMEOUT_S", default_value_t = 300.0)]
    pub job_timeout_s: f64,
    /// Lease of a running job (s): a worker that stops heartbeating loses it after this.
    #[arg(long, env = "DCR_LEASE_S", default_value_t = 10.0)]
    pub lease_s: f64,
    /// Attempts before a job whose worker keeps dying is failed.
    #[arg(long, env = "DCR_MAX_ATTEMPTS", default_value_t = 3)]
    pub max_attempts: i64,
    /// Longest `?wait_s` long-poll (s).
    #[arg(long, env = "DCR_MAX_WAIT_S", default_value_t = 60.0)]
    pub max_wait_s: f64,
    /// Time running jobs get to finish at shutdown before they are released (s).
    #[arg(long, env = "DCR_SHUTDOWN_GRACE_S", default_value_t = 20.0)]
    pub shutdown_grace_s: f64,
    /// Bearer tokens, `TOKEN=TENANT` comma-separated; empty: no authentication.
    #[arg(long, env = "DCR_AUTH_TOKENS", default_value = "")]
    pub auth_tokens: String,
    /// Origins allowed by CORS, comma-separated (e.g. the portal's).
    #[arg(long, env = "DCR_CORS_ORIGINS", default_value = "")]
    pub cors_origins: String,
    /// Days a finished job and its result are kept before they are deleted; 0 keeps
    /// them forever. Queued and running jobs are never deleted.
    #[arg(long, env = "DCR_RETENTION_DAYS", default_value_t = 7.0)]
    pub retention_days: f64,
    /// Node name in logs and worker ids (default: a random one).
    #[arg(long, env = "DCR_NODE")]
    pub node: Option<String>,
    /// Concurrent HTTP connections served; beyond it a new connection gets a short-lived
    /// lane that answers only `/healthz` and `/readyz` (503 otherwise), and past that lane
    /// it is closed at once. Must stay below the open-file limit (raised to its hard limit
    /// at start).
    #[arg(long, env = "DCR_MAX_CONNECTIONS", default_value_t = 512)]
    pub max_connections: usize,
    /// Time a client gets to send a request's headers, and the longest a kept-alive
    /// connection may sit idle between requests (s); then it is closed.
    #[arg(long, env = "DCR_HEADER_READ_TIMEOUT_S", default_value_t = 10.0)]
    pub header_read_timeout_s: f64,
    /// A response that makes no progress for this long (a client that stops reading) ends
    /// its connection (s).
    #[arg(long, env = "DCR_WRITE_TIMEOUT_S", default_value_t = 30.0)]
    pub write_timeout_s: f64,
    /// PostgreSQL: longest wait for a pooled connection and for any one database operation
    /// (s); past it a request answers 503 `store-unavailable` (SQLite, a local file, keeps
    /// its 10 s busy timeout).
    #[arg(long, env = "DCR_DB_ACQUIRE_TIMEOUT_S", default_value_t = 5.0)]
    pub db_acquire_timeout_s: f64,
    /// Jobs one tenant may have running at once, over every node; 0: no cap.
    #[arg(long, env = "DCR_MAX_RUNNING_PER_TENANT", default_value_t = 0)]
    pub max_running_per_tenant: i64,
}

/// Seconds a timeout flag may take: enough to hold any realistic setting, small enough
/// that every conversion to a `Duration` and every deadline computed from it is exact.
const MAX_SECONDS: f64 = 30.0 * 86_400.0;

impl ServeConfig {
    /// The defaults, as `dcr serve` with no flags (for tests).
    pub fn for_database(url: &str) -> ServeConfig {
        use clap::Parser;
        #[derive(Parser)]
        struct Wrapper {
            #[command(flatten)]
            config: ServeConfig,
        }
        let mut config = Wrapper::parse_from(["dcr"]).config;
        config.database = url.to_string();
        config
    }

    /// Rejects settings the service cannot run with: one line naming the flag and its
    /// rule.
    pub fn check(&self) -> Result<(), String> {
        let seconds = [
            ("--lease-s", self.lease_s, 0.1, 3600.0),
            ("--job-timeout-s", self.job_timeout_s, 0.01, MAX_SECONDS),
            ("--max-wait-s", self.max_wait_s, 0.01, 3600.0),
            ("--shutdown-grace-s", self.shutdown_grace_s, 0.0, 86_400.0),
            (
                "--header-read-timeout-s",
                self.header_read_timeout_s,
                0.1,
                3600.0,
            ),
            ("--write-timeout-s", self.write_timeout_s, 0.1, 3600.0),
            (
                "--db-acquire-timeout-s",
                self.db_acquire_timeout_s,
                0.1,
                600.0,
            ),
            ("--retention-days", self.retention_days, 0.0, 36_500.0),
        ];
        for (flag, v, min, max) in seconds {
            if !(v.is_finite() && (min..=max).contains(&v)) {
                return Err(format!(
                    "{flag} must be a number in [{min}, {max}], got {v}"
                ));
            }
        }
        let counts: [(&str, u64, u64, u64); 13] = [
            (
                "--evaluation-cache-mb",
                self.evaluation_cache_mb,
                0,
                1 << 20,
            ),
            (
                "--max-result-bytes",
                self.max_result_bytes,
                1 << 16,
                1 << 40,
            ),
            ("--memory-budget-mb", self.memory_budget_mb, 64, 1 << 24),
            (
                "--max-evaluations",
                self.max_evaluations,
                1,
                100_000_000_000,
            ),
            ("--workers", self.workers.unwrap_or(1) as u64, 1, 1024),
            ("--max-body-bytes", self.max_body_bytes as u64, 1, 1 << 30),
            ("--max-samples", self.max_samples as u64, 1, 100_000_000),
            ("--max-iters", self.max_iters, 1, 1_000_000_000),
            ("--max-particles", self.max_particles as u64, 1, 100_000),
            (
                "--max-frequency-points",
                self.max_frequency_points as u64,
                1,
                10_000_000,
            ),
            (
                "--max-connections",
                self.max_connections as u64,
                1,
                1_000_000,
            ),
            ("--max-attempts", self.max_attempts.max(0) as u64, 1, 1000),
            (
                "--max-queue-depth",
                self.max_queue_depth.max(0) as u64,
                1,
                100_000_000,
            ),
        ];
        for (flag, v, min, max) in counts {
            if !(min..=max).contains(&v) {
                return Err(format!(
                    "{flag} must be an integer in [{min}, {max}], got {v}"
                ));
            }
        }
        if !(0..=1_000_000).contains(&self.max_running_per_tenant) {
            return Err(format!(
                "--max-running-per-tenant must be an integer in [0, 1000000] (0: no cap), got {}",
                self.max_running_per_tenant
            ));
        }
        self.cors()?;
        self.tokens().map(|_| ())
    }

    /// How long finished jobs are kept; None: forever.
    pub fn retention(&self) -> Option<Duration> {
        (self.retention_days > 0.0).then(|| Duration::from_secs_f64(self.retention_days * 86_400.0))
    }

    pub fn limits(&self) -> Limits {
        Limits {
            max_samples: self.max_samples,
            max_iters: self.max_iters,
            max_swarm: self.max_particles,
            max_frequency_points: self.max_frequency_points,
            max_evaluations: self.max_evaluations,
            max_result_bytes: self.max_result_bytes,
            memory_budget_bytes: self.memory_budget_mb << 20,
            ..Limits::default()
        }
    }

    pub fn workers(&self) -> usize {
        self.workers
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get()))
            .max(1)
    }

    /// Token → tenant; None when authentication is off.
    pub fn tokens(&self) -> Result<Option<HashMap<String, String>>, String> {
        let entries: Vec<&str> = self
            .auth_tokens
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .collect();
        if entries.is_empty() {
            return Ok(None);
        }
        entries
            .into_iter()
            .map(|e| match e.split_once('=') {
                Some((t, tenant)) if !t.is_empty() && !tenant.is_empty() => {
                    Ok((t.to_string(), tenant.to_string()))
                }
                _ => Err(format!("--auth-tokens: entry '{e}' is not TOKEN=TENANT")),
            })
            .try_fold(
                HashMap::new(),
                |mut map, entry: Result<(String, String), String>| {
                    let (token, tenant) = entry?;
                    if map.insert(token, tenant).is_some() {
                        return Err(
                            "--auth-tokens: a token is listed twice; each token names one tenant"
                                .to_string(),
                        );
                    }
                    Ok(map)
                },
            )
            .map(Some)
    }

    pub fn cors_origins(&self) -> Vec<String> {
        self.cors_origins
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(String::from)
            .collect()
    }

    /// The CORS policy: `*` alone allows any origin (no credentials are involved: the
    /// API's tokens travel in `Authorization`, which a browser never adds on its own);
    /// otherwise each entry must be an origin, `scheme://host[:port]`.
    pub fn cors(&self) -> Result<Cors, String> {
        let origins = self.cors_origins();
        if origins.iter().any(|o| o == "*") {
            if origins.len() > 1 {
                return Err(
                    "--cors-origins: `*` (any origin) cannot be combined with other origins".into(),
                );
            }
            return Ok(Cors::Any);
        }
        origins
            .iter()
            .map(|o| {
                let valid = (o.starts_with("http://") || o.starts_with("https://"))
                    && !o.ends_with('/')
                    && o.split_once("://").is_some_and(|(_, host)| {
                        !host.is_empty() && !host.contains('/') && !host.contains('*')
                    });
                match axum::http::HeaderValue::from_str(o) {
                    Ok(v) if valid => Ok(v),
                    _ => Err(format!(
                        "--cors-origins: '{o}' is not an origin (scheme://host[:port], or `*` alone for any)"
                    )),
                }
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Cors::List)
    }

    pub fn header_read_timeout(&self) -> Duration {
        ServeConfig::secs(self.header_read_timeout_s)
    }

    pub fn db_acquire_timeout(&self) -> Duration {
        ServeConfig::secs(self.db_acquire_timeout_s)
    }

    pub fn secs(v: f64) -> Duration {
        Duration::from_secs_f64(v.max(0.0))
    }
}

/// Which origins CORS allows.
#[derive(Debug, Clone, PartialEq)]
pub enum Cors {
    Any,
    List(Vec<axum::http::HeaderValue>),
}
