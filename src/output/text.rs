//! A small text renderer for RGB8 images: the public-domain 8×8 bitmap font of the
//! [`font8x8`] crate, drawn into row-major RGB8 buffers (3 bytes a pixel, top row first,
//! no row padding) such as [`crate::render::tonemap::tonemap`] returns.
//!
//! Used for the preview's on-screen lines and for legends on rendered images.
//!
//! # Layout
//!
//! - Each character is a cell of 8 × 8 font pixels; a font pixel is `scale` × `scale` image
//!   pixels. A `scale` of 0 is treated as 1.
//! - `(x, y)` is the top-left corner of the first cell. Characters advance by
//!   `8 · scale` pixels; `'\n'` starts a new line at `x`, [`line_height`] below the previous
//!   one (8 font pixels of glyph and 2 of spacing). `'\r'` is ignored and `'\t'` draws as
//!   a space.
//! - Covered: printable ASCII, Latin-1 (`°`, `²`, `·`, `µ`, accented letters), Greek
//!   (`ρ`, `τ`, `Ω`), box drawing and block elements. Any other character draws as a
//!   hollow box of the same size, so widths never depend on the glyph set.
//! - Only glyph pixels are written (the background is left as it is); use [`fill_rect`]
//!   or [`shade_rect`] first for a legible backdrop.
//! - Everything is clipped: to the image, and to the rows that `rgb` really holds (a buffer
//!   shorter than `width · height · 3` bytes is drawn into as far as it goes). Negative
//!   coordinates are fine. Nothing here panics.

use font8x8::UnicodeFonts;

/// Width of one character cell, in font pixels.
pub(crate) const CELL_WIDTH: u32 = 8;
/// Height of one glyph, in font pixels.
pub(crate) const GLYPH_HEIGHT: u32 = 8;
/// Distance between the tops of two lines, in font pixels (glyph + 2 of spacing).
pub(crate) const LINE_ADVANCE: u32 = 10;

/// The glyph of `c` (row bytes, top row first; bit 0 is the leftmost pixel).
fn find(c: char) -> Option<[u8; 8]> {
    match c {
        // font8x8 0.3 files `³` and `´` under U+00B2 as well, so its lookup of `²` can
        // return another glyph and `³`, `´` are not found: take them by position.
        '\u{00B2}'..='\u{00B4}' => Some(font8x8::legacy::LATIN_LEGACY[c as usize - 0xA0]),
        '\t' => Some([0; 8]),
        _ => font8x8::BASIC_FONTS
            .get(c)
            .or_else(|| font8x8::LATIN_FONTS.get(c))
            .or_else(|| font8x8::GREEK_FONTS.get(c))
            .or_else(|| font8x8::BOX_FONTS.get(c))
            .or_else(|| font8x8::BLOCK_FONTS.get(c))
            .or_else(|| font8x8::MISC_FONTS.get(c)),
    }
}

/// The glyph of `c` (row bytes, top row first; bit 0 is the leftmost pixel); a hollow
/// box for characters the font lacks.
fn glyph(c: char) -> [u8; 8] {
    find(c).unwrap_or([0x00, 0x7E, 0x42, 0x42, 0x42, 0x42, 0x7E, 0x00])
}

/// Whether the font has a glyph for `c` (otherwise it draws as a hollow box).
pub fn has_glyph(c: char) -> bool {
    find(c).is_some()
}

fn lines(text: &str) -> impl Iterator<Item = &str> {
    text.split('\n')
}

fn line_chars(line: &str) -> impl Iterator<Item = char> + '_ {
    line.chars().filter(|&c| c != '\r')
}

/// The distance in pixels between the tops of two lines of text at `scale`.
pub(crate) fn line_height(scale: u32) -> u32 {
    LINE_ADVANCE * scale.max(1)
}

/// The width in pixels of `text` at `scale`: its longest line's character count × 8 ×
/// scale (0 for empty text).
pub(crate) fn text_width(text: &str, scale: u32) -> u32 {
    let cells = lines(text)
        .map(|l| line_chars(l).count() as u64)
        .max()
        .unwrap_or(0);
    (cells * (CELL_WIDTH * scale.max(1)) as u64).min(u32::MAX as u64) as u32
}

/// The height in pixels of `text` at `scale`, from the top of its first line to the bottom
/// of the glyphs of its last line (8 × scale for one line; 0 for empty text).
pub fn text_height(text: &str, scale: u32) -> u32 {
    if text.is_empty() {
        return 0;
    }
    let n = lines(text).count() as u32;
    (n - 1) * line_height(scale) + GLYPH_HEIGHT * scale.max(1)
}

/// The number of whole rows `rgb` holds for an image `width` wide, capped at `height`.
fn rows_held(rgb: &[u8], width: u32, height: u32) -> u32 {
    if width == 0 {
        return 0;
    }
    let per_row = width as u64 * 3;
    ((rgb.len() as u64 / per_row).min(height as u64)) as u32
}

/// The intersection of `[x, x + w) × [y, y + h)` with the image, as pixel ranges.
fn clip(
    x: i64,
    y: i64,
    w: i64,
    h: i64,
    width: u32,
    rows: u32,
) -> Option<(std::ops::Range<usize>, std::ops::Range<usize>)> {
    let x0 = x.max(0);
    let y0 = y.max(0);
    let x1 = (x + w).min(width as i64);
    let y1 = (y + h).min(rows as i64);
    (x0 < x1 && y0 < y1).then_some((x0 as usize..x1 as usize, y0 as usize..y1 as usize))
}

/// Draws `text` into `rgb` (RGB8, `width` × `height`, row-major) with its top-left corner
/// at `(x, y)`, in `color`, each font pixel `scale` × `scale` image pixels. See the module
/// documentation for layout and clipping.
#[allow(clippy::too_many_arguments)]
pub(crate) fn draw_text(
    rgb: &mut [u8],
    width: u32,
    height: u32,
    x: i32,
    y: i32,
    text: &str,
    color: [u8; 3],
    scale: u32,
) {
    let rows = rows_held(rgb, width, height);
    if rows == 0 {
        return;
    }
    let s = scale.max(1) as i64;
    let cell = CELL_WIDTH as i64 * s;
    for (li, line) in lines(text).enumerate() {
        let top = y as i64 + li as i64 * line_height(scale) as i64;
        if top >= rows as i64 {
            break;
        }
        if top + GLYPH_HEIGHT as i64 * s <= 0 {
            continue;
        }
        for (ci, c) in line_chars(line).enumerate() {
            let left = x as i64 + ci as i64 * cell;
            if left >= width as i64 {
                break;
            }
            if left + cell <= 0 || c == ' ' {
                continue;
            }
            let g = glyph(c);
            for (gy, bits) in g.iter().enumerate() {
                for gx in 0..8 {
                    if bits & (1 << gx) == 0 {
                        continue;
                    }
                    let px = left + gx as i64 * s;
                    let py = top + gy as i64 * s;
                    paint(rgb, width, rows, (px, py, s, s), color);
                }
            }
        }
    }
}

/// A rectangle of pixels: its top-left corner (which may lie outside the image) and size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Rect {
    /// Left column.
    pub x: i32,
    /// Top row.
    pub y: i32,
    /// Width in pixels.
    pub w: u32,
    /// Height in pixels.
    pub h: u32,
}

impl Rect {
    /// The rectangle at (x, y) of size w × h.
    pub(crate) fn new(x: i32, y: i32, w: u32, h: u32) -> Self {
        Rect { x, y, w, h }
    }

    fn wide(self) -> (i64, i64, i64, i64) {
        (self.x as i64, self.y as i64, self.w as i64, self.h as i64)
    }
}

/// Fills `rect` with `color` (clipped like [`draw_text`]).
pub(crate) fn fill_rect(rgb: &mut [u8], width: u32, height: u32, rect: Rect, color: [u8; 3]) {
    let rows = rows_held(rgb, width, height);
    paint(rgb, width, rows, rect.wide(), color);
}

/// Fills the rectangle (x, y, w, h), clipped to `width` × `rows`, with `color`.
fn paint(rgb: &mut [u8], width: u32, rows: u32, rect: (i64, i64, i64, i64), color: [u8; 3]) {
    let (x, y, w, h) = rect;
    if let Some((xs, ys)) = clip(x, y, w, h, width, rows) {
        for yy in ys {
            let row = yy * width as usize * 3;
            for xx in xs.clone() {
                let i = row + xx * 3;
                rgb[i..i + 3].copy_from_slice(&color);
            }
        }
    }
}

/// Multiplies the pixels of `rect` by `factor` (clamped to [0, 1]): a translucent dark
/// backdrop that keeps the picture visible behind text.
pub(crate) fn shade_rect(rgb: &mut [u8], width: u32, height: u32, rect: Rect, factor: f32) {
    let f = factor.clamp(0.0, 1.0);
    let rows = rows_held(rgb, width, height);
    let (x, y, w, h) = rect.wide();
    if let Some((xs, ys)) = clip(x, y, w, h, width, rows) {
        for yy in ys {
            let row = yy * width as usize * 3;
            for v in &mut rgb[row + xs.start * 3..row + xs.end * 3] {
                *v = (*v as f32 * f + 0.5) as u8;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn canvas(w: u32, h: u32) -> Vec<u8> {
        vec![0; (w * h * 3) as usize]
    }

    fn lit(rgb: &[u8]) -> usize {
        rgb.chunks(3).filter(|p| p != &[0, 0, 0]).count()
    }

    #[test]
    fn widths_and_heights() {
        assert_eq!(text_width("", 1), 0);
        assert_eq!(text_width("abc", 1), 24);
        assert_eq!(text_width("abc", 2), 48);
        assert_eq!(text_width("ab\nabcd\n", 1), 32);
        assert_eq!(text_width("E = 3 lx · ρ²", 1), 13 * 8);
        assert_eq!(text_width("x", 0), text_width("x", 1));
        assert_eq!(text_height("", 1), 0);
        assert_eq!(text_height("a", 1), 8);
        assert_eq!(text_height("a\nb", 2), 20 + 16);
        assert_eq!(line_height(3), 30);
    }

    #[test]
    fn draws_inside_its_box_only() {
        let (w, h) = (64, 32);
        let mut rgb = canvas(w, h);
        draw_text(&mut rgb, w, h, 3, 5, "Hi", [255, 0, 0], 1);
        assert!(lit(&rgb) > 10);
        for y in 0..h {
            for x in 0..w {
                let i = ((y * w + x) * 3) as usize;
                if rgb[i..i + 3] != [0, 0, 0] {
                    assert!(
                        (3..3 + 16).contains(&x) && (5..13).contains(&y),
                        "pixel {x},{y}"
                    );
                    assert_eq!(&rgb[i..i + 3], &[255, 0, 0]);
                }
            }
        }
    }

    #[test]
    fn scale_multiplies_the_area() {
        let mut a = canvas(100, 40);
        let mut b = canvas(100, 40);
        draw_text(&mut a, 100, 40, 0, 0, "DF 2%", [9, 9, 9], 1);
        draw_text(&mut b, 100, 40, 0, 0, "DF 2%", [9, 9, 9], 2);
        assert_eq!(lit(&b), 4 * lit(&a));
    }

    #[test]
    fn clipping_never_panics() {
        let (w, h) = (10, 6);
        let mut rgb = canvas(w, h);
        for &(x, y) in &[
            (-100, -100),
            (-5, -3),
            (7, 4),
            (9, 5),
            (1000, 0),
            (0, 1000),
            (i32::MIN, i32::MAX),
        ] {
            draw_text(&mut rgb, w, h, x, y, "WWW\nWWW", [1, 2, 3], 3);
            fill_rect(
                &mut rgb,
                w,
                h,
                Rect::new(x, y, u32::MAX, u32::MAX),
                [4, 5, 6],
            );
            shade_rect(&mut rgb, w, h, Rect::new(x, y, 50, 50), 0.5);
        }
        // Buffers shorter than width × height, and zero sizes.
        let mut short = vec![0u8; 10 * 3 * 2 + 5];
        draw_text(&mut short, 10, 6, 0, 0, "WW", [1, 1, 1], 1);
        assert!(lit(&short) > 0);
        draw_text(&mut [], 0, 0, 0, 0, "x", [1, 1, 1], 1);
        draw_text(&mut rgb, 0, 6, 0, 0, "x", [1, 1, 1], 1);
    }

    #[test]
    fn partially_visible_text_is_clipped_not_shifted() {
        let (w, h) = (16, 8);
        let mut a = canvas(w, h);
        draw_text(&mut a, w, h, -8, 0, "MM", [255, 255, 255], 1);
        let mut b = canvas(w, h);
        draw_text(&mut b, w, h, 0, 0, "M", [255, 255, 255], 1);
        assert_eq!(a, b);
    }

    #[test]
    fn unknown_characters_draw_a_box_and_newlines_start_lines() {
        assert!(has_glyph('A') && has_glyph('°') && has_glyph('ρ') && has_glyph('²'));
        assert!(!has_glyph('\u{2603}'));
        // Superscripts (mis-filed in font8x8 0.3) come out right.
        assert_eq!(glyph('²')[0], 0b0001_1100);
        assert_eq!(glyph('²')[4], 0b0011_1100);
        assert_eq!(glyph('³')[3], 0b0011_0000);
        assert!(has_glyph('³') && has_glyph('´'));
        let mut rgb = canvas(8, 8);
        draw_text(&mut rgb, 8, 8, 0, 0, "\u{2603}", [1, 1, 1], 1);
        assert_eq!(lit(&rgb), 20);
        let mut two = canvas(8, 20);
        draw_text(&mut two, 8, 20, 0, 0, "-\n-", [1, 1, 1], 1);
        let rows: Vec<usize> = (0..20)
            .filter(|y| two[y * 24..y * 24 + 24].iter().any(|&v| v != 0))
            .collect();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[1] - rows[0], LINE_ADVANCE as usize);
    }

    #[test]
    fn shade_darkens() {
        let mut rgb = vec![200u8; 4 * 4 * 3];
        shade_rect(&mut rgb, 4, 4, Rect::new(1, 1, 2, 2), 0.5);
        assert_eq!(rgb[0], 200);
        assert_eq!(rgb[(4 + 1) * 3], 100);
    }
}
