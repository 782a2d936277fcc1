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
}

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

    /// Rejects settings the service cannot run with, naming the flag.
    pub fn check(&self) -> Result<(), String> {
        let positive = [
            ("--lease-s", self.lease_s),
            ("--job-timeout-s", self.job_timeout_s),
            ("--max-wait-s", self.max_wait_s),
        ];
        for (flag, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{flag} must be a number of seconds > 0, got {v}"));
            }
        }
        if !(self.shutdown_grace_s.is_finite() && self.shutdown_grace_s >= 0.0) {
            return Err(format!(
                "--shutdown-grace-s must be >= 0, got {}",
                self.shutdown_grace_s
            ));
        }
        if !(self.retention_days.is_finite() && self.retention_days >= 0.0) {
            return Err(format!(
                "--retention-days must be >= 0 (0 keeps finished jobs forever), got {}",
                self.retention_days
            ));
        }
        if self.max_attempts < 1 {
            return Err(format!(
                "--max-attempts must be >= 1, got {}",
                self.max_attempts
            ));
        }
        if self.max_queue_depth < 1 || self.max_body_bytes == 0 {
            return Err("--max-queue-depth and --max-body-bytes must be >= 1".into());
        }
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
                _ => Err(format!("auth token entry '{e}' is not TOKEN=TENANT")),
            })
            .collect::<Result<HashMap<_, _>, _>>()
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

    pub fn secs(v: f64) -> Duration {
        Duration::from_secs_f64(v.max(0.0))
    }
}
