//! A Monte Carlo estimator of the same direct illuminance, for `skylight bench`: the
//! curve a sampling renderer has to live on. Cosine-weighted rays from P; E = π · mean of
//! the luminance each ray meets first (interior objects and walls black; through a window,
//! the exterior object, ground or sky it meets). The GPU version is the `montecarlo` entry
//! of `shaders/gbuffer.wgsl`; [`montecarlo`] here is its f64 mirror with the same random
//! numbers.

use crate::direct::DirectScene;
use crate::gpu::direct::{bind_buffers, output_buffer, read_buffer, storage, SceneBuffers};
use crate::gpu::pack::{GpuCamera, GpuPixel, GpuSample, NO_LIST};
use crate::gpu::{GpuContext, GpuScene};
use crate::render::gbuffer::{outside_luminance, ray_enter, room_exit, window_at};
use crate::Result;
use glam::DVec3;
use wgpu::util::DeviceExt;

/// Rays per invocation (keep in sync with MC_CHUNK in gbuffer.wgsl).
pub const MC_CHUNK: u32 = 32;

/// PCG hash, as in gbuffer.wgsl.
pub fn pcg_hash(v: u32) -> u32 {
    let state = v.wrapping_mul(747796405).wrapping_add(2891336453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277803737);
    (word >> 22) ^ word
}

/// A uniform number in [0, 1) from a counter, as in gbuffer.wgsl.
pub fn uniform01(v: u32) -> f64 {
    (pcg_hash(v) >> 8) as f64 / 16777216.0
}

/// The luminance a ray from `o` in direction `d` meets first.
pub fn trace_luminance(ds: &DirectScene, o: DVec3, d: DVec3) -> f64 {
    let (t_exit, _) = room_exit(ds, o, d);
    if (0..ds.interior_count).any(|si| ray_enter(ds, si, o, d).is_some_and(|(t, _)| t < t_exit)) {
        return 0.0;
    }
    if !t_exit.is_finite() {
        return 0.0;
    }
    let x = o + d * t_exit;
    match window_at(ds, x) {
        Some(w) => outside_luminance(ds, w, x, d),
        None => 0.0,
    }
}

/// The estimate of E at (p, n) from `rays` rays (rounded up to whole chunks), point
/// index `point` and `seed` choosing the random numbers.
pub fn montecarlo(ds: &DirectScene, p: DVec3, n: DVec3, point: u32, rays: u32, seed: u32) -> f64 {
    let n = n.normalize();
    let t = if n.x.abs() > 0.9 { DVec3::Y } else { DVec3::X };
    let b1 = n.cross(t).normalize();
    let b2 = n.cross(b1);
    let count = rays.div_ceil(MC_CHUNK) * MC_CHUNK;
    let mut sum = 0.0;
    for ray in 0..count {
        let key = seed ^ pcg_hash(point.wrapping_mul(9781).wrapping_add(pcg_hash(ray)));
        let u1 = uniform01(key);
        let u2 = uniform01(key ^ 0x9e3779b9);
        let r = u1.sqrt();
        let phi = std::f64::consts::TAU * u2;
        let d = (b1 * (r * phi.cos()) + b2 * (r * phi.sin()) + n * (1.0 - u1).max(0.0).sqrt())
            .normalize();
        sum += trace_luminance(ds, p, d);
    }
    std::f64::consts::PI * sum / count as f64
}

/// The compiled `montecarlo` entry of gbuffer.wgsl (compile once, estimate many times).
pub struct MonteCarloKernel {
    pipeline: wgpu::ComputePipeline,
}

impl MonteCarloKernel {
    /// Compiles the kernel.
    pub fn new(ctx: &GpuContext) -> Self {
        let module = ctx
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("gbuffer.wgsl (montecarlo)"),
                source: wgpu::ShaderSource::Wgsl(crate::gpu::shaders::gbuffer_source().into()),
            });
        let pipeline = ctx
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("montecarlo"),
                layout: None,
                module: &module,
                entry_point: Some("montecarlo"),
                compilation_options: Default::default(),
                cache: None,
            });
        MonteCarloKernel { pipeline }
    }

    /// The GPU estimator: E at every point from `rays` rays each.
    pub fn run(
        &self,
        ctx: &GpuContext,
        scene: &GpuScene,
        points: &[(DVec3, DVec3)],
        rays: u32,
        seed: u32,
    ) -> Result<Vec<f64>> {
        montecarlo_gpu_with(ctx, &self.pipeline, scene, points, rays, seed)
    }
}

fn montecarlo_gpu_with(
    ctx: &GpuContext,
    pipeline: &wgpu::ComputePipeline,
    scene: &GpuScene,
    points: &[(DVec3, DVec3)],
    rays: u32,
    seed: u32,
) -> Result<Vec<f64>> {
    let device = &ctx.device;
    let bufs = SceneBuffers::upload(ctx, scene);
    let samples: Vec<GpuSample> = points
        .iter()
        .map(|(p, n)| scene.sample(*p, *n, NO_LIST))
        .collect();
    let samples_buf = storage(
        device,
        "samples",
        bytemuck::cast_slice(&samples),
        wgpu::BufferUsages::empty(),
    );
    let chunks = rays.div_ceil(MC_CHUNK).max(1);
    let total = points.len() as u64 * chunks as u64;
    let out = output_buffer(
        device,
        "mc sums",
        total * std::mem::size_of::<GpuPixel>() as u64,
    );
    let layout = pipeline.get_bind_group_layout(0);
    let base = GpuCamera {
        room_plane_count: scene.room_planes.len() as u32,
        window_count: scene.params.window_count,
        interior_count: scene.params.interior_count,
        solid_count: scene.params.solid_count,
        sky_luminance: scene.params.sky_luminance,
        ground_luminance: scene.params.ground_luminance,
        sky_model: scene.params.sky_model,
        mc_points: points.len() as u32,
        mc_chunks: chunks,
        mc_seed: seed,
        ..Default::default()
    };
    // Dispatches of at most 65535 workgroups of 64.
    let per_dispatch = 65_535u64 * 64;
    let mut first = 0u64;
    while first < total {
        let n = (total - first).min(per_dispatch);
        let cam = GpuCamera {
            mc_first: first as u32,
            ..base
        };
        let cam_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mc camera"),
            contents: bytemuck::bytes_of(&cam),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let buffers = [
            &cam_buf,
            &bufs.room_planes,
            &bufs.windows,
            &bufs.window_uv,
            &bufs.solids,
            &bufs.planes,
            &bufs.edges,
            &samples_buf,
            &out,
        ];
        let bind_group = bind_buffers(device, &layout, "montecarlo", &buffers);
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups((n as u32).div_ceil(64), 1, 1);
        }
        ctx.queue.submit([encoder.finish()]);
        first += n;
    }
    let sums: Vec<GpuPixel> = read_buffer(ctx, &out, total as usize)?;
    let count = (chunks * MC_CHUNK) as f64;
    Ok(sums
        .chunks(chunks as usize)
        .map(|c| std::f64::consts::PI * c.iter().map(|s| s.luminance as f64).sum::<f64>() / count)
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converges_to_the_exact_value() {
        let text = "[sky]\nluminance = 1000\n[room]\nbox = { min = [0, 0, 0], max = [6, 4, 3] }\nreflectance = 0.5\n[[window]]\npolygon = [[2, 0, 0.9], [4, 0, 0.9], [4, 0, 2.4], [2, 0, 2.4]]\n[[object]]\nbox = { min = [2.5, 1, 0], max = [3.5, 1.5, 0.7] }\nreflectance = 0.4\n";
        let scene = crate::scene::parse_str(text, std::path::Path::new("mc.toml")).unwrap();
        let ds = DirectScene::new(&scene);
        let (p, n) = (DVec3::new(3.0, 2.5, 0.0), DVec3::Z);
        let exact = crate::direct::direct_illuminance(&ds, p, n).total();
        let est = montecarlo(&ds, p, n, 0, 1 << 16, 7);
        // 65536 rays: the standard error is about E·sqrt((1−f)/(f·N)) with f the visible
        // fraction (~5 %), i.e. ~1.7 % here; allow 4 of them.
        assert!(
            (est - exact).abs() < 0.07 * exact,
            "MC {est} vs exact {exact}"
        );
    }
}
