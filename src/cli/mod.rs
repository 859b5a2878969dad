//! The `skylight` command line: [`args`] parses and validates the arguments once,
//! [`commands`] runs each command through the pipeline's stages, [`progress`] draws the
//! progress bar. `src/main.rs` only calls [`run`] and maps its error to the exit status
//! (0 ok, 1 runtime failure, 2 bad input or arguments; see `docs/SCENE_FORMAT.md`).

pub mod args;
pub mod commands;
pub mod progress;

pub use args::{Cli, Command};

/// Runs one parsed command line.
pub fn run(cli: Cli) -> crate::Result<()> {
    match cli.command {
        Command::Points(a) => commands::points(a),
        Command::Render(a) => commands::render(a.validated()?),
        Command::Figure5(a) => commands::figure5(a),
        Command::Bench(a) => commands::bench(a),
        Command::Check { scene, solve } => commands::check(&scene, solve),
        Command::Grid(a) => commands::grid(&a),
        Command::Preview(a) => crate::preview::run(a),
        Command::Vsc(a) => commands::vsc(a),
        Command::Sunlight(a) => commands::sunlight(a),
        Command::Compare(a) => commands::compare(a),
    }
}
