//! The GPU pipeline: wgpu context, packed Pod buffers, the WGSL kernels and their dispatch.

pub mod context;
pub mod direct;
pub mod evaluate;
pub mod gbuffer;
pub mod pack;
pub mod shaders;
pub mod surface;

pub use context::GpuContext;
pub use direct::{DirectKernel, GpuRun};
pub use evaluate::{GpuEvaluator, GpuStats, ListSet};
pub use pack::GpuScene;
