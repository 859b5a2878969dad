//! A small log-log line plot on an RGB8 image (for `skylight bench`'s time-against-error
//! picture): decade grid, labelled axes, one polyline with markers per series, a legend.

use super::text::{draw_text, text_width};

/// One series: a name, a colour and (x, y) points (both > 0; others are skipped).
pub(crate) struct Series {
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

/// An RGB8 image being drawn on.
struct Canvas {
    rgb: Vec<u8>,
    width: u32,
    height: u32,
}

impl Canvas {
    fn put(&mut self, x: i32, y: i32, c: [u8; 3]) {
        put(&mut self.rgb, self.width, self.height, x, y, c);
    }

    fn line(&mut self, a: (i32, i32), b: (i32, i32), c: [u8; 3]) {
        line(&mut self.rgb, self.width, self.height, a, b, c);
    }

    fn text(&mut self, x: i32, y: i32, text: &str) {
        draw_text(&mut self.rgb, self.width, self.height, x, y, text, BLACK, 1);
    }
}

const BLACK: [u8; 3] = [0, 0, 0];
const GREY: [u8; 3] = [215, 215, 215];

/// The plot area in pixels and the decades it spans (log10 of the data range, widened to
/// whole decades).
struct Axes {
    left: i32,
    top: i32,
    pw: i32,
    ph: i32,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Axes {
    fn new(width: u32, height: u32, series: &[Series]) -> Self {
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
        Axes {
            left,
            top,
            pw,
            ph,
            x0: x0.floor(),
            x1: x1.ceil().max(x0.floor() + 1.0),
            y0: y0.floor(),
            y1: y1.ceil().max(y0.floor() + 1.0),
        }
    }

    fn px(&self, x: f64) -> i32 {
        self.left + ((x.log10() - self.x0) / (self.x1 - self.x0) * self.pw as f64).round() as i32
    }

    fn py(&self, y: f64) -> i32 {
        self.top + self.ph
            - ((y.log10() - self.y0) / (self.y1 - self.y0) * self.ph as f64).round() as i32
    }

    /// The decade grid with its labels, the axes and the titles.
    fn draw_frame(&self, c: &mut Canvas, title: &str, x_label: &str, y_label: &str) {
        let (left, top, pw, ph) = (self.left, self.top, self.pw, self.ph);
        for d in (self.x0 as i32)..=(self.x1 as i32) {
            let x = self.px(10f64.powi(d));
            c.line((x, top), (x, top + ph), GREY);
            let label = format!("1e{d}");
            c.text(x - text_width(&label, 1) as i32 / 2, top + ph + 6, &label);
        }
        for d in (self.y0 as i32)..=(self.y1 as i32) {
            let y = self.py(10f64.powi(d));
            c.line((left, y), (left + pw, y), GREY);
            let label = format!("1e{d}");
            c.text(left - 6 - text_width(&label, 1) as i32, y - 4, &label);
        }
        c.line((left, top), (left, top + ph), BLACK);
        c.line((left, top + ph), (left + pw, top + ph), BLACK);
        c.text(left, 4, title);
        c.text(
            left + pw / 2 - text_width(x_label, 1) as i32 / 2,
            top + ph + 22,
            x_label,
        );
        c.text(4, top - 12, y_label);
    }

    /// Series k: its polyline with 5 × 5 markers, and its legend entry.
    fn draw_series(&self, c: &mut Canvas, k: usize, s: &Series) {
        let pts: Vec<(i32, i32)> = s
            .points
            .iter()
            .filter(|(x, y)| *x > 0.0 && *y > 0.0)
            .map(|(x, y)| (self.px(*x), self.py(*y)))
            .collect();
        for w in pts.windows(2) {
            c.line(w[0], w[1], s.color);
        }
        for &(x, y) in &pts {
            for dx in -2..=2 {
                for dy in -2..=2 {
                    c.put(x + dx, y + dy, s.color);
                }
            }
        }
        let ly = self.top + self.ph + 38 + (k as i32 / 2) * 11;
        let lx = self.left + (k as i32 % 2) * (self.pw / 2);
        for dx in 0..14 {
            c.put(lx + dx, ly + 3, s.color);
            c.put(lx + dx, ly + 4, s.color);
        }
        c.text(lx + 18, ly, &s.name);
    }
}

/// Draws the plot; returns RGB8 of `width` × `height`.
pub(crate) fn loglog(
    width: u32,
    height: u32,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Vec<u8> {
    let mut canvas = Canvas {
        rgb: vec![255u8; (width * height * 3) as usize],
        width,
        height,
    };
    let axes = Axes::new(width, height, series);
    axes.draw_frame(&mut canvas, title, x_label, y_label);
    for (k, s) in series.iter().enumerate() {
        axes.draw_series(&mut canvas, k, s);
    }
    canvas.rgb
}
