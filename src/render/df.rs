//! Daylight-factor colour bands over the shaded image, and the colour scale, after the
//! seed paper's figure 5: DF = 100 · E / E_h (E_h: unobstructed horizontal illuminance
//! under the same sky, no ground).
//!
//! Bands: a surface pixel whose DF lies in [b_k, b_{k+1}) is tinted with band k's colour
//! (50 % over the grey shading, so the picture stays readable) and a dark line is drawn
//! where neighbouring pixels fall in different bands. Below the first threshold no tint is
//! applied. The default thresholds are [`DEFAULT_BANDS`] (percent).

use super::{Frame, PixelKind};

/// Default band thresholds in percent.
pub const DEFAULT_BANDS: &[f64] = &[0.5, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0];

/// Checks a band list, for every command that takes `--bands`: non-empty, finite,
/// non-negative percentages, strictly increasing (a usage error otherwise).
pub fn check_bands(bands: &[f64]) -> crate::Result<()> {
    use crate::Error;
    if bands.is_empty() {
        return Err(Error::Usage("--bands needs at least one threshold".into()));
    }
    if let Some(b) = bands.iter().find(|b| !b.is_finite() || **b < 0.0) {
        return Err(Error::Usage(format!(
            "--bands: {b} is not a finite, non-negative percentage"
        )));
    }
    if bands.windows(2).any(|w| w[1] <= w[0]) {
        return Err(Error::Usage(format!(
            "--bands must be strictly increasing, found {}",
            bands
                .iter()
                .map(|b| b.to_string())
                .collect::<Vec<_>>()
                .join(",")
        )));
    }
    Ok(())
}

/// Colour of band k (DF in [bands[k], bands[k+1])), from cool to warm.
pub fn band_color(k: usize, band_count: usize) -> [u8; 3] {
    // A fixed ramp blue → cyan → green → yellow → orange → red → magenta, sampled evenly
    // over however many bands there are.
    const RAMP: [[f64; 3]; 7] = [
        [40.0, 70.0, 230.0],
        [0.0, 190.0, 230.0],
        [30.0, 200.0, 60.0],
        [235.0, 225.0, 30.0],
        [245.0, 140.0, 20.0],
        [225.0, 30.0, 30.0],
        [220.0, 40.0, 220.0],
    ];
    let t = if band_count <= 1 {
        0.0
    } else {
        k as f64 / (band_count - 1) as f64
    } * (RAMP.len() - 1) as f64;
    let i = (t.floor() as usize).min(RAMP.len() - 2);
    let f = t - i as f64;
    let mut c = [0u8; 3];
    for ch in 0..3 {
        c[ch] = (RAMP[i][ch] * (1.0 - f) + RAMP[i + 1][ch] * f).round() as u8;
    }
    c
}

/// The band index of a DF value: None below the first threshold, k when
/// bands[k] ≤ df < bands[k+1] (the last band is open above).
pub fn band_of(df: f64, bands: &[f64]) -> Option<usize> {
    if bands.is_empty() || df < bands[0] {
        return None;
    }
    Some(bands.iter().rposition(|b| df >= *b).unwrap_or(0))
}

/// Daylight factor (percent) of every pixel; None where the pixel shows no surface.
pub(crate) fn pixel_df(frame: &Frame, e_h: f64) -> Vec<Option<f64>> {
    frame
        .pixels
        .iter()
        .map(|p| {
            matches!(p.kind, PixelKind::Room | PixelKind::Object)
                .then(|| 100.0 * (p.direct.total() + p.indirect) / e_h)
        })
        .collect()
}

/// Tints the tone-mapped image `rgb` (RGB8, frame-sized) with the DF bands and draws the
/// band boundaries.
pub fn overlay_bands(frame: &Frame, rgb: &mut [u8], e_h: f64, bands: &[f64]) {
    let df = pixel_df(frame, e_h);
    let band: Vec<Option<usize>> = df
        .iter()
        .map(|d| d.and_then(|v| band_of(v, bands)))
        .collect();
    let (w, h) = (frame.width as usize, frame.height as usize);
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if df[i].is_none() {
                continue;
            }
            let px = &mut rgb[i * 3..i * 3 + 3];
            if let Some(k) = band[i] {
                let c = band_color(k, bands.len());
                for ch in 0..3 {
                    px[ch] = ((px[ch] as u16 + c[ch] as u16) / 2) as u8;
                }
            }
            // A boundary where the right or lower neighbour (also a surface) is in another band.
            let differs = |j: usize| df[j].is_some() && band[j] != band[i];
            if (x + 1 < w && differs(i + 1)) || (y + 1 < h && differs(i + w)) {
                for v in px.iter_mut() {
                    *v /= 4;
                }
            }
        }
    }
}

/// Height in pixels of the colour scale drawn by [`with_legend`].
pub const LEGEND_HEIGHT: u32 = 44;

/// The image with a colour scale appended along the bottom: one box per band with its
/// lower threshold written under its left edge, and a title.
pub fn with_legend(rgb: &[u8], width: u32, height: u32, bands: &[f64]) -> (Vec<u8>, u32) {
    use crate::output::text::{draw_text, text_width};
    let total_h = height + LEGEND_HEIGHT;
    let mut out = vec![24u8; (width * total_h * 3) as usize];
    out[..rgb.len()].copy_from_slice(rgb);
    let margin = 8u32;
    let title = "daylight factor %";
    let title_w = text_width(title, 1);
    let usable = width
        .saturating_sub(3 * margin + title_w)
        .max(bands.len() as u32);
    let box_w = (usable / bands.len().max(1) as u32).max(1);
    let y0 = height + 6;
    for (k, b) in bands.iter().enumerate() {
        let c = band_color(k, bands.len());
        let x0 = margin + k as u32 * box_w;
        for y in y0..y0 + 14 {
            for x in x0..(x0 + box_w).min(width) {
                let i = ((y * width + x) * 3) as usize;
                out[i..i + 3].copy_from_slice(&c);
            }
        }
        let label = format_threshold(*b);
        draw_text(
            &mut out,
            width,
            total_h,
            x0 as i32,
            (y0 + 18) as i32,
            &label,
            [230, 230, 230],
            1,
        );
    }
    let tx = (margin + bands.len() as u32 * box_w + margin) as i32;
    draw_text(
        &mut out,
        width,
        total_h,
        tx,
        (y0 + 3) as i32,
        title,
        [230, 230, 230],
        1,
    );
    (out, total_h)
}

/// A threshold as it is printed on the scale ("0.5", "1", "10").
pub(crate) fn format_threshold(b: f64) -> String {
    if (b - b.round()).abs() < 1e-9 {
        format!("{}", b.round() as i64)
    } else {
        format!("{b}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_are_half_open() {
        let b = DEFAULT_BANDS;
        assert_eq!(band_of(0.4, b), None);
        assert_eq!(band_of(0.5, b), Some(0));
        assert_eq!(band_of(0.99, b), Some(0));
        assert_eq!(band_of(1.0, b), Some(1));
        assert_eq!(band_of(9.99, b), Some(5));
        assert_eq!(band_of(50.0, b), Some(6));
    }

    #[test]
    fn colours_are_distinct() {
        let n = DEFAULT_BANDS.len();
        for i in 0..n {
            for j in i + 1..n {
                assert_ne!(band_color(i, n), band_color(j, n));
            }
        }
    }
}
