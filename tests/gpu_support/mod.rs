//! Shared by the GPU test files: get a GPU context, or skip loudly — except in CI
//! (`CI=true`), where a missing adapter fails the suite.

use skylight::gpu::GpuContext;

/// The GPU context, or `None` (with a loud message) when there is no adapter outside CI.
pub fn gpu_or_skip(test: &str) -> Option<GpuContext> {
    match GpuContext::new() {
        Ok(ctx) => {
            eprintln!("{test}: GPU adapter {}", ctx.describe());
            Some(ctx)
        }
        Err(e) => {
            if std::env::var("CI")
                .map(|v| v == "true" || v == "1")
                .unwrap_or(false)
            {
                panic!("{test}: CI=true but no GPU adapter: {e} — lavapipe must be installed (ci/test installs it)");
            }
            eprintln!("\n!!!!!!!! {test}: SKIPPED — no GPU adapter ({e}) !!!!!!!!\n");
            None
        }
    }
}
