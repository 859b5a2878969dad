//! Properties the exact direct illuminance must have, whatever the scene:
//! (a) additivity over windows, (b) a fully covered window gives nothing, (c) invariance
//! under translation, (d) the ground term is linear in the reflectance and leaves the rest
//! alone, (e) a point in a window's own plane gets nothing from it, (f) a point facing away
//! from every window gets nothing.

use crate::common::*;
use glam::DVec3;
use skylight::direct::{direct_illuminance, Breakdown, DirectScene};
use skylight::scene::Scene;
use std::f64::consts::PI;

const L0: f64 = 1000.0;

fn window_main() -> Vec<DVec3> {
    rect(1, 0.0, (1.5, 4.5), (0.9, 2.4))
}

fn points(sc: &Scene, seed: u64, n: usize) -> Vec<(DVec3, DVec3)> {
    let bs = BruteScene::new(sc);
    let c = Counts {
        floor: n / 4,
        walls: n / 6,
        ceiling: n / 8,
        tops: n / 6,
        interior: n / 4,
    };
    sample_points(sc, &bs, seed, c)
        .iter()
        .map(|s| (s.p, s.n))
        .collect()
}

fn parts(b: &Breakdown) -> [f64; 4] {
    [b.sky, b.ground, b.exterior, b.total()]
}

/// Asserts two breakdowns agree to `tol` relative, per source, with an absolute floor of
/// `tol` × 1e-3 π L0 (the size of the numbers involved, for values that are nearly 0).
fn assert_close(what: &str, a: &Breakdown, b: &Breakdown, tol: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for (x, y) in parts(a).iter().zip(parts(b)) {
        let r = rel(*x, y, 1e-3 * PI * L0);
        worst = worst.max(r);
        assert!(r <= tol, "{what}: {a:?} vs {b:?} (rel {r:.3e} > {tol:.1e})");
    }
    worst
}

#[test]
fn a_split_window_adds_up() {
    let whole = window_main();
    // Three ways to cut the window in two: vertically, horizontally (at a height that is
    // the horizon of some points), along a diagonal.
    let splits: Vec<(&str, Vec<Vec<DVec3>>)> = vec![
        (
            "vertical",
            vec![
                rect(1, 0.0, (1.5, 2.7), (0.9, 2.4)),
                rect(1, 0.0, (2.7, 4.5), (0.9, 2.4)),
            ],
        ),
        (
            "horizontal",
            vec![
                rect(1, 0.0, (1.5, 4.5), (0.9, 1.4)),
                rect(1, 0.0, (1.5, 4.5), (1.4, 2.4)),
            ],
        ),
        (
            "diagonal",
            vec![
                vec![whole[0], whole[1], whole[2]],
                vec![whole[0], whole[2], whole[3]],
            ],
        ),
    ];
    let sc_whole = scene(
        "whole",
        &office(std::slice::from_ref(&whole), Some(0.25), ""),
    );
    let ds_whole = DirectScene::new(&sc_whole);
    let mut pts = points(&sc_whole, 11, 48);
    // Points on the horizontal cut's horizon, and at the window's corners' heights.
    for (x, y, z) in [
        (3.0, 2.5, 1.4),
        (0.5, 3.0, 1.4),
        (5.5, 0.5, 0.9),
        (3.0, 3.5, 2.4),
    ] {
        pts.push((v3(x, y, z), unit(0.1, -1.0, 0.05)));
        pts.push((v3(x, y, z), DVec3::Z));
    }
    let mut worst: f64 = 0.0;
    for (name, wins) in &splits {
        let sc = scene(name, &office(wins, Some(0.25), ""));
        let ds = DirectScene::new(&sc);
        for (p, n) in &pts {
            let a = direct_illuminance(&ds_whole, *p, *n);
            let b = direct_illuminance(&ds, *p, *n);
            worst = worst.max(assert_close(
                &format!("{name} split at {p:?} {n:?}"),
                &a,
                &b,
                1e-12,
            ));
        }
    }
    println!(
        "split windows: {} points × {} splits, worst relative difference {worst:.2e}",
        pts.len(),
        splits.len()
    );
}

#[test]
fn b_an_occluder_covering_the_window_leaves_nothing() {
    let win = rect(1, 0.0, (2.0, 4.0), (0.9, 2.4));
    // A big box 5 cm inside the window, and one touching the window's wall.
    for (name, ymin) in [("gap", 0.05), ("touching", 0.0)] {
        let extra = format!(
            "\n[[object]]\nname = \"cover\"\nbox = {}\nreflectance = 0.5\n",
            tbox(v3(1.5, ymin, 0.5), v3(4.5, 0.3, 2.8))
        );
        let sc = scene(
            name,
            &office(std::slice::from_ref(&win), Some(0.25), &extra),
        );
        let ds = DirectScene::new(&sc);
        let bs = BruteScene::new(&sc);
        let mut rng = rng(3);
        let mut count = 0;
        while count < 40 {
            // Points at least 1 m from the window wall: every ray to the window crosses the
            // box's back face inside it (shown by the geometry; checked by the brute force
            // below at a few points).
            let p = v3(
                rng.gen_range(0.05..5.95),
                rng.gen_range(1.0..3.95),
                rng.gen_range(0.05..2.95),
            );
            if (0..bs.object_count()).any(|k| bs.in_object(k, p, 0.01)) {
                continue;
            }
            let n = unit_vector(&mut rng);
            let b = direct_illuminance(&ds, p, n);
            assert!(
                b.sky.abs() <= 1e-15 && b.total().abs() <= 1e-15,
                "{name}: covered window but E = {b:?} at {p:?} n = {n:?}"
            );
            if count < 3 {
                let m = bs.estimate(p, n, 20_000, count as u64);
                assert_eq!(m.total, 0.0, "{name}: brute force sees light at {p:?}");
            }
            count += 1;
        }
    }
}

#[test]
fn c_translation_changes_nothing() {
    let sc = scene("office", &office(&[window_main()], Some(0.25), ""));
    let offset = v3(2000.0, -3000.0, 0.0);
    let moved = sc.translated(offset);
    let ds = DirectScene::new(&sc);
    let dm = DirectScene::new(&moved);
    let pts = points(&sc, 21, 40);
    assert!(pts.len() >= 20);
    let mut worst: f64 = 0.0;
    let mut lit = 0;
    for (p, n) in &pts {
        let a = direct_illuminance(&ds, *p, *n);
        let b = direct_illuminance(&dm, *p + offset, *n);
        lit += (a.total() > 0.0) as usize;
        worst = worst.max(assert_close(
            &format!("translated {p:?} {n:?}"),
            &a,
            &b,
            1e-9,
        ));
    }
    assert!(lit >= 15, "too few lit points ({lit})");
    println!(
        "translation by {offset:?}: {} points, worst relative difference {worst:.2e}",
        pts.len()
    );
}

#[test]
fn d_ground_is_linear_in_reflectance() {
    let s1 = scene("g1", &office(&[window_main()], Some(1.0), ""));
    let sq = scene("g025", &office(&[window_main()], Some(0.25), ""));
    let s0 = scene("none", &office(&[window_main()], None, ""));
    let (d1, dq, d0) = (
        DirectScene::new(&s1),
        DirectScene::new(&sq),
        DirectScene::new(&s0),
    );
    let mut pts = points(&s1, 31, 40);
    // Points that see much ground: facing the window from below its head.
    for (x, y, z) in [(3.0, 0.5, 2.3), (2.0, 3.0, 2.9), (4.5, 2.5, 1.2)] {
        pts.push((v3(x, y, z), -DVec3::Y));
    }
    let mut with_ground = 0;
    for (p, n) in &pts {
        let g1 = direct_illuminance(&d1, *p, *n);
        let gq = direct_illuminance(&dq, *p, *n);
        let g0 = direct_illuminance(&d0, *p, *n);
        if g1.ground > 0.0 {
            with_ground += 1;
        }
        let r = rel(gq.ground, 0.25 * g1.ground, 1e-300);
        assert!(
            r <= 1e-13,
            "{p:?} {n:?}: ground {} vs 0.25 × {} (rel {r:.2e})",
            gq.ground,
            g1.ground
        );
        assert_eq!(g0.ground, 0.0);
        for b in [&gq, &g0] {
            assert_eq!(
                b.sky, g1.sky,
                "{p:?} {n:?}: the sky part changed with the ground"
            );
            assert_eq!(
                b.exterior, g1.exterior,
                "{p:?} {n:?}: the exterior part changed with the ground"
            );
        }
    }
    assert!(
        with_ground >= 10,
        "too few points see the ground ({with_ground})"
    );
}

#[test]
fn e_a_point_in_a_windows_plane_beside_it_gets_nothing_and_on_it_gets_the_limit() {
    let south = window_main();
    let west = rect(0, 0.0, (1.0, 3.0), (0.8, 2.2));
    let both = scene(
        "both",
        &office(&[south.clone(), west.clone()], Some(0.25), ""),
    );
    let west_only = scene("west", &office(&[west], Some(0.25), ""));
    let south_only = scene("south", &office(&[south], Some(0.25), ""));
    let (db, dw, ds) = (
        DirectScene::new(&both),
        DirectScene::new(&west_only),
        DirectScene::new(&south_only),
    );
    // On the south wall (y = 0) beside, above and below the window and on its edge lines
    // extended: the window is seen edge-on, so it gives exactly nothing.
    let beside = [
        v3(0.5, 0.0, 1.5),
        v3(5.5, 0.0, 0.9),
        v3(3.0, 0.0, 2.8),
        v3(3.0, 0.0, 0.3),
        v3(1.5, 0.0, 0.4),
        v3(0.0, 0.0, 1.0),
    ];
    // Inside its outline (on the glass): the limit of E as P approaches the glass from the
    // room, i.e. the value a hair's breadth inside. (On the outline itself the limit
    // depends on the direction of approach: there the edge's angle from P is
    // atan(offset / height), and the offset is the inputs' rounding.)
    let on_glass = [
        v3(4.499, 0.0, 2.399),
        v3(3.0, 0.0, 2.399),
        v3(3.0, 0.0, 1.5),
    ];
    let normals = [DVec3::Y, unit(0.3, 1.0, 0.2), unit(-0.5, 1.0, -0.4)];
    let mut lit_by_west = 0;
    for p in beside {
        for n in normals {
            let a = direct_illuminance(&db, p, n);
            let w = direct_illuminance(&dw, p, n);
            let s = direct_illuminance(&ds, p, n);
            assert_eq!(
                s.total(),
                0.0,
                "{p:?} {n:?}: light from the window whose plane holds P beside it: {s:?}"
            );
            assert_eq!(
                parts(&a),
                parts(&w),
                "{p:?} {n:?}: the south window added {a:?} vs {w:?}"
            );
            lit_by_west += (w.total() > 0.0) as usize;
        }
    }
    assert!(
        lit_by_west >= 8,
        "the check needs points the other window lights ({lit_by_west})"
    );
    let e_h = both.sky.horizontal_illuminance();
    let mut lit_on_glass = 0;
    for p in on_glass {
        for n in normals {
            let s = direct_illuminance(&ds, p, n).total();
            for h in [1e-7, 1e-9, 1e-11] {
                let near = direct_illuminance(&ds, p + DVec3::Y * h, n).total();
                // Convergence like h·ln(1/h) (the edge terms' singularity on the outline),
                // with lengths in metres of a room of a few metres.
                let bound = 10.0 * e_h * h * (1.0 - h.ln());
                assert!(
                    (s - near).abs() <= bound,
                    "{p:?} {n:?}: on the glass {s} lx, {h} m inside {near} lx"
                );
            }
            lit_on_glass += (s > 1e-3 * e_h) as usize;
        }
    }
    assert!(
        lit_on_glass >= 4,
        "too few lit points on the glass ({lit_on_glass})"
    );
}

#[test]
fn f_facing_away_from_every_window_gets_nothing() {
    let win = window_main();
    let sc = scene(
        "office",
        &office(std::slice::from_ref(&win), Some(0.25), ""),
    );
    let ds = DirectScene::new(&sc);
    // Edge-on: the window lies wholly on the tangent plane's boundary or behind it.
    for (p, n) in [
        (v3(3.0, 2.0, 0.9), -DVec3::Z), // window above, sill on the tangent plane
        (v3(3.0, 2.0, 2.4), DVec3::Z),  // window below, head on the tangent plane
        (v3(1.5, 2.0, 1.5), -DVec3::X), // window's left edge on the tangent plane
        (v3(5.0, 2.0, 1.5), DVec3::X),
        (v3(3.0, 2.0, 1.5), DVec3::Y),
    ] {
        let b = direct_illuminance(&ds, p, n);
        assert!(b.total().abs() <= 1e-15, "{p:?} {n:?}: {b:?}");
    }
    // Random points and normals with every window vertex strictly behind the tangent plane,
    // in a scene with windows on three walls and a roof light.
    let multi = format!(
        "{}\n[[window]]\npolygon = {}\n[[window]]\npolygon = {}\n[[window]]\npolygon = {}\n",
        office(&[win], Some(0.25), ""),
        tpoly(&rect(0, 0.0, (1.0, 3.0), (0.8, 2.2))),
        tpoly(&rect(0, 6.0, (0.5, 3.5), (1.0, 2.0))),
        tpoly(&rect(2, 3.0, (2.5, 4.0), (2.3, 3.4))),
    );
    let sc = scene("multi", &multi);
    let ds = DirectScene::new(&sc);
    let bs = BruteScene::new(&sc);
    let mut rng = rng(9);
    let mut found = 0;
    let mut tries = 0;
    while found < 30 {
        tries += 1;
        assert!(
            tries < 1_000_000,
            "could not find points facing away from every window"
        );
        let p = v3(
            rng.gen_range(0.05..5.95),
            rng.gen_range(0.05..3.95),
            rng.gen_range(0.05..2.95),
        );
        let n = unit_vector(&mut rng);
        if (0..bs.object_count()).any(|k| bs.in_object(k, p, 0.0)) {
            continue;
        }
        if sc
            .windows
            .iter()
            .any(|w| w.polygon.iter().any(|q| n.dot(*q - p) >= 0.0))
        {
            continue;
        }
        let b = direct_illuminance(&ds, p, n);
        assert!(
            b.total().abs() <= 1e-15,
            "{p:?} {n:?} faces away from every window: {b:?}"
        );
        found += 1;
    }
}
