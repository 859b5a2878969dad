//! The GPU pipeline: wgpu context, packed Pod buffers, the WGSL kernels and their dispatch.

pub mod buffers;
pub mod context;
pub mod direct;
pub mod evaluate;
pub mod frame;
pub mod gbuffer;
pub mod montecarlo;
pub mod pack;
pub mod present;
pub mod shaders;
pub mod surface;

pub use context::{quiet_window_system_for_compute, GpuContext};
pub use direct::{DirectKernel, GpuRun};
pub use evaluate::{GpuEvaluator, GpuStats, ListSet};
pub use pack::GpuScene;
