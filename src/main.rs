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
    /// Offscreen image of the scene's camera.
    Render {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Output PNG.
        #[arg(short = 'o', long = "output", value_name = "OUT.png")]
        output: PathBuf,
        /// Also write the illuminance (lux) as a Radiance RGBE picture.
        #[arg(long, value_name = "OUT.hdr")]
        hdr: Option<PathBuf>,
        /// Where to compute.
        #[arg(long, value_enum, default_value_t = Backend::Auto)]
        backend: Backend,
        /// Luminance (cd/m²) shown as white; default: automatic (99th percentile of the
        /// surfaces in view).
        #[arg(long, value_name = "CD_PER_M2")]
        exposure: Option<f64>,
        /// Print timings and counts on standard error.
        #[arg(long)]
        stats: bool,
        /// Overlay daylight-factor colour bands and a colour scale along the bottom.
        #[arg(long)]
        df: bool,
        /// Band thresholds in percent for --df (ascending).
        #[arg(long, value_delimiter = ',', value_name = "PERCENT,...")]
        bands: Option<Vec<f64>>,
        /// Also write the daylight factor (percent) as a Radiance RGBE picture.
        #[arg(long, value_name = "OUT.hdr")]
        hdr_df: Option<PathBuf>,
        /// How the interreflected light of a pixel is found: from its patch's corners
        /// (the seed paper's interpolation), or by the exact gather at every pixel (slow).
        #[arg(long, value_enum, default_value_t = skylight::render::IndirectMode::Interpolated)]
        indirect: skylight::render::IndirectMode,
    },
    /// The seed paper's figure 5: the computer room (a) without and (b) with the outdoor
    /// building, eave and ground, and (c), (d) their daylight-factor bands.
    Figure5 {
        /// Scene of case (a).
        #[arg(long, default_value = "scenes/computer-room-a.toml")]
        a: PathBuf,
        /// Scene of case (b).
        #[arg(long, default_value = "scenes/computer-room.toml")]
        b: PathBuf,
        /// Directory for fig5a.png … fig5d.png (must exist).
        #[arg(long, default_value = ".")]
        out: PathBuf,
        /// Where to compute.
        #[arg(long, value_enum, default_value_t = Backend::Auto)]
        backend: Backend,
    },
    /// Run time against error: GPU kernels vs the f64 CPU reference, per scene.
    Bench {
        /// Scene files (default: every scene in scenes/).
        scenes: Vec<PathBuf>,
        /// Image size (square).
        #[arg(long, default_value_t = 512)]
        size: u32,
        /// Timed repeats of the GPU render (after one warm-up).
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        /// Also write the table as CSV.
        #[arg(long, value_name = "OUT.csv")]
        csv: Option<PathBuf>,
        /// Leave out the interreflection table (patches, times, interpolated and exact
        /// indirect against a converged half-patch-size solution).
        #[arg(long)]
        no_interreflection: bool,
        /// Also compare exact evaluation with Monte Carlo (16 … 65536 rays per point) on
        /// each scene's work-plane grid, writing the table as CSV and a log-log plot here
        /// (OUT_DIR/bench-montecarlo.csv, OUT_DIR/bench-montecarlo.png).
        #[arg(long, value_name = "OUT_DIR")]
        montecarlo: Option<PathBuf>,
    },
    /// Validate a scene and print what it contains and what the computation needs and skips.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
    },
    /// Daylight factor on a horizontal work plane: CSV, summary statistics, JSON, plan PNG.
    Grid(skylight::grid::GridArgs),
    /// Realtime preview window: walk through the room, DF bands, picked values.
    Preview(skylight::preview::PreviewArgs),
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
        Command::Figure5 { a, b, out, backend } => cmd_figure5(&a, &b, &out, backend),
        Command::Grid(args) => cmd_grid(&args),
        Command::Preview(args) => skylight::preview::run(args),
        Command::Bench {
            scenes,
            size,
            repeat,
            csv,
            no_interreflection,
            montecarlo,
        } => cmd_bench(
            scenes,
            size,
            repeat,
            csv.as_deref(),
            !no_interreflection,
            montecarlo.as_deref(),
        ),
        Command::Render {
            scene,
            output,
            hdr,
            backend,
            exposure,
            stats,
            df,
            bands,
            hdr_df,
            indirect,
        } => {
            let outputs = RenderOutputs {
                indirect,
                png: output,
                hdr,
                hdr_df,
                df,
                bands,
            };
            cmd_render(&scene, &outputs, backend, exposure, stats)
        }
    }
}

/// Loads a scene; a scene file that does not exist is a bad argument (exit status 2), one
/// whose coordinates f64 cannot resolve a runtime limit (exit status 1).
fn load_scene(path: &Path) -> Result<scene::Scene> {
    let scene = scene::load(path).map_err(|e| match e {
        Error::Io { ref source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            Error::Usage(format!("{}: scene file not found", path.display()))
        }
        e => e,
    })?;
    scene.check_precision()?;
    Ok(scene)
}

/// The scene's interreflection solution (cached per scene content), with a progress bar.
fn solve_interreflection(
    scene: &scene::Scene,
) -> Result<std::sync::Arc<skylight::radiosity::Solution>> {
    let bar = progress(0, "interreflection");
    let report = |stage: &str, done: u64, total: u64| {
        bar.set_message(stage.to_string());
        bar.set_length(total);
        bar.set_position(done);
    };
    let s = skylight::radiosity::Solution::cached(scene, report);
    bar.finish_and_clear();
    s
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
    let (mut results, single) = match selection.resolved {
        Resolved::Cpu => {
            let bar = progress(pts.points.len() as u64, "points");
            let r = points::compute_points_with(&scene, &pts.points, || bar.inc(1));
            bar.finish_and_clear();
            (r, false)
        }
        Resolved::Gpu(ctx) => {
            let eval = skylight::gpu::GpuEvaluator::new(&ctx, &scene);
            let pairs: Vec<_> = pts.points.iter().map(|p| (p.p, p.n)).collect();
            let (direct, stats) = eval.evaluate_points(&pairs)?;
            if stats.overflowed > 0 {
                eprintln!(
                    "skylight: {} of {} points were flagged by the GPU kernel and computed on the CPU in f64 ({})",
                    stats.overflowed,
                    pairs.len(),
                    stats.flags
                );
            }
            let e_h = scene.sky.horizontal_illuminance();
            (
                direct
                    .into_iter()
                    .map(|d| points::PointResult::new(d, 0.0, e_h))
                    .collect(),
                true,
            )
        }
    };
    let solution = solve_interreflection(&scene)?;
    let pairs: Vec<_> = pts.points.iter().map(|p| (p.p, p.n)).collect();
    points::add_indirect(
        &solution,
        scene.sky.horizontal_illuminance(),
        &pairs,
        &mut results,
    );
    write_output(
        out,
        points::format_results(&pts.points, &results, single).as_bytes(),
    )
}

fn cmd_grid(args: &skylight::grid::GridArgs) -> Result<()> {
    use skylight::grid;
    let opts = grid::Options::from_args(args)?;
    let scene = load_scene(&args.scene)?;
    let g = grid::Grid::new(&scene, &opts.plane)?;
    let selection = backend::select(args.backend)?;
    if let Some(note) = &selection.note {
        eprintln!("skylight: {note}");
    }
    let solution = solve_interreflection(&scene)?;
    if let Some(note) = grid::interreflection_note(&solution) {
        eprintln!("skylight: {note}");
    }
    let bar = progress(g.used() as u64, "grid");
    let values = grid::evaluate(&scene, &g, &selection.resolved, &solution, || bar.inc(1))?;
    bar.finish_and_clear();
    if values.overflowed > 0 {
        eprintln!(
            "skylight: {} of {} grid points were flagged by the GPU kernel and computed on the CPU in f64",
            values.overflowed,
            g.used()
        );
    }
    grid::write_outputs(&scene, &g, &values, &opts)
}

fn cmd_check(scene_path: &Path) -> Result<()> {
    let scene = load_scene(scene_path)?;
    let mut text = output::scene_summary(&scene);
    let solution = solve_interreflection(&scene)?;
    if solution.is_active() {
        text.push_str(&format!(
            "interreflection solution:\n  {}\n  {}\n  mean indirect illuminance over the patches: {:.3} lux\n",
            solution.stats(),
            solution.flux(),
            solution.mean_indirect()
        ));
    }
    write_output(None, text.as_bytes())
}

/// What `render` writes.
struct RenderOutputs {
    png: PathBuf,
    hdr: Option<PathBuf>,
    hdr_df: Option<PathBuf>,
    df: bool,
    bands: Option<Vec<f64>>,
    indirect: skylight::render::IndirectMode,
}

fn cmd_render(
    scene_path: &Path,
    outs: &RenderOutputs,
    backend: Backend,
    exposure: Option<f64>,
    stats: bool,
) -> Result<()> {
    use skylight::render::{df, tonemap};
    for p in [Some(&outs.png), outs.hdr.as_ref(), outs.hdr_df.as_ref()]
        .into_iter()
        .flatten()
    {
        output::check_output_path(p)?;
    }
    let exposure = match exposure {
        None => tonemap::Exposure::Auto,
        Some(w) if w.is_finite() && w > 0.0 => tonemap::Exposure::White(w),
        Some(w) => {
            return Err(Error::Usage(format!(
                "--exposure must be a positive luminance, found {w}"
            )))
        }
    };
    let bands = outs
        .bands
        .clone()
        .unwrap_or_else(|| df::DEFAULT_BANDS.to_vec());
    if bands.is_empty()
        || bands.iter().any(|b| !b.is_finite() || *b < 0.0)
        || bands.windows(2).any(|w| w[0] >= w[1])
    {
        return Err(Error::Usage(format!(
            "--bands must be ascending, finite, non-negative percentages, found {bands:?}"
        )));
    }
    let scene = load_scene(scene_path)?;
    if scene.camera.is_none() {
        return Err(Error::scene(
            scene_path.display(),
            "camera",
            "render needs a [camera] section",
        ));
    }
    let selection = backend::select(backend)?;
    if let Some(note) = &selection.note {
        eprintln!("skylight: {note}");
    }
    let engine = match &selection.resolved {
        Resolved::Cpu => skylight::render::job::Engine::Cpu,
        Resolved::Gpu(ctx) => skylight::render::job::Engine::Gpu(ctx),
    };
    let bar = progress(0, "render");
    let report = |stage: &str, done: u64, total: u64| {
        bar.set_message(stage.to_string());
        bar.set_length(total);
        bar.set_position(done);
    };
    let rendered = skylight::render::job::render_scene(&scene, &engine, outs.indirect, &report)?;
    bar.finish_and_clear();
    let frame = rendered.frame;
    let e_h = scene.sky.horizontal_illuminance();
    let (rgb, height) =
        skylight::render::job::image(&frame, e_h, exposure, outs.df.then_some(&bands[..]));
    tonemap::write_png(&outs.png, frame.width, height, &rgb)?;
    if let Some(h) = &outs.hdr {
        tonemap::write_hdr(h, frame.width, frame.height, &tonemap::illuminance(&frame))?;
    }
    if let Some(h) = &outs.hdr_df {
        let dfs: Vec<f64> = df::pixel_df(&frame, e_h)
            .into_iter()
            .map(|d| d.unwrap_or(0.0))
            .collect();
        tonemap::write_hdr(h, frame.width, frame.height, &dfs)?;
    }
    if stats {
        let s = &frame.stats;
        eprintln!(
            "skylight: {}x{} on {}: classification {:.3} s, kernels {:.3} s, total {:.3} s, {} samples flagged and recomputed on the CPU in f64 ({})",
            frame.width,
            frame.height,
            s.backend,
            s.classify_time.as_secs_f64(),
            s.kernel_time.as_secs_f64(),
            s.total_time.as_secs_f64() + s.classify_time.as_secs_f64(),
            s.overflowed,
            s.flags
        );
    }
    Ok(())
}

fn cmd_bench(
    mut scenes: Vec<PathBuf>,
    size: u32,
    repeat: usize,
    csv: Option<&Path>,
    interreflection: bool,
    montecarlo: Option<&Path>,
) -> Result<()> {
    if let Some(c) = csv {
        output::check_output_path(c)?;
    }
    if let Some(d) = montecarlo {
        output::check_output_path(&d.join("bench-montecarlo.csv"))?;
    }
    if !(1..=16384).contains(&size) {
        return Err(Error::Usage(format!(
            "--size must be 1 to 16384, found {size}"
        )));
    }
    if scenes.is_empty() {
        let dir = Path::new("scenes");
        let entries = std::fs::read_dir(dir).map_err(|source| Error::Io {
            path: dir.into(),
            source,
        })?;
        scenes = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().map(|x| x == "toml").unwrap_or(false))
            .collect();
        scenes.sort();
    }
    let loaded: Vec<(String, scene::Scene)> = scenes
        .iter()
        .map(|p| {
            Ok((
                p.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default(),
                load_scene(p)?,
            ))
        })
        .collect::<Result<_>>()?;
    let ctx = skylight::gpu::GpuContext::new()?;
    let adapter = ctx.describe();
    let bar = progress(loaded.len() as u64, "bench");
    let mut rows = Vec::new();
    for (name, s) in &loaded {
        rows.push(skylight::bench::bench_render(&ctx, name, s, size, repeat)?);
        bar.inc(1);
    }
    bar.finish_and_clear();
    print!("{}", skylight::bench::format_table(&adapter, &rows));
    if let Some(c) = csv {
        output::write_atomic(c, skylight::bench::format_csv(&adapter, &rows).as_bytes())?;
    }
    if interreflection {
        let mut ir = Vec::new();
        for (name, s) in &loaded {
            if let Some(r) = skylight::bench::bench_interreflection(name, s)? {
                ir.push(r);
            }
        }
        println!();
        print!("{}", skylight::bench::format_interreflection_table(&ir));
    }
    if let Some(dir) = montecarlo {
        let mut rows = Vec::new();
        for (name, s) in &loaded {
            rows.extend(skylight::bench::bench_montecarlo(
                &ctx,
                name,
                s,
                &[16, 64, 256, 1024, 4096, 16384, 65536],
                &[16, 64, 256, 1024, 4096],
            )?);
        }
        println!();
        print!("{}", skylight::bench::format_montecarlo(&rows));
        output::write_atomic(
            &dir.join("bench-montecarlo.csv"),
            skylight::bench::format_montecarlo_csv(&rows).as_bytes(),
        )?;
        let plot = skylight::bench::montecarlo_plot(&rows);
        let h = (plot.len() / (800 * 3)) as u32;
        skylight::render::tonemap::write_png(&dir.join("bench-montecarlo.png"), 800, h, &plot)?;
    }
    Ok(())
}

fn cmd_figure5(a: &Path, b: &Path, out: &Path, backend: Backend) -> Result<()> {
    use skylight::render::job;
    let names = ["fig5a.png", "fig5b.png", "fig5c.png", "fig5d.png"];
    for n in names {
        output::check_output_path(&out.join(n))?;
    }
    let scenes = [load_scene(a)?, load_scene(b)?];
    for (s, p) in scenes.iter().zip([a, b]) {
        if s.camera.is_none() {
            return Err(Error::scene(
                p.display(),
                "camera",
                "figure5 needs a [camera] section",
            ));
        }
    }
    let selection = backend::select(backend)?;
    if let Some(note) = &selection.note {
        eprintln!("skylight: {note}");
    }
    let engine = match &selection.resolved {
        Resolved::Cpu => job::Engine::Cpu,
        Resolved::Gpu(ctx) => job::Engine::Gpu(ctx),
    };
    let bar = progress(0, "figure 5");
    let report = |stage: &str, done: u64, total: u64| {
        bar.set_message(stage.to_string());
        bar.set_length(total);
        bar.set_position(done);
    };
    let mut ceiling = Vec::new();
    for (k, scene) in scenes.iter().enumerate() {
        let r = job::render_scene(
            scene,
            &engine,
            skylight::render::IndirectMode::Interpolated,
            &report,
        )?;
        let e_h = scene.sky.horizontal_illuminance();
        let exposure = skylight::render::tonemap::Exposure::Auto;
        let bands = skylight::render::df::DEFAULT_BANDS;
        let (shaded, h) = job::image(&r.frame, e_h, exposure, None);
        skylight::render::tonemap::write_png(&out.join(names[k]), r.frame.width, h, &shaded)?;
        let (banded, h) = job::image(&r.frame, e_h, exposure, Some(bands));
        skylight::render::tonemap::write_png(&out.join(names[k + 2]), r.frame.width, h, &banded)?;
        let mean = job::mean_df(&r.frame, e_h);
        let label = ["a", "b"][k];
        let stats = r.solution.stats();
        println!(
            "({label}) {}: mean DF {mean:.3} % over the surfaces in view; interreflection: {} patches, {} bounces",
            scene.name.as_deref().unwrap_or("scene"),
            stats.patches,
            stats.orders
        );
        println!(
            "({}) daylight-factor bands of ({label}): mean DF {mean:.3} %",
            ["c", "d"][k]
        );
        ceiling.push(job::mean_ceiling_luminance(scene, &r.frame));
    }
    bar.finish_and_clear();
    if let [Some(ca), Some(cb)] = ceiling[..] {
        println!(
            "mean ceiling luminance: (a) {ca:.2} cd/m², (b) {cb:.2} cd/m² — (b) is {} on the ceiling than (a){}",
            if cb < ca { "darker" } else { "brighter" },
            if cb < ca { ", as the paper reports" } else { ", unlike the paper's figure" }
        );
    }
    println!(
        "wrote {}",
        names.map(|n| out.join(n).display().to_string()).join(", ")
    );
    Ok(())
}
