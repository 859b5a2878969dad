//! Radiance pictures: the RGBE files `render --hdr`, `--hdr-illuminance` and `--hdr-df`
//! write, with the header `rpict` writes, so that Radiance's own tools (`getinfo`,
//! `pvalue`, `pcond`, `ximage`, `falsecolor`, `evalglare`) read them as they read
//! `rpict`'s.
//!
//! The header is the one `rpict` (Radiance 6) writes, line for line, less the capture
//! dates (`CAPDATE=`, `GMT=`; left out so the same scene gives the same bytes):
//!
//! ```text
//! #?RADIANCE
//! skylight render room.toml -o room.png --hdr L.hdr
//! SOFTWARE= skylight 0.1.0
//! VIEW= -vtv -vp 5.5 3.5 1.6 -vd -0.5787409181793991 -0.8102372854511588 -0.0925985469087039 -vu -0.05382181214622806 -0.0753505370047193 0.995703524705219 -vh 75.1781789379499 -vv 60 -vo 0 -va 0 -vs 0 -vl 0
//! PRIMARIES= 0.6400 0.3300 0.2900 0.6000 0.1500 0.0600 0.3333 0.3333
//! FORMAT=32-bit_rle_rgbe
//!
//! -Y 48 +X 64
//! ```
//!
//! - The command line is the one that made the picture (`rpict` writes its own the same
//!   way, as a plain header line).
//! - `VIEW=` is the camera as a Radiance perspective view (`-vtv`): `-vp` the eye, `-vd`
//!   the unit view direction, `-vu` the unit up orthogonal to it (the frame's up;
//!   Radiance makes the same one from the scene's `up`), `-vv` the camera's vertical
//!   field of view and `-vh = 2·atan(aspect·tan(vv/2))` the horizontal one, so that the
//!   pixels are square (no `PIXASPECT=`). Every number is written with the digits that
//!   round-trip an f64. Radiance's ray through pixel (x, y) is then the ray skylight
//!   traced for it.
//! - No `EXPOSURE=` line: like `rpict` (which writes none), the values are absolute;
//!   `pfilt` and `pcond` add one when they scale a picture, and `pvalue -o` undoes it.
//! - `PRIMARIES=` are Radiance's standard primaries (`rpict` writes them too). The values
//!   are grey (R = G = B), for which the primaries change nothing.
//! - The scanlines are the standard orientation `-Y height +X width`: top row first, left
//!   to right, as the frame's pixels are stored.
//!
//! Values: the luminance picture stores L / 179 (Radiance's radiance in W/(sr·m²), white
//! efficacy 179 lm/W: `pvalue -o -b` × 179 is cd/m²), the illuminance picture E / 179
//! (irradiance, as `rpict -i` writes it: × 179 is lux), the daylight-factor picture
//! percent / 179 (× 179 is percent). Scanlines of 8 to 32 767 pixels
//! are written with Radiance's run-length encoding, others flat.

use super::CameraFrame;
use crate::scene::Camera;

/// Luminous efficacy Radiance uses to convert W to lm (179 lm/W): luminance is stored as
/// L / 179 and illuminance as E / 179, and `falsecolor` and `pvalue -o` × 179 give them
/// back.
pub const EFFICACY: f64 = 179.0;

/// Radiance's standard primaries and white point (CIE xy of R, G, B and white), as
/// `rpict` writes them.
pub const PRIMARIES: &str = "0.6400 0.3300 0.2900 0.6000 0.1500 0.0600 0.3333 0.3333";

/// A camera as a Radiance perspective view (`-vtv`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Eye position (`-vp`).
    pub vp: [f64; 3],
    /// Unit view direction (`-vd`).
    pub vd: [f64; 3],
    /// Unit up, orthogonal to the view direction (`-vu`).
    pub vu: [f64; 3],
    /// Horizontal field of view in degrees (`-vh`).
    pub vh: f64,
    /// Vertical field of view in degrees (`-vv`).
    pub vv: f64,
}

impl View {
    /// The view of `cam`: vv is its vertical field of view, vh the horizontal one for its
    /// aspect ratio (square pixels).
    pub fn of(cam: &Camera) -> View {
        let f = CameraFrame::new(cam);
        let vv = cam.fov_deg;
        let vh = 2.0
            * (f.aspect * (vv.to_radians() / 2.0).tan())
                .atan()
                .to_degrees();
        View {
            vp: cam.eye.to_array(),
            vd: f.forward.to_array(),
            vu: f.up.to_array(),
            vh,
            vv,
        }
    }

    /// The `VIEW=` header line's value, as `rpict` writes it (without the newline).
    pub fn options(&self) -> String {
        let v = |a: [f64; 3]| format!("{} {} {}", a[0], a[1], a[2]);
        format!(
            "-vtv -vp {} -vd {} -vu {} -vh {} -vv {} -vo 0 -va 0 -vs 0 -vl 0",
            v(self.vp),
            v(self.vd),
            v(self.vu),
            self.vh,
            self.vv
        )
    }
}

/// The header's command line: `skylight` and the arguments, control characters replaced
/// by `?` (a header line may hold no newline), arguments with spaces in single quotes.
pub fn command_line<I: IntoIterator<Item = String>>(args: I) -> String {
    let mut line = String::from("skylight");
    for a in args {
        let a: String = a
            .chars()
            .map(|c| if c.is_control() { '?' } else { c })
            .collect();
        line.push(' ');
        if a.is_empty() || a.contains(' ') {
            line.push('\'');
            line.push_str(&a);
            line.push('\'');
        } else {
            line.push_str(&a);
        }
    }
    line
}

/// Radiance's RGBE encoding of one colour (as Radiance's `setcolr`: the mantissas are
/// truncated, and Radiance decodes them at the middle of their step). Values at or below
/// 1e-32, negative values and NaN are black; values too large for the exponent byte are
/// clamped to the largest representable.
pub fn rgbe(rgb: [f64; 3]) -> [u8; 4] {
    let clean = rgb.map(|c| if c.is_nan() || c < 0.0 { 0.0 } else { c });
    let d = clean[0].max(clean[1]).max(clean[2]);
    if d <= 1e-32 {
        return [0; 4];
    }
    // d = m · 2^e with m in [0.5, 1).
    let mut e = d.log2().floor() as i32 + 1;
    let mut m = d / 2f64.powi(e);
    if m >= 1.0 {
        m /= 2.0;
        e += 1;
    } else if m < 0.5 {
        m *= 2.0;
        e -= 1;
    }
    if e > 127 {
        return [255, 255, 255, 255];
    }
    let scale = m * 256.0 / d;
    let byte = |c: f64| ((c * scale) as i64).clamp(0, 255) as u8;
    [
        byte(clean[0]),
        byte(clean[1]),
        byte(clean[2]),
        (e + 128) as u8,
    ]
}

/// A grey Radiance picture: the header (see the module doc) with `command` as the
/// command line and `view`'s `VIEW=` line, then `width` × `height` values (row-major, top
/// row first), each written as R = G = B = the value (already in Radiance's units).
pub fn picture_bytes(
    command: &str,
    view: &View,
    width: u32,
    height: u32,
    values: &[f64],
) -> Vec<u8> {
    assert_eq!(values.len(), width as usize * height as usize);
    let mut out = format!(
        "#?RADIANCE\n{command}\nSOFTWARE= skylight {}\nVIEW= {}\nPRIMARIES= {PRIMARIES}\nFORMAT=32-bit_rle_rgbe\n\n-Y {height} +X {width}\n",
        env!("CARGO_PKG_VERSION"),
        view.options()
    )
    .into_bytes();
    let w = width as usize;
    let mut row: Vec<[u8; 4]> = Vec::with_capacity(w);
    for line in values.chunks(w.max(1)) {
        row.clear();
        row.extend(line.iter().map(|&v| rgbe([v, v, v])));
        if (8..=0x7fff).contains(&w) {
            out.extend_from_slice(&[2, 2, (w >> 8) as u8, (w & 0xff) as u8]);
            let mut component = Vec::with_capacity(w);
            for i in 0..4 {
                component.clear();
                component.extend(row.iter().map(|p| p[i]));
                run_length(&mut out, &component);
            }
        } else {
            for p in &row {
                out.extend_from_slice(p);
            }
        }
    }
    out
}

/// The shortest run worth a run code.
const MIN_RUN: usize = 4;

/// The length (at most 127) of the run of equal bytes starting at `s[j]`.
fn run_at(s: &[u8], j: usize) -> usize {
    s[j..].iter().take(127).take_while(|&&b| b == s[j]).count()
}

/// One component of a scanline in Radiance's run-length encoding: a run of n (4 to 127)
/// equal bytes is 128 + n and the byte, n other bytes (1 to 128) are n and the bytes.
fn run_length(out: &mut Vec<u8>, s: &[u8]) {
    let mut j = 0;
    while j < s.len() {
        let run = run_at(s, j);
        if run >= MIN_RUN {
            out.extend_from_slice(&[128 + run as u8, s[j]]);
            j += run;
            continue;
        }
        let start = j;
        while j < s.len() && j - start < 128 && run_at(s, j) < MIN_RUN {
            j += 1;
        }
        out.push((j - start) as u8);
        out.extend_from_slice(&s[start..j]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Decodes with the `image` crate's Radiance reader (an independent implementation).
    fn decode(bytes: &[u8]) -> (u32, u32, Vec<f32>) {
        use image::ImageDecoder;
        let d = image::codecs::hdr::HdrDecoder::new(std::io::Cursor::new(bytes)).unwrap();
        let (w, h) = d.dimensions();
        let mut buf = vec![0u8; d.total_bytes() as usize];
        d.read_image(&mut buf).unwrap();
        let f: Vec<f32> = buf
            .chunks(4)
            .map(|c| f32::from_ne_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        (w, h, f)
    }

    fn view() -> View {
        View {
            vp: [1.0, 2.0, 3.0],
            vd: [0.0, 1.0, 0.0],
            vu: [0.0, 0.0, 1.0],
            vh: 60.0,
            vv: 45.0,
        }
    }

    /// Values from 0 through 1e-30 to 1e30, in scanlines that are run-length encoded
    /// (long runs, literals of every length, both ends) and flat (4 wide), come back
    /// from an independent reader to RGBE precision, at their place.
    #[test]
    fn rgbe_round_trip_through_an_independent_reader() {
        let specials = [0.0, 1e-30, 1e-20, 1e-3, 0.5, 1.0, 179.0, 1234.5, 1e10, 1e30];
        for (w, h) in [(40u32, 7u32), (4, 5), (300, 2)] {
            let n = (w * h) as usize;
            let values: Vec<f64> = (0..n)
                .map(|i| match i % 23 {
                    k if k < specials.len() => specials[k],
                    k if k < 18 => 7.25,
                    k => (i as f64 * 0.37 + k as f64).sin().abs() * 100.0,
                })
                .collect();
            let bytes = picture_bytes("skylight test", &view(), w, h, &values);
            let (dw, dh, got) = decode(&bytes);
            assert_eq!((dw, dh), (w, h));
            for (i, &v) in values.iter().enumerate() {
                for c in 0..3 {
                    let g = got[i * 3 + c] as f64;
                    if v == 0.0 {
                        assert_eq!(g, 0.0, "pixel {i}");
                    } else {
                        // One step of the 8-bit mantissa: at most 1/128 of the value.
                        assert!(
                            (g - v).abs() <= v / 128.0,
                            "{w}x{h} pixel {i}: {v} came back as {g}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn rgbe_of_hand_computed_values() {
        // 1 = 0.5 · 2^1: mantissa 128, exponent 129.
        assert_eq!(rgbe([1.0, 1.0, 1.0]), [128, 128, 128, 129]);
        assert_eq!(rgbe([1.0, 0.5, 0.0]), [128, 64, 0, 129]);
        assert_eq!(rgbe([0.0; 3]), [0; 4]);
        assert_eq!(rgbe([-1.0, f64::NAN, 0.0]), [0; 4]);
        assert_eq!(rgbe([1e300; 3]), [255; 4]);
    }

    #[test]
    fn long_runs_and_literals_are_split_at_the_limits() {
        let mut out = Vec::new();
        run_length(&mut out, &[9u8; 300]);
        assert_eq!(out, [255, 9, 255, 9, 128 + 46, 9]);
        let lit: Vec<u8> = (0..200u32).map(|i| i as u8).collect();
        let mut out = Vec::new();
        run_length(&mut out, &lit);
        assert_eq!(out[0], 128);
        assert_eq!(out[129], 72);
        assert_eq!(out.len(), 2 + 200);
    }

    #[test]
    fn view_of_a_camera() {
        let cam = Camera {
            eye: glam::DVec3::new(1.0, 2.0, 3.0),
            look_at: glam::DVec3::new(1.0, 5.0, 3.0),
            up: glam::DVec3::new(0.0, 0.0, 2.0),
            fov_deg: 60.0,
            width: 200,
            height: 100,
        };
        let v = View::of(&cam);
        assert_eq!(v.vd, [0.0, 1.0, 0.0]);
        assert_eq!(v.vu, [0.0, 0.0, 1.0]);
        assert_eq!(v.vv, 60.0);
        let tan_h = (v.vh.to_radians() / 2.0).tan();
        assert!((tan_h - 2.0 * (30f64).to_radians().tan()).abs() < 1e-12);
        assert!(v
            .options()
            .starts_with("-vtv -vp 1 2 3 -vd 0 1 0 -vu 0 0 1 -vh "));
    }
}
