//! `skylight bench`: run time against error, measured in one run on one machine.
//!
//! For each scene at the requested size: the classification time, the GPU kernels' time
//! (G-buffer + direct, median of the repeats after one warm-up frame that also compiles
//! the pipelines), the whole GPU render, the f64 CPU reference render of the same frame, their
//! ratio, and the GPU's error against the f64 frame (pixels with E > 1 lx).

use crate::classify::classify;
use crate::gpu::GpuContext;
use crate::render::{render_cpu, Frame, GpuRenderer, PixelKind};
use crate::scene::Scene;
use crate::Result;
use std::fmt::Write;
use std::time::{Duration, Instant};

/// One scene's measurements.
#[derive(Clone, Debug)]
pub struct RenderBench {
    /// Scene name (file stem).
    pub scene: String,
    /// Image size.
    pub width: u32,
    /// Image size.
    pub height: u32,
    /// Classification (CPU).
    pub classify: Duration,
    /// GPU kernels, median.
    pub gpu_kernel: Duration,
    /// GPU render including upload, readback and shading, median.
    pub gpu_total: Duration,
    /// CPU f64 reference render.
    pub cpu_total: Duration,
    /// Max relative error of the GPU frame against the f64 frame (E > 1 lx).
    pub max_rel: f64,
    /// RMS relative error.
    pub rms_rel: f64,
    /// Samples recomputed on the CPU after a capacity overflow.
    pub overflowed: usize,
}

impl RenderBench {
    /// The times of a row in table order (seconds): classification, GPU kernels, GPU
    /// total, CPU total, and the speed-up CPU total / GPU kernels.
    fn seconds(&self) -> [f64; 5] {
        [
            self.classify.as_secs_f64(),
            self.gpu_kernel.as_secs_f64(),
            self.gpu_total.as_secs_f64(),
            self.cpu_total.as_secs_f64(),
            self.cpu_total.as_secs_f64() / self.gpu_kernel.as_secs_f64(),
        ]
    }
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

/// Max and RMS relative error of `a` against the reference `b` over surface pixels
/// with E > 1 lx where both see the same face.
pub(crate) fn frame_error(a: &Frame, b: &Frame) -> (f64, f64) {
    let mut max: f64 = 0.0;
    let mut sum2 = 0.0;
    let mut n = 0usize;
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        if p.kind != q.kind
            || p.face != q.face
            || !matches!(p.kind, PixelKind::Room | PixelKind::Object)
        {
            continue;
        }
        let e = q.direct.total();
        if e > 1.0 {
            let r = (p.direct.total() - e).abs() / e;
            max = max.max(r);
            sum2 += r * r;
            n += 1;
        }
    }
    (max, (sum2 / n.max(1) as f64).sqrt())
}

/// Benchmarks rendering of `scene` at `size`×`size` on `ctx` against the CPU.
pub(crate) fn bench_render(
    ctx: &GpuContext,
    name: &str,
    scene: &Scene,
    size: u32,
    repeats: usize,
) -> Result<RenderBench> {
    let mut scene = scene.clone();
    let Some(cam) = scene.camera.as_mut() else {
        return Err(crate::Error::scene(
            scene.source.display(),
            "camera",
            "bench needs a [camera] section",
        ));
    };
    cam.width = size;
    cam.height = size;
    let t = Instant::now();
    let c = classify(&scene);
    let classify_time = t.elapsed();
    let renderer = GpuRenderer::new(ctx);
    let warm = renderer.render(&scene, &c, None)?;
    let mut kernel = Vec::new();
    let mut total = Vec::new();
    let mut last = warm;
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        last = renderer.render(&scene, &c, None)?;
        total.push(t.elapsed());
        kernel.push(last.stats.kernel_time);
    }
    let t = Instant::now();
    let cpu = render_cpu(&scene, &c, || {})?;
    let cpu_total = t.elapsed();
    let (max_rel, rms_rel) = frame_error(&last, &cpu);
    Ok(RenderBench {
        scene: name.to_string(),
        width: size,
        height: size,
        classify: classify_time,
        gpu_kernel: median(kernel),
        gpu_total: median(total),
        cpu_total,
        max_rel,
        rms_rel,
        overflowed: last.stats.overflowed,
    })
}

/// The results as a table for standard output.
pub(crate) fn format_table(adapter: &str, rows: &[RenderBench]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "machine: {} cores; adapter: {adapter}",
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    );
    let _ = writeln!(
        s,
        "{:<16} {:>9} {:>11} {:>11} {:>11} {:>11} {:>9} {:>10} {:>10} {:>9}",
        "scene",
        "size",
        "classify s",
        "gpu kern s",
        "gpu total s",
        "cpu f64 s",
        "cpu/gpu",
        "max rel",
        "rms rel",
        "overflow"
    );
    for r in rows {
        let [classify, kernel, gpu, cpu, ratio] = r.seconds();
        let size = format!("{}x{}", r.width, r.height);
        let times = format!("{classify:>11.4} {kernel:>11.4} {gpu:>11.4} {cpu:>11.4} {ratio:>9.2}");
        let errors = format!(
            "{:>10.2e} {:>10.2e} {:>9}",
            r.max_rel, r.rms_rel, r.overflowed
        );
        let _ = writeln!(s, "{:<16} {size:>9} {times} {errors}", r.scene);
    }
    s
}

/// The results as CSV.
pub fn format_csv(adapter: &str, rows: &[RenderBench]) -> String {
    let mut s = String::from("scene,width,height,adapter,classify_s,gpu_kernel_s,gpu_total_s,cpu_f64_s,cpu_over_gpu,max_rel,rms_rel,overflowed\n");
    for r in rows {
        let times: Vec<String> = r.seconds().iter().map(|t| t.to_string()).collect();
        let adapter = adapter.replace('"', "'");
        let errors = format!("{},{},{}", r.max_rel, r.rms_rel, r.overflowed);
        let _ = writeln!(
            s,
            "{},{},{},\"{adapter}\",{},{errors}",
            r.scene,
            r.width,
            r.height,
            times.join(",")
        );
    }
    s
}

/// One scene's interreflection measurements: the scene's own solution, its two indirect
/// modes, and both against a converged solution with half the patch size.
#[derive(Clone, Debug)]
pub(crate) struct InterreflectionBench {
    /// Scene name.
    pub scene: String,
    /// Patches of the scene's solution.
    pub patches: usize,
    /// Form-factor time (incl. balancing) of the scene's solution.
    pub form_factor: Duration,
    /// Bounce time.
    pub bounce: Duration,
    /// Whole solve (patches, form factors, bounces, interpolation nodes).
    pub solve: Duration,
    /// Patches of the reference (half patch size, converged).
    pub reference_patches: usize,
    /// Reference solve time.
    pub reference_solve: Duration,
    /// Sample points (visible surface points of a 64×64 view).
    pub points: usize,
    /// Mean time per point, interpolated mode.
    pub interpolated_time: Duration,
    /// Mean time per point, exact gather.
    pub exact_time: Duration,
    /// Mean |interpolated − reference| / mean reference.
    pub interpolated_error: f64,
    /// Mean |exact − reference| / mean reference.
    pub exact_error: f64,
    /// Mean |interpolated − exact| / mean exact.
    pub interpolated_vs_exact: f64,
}

/// Benchmarks the interreflection of `scene` (None when the scene has none).
pub(crate) fn bench_interreflection(
    name: &str,
    scene: &Scene,
) -> Result<Option<InterreflectionBench>> {
    use crate::radiosity::{is_off, Options, Solution};
    if is_off(scene) || scene.camera.is_none() {
        return Ok(None);
    }
    let quiet = |_: &str, _: u64, _: u64| {};
    let t = Instant::now();
    let sol = Solution::solve_with(scene, &Options::of(scene), &quiet)?;
    let solve = t.elapsed();
    let reference_opts = Options {
        bounces: crate::scene::Bounces::Converge,
        patch_size: scene.interreflection.patch_size / 2.0,
        interpolation: false,
    };
    let t = Instant::now();
    let reference = Solution::solve_with(scene, &reference_opts, &quiet)?;
    let reference_solve = t.elapsed();
    let mut small = scene.clone();
    if let Some(c) = small.camera.as_mut() {
        c.width = 64;
        c.height = 64;
    }
    let frame = render_cpu(&small, &classify(&small), || {})?;
    let pts: Vec<_> = frame
        .pixels
        .iter()
        .filter(|p| matches!(p.kind, PixelKind::Room | PixelKind::Object))
        .collect();
    // One value per point, and the mean time per point.
    let per_point = |f: &dyn Fn(&crate::render::Pixel) -> f64| {
        let t = Instant::now();
        let v: Vec<f64> = pts.iter().map(|p| f(p)).collect();
        (v, t.elapsed() / pts.len().max(1) as u32)
    };
    let (interp, interpolated_time) = per_point(&|p| sol.indirect_interpolated(p.face, p.position));
    let (exact, exact_time) = per_point(&|p| sol.indirect_exact(p.position, p.normal));
    let refv: Vec<f64> = {
        use rayon::prelude::*;
        pts.par_iter()
            .map(|p| reference.indirect_exact(p.position, p.normal))
            .collect()
    };
    let mean_abs = |a: &[f64], b: &[f64]| {
        let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum();
        let m: f64 = b.iter().sum();
        if m > 0.0 {
            d / m
        } else {
            0.0
        }
    };
    let st = sol.stats();
    Ok(Some(InterreflectionBench {
        scene: name.to_string(),
        patches: st.patches,
        form_factor: st.form_factor_time + st.balance_time,
        bounce: st.bounce_time,
        solve,
        reference_patches: reference.stats().patches,
        reference_solve,
        points: pts.len(),
        interpolated_time,
        exact_time,
        interpolated_error: mean_abs(&interp, &refv),
        exact_error: mean_abs(&exact, &refv),
        interpolated_vs_exact: mean_abs(&interp, &exact),
    }))
}

/// The interreflection results as a table.
pub(crate) fn format_interreflection_table(rows: &[InterreflectionBench]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<16} {:>7} {:>8} {:>9} {:>8} {:>9} {:>9} {:>7} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "interreflection",
        "patches",
        "ff s",
        "bounce s",
        "solve s",
        "ref patch",
        "ref solve",
        "points",
        "interp us",
        "exact us",
        "interp err",
        "exact err",
        "int vs ex"
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{:<16} {:>7} {:>8.3} {:>9.4} {:>8.3} {:>9} {:>9.3} {:>7} {:>10.2} {:>10.1} {:>10.2e} {:>10.2e} {:>10.2e}",
            r.scene,
            r.patches,
            r.form_factor.as_secs_f64(),
            r.bounce.as_secs_f64(),
            r.solve.as_secs_f64(),
            r.reference_patches,
            r.reference_solve.as_secs_f64(),
            r.points,
            r.interpolated_time.as_secs_f64() * 1e6,
            r.exact_time.as_secs_f64() * 1e6,
            r.interpolated_error,
            r.exact_error,
            r.interpolated_vs_exact
        );
    }
    let _ = writeln!(
        s,
        "(errors: mean |indirect − reference| / mean reference over the visible points of a 64×64 view; reference: half the patch size, bounces until converged)"
    );
    s
}

/// One row of the time-against-error comparison of exact evaluation and Monte Carlo.
#[derive(Clone, Debug)]
pub(crate) struct McRow {
    /// Scene name.
    pub scene: String,
    /// "exact gpu f32", "exact cpu f64", "monte carlo gpu", "monte carlo cpu".
    pub method: &'static str,
    /// Rays per point (0 for the exact methods).
    pub samples: u32,
    /// Points evaluated.
    pub points: usize,
    /// Wall time for all points.
    pub time: Duration,
    /// RMS relative error against the f64 exact values (points with E > 1 lx).
    pub rms_rel: f64,
    /// Max relative error.
    pub max_rel: f64,
}

fn rel_errors(values: &[f64], exact: &[f64]) -> (f64, f64) {
    let mut sum2 = 0.0;
    let mut max: f64 = 0.0;
    let mut n = 0usize;
    for (v, e) in values.iter().zip(exact) {
        if *e > 1.0 {
            let r = (v - e).abs() / e;
            sum2 += r * r;
            max = max.max(r);
            n += 1;
        }
    }
    ((sum2 / n.max(1) as f64).sqrt(), max)
}

/// Exact (GPU f32 and CPU f64) against Monte Carlo (GPU and CPU, `gpu_counts` and
/// `cpu_counts` rays per point) on the work-plane grid of the scene (height 0.85 m,
/// spacing 0.25 m, margin 0.5 m), direct light only.
pub(crate) fn bench_montecarlo(
    ctx: &GpuContext,
    name: &str,
    scene: &Scene,
    gpu_counts: &[u32],
    cpu_counts: &[u32],
) -> Result<Vec<McRow>> {
    use rayon::prelude::*;
    let spec = crate::grid::PlaneSpec {
        height: 0.85,
        spacing: 0.25,
        margin: 0.5,
    };
    let grid = crate::grid::Grid::new(scene, &spec)?;
    let pts: Vec<(glam::DVec3, glam::DVec3)> = grid
        .points
        .iter()
        .filter(|p| p.status == crate::grid::PointStatus::Ok)
        .map(|p| (p.p, glam::DVec3::Z))
        .collect();
    let ds = crate::direct::DirectScene::new(scene);
    let row = |method, samples, time, values: &[f64], exact: &[f64]| {
        let (rms_rel, max_rel) = rel_errors(values, exact);
        McRow {
            scene: name.to_string(),
            method,
            samples,
            points: pts.len(),
            time,
            rms_rel,
            max_rel,
        }
    };
    let t = Instant::now();
    let exact: Vec<f64> = pts
        .par_iter()
        .map(|(p, n)| crate::direct::direct_illuminance(&ds, *p, *n).total())
        .collect();
    let cpu_time = t.elapsed();
    let mut rows = vec![McRow {
        scene: name.to_string(),
        method: "exact cpu f64",
        samples: 0,
        points: pts.len(),
        time: cpu_time,
        rms_rel: 0.0,
        max_rel: 0.0,
    }];
    let eval = crate::gpu::GpuEvaluator::new(ctx, scene);
    let _ = eval.evaluate_points(&pts)?; // warm-up (pipeline compilation)
    let t = Instant::now();
    let (gpu, _) = eval.evaluate_points(&pts)?;
    let gpu_time = t.elapsed();
    let gpu: Vec<f64> = gpu.iter().map(|b| b.total()).collect();
    rows.push(row("exact gpu f32", 0, gpu_time, &gpu, &exact));
    let mc_kernel = crate::montecarlo::MonteCarloKernel::new(ctx);
    let _ = mc_kernel.run(ctx, &eval.packed, &pts[..pts.len().min(64)], 32, 1)?; // warm-up
    for &n in gpu_counts {
        let t = Instant::now();
        let mc = mc_kernel.run(ctx, &eval.packed, &pts, n, 12345)?;
        rows.push(row("monte carlo gpu", n, t.elapsed(), &mc, &exact));
    }
    for &n in cpu_counts {
        let t = Instant::now();
        let mc: Vec<f64> = pts
            .par_iter()
            .enumerate()
            .map(|(i, (p, nn))| crate::montecarlo::montecarlo(&ds, *p, *nn, i as u32, n, 12345))
            .collect();
        rows.push(row("monte carlo cpu", n, t.elapsed(), &mc, &exact));
    }
    Ok(rows)
}

/// Rays per point (log-interpolated) at which a Monte Carlo series reaches `target` RMS
/// relative error, and the time that takes; None when it never does.
pub(crate) fn reach(rows: &[McRow], method: &str, target: f64) -> Option<(f64, f64)> {
    let s: Vec<&McRow> = rows.iter().filter(|r| r.method == method).collect();
    for w in s.windows(2) {
        let (a, b) = (w[0], w[1]);
        if a.rms_rel > target && b.rms_rel <= target {
            let f = (target.ln() - a.rms_rel.ln()) / (b.rms_rel.ln() - a.rms_rel.ln());
            let lerp = |x: f64, y: f64| (x.ln() + f * (y.ln() - x.ln())).exp();
            return Some((
                lerp(a.samples as f64, b.samples as f64),
                lerp(a.time.as_secs_f64(), b.time.as_secs_f64()),
            ));
        }
    }
    s.first()
        .filter(|r| r.rms_rel <= target)
        .map(|r| (r.samples as f64, r.time.as_secs_f64()))
}

/// The Monte Carlo comparison as a table, with the 1 % crossing per scene.
pub(crate) fn format_montecarlo(rows: &[McRow]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{:<16} {:<16} {:>8} {:>7} {:>10} {:>10} {:>10}",
        "scene", "method", "rays/pt", "points", "time s", "rms rel", "max rel"
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{:<16} {:<16} {:>8} {:>7} {:>10.4} {:>10.2e} {:>10.2e}",
            r.scene,
            r.method,
            if r.samples == 0 {
                "exact".to_string()
            } else {
                r.samples.to_string()
            },
            r.points,
            r.time.as_secs_f64(),
            r.rms_rel,
            r.max_rel
        );
    }
    let mut scenes: Vec<&str> = rows.iter().map(|r| r.scene.as_str()).collect();
    scenes.dedup();
    for sc in scenes {
        let mine: Vec<McRow> = rows.iter().filter(|r| r.scene == sc).cloned().collect();
        let exact = mine
            .iter()
            .find(|r| r.method == "exact gpu f32")
            .map(|r| r.time.as_secs_f64())
            .unwrap_or(0.0);
        match reach(&mine, "monte carlo gpu", 0.01) {
            Some((n, t)) => {
                let _ = writeln!(
                    s,
                    "{sc}: Monte Carlo on the GPU reaches 1 % RMS error at about {n:.0} rays per point in {t:.3} s; the exact GPU evaluation takes {exact:.3} s ({:.1}× faster) with RMS error {:.1e}",
                    t / exact.max(1e-12),
                    mine.iter().find(|r| r.method == "exact gpu f32").map(|r| r.rms_rel).unwrap_or(0.0)
                );
            }
            None => {
                // Extrapolate along the last two points' slope in log-log (≈ −1/2) and
                // with time proportional to rays.
                let mc: Vec<&McRow> = mine
                    .iter()
                    .filter(|r| r.method == "monte carlo gpu")
                    .collect();
                if let [.., a, b] = mc[..] {
                    let slope = (b.rms_rel.ln() - a.rms_rel.ln())
                        / ((b.samples as f64).ln() - (a.samples as f64).ln());
                    let n = b.samples as f64 * (0.01 / b.rms_rel).powf(1.0 / slope);
                    let t = b.time.as_secs_f64() * n / b.samples as f64;
                    let _ = writeln!(
                        s,
                        "{sc}: Monte Carlo on the GPU does not reach 1 % RMS error within {} rays per point; extrapolated (slope {slope:.2}): about {n:.2e} rays per point, {t:.0} s — the exact GPU evaluation takes {exact:.3} s ({:.0}× faster)",
                        b.samples,
                        t / exact.max(1e-12)
                    );
                }
            }
        }
    }
    s
}

/// The Monte Carlo comparison as CSV.
pub(crate) fn format_montecarlo_csv(rows: &[McRow]) -> String {
    let mut s = String::from("scene,method,rays_per_point,points,time_s,rms_rel,max_rel\n");
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            r.scene,
            r.method,
            r.samples,
            r.points,
            r.time.as_secs_f64(),
            r.rms_rel,
            r.max_rel
        );
    }
    s
}

/// The log-log plot of time against RMS error (one series per scene and method; the
/// f64 reference has no error and is not drawn).
pub(crate) fn montecarlo_plot(rows: &[McRow]) -> Vec<u8> {
    use crate::output::plot::{loglog, Series};
    const COLORS: [[u8; 3]; 8] = [
        [200, 30, 30],
        [30, 90, 200],
        [30, 150, 60],
        [200, 120, 0],
        [140, 40, 160],
        [0, 150, 150],
        [120, 120, 120],
        [0, 0, 0],
    ];
    let mut series = Vec::new();
    let mut keys: Vec<(String, &str)> = Vec::new();
    for r in rows {
        if r.method != "exact cpu f64" && !keys.iter().any(|(s, m)| *s == r.scene && *m == r.method)
        {
            keys.push((r.scene.clone(), r.method));
        }
    }
    for (k, (sc, m)) in keys.iter().enumerate() {
        series.push(Series {
            name: format!("{sc}: {m}"),
            color: COLORS[k % COLORS.len()],
            points: rows
                .iter()
                .filter(|r| r.scene == *sc && r.method == *m)
                .map(|r| (r.time.as_secs_f64(), r.rms_rel.max(1e-9)))
                .collect(),
        });
    }
    loglog(
        800,
        600 + 11 * (series.len() as u32).div_ceil(2),
        "direct illuminance: time against RMS relative error",
        "time (s)",
        "RMS rel error",
        &series,
    )
}
