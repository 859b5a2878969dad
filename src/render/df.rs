//! Daylight-factor bands over the shaded image, and their legend, after the seed paper's
//! figure 5: DF = 100 · E / E_h (E_h: unobstructed horizontal illuminance under the same
//! sky, no ground). A surface pixel whose DF lies in [b_k, b_{k+1}) is in band k; below
//! the first threshold it is in none. The default thresholds are [`DEFAULT_BANDS`]
//! (percent). Two styles ([`DfStyle`]):
//!
//! - bands: each pixel tinted 50 % with its band's colour over the grey shading (so the
//!   picture stays readable), a dark line where neighbouring pixels fall in different
//!   bands. The legend's swatches are the same tint ([`tint`]) over a grey ramp, so a
//!   reader (or a test) finds an image pixel's exact colour in the legend at its shading;
//!   pure band colours in the legend would match no pixel of the image.
//! - contours: the grey image kept, the band boundaries drawn as lines in the colour of
//!   the band above, labelled with the threshold; the legend is a key of those lines.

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

/// How `--df` shows the bands on the image.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum DfStyle {
    /// Every surface pixel tinted 50 % with its band's colour over the grey shading; the
    /// legend shows each band's tint over the same grey ramp, so the two match exactly.
    #[default]
    Bands,
    /// The grey image kept, the band boundaries drawn as coloured, labelled lines (the
    /// seed paper's figure 5 (c), (d)); the legend is a line key.
    Contours,
}

/// Band colour `c` laid over the shaded pixel `px`: their mean, rounded down. The image
/// and the legend both colour through this one function, so they cannot disagree.
pub fn tint(px: [u8; 3], c: [u8; 3]) -> [u8; 3] {
    std::array::from_fn(|ch| ((px[ch] as u16 + c[ch] as u16) / 2) as u8)
}

/// Per pixel: whether it shows a surface, and its band (None below the first threshold
/// and off the surfaces).
fn classify(frame: &Frame, e_h: f64, bands: &[f64]) -> (Vec<bool>, Vec<Option<usize>>) {
    let df = pixel_df(frame, e_h);
    let surface = df.iter().map(Option::is_some).collect();
    let band = df
        .iter()
        .map(|d| d.and_then(|v| band_of(v, bands)))
        .collect();
    (surface, band)
}

/// Lays the bands over the tone-mapped image `rgb` (RGB8, frame-sized) in `style`.
pub fn overlay(frame: &Frame, rgb: &mut [u8], e_h: f64, bands: &[f64], style: DfStyle) {
    match style {
        DfStyle::Bands => overlay_bands(frame, rgb, e_h, bands),
        DfStyle::Contours => overlay_contours(frame, rgb, e_h, bands),
    }
}

/// Tints the tone-mapped image `rgb` (RGB8, frame-sized) with the DF bands ([`tint`])
/// and darkens the band boundaries to a quarter.
pub fn overlay_bands(frame: &Frame, rgb: &mut [u8], e_h: f64, bands: &[f64]) {
    let (surface, band) = classify(frame, e_h, bands);
    let (w, h) = (frame.width as usize, frame.height as usize);
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if !surface[i] {
                continue;
            }
            let px = &mut rgb[i * 3..i * 3 + 3];
            if let Some(k) = band[i] {
                let c = tint([px[0], px[1], px[2]], band_color(k, bands.len()));
                px.copy_from_slice(&c);
            }
            // A boundary where the right or lower neighbour (also a surface) is in another band.
            let differs = |j: usize| surface[j] && band[j] != band[i];
            if (x + 1 < w && differs(i + 1)) || (y + 1 < h && differs(i + w)) {
                for v in px.iter_mut() {
                    *v /= 4;
                }
            }
        }
    }
}

/// The contour lines: for each surface pixel with a 4-neighbour (also a surface) in
/// another band, the highest band among it and those neighbours (the band above the
/// boundary, whose lower threshold the line marks). Both sides of a boundary are marked,
/// so lines are 2 px wide.
pub(crate) fn contour_lines(
    surface: &[bool],
    band: &[Option<usize>],
    w: usize,
    h: usize,
) -> Vec<Option<usize>> {
    let mut line = vec![None; w * h];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if !surface[i] {
                continue;
            }
            let mut top = band[i];
            let mut differs = false;
            for j in neighbours4(x, y, w, h).into_iter().flatten() {
                if surface[j] && band[j] != band[i] {
                    differs = true;
                    top = top.max(band[j]);
                }
            }
            line[i] = if differs { top } else { None };
        }
    }
    line
}

/// The indices of the 4-neighbours of (x, y) inside a w × h image.
fn neighbours4(x: usize, y: usize, w: usize, h: usize) -> [Option<usize>; 4] {
    let i = y * w + x;
    [
        (x > 0).then(|| i - 1),
        (x + 1 < w).then(|| i + 1),
        (y > 0).then(|| i - w),
        (y + 1 < h).then(|| i + w),
    ]
}

/// Keeps the grey image and draws the band boundaries on it as lines in the colour of the
/// band above ([`contour_lines`]), each with a dark halo (the grey around halved, so a
/// yellow line stays visible on a white wall), and writes the threshold beside the longer
/// lines. Everything but the lines stays grey (R = G = B).
pub fn overlay_contours(frame: &Frame, rgb: &mut [u8], e_h: f64, bands: &[f64]) {
    let (surface, band) = classify(frame, e_h, bands);
    let (w, h) = (frame.width as usize, frame.height as usize);
    let line = contour_lines(&surface, &band, w, h);
    darken_halo(rgb, &line, w, h);
    for (i, l) in line.iter().enumerate() {
        if let Some(k) = l {
            rgb[i * 3..i * 3 + 3].copy_from_slice(&band_color(*k, bands.len()));
        }
    }
    label_contours(rgb, &line, w, h, bands);
}

/// Halves every pixel that is not on a line but touches one (8-neighbourhood).
fn darken_halo(rgb: &mut [u8], line: &[Option<usize>], w: usize, h: usize) {
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if line[i].is_some() {
                continue;
            }
            let near = (y.saturating_sub(1)..(y + 2).min(h)).any(|yy| {
                (x.saturating_sub(1)..(x + 2).min(w)).any(|xx| line[yy * w + xx].is_some())
            });
            if near {
                for v in &mut rgb[i * 3..i * 3 + 3] {
                    *v /= 2;
                }
            }
        }
    }
}

/// Lines shorter than this many pixels get no label (they would crowd the picture).
const LABEL_MIN_PIXELS: usize = 40;

/// Writes each long contour's threshold beside the middle of the line, white on a shaded
/// box that covers no line pixel and no other label (a line with no such place nearby
/// goes unlabelled: legibility first).
fn label_contours(rgb: &mut [u8], line: &[Option<usize>], w: usize, h: usize, bands: &[f64]) {
    use crate::output::text::{draw_text, shade_rect, text_width, Rect};
    let mut placed: Vec<(i64, i64, i64, i64)> = Vec::new();
    for (k, comp) in components(line, w, h) {
        if comp.len() < LABEL_MIN_PIXELS {
            continue;
        }
        let text = format_threshold(bands[k]);
        let (bw, bh) = (text_width(&text, 1) as i64 + 4, 12i64);
        let (ax, ay) = (
            (comp[comp.len() / 2] % w) as i64,
            (comp[comp.len() / 2] / w) as i64,
        );
        let spot = [(3, 3), (-bw - 3, -bh - 3), (3, -bh - 3), (-bw - 3, 3)]
            .into_iter()
            .map(|(dx, dy)| (ax + dx, ay + dy, bw, bh))
            .find(|r| label_fits(*r, line, w, h, &placed));
        if let Some((x, y, bw, bh)) = spot {
            let (wu, hu) = (w as u32, h as u32);
            shade_rect(
                rgb,
                wu,
                hu,
                Rect::new(x as i32, y as i32, bw as u32, bh as u32),
                0.3,
            );
            draw_text(rgb, wu, hu, x as i32 + 2, y as i32 + 2, &text, [255; 3], 1);
            placed.push((x, y, bw, bh));
        }
    }
}

/// Whether a label box lies inside the image, off every line and off the labels placed.
fn label_fits(
    r: (i64, i64, i64, i64),
    line: &[Option<usize>],
    w: usize,
    h: usize,
    placed: &[(i64, i64, i64, i64)],
) -> bool {
    let (x, y, bw, bh) = r;
    if x < 0 || y < 0 || x + bw > w as i64 || y + bh > h as i64 {
        return false;
    }
    let overlaps =
        |p: &(i64, i64, i64, i64)| x < p.0 + p.2 && p.0 < x + bw && y < p.1 + p.3 && p.1 < y + bh;
    if placed.iter().any(overlaps) {
        return false;
    }
    (y..y + bh).all(|yy| (x..x + bw).all(|xx| line[yy as usize * w + xx as usize].is_none()))
}

/// The connected pieces (8-neighbourhood) of each line colour: (band, pixels in
/// breadth-first order from the piece's first pixel in reading order, so the middle entry
/// lies roughly mid-way along the line).
fn components(line: &[Option<usize>], w: usize, h: usize) -> Vec<(usize, Vec<usize>)> {
    let mut seen = vec![false; line.len()];
    let mut out = Vec::new();
    for start in 0..line.len() {
        let Some(k) = line[start] else { continue };
        if seen[start] {
            continue;
        }
        seen[start] = true;
        let mut comp = vec![start];
        let mut next = 0;
        while next < comp.len() {
            let (x, y) = (comp[next] % w, comp[next] / w);
            next += 1;
            for yy in y.saturating_sub(1)..(y + 2).min(h) {
                for xx in x.saturating_sub(1)..(x + 2).min(w) {
                    let j = yy * w + xx;
                    if !seen[j] && line[j] == Some(k) {
                        seen[j] = true;
                        comp.push(j);
                    }
                }
            }
        }
        out.push((k, comp));
    }
    out
}

/// Height in pixels of the legend drawn by [`legend`] and appended by [`with_legend`].
pub const LEGEND_HEIGHT: u32 = 56;
/// The legend's background grey.
pub const LEGEND_BACKGROUND: [u8; 3] = [24, 24, 24];
/// First row (from the legend's top) of the swatches of [`DfStyle::Bands`].
pub const SWATCH_TOP: u32 = 6;
/// Rows of each swatch: row r shows the grey [`ramp_grey`]`(r)`, tinted as the image is.
pub const RAMP_ROWS: u32 = 32;
/// First of the two rows (from the legend's top) of the key lines of
/// [`DfStyle::Contours`].
pub const KEY_LINE_TOP: u32 = 20;
/// Left margin of the legend, and the space before its title.
const MARGIN: u32 = 8;
/// The legend's title.
const TITLE: &str = "daylight factor %";
/// The colour of the legend's text.
const LABEL: [u8; 3] = [230, 230, 230];

/// The grey of row `r` of a swatch ramp: 255 at the top, 8 darker each row down.
pub fn ramp_grey(r: u32) -> u8 {
    255u32.saturating_sub(8 * r) as u8
}

/// The legend's boxes: their width, and whether the title fits beside `count` of them in
/// `width` (narrow images, such as a small preview window, leave it out).
fn box_layout(width: u32, count: u32) -> (u32, bool) {
    let title_w = crate::output::text::text_width(TITLE, 1);
    let with_title = width.saturating_sub(3 * MARGIN + title_w);
    let show_title = with_title >= 24 * count;
    let usable = if show_title {
        with_title
    } else {
        width.saturating_sub(2 * MARGIN)
    };
    ((usable / count.max(1)).max(1), show_title)
}

/// The legend alone (RGB8, `width` × [`LEGEND_HEIGHT`]), on [`LEGEND_BACKGROUND`], boxes
/// left to right from x = 8, each 2 px narrower than its pitch so they stand apart.
/// [`DfStyle::Bands`]: first a swatch for below the lowest threshold (the untinted grey
/// ramp, label `< b_0`), then one per band (the ramp tinted with [`tint`], label its lower
/// threshold). [`DfStyle::Contours`]: per threshold a short line in its colour, with a
/// black halo, and the threshold.
pub fn legend(width: u32, bands: &[f64], style: DfStyle) -> Vec<u8> {
    use crate::output::text::{draw_text, fill_rect, text_width, Rect};
    let h = LEGEND_HEIGHT;
    let mut out = LEGEND_BACKGROUND.repeat((width * h) as usize);
    let n = bands.len();
    let count = match style {
        DfStyle::Bands => n + 1,
        DfStyle::Contours => n,
    } as u32;
    let (pitch, show_title) = box_layout(width, count);
    let inner = pitch.saturating_sub(2).max(1);
    let label_y = match style {
        DfStyle::Bands => SWATCH_TOP + RAMP_ROWS + 4,
        DfStyle::Contours => KEY_LINE_TOP + 8,
    } as i32;
    let mut label_end = i32::MIN;
    for b in 0..count {
        let x0 = (MARGIN + b * pitch) as i32;
        let label = match style {
            DfStyle::Bands => {
                let colour = (b > 0).then(|| band_color(b as usize - 1, n));
                for r in 0..RAMP_ROWS {
                    let g = [ramp_grey(r); 3];
                    let c = colour.map_or(g, |c| tint(g, c));
                    let row = Rect::new(x0, (SWATCH_TOP + r) as i32, inner, 1);
                    fill_rect(&mut out, width, h, row, c);
                }
                match b {
                    0 => below_label(bands[0], pitch),
                    _ => format_threshold(bands[b as usize - 1]),
                }
            }
            DfStyle::Contours => {
                let halo = Rect::new(x0, KEY_LINE_TOP as i32 - 1, inner, 4);
                fill_rect(&mut out, width, h, halo, [0, 0, 0]);
                let key = Rect::new(x0 + 1, KEY_LINE_TOP as i32, inner.saturating_sub(2), 2);
                fill_rect(&mut out, width, h, key, band_color(b as usize, n));
                format_threshold(bands[b as usize])
            }
        };
        // Labels that would run into the previous one are left out (narrow legends).
        if x0 >= label_end {
            draw_text(&mut out, width, h, x0, label_y, &label, LABEL, 1);
            label_end = x0 + text_width(&label, 1) as i32 + 4;
        }
    }
    if show_title {
        let tx = (MARGIN + count * pitch + MARGIN) as i32;
        draw_text(
            &mut out,
            width,
            h,
            tx,
            SWATCH_TOP as i32 + 3,
            TITLE,
            LABEL,
            1,
        );
    }
    out
}

/// The label of the swatch below the lowest threshold `b0` in a box `pitch` pixels wide:
/// `< b0`, else `<b0`, else `<`, whichever leaves a clear gap before the next box's
/// threshold (so that one is still written and the two do not read as one number).
fn below_label(b0: f64, pitch: u32) -> String {
    let t = format_threshold(b0);
    [format!("< {t}"), format!("<{t}")]
        .into_iter()
        .find(|l| crate::output::text::text_width(l, 1) + 8 <= pitch)
        .unwrap_or_else(|| "<".into())
}

/// The image with its [`legend`] appended along the bottom, and the new height.
pub fn with_legend(
    rgb: &[u8],
    width: u32,
    height: u32,
    bands: &[f64],
    style: DfStyle,
) -> (Vec<u8>, u32) {
    let mut out = rgb[..(width * height * 3) as usize].to_vec();
    out.extend_from_slice(&legend(width, bands, style));
    (out, height + LEGEND_HEIGHT)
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
    fn tint_is_the_mean_rounded_down() {
        // Red (225, 30, 30) over white shows pink: the colour the legend must show too.
        assert_eq!(tint([255; 3], [225, 30, 30]), [240, 142, 142]);
        assert_eq!(tint([100; 3], [225, 31, 30]), [162, 65, 65]);
        assert_eq!(tint([0; 3], [1, 2, 3]), [0, 1, 1]);
    }

    /// A row of five surface pixels in bands none, 0, 0, 2, 2: the lines lie on both
    /// sides of each change, in the higher band's index.
    #[test]
    fn contour_lines_take_the_band_above() {
        let band = [None, Some(0), Some(0), Some(2), Some(2)];
        let line = contour_lines(&[true; 5], &band, 5, 1);
        assert_eq!(line, vec![Some(0), Some(0), Some(2), Some(2), None]);
        // Next to a pixel that shows no surface there is no line.
        let line = contour_lines(&[false, true, true, true, true], &band, 5, 1);
        assert_eq!(line, vec![None, None, Some(2), Some(2), None]);
    }

    /// The legend of each style: one swatch per band and one below (bands), one key line
    /// per threshold (contours), on rows inside the legend.
    #[test]
    fn legends_have_their_boxes() {
        let count_runs = |l: &[u8], w: u32, y: u32, skip: &[[u8; 3]]| {
            let row = &l[(y * w * 3) as usize..((y + 1) * w * 3) as usize];
            let inside: Vec<bool> = row
                .chunks(3)
                .map(|c| !skip.contains(&[c[0], c[1], c[2]]))
                .collect();
            inside.windows(2).filter(|p| p[1] && !p[0]).count() + usize::from(inside[0])
        };
        for w in [160, 512, 1600] {
            let l = legend(w, DEFAULT_BANDS, DfStyle::Bands);
            assert_eq!(l.len(), (w * LEGEND_HEIGHT * 3) as usize);
            let n = count_runs(&l, w, SWATCH_TOP + RAMP_ROWS - 1, &[LEGEND_BACKGROUND]);
            assert_eq!(n, DEFAULT_BANDS.len() + 1, "width {w}");
            let l = legend(w, DEFAULT_BANDS, DfStyle::Contours);
            let n = count_runs(&l, w, KEY_LINE_TOP + 1, &[LEGEND_BACKGROUND, [0; 3]]);
            assert_eq!(n, DEFAULT_BANDS.len(), "width {w}");
        }
        assert_eq!(ramp_grey(0), 255);
        assert_eq!(ramp_grey(RAMP_ROWS - 1), 7);
        assert_eq!(below_label(0.5, 48), "< 0.5");
        assert_eq!(below_label(0.5, 44), "<0.5");
        assert_eq!(below_label(0.5, 20), "<");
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
