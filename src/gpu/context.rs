//! The wgpu instance, adapter and device.

use crate::{Error, Result};

/// A GPU device ready for compute work.
pub struct GpuContext {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter says about itself (name, backend, driver).
    pub info: wgpu::AdapterInfo,
    /// The device's limits.
    pub limits: wgpu::Limits,
    /// The first error the device reported (validation, out of memory, device lost):
    /// wgpu's default is to panic; we record it and turn it into [`Error::Gpu`].
    errors: std::sync::Arc<std::sync::Mutex<Option<String>>>,
}

impl GpuContext {
    /// Compiles `entry` of a WGSL `source` into a compute pipeline with the layout the
    /// shader implies (every kernel here binds group 0 only). The one place the crate
    /// creates shader modules for compute; validation errors reach [`GpuContext::check`].
    pub(crate) fn compute_pipeline(
        &self,
        label: &str,
        source: &str,
        entry: &str,
    ) -> wgpu::ComputePipeline {
        let module = self
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
        self.device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(label),
                layout: None,
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
    }

    /// Finds an adapter (a real GPU, or Mesa's lavapipe on the CPU) and opens a device.
    pub fn new() -> Result<Self> {
        pollster::block_on(Self::new_async())
    }

    async fn new_async() -> Result<Self> {
        let instance = wgpu::Instance::new(instance_descriptor());
        let (ctx, _) = Self::open(
            &instance,
            None,
            "skylight",
            "no GPU adapter found ({e}); install Mesa's lavapipe (apt-get install mesa-vulkan-drivers) or use --backend cpu",
        )
        .await?;
        Ok(ctx)
    }

    /// Finds an adapter of `instance` (one that can present to `surface` when given) and
    /// opens a device on it with everything the adapter offers: the kernels bind ten
    /// storage buffers and large scenes want large bindings. `no_adapter` is the message
    /// when none is found, with `{e}` standing for wgpu's reason.
    pub(crate) async fn open(
        instance: &wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
        label: &str,
        no_adapter: &str,
    ) -> Result<(Self, wgpu::Adapter)> {
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: surface,
                ..Default::default()
            })
            .await
            .map_err(|e| Error::Gpu(no_adapter.replace("{e}", &e.to_string())))?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some(label),
                required_features: wgpu::Features::empty(),
                required_limits: limits.clone(),
                ..Default::default()
            })
            .await
            .map_err(|e| Error::Gpu(format!("could not open a device on {}: {e}", info.name)))?;
        Ok((Self::from_device(device, queue, info, limits), adapter))
    }

    /// Wraps an opened device, recording its uncaptured errors and its loss (instead of
    /// wgpu's default panic) so that [`GpuContext::check`] reports them as errors.
    pub(crate) fn from_device(
        device: wgpu::Device,
        queue: wgpu::Queue,
        info: wgpu::AdapterInfo,
        limits: wgpu::Limits,
    ) -> Self {
        let errors = std::sync::Arc::new(std::sync::Mutex::new(None::<String>));
        let sink = errors.clone();
        device.on_uncaptured_error(std::sync::Arc::new(move |e: wgpu::Error| {
            if let Ok(mut slot) = sink.lock() {
                slot.get_or_insert_with(|| e.to_string());
            }
        }));
        let lost = errors.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut slot) = lost.lock() {
                slot.get_or_insert_with(|| format!("device lost ({reason:?}): {message}"));
            }
        });
        GpuContext {
            device,
            queue,
            info,
            limits,
            errors,
        }
    }

    /// The error the device reported since it was opened, if any.
    pub(crate) fn check(&self) -> Result<()> {
        match self.errors.lock().ok().and_then(|slot| slot.clone()) {
            Some(e) => Err(Error::Gpu(e)),
            None => Ok(()),
        }
    }

    /// "name (backend, driver)" for messages.
    pub fn describe(&self) -> String {
        format!(
            "{} ({:?}, {} {})",
            self.info.name, self.info.backend, self.info.driver, self.info.driver_info
        )
    }
}

/// Keeps the Vulkan window-system code from loading for a command that only computes.
///
/// Mesa's implicit `VK_LAYER_MESA_device_select` layer looks for the display's GPU when
/// the instance enables the window-system extensions (wgpu's Vulkan backend always asks
/// for them) and, doing so, connects to Wayland, which prints "XDG_RUNTIME_DIR is invalid
/// or not set" twice on a machine without a session. A compute command has no display to
/// match and wgpu picks its adapter by its own preference, so the layer is switched off
/// through its documented `NODEVICE_SELECT=1` — unless the user set `NODEVICE_SELECT` or
/// asked the layer for a device (`MESA_VK_DEVICE_SELECT`), whose wish is kept.
///
/// Must be called before any thread starts (it changes the process environment): the
/// binary calls it first thing for every command but `preview`, which presents.
pub fn quiet_window_system_for_compute() {
    if std::env::var_os("NODEVICE_SELECT").is_none()
        && std::env::var_os("MESA_VK_DEVICE_SELECT").is_none()
    {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}

/// The instance for compute work: the primary backends (Vulkan, Metal, DX12) unless
/// `WGPU_BACKEND` names others. The GL backend is left out by default: the kernels bind
/// ten storage buffers per stage, more than GL implementations commonly offer, so a GL
/// adapter would be found and then fail.
pub(crate) fn instance_descriptor() -> wgpu::InstanceDescriptor {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if std::env::var_os("WGPU_BACKEND").is_none() {
        desc.backends = wgpu::Backends::PRIMARY;
    }
    desc
}
