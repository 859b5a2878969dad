//! Tone mapping against the sRGB standard written out here (IEC 61966-2-1): the encoding
//! of single values, and the pixels of a PNG written by `skylight render`, whose
//! luminances are known exactly from the scene (window pixels showing the uniform sky,
//! the ground and two exterior buildings).

use crate::common::{rect, skylight_ok, RoomToml};
use skylight::render::tonemap::srgb_encode;
use std::ffi::OsStr;
use std::path::Path;

/// IEC 61966-2-1: C' = 12.92 C for C ≤ 0.0031308, else 1.055 C^(1/2.4) − 0.055; C clamped
/// to [0, 1]; 8 bits: round(255 C'). Returns the unrounded 255 C' too.
fn srgb_reference(c: f64) -> (u8, f64) {
    let c = c.clamp(0.0, 1.0);
    let e = if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    let x = 255.0 * e;
    (x.round() as u8, x)
}

#[test]
fn srgb_encoding_of_hand_computed_values() {
    // (linear value, 8-bit sRGB), worked out by hand from the formula above.
    let table: &[(f64, u8)] = &[
        (0.0, 0),
        (0.0005, 2),     // 12.92 · 0.0005 · 255 = 1.647
        (0.001, 3),      // 3.295
        (0.002, 7),      // 6.589
        (0.003, 10),     // 9.884
        (0.0031308, 10), // the segment boundary: 10.315 from both sides
        (0.0032, 11),    // power segment: 10.537
        (0.01, 25),      // 25.46
        (0.05, 63),      // 63.19
        (0.1, 89),       // 89.04
        (0.2, 124),      // 123.55
        (0.5, 188),      // 187.52
        (0.75, 225),     // 224.61
        (0.9, 243),      // 243.45
        (0.99, 254),     // 253.88
        (1.0, 255),
        // Out of range clamps.
        (1.5, 255),
        (1e6, 255),
        (-0.25, 0),
    ];
    for &(v, want) in table {
        assert_eq!(srgb_encode(v), want, "srgb_encode({v})");
        assert_eq!(srgb_reference(v).0, want, "the reference itself at {v}");
    }
}

#[test]
fn srgb_encoding_matches_the_standard_everywhere() {
    // A fine sweep over [0, 1] (denser in the linear segment); where 255 C' lies within
    // 1e-9 of a rounding boundary either neighbour is accepted.
    let n = 200_000;
    let mut checked = 0;
    for i in 0..=n {
        for v in [i as f64 / n as f64, 0.004 * i as f64 / n as f64] {
            let (want, x) = srgb_reference(v);
            let got = srgb_encode(v);
            if ((x - x.floor()) - 0.5).abs() < 1e-9 {
                assert!(
                    got == x.floor() as u8 || got == x.ceil() as u8,
                    "{v}: {got} vs {x}"
                );
                continue;
            }
            assert_eq!(got, want, "srgb_encode({v}): 255 C' = {x}");
            checked += 1;
        }
    }
    assert!(checked > 2 * n - 100);
}

/// A room whose camera sees nothing but the window (a wide opening in the wall y = 0):
/// the uniform sky (1000 cd/m²), the ground (reflectance 0.16: 160 cd/m²), a tall
/// building (400 cd/m²) and a low one (2.4 cd/m²).
fn window_view() -> String {
    RoomToml::new()
        .ground(0.16)
        .reflectance(0.5)
        .window(&rect(1, 0.0, (0.1, 5.9), (0.1, 2.9)))
        .extra(
            r#"
[[exterior]]
name = "tall"
box = { min = [-40, -30, 0], max = [-0.4, -20, 40] }
luminance = 400.0

[[exterior]]
name = "low"
box = { min = [4, -12, 0], max = [40, -5, 1.2] }
luminance = 2.4

[camera]
eye = [3, 1, 1.5]
look_at = [3, 0, 1.5]
up = [0, 0, 1]
fov_deg = 40
width = 64
height = 48
"#,
        )
        .toml()
}

/// Slab test: entry distance of the ray o + t d (t > 0) into the box, if any.
fn box_entry(o: [f64; 3], d: [f64; 3], lo: [f64; 3], hi: [f64; 3]) -> Option<f64> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        if d[k] == 0.0 {
            if o[k] < lo[k] || o[k] > hi[k] {
                return None;
            }
            continue;
        }
        let (a, b) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t0 < t1).then_some(t0)
}

/// The luminance pixel (x, y) of the `window_view()` camera shows, found here: the camera
/// of `docs/SCENE_FORMAT.md` (vertical field of view, rays through pixel centres, row 0
/// at the top), the window wall at y = 0, then the nearest building, else the ground
/// below the horizon, else the sky.
fn window_view_luminance(x: u32, y: u32) -> f64 {
    let (w, h) = (64.0, 48.0);
    let tan = (20.0f64).to_radians().tan();
    // Looking along −y with z up: right is −x.
    let sx = (2.0 * (x as f64 + 0.5) / w - 1.0) * tan * (w / h);
    let sy = (1.0 - 2.0 * (y as f64 + 0.5) / h) * tan;
    let d = [-sx, -1.0, sy];
    let eye = [3.0, 1.0, 1.5];
    // Through the window (the wall y = 0 is 1 m ahead; the direction's y is −1).
    let (wx, wz) = (eye[0] + d[0], eye[2] + d[2]);
    assert!(
        (0.1..=5.9).contains(&wx) && (0.1..=2.9).contains(&wz),
        "pixel ({x}, {y}) does not look through the window"
    );
    let buildings = [
        ([-40.0, -30.0, 0.0], [-0.4, -20.0, 40.0], 400.0),
        ([4.0, -12.0, 0.0], [40.0, -5.0, 1.2], 2.4),
    ];
    let mut best = (f64::INFINITY, 0.0);
    for (lo, hi, l) in buildings {
        if let Some(t) = box_entry(eye, d, lo, hi) {
            if t < best.0 {
                best = (t, l);
            }
        }
    }
    // The buildings stand on the ground (z ≥ 0), so one that is hit is hit before the
    // ray reaches the ground.
    if best.0.is_finite() {
        best.1
    } else if d[2] < 0.0 {
        0.16 * 1000.0
    } else {
        1000.0
    }
}

/// `skylight render --exposure 800`: every pixel of the PNG (away from the edges between
/// sky, ground and buildings) is the sRGB encoding of its luminance / 800.
#[test]
fn rendered_png_pixels_are_srgb_of_luminance_over_white() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("tonemap-png");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("window-view.toml");
    std::fs::write(&scene, window_view()).unwrap();
    let png = dir.join("out.png");
    skylight_ok(&[
        OsStr::new("render"),
        scene.as_os_str(),
        OsStr::new("-o"),
        png.as_os_str(),
        OsStr::new("--backend"),
        OsStr::new("cpu"),
        OsStr::new("--exposure"),
        OsStr::new("800"),
    ]);
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (64, 48));
    let lum: Vec<Vec<f64>> = (0..48)
        .map(|y| (0..64).map(|x| window_view_luminance(x, y)).collect())
        .collect();
    // Luminance → expected byte, written out: sky 1000/800 clamps to 255; the tall
    // building 0.5 → 188; the ground 0.2 → 124; the low building 0.003 → 10 (linear
    // segment).
    const EXPECTED: [(f64, u8); 4] = [(1000.0, 255), (400.0, 188), (160.0, 124), (2.4, 10)];
    let expected_byte = |l: f64| -> u8 { EXPECTED.iter().find(|e| e.0 == l).unwrap().1 };
    let mut counts = std::collections::BTreeMap::new();
    for y in 0..48usize {
        for x in 0..64usize {
            let l = lum[y][x];
            // Skip pixels next to an edge between two sources: there the f64 ray of the
            // renderer and this one may fall on either side.
            let uniform = (y.saturating_sub(1)..(y + 2).min(48))
                .all(|yy| (x.saturating_sub(1)..(x + 2).min(64)).all(|xx| lum[yy][xx] == l));
            if !uniform {
                continue;
            }
            let want = expected_byte(l);
            assert_eq!(
                want,
                srgb_reference(l / 800.0).0,
                "table vs standard at {l}"
            );
            let px = img.get_pixel(x as u32, y as u32).0;
            assert_eq!(
                px,
                [want; 3],
                "pixel ({x}, {y}) showing {l} cd/m²: expected sRGB({}) = {want}",
                l / 800.0
            );
            *counts.entry(want).or_insert(0usize) += 1;
        }
    }
    // Every source is in view over a good area.
    for b in [255u8, 188, 124, 10] {
        assert!(
            counts.get(&b).copied().unwrap_or(0) >= 20,
            "too few pixels of value {b}: {counts:?}"
        );
    }
}
