//! Dispatch of `shaders/direct.wgsl`: upload the scene once ([`SceneBuffers`]), evaluate
//! any number of samples (tiled into dispatches that stay short), read the results back.

use super::buffers::{output_buffer, read_buffer, storage};
use super::buffers::{submit_pass, uniform};
use super::context::GpuContext;
use super::pack::{GpuList, GpuParams, GpuResult, GpuSample, GpuScene};
use crate::Result;
use std::time::{Duration, Instant};

/// Samples per workgroup (keep in sync with `@workgroup_size` in direct.wgsl).
const WORKGROUP: u32 = 64;
/// Samples per dispatch: bounded so that one dispatch stays short (drivers may reset a
/// GPU that runs one command for seconds) and within the workgroup-count limit.
const TILE: u32 = 65_536;

/// The scene's static buffers on the device.
pub(crate) struct SceneBuffers {
    /// Windows.
    pub windows: wgpu::Buffer,
    /// Window vertices (u, v).
    pub window_uv: wgpu::Buffer,
    /// Solids.
    pub solids: wgpu::Buffer,
    /// Solid face planes.
    pub planes: wgpu::Buffer,
    /// Solid edges.
    pub edges: wgpu::Buffer,
    /// Room face planes (outward).
    pub room_planes: wgpu::Buffer,
}

impl SceneBuffers {
    /// Uploads a packed scene.
    pub(crate) fn upload(ctx: &GpuContext, scene: &GpuScene) -> Self {
        let d = &ctx.device;
        let none = wgpu::BufferUsages::empty();
        SceneBuffers {
            windows: storage(d, "windows", bytemuck::cast_slice(&scene.windows), none),
            window_uv: storage(d, "window_uv", bytemuck::cast_slice(&scene.window_uv), none),
            solids: storage(d, "solids", bytemuck::cast_slice(&scene.solids), none),
            planes: storage(d, "planes", bytemuck::cast_slice(&scene.planes), none),
            edges: storage(d, "edges", bytemuck::cast_slice(&scene.edges), none),
            room_planes: storage(
                d,
                "room_planes",
                bytemuck::cast_slice(&scene.room_planes),
                none,
            ),
        }
    }
}

impl SceneBuffers {
    /// The bindings of gbuffer.wgsl's entries (`main` and `montecarlo`): the camera
    /// uniform, the scene, the samples and the per-pixel (or per-chunk) output.
    pub(crate) fn gbuffer_bindings<'a>(
        &'a self,
        camera: &'a wgpu::Buffer,
        samples: &'a wgpu::Buffer,
        out: &'a wgpu::Buffer,
    ) -> [&'a wgpu::Buffer; 9] {
        [
            camera,
            &self.room_planes,
            &self.windows,
            &self.window_uv,
            &self.solids,
            &self.planes,
            &self.edges,
            samples,
            out,
        ]
    }
}

/// Occluder lists on the device.
pub(crate) struct ListBuffers {
    /// Lists, one per (receiving face, window).
    pub lists: wgpu::Buffer,
    /// Solid indices.
    pub items: wgpu::Buffer,
}

impl ListBuffers {
    /// Uploads lists.
    pub(crate) fn upload(ctx: &GpuContext, lists: &[GpuList], items: &[u32]) -> Self {
        let none = wgpu::BufferUsages::empty();
        ListBuffers {
            lists: storage(&ctx.device, "lists", bytemuck::cast_slice(lists), none),
            items: storage(&ctx.device, "list_items", bytemuck::cast_slice(items), none),
        }
    }
}

/// The compiled direct kernel.
pub struct DirectKernel {
    pipeline: wgpu::ComputePipeline,
}

/// Per-sample output of the kernel and how long it took.
pub struct GpuRun {
    /// One result per sample.
    pub results: Vec<GpuResult>,
    /// Wall time from the first submit until the results were read back.
    pub kernel_time: Duration,
}

impl DirectKernel {
    /// Compiles the kernel.
    pub(crate) fn new(ctx: &GpuContext) -> Self {
        DirectKernel {
            pipeline: ctx.compute_pipeline("direct.wgsl", &super::shaders::direct_source(), "main"),
        }
    }

    /// Submits the kernel over `count` samples already on the device, writing `results`
    /// (one [`GpuResult`] per sample). Does not wait.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn dispatch(
        &self,
        ctx: &GpuContext,
        scene: &GpuScene,
        bufs: &SceneBuffers,
        lists: &ListBuffers,
        samples: &wgpu::Buffer,
        count: u32,
        results: &wgpu::Buffer,
    ) {
        let device = &ctx.device;
        let mut offset = 0u32;
        while offset < count {
            let n = (count - offset).min(TILE);
            let params = GpuParams {
                sample_count: n,
                sample_offset: offset,
                work_budget: scene
                    .params
                    .work_budget
                    .min(super::pack::work_budget(&ctx.info)),
                ..scene.params
            };
            let params_buf = uniform(device, "params", &params);
            let buffers = [
                &params_buf,
                &bufs.windows,
                &bufs.window_uv,
                &bufs.solids,
                &bufs.planes,
                &bufs.edges,
                samples,
                &lists.lists,
                &lists.items,
                results,
            ];
            submit_pass(
                ctx,
                &self.pipeline,
                "direct",
                &buffers,
                [n.div_ceil(WORKGROUP), 1, 1],
            );
            offset += n;
        }
    }

    /// Uploads `samples` with their lists, evaluates them and reads the results back.
    pub(crate) fn run(
        &self,
        ctx: &GpuContext,
        scene: &GpuScene,
        samples: &[GpuSample],
        lists: &[GpuList],
        list_items: &[u32],
    ) -> Result<GpuRun> {
        let start = Instant::now();
        let bufs = SceneBuffers::upload(ctx, scene);
        let list_bufs = ListBuffers::upload(ctx, lists, list_items);
        let samples_buf = storage(
            &ctx.device,
            "samples",
            bytemuck::cast_slice(samples),
            wgpu::BufferUsages::empty(),
        );
        let results = output_buffer(
            &ctx.device,
            "results",
            (samples.len() * std::mem::size_of::<GpuResult>()) as u64,
        );
        self.dispatch(
            ctx,
            scene,
            &bufs,
            &list_bufs,
            &samples_buf,
            samples.len() as u32,
            &results,
        );
        let results = read_buffer::<GpuResult>(ctx, &results, samples.len())?;
        Ok(GpuRun {
            results,
            kernel_time: start.elapsed(),
        })
    }
}
