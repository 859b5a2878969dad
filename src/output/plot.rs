//! A small log-log line plot on an RGB8 image (for `skylight bench`'s time-against-error
//! picture): decade grid, labelled axes, one polyline with markers per series, a legend.

use super::text::{draw_text, text_width};

/// One series: a name, a colour and (x, y) points (both > 0; others are skipped).
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Line colour.
    pub color: [u8; 3],
    /// Points in data units.
    pub points: Vec<(f64, f64)>,
}

fn put(rgb: &mut [u8], w: u32, h: u32, x: i32, y: i32, c: [u8; 3]) {
    if x >= 0 && y >= 0 && (x as u32) < w && (y as u32) < h {
        let i = ((y as u32 * w + x as u32) * 3) as usize;
        rgb[i..i + 3].copy_from_slice(&c);
    }
}

fn line(rgb: &mut [u8], w: u32, h: u32, (x0, y0): (i32, i32), (x1, y1): (i32, i32), c: [u8; 3]) {
    let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
    let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
    let (mut x, mut y, mut err) = (x0, y0, dx + dy);
    loop {
        put(rgb, w, h, x, y, c);
        if x == x1 && y == y1 {
            break;
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x += sx;
        }
        if e2 <= dx {
            err += dx;
            y += sy;
        }
    }
}

/// Draws the plot; returns RGB8 of `width` × `height`.
pub fn loglog(
    width: u32,
    height: u32,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Vec<u8> {
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    let legend_rows = series.len().div_ceil(2) as i32;
    let (left, right, top, bottom) = (70i32, 20i32, 30i32, 50 + 11 * legend_rows);
    let (pw, ph) = (width as i32 - left - right, height as i32 - top - bottom);
    let all: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in &all {
        x0 = x0.min(x.log10());
        x1 = x1.max(x.log10());
        y0 = y0.min(y.log10());
        y1 = y1.max(y.log10());
    }
    if all.is_empty() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let (x0, x1, y0, y1) = (
        x0.floor(),
        x1.ceil().max(x0.floor() + 1.0),
        y0.floor(),
        y1.ceil().max(y0.floor() + 1.0),
    );
    let px = |x: f64| left + ((x.log10() - x0) / (x1 - x0) * pw as f64).round() as i32;
    let py = |y: f64| top + ph - ((y.log10() - y0) / (y1 - y0) * ph as f64).round() as i32;
    let grey = [215, 215, 215];
    let black = [0, 0, 0];
    for d in (x0 as i32)..=(x1 as i32) {
        let x = px(10f64.powi(d));
        line(&mut rgb, width, height, (x, top), (x, top + ph), grey);
        let label = format!("1e{d}");
        draw_text(
            &mut rgb,
            width,
            height,
            x - text_width(&label, 1) as i32 / 2,
            top + ph + 6,
            &label,
            black,
            1,
        );
    }
    for d in (y0 as i32)..=(y1 as i32) {
        let y = py(10f64.powi(d));
        line(&mut rgb, width, height, (left, y), (left + pw, y), grey);
        let label = format!("1e{d}");
        draw_text(
            &mut rgb,
            width,
            height,
            left - 6 - text_width(&label, 1) as i32,
            y - 4,
            &label,
            black,
            1,
        );
    }
    line(
        &mut rgb,
        width,
        height,
        (left, top),
        (left, top + ph),
        black,
    );
    line(
        &mut rgb,
        width,
        height,
        (left, top + ph),
        (left + pw, top + ph),
        black,
    );
    draw_text(&mut rgb, width, height, left, 4, title, black, 1);
    draw_text(
        &mut rgb,
        width,
        height,
        left + pw / 2 - text_width(x_label, 1) as i32 / 2,
        top + ph + 22,
        x_label,
        black,
        1,
    );
    draw_text(&mut rgb, width, height, 4, top - 12, y_label, black, 1);
    for (k, s) in series.iter().enumerate() {
        let pts: Vec<(i32, i32)> = s
            .points
            .iter()
            .filter(|(x, y)| *x > 0.0 && *y > 0.0)
            .map(|(x, y)| (px(*x), py(*y)))
            .collect();
        for w in pts.windows(2) {
            line(&mut rgb, width, height, w[0], w[1], s.color);
        }
        for &(x, y) in &pts {
            for dx in -2..=2 {
                for dy in -2..=2 {
                    put(&mut rgb, width, height, x + dx, y + dy, s.color);
                }
            }
        }
        let ly = top + ph + 38 + (k as i32 / 2) * 11;
        let lx = left + (k as i32 % 2) * (pw / 2);
        for dx in 0..14 {
            put(&mut rgb, width, height, lx + dx, ly + 3, s.color);
            put(&mut rgb, width, height, lx + dx, ly + 4, s.color);
        }
        draw_text(&mut rgb, width, height, lx + 18, ly, &s.name, black, 1);
    }
    rgb
}
