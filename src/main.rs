//! The `skylight` command line: parses arguments, calls the library, maps errors to exit
//! codes (0 ok, 1 runtime failure, 2 bad input or arguments; see `docs/SCENE_FORMAT.md`).

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use skylight::backend::{self, Backend, Resolved};
use skylight::{output, points, scene, Error, Result};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Exact sky-light illuminance in rooms (Nishita & Nakamae 1986).
#[derive(Parser, Debug)]
#[command(name = "skylight", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Illuminance and daylight factor at given points.
    Points {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Input CSV with header x,y,z,nx,ny,nz (point and surface normal).
        #[arg(long = "points", value_name = "IN.csv")]
        points: PathBuf,
        /// Output CSV; standard output when absent.
        #[arg(short = 'o', long = "output", value_name = "OUT.csv")]
        output: Option<PathBuf>,
        /// Where to compute.
        #[arg(long, value_enum, default_value_t = Backend::Auto)]
        backend: Backend,
    },
    /// Validate a scene and print what it contains and what the computation needs and skips.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("skylight: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Points {
            scene,
            points,
            output,
            backend,
        } => cmd_points(&scene, &points, output.as_deref(), backend),
        Command::Check { scene } => cmd_check(&scene),
    }
}

/// Loads a scene; a scene file that does not exist is a bad argument (exit status 2).
fn load_scene(path: &Path) -> Result<scene::Scene> {
    scene::load(path).map_err(|e| match e {
        Error::Io { ref source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            Error::Usage(format!("{}: scene file not found", path.display()))
        }
        e => e,
    })
}

/// A progress bar on standard error, drawn only when standard error is a terminal.
fn progress(len: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(what.to_string());
    bar
}

fn write_output(path: Option<&Path>, bytes: &[u8]) -> Result<()> {
    match path {
        Some(p) => output::write_atomic(p, bytes),
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(bytes)
                .and_then(|()| out.flush())
                .map_err(|source| Error::Io {
                    path: PathBuf::from("<stdout>"),
                    source,
                })
        }
    }
}

fn cmd_points(
    scene_path: &Path,
    points_path: &Path,
    out: Option<&Path>,
    backend: Backend,
) -> Result<()> {
    if let Some(o) = out {
        output::check_output_path(o)?;
    }
    let scene = load_scene(scene_path)?;
    let pts = points::read_points(points_path)?;
    points::check_inside_room(&scene, &pts)?;
    let selection = backend::select(backend)?;
    if let Some(note) = &selection.note {
        eprintln!("skylight: {note}");
    }
    let results = match selection.resolved {
        Resolved::Cpu => {
            let bar = progress(pts.points.len() as u64, "points");
            let r = points::compute_points_with(&scene, &pts.points, || bar.inc(1));
            bar.finish_and_clear();
            r
        }
    };
    write_output(
        out,
        points::format_results(&pts.points, &results).as_bytes(),
    )
}

fn cmd_check(scene_path: &Path) -> Result<()> {
    let scene = load_scene(scene_path)?;
    write_output(None, output::scene_summary(&scene).as_bytes())
}
