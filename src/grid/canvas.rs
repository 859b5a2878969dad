//! A small RGB8 raster for the plan image: single pixels, thick segments and outlines
//! (by distance of each pixel centre to the segment, so lines have the same width in any
//! direction), filled rectangles and text through [`crate::output::text`].

use crate::output::text::{draw_text, fill_rect, Rect};
use glam::DVec2;

/// RGB8 pixels, row-major, top row first.
pub(super) struct Canvas {
    /// `width × height × 3` bytes.
    pub(super) rgb: Vec<u8>,
    /// Width, pixels.
    pub(super) width: u32,
    /// Height, pixels.
    pub(super) height: u32,
}

impl Canvas {
    /// A `width × height` canvas filled with `c`.
    pub(super) fn new(width: u32, height: u32, c: [u8; 3]) -> Canvas {
        let mut cv = Canvas {
            rgb: vec![0; (width * height * 3) as usize],
            width,
            height,
        };
        cv.rect(0, 0, width, height, c);
        cv
    }

    /// Sets pixel (x, y); pixels outside the canvas are ignored, so callers may draw
    /// shapes that overhang the edge.
    pub(super) fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as u32) < self.width && (y as u32) < self.height {
            let i = ((y as usize) * self.width as usize + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    /// A segment `thick` pixels wide (pixel centres within thick/2 of it).
    pub(super) fn segment(&mut self, a: DVec2, b: DVec2, thick: f64, c: [u8; 3]) {
        let r = thick / 2.0;
        let lo = a.min(b) - DVec2::splat(r + 1.0);
        let hi = a.max(b) + DVec2::splat(r + 1.0);
        let ab = b - a;
        let len2 = ab.length_squared();
        for y in lo.y.floor() as i64..=hi.y.ceil() as i64 {
            for x in lo.x.floor() as i64..=hi.x.ceil() as i64 {
                let q = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let t = if len2 > 0.0 {
                    ((q - a).dot(ab) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                if (q - (a + ab * t)).length() <= r {
                    self.set(x, y, c);
                }
            }
        }
    }

    /// A closed outline (or a segment for two points).
    pub(super) fn outline(&mut self, pts: &[DVec2], thick: f64, c: [u8; 3]) {
        match pts.len() {
            0 => {}
            1 => self.segment(pts[0], pts[0], thick, c),
            2 => self.segment(pts[0], pts[1], thick, c),
            n => {
                for k in 0..n {
                    self.segment(pts[k], pts[(k + 1) % n], thick, c);
                }
            }
        }
    }

    /// Text in colour `c` with its top-left corner at (x, y), at scale 1.
    pub(super) fn text(&mut self, x: i32, y: i32, s: &str, c: [u8; 3]) {
        draw_text(&mut self.rgb, self.width, self.height, x, y, s, c, 1);
    }

    /// A filled `w × h` rectangle with its top-left corner at (x, y).
    pub(super) fn rect(&mut self, x: u32, y: u32, w: u32, h: u32, c: [u8; 3]) {
        let rect = Rect::new(x as i32, y as i32, w, h);
        fill_rect(&mut self.rgb, self.width, self.height, rect, c);
    }
}
