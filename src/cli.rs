//! The `dcr` command line: `run` a job document, print a `preset`.

use crate::domain::Limits;
use crate::input::{ValidationError, presets};
use crate::kinds::{self, Failure};
use clap::{Parser, Subcommand};
use std::io::Read;
use std::path::PathBuf;

#[derive(Debug, Parser)]
#[command(
    name = "dcr",
    version,
    about = "Balancing and vibration analysis of double crank-rocker engines"
)]
pub struct Cli {
    /// Log as JSON lines on stderr.
    #[arg(long, global = true, env = "DCR_LOG_JSON")]
    pub log_json: bool,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a job document and print the result document as JSON on stdout.
    Run {
        /// Path of the job document, or `-` for standard input.
        job: PathBuf,
        /// Pretty-print the result.
        #[arg(long)]
        pretty: bool,
    },
    /// Print a built-in preset (a complete job document).
    Preset {
        /// Preset name: `paper`.
        name: String,
    },
    /// Serve the HTTP API with its durable job queue and workers.
    Serve(Box<crate::service::config::ServeConfig>),
    /// Print the OpenAPI document (the committed copy is `openapi/openapi.json`).
    Openapi,
}

/// Why a command failed; `exit_code` tells the shell.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error("{0}")]
    Invalid(#[from] ValidationError),
    #[error("cannot read {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("unknown preset '{0}'; known presets: paper")]
    UnknownPreset(String),
    #[error("cannot write the result: {0}")]
    Write(#[from] serde_json::Error),
    #[error("{0}")]
    Run(#[from] Failure),
}

impl CliError {
    /// 2 for input the user must fix, 1 for anything else.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Invalid(_) | CliError::UnknownPreset(_) | CliError::Read { .. } => 2,
            CliError::Write(_) | CliError::Run(_) => 1,
        }
    }
}

fn read_input(path: &PathBuf) -> Result<String, CliError> {
    let shown = path.display().to_string();
    if shown == "-" {
        let mut text = String::new();
        std::io::stdin()
            .read_to_string(&mut text)
            .map_err(|source| CliError::Read {
                path: shown,
                source,
            })?;
        Ok(text)
    } else {
        std::fs::read_to_string(path).map_err(|source| CliError::Read {
            path: shown,
            source,
        })
    }
}

/// Executes one command, returning what goes to stdout.
pub fn execute(command: &Command) -> Result<String, CliError> {
    match command {
        Command::Run { job, pretty } => {
            let text = read_input(job)?;
            let job = kinds::accept_text(&text, &Limits::default())?;
            let span = tracing::info_span!("run", kind = job.kind().as_str());
            let _guard = span.enter();
            let started = std::time::Instant::now();
            let result = job.run(&crate::pipeline::Control::default())?;
            tracing::info!(
                elapsed_ms = started.elapsed().as_secs_f64() * 1e3,
                "job finished"
            );
            let out = if *pretty {
                serde_json::to_string_pretty(&result)?
            } else {
                result.to_json(job.cost().result_bytes)?
            };
            Ok(out)
        }
        Command::Preset { name } => presets::preset(name)
            .map(|p| p.trim_end().to_string())
            .ok_or_else(|| CliError::UnknownPreset(name.clone())),
        Command::Serve(_) => unreachable!("`serve` runs in main on the async runtime"),
        Command::Openapi => Ok(crate::service::http::openapi::document_text()
            .trim_end()
            .to_string()),
    }
}
