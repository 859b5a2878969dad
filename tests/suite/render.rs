//! Rendering: GPU frames against the CPU f64 frames pixel by pixel on every scene, and
//! smoke tests of the images (size, finite values, shadows dark, sky brightest).

use crate::common;
use crate::common::{rect, RoomToml};
use crate::gpu_support;
use glam::DVec3;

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

/// The CPU side of the GPU comparison, sharing nothing with the GPU side's
/// classification: f64 primary visibility, then at every surface pixel the direct
/// illuminance with *every* interior and exterior object
/// ([`skylight::direct::direct_illuminance`], the `points` path), not the face lists.
fn cpu_frame_with_all_objects(scene: &Scene) -> Frame {
    use rayon::prelude::*;
    use skylight::direct::{direct_illuminance, DirectScene};
    use skylight::render::{
        gbuffer::{trace_primary, ObjectBvh},
        CameraFrame, Pixel,
    };
    let cam = scene.camera.unwrap();
    let ds = DirectScene::new(scene);
    let cf = CameraFrame::new(&cam);
    let bvh = ObjectBvh::new(&ds);
    let pixels: Vec<Pixel> = (0..cam.width * cam.height)
        .into_par_iter()
        .map(|i| {
            let hit = trace_primary(&ds, &bvh, &cam, &cf, i % cam.width, i / cam.width);
            let mut px = Pixel {
                kind: hit.kind,
                face: hit.face,
                luminance: hit.luminance,
                position: hit.p,
                normal: hit.n,
                ..Default::default()
            };
            if is_surface(hit.kind) {
                px.direct = direct_illuminance(&ds, hit.p, hit.n);
            }
            px
        })
        .collect();
    Frame {
        width: cam.width,
        height: cam.height,
        pixels,
        stats: Default::default(),
    }
}

/// The unit direction of the camera ray through the centre of pixel (x, y), written out
/// from the camera's definition (vertical field of view, row 0 at the top).
fn pixel_direction(cam: &skylight::scene::Camera, x: u32, y: u32) -> glam::DVec3 {
    let f = (cam.look_at - cam.eye).normalize();
    let r = f.cross(cam.up).normalize();
    let u = r.cross(f);
    let t = (0.5 * cam.fov_deg.to_radians()).tan();
    let (w, h) = (cam.width as f64, cam.height as f64);
    let sx = (2.0 * (x as f64 + 0.5) / w - 1.0) * t * w / h;
    let sy = (1.0 - 2.0 * (y as f64 + 0.5) / h) * t;
    (f + r * sx + u * sy).normalize()
}

/// Window pixels: the luminance seen (sky, ground or exterior object, × transmittance)
/// against the independent ray caster of `tests/common/brute.rs` along the pixel's
/// direction.
struct WindowComparison {
    compared: usize,
    max_rel: f64,
    /// Pixels whose luminance differs by more than [`WINDOW_TOLERANCE`].
    mismatched: usize,
}

/// The GPU computes the window luminance in f32 from an f32 ray direction: the sky term
/// Lz (1 + 2 d_z) / 3 and the products with the transmittance carry a relative error of
/// a few f32 ulps (~3e-7); 1e-5 leaves a 30-fold margin. A pixel whose ray passes within
/// ~1e-6 rad of an edge between sources (horizon, an exterior silhouette, the window's
/// border) may see a different source in f32: such pixels are counted, and allowed as
/// rarely as visibility mismatches (one in a thousand pixels).
const WINDOW_TOLERANCE: f64 = 1e-5;

fn compare_window_pixels(
    scene: &Scene,
    brute: &common::BruteScene,
    frame: &Frame,
) -> WindowComparison {
    let cam = scene.camera.unwrap();
    let mut out = WindowComparison {
        compared: 0,
        max_rel: 0.0,
        mismatched: 0,
    };
    for (i, p) in frame.pixels.iter().enumerate() {
        if p.kind != PixelKind::Window {
            continue;
        }
        let i = i as u32;
        let d = pixel_direction(&cam, i % cam.width, i / cam.width);
        let (_, want) = brute.radiance(cam.eye, d);
        let rel = (p.luminance - want).abs() / want.abs().max(1e-3);
        out.compared += 1;
        if rel > WINDOW_TOLERANCE {
            out.mismatched += 1;
        } else {
            out.max_rel = out.max_rel.max(rel);
        }
    }
    out
}

/// The brute force for a scene of `scenes/`: its own rays through the room's convex solid
/// and objects, or, under a ceiling in several planes (`attic.toml`, `clerestory.toml`),
/// through the plan's walls and the room's faces inside its hull as triangles (the
/// ceiling's faces, the walls and the steps' faces: a roof light or a clerestory lies in
/// no face of the hull, and the blocks above the ceiling, cut at its plane, are open air
/// beyond it: only rays that meet the room's faces themselves find it), meeting those
/// faces from outside with the scene's facade luminances (the values only).
fn brute_for(scene: &Scene) -> common::BruteScene {
    match &scene.room.plan {
        Some(plan) if !plan.roof.is_empty() => {
            let faces: Vec<Vec<DVec3>> = plan
                .roof
                .iter()
                .cloned()
                .chain(plan.walls.iter().map(|w| first_face(&w.solid)))
                .collect();
            let triangles = faces
                .iter()
                .flat_map(|face| (1..face.len() - 1).map(move |k| [face[0], face[k], face[k + 1]]))
                .collect();
            let brute = common::BruteScene::with_roof(scene, &plan.corners, plan.floor, triangles);
            if scene.facade().is_empty() {
                brute
            } else {
                let outer: Vec<(Vec<DVec3>, f64)> = plan
                    .walls
                    .iter()
                    .map(|w| (first_face(&w.solid), w.luminance))
                    .collect();
                brute.with_outer_surfaces(&outer)
            }
        }
        _ => common::BruteScene::new(scene),
    }
}

/// The first face of `solid` (a flat polygon's own) from its raw vertex and index lists.
fn first_face(solid: &skylight::geometry::ConvexSolid) -> Vec<DVec3> {
    solid.faces[0]
        .vertices
        .iter()
        .map(|&i| solid.vertices[i as usize])
        .collect()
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
    let mut window_pixels = 0;
    for (name, scene) in scenes() {
        let c = classify(&scene);
        let gpu = renderer.render(&scene, &c, None).unwrap();
        let cpu = cpu_frame_with_all_objects(&scene);
        let r = compare_frames(&gpu, &cpu);
        let brute = brute_for(&scene);
        let wg = compare_window_pixels(&scene, &brute, &gpu);
        let wc = compare_window_pixels(&scene, &brute, &cpu);
        eprintln!(
            "{name}: {} pixels compared, max rel {:.3e}, rms rel {:.3e}, {} visibility mismatches, {} overflowed; \
             window pixels: {} (gpu) max rel {:.3e}, {} mismatched; {} (cpu) max rel {:.3e}, {} mismatched",
            r.compared, r.max_rel, r.rms_rel, r.kind_mismatch, gpu.stats.overflowed,
            wg.compared, wg.max_rel, wg.mismatched, wc.compared, wc.max_rel, wc.mismatched
        );
        let total = gpu.pixels.len();
        window_pixels += wg.compared;
        if r.max_rel > PIXEL_TOLERANCE
            || r.rms_rel > 1e-4
            || r.kind_mismatch * 1000 > total
            || wg.mismatched * 1000 > total
            || wc.mismatched * 1000 > total
        {
            write_failure_images(&name, &gpu, &cpu);
            failures.push(name);
        }
    }
    assert!(
        window_pixels > 1000,
        "too few window pixels in view: {window_pixels}"
    );
    assert!(
        failures.is_empty(),
        "GPU frames differ from the CPU frames: {failures:?}"
    );
}

/// An eye near a flat polygon object (an eye on one is refused, `camera_on_flat_object`):
/// in its plane beside its outline the polygon is seen edge-on, i.e. not at all, and just
/// above it the polygon fills the lower half of the view; the GPU and the CPU frames agree
/// pixel for pixel on what is seen in both.
#[test]
fn eye_near_a_flat_polygon_cpu_and_gpu_agree() {
    let Some(ctx) = gpu_support::gpu_or_skip("eye_near_a_flat_polygon_cpu_and_gpu_agree") else {
        return;
    };
    let renderer = GpuRenderer::new(&ctx);
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_scenes/camera_on_flat_object.toml"),
    )
    .unwrap();
    for (eye, sheet_seen) in [("[5.5, 3, 1.6]", false), ("[4, 3, 1.6001]", true)] {
        let text = base
            .replace("eye = [4, 3, 1.6]", &format!("eye = {eye}"))
            .replace(
                "look_at = [3, 0, 1.2]",
                "look_at = [3, 0, 1.6]\nwidth = 96\nheight = 96",
            );
        let scene = common::scene("sheet", &text);
        let c = classify(&scene);
        let gpu = renderer.render(&scene, &c, None).unwrap();
        let cpu = render_cpu(&scene, &c, || {}).unwrap();
        let r = compare_frames(&gpu, &cpu);
        let sheet = scene
            .objects
            .iter()
            .position(|o| o.name == "sheet")
            .unwrap();
        let on_sheet = |f: &Frame| {
            f.pixels
                .iter()
                .filter(|p| {
                    p.kind == PixelKind::Object
                        && c.faces[p.face as usize].owner
                            == skylight::classify::FaceOwner::Object(sheet as u32)
                })
                .count()
        };
        let (seen_gpu, seen_cpu) = (on_sheet(&gpu), on_sheet(&cpu));
        eprintln!(
            "eye {eye}: sheet pixels gpu {seen_gpu}, cpu {seen_cpu}, {} mismatched, max rel {:.2e}",
            r.kind_mismatch, r.max_rel
        );
        assert_eq!(r.kind_mismatch, 0, "eye {eye}");
        assert!(r.max_rel <= PIXEL_TOLERANCE, "eye {eye}: {:.3e}", r.max_rel);
        assert_eq!(seen_gpu, seen_cpu, "eye {eye}");
        if sheet_seen {
            assert!(seen_cpu > 96 * 96 / 4, "eye {eye}: {seen_cpu}");
        } else {
            assert_eq!(seen_cpu, 0, "eye {eye}");
        }
    }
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
    let text = RoomToml::new()
        .reflectance(0.5)
        .window(&rect(1, 0.0, (2.0, 4.0), (0.9, 2.4)))
        .extra(
            r#"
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
"#,
        )
        .toml();
    let scene = skylight::scene::parse_str(&text, Path::new("umbra.toml")).unwrap();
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

/// `overlay_bands` and `with_legend` in process: every tinted surface pixel is half its
/// band's colour (over a black image), and swatch k + 1 of the legend shows band k's
/// colour laid 50 % over the legend's grey ramp (255 at the top, 8 darker per row),
/// swatch 0 the ramp itself (read back from the written PNG).
#[test]
fn df_legend_colours_match_the_image_bands() {
    use skylight::render::df::{
        overlay_bands, with_legend, DfStyle, DEFAULT_BANDS, LEGEND_HEIGHT, RAMP_ROWS, SWATCH_TOP,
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
    let (img, h) = with_legend(&rgb, f.width, f.height, DEFAULT_BANDS, DfStyle::Bands);
    assert_eq!(h, f.height + LEGEND_HEIGHT);
    let path = failure_dir().join("df-legend-check.png");
    skylight::render::tonemap::write_png(&path, f.width, h, &img).unwrap();
    let back = image::open(&path).unwrap().to_rgb8();
    assert_eq!(DEFAULT_BANDS, DEFAULT_THRESHOLDS);
    let mut checked = 0;
    for (i, p) in f.pixels.iter().enumerate() {
        if !is_surface(p.kind) {
            continue;
        }
        let df = 100.0 * (p.direct.total() + p.indirect) / e_h;
        let px = back.get_pixel(i as u32 % f.width, i as u32 / f.width).0;
        let expected = match default_band(df) {
            Some(k) => DEFAULT_BAND_COLOURS[k].map(|c| c / 2),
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
    // The legend: runs of non-background pixels on the ramp's top row are the swatches.
    let top = f.height + SWATCH_TOP;
    let swatches = runs(&back, top, &[[24, 24, 24]]);
    assert_eq!(swatches.len(), DEFAULT_BANDS.len() + 1, "{swatches:?}");
    for r in 0..RAMP_ROWS {
        let g = 255 - 8 * r as u16;
        for (s, (x0, x1)) in swatches.iter().enumerate() {
            let want = match s {
                0 => [g as u8; 3],
                _ => DEFAULT_BAND_COLOURS[s - 1].map(|c| ((c as u16 + g) / 2) as u8),
            };
            for x in *x0..*x1 {
                assert_eq!(
                    back.get_pixel(x, top + r).0,
                    want,
                    "swatch {s}, ramp row {r}"
                );
            }
        }
    }
}

/// The runs [x0, x1) of row `y` whose pixels are none of `skip` (the legend's
/// background, and the key lines' halo).
fn runs(img: &image::RgbImage, y: u32, skip: &[[u8; 3]]) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    let mut start = None;
    for x in 0..=img.width() {
        let inside = x < img.width() && !skip.contains(&img.get_pixel(x, y).0);
        match (inside, start) {
            (true, None) => start = Some(x),
            (false, Some(s)) => {
                out.push((s, x));
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// What `render` wrote for one small computer room (160 × 120, CPU): the plain image, the
/// DF picture (`--hdr-df`), and the image with `--df` (bands) and with `--df contours`,
/// rendered once for the tests below.
struct DfPictures {
    plain: image::RgbImage,
    /// DF percent per pixel (0 off the surfaces), from the Radiance picture × 179.
    df: Vec<f64>,
    bands: image::RgbImage,
    contours: image::RgbImage,
}

fn df_pictures() -> &'static DfPictures {
    static PICTURES: std::sync::OnceLock<DfPictures> = std::sync::OnceLock::new();
    PICTURES.get_or_init(|| {
        let dir = failure_dir().join("df-pictures");
        std::fs::create_dir_all(&dir).unwrap();
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(root.join("scenes/computer-room.toml")).unwrap();
        let text = text
            .replace("\nwidth = 512\n", "\nwidth = 160\n")
            .replace("\nheight = 512\n", "\nheight = 120\n");
        let scene = dir.join("room.toml");
        std::fs::write(&scene, text).unwrap();
        // Arguments ending in a picture extension are files of `dir`.
        let render = |extra: &[&str]| {
            let mut args: Vec<std::ffi::OsString> = vec!["render".into(), scene.clone().into()];
            for a in extra {
                args.push(if a.ends_with(".png") || a.ends_with(".hdr") {
                    dir.join(a).into()
                } else {
                    a.into()
                });
            }
            args.extend(["--backend".into(), "cpu".into()]);
            crate::common::skylight_ok(&args);
        };
        // `--df` alone, last and before another option; `--df STYLE` after the scene.
        render(&["-o", "plain.png", "--hdr-df", "df.hdr"]);
        render(&["--df", "-o", "bands.png"]);
        render(&["-o", "contours.png", "--df", "contours"]);
        let png = |n: &str| image::open(dir.join(n)).unwrap().to_rgb8();
        let hdr = image::open(dir.join("df.hdr")).unwrap().to_rgb32f();
        assert_eq!((hdr.width(), hdr.height()), (160, 120));
        DfPictures {
            plain: png("plain.png"),
            df: hdr.pixels().map(|p| p.0[0] as f64 * 179.0).collect(),
            bands: png("bands.png"),
            contours: png("contours.png"),
        }
    })
}

/// The test's own band of every pixel, or `Err(())` where it cannot be told from the
/// Radiance picture: off the surfaces (DF 0) or within 1.5 % of a threshold (RGBE keeps
/// about 1 % of the value).
fn clear_bands(df: &[f64]) -> Vec<Result<Option<usize>, ()>> {
    df.iter()
        .map(|&d| {
            let near = DEFAULT_THRESHOLDS
                .iter()
                .any(|t| (d - t).abs() <= 0.015 * t);
            if d <= 0.0 || near {
                Err(())
            } else {
                Ok(default_band(d))
            }
        })
        .collect()
}

/// The bands of pixel (x, y) and of its 4-neighbours, when all are clear.
fn neighbourhood(
    band: &[Result<Option<usize>, ()>],
    x: u32,
    y: u32,
    w: u32,
    h: u32,
) -> Option<(Option<usize>, Vec<Option<usize>>)> {
    let at = |x: u32, y: u32| band[(y * w + x) as usize];
    let own = at(x, y).ok()?;
    let mut around = Vec::new();
    for (dx, dy) in [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)] {
        let (nx, ny) = (x as i64 + dx, y as i64 + dy);
        if nx >= 0 && ny >= 0 && nx < w as i64 && ny < h as i64 {
            around.push(at(nx as u32, ny as u32).ok()?);
        }
    }
    Some((own, around))
}

/// `render --df` (bands): every image pixel inside a band (its neighbours in the same
/// band, so not on a drawn boundary) has exactly the colour of the legend's swatch for
/// that band at the row whose grey is the pixel's shading in the plain image. The swatch
/// for below the lowest threshold is that grey itself (ramp rows untinted), and the
/// pixels below the lowest threshold are their plain grey. The legend is read from the PNG:
/// its swatches are the runs of non-background pixels on row `SWATCH_TOP` of the strip
/// below the image, its ramp greys are swatch 0's pixels.
#[test]
fn df_bands_image_pixels_are_the_legends_own_pixels() {
    use skylight::render::df::{LEGEND_HEIGHT, RAMP_ROWS, SWATCH_TOP};
    let p = df_pictures();
    let (w, h) = (p.plain.width(), p.plain.height());
    assert_eq!((p.bands.width(), p.bands.height()), (w, h + LEGEND_HEIGHT));
    let swatches = runs(&p.bands, h + SWATCH_TOP, &[[24, 24, 24]]);
    assert_eq!(swatches.len(), DEFAULT_THRESHOLDS.len() + 1, "{swatches:?}");
    let legend_at = |s: usize, r: u32| {
        let (x0, x1) = swatches[s];
        p.bands.get_pixel((x0 + x1) / 2, h + SWATCH_TOP + r).0
    };
    let ramp: Vec<u8> = (0..RAMP_ROWS)
        .map(|r| {
            let c = legend_at(0, r);
            assert!(
                c[0] == c[1] && c[1] == c[2],
                "swatch 0 is untinted grey: {c:?}"
            );
            c[0]
        })
        .collect();
    let band = clear_bands(&p.df);
    // Per band (index 0: below the lowest threshold): pixels inside it, and matched.
    let mut inside = vec![0usize; DEFAULT_THRESHOLDS.len() + 1];
    let mut matched = vec![0usize; DEFAULT_THRESHOLDS.len() + 1];
    for y in 0..h {
        for x in 0..w {
            let Some((own, around)) = neighbourhood(&band, x, y, w, h) else {
                continue;
            };
            if around.iter().any(|b| *b != own) {
                continue;
            }
            let s = own.map_or(0, |k| k + 1);
            inside[s] += 1;
            let grey = p.plain.get_pixel(x, y).0[0];
            let px = p.bands.get_pixel(x, y).0;
            if s == 0 {
                // Below the lowest threshold: untinted, as swatch 0 is.
                assert_eq!(px, [grey; 3], "pixel ({x}, {y}) below the lowest threshold");
            }
            if let Some(r) = ramp.iter().position(|g| *g == grey) {
                assert_eq!(
                    px,
                    legend_at(s, r as u32),
                    "pixel ({x}, {y}), band swatch {s}, grey {grey}: not the legend's colour"
                );
                matched[s] += 1;
            }
        }
    }
    for s in 1..inside.len() {
        assert!(
            inside[s] < 30 || matched[s] > 0,
            "swatch {s}: {} pixels, none at a ramp grey: {inside:?} {matched:?}",
            inside[s]
        );
    }
    assert!(
        inside.iter().filter(|n| **n >= 30).count() >= 4,
        "too few bands in view: {inside:?}"
    );
    assert!(matched.iter().sum::<usize>() >= 200, "{matched:?}");
}

/// `render --df contours`: a pixel with a 4-neighbour in another band is on a contour
/// line and has the colour of the line key of the highest band among it and its
/// neighbours (the threshold the line crosses); every other pixel of the image — labels
/// and halos included — is grey (R = G = B). The key is read from the PNG: the runs of
/// pixels other than the background and the black halo on row `KEY_LINE_TOP` of the
/// strip below the image, one per threshold, left to right.
#[test]
fn df_contours_are_the_line_keys_colours_on_grey() {
    use skylight::render::df::{KEY_LINE_TOP, LEGEND_HEIGHT};
    let p = df_pictures();
    let (w, h) = (p.plain.width(), p.plain.height());
    let img = &p.contours;
    assert_eq!((img.width(), img.height()), (w, h + LEGEND_HEIGHT));
    let keys: Vec<[u8; 3]> = runs(img, h + KEY_LINE_TOP, &[[24, 24, 24], [0, 0, 0]])
        .into_iter()
        .map(|(x0, x1)| img.get_pixel((x0 + x1) / 2, h + KEY_LINE_TOP).0)
        .collect();
    assert_eq!(keys.len(), DEFAULT_THRESHOLDS.len(), "{keys:?}");
    assert!(
        keys.iter().all(|c| !(c[0] == c[1] && c[1] == c[2])),
        "{keys:?}"
    );
    let band = clear_bands(&p.df);
    let mut lines = vec![0usize; keys.len()];
    let mut grey = 0;
    for y in 0..h {
        for x in 0..w {
            let Some((own, around)) = neighbourhood(&band, x, y, w, h) else {
                continue;
            };
            let px = img.get_pixel(x, y).0;
            if around.iter().any(|b| *b != own) {
                let k = around.iter().fold(own, |m, b| m.max(*b)).unwrap();
                assert_eq!(px, keys[k], "contour pixel ({x}, {y}) of threshold {k}");
                lines[k] += 1;
            } else {
                assert!(
                    px[0] == px[1] && px[1] == px[2],
                    "pixel ({x}, {y}) off the lines: {px:?}"
                );
                grey += 1;
            }
        }
    }
    assert!(lines.iter().filter(|n| **n > 0).count() >= 4, "{lines:?}");
    assert!(grey > 5000, "{grey}");
    // Off the surfaces (the window) the picture is the plain one.
    let differs = (0..w * h)
        .filter(|i| p.df[*i as usize] == 0.0)
        .filter(|i| {
            let (x, y) = (i % w, i / w);
            let c = img.get_pixel(x, y).0;
            c[0] != c[1] || c[1] != c[2]
        })
        .count();
    assert_eq!(differs, 0, "coloured pixels off the surfaces");
}

// ---------------------------------------------------------------------------------------
// The daylight-factor bands written out (not computed with the crate's `band_of` /
// `band_color`): the thresholds of `docs/SCENE_FORMAT.md`'s default scale, the band of a
// DF value (half-open [b_k, b_{k+1}), the last band open above, none below the first
// threshold), and the colour of each band.

/// The default thresholds, percent.
const DEFAULT_THRESHOLDS: &[f64] = &[0.5, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0];

/// The seven default band colours, blue → cyan → green → yellow → orange → red → magenta.
const DEFAULT_BAND_COLOURS: [[u8; 3]; 7] = [
    [40, 70, 230],
    [0, 190, 230],
    [30, 200, 60],
    [235, 225, 30],
    [245, 140, 20],
    [225, 30, 30],
    [220, 40, 220],
];

/// The default band of a DF value, spelt out threshold by threshold.
fn default_band(df: f64) -> Option<usize> {
    if df < 0.5 {
        None
    } else if df < 1.0 {
        Some(0)
    } else if df < 2.0 {
        Some(1)
    } else if df < 3.0 {
        Some(2)
    } else if df < 5.0 {
        Some(3)
    } else if df < 7.0 {
        Some(4)
    } else if df < 10.0 {
        Some(5)
    } else {
        Some(6)
    }
}

#[test]
fn df_bands_and_colours_are_the_documented_ones() {
    use skylight::render::df::{band_color, band_of, DEFAULT_BANDS};
    assert_eq!(DEFAULT_BANDS, DEFAULT_THRESHOLDS);
    let table: &[(f64, Option<usize>)] = &[
        (0.0, None),
        (0.4, None),
        (0.4999, None),
        (0.5, Some(0)),
        (0.99, Some(0)),
        (1.0, Some(1)),
        (1.99, Some(1)),
        (2.0, Some(2)),
        (2.5, Some(2)),
        (3.0, Some(3)),
        (4.99, Some(3)),
        (5.0, Some(4)),
        (6.99, Some(4)),
        (7.0, Some(5)),
        (9.999, Some(5)),
        (10.0, Some(6)),
        (250.0, Some(6)),
    ];
    for &(df, want) in table {
        assert_eq!(band_of(df, DEFAULT_BANDS), want, "band of DF {df}");
        assert_eq!(default_band(df), want, "the test's own table at {df}");
    }
    // Other thresholds: three bands [2, 4), [4, 8), [8, ∞).
    let three = [2.0, 4.0, 8.0];
    for (df, want) in [
        (1.99, None),
        (2.0, Some(0)),
        (3.99, Some(0)),
        (4.0, Some(1)),
        (7.99, Some(1)),
        (8.0, Some(2)),
        (100.0, Some(2)),
    ] {
        assert_eq!(band_of(df, &three), want, "band of DF {df} in {three:?}");
    }
    assert_eq!(band_of(5.0, &[]), None);

    // Colours: the seven default bands are the ramp's seven colours; fewer bands sample
    // it evenly (interpolating, rounded half away from zero).
    for (k, c) in DEFAULT_BAND_COLOURS.iter().enumerate() {
        assert_eq!(band_color(k, 7), *c, "colour of band {k} of 7");
    }
    let sampled: &[(usize, &[[u8; 3]])] = &[
        (1, &[[40, 70, 230]]),
        (2, &[[40, 70, 230], [220, 40, 220]]),
        (3, &[[40, 70, 230], [235, 225, 30], [220, 40, 220]]),
        (
            4,
            &[[40, 70, 230], [30, 200, 60], [245, 140, 20], [220, 40, 220]],
        ),
        (
            5,
            &[
                [40, 70, 230],
                [15, 195, 145],
                [235, 225, 30],
                [235, 85, 25],
                [220, 40, 220],
            ],
        ),
    ];
    for (n, colours) in sampled {
        for (k, c) in colours.iter().enumerate() {
            assert_eq!(band_color(k, *n), *c, "colour of band {k} of {n}");
        }
    }
}

/// `overlay_bands` on a made-up frame: 2 × 2 blocks of surface pixels with given DF (E_h
/// = 100 lx, so DF = E), then a block of window pixels, over a black image. A tinted
/// pixel is half its band's colour; a pixel whose right neighbour is in another band is
/// a quarter of that; below the first threshold and window pixels stay black.
#[test]
fn df_overlay_pixels_are_the_band_colours() {
    use skylight::direct::Breakdown;
    use skylight::render::df::{overlay_bands, DEFAULT_BANDS};
    use skylight::render::Pixel;
    let dfs = [0.4, 0.5, 1.5, 2.0, 4.0, 6.99, 7.0, 10.0, 300.0];
    let blocks = dfs.len() + 1;
    let (w, h) = (2 * blocks, 2);
    let mut pixels = Vec::new();
    for _ in 0..h {
        for x in 0..w {
            let b = x / 2;
            pixels.push(match dfs.get(b) {
                Some(&df) => Pixel {
                    kind: PixelKind::Room,
                    direct: Breakdown {
                        sky: 0.25 * df,
                        ground: 0.25 * df,
                        exterior: 0.5 * df,
                    },
                    ..Default::default()
                },
                None => Pixel {
                    kind: PixelKind::Window,
                    luminance: 1000.0,
                    ..Default::default()
                },
            });
        }
    }
    let frame = Frame {
        width: w as u32,
        height: h as u32,
        pixels,
        stats: Default::default(),
    };
    let mut rgb = vec![0u8; w * h * 3];
    overlay_bands(&frame, &mut rgb, 100.0, DEFAULT_BANDS);
    let px = |x: usize, y: usize| -> [u8; 3] {
        let i = (y * w + x) * 3;
        [rgb[i], rgb[i + 1], rgb[i + 2]]
    };
    // DF → band, written out: 0.4 none, 0.5 → 0, 1.5 → 1, 2 → 2, 4 → 3, 6.99 → 4,
    // 7 → 5, 10 → 6, 300 → 6.
    let bands = [
        None,
        Some(0),
        Some(1),
        Some(2),
        Some(3),
        Some(4),
        Some(5),
        Some(6),
        Some(6),
    ];
    let tint = |b: Option<usize>| b.map_or([0, 0, 0], |k| DEFAULT_BAND_COLOURS[k].map(|c| c / 2));
    for (j, band) in bands.iter().enumerate() {
        let inside = tint(*band);
        assert_eq!(px(2 * j, 0), inside, "DF {}: block {j} top left", dfs[j]);
        assert_eq!(px(2 * j, 1), inside, "DF {}: block {j} bottom left", dfs[j]);
        // The right column borders the next block: a boundary when its band differs
        // (the window block after the last is no surface, so no boundary there).
        let next = bands.get(j + 1).copied();
        let boundary = matches!(next, Some(nb) if nb != *band);
        let right = if boundary {
            inside.map(|c| c / 4)
        } else {
            inside
        };
        assert_eq!(px(2 * j + 1, 0), right, "DF {}: block {j} right", dfs[j]);
        assert_eq!(px(2 * j + 1, 1), right, "DF {}: block {j} right", dfs[j]);
    }
    for x in 2 * dfs.len()..w {
        for y in 0..h {
            assert_eq!(px(x, y), [0, 0, 0], "window pixel ({x}, {y}) tinted");
        }
    }
    // Spot checks in plain numbers: band 0 (DF 0.5) is [20, 35, 115], band 4 (6.99) is
    // [122, 70, 10], the top band (10 and 300) [110, 20, 110].
    assert_eq!(px(2, 0), [20, 35, 115]);
    assert_eq!(px(10, 0), [122, 70, 10]);
    assert_eq!(px(14, 0), [110, 20, 110]);
    assert_eq!(px(16, 0), [110, 20, 110]);
}
