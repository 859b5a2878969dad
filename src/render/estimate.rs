//! How long `render` will take on the f64 CPU path, found in a fraction of a second, for
//! `skylight check`: the scene's camera is rendered at a reduced size (the same view, at
//! most [`SAMPLE_PIXELS`] pixels) and the time is scaled by the pixel count. The small image
//! sees the same surfaces in the same proportions, so its mean cost per pixel is the full
//! image's to within the sampling of the view. The reduced render is timed in CPU time
//! ([`crate::cputime`]) over every thread rayon has, so the estimate is the render's time on
//! this machine when it is otherwise idle.

use super::render_cpu;
use crate::classify::Classification;
use crate::cputime::CpuClock;
use crate::scene::Scene;
use std::time::{Duration, Instant};

/// Pixels of the reduced render.
pub const SAMPLE_PIXELS: u32 = 4096;

/// A reduced render, timed and scaled to the camera's size.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderEstimate {
    /// Pixels of the camera.
    pub pixels: u64,
    /// Pixels rendered for the estimate.
    pub sampled_pixels: u64,
    /// Expected seconds of the direct light of the full image (f64, CPU, every thread).
    pub seconds: f64,
    /// Wall time the reduced render took.
    pub sample_time: Duration,
}

/// Renders the camera's view at a reduced size with `classification` and scales its time;
/// `None` without a camera or when the reduced render fails (the render itself will say
/// why).
pub fn estimate_render_cpu(
    scene: &Scene,
    classification: &Classification,
) -> Option<RenderEstimate> {
    let cam = scene.camera?;
    let pixels = cam.width as u64 * cam.height as u64;
    let shrink = ((pixels as f64 / SAMPLE_PIXELS as f64).sqrt()).max(1.0);
    let mut small = scene.clone();
    let c = small.camera.as_mut()?;
    c.width = ((cam.width as f64 / shrink).round() as u32).max(1);
    c.height = ((cam.height as f64 / shrink).round() as u32).max(1);
    let sampled_pixels = c.width as u64 * c.height as u64;
    let start = Instant::now();
    let cpu = CpuClock::start();
    render_cpu(&small, classification, || {}).ok()?;
    let cpu_seconds = cpu.elapsed().as_secs_f64() / rayon::current_num_threads().max(1) as f64;
    Some(RenderEstimate {
        pixels,
        sampled_pixels,
        seconds: cpu_seconds * pixels as f64 / sampled_pixels as f64,
        sample_time: start.elapsed(),
    })
}
