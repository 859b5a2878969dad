//! A [`GpuContext`] that can also present to a window surface (for `skylight preview`).
//!
//! [`GpuContext::new`] asks for any adapter and no display; presenting needs an instance
//! that knows the display connection and an adapter that can draw to the window's
//! surface. The compute kernels run on the same device, so frames go from the kernels to
//! the window without leaving the GPU's queue.

use super::GpuContext;
use crate::Result;

/// An instance for presenting on `display` (for winit: its `OwnedDisplayHandle`), with the
/// same environment overrides as [`GpuContext::new`] (`WGPU_BACKEND`, …).
pub(crate) fn instance_for_display(
    display: Box<dyn wgpu::wgt::WgpuHasDisplayHandle>,
) -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
        display,
    ))
}

impl GpuContext {
    /// Finds an adapter that can present to `surface` (a real GPU, or lavapipe) and opens a
    /// device on it with the adapter's full limits, like [`GpuContext::new`]. Returns the
    /// adapter too: configuring the surface needs it.
    pub(crate) fn for_surface(
        instance: &wgpu::Instance,
        surface: &wgpu::Surface<'_>,
    ) -> Result<(Self, wgpu::Adapter)> {
        pollster::block_on(Self::open(
            instance,
            Some(surface),
            "skylight preview",
            "no GPU adapter can draw to this window ({e}); install Mesa's lavapipe (apt-get install mesa-vulkan-drivers)",
        ))
    }
}
