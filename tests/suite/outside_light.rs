//! The room's light sent out through its windows onto the reflectance exteriors (a thick
//! wall's reveals, a building across the street) and back in (`radiosity::outside`):
//! each side's irradiance from the room against ray casting from the side through the
//! glass into the room; the gather's returned light against the path tracer of
//! `radiosity` with the sides as emitters; the flux balance with the returned term.

use crate::common::*;
use crate::radiosity::{random_point_in, Tracer};
use glam::DVec3;
use rand::Rng;
use skylight::radiosity::{Options, OutsideSide, SideOwner, Solution};
use skylight::scene::{Bounces, Scene};
use std::f64::consts::PI;

fn quiet(_: &str, _: u64, _: u64) {}

const TAU: f64 = 0.8;

/// A 5 × 4 × 3 m room with 0.3 m walls, a 3 × 1.5 m window (τ = 0.8) in the y = 0 wall, a
/// desk, bright walls and ceiling, the ground and a building across the street defined by
/// its reflectance.
fn thick_walled_room() -> Scene {
    scene(
        "outside-light",
        &format!(
            "[sky]\nluminance = 1000\n[ground]\nreflectance = 0.2\n[room]\n\
             box = {{ min = [0, 0, 0], max = [5, 4, 3] }}\n\
             reflectance = {{ floor = 0.3, ceiling = 0.85, walls = 0.7 }}\nwall_thickness = 0.3\n\
             [[window]]\npolygon = [[1, 0, 0.9], [4, 0, 0.9], [4, 0, 2.4], [1, 0, 2.4]]\n\
             transmittance = {TAU}\n\
             [[object]]\nname = \"desk\"\nbox = {{ min = [1.5, 1.5, 0.7], max = [3.5, 2.5, 0.75] }}\n\
             reflectance = 0.5\n\
             [[exterior]]\nname = \"block\"\nbox = {{ min = [-6, -9, 0], max = [11, -7, 9] }}\n\
             reflectance = 0.4\n"
        ),
    )
}

fn solved(scene: &Scene) -> Solution {
    let opts = Options {
        bounces: Bounces::Fixed(3),
        patch_size: 0.15,
        interpolation: false,
    };
    Solution::solve_with(scene, &opts, &quiet).unwrap()
}

/// The exterior a side belongs to (panics for a facade side).
fn exterior_of(side: &OutsideSide) -> usize {
    match side.owner {
        SideOwner::Exterior(e) => e,
        SideOwner::Facade(k) => panic!("notch wall {k} is no exterior"),
    }
}

/// A side's polygon, anticlockwise seen from the side, and its normal.
fn side_polygon(scene: &Scene, side: &OutsideSide) -> (Vec<DVec3>, DVec3) {
    let solid = match side.owner {
        SideOwner::Exterior(e) => &scene.exteriors[e].solid,
        SideOwner::Facade(k) => &scene.room.plan.as_ref().unwrap().walls[k].solid,
    };
    let n = solid.faces[0].plane.normal * if side.front { 1.0 } else { -1.0 };
    let mut v: Vec<DVec3> = solid.faces[0]
        .vertices
        .iter()
        .map(|&i| solid.vertices[i as usize])
        .collect();
    let newell = (1..v.len() - 1)
        .map(|k| (v[k] - v[0]).cross(v[k + 1] - v[0]))
        .fold(DVec3::ZERO, |a, b| a + b);
    if newell.dot(n) < 0.0 {
        v.reverse();
    }
    (v, n)
}

/// A cosine-weighted direction about the unit normal `n`.
fn cosine_direction(n: DVec3, rng: &mut impl Rng) -> DVec3 {
    let t = if n.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let t = (t - n * n.dot(t)).normalize();
    let b = n.cross(t);
    let phi = 2.0 * PI * rng.gen::<f64>();
    let r2 = rng.gen::<f64>();
    let (st, ct) = (r2.sqrt(), (1.0 - r2).max(0.0).sqrt());
    t * (st * phi.cos()) + b * (st * phi.sin()) + n * ct
}

/// Where the ray (o, d) crosses a window's glass, if it does (own plane and
/// point-in-convex-polygon test).
fn through_glass(scene: &Scene, o: DVec3, d: DVec3) -> Option<(DVec3, f64)> {
    scene.windows.iter().find_map(|w| {
        let v = &w.polygon;
        let n = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        let den = n.dot(d);
        if den.abs() < 1e-12 {
            return None;
        }
        let t = n.dot(v[0] - o) / den;
        if t <= 0.0 {
            return None;
        }
        let x = o + d * t;
        let m = v.len();
        let sign = (0..m)
            .map(|k| (v[(k + 1) % m] - v[k]).cross(x - v[k]).dot(n))
            .collect::<Vec<_>>();
        (sign.iter().all(|s| *s >= 0.0) || sign.iter().all(|s| *s <= 0.0))
            .then_some((x, w.transmittance))
    })
}

/// Whether the segment from `a` to `b` meets any exterior polygon other than `own` (own
/// plane and containment test; both sides are opaque).
fn blocked_outside(scene: &Scene, own: usize, a: DVec3, b: DVec3) -> bool {
    scene.exteriors.iter().enumerate().any(|(e, x)| {
        if e == own {
            return false;
        }
        let s = &x.solid;
        let v: Vec<DVec3> = s.faces[0]
            .vertices
            .iter()
            .map(|&i| s.vertices[i as usize])
            .collect();
        let n = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        let (da, db) = (n.dot(a - v[0]), n.dot(b - v[0]));
        if da * db >= 0.0 {
            return false;
        }
        let x = a + (b - a) * (da / (da - db));
        let m = v.len();
        let sign: Vec<f64> = (0..m)
            .map(|k| (v[(k + 1) % m] - v[k]).cross(x - v[k]).dot(n))
            .collect();
        sign.iter().all(|s| *s >= 0.0) || sign.iter().all(|s| *s <= 0.0)
    })
}

#[test]
fn each_sides_light_from_the_room_against_ray_casting_through_the_glass() {
    let scene = thick_walled_room();
    let sol = solved(&scene);
    let out = sol
        .outside()
        .expect("the reveals and the block see the room");
    let brightest = out.luminance.iter().cloned().fold(0.0, f64::max);
    // Sides seen only edge-on (a reveal's outer side, the block's far faces) carry
    // rounding, ~1e-16 of the lit ones.
    let lit = |s: usize| out.luminance[s] > 1e-9 * brightest;
    let reveals: Vec<usize> = (0..out.sides.len())
        .filter(|&s| {
            lit(s)
                && scene.exteriors[exterior_of(&out.sides[s])]
                    .name
                    .contains("reveal")
        })
        .collect();
    assert_eq!(
        reveals.len(),
        4,
        "the four reveals' inner sides: {:?}",
        out.sides
    );
    let room = Tracer::new(&sol);
    let mut rng = rng(20261225);
    let rays = 60_000;
    let mut worst: f64 = 0.0;
    for (s, side) in out.sides.iter().enumerate() {
        let (poly, n) = side_polygon(&scene, side);
        let computed = PI * out.luminance[s] / side.reflectance;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for _ in 0..rays {
            let x = random_point_in(&poly, &mut rng) + n * 1e-9;
            let d = cosine_direction(n, &mut rng);
            let v = match through_glass(&scene, x, d) {
                Some((g, tau)) if !blocked_outside(&scene, exterior_of(side), x, g) => {
                    tau * room.trace(g, d)
                }
                _ => 0.0,
            };
            sum += v;
            sum2 += v * v;
        }
        let mean = sum / rays as f64;
        let se = ((sum2 / rays as f64 - mean * mean).max(0.0) / rays as f64).sqrt();
        let rel = (computed - mean).abs() / mean;
        println!(
            "{} ({}): computed {computed:.4} lx, ray casting {mean:.4} ± {se:.4} \
             (relative {rel:.2e})",
            scene.exteriors[exterior_of(side)].name,
            if side.front { "front" } else { "back" }
        );
        if !lit(s) {
            assert_eq!(mean, 0.0, "no ray from an unlit side reaches the room");
            continue;
        }
        let z = (computed - mean) / se;
        assert!(
            z.abs() < 4.0,
            "{}: computed {computed} vs ray casting {mean} ± {se}",
            scene.exteriors[exterior_of(side)].name
        );
        worst = worst.max(rel);
    }
    println!("largest relative difference {worst:.3e}");
}

#[test]
fn the_gather_sees_the_returned_light_as_the_path_tracer_does() {
    let scene = thick_walled_room();
    let sol = solved(&scene);
    let out = sol.outside().unwrap();
    let patches = sol.patches().unwrap();
    // The patches, and each outside side as an emitter of π τ ΔL (every ray that meets one
    // has passed the glass once).
    let emitters = patches
        .patches
        .iter()
        .zip(sol.exitance())
        .map(|(p, m)| (p.polygon.clone(), *m))
        .chain(out.sides.iter().zip(&out.luminance).map(|(side, l)| {
            let (poly, _) = side_polygon(&scene, side);
            (poly, PI * TAU * l)
        }));
    let tracer = Tracer::of(emitters);
    let mut rng = rng(20261226);
    let points = [
        (v3(2.5, 1.0, 1.6), -DVec3::Y, "air, facing the window"),
        (v3(2.5, 0.4, 0.0), DVec3::Z, "floor by the window"),
        (v3(2.0, 3.9, 1.5), -DVec3::Y, "the back wall"),
        (v3(2.5, 2.0, 0.75), DVec3::Z, "the desk"),
        (v3(0.0, 1.0, 2.0), DVec3::X, "a side wall"),
    ];
    for (p, n, what) in points {
        let exact = sol.indirect_exact(p, n);
        let back = sol.returned_at(p, n);
        let (mc, se) = tracer.estimate(p, n, 60_000, &mut rng);
        let z = (exact - mc) / se;
        println!(
            "{what}: exact {exact:.4} lx (returned {back:.4} lx, {:.2} %), path tracer \
             {mc:.4} ± {se:.4} (z = {z:+.2})",
            100.0 * back / exact
        );
        assert!(
            back > 0.0 && back < exact,
            "{what}: returned {back} of {exact}"
        );
        assert!(z.abs() < 4.0, "{what}: exact {exact} vs {mc} ± {se}");
    }
}

#[test]
fn the_flux_balance_counts_what_comes_back() {
    let scene = thick_walled_room();
    let sol = solved(&scene);
    let f = sol.flux();
    println!("{f}");
    assert!(f.returned > 0.0);
    assert!(f.relative_residual() < 1e-9, "{f}");
    // What comes back passed the glass twice and met a reveal or the block once.
    let rho_max = 0.7;
    assert!(
        f.returned <= TAU * TAU * rho_max * f.escaped,
        "returned {} of {} escaped",
        f.returned,
        f.escaped
    );
    // Without the coupling (the same solve over the same enclosure and direct light) the
    // patches get less, everywhere.
    let enc = sol.enclosure().unwrap().clone();
    let without =
        Solution::from_enclosure(enc, sol.direct().to_vec(), Bounces::Fixed(3), false, &quiet);
    let mut more = 0.0;
    let mut total = 0.0;
    for ((a, b), p) in sol
        .patch_indirect()
        .iter()
        .zip(without.patch_indirect())
        .zip(&sol.patches().unwrap().patches)
    {
        assert!(a >= b, "coupling only adds light");
        more += (a - b) * p.area;
        total += b * p.area;
    }
    println!(
        "the returned light adds {:.3} % of the indirect flux",
        100.0 * more / total
    );
    assert!(more > 0.0);
}

#[test]
fn interpolation_nodes_carry_the_returned_light() {
    // At a grid node inside a face the interpolated value is the node's gather, which is
    // the exact value there (the field is continuous; the nudge moves it by ~1e-6).
    let scene = thick_walled_room();
    let opts = Options {
        bounces: Bounces::Fixed(2),
        patch_size: 0.5,
        interpolation: true,
    };
    let sol = Solution::solve_with(&scene, &opts, &quiet).unwrap();
    let patches = sol.patches().unwrap();
    let near_window = patches
        .patches
        .iter()
        .find(|p| {
            p.normal.z > 0.5
                && p.centroid.z == 0.0
                && (p.centroid - v3(2.25, 0.75, 0.0)).length() < 1e-9
        })
        .expect("the floor cell at (2.25, 0.75)");
    for &node in &near_window.polygon {
        let exact = sol.indirect_exact(node, DVec3::Z);
        let back = sol.returned_at(node, DVec3::Z);
        let interpolated = sol.indirect_interpolated(near_window.face, node);
        println!(
            "node {node}: exact {exact:.6} lx (returned {back:.4}), interpolated {interpolated:.6}"
        );
        assert!(back > 1e-3 * exact, "the node sees the reveals' light");
        assert!(
            (interpolated - exact).abs() <= 1e-4 * exact,
            "node {node}: interpolated {interpolated} vs exact {exact}"
        );
    }
}

#[test]
fn the_gpu_gather_adds_the_returned_light_once() {
    let Some(ctx) = crate::gpu_support::gpu_or_skip("the_gpu_gather_adds_the_returned_light_once")
    else {
        return;
    };
    let scene = thick_walled_room();
    let opts = Options {
        bounces: Bounces::Fixed(2),
        patch_size: 0.5,
        interpolation: false,
    };
    let sol = Solution::solve_with(&scene, &opts, &quiet).unwrap();
    let points = [
        (v3(2.5, 1.0, 1.6), -DVec3::Y),
        (v3(2.5, 0.4, 0.0), DVec3::Z),
        (v3(0.0, 1.0, 2.0), DVec3::X),
        (v3(4.0, 3.9, 1.0), -DVec3::Y),
    ];
    let (gpu, st) = skylight::radiosity::gpu::gather_gpu(&ctx, &scene, &sol, &points).unwrap();
    for ((p, n), g) in points.iter().zip(&gpu) {
        let cpu = sol.indirect_exact(*p, *n);
        let back = sol.returned_at(*p, *n);
        let rel = (g - cpu).abs() / cpu;
        println!(
            "{p}: GPU {g:.6} lx, CPU {cpu:.6} lx (returned {back:.4}), relative {rel:.1e} \
             ({} redone on the CPU)",
            st.overflowed
        );
        assert!(back > 0.0);
        // f32 kernel against f64: far below the returned share, which a missing or doubled
        // term would move it by.
        assert!(
            rel < 1e-4 && (g - cpu).abs() < 0.1 * back,
            "{p}: GPU {g} vs CPU {cpu}"
        );
    }
}

/// A small L (5 × 5 m less a 3 × 3 m notch, 2.5 m high) lit only through a window in its
/// notch wall y = 2 (τ = 0.8): through it the notch wall x = 2 is seen from outside, the
/// room's own facade (`facade_reflectance` 0.4).
fn notch_window_l() -> Scene {
    scene(
        "outside-light-notch",
        &format!(
            "[sky]\nluminance = 1000\n[ground]\nreflectance = 0.2\n[room]\n\
             plan = [[0, 0], [5, 0], [5, 2], [2, 2], [2, 5], [0, 5]]\nheight = 2.5\n\
             reflectance = {{ floor = 0.3, ceiling = 0.85, walls = 0.7 }}\nfacade_reflectance = 0.4\n\
             [[window]]\npolygon = [[3, 2, 0.8], [4.5, 2, 0.8], [4.5, 2, 2], [3, 2, 2]]\n\
             transmittance = {TAU}\n"
        ),
    )
}

/// The room's light that leaves through a window in a notch wall falls on its own facade
/// (the other notch wall) and comes back: the facade's side is one more outside side,
/// against ray casting from that wall through the glass into the room, and the flux
/// balance counts it.
#[test]
fn the_facade_seen_through_a_notch_window_sends_the_rooms_light_back() {
    let scene = notch_window_l();
    let sol = solved(&scene);
    let out = sol.outside().expect("the facade sees the room");
    assert_eq!(out.sides.len(), 1, "{:?}", out.sides);
    let side = &out.sides[0];
    let SideOwner::Facade(k) = side.owner else {
        panic!("{side:?}")
    };
    let wall = &scene.room.plan.as_ref().unwrap().walls[k];
    assert_eq!(wall.solid.faces[0].plane.normal, DVec3::X, "the wall x = 2");
    assert!(side.front && side.reflectance == 0.4, "{side:?}");
    // Ray casting from the wall through the glass: the notch is open air, and the only
    // window is the glass (every ray that crosses its plane elsewhere meets the wall).
    let room = Tracer::new(&sol);
    let mut rng = rng(20261226);
    let (poly, n) = side_polygon(&scene, side);
    let rays = 400_000;
    let (mut sum, mut sum2) = (0.0, 0.0);
    for _ in 0..rays {
        let x = random_point_in(&poly, &mut rng) + n * 1e-9;
        let d = cosine_direction(n, &mut rng);
        let v = match through_glass(&scene, x, d) {
            Some((g, tau)) => tau * room.trace(g, d),
            None => 0.0,
        };
        sum += v;
        sum2 += v * v;
    }
    let mean = sum / rays as f64;
    let se = ((sum2 / rays as f64 - mean * mean).max(0.0) / rays as f64).sqrt();
    let computed = PI * out.luminance[0] / side.reflectance;
    println!("facade x = 2: computed {computed:.4} lx, ray casting {mean:.4} ± {se:.4}");
    assert!(mean > 0.0);
    assert!(
        ((computed - mean) / se).abs() < 4.0,
        "computed {computed} lx vs ray casting {mean} ± {se}"
    );
    // What comes back is counted: the balance closes, and it is at most τ² ρ of what
    // escapes.
    let f = sol.flux();
    assert!(f.returned > 0.0, "{f:?}");
    assert!(f.relative_residual() < 1e-12, "{f:?}");
    assert!(f.returned <= TAU * TAU * 0.4 * f.escaped, "{f:?}");
}
