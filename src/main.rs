//! The `skylight` command line: parses the arguments, runs the command
//! ([`skylight::cli::run`]) and maps its error to the exit status (0 ok, 1 runtime failure,
//! 2 bad input or arguments; see `docs/SCENE_FORMAT.md`).

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = skylight::cli::Cli::parse();
    if !matches!(cli.command, skylight::cli::Command::Preview(_)) {
        // Before any thread exists: it sets an environment variable.
        skylight::gpu::quiet_window_system_for_compute();
    }
    match skylight::cli::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("skylight: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
