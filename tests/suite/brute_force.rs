//! The exact direct illuminance against the independent brute-force ray caster
//! (`tests/common/brute.rs`) at well over 100 points in five scenes: desks, boxes and
//! polygons indoors; an eave flush with the window head, a fin, a building and ground
//! outdoors; several windows on different walls, a roof light and a tilted polyhedron
//! (uniform and CIE overcast sky); and a polyhedral room with a pitched roof and a window in
//! the sloped face. Then hand-picked degenerate points, 16 random scenes
//! (`SKYLIGHT_RANDOM_SCENES=N` for more), and a check that the oracle catches wrong answers.
//!
//! Every point must agree within 4 standard errors (+1e-9 lux) in total, and each source
//! (sky, ground, exterior objects) within 5. The standard error is the sample one, or, when
//! larger, the bound sqrt(E π L_max / N) that holds if the exact value is right: a source
//! seen by a handful of the N rays (or none) has a useless sample error.

use crate::common::*;
use glam::DVec3;
use skylight::direct::{direct_illuminance, evaluate_sample, DirectScene};
use std::time::Instant;

const RAYS: usize = 1_000_000;

/// The standard room with desks (boxes), a computer on a desk, a tilted screen and a shelf
/// (polygons); one window.
fn office() -> String {
    RoomToml::new()
        .name("office")
        .window(&rect(1, 0.0, (1.5, 4.5), (0.9, 2.4)))
        .extra(OFFICE_FURNITURE)
        .extra(
            r#"
[[object]]
name = "shelf"
polygon = [[5.2, 0.5, 2.0], [5.9, 0.5, 2.0], [5.9, 3.0, 2.0]]
reflectance = 0.5
"#,
        )
        .toml()
}

/// The paper's fig. 5(b) kind of scene: an eave touching the facade and flush with the
/// window head, a fin, a building opposite, ground reflectance 0.25, desks.
fn eave() -> String {
    RoomToml::new()
        .name("eave")
        .ground(0.25)
        .window(&rect(1, 0.0, (1.0, 5.0), (0.8, 2.2)))
        .extra(
            r#"
[[object]]
name = "desk A"
box = { min = [1, 1, 0], max = [2.5, 2, 0.75] }
reflectance = 0.4

[[object]]
name = "desk B"
box = { min = [3.5, 1, 0], max = [5, 2, 0.75] }
reflectance = 0.4

[[object]]
name = "cooler"
box = { min = [5.3, 3.2, 0], max = [5.9, 3.9, 1.6] }
reflectance = 0.6

[[exterior]]
name = "eave"
box = { min = [0.5, -1.2, 2.2], max = [5.5, 0, 2.35] }
luminance = 40.0

[[exterior]]
name = "fin"
polygon = [[5.6, -0.8, 0.5], [5.6, -0.05, 0.5], [5.6, -0.05, 2.2], [5.6, -0.8, 2.2]]
luminance = 300.0

[[exterior]]
name = "building"
box = { min = [-10, -30, 0], max = [20, -20, 12] }
luminance = 150.0
"#,
        )
        .toml()
}

/// Windows on three walls (one a pentagon, one with transmittance 0.8), a roof light, a
/// tilted box, a tetrahedron hanging in the air, a desk; ground 0.4 and a building.
fn multi() -> String {
    let (tv_, tf) = rotated_box(v3(5.0, 3.5, 1.0), v3(0.6, 0.4, 0.3), v3(1.0, 2.0, 0.5), 0.7);
    let tilted = tpolyhedron(&tv_, &tf);
    let tet = tpolyhedron(
        &[
            v3(3.0, 1.0, 2.5),
            v3(4.0, 1.0, 2.5),
            v3(3.5, 2.0, 2.5),
            v3(3.5, 1.4, 3.2),
        ],
        &[vec![0, 1, 2], vec![0, 1, 3], vec![1, 2, 3], vec![0, 2, 3]],
    );
    format!(
        r#"
name = "multi"
[sky]
luminance = 2500.0

[ground]
reflectance = 0.4

[room]
box = {{ min = [0, 0, 0], max = [8, 6, 3.5] }}
reflectance = {{ floor = 0.2, ceiling = 0.7, walls = 0.5 }}

[[window]]
polygon = [[1, 0, 1], [3, 0, 1], [3, 0, 2.2], [1, 0, 2.2]]
transmittance = 0.8

[[window]]
polygon = [[0, 2, 0.8], [0, 4.5, 0.8], [0, 4.5, 2.6], [0, 2, 2.6]]

[[window]]
polygon = [[8, 1, 1], [8, 2.5, 1], [8, 3, 1.8], [8, 1.75, 2.8], [8, 0.5, 1.8]]

[[window]]
polygon = [[3, 2, 3.5], [5, 2, 3.5], [5, 4, 3.5], [3, 4, 3.5]]
transmittance = 0.9

[[object]]
name = "tilted"
polyhedron = {tilted}
reflectance = 0.5

[[object]]
name = "tetrahedron"
polyhedron = {tet}
reflectance = 0.5

[[object]]
name = "desk"
box = {{ min = [1, 3.5, 0], max = [2.5, 4.5, 0.72] }}
reflectance = 0.4

[[exterior]]
name = "building"
box = {{ min = [-25, -5, 0], max = [-15, 15, 8] }}
luminance = 120.0
"#
    )
}

/// A polyhedral room with a mono-pitch roof: a window in the sloped roof, a clerestory in
/// the high wall, a window in the low wall facing a building; ground 0.2.
fn pitched() -> String {
    // Roof plane through (y = 0, z = 2.5) and (y = 5, z = 4): z = 2.5 + 0.3 y.
    let roof_z = |y: f64| 2.5 + 0.3 * y;
    let skylight = tpoly(&[
        v3(2.0, 1.5, roof_z(1.5)),
        v3(4.0, 1.5, roof_z(1.5)),
        v3(4.0, 3.5, roof_z(3.5)),
        v3(2.0, 3.5, roof_z(3.5)),
    ]);
    let panel = tpoly(&[
        v3(4.2, 2.0, 1.2),
        v3(5.4, 2.0, 1.2),
        v3(5.4, 2.6, 2.0),
        v3(4.2, 2.6, 2.0),
    ]);
    format!(
        r#"
name = "pitched"
[sky]
luminance = 800.0

[ground]
reflectance = 0.2

[room]
polyhedron = {{ vertices = [[0, 0, 0], [6, 0, 0], [6, 5, 0], [0, 5, 0], [0, 0, 2.5], [6, 0, 2.5], [6, 5, 4], [0, 5, 4]], faces = [[0, 1, 2, 3], [0, 1, 5, 4], [3, 2, 6, 7], [0, 4, 7, 3], [1, 2, 6, 5], [4, 5, 6, 7]] }}
reflectance = 0.5

[[window]]
polygon = {skylight}

[[window]]
polygon = [[1, 5, 2.6], [5, 5, 2.6], [5, 5, 3.6], [1, 5, 3.6]]

[[window]]
polygon = [[2, 0, 0.8], [4, 0, 0.8], [4, 0, 2.0], [2, 0, 2.0]]

[[object]]
name = "desk"
box = {{ min = [1.5, 1.0, 0], max = [3.0, 1.8, 0.75] }}
reflectance = 0.4

[[object]]
name = "panel"
polygon = {panel}
reflectance = 0.4

[[exterior]]
name = "building"
box = {{ min = [-5, -20, 0], max = [12, -14, 9] }}
luminance = 200.0
"#
    )
}

struct Row {
    scene: &'static str,
    s: Sample,
    exact: [f64; 3],
    mc: Estimate,
    /// Largest luminance per source (sky, ground, exterior) and overall.
    lmax: [f64; 4],
}

impl Row {
    /// Standard error of source `k` (3 = total) for the test: the larger of the sample
    /// standard error and the bound under the hypothesis that the exact value is right,
    /// sqrt(E · π L_max / N) (Var X ≤ E[X²] ≤ π L_max E[X] for X = π L ∈ [0, π L_max]).
    /// The bound matters only for rare sources (a few hits in N rays), where the sample
    /// error is useless (0 with no hit at all).
    fn se(&self, k: usize) -> f64 {
        let (exact, sample) = if k == 3 {
            (self.exact.iter().sum::<f64>(), self.mc.total_se)
        } else {
            (self.exact[k], self.mc.parts_se[k])
        };
        let bound = (exact.max(0.0) * std::f64::consts::PI * self.lmax[k] / RAYS as f64).sqrt();
        sample.max(bound)
    }
}

#[test]
fn exact_matches_brute_force() {
    let start = Instant::now();
    let scenes: [(&'static str, String, Counts); 5] = [
        (
            "office",
            office(),
            Counts {
                floor: 10,
                walls: 8,
                ceiling: 4,
                tops: 8,
                interior: 10,
            },
        ),
        (
            "eave",
            eave(),
            Counts {
                floor: 10,
                walls: 8,
                ceiling: 4,
                tops: 8,
                interior: 10,
            },
        ),
        (
            "multi",
            multi(),
            Counts {
                floor: 10,
                walls: 8,
                ceiling: 6,
                tops: 8,
                interior: 10,
            },
        ),
        (
            "pitched",
            pitched(),
            Counts {
                floor: 8,
                walls: 8,
                ceiling: 6,
                tops: 4,
                interior: 8,
            },
        ),
        (
            "multi-cie",
            multi().replace("[sky]\n", "[sky]\nmodel = \"cie-overcast\"\n"),
            Counts {
                floor: 6,
                walls: 6,
                ceiling: 4,
                tops: 4,
                interior: 6,
            },
        ),
    ];
    let mut rows = Vec::new();
    for (si, (name, toml, counts)) in scenes.iter().enumerate() {
        let sc = scene(name, toml);
        let ds = DirectScene::new(&sc);
        let bs = BruteScene::new(&sc);
        let lum_ext = sc.exteriors.iter().map(|e| e.luminance).fold(0.0, f64::max);
        let lmax3 = [sc.sky.luminance, sc.ground_luminance(), lum_ext];
        let lmax = [
            lmax3[0],
            lmax3[1],
            lmax3[2],
            lmax3[0].max(lmax3[1]).max(lmax3[2]),
        ];
        let samples = sample_points(&sc, &bs, 1000 + si as u64, *counts);
        let pts: Vec<(DVec3, DVec3)> = samples.iter().map(|s| (s.p, s.n)).collect();
        let mc = bs.estimate_all(&pts, RAYS, 77 + si as u64);
        for (s, m) in samples.iter().zip(mc) {
            let b = direct_illuminance(&ds, s.p, s.n);
            rows.push(Row {
                scene: name,
                s: *s,
                exact: [b.sky, b.ground, b.exterior],
                mc: m,
                lmax,
            });
        }
    }
    let mut worst = (0.0f64, 0usize);
    let mut failures = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        let exact: f64 = r.exact.iter().sum();
        let diff = (exact - r.mc.total).abs();
        let z = if r.se(3) > 0.0 {
            diff / r.se(3)
        } else if diff > 1e-9 {
            f64::INFINITY
        } else {
            0.0
        };
        if z > worst.0 {
            worst = (z, i);
        }
        let mut bad = diff > 4.0 * r.se(3) + 1e-9;
        for k in 0..3 {
            if (r.exact[k] - r.mc.parts[k]).abs() > 5.0 * r.se(k) + 1e-9 {
                bad = true;
            }
        }
        if bad {
            failures.push(i);
        }
    }
    let show = |r: &Row| {
        format!(
            "{} {} p = {:?} n = {:?}: exact {:?} (total {:.9}) vs mc {:?} ± {:?} (total {:.9} ± {:.3e})",
            r.scene,
            r.s.kind,
            r.s.p,
            r.s.n,
            r.exact,
            r.exact.iter().sum::<f64>(),
            r.mc.parts,
            r.mc.parts_se,
            r.mc.total,
            r.mc.total_se
        )
    };
    println!(
        "{} points, {} rays each, {:.1} s; worst z-score {:.2} at {}",
        rows.len(),
        RAYS,
        start.elapsed().as_secs_f64(),
        worst.0,
        show(&rows[worst.1])
    );
    let mut hist = [0usize; 5];
    for r in &rows {
        let exact: f64 = r.exact.iter().sum();
        let z = (exact - r.mc.total).abs() / r.se(3).max(1e-300);
        hist[(z as usize).min(4)] += 1;
    }
    println!("|z| histogram [0,1) [1,2) [2,3) [3,4) [4,∞): {hist:?}");
    for &i in &failures {
        println!("DISAGREEMENT {}", show(&rows[i]));
    }
    assert!(rows.len() >= 100);
    assert!(
        failures.is_empty(),
        "{} of {} points disagree with the brute force",
        failures.len(),
        rows.len()
    );
}

/// A scene name, its TOML and points with normals.
type PointSet = (&'static str, String, Vec<(DVec3, DVec3)>);

/// Hand-picked degenerate points: object faces edge-on from P, window edges on P's
/// horizon, the eave's underside at P's height, points touching objects.
#[test]
fn degenerate_points_match_brute_force() {
    let cases: Vec<PointSet> = vec![
        (
            "eave",
            eave(),
            vec![
                (v3(3.0, 2.0, 2.2), -DVec3::Y), // eave underside and window head on the horizon
                (v3(3.0, 2.0, 2.2), DVec3::Z),  // same, facing up
                (v3(3.0, 2.0, 0.8), -DVec3::Y), // sill on the horizon, ground below
                (v3(2.6, 1.5, 0.75), DVec3::Z), // beside desk A, its top edge-on
                (v3(2.5, 2.5, 0.0), DVec3::Z),  // on the floor, on the plane of desk A's side
                (v3(3.0, 0.5, 0.0), DVec3::Z),  // floor, in front of the desks
                (v3(2.5, 2.0, 0.75), DVec3::Z), // on desk A's top corner
                (v3(1.5, 1.0, 0.4), -DVec3::Y), // on desk A's front face
                (v3(5.5, 0.0, 1.5), DVec3::Y),  // on the window wall, beside the window
                (v3(3.0, 0.0, 2.6), DVec3::Y),  // on the window wall above the head
                (v3(3.0, 3.0, 2.35), unit(0.0, -1.0, 0.2)), // at the eave top's height
            ],
        ),
        (
            "office",
            office(),
            vec![
                (v3(3.0, 1.6, 0.9), DVec3::Z),  // at the screen's lower edge level
                (v3(3.0, 2.0, 1.6), -DVec3::Y), // at the screen's upper edge level
                (v3(5.5, 2.0, 2.0), unit(0.0, -1.0, 0.0)), // in the shelf's plane
                (v3(1.45, 1.55, 1.15), DVec3::Z), // on the computer's top
                (v3(2.3, 1.4, 0.3), DVec3::X),  // on desk A's side face
            ],
        ),
    ];
    let mut failures = 0;
    for (name, toml, pts) in &cases {
        let sc = scene(name, toml);
        let ds = DirectScene::new(&sc);
        let bs = BruteScene::new(&sc);
        let mc = bs.estimate_all(pts, RAYS, 4242);
        let lmax = sc
            .sky
            .luminance
            .max(sc.ground_luminance())
            .max(sc.exteriors.iter().map(|e| e.luminance).fold(0.0, f64::max));
        for ((p, n), m) in pts.iter().zip(mc) {
            let b = direct_illuminance(&ds, *p, *n);
            let exact = b.total();
            let se = m
                .total_se
                .max((exact.max(0.0) * std::f64::consts::PI * lmax / RAYS as f64).sqrt());
            let z = (exact - m.total).abs() / se.max(1e-300);
            let bad = (exact - m.total).abs() > 4.0 * se + 1e-9;
            println!(
                "{}{name} p = {p:?} n = {n:?}: exact {:?} total {exact:.9} vs mc {:.9} ± {:.3e} (z {z:.2})",
                if bad { "DISAGREEMENT " } else { "" },
                [b.sky, b.ground, b.exterior],
                m.total,
                m.total_se
            );
            failures += bad as usize;
        }
    }
    assert_eq!(failures, 0, "{failures} degenerate points disagree");
}

/// A point on the surface of an interior object, with the object in front of its tangent
/// plane (the floor under a desk standing on it, the floor along a desk's bottom edge):
/// the object hides the window, so E = 0, but the exact code sees no face of the object
/// from P and drops it. Reported; enable when fixed.
#[test]

fn point_on_object_surface_is_shadowed() {
    let toml = RoomToml::new()
        .reflectance(0.5)
        .window(&rect(1, 0.0, (1.5, 4.5), (0.9, 2.4)))
        .extra("[[object]]\nbox = { min = [1, 1, 0], max = [2.5, 2, 0.75] }\nreflectance = 0.4\n")
        .toml();
    let sc = scene("under_desk", &toml);
    let ds = DirectScene::new(&sc);
    let bs = BruteScene::new(&sc);
    let mut bad = false;
    for p in [
        v3(1.75, 1.5, 0.0),
        v3(1.0, 1.5, 0.0),
        v3(1.0 - 1e-9, 1.5, 0.0),
        v3(1.75, 1.0, 0.0),
        v3(2.5, 1.5, 0.3),
        v3(2.5 + 1e-9, 1.5, 0.3),
    ] {
        let e = direct_illuminance(&ds, p, DVec3::Z).total();
        let m = bs.estimate(p, DVec3::Z, RAYS, 5);
        println!(
            "p = {p:?}: exact {e:.9} mc {:.9} ± {:.3e}",
            m.total, m.total_se
        );
        bad |= (e - m.total).abs() > 4.0 * m.total_se + 1e-9;
    }
    assert!(
        !bad,
        "exact and brute force disagree on an object's surface"
    );
}

/// A random box room with 1–3 wall windows (and sometimes a roof light), random desks and
/// tilted boxes inside, random eaves, fins and buildings in front of the south facade
/// (disjoint from one another), sometimes ground.
fn random_scene(seed: u64) -> String {
    let mut r = rng(seed);
    let (w, d, h) = (
        r.gen_range(3.0..9.0),
        r.gen_range(3.0..7.0),
        r.gen_range(2.4..4.0),
    );
    let mut s = format!(
        "[sky]\nmodel = \"{}\"\nluminance = {:?}\n\n[room]\nbox = {}\nreflectance = 0.5\n",
        if r.gen::<f64>() < 0.3 {
            "cie-overcast"
        } else {
            "uniform"
        },
        r.gen_range(500.0..5000.0),
        tbox(v3(0.0, 0.0, 0.0), v3(w, d, h))
    );
    if r.gen::<f64>() < 0.7 {
        s += &format!("\n[ground]\nreflectance = {:?}\n", r.gen_range(0.05..0.6));
    }
    // South window (always), maybe east, maybe north, maybe a roof light.
    let sx0 = r.gen_range(0.1..w / 2.0);
    let sx1 = r.gen_range(sx0 + 0.5..w - 0.1);
    let sz0 = if r.gen::<f64>() < 0.2 {
        0.0
    } else {
        r.gen_range(0.1..h / 2.0)
    };
    let sz1 = r.gen_range(sz0 + 0.4..h - 0.05);
    let tau = if r.gen::<f64>() < 0.5 {
        1.0
    } else {
        r.gen_range(0.3..1.0)
    };
    s += &format!(
        "\n[[window]]\npolygon = {}\ntransmittance = {tau:?}\n",
        tpoly(&rect(1, 0.0, (sx0, sx1), (sz0, sz1)))
    );
    if r.gen::<f64>() < 0.5 {
        let y0 = r.gen_range(0.1..d / 2.0);
        let y1 = r.gen_range(y0 + 0.5..d - 0.1);
        let z0 = r.gen_range(0.3..h / 2.0);
        let z1 = r.gen_range(z0 + 0.4..h - 0.1);
        s += &format!(
            "\n[[window]]\npolygon = {}\n",
            tpoly(&rect(0, w, (y0, y1), (z0, z1)))
        );
    }
    if r.gen::<f64>() < 0.3 {
        let x0 = r.gen_range(0.1..w / 2.0);
        let x1 = r.gen_range(x0 + 0.5..w - 0.1);
        s += &format!(
            "\n[[window]]\npolygon = {}\n",
            tpoly(&rect(1, d, (x0, x1), (h * 0.4, h * 0.8)))
        );
    }
    if r.gen::<f64>() < 0.4 {
        let x0 = r.gen_range(0.5..w / 2.0);
        let y0 = r.gen_range(0.5..d / 2.0);
        s += &format!(
            "\n[[window]]\npolygon = {}\n",
            tpoly(&rect(
                2,
                h,
                (x0, x0 + r.gen_range(0.4..w / 2.0 - 0.2)),
                (y0, y0 + r.gen_range(0.4..d / 2.0 - 0.2))
            ))
        );
    }
    // Interior: desks on the floor, floating tilted boxes, a polygon.
    // Objects may not share volume: one whose bounding box meets an earlier one's is left
    // out (the draws are made all the same, so the rest of the scene does not change).
    let mut placed = Placed::default();
    for _ in 0..r.gen_range(0..4) {
        let x0 = r.gen_range(0.1..w - 1.5);
        let y0 = r.gen_range(0.3..d - 1.0);
        let top = r.gen_range(0.6..1.1);
        let (lo, hi) = (
            v3(x0, y0, 0.0),
            v3(x0 + r.gen_range(0.4..1.4), y0 + r.gen_range(0.3..0.9), top),
        );
        if placed.place(&[lo, hi]) {
            s += &format!("\n[[object]]\nbox = {}\nreflectance = 0.4\n", tbox(lo, hi));
        }
    }
    for _ in 0..r.gen_range(0..3) {
        let c = v3(
            r.gen_range(1.0..w - 1.0),
            r.gen_range(1.0..d - 1.0),
            r.gen_range(0.8..h - 0.8),
        );
        let half = v3(
            r.gen_range(0.1..0.4),
            r.gen_range(0.1..0.4),
            r.gen_range(0.05..0.3),
        );
        let (vs, fs) = rotated_box(c, half, unit_vector(&mut r), r.gen_range(0.0..3.0));
        if placed.place(&vs) {
            s += &format!(
                "\n[[object]]\npolyhedron = {}\nreflectance = 0.4\n",
                tpolyhedron(&vs, &fs)
            );
        }
    }
    if r.gen::<f64>() < 0.5 {
        let c = v3(
            r.gen_range(1.0..w - 1.0),
            r.gen_range(1.0..d - 1.0),
            r.gen_range(0.8..h - 0.8),
        );
        let k = unit_vector(&mut r);
        let a = if k.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
        let e1 = k.cross(a).normalize() * r.gen_range(0.2..0.6);
        let e2 = k.cross(e1).normalize() * r.gen_range(0.2..0.6);
        let quad = [c - e1 - e2, c + e1 - e2, c + e1 + e2, c - e1 + e2];
        if placed.place(&quad) {
            s += &format!(
                "\n[[object]]\npolygon = {}\nreflectance = 0.4\n",
                tpoly(&quad)
            );
        }
    }
    // Exterior, in disjoint bands south of the facade: an eave touching it, a fin, a building.
    if r.gen::<f64>() < 0.6 {
        let z0 = if r.gen::<f64>() < 0.4 {
            sz1
        } else {
            r.gen_range(sz1..h)
        };
        s += &format!(
            "\n[[exterior]]\nbox = {}\nluminance = {:?}\n",
            tbox(
                v3(sx0 - r.gen_range(0.0..0.5), -r.gen_range(0.3..1.5), z0),
                v3(sx1 + r.gen_range(0.0..0.5), 0.0, z0 + 0.15)
            ),
            r.gen_range(0.0..100.0)
        );
    }
    if r.gen::<f64>() < 0.5 {
        let x = if r.gen::<f64>() < 0.5 {
            sx0 - 0.2
        } else {
            sx1 + 0.2
        };
        s += &format!(
            "\n[[exterior]]\npolygon = {}\nluminance = {:?}\n",
            tpoly(&rect(0, x, (-1.4, -0.1), (sz0.max(0.1), sz1))),
            r.gen_range(0.0..500.0)
        );
    }
    if r.gen::<f64>() < 0.8 {
        let y1 = -r.gen_range(2.0..20.0);
        let x0 = r.gen_range(-20.0..w / 2.0);
        s += &format!(
            "\n[[exterior]]\nbox = {}\nluminance = {:?}\n",
            tbox(
                v3(x0, y1 - r.gen_range(1.0..15.0), 0.0),
                v3(x0 + r.gen_range(2.0..40.0), y1, r.gen_range(2.0..30.0))
            ),
            r.gen_range(0.0..400.0)
        );
    }
    s
}

#[test]
fn random_scenes_match_brute_force() {
    let rays = RAYS / 4;
    let mut worst: f64 = 0.0;
    let mut failures = 0;
    let mut total = 0;
    // More scenes on request, for exploration: SKYLIGHT_RANDOM_SCENES=500.
    let scenes: u64 = std::env::var("SKYLIGHT_RANDOM_SCENES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(16);
    for seed in 0..scenes {
        let toml = random_scene(seed);
        let sc = scene(&format!("random{seed}"), &toml);
        let ds = DirectScene::new(&sc);
        let bs = BruteScene::new(&sc);
        let lmax = sc
            .sky
            .luminance
            .max(sc.ground_luminance())
            .max(sc.exteriors.iter().map(|e| e.luminance).fold(0.0, f64::max));
        let samples = sample_points(
            &sc,
            &bs,
            seed,
            Counts {
                floor: 3,
                walls: 2,
                ceiling: 1,
                tops: usize::from(!sc.objects.is_empty()) * 2,
                interior: 3,
            },
        );
        let pts: Vec<(DVec3, DVec3)> = samples.iter().map(|s| (s.p, s.n)).collect();
        let mc = bs.estimate_all(&pts, rays, seed + 99);
        for (s, m) in samples.iter().zip(mc) {
            let b = direct_illuminance(&ds, s.p, s.n);
            let exact = b.total();
            let se = m
                .total_se
                .max((exact.max(0.0) * std::f64::consts::PI * lmax / rays as f64).sqrt());
            let z = (exact - m.total).abs() / se.max(1e-300);
            let bad = (exact - m.total).abs() > 4.0 * se + 1e-9;
            if bad {
                failures += 1;
                println!(
                    "DISAGREEMENT random{seed} {} p = {:?} n = {:?}: exact {:?} vs mc {:?} ± {:?}\n{toml}",
                    s.kind, s.p, s.n, [b.sky, b.ground, b.exterior], m.parts, m.parts_se
                );
            } else {
                worst = worst.max(z);
            }
            total += 1;
        }
    }
    println!("random scenes: {total} points, worst z-score {worst:.2}");
    assert_eq!(failures, 0, "{failures} of {total} points disagree");
}

/// Interpenetrating exterior objects (a ramp piercing a wall, luminances 300 and 100):
/// their depth order flips inside the overlap of their cones, which the exact code's
/// pairwise "nearer at the centroid" rule assumes never happens. The scene loader accepts
/// such scenes. Either rejecting the scene or computing it right makes this test pass.
/// Reported; enable when fixed.
#[test]

fn interpenetrating_exteriors_are_rejected_or_right() {
    let toml = RoomToml::new()
        .reflectance(0.5)
        .window(&rect(1, 0.0, (1.0, 5.0), (0.8, 2.2)))
        .extra(
            r#"
[[exterior]]
name = "wall"
box = { min = [-3, -6, 0], max = [9, -5, 3] }
luminance = 100.0
[[exterior]]
name = "ramp"
polyhedron = { vertices = [[-3, -2, 0], [9, -2, 0], [9, -10, 6], [-3, -10, 6], [-3, -2, 0.2], [9, -2, 0.2], [9, -10, 6.2], [-3, -10, 6.2]], faces = [[0, 1, 2, 3], [4, 5, 6, 7], [0, 1, 5, 4], [3, 2, 6, 7], [0, 3, 7, 4], [1, 2, 6, 5]] }
luminance = 300.0
"#,
        )
        .toml();
    let Ok(sc) = skylight::scene::parse_str(&toml, std::path::Path::new("overlap.toml")) else {
        return;
    };
    let ds = DirectScene::new(&sc);
    let bs = BruteScene::new(&sc);
    let mut bad = false;
    for (p, n) in [
        (v3(3.0, 2.0, 1.0), -DVec3::Y),
        (v3(3.0, 0.5, 2.0), -DVec3::Y),
        (v3(1.0, 1.0, 0.5), DVec3::Z),
    ] {
        let b = direct_illuminance(&ds, p, n);
        let m = bs.estimate(p, n, RAYS, 5);
        println!(
            "p = {p:?} n = {n:?}: exact {:?} mc {:?} ± {:?}",
            [b.sky, b.ground, b.exterior],
            m.parts,
            m.parts_se
        );
        bad |= (b.total() - m.total).abs() > 4.0 * m.total_se + 1e-9;
    }
    assert!(!bad, "interpenetrating exterior objects computed wrong");
}

/// SplitMix64, the generator the tests used before they all drew from [`rng`] (PCG-64),
/// kept for [`brute_force_detects_wrong_answers`] alone: its thresholds ("caught at 10 or
/// more of the 24 points") are counts over one particular sample of points, not
/// statistical bounds, so that test keeps the sample and the rays it was written for.
struct SplitMix64(u64);

impl SplitMix64 {
    fn new(seed: u64) -> Self {
        SplitMix64(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
}

impl rand::RngCore for SplitMix64 {
    fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn fill_bytes(&mut self, dest: &mut [u8]) {
        for chunk in dest.chunks_mut(8) {
            let bytes = self.next_u64().to_le_bytes();
            chunk.copy_from_slice(&bytes[..chunk.len()]);
        }
    }

    fn try_fill_bytes(&mut self, dest: &mut [u8]) -> Result<(), rand::Error> {
        self.fill_bytes(dest);
        Ok(())
    }
}

/// The oracle has teeth: leaving out the interior occluders, or the exterior objects, or
/// making the result 3 % too large, is caught at many points. (Points and rays from
/// [`SplitMix64`], see there.)
#[test]
fn brute_force_detects_wrong_answers() {
    let rays = RAYS / 2;
    let sc = scene("eave", &eave());
    let ds = DirectScene::new(&sc);
    let bs = BruteScene::new(&sc);
    let samples = sample_points_with(
        &sc,
        &bs,
        &mut SplitMix64::new(5),
        Counts {
            floor: 10,
            walls: 0,
            ceiling: 0,
            tops: 4,
            interior: 10,
        },
    );
    let pts: Vec<(DVec3, DVec3)> = samples.iter().map(|s| (s.p, s.n)).collect();
    let mc = bs.estimate_all_with(&pts, rays, 6, SplitMix64::new);
    let caught = |f: &dyn Fn(DVec3, DVec3) -> f64| {
        pts.iter()
            .zip(&mc)
            .filter(|((p, n), m)| (f(*p, *n) - m.total).abs() > 4.0 * m.total_se + 1e-9)
            .count()
    };
    let no_occluders = caught(&|p, n| evaluate_sample(&ds, p, n, &[], &ds.all_exterior()).total());
    let no_exteriors = caught(&|p, n| evaluate_sample(&ds, p, n, &ds.all_interior(), &[]).total());
    let too_large = caught(&|p, n| 1.03 * direct_illuminance(&ds, p, n).total());
    let right = caught(&|p, n| direct_illuminance(&ds, p, n).total());
    println!(
        "{} points: caught without occluders {no_occluders}, without exteriors {no_exteriors}, 3 % high {too_large}, exact {right}",
        pts.len()
    );
    assert_eq!(right, 0);
    assert!(no_occluders >= 3 && no_exteriors >= 10 && too_large >= 10);
}
