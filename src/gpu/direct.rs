//! Dispatch of `shaders/direct.wgsl`: upload the scene once ([`SceneBuffers`]), evaluate
//! any number of samples (tiled into dispatches that stay short), read the results back.

use super::context::GpuContext;
use super::pack::{GpuList, GpuParams, GpuSample, GpuScene};
use crate::{Error, Result};
use bytemuck::Pod;
use std::time::{Duration, Instant};
use wgpu::util::DeviceExt;

/// Samples per workgroup (keep in sync with `@workgroup_size` in direct.wgsl).
const WORKGROUP: u32 = 64;
/// Samples per dispatch: bounded so that one dispatch stays short (drivers may reset a
/// GPU that runs one command for seconds) and within the workgroup-count limit.
const TILE: u32 = 65_536;

/// A storage buffer with the given contents (one zeroed element when empty: wgpu rejects
/// zero-sized bindings).
pub fn storage(
    device: &wgpu::Device,
    label: &str,
    bytes: &[u8],
    extra: wgpu::BufferUsages,
) -> wgpu::Buffer {
    let padded;
    let contents = if bytes.is_empty() {
        padded = vec![0u8; 256];
        &padded[..]
    } else {
        bytes
    };
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents,
        usage: wgpu::BufferUsages::STORAGE | extra,
    })
}

/// A bind group of whole buffers at bindings 0, 1, 2, … in the order given (every kernel
/// here binds only buffers, numbered in declaration order).
pub fn bind_buffers(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    label: &str,
    buffers: &[&wgpu::Buffer],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = buffers
        .iter()
        .enumerate()
        .map(|(i, b)| wgpu::BindGroupEntry {
            binding: i as u32,
            resource: b.as_entire_binding(),
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &entries,
    })
}

/// An empty storage buffer of `size` bytes that can be copied out.
pub fn output_buffer(device: &wgpu::Device, label: &str, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: size.max(256),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    })
}

/// Copies `len` elements of a GPU buffer back to the CPU (waits for the GPU).
pub fn read_buffer<T: Pod>(ctx: &GpuContext, buffer: &wgpu::Buffer, len: usize) -> Result<Vec<T>> {
    let bytes = (len.max(1) * std::mem::size_of::<T>()) as u64;
    let readback = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buffer, 0, &readback, 0, bytes);
    ctx.queue.submit([encoder.finish()]);
    let slice = readback.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| Error::Gpu(format!("device lost or timed out: {e}")))?;
    ctx.check()?;
    rx.recv()
        .map_err(|_| Error::Gpu("readback callback never ran".into()))?
        .map_err(|e| Error::Gpu(format!("readback failed: {e}")))?;
    let view = slice
        .get_mapped_range()
        .map_err(|e| Error::Gpu(format!("readback failed: {e}")))?;
    let mut out: Vec<T> = bytemuck::cast_slice(&view).to_vec();
    drop(view);
    readback.unmap();
    out.truncate(len);
    Ok(out)
}

/// The scene's static buffers on the device.
pub struct SceneBuffers {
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
    pub fn upload(ctx: &GpuContext, scene: &GpuScene) -> Self {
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

/// Occluder lists on the device.
pub struct ListBuffers {
    /// Lists, one per (receiving face, window).
    pub lists: wgpu::Buffer,
    /// Solid indices.
    pub items: wgpu::Buffer,
}

impl ListBuffers {
    /// Uploads lists.
    pub fn upload(ctx: &GpuContext, lists: &[GpuList], items: &[u32]) -> Self {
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
    /// (sky, ground, exterior, status) per sample; status 1 = capacity overflow.
    pub results: Vec<[f32; 4]>,
    /// Wall time from the first submit until the results were read back.
    pub kernel_time: Duration,
}

impl DirectKernel {
    /// Compiles the kernel.
    pub fn new(ctx: &GpuContext) -> Self {
        let source = super::shaders::direct_source();
        let module = ctx
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("direct.wgsl"),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
        let pipeline = ctx
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("direct"),
                layout: None,
                module: &module,
                entry_point: Some("main"),
                compilation_options: Default::default(),
                cache: None,
            });
        DirectKernel { pipeline }
    }

    /// Submits the kernel over `count` samples already on the device, writing `results`
    /// (16 bytes per sample). Does not wait.
    #[allow(clippy::too_many_arguments)]
    pub fn dispatch(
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
        let layout = self.pipeline.get_bind_group_layout(0);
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
            let params_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("params"),
                contents: bytemuck::bytes_of(&params),
                usage: wgpu::BufferUsages::UNIFORM,
            });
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
            let bind_group = bind_buffers(device, &layout, "direct", &buffers);
            let mut encoder = device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &bind_group, &[]);
                pass.dispatch_workgroups(n.div_ceil(WORKGROUP), 1, 1);
            }
            ctx.queue.submit([encoder.finish()]);
            offset += n;
        }
    }

    /// Uploads `samples` with their lists, evaluates them and reads the results back.
    pub fn run(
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
        let results = output_buffer(&ctx.device, "results", (samples.len() * 16) as u64);
        self.dispatch(
            ctx,
            scene,
            &bufs,
            &list_bufs,
            &samples_buf,
            samples.len() as u32,
            &results,
        );
        let results = read_buffer::<[f32; 4]>(ctx, &results, samples.len())?;
        Ok(GpuRun {
            results,
            kernel_time: start.elapsed(),
        })
    }
}
