//! Dispatch of the `montecarlo` entry of `shaders/gbuffer.wgsl`: the sampling estimator
//! `skylight bench` compares with the exact kernels. Its f64 mirror (same random numbers)
//! is [`crate::montecarlo::montecarlo`].

use super::buffers::{output_buffer, read_buffer, storage, submit_pass, uniform};
use super::direct::SceneBuffers;
use super::pack::{GpuCamera, GpuPixel, GpuSample, NO_LIST};
use super::{GpuContext, GpuScene};
use crate::montecarlo::MC_CHUNK;
use crate::Result;
use glam::DVec3;

/// The compiled `montecarlo` entry of gbuffer.wgsl (compile once, estimate many times).
pub struct MonteCarloKernel {
    pipeline: wgpu::ComputePipeline,
}

impl MonteCarloKernel {
    /// Compiles the kernel.
    pub(crate) fn new(ctx: &GpuContext) -> Self {
        MonteCarloKernel {
            pipeline: ctx.compute_pipeline(
                "gbuffer.wgsl (montecarlo)",
                &super::shaders::gbuffer_source(),
                "montecarlo",
            ),
        }
    }

    /// The GPU estimator: E at every point from `rays` rays each.
    pub(crate) fn run(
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
        let cam_buf = uniform(device, "mc camera", &cam);
        let buffers = bufs.gbuffer_bindings(&cam_buf, &samples_buf, &out);
        submit_pass(
            ctx,
            pipeline,
            "montecarlo",
            &buffers,
            [(n as u32).div_ceil(64), 1, 1],
        );
        first += n;
    }
    let sums: Vec<GpuPixel> = read_buffer(ctx, &out, total as usize)?;
    let count = (chunks * MC_CHUNK) as f64;
    Ok(sums
        .chunks(chunks as usize)
        .map(|c| std::f64::consts::PI * c.iter().map(|s| s.luminance as f64).sum::<f64>() / count)
        .collect())
}
