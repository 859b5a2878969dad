//! Dispatch of `shaders/gbuffer.wgsl`: primary visibility for a camera, writing the
//! direct kernel's samples and the per-pixel info on the device.

use super::buffers::{submit_pass, uniform};
use super::context::GpuContext;
use super::direct::SceneBuffers;
use super::pack::GpuCamera;

/// The compiled G-buffer kernel.
pub(crate) struct GbufferKernel {
    pipeline: wgpu::ComputePipeline,
}

impl GbufferKernel {
    /// Compiles the kernel.
    pub(crate) fn new(ctx: &GpuContext) -> Self {
        GbufferKernel {
            pipeline: ctx.compute_pipeline(
                "gbuffer.wgsl",
                &super::shaders::gbuffer_source(),
                "main",
            ),
        }
    }

    /// Submits primary visibility for `camera` into `samples` and `pixels`
    /// (width × band_rows entries each, for the band of rows the camera names). Does not
    /// wait.
    pub(crate) fn dispatch(
        &self,
        ctx: &GpuContext,
        bufs: &SceneBuffers,
        camera: &GpuCamera,
        samples: &wgpu::Buffer,
        pixels: &wgpu::Buffer,
    ) {
        let cam_buf = uniform(&ctx.device, "camera", camera);
        let workgroups = [camera.width.div_ceil(8), camera.band_rows.div_ceil(8), 1];
        let buffers = bufs.gbuffer_bindings(&cam_buf, samples, pixels);
        submit_pass(ctx, &self.pipeline, "gbuffer", &buffers, workgroups);
    }
}
