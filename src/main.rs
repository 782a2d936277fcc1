use clap::Parser;
use dcr::cli::{Cli, Command, execute};
use std::io::Write;

fn main() {
    dcr::tune_allocator();
    let cli = Cli::parse();
    if let Command::Serve(config) = cli.command {
        // A setting the service cannot run with is a usage error, as clap's own are.
        if let Err(e) = config.check() {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
        dcr::service::telemetry::init(cli.log_json, "info");
        let runtime = tokio::runtime::Runtime::new().expect("the async runtime starts");
        if let Err(e) = runtime.block_on(dcr::service::server::serve(*config)) {
            tracing::error!(error = format!("{e:#}"), "dcr serve failed");
            eprintln!("error: {e:#}");
            std::process::exit(1);
        }
        return;
    }
    // One-shot commands keep stderr for errors; `RUST_LOG=info` shows timings.
    dcr::service::telemetry::init(cli.log_json, "warn");
    match execute(&cli.command) {
        Ok(mut out) => {
            // One write with its newline: stdout is line-buffered, and a document written
            // before its newline was scanned end to end for one (a 300 KB result).
            out.push('\n');
            // A closed pipe (`dcr run job.json | head`) is not an error worth a panic.
            let _ = std::io::stdout().lock().write_all(out.as_bytes());
        }
        Err(e) => {
            eprint!("error: {e}");
            if !e.to_string().ends_with('\n') {
                eprintln!();
            }
            std::process::exit(e.exit_code());
        }
    }
}
