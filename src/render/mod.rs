//! Offscreen rendering: primary visibility (a G-buffer), the direct kernel at every
//! visible point, and tone mapping to an image. The same steps run on the GPU
//! ([`render_gpu`]: `shaders/gbuffer.wgsl` then `shaders/direct.wgsl`) and on the CPU in
//! f64 ([`render_cpu`]: [`gbuffer::trace_primary`] then [`crate::direct::evaluate_sample`]).

pub mod df;
pub mod gbuffer;
pub mod job;
pub mod lists;
pub mod tonemap;

use crate::classify::Classification;
use crate::direct::{Breakdown, DirectScene};
use crate::gpu::direct::{output_buffer, read_buffer, ListBuffers, SceneBuffers};
use crate::gpu::pack::{scene_origin, GpuPixel, GpuSample};
use crate::gpu::{DirectKernel, GpuContext, GpuScene};
use crate::scene::{Camera, Scene};
use crate::{Error, Result};
use glam::DVec3;
use std::time::{Duration, Instant};

/// An orthonormal camera frame from a scene camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraFrame {
    /// Unit view direction.
    pub forward: DVec3,
    /// Unit right.
    pub right: DVec3,
    /// Unit up (orthogonal to forward).
    pub up: DVec3,
    /// tan(vertical fov / 2).
    pub tan_half_fov: f64,
    /// Width / height.
    pub aspect: f64,
}

impl CameraFrame {
    /// The frame of `cam`.
    pub fn new(cam: &Camera) -> Self {
        let forward = (cam.look_at - cam.eye).normalize();
        let right = forward.cross(cam.up).normalize();
        let up = right.cross(forward);
        CameraFrame {
            forward,
            right,
            up,
            tan_half_fov: (cam.fov_deg.to_radians() * 0.5).tan(),
            aspect: cam.width as f64 / cam.height as f64,
        }
    }
}

/// What one pixel shows, with its illuminance.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pixel {
    /// What the camera ray hit.
    pub kind: PixelKind,
    /// Receiving-face id (for surfaces).
    pub face: u32,
    /// For surfaces: direct illuminance (lux); zero otherwise.
    pub direct: Breakdown,
    /// For surfaces: indirect illuminance (lux).
    pub indirect: f64,
    /// Surface luminance (ρE/π) or, through a window, the luminance seen (cd/m²).
    pub luminance: f64,
    /// The visible point (world coordinates; surfaces only).
    pub position: DVec3,
    /// The receiving normal there (surfaces only).
    pub normal: DVec3,
}

/// What a camera ray hit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PixelKind {
    /// A room face.
    Room,
    /// An interior object's face.
    Object,
    /// Sky, ground or an exterior object through a window.
    Window,
    /// Nothing (only when the eye is outside the room).
    #[default]
    Nothing,
}

impl PixelKind {
    fn from_code(code: u32) -> Self {
        match code {
            0 => PixelKind::Room,
            1 => PixelKind::Object,
            2 => PixelKind::Window,
            _ => PixelKind::Nothing,
        }
    }
}

/// A rendered frame before tone mapping.
#[derive(Clone, Debug, Default)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major pixels, top row first.
    pub pixels: Vec<Pixel>,
    /// Timings and counts.
    pub stats: RenderStats,
}

/// What a render did and how long it took.
#[derive(Clone, Debug, Default)]
pub struct RenderStats {
    /// Classification (CPU).
    pub classify_time: Duration,
    /// G-buffer + direct kernel (GPU: from the first submit until the results were read).
    pub kernel_time: Duration,
    /// Whole render.
    pub total_time: Duration,
    /// Samples the kernel flagged and the CPU recomputed in f64.
    pub overflowed: usize,
    /// The same, by reason.
    pub flags: crate::gpu::pack::FlagCounts,
    /// Where it ran.
    pub backend: String,
}

/// Surface reflectance per receiving-face id.
pub fn face_reflectances(scene: &Scene) -> Vec<f64> {
    let mut out = scene.room.face_reflectance.clone();
    for o in &scene.objects {
        out.extend(std::iter::repeat_n(o.reflectance, o.solid.faces.len()));
    }
    out
}

/// How the indirect (interreflected) illuminance of a pixel is found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum IndirectMode {
    /// The seed paper's way: bilinear interpolation from the four corners of the pixel's
    /// patch (fast; the default for images).
    #[default]
    Interpolated,
    /// The exact gather E_ind(P) = Σ_j M_j C_j(P) over every visible patch, with
    /// occlusion, at every pixel (slow).
    Exact,
}

/// Adds the interreflection solution's indirect illuminance to every surface pixel and
/// updates the luminance. Does nothing for an inactive (trivial) solution.
pub fn apply_indirect(
    scene: &Scene,
    frame: &mut Frame,
    solution: &crate::radiosity::Solution,
    mode: IndirectMode,
) {
    use rayon::prelude::*;
    if !solution.is_active() {
        return;
    }
    frame.pixels.par_iter_mut().for_each(|px| {
        if matches!(px.kind, PixelKind::Room | PixelKind::Object) {
            px.indirect = match mode {
                IndirectMode::Interpolated => solution.indirect_interpolated(px.face, px.position),
                IndirectMode::Exact => solution.indirect_exact(px.position, px.normal),
            };
        }
    });
    finish_pixels(scene, &mut frame.pixels);
}

fn finish_pixels(scene: &Scene, pixels: &mut [Pixel]) {
    let refl = face_reflectances(scene);
    for px in pixels.iter_mut() {
        if matches!(px.kind, PixelKind::Room | PixelKind::Object) {
            let e = px.direct.total() + px.indirect;
            px.luminance = refl[px.face as usize] * e / std::f64::consts::PI;
        }
    }
}

fn camera_of(scene: &Scene) -> Result<Camera> {
    scene.camera.ok_or_else(|| {
        Error::scene(
            scene.source.display(),
            "camera",
            "render needs a [camera] section",
        )
    })
}

/// The compiled kernels for rendering (compile once, render many frames).
pub struct GpuRenderer<'a> {
    ctx: &'a GpuContext,
    /// At most this many image rows per dispatch band (None: as many as the device's
    /// buffer limits allow). Tests set it to check that banding changes nothing.
    pub max_band_rows: Option<u32>,
    gbuffer: crate::gpu::gbuffer::GbufferKernel,
    direct: DirectKernel,
}

impl<'a> GpuRenderer<'a> {
    /// Compiles the G-buffer and direct kernels.
    pub fn new(ctx: &'a GpuContext) -> Self {
        GpuRenderer {
            max_band_rows: None,
            ctx,
            gbuffer: crate::gpu::gbuffer::GbufferKernel::new(ctx),
            direct: DirectKernel::new(ctx),
        }
    }

    /// Renders `cam` (the scene's camera when None).
    pub fn render(
        &self,
        scene: &Scene,
        classification: &Classification,
        cam: Option<Camera>,
    ) -> Result<Frame> {
        render_with(
            self,
            scene,
            classification,
            match cam {
                Some(c) => c,
                None => camera_of(scene)?,
            },
        )
    }
}

/// Renders the scene's camera on the GPU (compiling the kernels first).
pub fn render_gpu(
    ctx: &GpuContext,
    scene: &Scene,
    classification: &Classification,
) -> Result<Frame> {
    GpuRenderer::new(ctx).render(scene, classification, None)
}

fn render_with(
    r: &GpuRenderer,
    scene: &Scene,
    classification: &Classification,
    cam: Camera,
) -> Result<Frame> {
    let ctx = r.ctx;
    let start = Instant::now();
    let ds = DirectScene::new(scene);
    let packed = GpuScene::new(&ds, scene_origin(scene));
    let lists = lists::gpu_lists(classification);
    let kernel_start = Instant::now();
    let bufs = SceneBuffers::upload(ctx, &packed);
    let list_bufs = ListBuffers::upload(ctx, &lists.lists, &lists.items);
    // Bands of rows small enough for the device's buffer limits (and for one dispatch).
    let row_bytes = cam.width as u64 * std::mem::size_of::<GpuSample>() as u64;
    let limit = ctx
        .limits
        .max_storage_buffer_binding_size
        .min(ctx.limits.max_buffer_size);
    let mut band_rows = ((limit / row_bytes.max(1)) as u32).clamp(1, 65_535 * 8);
    if let Some(cap) = r.max_band_rows {
        band_rows = band_rows.min(cap.max(1));
    }
    let mut gpix: Vec<GpuPixel> = Vec::with_capacity((cam.width * cam.height) as usize);
    let mut results: Vec<[f32; 4]> = Vec::with_capacity(gpix.capacity());
    let mut samples_cpu: Vec<GpuSample> = Vec::new();
    let mut row = 0;
    while row < cam.height {
        let rows = band_rows.min(cam.height - row);
        let count = (cam.width * rows) as usize;
        let samples = output_buffer(
            &ctx.device,
            "samples",
            (count * std::mem::size_of::<GpuSample>()) as u64,
        );
        let pixels_buf = output_buffer(
            &ctx.device,
            "pixels",
            (count * std::mem::size_of::<GpuPixel>()) as u64,
        );
        let mut gcam = packed.camera(&cam, scene.ground_reflectance.is_some());
        gcam.row_offset = row;
        gcam.band_rows = rows;
        r.gbuffer.dispatch(ctx, &bufs, &gcam, &samples, &pixels_buf);
        let out = output_buffer(&ctx.device, "results", (count * 16) as u64);
        r.direct.dispatch(
            ctx,
            &packed,
            &bufs,
            &list_bufs,
            &samples,
            count as u32,
            &out,
        );
        let band_results: Vec<[f32; 4]> = read_buffer(ctx, &out, count)?;
        samples_cpu.extend(read_buffer::<GpuSample>(ctx, &samples, count)?);
        results.extend(band_results);
        gpix.extend(read_buffer::<GpuPixel>(ctx, &pixels_buf, count)?);
        row += rows;
    }
    let kernel_time = kernel_start.elapsed();
    let mut pixels: Vec<Pixel> = gpix
        .iter()
        .zip(&results)
        .zip(&samples_cpu)
        .map(|((g, r), smp)| Pixel {
            kind: PixelKind::from_code(g.kind),
            face: g.face,
            direct: Breakdown {
                sky: r[0] as f64,
                ground: r[1] as f64,
                exterior: r[2] as f64,
            },
            indirect: 0.0,
            luminance: g.luminance as f64,
            position: packed.world_position(smp),
            normal: DVec3::new(smp.n[0] as f64, smp.n[1] as f64, smp.n[2] as f64),
        })
        .collect();
    let mut flags = crate::gpu::pack::FlagCounts::default();
    for r in &results {
        flags.add(r[3]);
    }
    let overflowed: Vec<usize> = results
        .iter()
        .enumerate()
        .filter(|(_, r)| r[3] != 0.0)
        .map(|(i, _)| i)
        .collect();
    if !overflowed.is_empty() {
        let gs = samples_cpu;
        use rayon::prelude::*;
        let redone: Vec<(usize, Breakdown)> = overflowed
            .par_iter()
            .map(|&i| {
                let s = gs[i];
                let p = packed.world_position(&s);
                let n = DVec3::new(s.n[0] as f64, s.n[1] as f64, s.n[2] as f64);
                (
                    i,
                    evaluate_face_sample(&ds, classification, gpix[i].face, p, n),
                )
            })
            .collect();
        for (i, b) in redone {
            pixels[i].direct = b;
        }
    }
    finish_pixels(scene, &mut pixels);
    Ok(Frame {
        width: cam.width,
        height: cam.height,
        pixels,
        stats: RenderStats {
            classify_time: Duration::ZERO,
            kernel_time,
            total_time: start.elapsed(),
            overflowed: overflowed.len(),
            flags,
            backend: format!("gpu: {}", ctx.describe()),
        },
    })
}

/// Direct illuminance at a point of receiving face `face`, using the face's lists.
pub fn evaluate_face_sample(
    ds: &DirectScene,
    c: &Classification,
    face: u32,
    p: DVec3,
    n: DVec3,
) -> Breakdown {
    let mut total = Breakdown::default();
    for w in 0..c.window_count {
        let entry = &c.entries[face as usize * c.window_count + w];
        if entry.class == crate::classify::FaceClass::Unlit {
            continue;
        }
        let b = crate::direct::evaluate_window(
            ds,
            w,
            p,
            n.normalize(),
            &entry.occluders,
            &entry.exteriors,
        );
        total += b;
    }
    total
}

/// Renders the scene's camera on the CPU in f64, in parallel; `progress(rows_done)` is
/// called after each row.
pub fn render_cpu(
    scene: &Scene,
    classification: &Classification,
    progress: impl Fn() + Sync,
) -> Result<Frame> {
    use rayon::prelude::*;
    let start = Instant::now();
    let cam = camera_of(scene)?;
    let ds = DirectScene::new(scene);
    let frame = CameraFrame::new(&cam);
    let rows: Vec<Vec<Pixel>> = (0..cam.height)
        .into_par_iter()
        .map(|y| {
            let row = (0..cam.width)
                .map(|x| {
                    let hit = gbuffer::trace_primary(&ds, &cam, &frame, x, y);
                    let mut px = Pixel {
                        kind: hit.kind,
                        face: hit.face,
                        luminance: hit.luminance,
                        position: hit.p,
                        normal: hit.n,
                        ..Default::default()
                    };
                    if matches!(hit.kind, PixelKind::Room | PixelKind::Object) {
                        px.direct =
                            evaluate_face_sample(&ds, classification, hit.face, hit.p, hit.n);
                    }
                    px
                })
                .collect();
            progress();
            row
        })
        .collect();
    let mut pixels: Vec<Pixel> = rows.into_iter().flatten().collect();
    finish_pixels(scene, &mut pixels);
    let elapsed = start.elapsed();
    Ok(Frame {
        width: cam.width,
        height: cam.height,
        pixels,
        stats: RenderStats {
            classify_time: Duration::ZERO,
            kernel_time: elapsed,
            total_time: elapsed,
            overflowed: 0,
            flags: Default::default(),
            backend: "cpu: f64 reference".into(),
        },
    })
}
