//! Dispatch of `shaders/direct.wgsl`: upload the scene once, evaluate any number of
//! samples (tiled into dispatches that fit the device's limits), read the results back.

use super::context::GpuContext;
use super::pack::{GpuList, GpuParams, GpuSample, GpuScene};
use crate::{Error, Result};
use std::time::{Duration, Instant};
use wgpu::util::DeviceExt;

/// Samples per workgroup (keep in sync with `@workgroup_size` in direct.wgsl).
const WORKGROUP: u32 = 64;
/// Samples per dispatch: bounded so that one dispatch stays short (drivers may reset a
/// GPU that runs one command for seconds) and within the workgroup-count limit.
const TILE: u32 = 65_536;

/// The compiled direct kernel.
pub struct DirectKernel {
    pipeline: wgpu::ComputePipeline,
}

/// Per-sample output of the kernel and how long it took.
pub struct GpuRun {
    /// (sky, ground, exterior, status) per sample; status 1 = capacity overflow.
    pub results: Vec<[f32; 4]>,
    /// Wall time from the first submit until the results were mapped (kernel + readback).
    pub kernel_time: Duration,
}

fn storage(device: &wgpu::Device, label: &str, bytes: &[u8]) -> wgpu::Buffer {
    // wgpu rejects zero-sized bindings: give empty arrays one zeroed element.
    let padded;
    let contents = if bytes.is_empty() {
        padded = vec![0u8; 64];
        &padded[..]
    } else {
        bytes
    };
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents,
        usage: wgpu::BufferUsages::STORAGE,
    })
}

impl DirectKernel {
    /// Compiles the kernel.
    pub fn new(ctx: &GpuContext) -> Self {
        let source = super::shaders::direct_source();
        let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("direct.wgsl"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let pipeline = ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("direct"),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        DirectKernel { pipeline }
    }

    /// Evaluates `samples` (with their occluder lists) and returns per-sample results.
    pub fn run(
        &self,
        ctx: &GpuContext,
        scene: &GpuScene,
        samples: &[GpuSample],
        lists: &[GpuList],
        list_items: &[u32],
    ) -> Result<GpuRun> {
        let device = &ctx.device;
        let count = samples.len() as u32;
        let result_bytes = (samples.len().max(1) * 16) as u64;
        let windows = storage(device, "windows", bytemuck::cast_slice(&scene.windows));
        let uv = storage(device, "window_uv", bytemuck::cast_slice(&scene.window_uv));
        let solids = storage(device, "solids", bytemuck::cast_slice(&scene.solids));
        let planes = storage(device, "planes", bytemuck::cast_slice(&scene.planes));
        let edges = storage(device, "edges", bytemuck::cast_slice(&scene.edges));
        let samples_buf = storage(device, "samples", bytemuck::cast_slice(samples));
        let lists_buf = storage(device, "lists", bytemuck::cast_slice(lists));
        let items_buf = storage(device, "list_items", bytemuck::cast_slice(list_items));
        let results = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("results"),
            size: result_bytes,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: result_bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let start = Instant::now();
        let layout = self.pipeline.get_bind_group_layout(0);
        let mut offset = 0u32;
        while offset < count.max(1) {
            let n = (count - offset).min(TILE);
            let params = GpuParams { sample_count: n, sample_offset: offset, ..scene.params };
            let params_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("params"),
                contents: bytemuck::bytes_of(&params),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let entries: Vec<wgpu::BindGroupEntry> = [
                &params_buf, &windows, &uv, &solids, &planes, &edges, &samples_buf, &lists_buf, &items_buf, &results,
            ]
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() })
            .collect();
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("direct"),
                layout: &layout,
                entries: &entries,
            });
            let mut encoder = device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&Default::default());
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &bind_group, &[]);
                pass.dispatch_workgroups(n.div_ceil(WORKGROUP).max(1), 1, 1);
            }
            ctx.queue.submit([encoder.finish()]);
            offset += n.max(1);
        }
        let mut encoder = device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&results, 0, &readback, 0, result_bytes);
        ctx.queue.submit([encoder.finish()]);
        let slice = readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(format!("device lost or timed out: {e}")))?;
        rx.recv()
            .map_err(|_| Error::Gpu("readback callback never ran".into()))?
            .map_err(|e| Error::Gpu(format!("readback failed: {e}")))?;
        let view = slice.get_mapped_range().map_err(|e| Error::Gpu(format!("readback failed: {e}")))?;
        let mut out: Vec<[f32; 4]> = bytemuck::cast_slice(&view).to_vec();
        drop(view);
        readback.unmap();
        out.truncate(samples.len());
        Ok(GpuRun { results: out, kernel_time: start.elapsed() })
    }
}
