//! Composing what the window shows, on the CPU in RGB8: the tone-mapped frame (scaled up
//! when it was rendered at reduced resolution), then the on-screen text and the marker of
//! the picked point, drawn at window resolution so they stay sharp while moving.

use crate::output::text::{draw_text, line_height, shade_rect, text_width, Rect, CELL_WIDTH};

/// Colour of ordinary on-screen text.
pub(crate) const TEXT: [u8; 3] = [235, 235, 235];
/// Colour of secondary text (help).
pub(crate) const DIM: [u8; 3] = [170, 170, 170];
/// Colour of error text.
pub(crate) const ERROR: [u8; 3] = [255, 90, 80];
/// Colour of the picked point's text and marker.
pub(crate) const PICK: [u8; 3] = [255, 220, 60];

/// Nearest-neighbour scaling of an RGB8 image `sw` × `sh` to `dw` × `dh` (a copy when the
/// sizes agree).
pub(crate) fn upscale(src: &[u8], sw: u32, sh: u32, dw: u32, dh: u32) -> Vec<u8> {
    if sw == dw && sh == dh {
        return src.to_vec();
    }
    let mut out = vec![0u8; (dw as usize) * (dh as usize) * 3];
    if sw == 0 || sh == 0 {
        return out;
    }
    let xs: Vec<usize> = (0..dw)
        .map(|x| ((x as u64 * sw as u64) / dw as u64) as usize)
        .collect();
    for y in 0..dh as usize {
        let sy = (y as u64 * sh as u64 / dh as u64) as usize;
        let srow = &src[sy * sw as usize * 3..(sy + 1) * sw as usize * 3];
        let drow = &mut out[y * dw as usize * 3..(y + 1) * dw as usize * 3];
        for (x, &sx) in xs.iter().enumerate() {
            drow[x * 3..x * 3 + 3].copy_from_slice(&srow[sx * 3..sx * 3 + 3]);
        }
    }
    out
}

/// Splits `text` into lines of at most `max_chars` characters, at spaces where it can.
pub(crate) fn wrap(text: &str, max_chars: usize) -> Vec<String> {
    let max = max_chars.max(8);
    let mut out = Vec::new();
    for para in text.split('\n') {
        let mut line = String::new();
        for word in para.split(' ') {
            let needed =
                line.chars().count() + usize::from(!line.is_empty()) + word.chars().count();
            if needed > max && !line.is_empty() {
                out.push(std::mem::take(&mut line));
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(word);
            while line.chars().count() > max {
                let head: String = line.chars().take(max).collect();
                let tail: String = line.chars().skip(max).collect();
                out.push(head);
                line = tail;
            }
        }
        out.push(line);
    }
    out
}

/// Text scale for a window `width` pixels wide: 1 below 1200 pixels, 2 above.
pub(crate) fn text_scale(width: u32) -> u32 {
    if width >= 1200 {
        2
    } else {
        1
    }
}

/// How many characters of on-screen text fit across an image `width` pixels wide.
pub(crate) fn max_chars(width: u32) -> usize {
    let scale = text_scale(width);
    (width.saturating_sub(6 * scale) / (CELL_WIDTH * scale)) as usize
}

/// `line` cut to `max` characters (the last one a `~` when it was cut).
pub(crate) fn truncate(line: &str, max: usize) -> String {
    if line.chars().count() <= max {
        return line.to_string();
    }
    let mut s: String = line.chars().take(max.saturating_sub(1)).collect();
    s.push('~');
    s
}

/// Draws `lines` (text, colour) on shaded strips, from the top (`from_top`) or the bottom
/// of the image; lines longer than the image is wide are cut (wrap them first with
/// [`wrap`] and [`max_chars`] where every word matters).
pub(crate) fn draw_lines(
    rgb: &mut [u8],
    width: u32,
    height: u32,
    lines: &[(String, [u8; 3])],
    from_top: bool,
) {
    let scale = text_scale(width);
    let pad = 3 * scale as i32;
    let max = max_chars(width);
    let lh = line_height(scale) as i32;
    let n = lines.len() as i32;
    let mut y = if from_top {
        pad
    } else {
        height as i32 - pad - n * lh + 2 * scale as i32
    };
    for (line, color) in lines {
        let line = truncate(line, max);
        let w = text_width(&line, scale);
        let backdrop = Rect::new(0, y - pad / 2, w + 2 * pad as u32, lh as u32);
        shade_rect(rgb, width, height, backdrop, 0.35);
        draw_text(rgb, width, height, pad, y, &line, *color, scale);
        y += lh;
    }
}

/// A cross-hair with a gap at its centre, at pixel position `(x, y)`.
pub(crate) fn draw_marker(rgb: &mut [u8], width: u32, height: u32, x: f64, y: f64, color: [u8; 3]) {
    use crate::output::text::fill_rect;
    let clamp = |v: f64| v.clamp(-1e6, 1e6).floor() as i32;
    let (cx, cy) = (clamp(x), clamp(y));
    let s = text_scale(width) as i32;
    let (arm, gap) = (7 * s, 3 * s);
    let arms = [
        (-arm, 0, (arm - gap) as u32, s as u32),
        (gap + 1, 0, (arm - gap) as u32, s as u32),
        (0, -arm, s as u32, (arm - gap) as u32),
        (0, gap + 1, s as u32, (arm - gap) as u32),
    ];
    for (dx, dy, w, h) in arms {
        // A dark outline first, so the marker shows on white walls too.
        let outline = Rect::new(cx + dx - 1, cy + dy - 1, w + 2, h + 2);
        fill_rect(rgb, width, height, outline, [0, 0, 0]);
    }
    for (dx, dy, w, h) in arms {
        fill_rect(rgb, width, height, Rect::new(cx + dx, cy + dy, w, h), color);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upscale_is_nearest_neighbour() {
        let src = [1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4]; // 2 × 2
        let out = upscale(&src, 2, 2, 4, 4);
        assert_eq!(out.len(), 48);
        assert_eq!(&out[0..12], &[1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2]);
        assert_eq!(&out[36..48], &[3, 3, 3, 3, 3, 3, 4, 4, 4, 4, 4, 4]);
        assert_eq!(upscale(&src, 2, 2, 2, 2), src.to_vec());
        assert_eq!(upscale(&src, 2, 2, 3, 5).len(), 45);
    }

    #[test]
    fn wrap_keeps_words_and_limits() {
        assert_eq!(truncate("abcdef", 4), "abc~");
        assert_eq!(truncate("abc", 4), "abc");
        let l = wrap("scene.toml: window[2]: the polygon is not convex", 20);
        assert!(l.iter().all(|s| s.chars().count() <= 20), "{l:?}");
        assert_eq!(
            l.join(" "),
            "scene.toml: window[2]: the polygon is not convex"
        );
        let long = wrap(&"x".repeat(50), 20);
        assert_eq!(long.len(), 3);
        assert_eq!(wrap("a\nb", 20), vec!["a", "b"]);
    }

    #[test]
    fn overlays_stay_inside_tiny_images() {
        let mut rgb = vec![128u8; 5 * 4 * 3];
        draw_lines(&mut rgb, 5, 4, &[("hello world".into(), TEXT)], true);
        draw_lines(&mut rgb, 5, 4, &[("hello".into(), ERROR)], false);
        draw_marker(&mut rgb, 5, 4, 2.5, 2.5, PICK);
        draw_marker(&mut rgb, 5, 4, -100.0, 1e9, PICK);
    }
}
