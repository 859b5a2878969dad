//! GPU (f32 WGSL kernel) against the CPU f64 reference on every scene in `scenes/` and on
//! random points, with a self-check that the comparison can fail.

use crate::common::{gpu_allowed, rng, Rng};
use crate::gpu_support;

use glam::DVec3;
use skylight::direct::{direct_illuminance, DirectScene};
use skylight::gpu::GpuEvaluator;
use skylight::scene::{load, Scene};
use std::path::Path;

/// Random points on the room's faces (normal into the room) and inside it (random normals).
fn random_points(scene: &Scene, count: usize, seed: u64) -> Vec<(DVec3, DVec3)> {
    let mut rng = rng(seed);
    let (lo, hi) = scene.room.solid.bounds();
    let mut out = Vec::new();
    while out.len() < count {
        let p = lo + (hi - lo) * DVec3::new(rng.gen::<f64>(), rng.gen::<f64>(), rng.gen::<f64>());
        if scene.room.solid.plane_distance(p) > -1e-3 {
            continue;
        }
        if scene
            .objects
            .iter()
            .any(|o| !o.solid.flat && o.solid.plane_distance(p) < 1e-3)
        {
            continue;
        }
        let k = out.len() % 3;
        let n = if k == 0 {
            DVec3::Z
        } else {
            let v = DVec3::new(
                rng.gen::<f64>() - 0.5,
                rng.gen::<f64>() - 0.5,
                rng.gen::<f64>() - 0.5,
            );
            if v.length() < 1e-3 {
                DVec3::X
            } else {
                v.normalize()
            }
        };
        let p = if k == 0 {
            DVec3::new(p.x, p.y, lo.z)
        } else {
            p
        };
        out.push((p, n));
    }
    out
}

struct Comparison {
    max_rel: f64,
    rms_rel: f64,
    max_abs_dark: f64,
    worst: Vec<(f64, DVec3, DVec3, f64, f64)>,
    compared: usize,
    /// Samples beyond the accuracy contract (unflagged ones only are compared).
    violations: usize,
}

/// Relative error where E > 1 lx, the largest absolute error where E ≤ 1 lx, and how
/// many samples miss the contract; samples in `flagged` (recomputed in f64, so equal to
/// the reference by construction) are left out: they say nothing about the kernel.
fn compare(
    gpu: &[f64],
    cpu: &[f64],
    pts: &[(DVec3, DVec3)],
    flagged: &[usize],
    e_h: f64,
) -> Comparison {
    let mut errs: Vec<(f64, DVec3, DVec3, f64, f64)> = Vec::new();
    let mut max_abs_dark: f64 = 0.0;
    let mut violations = 0;
    for i in 0..gpu.len() {
        if flagged.binary_search(&i).is_ok() {
            continue;
        }
        violations += ((gpu[i] - cpu[i]).abs() > gpu_allowed(cpu[i], e_h)) as usize;
        if cpu[i] <= 1.0 {
            max_abs_dark = max_abs_dark.max((gpu[i] - cpu[i]).abs());
            continue;
        }
        errs.push((
            (gpu[i] - cpu[i]).abs() / cpu[i],
            pts[i].0,
            pts[i].1,
            gpu[i],
            cpu[i],
        ));
    }
    let rms = (errs.iter().map(|e| e.0 * e.0).sum::<f64>() / errs.len().max(1) as f64).sqrt();
    errs.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
    Comparison {
        max_rel: errs.first().map(|e| e.0).unwrap_or(0.0),
        rms_rel: rms,
        compared: errs.len(),
        max_abs_dark,
        worst: errs.into_iter().take(5).collect(),
        violations,
    }
}

/// The absolute error allowed where E ≤ 1 lx: there E is a small difference of boundary
/// terms of size up to E_h/π·2π (a window cut by P's horizon into a sliver), each carrying
/// f32 rounding of about 2 ulp (1.2e-7 relative), so the floor is a few times
/// 6e-8 × E_h — 1e-7 × E_h, i.e. 3.1e-4 lx under a 1000 cd/m² uniform sky.
fn dark_floor(scene: &Scene) -> f64 {
    1e-7 * scene.sky.horizontal_illuminance()
}

/// The largest fraction of random points (on faces and inside, random normals) each scene
/// may send to the f64 fallback: the kernel flags what its error estimate cannot vouch
/// for, and a flag for every sample would pass any comparison. About 1.5 × what was
/// measured on lavapipe (docs/numerics.md, "What is flagged"): random normals make many
/// grazing, dim samples whose edge terms cancel, and 2–5 % of the samples really are beyond
/// the contract in f32.
///
/// `office.toml` (thick walls, a street mesh, reflectance exteriors: 56 exterior pieces,
/// each a flat polygon with its own cone) measured 0.77 on lavapipe, nearly all for the
/// kernel's loop budget (lavapipe's 65 535 iterations per SIMD group): correct, since each
/// flagged sample is recomputed in f64, but the GPU does little of that scene's work until
/// the kernel can split a sample's work across dispatches (issue 12).
///
/// `attic.toml` (a ceiling in six planes: five attic blocks, occluders of nearly every
/// sample, with reveals and a reflectance terrace: 18 exterior pieces) measured 0.32, 0.26
/// of it for the loop budget (issue 12 again).
///
/// `clerestory.toml` (a stepped ceiling: one attic block, the facade seen through the
/// clerestory, 18 exterior pieces: three windows' reveals and a reflectance block)
/// measured 0.154, for the loop budget (issue 12).
fn max_flagged_fraction(scene: &str) -> f64 {
    match scene {
        "computer-room.toml" => 0.30,
        "office.toml" => 0.85,
        "attic.toml" => 0.40,
        "clerestory.toml" => 0.25,
        _ => 0.10,
    }
}

/// Random points per scene: 3 000; 18 000 in `office.toml`, where most are flagged, so
/// that thousands are still compared on the GPU side.
fn point_count(scene: &str) -> usize {
    if scene == "office.toml" {
        18_000
    } else {
        3000
    }
}

fn report(name: &str, c: &Comparison) {
    eprintln!(
        "{name}: {} samples with E > 1 lx, max rel {:.3e}, rms rel {:.3e}; darker samples: max abs {:.3e} lx",
        c.compared, c.max_rel, c.rms_rel, c.max_abs_dark
    );
    for (e, p, n, g, r) in &c.worst {
        eprintln!("   worst: rel {e:.3e} at p={p:?} n={n:?}: gpu {g:.6} cpu {r:.6}");
    }
}

const TOLERANCE: f64 = 1e-4;

fn scenes() -> Vec<(String, Scene)> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().map(|e| e == "toml").unwrap_or(false) {
            out.push((
                path.file_name().unwrap().to_string_lossy().into_owned(),
                load(&path).unwrap(),
            ));
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// Total direct illuminance at `pts` from the GPU path (flagged samples recomputed in f64)
/// and from the f64 reference with every object, with the GPU's statistics.
fn gpu_and_cpu(
    ctx: &skylight::gpu::GpuContext,
    scene: &Scene,
    pts: &[(DVec3, DVec3)],
) -> (Vec<f64>, Vec<f64>, skylight::gpu::GpuStats) {
    let eval = GpuEvaluator::new(ctx, scene);
    let (gpu, stats) = eval.evaluate_points(pts).unwrap();
    let ds = DirectScene::new(scene);
    let cpu: Vec<f64> = pts
        .iter()
        .map(|(p, n)| direct_illuminance(&ds, *p, *n).total())
        .collect();
    (gpu.iter().map(|b| b.total()).collect(), cpu, stats)
}

#[test]
fn gpu_matches_cpu_on_random_points_of_every_scene() {
    let Some(ctx) = gpu_support::gpu_or_skip("gpu_matches_cpu_on_random_points_of_every_scene")
    else {
        return;
    };
    let mut failures = Vec::new();
    for (name, scene) in scenes() {
        let pts = random_points(&scene, point_count(&name), 0x5eed_1234);
        let (gpu, cpu, stats) = gpu_and_cpu(&ctx, &scene, &pts);
        let e_h = scene.sky.horizontal_illuminance();
        let c = compare(&gpu, &cpu, &pts, &stats.flagged, e_h);
        report(&name, &c);
        let fraction = stats.overflowed as f64 / pts.len() as f64;
        eprintln!(
            "   {} samples ({:.2} %) flagged and recomputed on the CPU: {}",
            stats.overflowed,
            100.0 * fraction,
            stats.flags
        );
        if fraction > max_flagged_fraction(&name) {
            failures.push(format!(
                "{name}: {:.2} % of the samples flagged (at most {:.0} %)",
                100.0 * fraction,
                100.0 * max_flagged_fraction(&name)
            ));
        }
        if c.violations > 0 {
            failures.push(format!(
                "{name}: {} unflagged samples beyond the accuracy contract",
                c.violations
            ));
        }
        if c.max_rel > TOLERANCE {
            failures.push(format!("{name}: max rel {:.3e}", c.max_rel));
        }
        if c.max_abs_dark > dark_floor(&scene) {
            failures.push(format!(
                "{name}: max abs {:.3e} lx where E ≤ 1 lx (floor {:.3e})",
                c.max_abs_dark,
                dark_floor(&scene)
            ));
        }
        assert!(c.compared > 1000, "{name}: too few samples with E > 1 lx");
    }
    assert!(
        failures.is_empty(),
        "GPU differs from CPU beyond {TOLERANCE}: {failures:?}"
    );
}

/// The comparison must be able to fail: perturb one input (the sky luminance seen by the
/// GPU by 0.1 %) and the same check must report an error above the tolerance.
#[test]
fn comparison_detects_a_perturbed_input() {
    let Some(ctx) = gpu_support::gpu_or_skip("comparison_detects_a_perturbed_input") else {
        return;
    };
    let (_, scene) = scenes().into_iter().next().unwrap();
    let pts = random_points(&scene, 500, 99);
    let mut eval = GpuEvaluator::new(&ctx, &scene);
    eval.packed.params.sky_luminance *= 1.001;
    let (gpu, _) = eval.evaluate_points(&pts).unwrap();
    let ds = DirectScene::new(&scene);
    let cpu: Vec<f64> = pts
        .iter()
        .map(|(p, n)| direct_illuminance(&ds, *p, *n).total())
        .collect();
    let gpu: Vec<f64> = gpu.iter().map(|b| b.total()).collect();
    let c = compare(&gpu, &cpu, &pts, &[], scene.sky.horizontal_illuminance());
    report("perturbed", &c);
    assert!(
        c.max_rel > TOLERANCE,
        "a 0.1 % perturbation went unnoticed: max rel {:.3e}",
        c.max_rel
    );
}

/// Point sets larger than the device's buffers allow are evaluated in batches: batching
/// must not change a single value.
#[test]
fn batched_points_match_one_batch() {
    let Some(ctx) = gpu_support::gpu_or_skip("batched_points_match_one_batch") else {
        return;
    };
    let (_, scene) = scenes()
        .into_iter()
        .find(|s| s.0 == "computer-room.toml")
        .unwrap();
    let pts = random_points(&scene, 1000, 4242);
    let mut eval = GpuEvaluator::new(&ctx, &scene);
    let (whole, _) = eval.evaluate_points(&pts).unwrap();
    eval.max_batch = Some(97);
    let (batched, _) = eval.evaluate_points(&pts).unwrap();
    assert_eq!(whole, batched);
}

/// A plain, well-conditioned configuration — the work plane of a simple room, away from
/// the walls — must not send a single sample to the fallback: the flags are for
/// ill-conditioned samples, not a way around the comparison.
#[test]
fn a_plain_work_plane_flags_nothing() {
    let Some(ctx) = gpu_support::gpu_or_skip("a_plain_work_plane_flags_nothing") else {
        return;
    };
    for name in ["simple-room.toml", "desks.toml"] {
        let (_, scene) = scenes().into_iter().find(|s| s.0 == name).unwrap();
        let (lo, hi) = scene.room.solid.bounds();
        let mut pts = Vec::new();
        for i in 0..24 {
            for j in 0..16 {
                let x = lo.x + 0.5 + (hi.x - lo.x - 1.0) * (i as f64 + 0.5) / 24.0;
                let y = lo.y + 0.5 + (hi.y - lo.y - 1.0) * (j as f64 + 0.5) / 16.0;
                pts.push((DVec3::new(x, y, 0.85), DVec3::Z));
            }
        }
        let (gpu, cpu, stats) = gpu_and_cpu(&ctx, &scene, &pts);
        let c = compare(&gpu, &cpu, &pts, &[], scene.sky.horizontal_illuminance());
        report(name, &c);
        assert_eq!(stats.overflowed, 0, "{name}: flagged {}", stats.flags);
        assert_eq!(c.violations, 0, "{name}: samples beyond the contract");
    }
}

/// The flags on rendered frames (what `render` sends to the CPU): a small fraction per
/// scene, counted by reason.
#[test]
fn rendered_frames_flag_little() {
    let Some(ctx) = gpu_support::gpu_or_skip("rendered_frames_flag_little") else {
        return;
    };
    for (name, mut scene) in scenes() {
        let Some(cam) = scene.camera.as_mut() else {
            continue;
        };
        cam.width = 160;
        cam.height = 160;
        let c = skylight::classify::classify(&scene);
        let frame = skylight::render::render_gpu(&ctx, &scene, &c).unwrap();
        let fraction = frame.stats.overflowed as f64 / frame.pixels.len() as f64;
        eprintln!(
            "{name}: {:.2} % of the pixels flagged: {}",
            100.0 * fraction,
            frame.stats.flags
        );
        // office.toml: 0.39 measured for the L-shaped office (0.26 for the box office it
        // was before its plan got a notch, whose block is one more occluder of every
        // sample), for the loop budget (see max_flagged_fraction).
        // attic.toml: 0.103 measured (its five attic blocks occlude nearly every sample;
        // 0.021 with a terrace of given luminance, one solid, instead of six reflectance
        // pieces).
        // clerestory.toml: 0.343 measured, 0.338 of it for the loop budget (its
        // reflectance pieces, as the office's).
        let most = match name.as_str() {
            "office.toml" => 0.45,
            "attic.toml" => 0.13,
            "clerestory.toml" => 0.45,
            _ => 0.02,
        };
        assert!(
            fraction <= most,
            "{name}: {:.2} % of the pixels flagged ({})",
            100.0 * fraction,
            frame.stats.flags
        );
    }
}
