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
        Ok(out) => {
            let mut stdout = std::io::stdout().lock();
            // A closed pipe (`dcr run job.json | head`) is not an error worth a panic.
            let _ = writeln!(stdout, "{out}");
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
