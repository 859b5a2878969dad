//! Property tests on random valid scenes (proptest, fixed seed, a fixed small number of
//! cases, no failure persistence: the same scenes on every run and every machine).
//!
//! A scene is a box room of random size (moved up to 100 m from the origin), one to three
//! windows on distinct faces (walls or ceiling), zero to four box objects inside, zero to
//! two exterior boxes on distinct sides (a building at a distance or an eave against the
//! wall; disjoint by construction, as the validator requires), an optional ground, and a
//! uniform or CIE overcast sky.
//!
//! - GPU (f32 kernel, through `GpuEvaluator::evaluate_points` with its CPU fallback)
//!   against the f64 reference at random points: |E_gpu − E_64| ≤ 1e-4 · max(E_64, 1 lx)
//!   (relative 1e-4 where E > 1 lx, absolute 1e-4 lx below; docs/numerics.md derives why
//!   this holds away from the window-plane band).
//! - f64 against the independent brute-force ray caster (`tests/common/brute.rs`) within
//!   4 standard errors, on a few scenes.

use crate::gpu_support;

use crate::common::*;
use glam::DVec3;
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};
use skylight::direct::{direct_illuminance, DirectScene};
use skylight::gpu::GpuEvaluator;
use skylight::scene::Scene;
use std::cell::Cell;
use std::f64::consts::PI;

/// A window: (face, centre u, centre v, width, height); faces 0 y = 0, 1 y = max,
/// 2 x = 0, 3 x = max, 4 ceiling; the rest as fractions of the face.
type WindowSpec = (usize, f64, f64, f64, f64);
/// An object: (position fractions, size fractions, on the floor).
type ObjectSpec = ((f64, f64, f64), (f64, f64, f64), bool);
/// An exterior: (side 0 −y, 1 +y, 2 −x, 3 +x; eave; along fraction, width fraction,
/// distance or height fraction, depth, height, luminance).
type ExteriorSpec = (usize, bool, f64, f64, f64, f64, f64, f64);

/// A random scene, in fractions that always make a valid scene.
#[derive(Clone, Debug)]
struct Spec {
    /// Room size (x, y, z).
    size: (f64, f64, f64),
    /// Horizontal offset of the whole scene.
    offset: (f64, f64),
    /// Windows on distinct faces.
    windows: Vec<WindowSpec>,
    /// Transmittance of every window.
    transmittance: f64,
    /// Interior boxes.
    objects: Vec<ObjectSpec>,
    /// Exterior boxes on distinct sides.
    exteriors: Vec<ExteriorSpec>,
    /// Ground reflectance, if any.
    ground: Option<f64>,
    /// CIE overcast sky (else uniform).
    cie: bool,
    /// Seed of the sample points.
    seed: u64,
}

fn spec() -> impl Strategy<Value = Spec> {
    let size = (2.0..10.0f64, 2.0..10.0f64, 2.2..4.0f64);
    let offset = (-100.0..100.0f64, -100.0..100.0f64);
    let window = (0.3..0.7f64, 0.3..0.7f64, 0.1..0.5f64, 0.1..0.5f64);
    let windows = (
        proptest::sample::subsequence(vec![0usize, 1, 2, 3, 4], 1..=3),
        proptest::collection::vec(window, 3),
    )
        .prop_map(|(faces, w)| {
            faces
                .into_iter()
                .zip(w)
                .map(|(f, (u, v, a, b))| (f, u, v, a, b))
                .collect::<Vec<_>>()
        });
    let object = (
        (0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64),
        (0.05..0.4f64, 0.05..0.4f64, 0.05..0.5f64),
        any::<bool>(),
    );
    let objects = proptest::collection::vec(object, 0..=4);
    let exterior = (
        any::<bool>(),
        0.0..1.0f64,
        0.1..1.0f64,
        0.0..1.0f64,
        0.3..8.0f64,
        1.0..15.0f64,
        0.0..500.0f64,
    );
    let exteriors = (
        proptest::sample::subsequence(vec![0usize, 1, 2, 3], 0..=2),
        proptest::collection::vec(exterior, 2),
    )
        .prop_map(|(sides, e)| {
            sides
                .into_iter()
                .zip(e)
                .map(|(s, (eave, a, w, d, depth, h, l))| (s, eave, a, w, d, depth, h, l))
                .collect::<Vec<_>>()
        });
    (
        size,
        offset,
        windows,
        0.3..1.0f64,
        objects,
        exteriors,
        proptest::option::of(0.0..0.5f64),
        any::<bool>(),
        any::<u64>(),
    )
        .prop_map(
            |(size, offset, windows, transmittance, objects, exteriors, ground, cie, seed)| Spec {
                size,
                offset,
                windows,
                transmittance,
                objects,
                exteriors,
                ground,
                cie,
                seed,
            },
        )
}

/// The scene file of a spec.
fn spec_toml(s: &Spec) -> String {
    let (lx, ly, lz) = s.size;
    let o = v3(s.offset.0, s.offset.1, 0.0);
    let mut t = format!(
        "[sky]\nmodel = \"{}\"\nluminance = 1000.0\n\n[room]\nbox = {}\nreflectance = 0.5\n",
        if s.cie { "cie-overcast" } else { "uniform" },
        tbox(o, o + v3(lx, ly, lz))
    );
    if let Some(r) = s.ground {
        t += &format!("\n[ground]\nreflectance = {r:?}\n");
    }
    for &(face, u, v, a, b) in &s.windows {
        // Face extents (along, up) and the rectangle in them.
        let (ea, eb) = match face {
            0 | 1 => (lx, lz),
            2 | 3 => (ly, lz),
            _ => (lx, ly),
        };
        let (a0, a1) = ((u - a / 2.0) * ea, (u + a / 2.0) * ea);
        let (b0, b1) = ((v - b / 2.0) * eb, (v + b / 2.0) * eb);
        let poly = match face {
            0 => rect(1, o.y, (o.x + a0, o.x + a1), (b0, b1)),
            1 => rect(1, o.y + ly, (o.x + a0, o.x + a1), (b0, b1)),
            2 => rect(0, o.x, (o.y + a0, o.y + a1), (b0, b1)),
            3 => rect(0, o.x + lx, (o.y + a0, o.y + a1), (b0, b1)),
            _ => rect(2, lz, (o.x + a0, o.x + a1), (o.y + b0, o.y + b1)),
        };
        t += &format!(
            "\n[[window]]\npolygon = {}\ntransmittance = {:?}\n",
            tpoly(&poly),
            s.transmittance
        );
    }
    // Objects 5 cm clear of the walls and the ceiling (on the floor or floating).
    let m = 0.05;
    let mut placed = Placed::default();
    for (i, &((fx, fy, fz), (sx, sy, sz), on_floor)) in s.objects.iter().enumerate() {
        let size = v3(sx * lx, sy * ly, sz * lz);
        let free = v3(lx, ly, lz) - size - v3(2.0 * m, 2.0 * m, m);
        let z0 = if on_floor { 0.0 } else { fz * free.z };
        let min = o + v3(m + fx * free.x, m + fy * free.y, z0);
        // Objects may not share volume: a box overlapping an earlier one is left out.
        if !placed.place(&[min, min + size]) {
            continue;
        }
        t += &format!(
            "\n[[object]]\nname = \"box {i}\"\nbox = {}\nreflectance = 0.4\n",
            tbox(min, min + size)
        );
    }
    // Exteriors: on distinct sides, each within the room's extent along its wall, so they
    // are disjoint.
    for (i, &(side, eave, a, w, d, depth, h, lum)) in s.exteriors.iter().enumerate() {
        let along = if side < 2 { lx } else { ly };
        let (s0, s1) = (a * (1.0 - w) * along, (a * (1.0 - w) + w) * along);
        let (near, far, z0, z1) = if eave {
            // Against the wall, somewhere in its upper part, 15 cm thick.
            let z0 = (0.4 + 0.5 * d) * lz;
            (0.0, depth.min(1.5), z0, z0 + 0.15)
        } else {
            let dist = 0.5 + 15.0 * d;
            (dist, dist + depth, 0.0, h)
        };
        let (min, max) = match side {
            0 => (v3(s0, -far, z0), v3(s1, -near, z1)),
            1 => (v3(s0, ly + near, z0), v3(s1, ly + far, z1)),
            2 => (v3(-far, s0, z0), v3(-near, s1, z1)),
            _ => (v3(lx + near, s0, z0), v3(lx + far, s1, z1)),
        };
        t += &format!(
            "\n[[exterior]]\nname = \"ext {i}\"\nbox = {}\nluminance = {lum:?}\n",
            tbox(o + min, o + max)
        );
    }
    t
}

fn points(sc: &Scene, seed: u64) -> Vec<(DVec3, DVec3)> {
    let bs = BruteScene::new(sc);
    let counts = Counts {
        floor: 4,
        walls: 3,
        ceiling: 2,
        tops: 2,
        interior: 5,
    };
    sample_points(sc, &bs, seed, counts)
        .into_iter()
        .map(|s| (s.p, s.n))
        .collect()
}

/// Relative tolerance of the GPU against f64, and the illuminance below which it is
/// absolute (docs/numerics.md).
const GPU_REL: f64 = 1e-4;
const GPU_FLOOR_LX: f64 = 1.0;

fn config(cases: u32, seed: u64) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        max_shrink_iters: 64,
        ..Config::default()
    }
}

#[test]
fn gpu_matches_f64_on_random_scenes() {
    let Some(ctx) = gpu_support::gpu_or_skip("gpu_matches_f64_on_random_scenes") else {
        return;
    };
    let mut runner = TestRunner::new(config(64, 0x5eed_0007));
    let compared = Cell::new(0usize);
    let worst = Cell::new(0.0f64);
    // How many scenes had exteriors, objects, a ground, a CIE sky, a roof light.
    let seen = Cell::new([0usize; 5]);
    let result = runner.run(&spec(), |s| {
        let mut k = seen.get();
        k[0] += !s.exteriors.is_empty() as usize;
        k[1] += !s.objects.is_empty() as usize;
        k[2] += s.ground.is_some() as usize;
        k[3] += s.cie as usize;
        k[4] += s.windows.iter().any(|w| w.0 == 4) as usize;
        seen.set(k);
        let toml = spec_toml(&s);
        let sc = skylight::scene::parse_str(&toml, std::path::Path::new("random.toml"))
            .map_err(|e| TestCaseError::fail(format!("invalid scene: {e}\n{toml}")))?;
        let pts = points(&sc, s.seed);
        let ds = DirectScene::new(&sc);
        let eval = GpuEvaluator::new(&ctx, &sc);
        let (gpu, _) = eval
            .evaluate_points(&pts)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        for (i, (p, n)) in pts.iter().enumerate() {
            let c = direct_illuminance(&ds, *p, *n);
            let g = gpu[i];
            for v in [g.sky, g.ground, g.exterior, c.sky, c.ground, c.exterior] {
                prop_assert!(v.is_finite(), "non-finite result at {p:?} {n:?}\n{toml}");
            }
            let err = (g.total() - c.total()).abs() / c.total().abs().max(GPU_FLOOR_LX);
            worst.set(worst.get().max(err));
            compared.set(compared.get() + 1);
            prop_assert!(
                err <= GPU_REL,
                "GPU {:.9e} vs f64 {:.9e} (error {err:.3e} of max(E, 1 lx)) at p={p:?} n={n:?}\n{toml}",
                g.total(),
                c.total()
            );
        }
        Ok(())
    });
    let k = seen.get();
    eprintln!(
        "GPU vs f64: {} samples, worst error {:.3e} of max(E, 1 lx); scenes with exteriors {}, objects {}, ground {}, CIE sky {}, roof light {}",
        compared.get(),
        worst.get(),
        k[0],
        k[1],
        k[2],
        k[3],
        k[4]
    );
    if let Err(e) = result {
        panic!("{e}");
    }
    // The comparison can fail: the same check with the GPU's sky 0.1 % too bright.
    let s = spec()
        .new_tree(&mut TestRunner::new(config(1, 3)))
        .unwrap()
        .current();
    let sc =
        skylight::scene::parse_str(&spec_toml(&s), std::path::Path::new("random.toml")).unwrap();
    let pts = points(&sc, s.seed);
    let ds = DirectScene::new(&sc);
    let mut eval = GpuEvaluator::new(&ctx, &sc);
    eval.packed.params.sky_luminance *= 1.001;
    let (gpu, _) = eval.evaluate_points(&pts).unwrap();
    let caught = pts.iter().enumerate().any(|(i, (p, n))| {
        let c = direct_illuminance(&ds, *p, *n).total();
        (gpu[i].total() - c).abs() / c.abs().max(GPU_FLOOR_LX) > GPU_REL
    });
    assert!(
        caught,
        "a 0.1 % error in the GPU's sky luminance went unnoticed"
    );
}

#[test]
fn f64_matches_brute_force_on_random_scenes() {
    const RAYS: usize = 200_000;
    let mut runner = TestRunner::new(config(6, 0xb007_0007));
    let worst = Cell::new(0.0f64);
    let result = runner.run(&spec(), |s| {
        let toml = spec_toml(&s);
        let sc = skylight::scene::parse_str(&toml, std::path::Path::new("random.toml"))
            .map_err(|e| TestCaseError::fail(format!("invalid scene: {e}\n{toml}")))?;
        let pts = points(&sc, s.seed);
        let ds = DirectScene::new(&sc);
        let bs = BruteScene::new(&sc);
        let est = bs.estimate_all(&pts, RAYS, s.seed ^ 0xabcd);
        // The largest luminance a ray can see (times π for the bound below).
        let lmax = sc
            .exteriors
            .iter()
            .map(|e| e.luminance)
            .fold(sc.sky.luminance.max(sc.ground_luminance()), f64::max);
        for (i, (p, n)) in pts.iter().enumerate() {
            let exact = direct_illuminance(&ds, *p, *n).total();
            // The sample standard error, or, when larger, the bound that holds if the
            // exact value is right (Var X ≤ π L_max E[X] for X ∈ [0, π L_max]).
            let se = est[i]
                .total_se
                .max((exact.max(0.0) * PI * lmax / RAYS as f64).sqrt());
            let z = (exact - est[i].total).abs() / se.max(1e-300);
            if exact > 0.0 || est[i].total > 0.0 {
                worst.set(worst.get().max(z));
            }
            prop_assert!(
                (exact - est[i].total).abs() <= 4.0 * se + 1e-9,
                "f64 {exact:.6e} vs brute force {:.6e} ± {se:.2e} ({z:.1} SE) at p={p:?} n={n:?}\n{toml}",
                est[i].total
            );
        }
        Ok(())
    });
    eprintln!(
        "f64 vs brute force: worst {:.2} standard errors",
        worst.get()
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}
