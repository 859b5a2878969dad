//! Rendering: GPU frames against the CPU f64 frames pixel by pixel on every scene, and
//! smoke tests of the images (size, finite values, shadows dark, sky brightest).

mod gpu_support;

use skylight::classify::classify;
use skylight::render::{render_cpu, Frame, GpuRenderer, PixelKind};
use skylight::scene::{load, Scene};
use std::path::{Path, PathBuf};

fn scenes() -> Vec<(String, Scene)> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().map(|e| e == "toml").unwrap_or(false) {
            let mut scene = load(&path).unwrap();
            // Small frames keep the f64 reference quick; the kernels are the same.
            if let Some(c) = &mut scene.camera {
                c.width = 160;
                c.height = 120;
            }
            out.push((
                path.file_stem().unwrap().to_string_lossy().into_owned(),
                scene,
            ));
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

fn is_surface(k: PixelKind) -> bool {
    matches!(k, PixelKind::Room | PixelKind::Object)
}

fn failure_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("failures");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes actual / expected / |difference| images of the illuminance for inspection.
fn write_failure_images(name: &str, gpu: &Frame, cpu: &Frame) {
    let d = failure_dir();
    let e = |f: &Frame| skylight::render::tonemap::illuminance(f);
    let (g, c) = (e(gpu), e(cpu));
    let max = c.iter().cloned().fold(1e-9, f64::max);
    let grey = |v: &[f64], scale: f64| -> Vec<u8> {
        v.iter()
            .flat_map(|x| {
                let b = ((x / scale).clamp(0.0, 1.0) * 255.0) as u8;
                [b, b, b]
            })
            .collect()
    };
    let diff: Vec<f64> = g.iter().zip(&c).map(|(a, b)| (a - b).abs()).collect();
    let dmax = diff.iter().cloned().fold(1e-12, f64::max);
    for (suffix, img) in [
        ("actual", grey(&g, max)),
        ("expected", grey(&c, max)),
        ("difference", grey(&diff, dmax)),
    ] {
        let path = d.join(format!("{name}-{suffix}.png"));
        skylight::render::tonemap::write_png(&path, gpu.width, gpu.height, &img).unwrap();
    }
    eprintln!("wrote failure images to {}", d.display());
}

struct PixelComparison {
    max_rel: f64,
    rms_rel: f64,
    compared: usize,
    kind_mismatch: usize,
}

/// Relative error of the direct illuminance where the CPU value exceeds 1 lx; pixels
/// where the two visibility passes disagree (a silhouette hit in f32 but not in f64)
/// are counted, not compared.
fn compare_frames(gpu: &Frame, cpu: &Frame) -> PixelComparison {
    let mut max_rel: f64 = 0.0;
    let mut sum2 = 0.0;
    let mut compared = 0;
    let mut kind_mismatch = 0;
    for (g, c) in gpu.pixels.iter().zip(&cpu.pixels) {
        if g.kind != c.kind || (is_surface(g.kind) && g.face != c.face) {
            kind_mismatch += 1;
            continue;
        }
        if !is_surface(g.kind) {
            continue;
        }
        let (eg, ec) = (g.direct.total(), c.direct.total());
        if ec > 1.0 {
            let rel = (eg - ec).abs() / ec;
            max_rel = max_rel.max(rel);
            sum2 += rel * rel;
            compared += 1;
        }
    }
    PixelComparison {
        max_rel,
        rms_rel: (sum2 / compared.max(1) as f64).sqrt(),
        compared,
        kind_mismatch,
    }
}

/// Pixels sit on surfaces found by an f32 ray cast versus an f64 one, so they differ by
/// ~1e-6 m; where E changes steeply (penumbra edges) that moves E by more than the point
/// comparison's 1e-4, hence the looser bound here.
const PIXEL_TOLERANCE: f64 = 2e-3;

#[test]
fn gpu_frames_match_cpu_frames() {
    let Some(ctx) = gpu_support::gpu_or_skip("gpu_frames_match_cpu_frames") else {
        return;
    };
    let renderer = GpuRenderer::new(&ctx);
    let mut failures = Vec::new();
    for (name, scene) in scenes() {
        let c = classify(&scene);
        let gpu = renderer.render(&scene, &c, None).unwrap();
        let cpu = render_cpu(&scene, &c, || {}).unwrap();
        let r = compare_frames(&gpu, &cpu);
        eprintln!(
            "{name}: {} pixels compared, max rel {:.3e}, rms rel {:.3e}, {} visibility mismatches, {} overflowed",
            r.compared, r.max_rel, r.rms_rel, r.kind_mismatch, gpu.stats.overflowed
        );
        let total = gpu.pixels.len();
        if r.max_rel > PIXEL_TOLERANCE || r.rms_rel > 1e-4 || r.kind_mismatch * 1000 > total {
            write_failure_images(&name, &gpu, &cpu);
            failures.push(name);
        }
    }
    assert!(
        failures.is_empty(),
        "GPU frames differ from the CPU frames: {failures:?}"
    );
}

/// The frame comparison can fail: a GPU frame rendered with 1 % more sky luminance must
/// be reported.
#[test]
fn frame_comparison_detects_a_perturbation() {
    let Some(ctx) = gpu_support::gpu_or_skip("frame_comparison_detects_a_perturbation") else {
        return;
    };
    let (_, scene) = scenes().into_iter().find(|s| s.0 == "simple-room").unwrap();
    let c = classify(&scene);
    let mut brighter = scene.clone();
    brighter.sky.luminance *= 1.01;
    let gpu = GpuRenderer::new(&ctx).render(&brighter, &c, None).unwrap();
    let cpu = render_cpu(&scene, &c, || {}).unwrap();
    let r = compare_frames(&gpu, &cpu);
    assert!(
        r.max_rel > PIXEL_TOLERANCE && r.rms_rel > 1e-4,
        "perturbation missed: {:.3e}",
        r.max_rel
    );
}

#[test]
fn cpu_render_smoke() {
    for (name, scene) in scenes() {
        let c = classify(&scene);
        let f = render_cpu(&scene, &c, || {}).unwrap();
        let cam = scene.camera.unwrap();
        assert_eq!((f.width, f.height), (cam.width, cam.height));
        assert_eq!(f.pixels.len(), (cam.width * cam.height) as usize);
        for p in &f.pixels {
            assert!(
                p.luminance.is_finite() && p.luminance >= 0.0,
                "{name}: bad luminance {p:?}"
            );
            assert!(
                p.direct.total().is_finite() && p.direct.total() >= 0.0,
                "{name}: bad E {p:?}"
            );
        }
        // Sky through the window is the brightest thing in view.
        let max_window = f
            .pixels
            .iter()
            .filter(|p| p.kind == PixelKind::Window)
            .map(|p| p.luminance)
            .fold(0.0, f64::max);
        let max_surface = f
            .pixels
            .iter()
            .filter(|p| is_surface(p.kind))
            .map(|p| p.luminance)
            .fold(0.0, f64::max);
        if max_window > 0.0 {
            assert!(
                max_window > max_surface,
                "{name}: window {max_window} not brighter than surfaces {max_surface}"
            );
        }
        // The tone-mapped image has the frame's size.
        let rgb = skylight::render::tonemap::tonemap(&f, skylight::render::tonemap::Exposure::Auto);
        assert_eq!(rgb.len(), f.pixels.len() * 3);
    }
}

/// A region in a desk's umbra (the floor right under the middle of a desk top) is dark:
/// exactly zero direct light.
#[test]
fn umbra_under_a_desk_is_dark() {
    let text = r#"
[sky]
luminance = 1000
[room]
box = { min = [0, 0, 0], max = [6, 4, 3] }
reflectance = 0.5
[[window]]
polygon = [[2, 0, 0.9], [4, 0, 0.9], [4, 0, 2.4], [2, 0, 2.4]]
[[object]]
name = "desk"
box = { min = [1, 0, 0.7], max = [5, 3.5, 0.75] }
reflectance = 0.4
[camera]
eye = [3, 2, 0.3]
look_at = [3, 2.01, 0]
up = [0, 1, 0]
fov_deg = 40
width = 64
height = 48
"#;
    let scene = skylight::scene::parse_str(text, Path::new("umbra.toml")).unwrap();
    let f = render_cpu(&scene, &classify(&scene), || {}).unwrap();
    let centre = &f.pixels[(24 * 64 + 32) as usize];
    assert_eq!(centre.kind, PixelKind::Room);
    assert_eq!(
        centre.direct.total(),
        0.0,
        "floor under the desk centre should be in umbra"
    );
}

/// Large images are rendered in bands of rows (to stay inside the device's buffer
/// limits): banding must not change a single pixel.
#[test]
fn banded_rendering_matches_one_band() {
    let Some(ctx) = gpu_support::gpu_or_skip("banded_rendering_matches_one_band") else {
        return;
    };
    let (_, scene) = scenes()
        .into_iter()
        .find(|s| s.0 == "computer-room")
        .unwrap();
    let c = classify(&scene);
    let mut renderer = GpuRenderer::new(&ctx);
    let whole = renderer.render(&scene, &c, None).unwrap();
    renderer.max_band_rows = Some(7);
    let banded = renderer.render(&scene, &c, None).unwrap();
    assert_eq!(whole.pixels.len(), banded.pixels.len());
    for (i, (a, b)) in whole.pixels.iter().zip(&banded.pixels).enumerate() {
        assert_eq!(
            a, b,
            "pixel {i} differs between one band and bands of 7 rows"
        );
    }
}

/// `render --df`: every tinted surface pixel and every legend box uses the colour of its
/// band, in order (read back from the written PNG).
#[test]
fn df_legend_colours_match_the_image_bands() {
    use skylight::render::df::{
        band_color, band_of, overlay_bands, with_legend, DEFAULT_BANDS, LEGEND_HEIGHT,
    };
    let (_, scene) = scenes()
        .into_iter()
        .find(|s| s.0 == "computer-room")
        .unwrap();
    let f = render_cpu(&scene, &classify(&scene), || {}).unwrap();
    let e_h = scene.sky.horizontal_illuminance();
    // Tint a black image so that a tinted pixel is exactly half the band colour.
    let mut rgb = vec![0u8; f.pixels.len() * 3];
    overlay_bands(&f, &mut rgb, e_h, DEFAULT_BANDS);
    let (img, h) = with_legend(&rgb, f.width, f.height, DEFAULT_BANDS);
    assert_eq!(h, f.height + LEGEND_HEIGHT);
    let path = failure_dir().join("df-legend-check.png");
    skylight::render::tonemap::write_png(&path, f.width, h, &img).unwrap();
    let back = image::open(&path).unwrap().to_rgb8();
    let n = DEFAULT_BANDS.len();
    let mut checked = 0;
    for (i, p) in f.pixels.iter().enumerate() {
        if !is_surface(p.kind) {
            continue;
        }
        let df = 100.0 * p.direct.total() / e_h;
        let px = back.get_pixel(i as u32 % f.width, i as u32 / f.width).0;
        let expected = match band_of(df, DEFAULT_BANDS) {
            Some(k) => band_color(k, n).map(|c| c / 2),
            None => [0, 0, 0],
        };
        // Band boundaries are drawn darker (a quarter); everything else is the band colour.
        let boundary = expected.map(|c| c / 4);
        assert!(
            px == expected || px == boundary,
            "pixel {i}: {px:?}, band colour {expected:?}"
        );
        checked += 1;
    }
    assert!(checked > 1000);
    // The legend: box k's centre has band k's colour, boxes left to right.
    let y = f.height + 6 + 7;
    let mut seen = Vec::new();
    for x in 0..f.width {
        let c = back.get_pixel(x, y).0;
        if (0..n).any(|k| band_color(k, n) == c) && seen.last() != Some(&c) {
            seen.push(c);
        }
    }
    let expected: Vec<[u8; 3]> = (0..n).map(|k| band_color(k, n)).collect();
    assert_eq!(
        seen, expected,
        "legend boxes are not the band colours in order"
    );
}
