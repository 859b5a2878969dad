//! The work-plane grid (`skylight grid`): daylight factor at a regular lattice of points on
//! a horizontal plane inside the room, the statistics daylighting reports use, a points
//! CSV, a JSON summary and a plan-view false-colour PNG. The method and every convention
//! are documented in `docs/grid.md`; in short:
//!
//! - **The plane** is z = z_floor + `height`, where z_floor is the lowest point of the room
//!   (the lowest point of its floor). It must lie strictly inside the room.
//! - **The sampled area** is the room's cross-section at that height (a convex polygon; for
//!   a box room the rectangle of the floor), shrunk by `margin` metres: every edge of the
//!   cross-section moves inward by `margin`, measured horizontally in the plane.
//! - **The lattice** starts at the corner (x0, y0) = the lowest x and lowest y of the
//!   shrunk area, and has points at (x0 + i·spacing, y0 + j·spacing), i, j = 0, 1, 2, …,
//!   kept where they lie inside the shrunk area or on its boundary (tolerance 1e-9 ·
//!   max(1, room diameter)). For a box room: x from min.x + margin up to max.x − margin,
//!   the last point where the step lands at or before it. Coordinates are rounded to
//!   1e-9 m so that they print as typed (0.5 + 3 · 0.1 prints 0.8). Points are listed
//!   row by row: y ascending, and x ascending within a row.
//! - **Objects:** a point inside an interior object's solid, or on its surface, is
//!   excluded (status `inside-object:NAME`): no illuminance is computed there, and it
//!   does not count in the statistics. A point lying on an object's horizontal top face
//!   (a desk top exactly at the work-plane height) is on that surface, not inside, and is
//!   kept. A two-sided polygon object excludes the points lying on it unless it is
//!   horizontal.
//! - **Normal** +z at every point. DF = 100 · E / E_h with E = direct + indirect (indirect
//!   is 0 until interreflection exists).
//! - **Statistics** over the used points, each of which stands for an equal area (a
//!   spacing × spacing cell): mean, median, min, max, uniformity = min / mean, and for each
//!   threshold t the fraction of used points with DF ≥ t, i.e. the fraction of the sampled
//!   plane at or above t.

use crate::backend::{Backend, Resolved};
use crate::output::text::{draw_text, fill_rect, text_width};
use crate::output::{check_output_path, write_atomic};
use crate::points::{compute_points_with, PointResult, SamplePoint};
use crate::render::df::{band_color, band_of, format_threshold, DEFAULT_BANDS};
use crate::scene::Scene;
use crate::{Error, Result};
use glam::{DVec2, DVec3};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Default work-plane height above the floor's lowest point, metres.
pub const DEFAULT_HEIGHT: f64 = 0.85;
/// Default lattice spacing, metres.
pub const DEFAULT_SPACING: f64 = 0.25;
/// Default distance kept from the walls, metres.
pub const DEFAULT_MARGIN: f64 = 0.5;
/// Default DF thresholds (percent) for the "fraction of the plane at or above" figures.
pub const DEFAULT_THRESHOLDS: &[f64] = &[1.0, 2.0, 5.0];
/// The largest lattice (candidate points) a grid may have.
pub const MAX_POINTS: usize = 4_000_000;

/// The CSV header of the grid output.
pub const CSV_HEADER: &str = "x,y,z,direct_lux,indirect_lux,total_lux,df_percent,status";

/// The `grid` command's arguments.
#[derive(clap::Args, Debug, Clone)]
pub struct GridArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Work-plane height above the floor's lowest point, metres.
    #[arg(long, default_value_t = DEFAULT_HEIGHT, allow_negative_numbers = true)]
    pub height: f64,
    /// Distance between neighbouring grid points, metres.
    #[arg(long, default_value_t = DEFAULT_SPACING, allow_negative_numbers = true)]
    pub spacing: f64,
    /// Distance kept from the walls (the room's cross-section is shrunk by it), metres.
    #[arg(long, default_value_t = DEFAULT_MARGIN, allow_negative_numbers = true)]
    pub margin: f64,
    /// Output CSV of the points (x,y,z,direct_lux,indirect_lux,total_lux,df_percent,status);
    /// `-` for standard output. Not written when absent.
    #[arg(short = 'o', long = "output", value_name = "OUT.csv")]
    pub output: Option<PathBuf>,
    /// Plan-view false-colour PNG of the grid.
    #[arg(long, value_name = "PLAN.png")]
    pub png: Option<PathBuf>,
    /// The summary as JSON; `-` for standard output (the text summary then goes to
    /// standard error).
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
    /// DF thresholds (percent) for the fraction of the plane at or above each.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "PERCENT,...",
        default_value = "1,2,5",
        allow_negative_numbers = true
    )]
    pub thresholds: Vec<f64>,
    /// DF band thresholds (percent, increasing) for the PNG's colours
    /// [default: 0.5,1,2,3,5,7,10, as `render --df`].
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "PERCENT,...",
        allow_negative_numbers = true
    )]
    pub bands: Option<Vec<f64>>,
    /// Where to compute.
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
}

/// Where the work plane lies and how it is sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneSpec {
    /// Height above the floor's lowest point, metres.
    pub height: f64,
    /// Lattice spacing, metres.
    pub spacing: f64,
    /// Distance kept from the walls, metres.
    pub margin: f64,
}

impl Default for PlaneSpec {
    fn default() -> Self {
        PlaneSpec {
            height: DEFAULT_HEIGHT,
            spacing: DEFAULT_SPACING,
            margin: DEFAULT_MARGIN,
        }
    }
}

impl PlaneSpec {
    /// Checks what can be checked without the scene (a [`Error::Usage`] otherwise).
    pub fn validate(&self) -> Result<()> {
        if !(self.spacing.is_finite() && self.spacing > 0.0) {
            return Err(Error::Usage(format!(
                "--spacing must be a positive number of metres, found {}",
                self.spacing
            )));
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return Err(Error::Usage(format!(
                "--margin must be zero or a positive number of metres, found {}",
                self.margin
            )));
        }
        if !self.height.is_finite() {
            return Err(Error::Usage(format!(
                "--height must be a finite number of metres, found {}",
                self.height
            )));
        }
        Ok(())
    }
}

/// Where an output goes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Sink {
    /// Not written.
    None,
    /// Standard output (`-`).
    Stdout,
    /// A file, written atomically.
    File(PathBuf),
}

impl Sink {
    fn from_arg(p: &Option<PathBuf>) -> Sink {
        match p {
            None => Sink::None,
            Some(p) if p.as_os_str() == "-" => Sink::Stdout,
            Some(p) => Sink::File(p.clone()),
        }
    }
}

/// Validated options of the `grid` command.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// The plane.
    pub plane: PlaneSpec,
    /// Points CSV.
    pub csv: Sink,
    /// JSON summary.
    pub json: Sink,
    /// Plan PNG (a file or nothing).
    pub png: Option<PathBuf>,
    /// Thresholds for the fractions (percent).
    pub thresholds: Vec<f64>,
    /// Band thresholds for the PNG (percent, strictly increasing).
    pub bands: Vec<f64>,
}

impl Options {
    /// Validates the arguments and checks every output path, before any computation; all
    /// failures are [`Error::Usage`] (exit status 2).
    pub fn from_args(args: &GridArgs) -> Result<Options> {
        let plane = PlaneSpec {
            height: args.height,
            spacing: args.spacing,
            margin: args.margin,
        };
        plane.validate()?;
        if let Some(t) = args.thresholds.iter().find(|t| !t.is_finite()) {
            return Err(Error::Usage(format!(
                "--thresholds: {t} is not a finite percentage"
            )));
        }
        let bands = args.bands.clone().unwrap_or_else(|| DEFAULT_BANDS.to_vec());
        check_bands(&bands)?;
        let csv = Sink::from_arg(&args.output);
        let json = Sink::from_arg(&args.json);
        if csv == Sink::Stdout && json == Sink::Stdout {
            return Err(Error::Usage(
                "-o - and --json - cannot both use standard output".into(),
            ));
        }
        for sink in [&csv, &json] {
            if let Sink::File(p) = sink {
                check_output_path(p)?;
            }
        }
        if let Some(p) = &args.png {
            if p.as_os_str() == "-" {
                return Err(Error::Usage("--png needs a file name".into()));
            }
            check_output_path(p)?;
        }
        Ok(Options {
            plane,
            csv,
            json,
            png: args.png.clone(),
            thresholds: args.thresholds.clone(),
            bands,
        })
    }
}

/// Checks a band list: non-empty, finite, strictly increasing.
pub fn check_bands(bands: &[f64]) -> Result<()> {
    if bands.is_empty() {
        return Err(Error::Usage("--bands needs at least one threshold".into()));
    }
    if let Some(b) = bands.iter().find(|b| !b.is_finite()) {
        return Err(Error::Usage(format!(
            "--bands: {b} is not a finite percentage"
        )));
    }
    if bands.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Error::Usage(format!(
            "--bands must be strictly increasing, found {}",
            bands
                .iter()
                .map(|b| b.to_string())
                .collect::<Vec<_>>()
                .join(",")
        )));
    }
    Ok(())
}

/// Whether a grid point is used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointStatus {
    /// Computed and counted in the statistics.
    Ok,
    /// Inside (or on the surface of) interior object `k` (index into `scene.objects`):
    /// not computed, not counted.
    InsideObject(usize),
}

/// One lattice point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridPoint {
    /// The point (world coordinates).
    pub p: DVec3,
    /// Lattice column: x = x0 + i · spacing.
    pub i: usize,
    /// Lattice row: y = y0 + j · spacing.
    pub j: usize,
    /// Used or excluded.
    pub status: PointStatus,
}

/// The lattice on the work plane.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// How it was asked for.
    pub spec: PlaneSpec,
    /// The floor's lowest point (the room's lowest z).
    pub floor_z: f64,
    /// The plane, z = floor_z + height.
    pub z: f64,
    /// The lattice corner (x0, y0).
    pub origin: DVec2,
    /// Lattice columns and rows spanned (the bounding lattice of the sampled area).
    pub nx: usize,
    /// See `nx`.
    pub ny: usize,
    /// The room's cross-section at z, anticlockwise (x-y).
    pub outline: Vec<DVec2>,
    /// The cross-section shrunk by the margin, anticlockwise (x-y).
    pub inset: Vec<DVec2>,
    /// The points, row by row (y ascending, then x ascending).
    pub points: Vec<GridPoint>,
    /// `scene.objects[k].name`, for the status column.
    pub object_names: Vec<String>,
}

/// Rounds a coordinate to 1e-9 m (so that lattice coordinates print as typed).
fn round_nm(v: f64) -> f64 {
    if v.abs() < 1e6 {
        (v * 1e9).round() / 1e9
    } else {
        v
    }
}

/// Clips a convex polygon to the half-plane a · q ≤ c.
fn clip_halfplane(poly: &[DVec2], a: DVec2, c: f64) -> Vec<DVec2> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    let n = poly.len();
    for k in 0..n {
        let p = poly[k];
        let q = poly[(k + 1) % n];
        let dp = a.dot(p) - c;
        let dq = a.dot(q) - c;
        if dp <= 0.0 {
            out.push(p);
        }
        if (dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0) {
            let t = dp / (dp - dq);
            out.push(p + (q - p) * t);
        }
    }
    out
}

fn area2(poly: &[DVec2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|k| poly[k].perp_dot(poly[(k + 1) % n]))
        .sum::<f64>()
}

/// The room's cross-section at height z, shrunk by `margin` (x-y polygon, anticlockwise;
/// empty when nothing is left). Each room face with outward normal n and offset d bounds
/// the section by n_xy · q ≤ d − n_z · z; the margin moves that line inward by `margin`
/// (measured in the plane).
pub fn cross_section(scene: &Scene, z: f64, margin: f64) -> Vec<DVec2> {
    let (lo, hi) = scene.room.solid.bounds();
    let pad = 1.0 + (hi - lo).length();
    let mut poly = vec![
        DVec2::new(lo.x - pad, lo.y - pad),
        DVec2::new(hi.x + pad, lo.y - pad),
        DVec2::new(hi.x + pad, hi.y + pad),
        DVec2::new(lo.x - pad, hi.y + pad),
    ];
    for f in &scene.room.solid.faces {
        let n = f.plane.normal;
        let a = DVec2::new(n.x, n.y);
        let len = a.length();
        let c = f.plane.offset - n.z * z;
        if len < 1e-12 {
            if c < 0.0 {
                return Vec::new();
            }
            continue;
        }
        poly = clip_halfplane(&poly, a, c - margin * len);
        if poly.len() < 3 {
            return Vec::new();
        }
    }
    if area2(&poly) <= 0.0 {
        return Vec::new();
    }
    poly
}

/// Whether `p` is excluded by object `solid` (see the module documentation).
fn excluded_by(solid: &crate::geometry::ConvexSolid, p: DVec3, tol: f64) -> bool {
    if solid.flat {
        let pl = solid.faces[0].plane;
        if pl.distance(p).abs() > tol || pl.normal.z.abs() >= 1.0 - 1e-9 {
            return false;
        }
        let pts = solid.face_points(0);
        let n = pts.len();
        return (0..n).all(|k| {
            let e = pts[(k + 1) % n] - pts[k];
            let inward = pl.normal.cross(e).normalize_or_zero();
            inward.dot(p - pts[k]) >= -tol
        });
    }
    let d: Vec<f64> = solid.faces.iter().map(|f| f.plane.distance(p)).collect();
    if d.iter().any(|&v| v > tol) {
        return false;
    }
    // Inside or on the surface: kept only when every face it touches is a horizontal top.
    let on_top_only = solid
        .faces
        .iter()
        .zip(&d)
        .filter(|(_, &v)| v > -tol)
        .all(|(f, _)| f.plane.normal.z >= 1.0 - 1e-9);
    let touches = d.iter().any(|&v| v > -tol);
    !(touches && on_top_only)
}

impl Grid {
    /// Lays the lattice out in `scene`. Bad parameters for this room (a plane outside the
    /// room, a margin that leaves nothing, too many points) are [`Error::Usage`].
    pub fn new(scene: &Scene, spec: &PlaneSpec) -> Result<Grid> {
        spec.validate()?;
        let (lo, hi) = scene.room.solid.bounds();
        let tol = 1e-9 * scene.scale().max(1.0);
        let floor_z = lo.z;
        let z = floor_z + spec.height;
        if !(spec.height > tol && z < hi.z - tol) {
            return Err(Error::Usage(format!(
                "--height {}: the work plane z = {} m must lie strictly inside the room, which spans z = {} to {} m (the height is measured from the floor's lowest point, z = {})",
                spec.height, z, lo.z, hi.z, floor_z
            )));
        }
        let outline = cross_section(scene, z, 0.0);
        if outline.is_empty() {
            return Err(Error::Usage(format!(
                "--height {}: the room has no cross-section at z = {} m",
                spec.height, z
            )));
        }
        let inset = cross_section(scene, z, spec.margin);
        if inset.is_empty() {
            let (olo, ohi) = bounds2(&outline);
            return Err(Error::Usage(format!(
                "--margin {}: the room's cross-section at z = {} m ({} m × {} m across) leaves no area inside a margin of {} m",
                spec.margin,
                z,
                ohi.x - olo.x,
                ohi.y - olo.y,
                spec.margin
            )));
        }
        let (ilo, ihi) = bounds2(&inset);
        let origin = DVec2::new(round_nm(ilo.x), round_nm(ilo.y));
        let s = spec.spacing;
        let steps = |span: f64| ((span / s) + 1e-9).floor().max(0.0);
        let (sx, sy) = (steps(ihi.x - origin.x), steps(ihi.y - origin.y));
        if (sx + 1.0) * (sy + 1.0) > MAX_POINTS as f64 {
            return Err(Error::Usage(format!(
                "--spacing {}: the lattice would have {} points, more than the {} allowed",
                s,
                (sx + 1.0) * (sy + 1.0),
                MAX_POINTS
            )));
        }
        let (nx, ny) = (sx as usize + 1, sy as usize + 1);
        // Inward half-planes of the inset polygon, with unit normals.
        let edges: Vec<(DVec2, f64)> = (0..inset.len())
            .filter_map(|k| {
                let a = inset[k];
                let b = inset[(k + 1) % inset.len()];
                let e = (b - a).try_normalize()?;
                let out = DVec2::new(e.y, -e.x); // outward for an anticlockwise polygon
                Some((out, out.dot(a)))
            })
            .collect();
        let mut points = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let q = DVec2::new(
                    round_nm(origin.x + i as f64 * s),
                    round_nm(origin.y + j as f64 * s),
                );
                if edges.iter().any(|(n, c)| n.dot(q) - c > tol) {
                    continue;
                }
                let p = DVec3::new(q.x, q.y, z);
                let status = scene
                    .objects
                    .iter()
                    .position(|o| excluded_by(&o.solid, p, tol))
                    .map_or(PointStatus::Ok, PointStatus::InsideObject);
                points.push(GridPoint { p, i, j, status });
            }
        }
        if points.is_empty() {
            return Err(Error::Usage(format!(
                "--spacing {s}: no lattice point falls inside the sampled area at z = {z} m; reduce --spacing or --margin"
            )));
        }
        Ok(Grid {
            spec: *spec,
            floor_z,
            z,
            origin,
            nx,
            ny,
            outline,
            inset,
            points,
            object_names: scene.objects.iter().map(|o| o.name.clone()).collect(),
        })
    }

    /// Number of used points.
    pub fn used(&self) -> usize {
        self.points
            .iter()
            .filter(|p| p.status == PointStatus::Ok)
            .count()
    }

    /// Number of excluded points.
    pub fn excluded(&self) -> usize {
        self.points.len() - self.used()
    }

    /// The CSV status of point k: `ok` or `inside-object:NAME`.
    pub fn status_text(&self, k: usize) -> String {
        match self.points[k].status {
            PointStatus::Ok => "ok".into(),
            PointStatus::InsideObject(o) => format!("inside-object:{}", self.object_names[o]),
        }
    }
}

fn bounds2(poly: &[DVec2]) -> (DVec2, DVec2) {
    poly.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), q| (lo.min(*q), hi.max(*q)),
    )
}

/// The values at the grid's points.
#[derive(Clone, Debug)]
pub struct GridValues {
    /// One per grid point; None for excluded points.
    pub results: Vec<Option<PointResult>>,
    /// True when computed in f32 on the GPU (printed with f32 digits).
    pub single: bool,
    /// `gpu` or `cpu`.
    pub backend: &'static str,
    /// Points the GPU kernel handed back to the CPU (capacity overflow).
    pub overflowed: usize,
    /// True when the scene's interreflection was added (indirect_lux non-zero).
    pub indirect_included: bool,
}

impl GridValues {
    /// The DF of the used points, in grid order.
    pub fn used_df(&self) -> Vec<f64> {
        self.results
            .iter()
            .flatten()
            .map(|r| r.df_percent)
            .collect()
    }
}

/// A line for standard error saying how the indirect light was included.
pub fn interreflection_note(solution: &crate::radiosity::Solution) -> Option<String> {
    solution.is_active().then(|| {
        let st = solution.stats();
        format!(
            "indirect light: interreflection over {} patches, {} bounce orders, exact gather at every grid point",
            st.patches, st.orders
        )
    })
}

/// Computes the used points: on the GPU kernel (with the CPU reference for samples that
/// overflow its capacities) or on the CPU in f64. `tick` is called once per CPU point.
pub fn evaluate(
    scene: &Scene,
    grid: &Grid,
    resolved: &Resolved,
    solution: &crate::radiosity::Solution,
    tick: impl Fn() + Sync,
) -> Result<GridValues> {
    let used: Vec<usize> = (0..grid.points.len())
        .filter(|&k| grid.points[k].status == PointStatus::Ok)
        .collect();
    let e_h = scene.sky.horizontal_illuminance();
    let (computed, single, backend, overflowed) = match resolved {
        Resolved::Cpu => {
            let samples: Vec<SamplePoint> = used
                .iter()
                .map(|&k| SamplePoint {
                    p: grid.points[k].p,
                    n: DVec3::Z,
                })
                .collect();
            (compute_points_with(scene, &samples, tick), false, "cpu", 0)
        }
        Resolved::Gpu(ctx) => {
            let eval = crate::gpu::GpuEvaluator::new(ctx, scene);
            let pairs: Vec<(DVec3, DVec3)> =
                used.iter().map(|&k| (grid.points[k].p, DVec3::Z)).collect();
            let (direct, stats) = eval.evaluate_points(&pairs)?;
            let r = direct
                .into_iter()
                .map(|d| PointResult::new(d, 0.0, e_h))
                .collect();
            (r, true, "gpu", stats.overflowed)
        }
    };
    let mut computed = computed;
    let pts: Vec<(DVec3, DVec3)> = used.iter().map(|&k| (grid.points[k].p, DVec3::Z)).collect();
    crate::points::add_indirect(solution, e_h, &pts, &mut computed);
    let mut results = vec![None; grid.points.len()];
    for (k, r) in used.into_iter().zip(computed) {
        results[k] = Some(r);
    }
    Ok(GridValues {
        results,
        single,
        backend,
        overflowed,
        indirect_included: solution.is_active(),
    })
}

/// Summary statistics of daylight-factor values.
#[derive(Clone, Debug, PartialEq)]
pub struct Stats {
    /// Number of values.
    pub count: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Median (the mean of the two middle values for an even count).
    pub median: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// min / mean; None when the mean is 0.
    pub uniformity: Option<f64>,
    /// (threshold, fraction of values ≥ threshold), in the order the thresholds were given.
    pub fractions: Vec<(f64, f64)>,
}

/// Statistics of `df` (each value standing for an equal area); None when it is empty.
pub fn statistics(df: &[f64], thresholds: &[f64]) -> Option<Stats> {
    if df.is_empty() {
        return None;
    }
    let mut v = df.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let mean = v.iter().sum::<f64>() / n as f64;
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    let fractions = thresholds
        .iter()
        .map(|&t| (t, v.iter().filter(|&&x| x >= t).count() as f64 / n as f64))
        .collect();
    Some(Stats {
        count: n,
        mean,
        median,
        min: v[0],
        max: v[n - 1],
        uniformity: (mean > 0.0).then(|| v[0] / mean),
        fractions,
    })
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn num(v: f64, single: bool) -> String {
    if single {
        format!("{}", v as f32)
    } else {
        format!("{v}")
    }
}

/// The points CSV: [`CSV_HEADER`], then one line per grid point in grid order; excluded
/// points have empty value fields.
pub fn format_csv(grid: &Grid, values: &GridValues) -> String {
    let mut s = String::with_capacity(64 + 96 * grid.points.len());
    s.push_str(CSV_HEADER);
    s.push('\n');
    for (k, (pt, r)) in grid.points.iter().zip(&values.results).enumerate() {
        let _ = write!(s, "{},{},{},", pt.p.x, pt.p.y, pt.p.z);
        match r {
            Some(r) => {
                let _ = write!(
                    s,
                    "{},{},{},{},",
                    num(r.direct_lux, values.single),
                    num(r.indirect_lux, values.single),
                    num(r.total_lux, values.single),
                    num(r.df_percent, values.single)
                );
            }
            None => s.push_str(",,,,"),
        }
        s.push_str(&csv_field(&grid.status_text(k)));
        s.push('\n');
    }
    s
}

fn scene_title(scene: &Scene) -> String {
    scene.name.clone().unwrap_or_else(|| {
        scene
            .source
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into())
    })
}

/// The text summary printed by `skylight grid`.
pub fn format_summary(
    scene: &Scene,
    grid: &Grid,
    values: &GridValues,
    stats: Option<&Stats>,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "grid: {}", scene_title(scene));
    let _ = writeln!(
        s,
        "work plane:  z = {} m ({} m above the floor's lowest point, z = {} m), normal +z",
        grid.z, grid.spec.height, grid.floor_z
    );
    let _ = writeln!(
        s,
        "lattice:     spacing {} m from ({}, {}), margin {} m, {} × {} lattice",
        grid.spec.spacing, grid.origin.x, grid.origin.y, grid.spec.margin, grid.nx, grid.ny
    );
    let _ = writeln!(
        s,
        "points:      {} ({} used, {} excluded inside objects)",
        grid.points.len(),
        grid.used(),
        grid.excluded()
    );
    let _ = writeln!(
        s,
        "backend:     {}{}",
        values.backend,
        if values.overflowed > 0 {
            format!(" ({} points recomputed on the CPU)", values.overflowed)
        } else {
            String::new()
        }
    );
    let _ = writeln!(
        s,
        "sky:         E_h = {} lux (DF = 100 · E / E_h; indirect light {})",
        scene.sky.horizontal_illuminance(),
        if values.indirect_included {
            "included"
        } else {
            "none: the scene has no interreflection"
        }
    );
    match stats {
        None => {
            let _ = writeln!(s, "no point is used: no statistics");
        }
        Some(st) => {
            let _ = writeln!(s, "mean DF:     {:.3} %", st.mean);
            let _ = writeln!(s, "median DF:   {:.3} %", st.median);
            let _ = writeln!(s, "min DF:      {:.3} %", st.min);
            let _ = writeln!(s, "max DF:      {:.3} %", st.max);
            match st.uniformity {
                Some(u) => {
                    let _ = writeln!(s, "uniformity:  {u:.3} (min / mean)");
                }
                None => {
                    let _ = writeln!(s, "uniformity:  undefined (mean DF is 0)");
                }
            }
            for (t, f) in &st.fractions {
                let _ = writeln!(
                    s,
                    "DF >= {} %: {:.1} % of the plane ({} of {} points)",
                    format_threshold(*t),
                    100.0 * f,
                    (f * st.count as f64).round() as usize,
                    st.count
                );
            }
        }
    }
    s
}

/// The JSON summary (the same numbers as [`format_summary`], full precision).
pub fn format_json(
    scene: &Scene,
    grid: &Grid,
    values: &GridValues,
    stats: Option<&Stats>,
) -> String {
    use serde_json::{json, Value};
    let st = |f: fn(&Stats) -> f64| stats.map_or(Value::Null, |s| json!(f(s)));
    let fractions: Vec<Value> = stats
        .map(|s| {
            s.fractions
                .iter()
                .map(|(t, f)| json!({ "threshold_percent": t, "fraction": f }))
                .collect()
        })
        .unwrap_or_default();
    let v = json!({
        "scene": scene.source.display().to_string(),
        "name": scene.name,
        "backend": values.backend,
        "plane": {
            "z": grid.z,
            "height": grid.spec.height,
            "floor_z": grid.floor_z,
            "spacing": grid.spec.spacing,
            "margin": grid.spec.margin,
            "origin": [grid.origin.x, grid.origin.y],
        },
        "points": {
            "total": grid.points.len(),
            "used": grid.used(),
            "excluded": grid.excluded(),
        },
        "e_h_lux": scene.sky.horizontal_illuminance(),
        "indirect_included": values.indirect_included,
        "df_percent": {
            "mean": st(|s| s.mean),
            "median": st(|s| s.median),
            "min": st(|s| s.min),
            "max": st(|s| s.max),
        },
        "uniformity": stats.and_then(|s| s.uniformity),
        "fraction_at_or_above": fractions,
    });
    let mut out = serde_json::to_string_pretty(&v).unwrap_or_default();
    out.push('\n');
    out
}

/// Writes every requested output (CSV, JSON, PNG) and the text summary: on standard
/// output, or on standard error when standard output carries the CSV or the JSON.
pub fn write_outputs(
    scene: &Scene,
    grid: &Grid,
    values: &GridValues,
    opts: &Options,
) -> Result<()> {
    let stats = statistics(&values.used_df(), &opts.thresholds);
    let summary = format_summary(scene, grid, values, stats.as_ref());
    let mut stdout_taken = false;
    let emit = |sink: &Sink, text: String, taken: &mut bool| -> Result<()> {
        match sink {
            Sink::None => Ok(()),
            Sink::File(p) => write_atomic(p, text.as_bytes()),
            Sink::Stdout => {
                *taken = true;
                print_stdout(&text)
            }
        }
    };
    emit(&opts.csv, format_csv(grid, values), &mut stdout_taken)?;
    if opts.json != Sink::None {
        emit(
            &opts.json,
            format_json(scene, grid, values, stats.as_ref()),
            &mut stdout_taken,
        )?;
    }
    if let Some(p) = &opts.png {
        let plan = plan_image(scene, grid, values, &opts.bands);
        write_png(p, &plan)?;
    }
    if stdout_taken {
        eprint!("{summary}");
        Ok(())
    } else {
        print_stdout(&summary)
    }
}

fn print_stdout(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|()| out.flush())
        .map_err(|source| Error::Io {
            path: PathBuf::from("<stdout>"),
            source,
        })
}

// ---------------------------------------------------------------------------------------
// The plan-view PNG.

/// Colour of the image background (outside the room).
pub const BACKGROUND: [u8; 3] = [255, 255, 255];
/// Colour of the room's floor area that is not sampled (the margin).
pub const ROOM_FILL: [u8; 3] = [225, 225, 225];
/// Colour of a cell whose DF is below the first band threshold.
pub const BELOW_COLOR: [u8; 3] = [110, 110, 110];
/// The two colours of the diagonal hatching of excluded cells.
pub const EXCLUDED_HATCH: [[u8; 3]; 2] = [[250, 250, 250], [160, 160, 160]];
/// Room outline colour.
pub const OUTLINE_COLOR: [u8; 3] = [0, 0, 0];
/// Object footprint colour.
pub const FOOTPRINT_COLOR: [u8; 3] = [40, 40, 40];
/// Text colour.
pub const TEXT_COLOR: [u8; 3] = [0, 0, 0];
/// Preferred scale, pixels per metre.
pub const PIXELS_PER_METRE: f64 = 40.0;
/// Smallest image width, pixels.
pub const MIN_WIDTH: u32 = 400;
/// Largest plan extent, pixels (the scale shrinks for very large rooms).
pub const MAX_EXTENT: f64 = 4000.0;

/// The fill colour of a used cell: its band's colour ([`band_color`] of [`band_of`], as
/// `render --df`), or [`BELOW_COLOR`] below the first threshold.
pub fn cell_color(df: f64, bands: &[f64]) -> [u8; 3] {
    band_of(df, bands).map_or(BELOW_COLOR, |k| band_color(k, bands.len()))
}

/// What a legend box shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegendEntry {
    /// DF below the first threshold.
    Below,
    /// Band k.
    Band(usize),
    /// Excluded points (hatched).
    Excluded,
}

/// One box of the colour scale, in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LegendBox {
    /// What it shows.
    pub entry: LegendEntry,
    /// Left edge.
    pub x: u32,
    /// Top edge.
    pub y: u32,
    /// Width.
    pub w: u32,
    /// Height.
    pub h: u32,
}

/// Where things are in the plan image.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanLayout {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Pixels per metre.
    pub scale: f64,
    /// World x at pixel column `left`.
    pub x_min: f64,
    /// World y at pixel row `top`.
    pub y_max: f64,
    /// Pixel x of world x_min.
    pub left: f64,
    /// Pixel y of world y_max.
    pub top: f64,
    /// The colour scale's boxes, left to right: below, bands 0.., excluded.
    pub legend: Vec<LegendBox>,
}

impl PlanLayout {
    /// Pixel coordinates (continuous; pixel (c, r) covers [c, c+1) × [r, r+1)) of a world
    /// x-y point. x runs to the right, y up.
    pub fn to_px(&self, q: DVec2) -> DVec2 {
        DVec2::new(
            self.left + (q.x - self.x_min) * self.scale,
            self.top + (self.y_max - q.y) * self.scale,
        )
    }

    /// The world x-y point at continuous pixel coordinates.
    pub fn to_world(&self, px: DVec2) -> DVec2 {
        DVec2::new(
            self.x_min + (px.x - self.left) / self.scale,
            self.y_max - (px.y - self.top) / self.scale,
        )
    }
}

/// A rendered plan: RGB8 pixels, row-major, top row first, and its layout.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Pixels.
    pub rgb: Vec<u8>,
    /// Layout.
    pub layout: PlanLayout,
}

/// Convex hull of points (anticlockwise; 2 points for collinear input, 1 for one point).
fn hull(mut pts: Vec<DVec2>) -> Vec<DVec2> {
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup_by(|a, b| (*a - *b).length() < 1e-12);
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut h: Vec<DVec2> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = h.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], p) <= 1e-12 {
                h.pop();
            }
            h.push(p);
        }
        h.pop();
    }
    h
}

struct Canvas {
    rgb: Vec<u8>,
    width: u32,
    height: u32,
}

impl Canvas {
    fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as u32) < self.width && (y as u32) < self.height {
            let i = ((y as usize) * self.width as usize + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    /// A segment `thick` pixels wide (pixel centres within thick/2 of it).
    fn segment(&mut self, a: DVec2, b: DVec2, thick: f64, c: [u8; 3]) {
        let r = thick / 2.0;
        let lo = a.min(b) - DVec2::splat(r + 1.0);
        let hi = a.max(b) + DVec2::splat(r + 1.0);
        let ab = b - a;
        let len2 = ab.length_squared();
        for y in lo.y.floor() as i64..=hi.y.ceil() as i64 {
            for x in lo.x.floor() as i64..=hi.x.ceil() as i64 {
                let q = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let t = if len2 > 0.0 {
                    ((q - a).dot(ab) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                if (q - (a + ab * t)).length() <= r {
                    self.set(x, y, c);
                }
            }
        }
    }

    /// A closed outline (or a segment for two points).
    fn outline(&mut self, pts: &[DVec2], thick: f64, c: [u8; 3]) {
        match pts.len() {
            0 => {}
            1 => self.segment(pts[0], pts[0], thick, c),
            2 => self.segment(pts[0], pts[1], thick, c),
            n => {
                for k in 0..n {
                    self.segment(pts[k], pts[(k + 1) % n], thick, c);
                }
            }
        }
    }

    fn text(&mut self, x: i32, y: i32, s: &str) {
        draw_text(
            &mut self.rgb,
            self.width,
            self.height,
            x,
            y,
            s,
            TEXT_COLOR,
            1,
        );
    }

    fn rect(&mut self, x: u32, y: u32, w: u32, h: u32, c: [u8; 3]) {
        fill_rect(
            &mut self.rgb,
            self.width,
            self.height,
            x as i32,
            y as i32,
            w,
            h,
            c,
        );
    }
}

fn hatch(x: i64, y: i64) -> [u8; 3] {
    EXCLUDED_HATCH[((x + y).rem_euclid(8) < 4) as usize]
}

fn inside(poly: &[DVec2], q: DVec2) -> bool {
    let n = poly.len();
    (0..n).all(|k| (poly[(k + 1) % n] - poly[k]).perp_dot(q - poly[k]) >= 0.0)
}

/// Renders the plan view: each grid cell (spacing × spacing, centred on its point) filled
/// with its DF band colour ([`cell_color`]), excluded cells hatched, the room's
/// cross-section outlined, windows as thick double lines (their x-y extent), the interior
/// objects' footprints outlined (thicker for objects the plane cuts), a title with the
/// mean DF and a labelled colour scale.
pub fn plan_image(scene: &Scene, grid: &Grid, values: &GridValues, bands: &[f64]) -> Plan {
    let (lo3, hi3) = scene.room.solid.bounds();
    let (ex, ey) = ((hi3.x - lo3.x).max(1e-9), (hi3.y - lo3.y).max(1e-9));
    const PAD: f64 = 16.0;
    const TITLE_H: u32 = 34;
    const LEGEND_H: u32 = 74;
    const SIDE: u32 = 8;
    let mut scale = PIXELS_PER_METRE;
    if ex * scale + 2.0 * PAD < MIN_WIDTH as f64 {
        scale = (MIN_WIDTH as f64 - 2.0 * PAD) / ex;
    }
    if ex.max(ey) * scale > MAX_EXTENT {
        scale = MAX_EXTENT / ex.max(ey);
    }
    let plan_w = (ex * scale).ceil() as u32 + 2 * PAD as u32;
    let plan_h = (ey * scale).ceil() as u32 + 2 * PAD as u32;

    // The colour scale: below, one box per band, a gap, the excluded box.
    let labels: Vec<String> = bands.iter().map(|b| format_threshold(*b)).collect();
    let min_box = labels
        .iter()
        .map(|l| text_width(l, 1))
        .max()
        .unwrap_or(0)
        .max(8)
        + 6;
    let excl_label = "excluded";
    let excl_w = text_width(excl_label, 1);
    let boxes = bands.len() as u32 + 1;
    let legend_min = 2 * SIDE + boxes * min_box + 16 + excl_w;
    let width = plan_w.max(MIN_WIDTH).max(legend_min);
    let height = TITLE_H + plan_h + LEGEND_H;
    let left = ((width - plan_w) / 2) as f64 + PAD;
    let mut layout = PlanLayout {
        width,
        height,
        scale,
        x_min: lo3.x,
        y_max: hi3.y,
        left,
        top: TITLE_H as f64 + PAD,
        legend: Vec::new(),
    };
    let mut cv = Canvas {
        rgb: vec![0; (width * height * 3) as usize],
        width,
        height,
    };
    cv.rect(0, 0, width, height, BACKGROUND);

    // Cells: each pixel centre inside the room's section takes the colour of the lattice
    // cell it falls in, if that cell is a grid point.
    let mut cell_of = vec![usize::MAX; grid.nx * grid.ny];
    for (k, p) in grid.points.iter().enumerate() {
        cell_of[p.j * grid.nx + p.i] = k;
    }
    let s = grid.spec.spacing;
    let (plo, phi) = (
        layout.to_px(DVec2::new(lo3.x, hi3.y)),
        layout.to_px(DVec2::new(hi3.x, lo3.y)),
    );
    for py in plo.y.floor().max(0.0) as u32..(phi.y.ceil() as u32).min(height) {
        for px in plo.x.floor().max(0.0) as u32..(phi.x.ceil() as u32).min(width) {
            let q = layout.to_world(DVec2::new(px as f64 + 0.5, py as f64 + 0.5));
            if !inside(&grid.outline, q) {
                continue;
            }
            let fi = ((q.x - grid.origin.x) / s).round();
            let fj = ((q.y - grid.origin.y) / s).round();
            let mut c = ROOM_FILL;
            if fi >= 0.0 && fj >= 0.0 && (fi as usize) < grid.nx && (fj as usize) < grid.ny {
                let k = cell_of[fj as usize * grid.nx + fi as usize];
                if k != usize::MAX {
                    c = match values.results[k] {
                        Some(r) => cell_color(r.df_percent, bands),
                        None => hatch(px as i64, py as i64),
                    };
                }
            }
            cv.set(px as i64, py as i64, c);
        }
    }

    // Objects' footprints (their x-y hulls); thicker where the plane cuts the object.
    for o in &scene.objects {
        let (olo, ohi) = o.solid.bounds();
        let cut = olo.z <= grid.z && grid.z <= ohi.z;
        let fp = hull(
            o.solid
                .vertices
                .iter()
                .map(|v| layout.to_px(DVec2::new(v.x, v.y)))
                .collect(),
        );
        cv.outline(&fp, if cut { 2.0 } else { 1.0 }, FOOTPRINT_COLOR);
    }
    // The room's section at the plane.
    let room_px: Vec<DVec2> = grid.outline.iter().map(|q| layout.to_px(*q)).collect();
    cv.outline(&room_px, 2.0, OUTLINE_COLOR);
    // Windows: their x-y extent as a thick black line with a white core (glazing).
    for w in &scene.windows {
        let fp = hull(
            w.polygon
                .iter()
                .map(|v| layout.to_px(DVec2::new(v.x, v.y)))
                .collect(),
        );
        cv.outline(&fp, 7.0, OUTLINE_COLOR);
        cv.outline(&fp, 2.5, BACKGROUND);
    }

    // Title.
    let stats = statistics(&values.used_df(), &[]);
    cv.text(SIDE as i32, 8, &scene_title(scene));
    let line2 = match &stats {
        Some(st) => format!(
            "mean DF {:.2} %  (min {:.2}, max {:.2})  z = {} m",
            st.mean, st.min, st.max, grid.z
        ),
        None => format!("no point used  z = {} m", grid.z),
    };
    cv.text(SIDE as i32, 20, &line2);

    // Colour scale.
    let y_title = TITLE_H + plan_h + 4;
    cv.text(SIDE as i32, y_title as i32, "daylight factor %");
    let box_y = y_title + 14;
    let box_h = 14;
    let box_w = ((width - 2 * SIDE - 16 - excl_w) / boxes).clamp(min_box, 40);
    let mut entries = vec![LegendEntry::Below];
    entries.extend((0..bands.len()).map(LegendEntry::Band));
    for (n, e) in entries.iter().enumerate() {
        let x = SIDE + n as u32 * box_w;
        let c = match e {
            LegendEntry::Band(k) => band_color(*k, bands.len()),
            _ => BELOW_COLOR,
        };
        cv.rect(x, box_y, box_w, box_h, c);
        let label = match e {
            LegendEntry::Band(k) => labels[*k].clone(),
            _ => "0".into(),
        };
        cv.text(x as i32, (box_y + box_h + 3) as i32, &label);
        layout.legend.push(LegendBox {
            entry: *e,
            x,
            y: box_y,
            w: box_w,
            h: box_h,
        });
    }
    let ex_x = SIDE + boxes * box_w + 16;
    for y in box_y..box_y + box_h {
        for x in ex_x..ex_x + excl_w {
            cv.set(x as i64, y as i64, hatch(x as i64, y as i64));
        }
    }
    cv.text(ex_x as i32, (box_y + box_h + 3) as i32, excl_label);
    layout.legend.push(LegendBox {
        entry: LegendEntry::Excluded,
        x: ex_x,
        y: box_y,
        w: excl_w,
        h: box_h,
    });
    // Scale bar: 1 m.
    let bar_y = box_y + box_h + 18;
    let bar_len = scale.round().max(1.0) as u32;
    cv.rect(SIDE, bar_y + 3, bar_len, 2, TEXT_COLOR);
    cv.rect(SIDE, bar_y, 1, 8, TEXT_COLOR);
    cv.rect(SIDE + bar_len - 1, bar_y, 1, 8, TEXT_COLOR);
    cv.text(
        (SIDE + bar_len + 6) as i32,
        bar_y as i32,
        &format!("1 m   x right, y up; spacing {} m", grid.spec.spacing),
    );
    Plan {
        rgb: cv.rgb,
        layout,
    }
}

/// Writes a plan as PNG, atomically.
pub fn write_png(path: &Path, plan: &Plan) -> Result<()> {
    use image::ImageEncoder;
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(
            &plan.rgb,
            plan.layout.width,
            plan.layout.height,
            image::ExtendedColorType::Rgb8,
        )
        .map_err(|e| Error::Runtime(format!("{}: PNG encoding failed: {e}", path.display())))?;
    write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_segment_and_a_square() {
        let seg = hull(vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(1.0, 0.0),
        ]);
        assert_eq!(seg.len(), 2);
        let sq = hull(vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(0.0, 1.0),
            DVec2::new(0.5, 0.5),
        ]);
        assert_eq!(sq.len(), 4);
        assert!(area2(&sq) > 0.0);
    }

    #[test]
    fn round_nm_prints_as_typed() {
        assert_eq!(format!("{}", round_nm(0.5 + 3.0 * 0.1)), "0.8");
    }
}
