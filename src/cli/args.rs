//! The command line's arguments (clap) and their validation: each command's arguments are
//! checked once, before any work, into one struct the command then reads — output paths
//! (never over a non-regular file), numbers in range, band thresholds. A bad argument is
//! [`Error::Usage`] (exit status 2).

use crate::backend::Backend;
use crate::output::{check_outputs, check_picture_name, PictureFormat, Prepared};
use crate::render::{df, tonemap::Exposure, IndirectMode};
use crate::{Error, Result};
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};

/// Exact sky-light illuminance in rooms (Nishita & Nakamae 1986).
#[derive(Parser, Debug)]
#[command(name = "skylight", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Illuminance and daylight factor at given points.
    Points(PointsArgs),
    /// Offscreen image of the scene's camera.
    Render(RenderArgs),
    /// The seed paper's figure 5: the computer room (a) without and (b) with the outdoor
    /// building, eave and ground, and (c), (d) their daylight-factor bands.
    Figure5(Figure5Args),
    /// Run time against error: GPU kernels vs the f64 CPU reference, per scene.
    Bench(BenchArgs),
    /// Validate a scene and print what it contains and what the computation needs and skips.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Also run the interreflection solve and print its counts, times and energy
        /// balance (slow: the time the verdict estimates).
        #[arg(long)]
        solve: bool,
    },
    /// Daylight factor on a horizontal work plane: CSV, summary statistics, JSON, plan PNG.
    Grid(crate::grid::GridArgs),
    /// Realtime preview window: walk through the room, DF bands, picked values.
    Preview(crate::preview::PreviewArgs),
    /// Vertical sky component (BR 209) at points on or outside the facades.
    Vsc(VscArgs),
    /// Before and after (BR 209): the same room and windows under the existing and the
    /// proposed exterior objects; VSC per window, no-sky line and mean DF per room.
    Compare(CompareArgs),
    /// Exposure to sunlight (EN 17037): hours of visible sun disc on one day at points in
    /// the room, and the level reached.
    Sunlight(SunlightArgs),
}

/// `skylight sunlight`.
#[derive(Args, Debug)]
pub struct SunlightArgs {
    /// The scene file (TOML); it needs a [site] section.
    pub scene: PathBuf,
    /// The day, YYYY-MM-DD (EN 17037: a day between 1 February and 21 March).
    #[arg(long, value_name = "YYYY-MM-DD")]
    pub date: String,
    /// Input CSV with header x,y,z,nx,ny,nz (points in the room; the normal is echoed, not
    /// used); default: the centre of each window, on its inner surface.
    #[arg(long = "points", value_name = "P.csv")]
    pub points: Option<PathBuf>,
    /// Output CSV; standard output when absent.
    #[arg(short = 'o', long = "output", value_name = "OUT.csv")]
    pub output: Option<PathBuf>,
    /// Sampling step in minutes (a divisor of 1440, at most 60).
    #[arg(long = "step-minutes", value_name = "N", default_value_t = crate::metrics::sunlight::DEFAULT_STEP_MINUTES)]
    pub step_minutes: u32,
    /// The sun counts only at or above this apparent altitude, degrees (0 to 90; EN 17037
    /// sets it by site: see docs/sunlight.md).
    #[arg(long = "min-altitude", value_name = "DEG", default_value_t = crate::metrics::sunlight::DEFAULT_MIN_ALTITUDE_DEG)]
    pub min_altitude: f64,
}

/// `skylight sunlight`'s arguments, checked.
pub(crate) struct SunlightJob {
    /// The scene file.
    pub scene: PathBuf,
    /// The points file, if given.
    pub points: Option<PathBuf>,
    /// The output file, if given.
    pub output: Option<PathBuf>,
    /// The day and its sampling.
    pub day: crate::metrics::sunlight::DayOptions,
}

impl SunlightArgs {
    /// Checks the date (a real one), the step (divides a day, 1 … 60 minutes), the minimum
    /// altitude (0 … 90°) and the output path (neither the scene nor the points file).
    pub(crate) fn validated(self) -> Result<SunlightJob> {
        let date = crate::metrics::sun::CivilDate::parse(&self.date)
            .map_err(|m| Error::Usage(format!("--date: {m}")))?;
        let step = self.step_minutes;
        if !(1..=60).contains(&step) || 1440 % step != 0 {
            return Err(Error::Usage(format!(
                "--step-minutes must divide a day (1440 minutes) and be 1 to 60, found {step}"
            )));
        }
        let alt = self.min_altitude;
        if !(0.0..=90.0).contains(&alt) {
            return Err(Error::Usage(format!(
                "--min-altitude must be a number of degrees from 0 to 90, found {alt}"
            )));
        }
        if let Some(o) = &self.output {
            let mut inputs: Vec<&Path> = vec![&self.scene];
            inputs.extend(self.points.as_deref());
            check_outputs(&inputs, &[o])?;
        }
        Ok(SunlightJob {
            scene: self.scene,
            points: self.points,
            output: self.output,
            day: crate::metrics::sunlight::DayOptions {
                date,
                step_minutes: step,
                min_altitude_deg: alt,
            },
        })
    }
}

/// `skylight vsc`.
#[derive(Args, Debug)]
pub struct VscArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Input CSV with header x,y,z,nx,ny,nz (points on or outside a facade, normals
    /// pointing out); default: the outside centre of each window.
    #[arg(long = "points", value_name = "P.csv")]
    pub points: Option<PathBuf>,
    /// Output CSV; standard output when absent.
    #[arg(short = 'o', long = "output", value_name = "OUT.csv")]
    pub output: Option<PathBuf>,
}

impl VscArgs {
    /// Checks the output path: a possible file, neither the scene nor the points file.
    pub(crate) fn validated(self) -> Result<Self> {
        if let Some(o) = &self.output {
            let mut inputs: Vec<&Path> = vec![&self.scene];
            inputs.extend(self.points.as_deref());
            check_outputs(&inputs, &[o])?;
        }
        Ok(self)
    }
}

/// `skylight points`.
#[derive(Args, Debug)]
pub struct PointsArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Input CSV with header x,y,z,nx,ny,nz (point and surface normal).
    #[arg(long = "points", value_name = "IN.csv")]
    pub points: PathBuf,
    /// Output CSV; standard output when absent.
    #[arg(short = 'o', long = "output", value_name = "OUT.csv")]
    pub output: Option<PathBuf>,
    /// Where to compute.
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
}

impl PointsArgs {
    /// Checks the output path: a possible file, neither the scene nor the points file.
    pub(crate) fn validated(self) -> Result<Self> {
        if let Some(o) = &self.output {
            check_outputs(&[&self.scene, &self.points], &[o])?;
        }
        Ok(self)
    }
}

/// `skylight render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Output PNG.
    #[arg(short = 'o', long = "output", value_name = "OUT.png")]
    pub output: PathBuf,
    /// Also write the luminance picture: a Radiance picture of the radiance (L / 179 per
    /// channel, `pvalue -o -b` × 179 is cd/m²) with the camera's VIEW, as rpict writes.
    #[arg(long, value_name = "OUT.hdr")]
    pub hdr: Option<PathBuf>,
    /// Also write the illuminance picture: a Radiance picture of the irradiance (E / 179,
    /// × 179 is lux) on the surfaces in view, as `rpict -i` writes (0 elsewhere).
    #[arg(long, value_name = "OUT.hdr")]
    pub hdr_illuminance: Option<PathBuf>,
    /// Where to compute.
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
    /// Luminance (cd/m²) shown as white; default: automatic (99th percentile of the
    /// surfaces in view).
    #[arg(long, value_name = "CD_PER_M2")]
    pub exposure: Option<f64>,
    /// Print timings and counts on standard error.
    #[arg(long)]
    pub stats: bool,
    /// Overlay the daylight-factor bands and their legend along the bottom: `bands`
    /// (tinted, the default when `--df` has no value) or `contours` (labelled lines on
    /// the grey image). Write `--df` alone after the scene or before another option.
    #[arg(long, value_enum, value_name = "STYLE", num_args = 0..=1, default_missing_value = "bands")]
    pub df: Option<df::DfStyle>,
    /// Band thresholds in percent for --df (ascending).
    #[arg(long, value_delimiter = ',', value_name = "PERCENT,...")]
    pub bands: Option<Vec<f64>>,
    /// Also write the daylight factor (percent) as a Radiance RGBE picture.
    #[arg(long, value_name = "OUT.hdr")]
    pub hdr_df: Option<PathBuf>,
    /// How the interreflected light of a pixel is found: from its patch's corners
    /// (the seed paper's interpolation), or by the exact gather at every pixel (slow).
    #[arg(long, value_enum, default_value_t = IndirectMode::Interpolated)]
    pub indirect: IndirectMode,
}

/// `skylight render`'s arguments, checked, with its output files prepared.
pub(crate) struct RenderJob {
    /// The scene file.
    pub scene: PathBuf,
    /// Output PNG.
    pub png: Prepared,
    /// Luminance picture.
    pub hdr: Option<Prepared>,
    /// Illuminance picture.
    pub hdr_illuminance: Option<Prepared>,
    /// Daylight-factor picture.
    pub hdr_df: Option<Prepared>,
    /// Where to compute.
    pub backend: Backend,
    /// Tone-mapping white.
    pub exposure: Exposure,
    /// Timings on standard error.
    pub stats: bool,
    /// The daylight-factor bands to overlay and their style (None without `--df`).
    pub bands: Option<(Vec<f64>, df::DfStyle)>,
    /// How the interreflected light of a pixel is found.
    pub indirect: IndirectMode,
}

impl RenderArgs {
    /// Checks the exposure, the bands and every output path (none may be the scene or
    /// another output), then prepares the outputs.
    pub(crate) fn validated(self) -> Result<RenderJob> {
        let exposure = Exposure::from_arg(self.exposure)?;
        let bands = self.bands.unwrap_or_else(|| df::DEFAULT_BANDS.to_vec());
        df::check_bands(&bands)?;
        let pictures = [&self.hdr, &self.hdr_illuminance, &self.hdr_df];
        let outputs: Vec<&Path> = std::iter::once(&self.output)
            .chain(pictures.into_iter().flatten())
            .map(|p| p.as_path())
            .collect();
        check_outputs(&[&self.scene], &outputs)?;
        check_picture_name(&self.output, PictureFormat::Png)?;
        for p in pictures.into_iter().flatten() {
            check_picture_name(p, PictureFormat::Radiance)?;
        }
        let prepare = |p: &Option<PathBuf>| p.as_deref().map(Prepared::new).transpose();
        Ok(RenderJob {
            png: Prepared::new(&self.output)?,
            hdr: prepare(&self.hdr)?,
            hdr_illuminance: prepare(&self.hdr_illuminance)?,
            hdr_df: prepare(&self.hdr_df)?,
            scene: self.scene,
            backend: self.backend,
            exposure,
            stats: self.stats,
            bands: self.df.map(|style| (bands, style)),
            indirect: self.indirect,
        })
    }
}

/// `skylight figure5`.
#[derive(Args, Debug)]
pub struct Figure5Args {
    /// Scene of case (a) [default: scenes/computer-room-a.toml here, else the
    /// repository's].
    #[arg(long)]
    pub a: Option<PathBuf>,
    /// Scene of case (b) [default: scenes/computer-room.toml here, else the
    /// repository's].
    #[arg(long)]
    pub b: Option<PathBuf>,
    /// Directory for fig5a.png … fig5d.png (must exist).
    #[arg(long, default_value = ".")]
    pub out: PathBuf,
    /// Where to compute.
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
    /// Luminance (cd/m²) shown as white in all four images; default: the larger of the
    /// two scenes' automatic whites (99th percentile of the surfaces in view).
    #[arg(long, value_name = "CD_PER_M2")]
    pub exposure: Option<f64>,
}

/// [`Figure5Args`] checked, with both scenes resolved.
#[derive(Debug)]
pub(crate) struct Figure5Job {
    /// Scene of case (a).
    pub(crate) a: PathBuf,
    /// Scene of case (b).
    pub(crate) b: PathBuf,
    /// Directory for the four PNGs.
    pub(crate) out: PathBuf,
    /// Where to compute.
    pub(crate) backend: Backend,
    /// The one white of the four images (automatic: the larger automatic white).
    pub(crate) exposure: Exposure,
}

impl Figure5Args {
    /// The four output files, in the order (a), (b), (c), (d).
    pub(crate) const NAMES: [&'static str; 4] =
        ["fig5a.png", "fig5b.png", "fig5c.png", "fig5d.png"];

    /// Resolves the default scenes ([`default_scenes_dir`]) and checks the four output
    /// paths (none may be one of the scenes).
    pub(crate) fn validated(self) -> Result<Figure5Job> {
        let scene = |given: Option<PathBuf>, file: &str, arg: &str| -> Result<PathBuf> {
            match given {
                Some(p) => Ok(p),
                None => Ok(default_scenes_dir(&|d| d.join(file).is_file(), file, arg)?.join(file)),
            }
        };
        let job = Figure5Job {
            a: scene(self.a, "computer-room-a.toml", "--a SCENE")?,
            b: scene(self.b, "computer-room.toml", "--b SCENE")?,
            out: self.out,
            backend: self.backend,
            exposure: Exposure::from_arg(self.exposure)?,
        };
        let outputs = job.outputs();
        let refs: Vec<&Path> = outputs.iter().map(|p| p.as_path()).collect();
        check_outputs(&[&job.a, &job.b], &refs)?;
        Ok(job)
    }
}

impl Figure5Job {
    /// The four output files, in the order (a), (b), (c), (d).
    pub(crate) fn outputs(&self) -> [PathBuf; 4] {
        Figure5Args::NAMES.map(|n| self.out.join(n))
    }
}

/// The scene directory a command uses by default: `local` when it holds what the command
/// needs, else `repo` when that does, else none. Separate from [`default_scenes_dir`] so
/// the order is testable without changing the current directory.
pub(crate) fn find_scenes_dir(
    local: &Path,
    repo: &Path,
    holds: &dyn Fn(&Path) -> bool,
) -> Option<PathBuf> {
    [local, repo]
        .into_iter()
        .find(|d| holds(d))
        .map(Path::to_path_buf)
}

/// The default scene directory: `scenes/` under the current directory if it `holds` the
/// needed files (`what`, for messages), else the repository's `scenes/` as found at
/// compile time (so `bench` and `figure5` also work when started elsewhere), saying so
/// on standard error; else [`Error::Usage`] naming the argument `arg` to pass.
pub(crate) fn default_scenes_dir(
    holds: &dyn Fn(&Path) -> bool,
    what: &str,
    arg: &str,
) -> Result<PathBuf> {
    let local = Path::new("scenes");
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    match find_scenes_dir(local, &repo, holds) {
        Some(d) => {
            if d != local {
                eprintln!(
                    "skylight: no {what} in ./scenes; using {} (pass {arg} to choose)",
                    d.display()
                );
            }
            Ok(d)
        }
        None => Err(Error::Usage(format!(
            "no {what} in ./scenes nor in {}: pass {arg}",
            repo.display()
        ))),
    }
}

/// `skylight bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Scene files (default: every scene in scenes/ here, else in the repository's
    /// scenes/).
    pub scenes: Vec<PathBuf>,
    /// Image size (square).
    #[arg(long, default_value_t = 512)]
    pub size: u32,
    /// Timed repeats of the GPU render (after one warm-up).
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Also write the table as CSV.
    #[arg(long, value_name = "OUT.csv")]
    pub csv: Option<PathBuf>,
    /// Leave out the interreflection table (patches, times, interpolated and exact
    /// indirect against a converged half-patch-size solution).
    #[arg(long)]
    pub no_interreflection: bool,
    /// Also compare exact evaluation with Monte Carlo (16 … 65536 rays per point) on
    /// each scene's work-plane grid, writing the table as CSV and a log-log plot here
    /// (OUT_DIR/bench-montecarlo.csv, OUT_DIR/bench-montecarlo.png).
    #[arg(long, value_name = "OUT_DIR")]
    pub montecarlo: Option<PathBuf>,
}

impl BenchArgs {
    /// The Monte Carlo table's file in `dir`.
    pub(crate) const MONTECARLO_CSV: &'static str = "bench-montecarlo.csv";
    /// The Monte Carlo plot's file in `dir`.
    pub(crate) const MONTECARLO_PNG: &'static str = "bench-montecarlo.png";

    /// Checks the output paths and the image size; fills in the default scene list.
    pub(crate) fn validated(mut self) -> Result<Self> {
        if self.scenes.is_empty() {
            let holds = |d: &Path| scenes_in(d).map(|v| !v.is_empty()).unwrap_or(false);
            let dir = default_scenes_dir(&holds, "scene files (*.toml)", "SCENES...")?;
            self.scenes = scenes_in(&dir)?;
        }
        let mut outputs: Vec<PathBuf> = self.csv.iter().cloned().collect();
        if let Some(d) = &self.montecarlo {
            outputs.push(d.join(Self::MONTECARLO_CSV));
            outputs.push(d.join(Self::MONTECARLO_PNG));
        }
        let outs: Vec<&Path> = outputs.iter().map(|p| p.as_path()).collect();
        let ins: Vec<&Path> = self.scenes.iter().map(|p| p.as_path()).collect();
        check_outputs(&ins, &outs)?;
        if !(1..=16384).contains(&self.size) {
            return Err(Error::Usage(format!(
                "--size must be 1 to 16384, found {}",
                self.size
            )));
        }
        Ok(self)
    }
}

/// The `.toml` files of a directory, sorted.
fn scenes_in(dir: &Path) -> Result<Vec<PathBuf>> {
    let entries = std::fs::read_dir(dir).map_err(|source| Error::Io {
        path: dir.into(),
        source,
    })?;
    let mut scenes: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().map(|x| x == "toml").unwrap_or(false))
        .collect();
    scenes.sort();
    Ok(scenes)
}

/// `skylight compare`.
#[derive(Args, Debug)]
pub struct CompareArgs {
    /// The existing site (TOML).
    pub existing: PathBuf,
    /// The proposed site: the same room, windows and interior, other exterior objects.
    pub proposed: PathBuf,
    /// Write report.html (self-contained), compare.csv, compare.json, existing-plan.png and
    /// proposed-plan.png into DIR (created if missing; other files in it are left alone).
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// The comparison as JSON; `-` for standard output (the table then goes to standard
    /// error).
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
    /// Working-plane height above the floor's lowest point, metres (BR 209: 0.85 m in
    /// houses).
    #[arg(long, default_value_t = crate::grid::DEFAULT_HEIGHT, allow_negative_numbers = true)]
    pub height: f64,
    /// Spacing of the mean-DF grid, metres.
    #[arg(long, default_value_t = crate::grid::DEFAULT_SPACING, allow_negative_numbers = true)]
    pub spacing: f64,
    /// Distance kept from the walls (the plane of the no-sky line and the DF grid),
    /// metres.
    #[arg(long, default_value_t = crate::grid::DEFAULT_MARGIN, allow_negative_numbers = true)]
    pub margin: f64,
    /// Where to compute the daylight factor (VSC and the no-sky line are always f64 on
    /// the CPU).
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
}

/// A directory `compare --report` created, removed again (if still empty) unless the
/// report was written: a refused or failed run leaves no trace.
pub(crate) struct CreatedDir(Option<PathBuf>);

impl CreatedDir {
    /// The report was written: the directory stays.
    pub(crate) fn keep(mut self) {
        self.0 = None;
    }
}

impl Drop for CreatedDir {
    fn drop(&mut self) {
        if let Some(d) = self.0.take() {
            // remove_dir removes only an empty directory: nothing of anyone else's goes.
            let _ = std::fs::remove_dir(d);
        }
    }
}

/// `skylight compare`'s arguments, checked, with its output files prepared.
pub(crate) struct CompareJob {
    /// The existing scene file.
    pub existing: PathBuf,
    /// The proposed scene file.
    pub proposed: PathBuf,
    /// The working plane.
    pub plane: crate::grid::PlaneSpec,
    /// Where the DF is computed.
    pub backend: Backend,
    /// `--json FILE` (None: not written, or standard output when `json_stdout`).
    pub json: Option<Prepared>,
    /// `--json -`.
    pub json_stdout: bool,
    /// The report's files in the order of [`crate::metrics::compare::report::REPORT_FILES`].
    /// Declared before `created` so that their temporaries go before the directory does.
    pub report: Option<Vec<Prepared>>,
    /// The report directory if this run created it.
    pub created: CreatedDir,
}

impl CompareArgs {
    /// Checks the plane and the outputs (`--report` must be a directory or not exist, in
    /// an existing directory; no output may be a scene), creates the report directory if
    /// needed and prepares every output file, before any computation. Failures are
    /// [`Error::Usage`] and leave nothing behind.
    pub(crate) fn validated(self) -> Result<CompareJob> {
        use crate::metrics::compare::report::REPORT_FILES;
        let plane = crate::grid::PlaneSpec {
            height: self.height,
            spacing: self.spacing,
            margin: self.margin,
        };
        plane.validate()?;
        let json_stdout = self.json.as_deref().is_some_and(|p| p.as_os_str() == "-");
        let json_file = self.json.clone().filter(|_| !json_stdout);
        let mut created = CreatedDir(None);
        let mut outputs: Vec<PathBuf> = json_file.iter().cloned().collect();
        if let Some(dir) = &self.report {
            if dir.as_os_str().is_empty() {
                return Err(Error::Usage("--report needs a directory name".into()));
            }
            match std::fs::metadata(dir) {
                Ok(m) if m.is_dir() => {}
                Ok(_) => {
                    return Err(Error::Usage(format!(
                        "--report {}: it exists and is not a directory",
                        dir.display()
                    )))
                }
                Err(_) => {
                    // Only the report's own directory is made, never its parents: a
                    // mistyped parent is a bad argument, as for every other output.
                    std::fs::create_dir(dir).map_err(|e| {
                        Error::Usage(format!(
                            "--report {}: cannot create the directory: {e}",
                            dir.display()
                        ))
                    })?;
                    created = CreatedDir(Some(dir.clone()));
                }
            }
            outputs.extend(REPORT_FILES.iter().map(|n| dir.join(n)));
        }
        let outs: Vec<&Path> = outputs.iter().map(|p| p.as_path()).collect();
        check_outputs(&[&self.existing, &self.proposed], &outs)?;
        let json = json_file.as_deref().map(Prepared::new).transpose()?;
        let report = match &self.report {
            Some(dir) => Some(
                REPORT_FILES
                    .iter()
                    .map(|n| Prepared::new(&dir.join(n)))
                    .collect::<Result<Vec<_>>>()?,
            ),
            None => None,
        };
        Ok(CompareJob {
            existing: self.existing,
            proposed: self.proposed,
            plane,
            backend: self.backend,
            json,
            json_stdout,
            report,
            created,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `render --df` takes an optional style: alone (last, or before another option) it
    /// means bands; directly before the scene it would take the scene for a style, and
    /// that is a usage error, not a silent misreading.
    #[test]
    fn df_takes_an_optional_style() {
        use clap::error::ErrorKind;
        let parse = |extra: &[&str]| -> std::result::Result<Option<df::DfStyle>, ErrorKind> {
            let mut argv = vec!["skylight", "render"];
            argv.extend_from_slice(extra);
            match Cli::try_parse_from(argv) {
                Ok(Cli {
                    command: Command::Render(r),
                }) => Ok(r.df),
                Ok(other) => panic!("{other:?}"),
                Err(e) => Err(e.kind()),
            }
        };
        let (bands, contours) = (Some(df::DfStyle::Bands), Some(df::DfStyle::Contours));
        assert_eq!(parse(&["s.toml", "-o", "x.png"]), Ok(None));
        assert_eq!(parse(&["s.toml", "-o", "x.png", "--df"]), Ok(bands));
        assert_eq!(parse(&["s.toml", "--df", "-o", "x.png"]), Ok(bands));
        assert_eq!(
            parse(&["s.toml", "--df", "bands", "-o", "x.png"]),
            Ok(bands)
        );
        assert_eq!(
            parse(&["s.toml", "--df", "contours", "-o", "x.png"]),
            Ok(contours)
        );
        assert_eq!(
            parse(&["s.toml", "-o", "x.png", "--df=contours"]),
            Ok(contours)
        );
        assert_eq!(
            parse(&["--df", "s.toml", "-o", "x.png"]),
            Err(ErrorKind::InvalidValue)
        );
    }

    /// The current directory's scenes/ wins when it holds the files, the repository's is
    /// next, and with neither there is no directory (and the command's error names the
    /// argument to pass, exit status 2).
    #[test]
    fn default_scenes_dir_order() {
        let (local, repo) = (Path::new("here/scenes"), Path::new("repo/scenes"));
        let both = |_: &Path| true;
        assert_eq!(find_scenes_dir(local, repo, &both), Some(local.into()));
        let repo_only = |d: &Path| d == Path::new("repo/scenes");
        assert_eq!(find_scenes_dir(local, repo, &repo_only), Some(repo.into()));
        let none = |_: &Path| false;
        assert_eq!(find_scenes_dir(local, repo, &none), None);
        let e = default_scenes_dir(&none, "computer-room.toml", "--b SCENE").unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let m = e.to_string();
        assert!(
            m.contains("computer-room.toml") && m.contains("pass --b SCENE"),
            "{m}"
        );
        // The repository's own scenes/ is there at run time (this test runs in the
        // checkout), so the real lookup finds it wherever the current directory is.
        let repo_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
        let found =
            default_scenes_dir(&|d| d.join("computer-room.toml").is_file(), "x", "--b").unwrap();
        assert!(
            found == Path::new("scenes") || found == repo_dir,
            "{found:?}"
        );
    }
}
