//! Dispatch of `shaders/gbuffer.wgsl`: primary visibility for a camera, writing the
//! direct kernel's samples and the per-pixel info on the device.

use super::context::GpuContext;
use super::direct::SceneBuffers;
use super::pack::GpuCamera;
use wgpu::util::DeviceExt;

/// The compiled G-buffer kernel.
pub struct GbufferKernel {
    pipeline: wgpu::ComputePipeline,
}

impl GbufferKernel {
    /// Compiles the kernel.
    pub fn new(ctx: &GpuContext) -> Self {
        let module = ctx
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("gbuffer.wgsl"),
                source: wgpu::ShaderSource::Wgsl(super::shaders::gbuffer_source().into()),
            });
        let pipeline = ctx
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some("gbuffer"),
                layout: None,
                module: &module,
                entry_point: Some("main"),
                compilation_options: Default::default(),
                cache: None,
            });
        GbufferKernel { pipeline }
    }

    /// Submits primary visibility for `camera` into `samples` and `pixels`
    /// (width × band_rows entries each, for the band of rows the camera names). Does not
    /// wait.
    pub fn dispatch(
        &self,
        ctx: &GpuContext,
        bufs: &SceneBuffers,
        camera: &GpuCamera,
        samples: &wgpu::Buffer,
        pixels: &wgpu::Buffer,
    ) {
        let device = &ctx.device;
        let cam_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("camera"),
            contents: bytemuck::bytes_of(camera),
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
            samples,
            pixels,
        ];
        let layout = self.pipeline.get_bind_group_layout(0);
        let bind_group = super::direct::bind_buffers(device, &layout, "gbuffer", &buffers);
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups(camera.width.div_ceil(8), camera.band_rows.div_ceil(8), 1);
        }
        ctx.queue.submit([encoder.finish()]);
    }
}
