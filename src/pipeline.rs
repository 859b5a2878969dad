//! The stages every command runs, in this order, each a function with a typed input and
//! output:
//!
//! ```text
//! load ──► classify ──► solve (interreflection; trivial when off) ──► evaluate ──► outputs
//! Path     Scene        Classified                                     Frame / values
//!                        └─ Arc<Solution> ────────────────────────────► add_indirect
//! ```
//!
//! `evaluate` runs on an [`Engine`]: the WGSL kernels (samples they flag are recomputed
//! in f64) or the f64 reference. `render`, `figure5`, `points`, `grid`, `check`, the
//! preview and `bench` call these stages (see `docs/ARCHITECTURE.md`); the modules behind
//! them never call back up.

use crate::backend::{Resolved, Selection};
use crate::classify::Classification;
use crate::gpu::GpuContext;
use crate::radiosity::Solution;
use crate::render::{Frame, IndirectMode};
use crate::scene::Scene;
use crate::{Error, Result};
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How a long stage reports progress: (what, done, total).
pub(crate) type Progress<'a> = &'a (dyn Fn(&str, u64, u64) + Sync);

/// Where the direct light is evaluated.
pub(crate) enum Engine<'a> {
    /// The f64 reference, in parallel on the CPU.
    Cpu,
    /// The WGSL kernels.
    Gpu(&'a GpuContext),
}

impl<'a> Engine<'a> {
    /// The engine a backend selection resolved to.
    pub(crate) fn of(selection: &'a Selection) -> Self {
        Self::resolved(&selection.resolved)
    }

    /// The engine of a resolved backend.
    pub(crate) fn resolved(resolved: &'a Resolved) -> Self {
        match resolved {
            Resolved::Cpu => Engine::Cpu,
            Resolved::Gpu(ctx) => Engine::Gpu(ctx),
        }
    }
}

/// Stage 1: reads and validates a scene file. A file that does not exist is a bad
/// argument (exit status 2); coordinates f64 cannot resolve are a runtime limit (exit
/// status 1, [`Scene::check_precision`]).
pub fn load(path: &Path) -> Result<Scene> {
    let scene = crate::scene::load(path).map_err(|e| match e {
        Error::Io { ref source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
            Error::Usage(format!("{}: scene file not found", path.display()))
        }
        e => e,
    })?;
    scene.check_precision()?;
    for w in &scene.warnings {
        eprintln!("skylight: warning: {}: {w}", path.display());
    }
    Ok(scene)
}

/// The classification of a scene's receiving faces, with the time it took.
pub(crate) struct Classified {
    /// Lit / partly lit / unlit per (face, window) and the conservative occluder lists.
    pub classification: Classification,
    /// How long [`classify`] took.
    pub time: Duration,
}

/// Stage 2: the shadow-volume classification ([`crate::classify::classify`]).
pub(crate) fn classify(scene: &Scene) -> Classified {
    let t = Instant::now();
    let classification = crate::classify::classify(scene);
    Classified {
        classification,
        time: t.elapsed(),
    }
}

/// Stage 3: the scene's interreflection solution (trivial when the scene has none),
/// cached per scene content so that repeated renders and the preview's frames reuse it.
pub(crate) fn solve(scene: &Scene, progress: Progress) -> Result<Arc<Solution>> {
    Solution::cached(scene, progress)
}

/// Stage 3 for the preview's reloads, which a newer edit or closing the window may make
/// useless: [`solve`], stopped with an error as soon as `cancel` is requested.
pub(crate) fn solve_cancellable(
    scene: &Scene,
    progress: Progress,
    cancel: crate::radiosity::Cancel,
) -> Result<Arc<Solution>> {
    Solution::cached_cancellable(scene, progress, cancel)
}

/// Stage 4 for a camera: the direct light of every pixel of the scene's camera on
/// `engine` (`progress` reports the rows of a CPU render).
pub(crate) fn evaluate_frame(
    scene: &Scene,
    classified: &Classified,
    engine: &Engine,
    progress: Progress,
) -> Result<Frame> {
    let mut frame = match engine {
        Engine::Cpu => {
            let rows = scene.camera.map(|c| c.height as u64).unwrap_or(0);
            let done = std::sync::atomic::AtomicU64::new(0);
            crate::render::render_cpu(scene, &classified.classification, || {
                let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                progress("direct light (cpu)", d, rows);
            })?
        }
        Engine::Gpu(ctx) => {
            crate::render::GpuRenderer::new(ctx).render(scene, &classified.classification, None)?
        }
    };
    frame.stats.classify_time = classified.time;
    Ok(frame)
}

/// Stage 4 + indirect: adds the solution's interreflected light to a frame's surfaces.
pub(crate) fn add_indirect(
    scene: &Scene,
    frame: &mut Frame,
    solution: &Solution,
    mode: IndirectMode,
) {
    crate::render::apply_indirect(scene, frame, solution, mode);
}

/// The direct light at points, as stage 4 returns it for `points` and `grid`.
pub(crate) struct PointValues {
    /// Direct illuminance per point (indirect 0 until [`crate::points::add_indirect`]).
    pub results: Vec<crate::points::PointResult>,
    /// True when the values are the kernel's f32 (printed with f32 precision).
    pub single: bool,
    /// Points the kernel flagged and the f64 reference recomputed (0 on the CPU).
    pub flagged: usize,
    /// The same, by reason.
    pub flags: crate::gpu::pack::FlagCounts,
}

/// Stage 4 for points: the direct light at each (point, normal), every object considered,
/// on `engine`; `tick` is called once per point on the CPU.
pub(crate) fn evaluate_points(
    scene: &Scene,
    engine: &Engine,
    points: &[(glam::DVec3, glam::DVec3)],
    tick: impl Fn() + Sync,
) -> Result<PointValues> {
    PointEvaluator::new(scene, engine).evaluate(points, tick)
}

/// A scene packed once for stage 4 at points, evaluated batch after batch (the `points`
/// command streams its file).
pub(crate) enum PointEvaluator<'a> {
    /// The f64 reference.
    Cpu {
        /// The packed scene.
        packed: crate::direct::DirectScene,
        /// The daylight factor's denominator.
        e_h: f64,
    },
    /// The WGSL kernel with its f64 fallback.
    Gpu {
        /// The uploaded scene.
        eval: Box<crate::gpu::GpuEvaluator<'a>>,
        /// The daylight factor's denominator.
        e_h: f64,
    },
}

impl<'a> PointEvaluator<'a> {
    /// Packs `scene` for `engine`.
    pub(crate) fn new(scene: &Scene, engine: &Engine<'a>) -> Self {
        let e_h = scene.sky.horizontal_illuminance();
        match engine {
            Engine::Cpu => PointEvaluator::Cpu {
                packed: crate::direct::DirectScene::new(scene),
                e_h,
            },
            Engine::Gpu(ctx) => PointEvaluator::Gpu {
                eval: Box::new(crate::gpu::GpuEvaluator::new(ctx, scene)),
                e_h,
            },
        }
    }

    /// The direct light at each (point, normal).
    pub(crate) fn evaluate(
        &self,
        points: &[(glam::DVec3, glam::DVec3)],
        tick: impl Fn() + Sync,
    ) -> Result<PointValues> {
        match self {
            PointEvaluator::Cpu { packed, e_h } => {
                let samples: Vec<crate::points::SamplePoint> = points
                    .iter()
                    .map(|&(p, n)| crate::points::SamplePoint { p, n })
                    .collect();
                Ok(PointValues {
                    results: crate::points::compute_packed(packed, *e_h, &samples, tick),
                    single: false,
                    flagged: 0,
                    flags: Default::default(),
                })
            }
            PointEvaluator::Gpu { eval, e_h } => {
                let (direct, stats) = eval.evaluate_points(points)?;
                Ok(PointValues {
                    results: direct
                        .into_iter()
                        .map(|d| crate::points::PointResult::new(d, 0.0, *e_h))
                        .collect(),
                    single: true,
                    flagged: stats.overflowed,
                    flags: stats.flags,
                })
            }
        }
    }
}

/// The computed frame, with the interreflection solution it used.
pub(crate) struct Rendered {
    /// The frame (direct + indirect per pixel).
    pub frame: Frame,
    /// The interreflection solution (trivial when the scene has none).
    pub solution: std::sync::Arc<Solution>,
}

/// Renders the scene's camera with direct and indirect light: the pipeline's classify,
/// solve, evaluate and add-indirect stages in that order. `progress(stage, done, total)`
/// reports the long steps (the interreflection solve, rows of a CPU render).
pub(crate) fn render_scene(
    scene: &Scene,
    engine: &Engine,
    indirect: IndirectMode,
    progress: &(dyn Fn(&str, u64, u64) + Sync),
) -> Result<Rendered> {
    // Refused before anything is allocated: the image must fit the memory this process
    // may use (a 16384² frame needs ~64 GiB).
    if let Some(cam) = &scene.camera {
        crate::memory::check_image(cam.width, cam.height, crate::memory::available().as_ref())
            .map_err(|m| Error::scene(scene.source.display(), "camera", m))?;
    }
    let start = std::time::Instant::now();
    let classified = classify(scene);
    let solve_start = std::time::Instant::now();
    let solution = solve(scene, progress)?;
    let solve_time = solve_start.elapsed();
    let mut frame = evaluate_frame(scene, &classified, engine, progress)?;
    let indirect_start = std::time::Instant::now();
    add_indirect(scene, &mut frame, &solution, indirect);
    frame.stats.solve_time = solve_time;
    frame.stats.indirect_time = indirect_start.elapsed();
    frame.stats.wall_time = start.elapsed();
    Ok(Rendered { frame, solution })
}

/// The frame `skylight render --backend cpu` computes and writes (direct light from the
/// f64 reference, then the indirect light `indirect` asks for): the pixels of its PNG
/// and Radiance pictures, for a caller (a test) that needs them in memory.
pub fn render_frame_cpu(scene: &Scene, indirect: IndirectMode) -> Result<Frame> {
    Ok(render_scene(scene, &Engine::Cpu, indirect, &|_, _, _| {})?.frame)
}
