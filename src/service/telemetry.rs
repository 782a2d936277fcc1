//! Logging through `tracing`, to stderr so that stdout carries only results.

use tracing_subscriber::EnvFilter;

/// Installs the global subscriber: `RUST_LOG` filters (else `default_level`), `json`
/// selects one JSON object per line.
pub fn init(json: bool, default_level: &str) {
    let filter =
        EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(default_level));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr);
    // A second init (tests) keeps the first subscriber.
    let _ = if json {
        builder.json().try_init()
    } else {
        builder.try_init()
    };
}
