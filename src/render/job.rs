//! What `render` and `figure5` make of a computed frame ([`crate::pipeline::render_scene`]):
//! the tone-mapped image with optional daylight-factor bands and the colour scale, and the
//! figures they print.

use super::df;
use super::tonemap::{self, Exposure};
use super::{Frame, PixelKind};
use crate::scene::Scene;

/// The tone-mapped image (RGB8) and its height: with `bands` (thresholds and style), the
/// daylight-factor bands are laid over it and their legend appended below.
pub(crate) fn image(
    frame: &Frame,
    e_h: f64,
    exposure: Exposure,
    bands: Option<(&[f64], df::DfStyle)>,
) -> (Vec<u8>, u32) {
    let mut rgb = tonemap::tonemap(frame, exposure);
    match bands {
        None => (rgb, frame.height),
        Some((b, style)) => {
            df::overlay(frame, &mut rgb, e_h, b, style);
            df::with_legend(&rgb, frame.width, frame.height, b, style)
        }
    }
}

/// Mean daylight factor (percent) over the surface pixels of a frame.
pub(crate) fn mean_df(frame: &Frame, e_h: f64) -> f64 {
    let v: Vec<f64> = df::pixel_df(frame, e_h).into_iter().flatten().collect();
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Mean luminance (cd/m²) of the pixels that show the room face with outward normal +z
/// (the ceiling of a box room), or None when none is in view.
pub(crate) fn mean_ceiling_luminance(scene: &Scene, frame: &Frame) -> Option<f64> {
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
