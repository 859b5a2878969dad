//! One image from a scene, as `render` and `figure5` make it: direct light on the chosen
//! engine, the interreflection solution (cached per scene content) added, tone mapping,
//! optional daylight-factor bands with the colour scale.

use super::df;
use super::tonemap::{self, Exposure};
use super::{apply_indirect, render_cpu, Frame, GpuRenderer, IndirectMode, PixelKind};
use crate::classify::classify;
use crate::gpu::GpuContext;
use crate::radiosity::Solution;
use crate::scene::Scene;
use crate::Result;
use std::time::Instant;

/// Where the direct light is computed.
pub enum Engine<'a> {
    /// The f64 reference, in parallel on the CPU.
    Cpu,
    /// The WGSL kernels.
    Gpu(&'a GpuContext),
}

/// The computed frame, with the interreflection solution it used.
pub struct Rendered {
    /// The frame (direct + indirect per pixel).
    pub frame: Frame,
    /// The interreflection solution (trivial when the scene has none).
    pub solution: std::sync::Arc<Solution>,
}

/// Renders the scene's camera with direct and indirect light. `progress(stage, done,
/// total)` reports the long steps (rows of a CPU render, the interreflection solve).
pub fn render_scene(
    scene: &Scene,
    engine: &Engine,
    indirect: IndirectMode,
    progress: &(dyn Fn(&str, u64, u64) + Sync),
) -> Result<Rendered> {
    let t = Instant::now();
    let classification = classify(scene);
    let classify_time = t.elapsed();
    let mut frame = match engine {
        Engine::Cpu => {
            let rows = scene.camera.map(|c| c.height as u64).unwrap_or(0);
            let done = std::sync::atomic::AtomicU64::new(0);
            render_cpu(scene, &classification, || {
                let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                progress("direct light (cpu)", d, rows);
            })?
        }
        Engine::Gpu(ctx) => GpuRenderer::new(ctx).render(scene, &classification, None)?,
    };
    frame.stats.classify_time = classify_time;
    let solution = Solution::cached(scene, progress)?;
    apply_indirect(scene, &mut frame, &solution, indirect);
    Ok(Rendered { frame, solution })
}

/// The tone-mapped image (RGB8) and its height: with `bands`, the daylight-factor bands
/// are laid over it and the colour scale appended below.
pub fn image(frame: &Frame, e_h: f64, exposure: Exposure, bands: Option<&[f64]>) -> (Vec<u8>, u32) {
    let mut rgb = tonemap::tonemap(frame, exposure);
    match bands {
        None => (rgb, frame.height),
        Some(b) => {
            df::overlay_bands(frame, &mut rgb, e_h, b);
            df::with_legend(&rgb, frame.width, frame.height, b)
        }
    }
}

/// Mean daylight factor (percent) over the surface pixels of a frame.
pub fn mean_df(frame: &Frame, e_h: f64) -> f64 {
    let v: Vec<f64> = df::pixel_df(frame, e_h).into_iter().flatten().collect();
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Mean luminance (cd/m²) of the pixels that show the room face with outward normal +z
/// (the ceiling of a box room), or None when none is in view.
pub fn mean_ceiling_luminance(scene: &Scene, frame: &Frame) -> Option<f64> {
    let ceilings: Vec<u32> = scene
        .room
        .face_kind
        .iter()
        .enumerate()
        .filter(|(_, k)| **k == crate::scene::FaceKind::Ceiling)
        .map(|(i, _)| i as u32)
        .collect();
    let v: Vec<f64> = frame
        .pixels
        .iter()
        .filter(|p| p.kind == PixelKind::Room && ceilings.contains(&p.face))
        .map(|p| p.luminance)
        .collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}
