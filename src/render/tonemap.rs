//! From luminance to display values, and the image files.
//!
//! Exposure: the display maps luminance L (cd/m²) linearly to [0, 1] with
//! `L / L_white`, clamps, and encodes sRGB. Automatic exposure sets `L_white` to the 99th
//! percentile of the luminance of the *room's surfaces* in view (window pixels, which show
//! the much brighter sky, are left to saturate, as a camera exposed for the interior does).
//! `--exposure L_WHITE` overrides it. The same mapping is used by `render` and `preview`.
//! The Radiance pictures are written by [`super::radiance_picture`].

use super::{Frame, PixelKind};
use crate::output::write_atomic;
use crate::{Error, Result};
use std::path::Path;

/// How luminance is mapped to display white.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exposure {
    /// The 99th percentile of surface luminance in view is white.
    Auto,
    /// This luminance (cd/m²) is white.
    White(f64),
}

impl Exposure {
    /// The exposure an `--exposure` argument asks for: automatic when absent, else that
    /// white luminance, which must be positive and finite (a usage error otherwise).
    pub(crate) fn from_arg(white: Option<f64>) -> Result<Exposure> {
        match white {
            None => Ok(Exposure::Auto),
            Some(w) if w.is_finite() && w > 0.0 => Ok(Exposure::White(w)),
            Some(w) => Err(Error::Usage(format!(
                "--exposure must be a positive luminance, found {w}"
            ))),
        }
    }
}

/// The luminance that maps to white for this frame.
pub(crate) fn white_luminance(frame: &Frame, exposure: Exposure) -> f64 {
    match exposure {
        Exposure::White(w) => w,
        Exposure::Auto => {
            let mut l: Vec<f64> = frame
                .pixels
                .iter()
                .filter(|p| matches!(p.kind, PixelKind::Room | PixelKind::Object))
                .map(|p| p.luminance)
                .collect();
            if l.is_empty() {
                return 1.0;
            }
            l.sort_by(|a, b| a.total_cmp(b));
            let w = l[((l.len() - 1) as f64 * 0.99) as usize];
            if w > 0.0 {
                w
            } else {
                1.0
            }
        }
    }
}

/// sRGB encoding of a linear value in [0, 1].
pub fn srgb_encode(v: f64) -> u8 {
    let v = v.clamp(0.0, 1.0);
    let s = if v <= 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0 + 0.5) as u8
}

/// The tone-mapped grey image (RGB8, row-major).
pub fn tonemap(frame: &Frame, exposure: Exposure) -> Vec<u8> {
    let white = white_luminance(frame, exposure);
    let mut rgb = Vec::with_capacity(frame.pixels.len() * 3);
    for p in &frame.pixels {
        let v = srgb_encode(p.luminance / white);
        rgb.extend_from_slice(&[v, v, v]);
    }
    rgb
}

/// Encodes RGB8 as PNG; `path` names the file in the message of a failure.
pub fn png_bytes(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
        .map_err(|e| Error::Runtime(format!("{}: PNG encoding failed: {e}", path.display())))?;
    Ok(bytes)
}

/// Encodes RGB8 as PNG and writes it atomically.
pub fn write_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<()> {
    write_atomic(path, &png_bytes(path, width, height, rgb)?)
}

use image::ImageEncoder;

/// Illuminance (direct + indirect, lux) per pixel; 0 where the pixel shows no surface.
pub fn illuminance(frame: &Frame) -> Vec<f64> {
    frame
        .pixels
        .iter()
        .map(|p| {
            if matches!(p.kind, PixelKind::Room | PixelKind::Object) {
                p.direct.total() + p.indirect
            } else {
                0.0
            }
        })
        .collect()
}
