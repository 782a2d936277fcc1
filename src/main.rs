use clap::Parser;
use dcr::cli::{Cli, execute};
use std::io::Write;

fn main() {
    let cli = Cli::parse();
    // One-shot commands keep stderr for errors; `RUST_LOG=info` shows timings.
    dcr::telemetry::init(cli.log_json, "warn");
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
