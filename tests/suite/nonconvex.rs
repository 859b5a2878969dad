//! Non-convex rooms (`[room] plan` + `height`, or a prism mesh): an L-shaped room against
//! its direct-light twin (the box room with a full-height block filling the missing
//! corner: f64 within 1e-9, direct and interreflected, with thick walls, a framed window,
//! an eave, a tower, the ground), the GPU against the CPU within the accuracy contract, an
//! L and a chamfered T against the independent brute force (which follows rays through the
//! plan's own walls), a prism mesh = the plan, scale and translation, VSC on a notch
//! facade that sees the other wing, windows in notch walls, objects cut at a notch
//! window's plane, a gabled L (a ceiling in several planes) against its hand-built twin
//! and the brute force, and every refusal the construction needs.

use crate::common::*;
use crate::gpu_support::gpu_or_skip;
use glam::{DVec2, DVec3};
use skylight::direct::{direct_illuminance, DirectScene};
use skylight::scene::Scene;
use std::path::PathBuf;

/// The L: a 10 × 10 m square less its 6 × 6 m corner at x, y > 4, 3 m high.
const L_PLAN: [(f64, f64); 6] = [
    (0.0, 0.0),
    (10.0, 0.0),
    (10.0, 4.0),
    (4.0, 4.0),
    (4.0, 10.0),
    (0.0, 10.0),
];

fn plan_toml(plan: &[(f64, f64)]) -> String {
    let corners: Vec<String> = plan
        .iter()
        .map(|(x, y)| format!("[{x:?}, {y:?}]"))
        .collect();
    format!("plan = [{}]\nheight = 3.0\n", corners.join(", "))
}

/// Everything but the room's shape: a CIE sky with ground, two windows (one framed) in
/// 0.25 m walls, a desk, an eave over the east window and a tower across the street.
fn furnishings() -> String {
    "reflectance = { floor = 0.3, ceiling = 0.8, walls = 0.5 }\n\
     wall_thickness = 0.25\n\n\
     [[window]]\npolygon = [[10, 1, 0.9], [10, 3, 0.9], [10, 3, 2.4], [10, 1, 2.4]]\n\
     transmittance = 0.8\nframe = { width = 0.05, mullions = 1, transoms = 1 }\n\n\
     [[window]]\npolygon = [[0.5, 10, 1], [3, 10, 1], [3, 10, 2.5], [0.5, 10, 2.5]]\n\n\
     [[object]]\nname = \"desk\"\nbox = { min = [1, 1, 0], max = [2.5, 2, 0.75] }\nreflectance = 0.4\n\n\
     [[exterior]]\nname = \"eave\"\nbox = { min = [10.25, 0.5, 2.6], max = [11.2, 3.5, 2.75] }\nluminance = 40\n\n\
     [[exterior]]\nname = \"tower\"\nbox = { min = [15, -4, 0], max = [19, 6, 14] }\nluminance = 90\n\n\
     [[exterior]]\nname = \"house\"\nbox = { min = [-3, 14, 0], max = [6, 18, 6] }\nluminance = 250\n"
        .to_string()
}

fn header() -> &'static str {
    "[sky]\nmodel = \"cie-overcast\"\nluminance = 1000\n\n[ground]\nreflectance = 0.2\n\n[room]\n"
}

fn l_room(extra: &str) -> Scene {
    scene(
        "l-room",
        &format!("{}{}{}{extra}", header(), plan_toml(&L_PLAN), furnishings()),
    )
}

/// The twin: the 10 × 10 m box with the missing corner filled by an interior block of the
/// walls' reflectance.
fn l_twin(extra: &str) -> Scene {
    scene(
        "l-twin",
        &format!(
            "{}box = {{ min = [0, 0, 0], max = [10, 10, 3] }}\n{}\n\
             [[object]]\nname = \"filler\"\nbox = {{ min = [4, 4, 0], max = [10, 10, 3] }}\nreflectance = 0.5\n{extra}",
            header(),
            furnishings()
        ),
    )
}

/// Random points in the L (and on its floor, normal up), clear of the desk and of the
/// walls by 1 cm, with random normals.
fn l_points(count: usize, seed: u64) -> Vec<(DVec3, DVec3)> {
    let mut r = rng(seed);
    let mut out = Vec::new();
    while out.len() < count {
        let (x, y) = (0.01 + 9.98 * r.gen::<f64>(), 0.01 + 9.98 * r.gen::<f64>());
        if (x > 3.99 && y > 3.99) || (0.99..=2.51).contains(&x) && (0.99..=2.01).contains(&y) {
            continue;
        }
        let floor = out.len() % 4 == 0;
        let z = if floor {
            0.0
        } else {
            0.01 + 2.98 * r.gen::<f64>()
        };
        out.push((
            v3(x, y, z),
            if floor { DVec3::Z } else { unit_vector(&mut r) },
        ));
    }
    out
}

#[test]
fn l_room_is_its_box_with_a_filler_block() {
    let (l, twin) = (l_room(""), l_twin(""));
    assert!(l.room.plan.is_some());
    let lit = same_direct_light(&l, &twin, &l_points(400, 1));
    assert!(lit > 100, "only {lit} points lit");
}

/// The work plane's margin along the notch walls: the lattice points kept are exactly
/// those whose square of half-side `margin` (axes-aligned) lies in the L, the inward
/// offset of a rectilinear plan with mitred corners, found here from the L's two
/// rectangles, with nothing of the grid's code; the points strictly inside the notch stay
/// listed as the notch object's; and the plane's area is the offset L's closed form
/// (10 − 2m)(4 − 2m) · 2 − (4 − 2m)², the no-sky line's area with it.
#[test]
fn grid_margin_keeps_clear_of_the_notch_walls() {
    use skylight::grid::{Grid, PlaneSpec, PointStatus};
    let l = l_room("");
    let tol = 1e-9;
    for margin in [0.5, 1.0, 0.3] {
        let spec = PlaneSpec {
            height: 0.85,
            spacing: 0.25,
            margin,
        };
        let grid = Grid::new(&l, &spec).unwrap();
        let in_rect = |q: DVec2, (x0, y0, x1, y1): (f64, f64, f64, f64)| {
            q.x >= x0 + margin - tol
                && q.x <= x1 - margin + tol
                && q.y >= y0 + margin - tol
                && q.y <= y1 - margin + tol
        };
        let kept =
            |q: DVec2| in_rect(q, (0.0, 0.0, 10.0, 4.0)) || in_rect(q, (0.0, 0.0, 4.0, 10.0));
        let in_notch = |q: DVec2| q.x > 4.0 + tol && q.y > 4.0 + tol;
        let notch_object = l.objects.len() - 1;
        let mut listed = std::collections::HashSet::new();
        for p in &grid.points {
            let q = p.p.truncate();
            if in_notch(q) {
                assert_eq!(p.status, PointStatus::InsideObject(notch_object), "{q}");
            } else {
                assert!(
                    kept(q),
                    "margin {margin}: {q} is within the margin of a wall"
                );
            }
            listed.insert(((q.x * 1e6).round() as i64, (q.y * 1e6).round() as i64));
        }
        let mut expected = 0;
        for j in 0..=40 {
            for i in 0..=40 {
                let q = DVec2::new(margin + i as f64 * 0.25, margin + j as f64 * 0.25);
                if kept(q) {
                    expected += 1;
                    assert!(
                        listed.contains(&((q.x * 1e6).round() as i64, (q.y * 1e6).round() as i64)),
                        "margin {margin}: {q} is missing"
                    );
                }
            }
        }
        assert!(expected > 100, "{expected}");
        let w = 4.0 - 2.0 * margin;
        let area = 2.0 * (10.0 - 2.0 * margin) * w - w * w;
        let plane = skylight::metrics::plane_sky::plane_area(&l, &grid);
        assert!(
            (plane - area).abs() <= 1e-9 * area,
            "margin {margin}: plane area {plane} m², offset L {area} m²"
        );
        if margin != 0.5 {
            continue;
        }
        // The no-sky line's region lies in the offset L: its area against the cells of a
        // 5 cm lattice of the offset L that see sky (within the cells the boundary cuts).
        let region = skylight::metrics::plane_sky::no_sky_line(&l, &grid).unwrap();
        let ds = DirectScene::new(&l);
        let (h, mut seen) = (0.05, 0usize);
        for j in 0..200 {
            for i in 0..200 {
                let q = DVec2::new((i as f64 + 0.5) * h, (j as f64 + 0.5) * h);
                let p = DVec3::new(q.x, q.y, 0.85);
                if kept(q) && direct_illuminance(&ds, p, DVec3::Z).sky > 0.0 {
                    seen += 1;
                }
            }
        }
        let cells = seen as f64 * h * h;
        assert!(
            (region.area_m2 - cells).abs() <= 1.0,
            "sky seen from {} m² of the plane, from {cells} m² of 5 cm cells",
            region.area_m2
        );
        assert!((region.plane_area_m2 - area).abs() <= 1e-9 * area);
        let relaxed = |q: DVec2| {
            [DVec2::ZERO, DVec2::X, DVec2::Y, -DVec2::X, -DVec2::Y]
                .iter()
                .any(|d| kept(q + *d * 1e-6))
        };
        for &(a, b) in &region.boundary {
            assert!(
                relaxed(a) && relaxed(b),
                "the no-sky line runs within the margin: {a} – {b}"
            );
        }
        assert!(!region.boundary.is_empty());
    }
}

#[test]
fn l_room_interreflection_is_its_twins() {
    let ir = "\n[interreflection]\nbounces = 2\npatch_size = 0.75\n";
    let quiet = |_: &str, _: u64, _: u64| {};
    let sl = skylight::radiosity::Solution::solve(&l_room(ir), quiet).unwrap();
    let st = skylight::radiosity::Solution::solve(&l_twin(ir), quiet).unwrap();
    let mut seen = 0.0;
    for (p, n) in l_points(40, 2) {
        let (a, b) = (sl.indirect_exact(p, n), st.indirect_exact(p, n));
        assert!(
            rel(a, b, 0.1) <= 1e-9,
            "at {p} normal {n}: L {a} lx, twin {b} lx"
        );
        seen += b;
    }
    assert!(
        seen > 40.0,
        "the indirect light is {seen} lx over 40 points"
    );
}

#[test]
fn l_room_gpu_matches_cpu() {
    let Some(ctx) = gpu_or_skip("nonconvex::l_room_gpu_matches_cpu") else {
        return;
    };
    // The L, the L with a shed standing in its notch (an exterior inside the hull), and
    // the L under a mono-pitch roof (a mesh).
    let d = dir("gpu");
    std::fs::write(d.join("l.obj"), l_obj_sloped(1.0, 0.05)).unwrap();
    std::fs::write(
        d.join("sloped.toml"),
        format!("{}mesh = \"l.obj\"\n{}", header(), furnishings()),
    )
    .unwrap();
    let sloped = skylight::scene::load(&d.join("sloped.toml")).unwrap();
    for l in [l_room(""), l_room(SHED), sloped] {
        gpu_matches_f64(&ctx, &l, &l_points(300, 3));
    }
}

/// The GPU's direct light at `pts` against the f64 reference: every unflagged sample
/// within the accuracy contract (1e-4 relative where E > 1e-7 E_h, else 1e-7 E_h), and at
/// most a fifth of them flagged for the loop budget.
fn gpu_matches_f64(ctx: &skylight::gpu::GpuContext, l: &Scene, pts: &[(DVec3, DVec3)]) {
    let eval = skylight::gpu::GpuEvaluator::new(ctx, l);
    let (gpu, stats) = eval.evaluate_points(pts).unwrap();
    let dl = DirectScene::new(l);
    let e_h = l.sky.horizontal_illuminance();
    for (i, ((p, n), g)) in pts.iter().zip(&gpu).enumerate() {
        if stats.flagged.binary_search(&i).is_ok() {
            continue;
        }
        let e = direct_illuminance(&dl, *p, *n).total();
        let allowed = gpu_allowed(e, e_h);
        assert!(
            (g.total() - e).abs() <= allowed,
            "{} exteriors: at {p} normal {n}: GPU {} lx, f64 {e} lx",
            l.exteriors.len(),
            g.total()
        );
    }
    assert!(
        stats.overflowed * 5 <= pts.len(),
        "{} of {} samples flagged ({})",
        stats.overflowed,
        pts.len(),
        stats.flags
    );
}

/// A shed in the L's notch: an exterior object inside the room's convex hull, lit by its
/// own sky and ground light (reflectance).
const SHED: &str = "\n[[exterior]]\nname = \"shed\"\nbox = { min = [6, 6, 0], max = [8, 8, 4] }\nreflectance = 0.3\n";

/// An exterior in a notch: no window sees it (all are on the hull, the notch on the room's
/// side of every hull plane), so the light inside is the L's without it (f64 1e-9); it
/// obstructs a VSC point on the notch's facade exactly as in the twin of the east wing
/// with the north wing and the shed as exteriors; and it may not reach into the room.
#[test]
fn an_exterior_in_a_notch_obstructs_outside_and_is_unseen_inside() {
    let (l, with_shed) = (l_room(""), l_room(SHED));
    assert!(with_shed
        .exteriors
        .iter()
        .any(|e| e.name.starts_with("shed")));
    let lit = same_direct_light(&l, &with_shed, &l_points(300, 6));
    assert!(lit > 100, "only {lit} points lit");

    let vsc = |s: &Scene, p: DVec3| {
        skylight::metrics::vsc::VscScene::new(s)
            .unwrap()
            .vsc_percent(p, DVec3::Y)
    };
    let twin = scene(
        "l-shed-twin",
        &format!(
            "[room]\nbox = {{ min = [0, 0, 0], max = [10, 4, 3] }}\nreflectance = 0.5\n\n\
             [[exterior]]\nbox = {{ min = [0, 4, 0], max = [4, 10, 3] }}\nluminance = 0\n{SHED}"
        ),
    );
    // Without the furnishings' exteriors, so that the twin needs none of them.
    let plain = |rest: &str| {
        scene(
            "l-shed",
            &format!("[room]\n{}reflectance = 0.5\n{rest}", plan_toml(&L_PLAN)),
        )
    };
    let (bare_l, shed_l) = (plain(""), plain(SHED));
    for x in [4.5, 6.5, 9.0] {
        let p = v3(x, 4.0, 1.5);
        let (a, b, bare) = (vsc(&shed_l, p), vsc(&twin, p), vsc(&bare_l, p));
        assert!(rel(a, b, 1e-6) <= 1e-9, "at {p}: L {a} %, twin {b} %");
        assert!(
            a < bare - 0.5,
            "at {p}: the shed hides nothing ({a} % against {bare} %)"
        );
    }
    // The shed's faces get their own sky and ground light, past the L's wings as past the
    // twin's room and north wing (no [sky] or [ground]: the defaults, in both).
    let shed_faces = |s: &Scene| -> Vec<(f64, f64)> {
        s.exteriors
            .iter()
            .filter(|e| e.name.starts_with("shed"))
            .map(|e| (e.luminance, e.luminance_back))
            .collect()
    };
    let (fl, ft) = (shed_faces(&shed_l), shed_faces(&twin));
    assert_eq!(fl.len(), 6);
    for (a, b) in fl.iter().zip(&ft) {
        assert!(
            rel(a.0, b.0, 1e-6) <= 1e-9 && rel(a.1, b.1, 1e-6) <= 1e-9,
            "shed face: L {a:?}, twin {b:?} cd/m²"
        );
    }
    assert!(fl.iter().any(|f| f.0 > 0.0));

    let bad = format!(
        "{}{}{}\n[[exterior]]\nname = \"intruder\"\nbox = {{ min = [3, 6, 0], max = [8, 8, 2] }}\nluminance = 5\n",
        header(),
        plan_toml(&L_PLAN),
        furnishings()
    );
    let m = refused(&bad);
    assert!(
        m.contains("intruder") && m.contains("intersects the room"),
        "{m}"
    );
}

/// The exact value against the brute force at a few points, each within 4.5 standard
/// errors plus 0.2 % (the estimator's own bias at edges is far below that).
fn against_brute(scene: &Scene, plan: &[(f64, f64)], pts: &[(DVec3, DVec3)], rays: usize) {
    let corners: Vec<DVec2> = plan.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
    let brute = BruteScene::with_plan(scene, &corners, 0.0, 3.0);
    let ds = DirectScene::new(scene);
    agrees_with_brute(&ds, &brute, pts, rays, 7, "");
}

/// The exact direct illuminance of `ds` at each of `pts` (point, normal) agrees with the
/// brute force's estimate from `rays` rays (seed `seed`) within 4.5 standard errors plus
/// 0.2 % (`label` opens the message); returns the exact values.
fn agrees_with_brute(
    ds: &DirectScene,
    brute: &BruteScene,
    pts: &[(DVec3, DVec3)],
    rays: usize,
    seed: u64,
    label: &str,
) -> Vec<f64> {
    let est = brute.estimate_all(pts, rays, seed);
    pts.iter()
        .zip(&est)
        .map(|((p, n), m)| {
            let e = direct_illuminance(ds, *p, *n).total();
            assert!(
                (e - m.total).abs() <= 4.5 * m.total_se + 2e-3 * e + 1e-6,
                "{label}at {p} normal {n}: exact {e} lx, brute force {} ± {} lx",
                m.total,
                m.total_se
            );
            e
        })
        .collect()
}

/// The patches' point factors of `scene` (0.75 m patches) partition each hemisphere into
/// patches and windows within 1e-9: a hole where a face is seen, or a covered part kept,
/// would break it.
fn form_factors_close(scene: &Scene, label: &str) {
    let quiet = |_: &str, _: u64, _: u64| {};
    let enc = skylight::radiosity::Enclosure::build(scene, 0.75, &quiet).unwrap();
    let raw = enc.form_factors.stats.raw_closure_error;
    assert!(raw < 1e-9, "{label}raw closure error {raw}");
}

#[test]
fn l_room_against_the_brute_force() {
    let l = l_room("");
    // Points whose light the notch walls cut: the far end of each wing, looking at the
    // other wing's window, and points in the corner between the wings.
    let pts = [
        (v3(1.0, 8.0, 1.2), unit(1.0, -0.6, 0.2)),
        (v3(8.0, 1.0, 1.5), unit(-0.3, 1.0, 0.0)),
        (v3(3.5, 3.5, 0.0), DVec3::Z),
        (v3(2.0, 6.0, 2.0), unit(1.0, 0.0, 0.0)),
        (v3(9.0, 2.0, 0.8), unit(1.0, 0.2, 0.3)),
    ];
    against_brute(&l, &L_PLAN, &pts, 400_000);
    // The notch matters at the first point: the hull without its notch block (the room a
    // convex-only construction would compute) is far off there.
    let hull: Vec<DVec2> = [
        (0.0, 0.0),
        (10.0, 0.0),
        (10.0, 4.0),
        (4.0, 10.0),
        (0.0, 10.0),
    ]
    .iter()
    .map(|&(x, y)| DVec2::new(x, y))
    .collect();
    let open = BruteScene::with_plan(&l, &hull, 0.0, 3.0).estimate(pts[0].0, pts[0].1, 200_000, 3);
    let e = direct_illuminance(&DirectScene::new(&l), pts[0].0, pts[0].1).total();
    assert!(
        (open.total - e).abs() > 6.0 * open.total_se + 0.05 * e,
        "the notch changes nothing at {}: {e} lx against {} lx without it",
        pts[0].0,
        open.total
    );
}

#[test]
fn chamfered_t_room_against_the_brute_force() {
    // A T whose stem meets the bar in a 45° chamfer on one side: two notches, one of them
    // not axis-aligned.
    let t: [(f64, f64); 9] = [
        (0.0, 6.0),
        (0.0, 9.0),
        (12.0, 9.0),
        (12.0, 6.0),
        (8.0, 6.0),
        (8.0, 0.0),
        (4.0, 0.0),
        (4.0, 4.0),
        (2.0, 6.0),
    ];
    let toml = format!(
        "[sky]\nluminance = 1000\n\n[ground]\nreflectance = 0.25\n\n[room]\n{}\
         reflectance = 0.5\n\n\
         [[window]]\npolygon = [[5, 0, 0.8], [7, 0, 0.8], [7, 0, 2.2], [5, 0, 2.2]]\n\n\
         [[window]]\npolygon = [[12, 6.5, 1], [12, 8.5, 1], [12, 8.5, 2.5], [12, 6.5, 2.5]]\n\n\
         [[window]]\npolygon = [[1, 9, 3], [3, 9, 3], [3, 7, 3], [1, 7, 3]]\n\n\
         [[exterior]]\nbox = {{ min = [3, -8, 0], max = [9, -5, 9] }}\nluminance = 200\n",
        plan_toml(&t)
    );
    let s = scene("t-room", &toml);
    assert!(s.room.plan.as_ref().unwrap().notches.len() >= 2);
    let pts = [
        (v3(1.0, 6.5, 1.0), unit(1.0, -1.0, 0.0)),
        (v3(6.0, 1.0, 0.0), DVec3::Z),
        (v3(3.0, 6.2, 1.5), unit(1.0, -1.0, 0.3)),
        (v3(10.0, 7.5, 0.0), DVec3::Z),
        (v3(6.0, 7.0, 2.9), unit(0.0, 0.0, -1.0)),
    ];
    against_brute(&s, &t, &pts, 400_000);
}

fn dir(test: &str) -> PathBuf {
    scratch_dir("nonconvex", test)
}

/// The L as an OBJ prism in `scale`-units: a floor of two faces, a ceiling of one, and
/// one quad per wall; with `slope` ≠ 0 the ceiling rises by that per metre of x (a mono-
/// pitch roof: every face still planar, but no prism).
fn l_obj_sloped(scale: f64, slope: f64) -> String {
    let n = L_PLAN.len();
    let mut s = String::from("o lroom\n");
    for top in [false, true] {
        for (x, y) in L_PLAN {
            let z = if top { 3.0 + slope * x } else { 0.0 };
            s += &format!("v {:?} {:?} {:?}\n", x * scale, y * scale, z * scale);
        }
    }
    s += "g floor\nf 1 6 5 4\nf 1 4 3 2\ng ceiling\nf 7 8 9 10 11 12\ng walls\n";
    for i in 0..n {
        let j = (i + 1) % n;
        s += &format!("f {} {} {} {}\n", i + 1, j + 1, n + j + 1, n + i + 1);
    }
    s
}

fn l_obj(scale: f64) -> String {
    l_obj_sloped(scale, 0.0)
}

#[test]
fn prism_mesh_room_is_the_plan_room() {
    let d = dir("mesh");
    std::fs::write(d.join("l.obj"), l_obj(1.0)).unwrap();
    std::fs::write(d.join("l-mm.obj"), l_obj(1000.0)).unwrap();
    let plan = l_room("");
    let pts = l_points(150, 4);
    for (file, units) in [("l.obj", ""), ("l-mm.obj", "units = \"mm\"\n")] {
        let path = d.join("scene.toml");
        std::fs::write(
            &path,
            format!("{}mesh = \"{file}\"\n{units}{}", header(), furnishings()),
        )
        .unwrap();
        let mesh = skylight::scene::load(&path).unwrap();
        eprintln!("{file}");
        same_direct_light(&plan, &mesh, &pts);
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// The L under a mono-pitch roof (ceiling z = 3 + 0.05 x, from an OBJ mesh): its twin is
/// the 10 × 10 m room under the same roof with a filler block up to the roof in the
/// missing corner (f64 1e-9, direct light, thick walls, frames, exteriors); the
/// independent brute force follows rays through the L's own walls and sloped ceiling;
/// moved and scaled, the ceiling plane moves with it.
#[test]
fn sloped_l_room_is_its_sloped_twin_and_the_brute_force() {
    let d = dir("sloped");
    std::fs::write(d.join("l.obj"), l_obj_sloped(1.0, 0.05)).unwrap();
    let path = d.join("scene.toml");
    std::fs::write(
        &path,
        format!("{}mesh = \"l.obj\"\n{}", header(), furnishings()),
    )
    .unwrap();
    let l = skylight::scene::load(&path).unwrap();
    let plan = l.room.plan.as_ref().expect("a non-convex room");
    assert!((plan.ceiling_slope - DVec2::new(0.05, 0.0)).length() < 1e-12);
    assert!((plan.ceiling - 3.0).abs() < 1e-12);
    let twin_text = format!(
            "{}polyhedron = {{ vertices = [[0,0,0],[10,0,0],[10,10,0],[0,10,0],[0,0,3],[10,0,3.5],[10,10,3.5],[0,10,3]], \
             faces = [[0,3,2,1],[4,5,6,7],[0,1,5,4],[1,2,6,5],[2,3,7,6],[3,0,4,7]] }}\n{}\n\
             [[object]]\nname = \"filler\"\npolyhedron = {{ vertices = [[4,4,0],[10,4,0],[10,10,0],[4,10,0],[4,4,3.2],[10,4,3.5],[10,10,3.5],[4,10,3.2]], \
             faces = [[0,3,2,1],[4,5,6,7],[0,1,5,4],[1,2,6,5],[2,3,7,6],[3,0,4,7]] }}\nreflectance = 0.5\n",
        header(),
        furnishings()
    );
    let twin = scene("l-sloped-twin", &twin_text);
    let lit = same_direct_light(&l, &twin, &l_points(300, 8));
    assert!(lit > 100, "only {lit} points lit");
    // The interreflected light sees the sloped ceiling too.
    let ir = "\n[interreflection]\nbounces = 2\npatch_size = 0.75\n";
    std::fs::write(
        &path,
        format!("{}mesh = \"l.obj\"\n{}{ir}", header(), furnishings()),
    )
    .unwrap();
    let l_ir = skylight::scene::load(&path).unwrap();
    let twin_ir = scene("l-sloped-twin-ir", &format!("{}{ir}", twin_text));
    let quiet = |_: &str, _: u64, _: u64| {};
    let sl = skylight::radiosity::Solution::solve(&l_ir, quiet).unwrap();
    let st = skylight::radiosity::Solution::solve(&twin_ir, quiet).unwrap();
    for (p, n) in l_points(30, 10) {
        let (a, b) = (sl.indirect_exact(p, n), st.indirect_exact(p, n));
        assert!(
            rel(a, b, 0.1) <= 1e-9,
            "indirect at {p} normal {n}: L {a} lx, twin {b} lx"
        );
    }

    let corners: Vec<DVec2> = L_PLAN.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
    let brute = BruteScene::with_sloped_plan(&l, &corners, 0.0, (3.0, DVec2::new(0.05, 0.0)));
    // Near the high end of the ceiling, looking up at it and at the window beside it.
    let pts = [
        (v3(9.0, 2.0, 3.2), unit(-1.0, 0.0, 0.3)),
        (v3(1.0, 9.0, 2.8), unit(0.0, 1.0, 0.2)),
        (v3(8.0, 3.5, 1.0), unit(1.0, 0.0, 0.0)),
        (v3(2.0, 6.0, 0.0), DVec3::Z),
    ];
    let ds = DirectScene::new(&l);
    agrees_with_brute(&ds, &brute, &pts, 200_000, 9, "");
    assert!(
        pts.iter().any(|(p, _)| p.z > 3.0),
        "a point above the lowest ceiling"
    );

    let offset = v3(-250.0, 1300.0, 7.5);
    let moved = l.scaled(1e-2).translated(offset);
    let mp = moved.room.plan.as_ref().unwrap();
    for &c in &corners {
        let here = plan.ceiling_at(c);
        let there = mp.ceiling_at(c * 1e-2 + offset.truncate());
        assert!(
            (there - (here * 1e-2 + offset.z)).abs() < 1e-9,
            "{c}: {there}"
        );
    }
    let (dl, dm) = (DirectScene::new(&l), DirectScene::new(&moved));
    for (p, n) in l_points(40, 9) {
        let a = direct_illuminance(&dl, p, n).total();
        let b = direct_illuminance(&dm, p * 1e-2 + offset, n).total();
        assert!(rel(a, b, 1.0) <= 1e-9, "at {p}: {a} against {b} lx");
    }
}

#[test]
fn scaled_and_moved_l_rooms_give_the_same_light() {
    for l in [l_room(""), notch_window_l("")] {
        let dl = DirectScene::new(&l);
        let offset = v3(1234.5, -987.25, 3.0);
        for (factor, shift) in [(1e-3, DVec3::ZERO), (1e3, DVec3::ZERO), (1.0, offset)] {
            let moved = l.scaled(factor).translated(shift);
            let dm = DirectScene::new(&moved);
            for (p, n) in l_points(60, 5) {
                let a = direct_illuminance(&dl, p, n).total();
                let b = direct_illuminance(&dm, p * factor + shift, n).total();
                assert!(
                    rel(a, b, 1.0) <= 1e-9,
                    "×{factor} +{shift} at {p}: {a} against {b} lx"
                );
            }
        }
    }
}

#[test]
fn vsc_on_a_notch_facade_sees_the_other_wing() {
    // The facade y = 4 of the L's east wing faces the notch; the north wing (x < 4)
    // obstructs its sky to the west. Twin: the east wing as the room and the north wing
    // as an exterior box (VSC counts exteriors as obstruction only).
    let plain = "[room]\n".to_string();
    let l = scene(
        "l-vsc",
        &format!("{plain}{}reflectance = 0.5\n", plan_toml(&L_PLAN)),
    );
    let twin = scene(
        "l-vsc-twin",
        "[room]\nbox = { min = [0, 0, 0], max = [10, 4, 3] }\nreflectance = 0.5\n\n\
         [[exterior]]\nbox = { min = [0, 4, 0], max = [4, 10, 3] }\nluminance = 0\n",
    );
    let (vl, vt) = (
        skylight::metrics::vsc::VscScene::new(&l).unwrap(),
        skylight::metrics::vsc::VscScene::new(&twin).unwrap(),
    );
    for x in [4.5, 6.0, 9.0] {
        let (p, n) = (v3(x, 4.0, 1.5), DVec3::Y);
        let (a, b) = (vl.vsc_percent(p, n), vt.vsc_percent(p, n));
        assert!(rel(a, b, 1e-6) <= 1e-9, "at {p}: L {a} %, twin {b} %");
        assert!(a < 39.0, "at {p}: {a} % is the unobstructed value");
    }
}

#[test]
fn reflectance_exteriors_see_the_l_not_its_hull() {
    // The tower's luminance is its own sky and ground light, obstructed by the room: by
    // the L's two wings, not by its convex hull. Twin: the east wing as the room and the
    // north wing as a black exterior box, which obstructs alike (and no window sees it).
    let rest = "reflectance = 0.5\n\n\
        [[window]]\npolygon = [[10, 1, 0.9], [10, 3, 0.9], [10, 3, 2.4], [10, 1, 2.4]]\n\n\
        [[exterior]]\nname = \"tower\"\nbox = { min = [12, 2, 0], max = [14, 12, 9] }\nreflectance = 0.35\n";
    let head = "[sky]\nmodel = \"cie-overcast\"\nluminance = 1000\n\n[ground]\nreflectance = 0.2\n\n[room]\n";
    let l = scene("l-light", &format!("{head}{}{rest}", plan_toml(&L_PLAN)));
    let twin = scene(
        "l-light-twin",
        &format!(
            "{head}box = {{ min = [0, 0, 0], max = [10, 4, 3] }}\n{rest}\n\
             [[exterior]]\nname = \"north wing\"\nbox = {{ min = [0, 4, 0], max = [4, 10, 3] }}\nluminance = 0\n"
        ),
    );
    let faces = |s: &Scene| -> Vec<(String, f64, f64)> {
        s.exteriors
            .iter()
            .filter(|e| e.name.starts_with("tower"))
            .map(|e| (e.name.clone(), e.luminance, e.luminance_back))
            .collect()
    };
    let (fl, ft) = (faces(&l), faces(&twin));
    assert_eq!(fl.len(), 6);
    for ((name, a, a_back), (_, b, b_back)) in fl.iter().zip(&ft) {
        assert!(
            rel(*a, *b, 1e-6) <= 1e-9 && rel(*a_back, *b_back, 1e-6) <= 1e-9,
            "{name}: L {a}/{a_back}, twin {b}/{b_back} cd/m²"
        );
    }
    // The hull would hide sky and ground from the tower's face that looks at the notch.
    let hull = scene(
        "l-light-hull",
        &format!("{head}polyhedron = {{ vertices = [[0,0,0],[10,0,0],[10,4,0],[4,10,0],[0,10,0],[0,0,3],[10,0,3],[10,4,3],[4,10,3],[0,10,3]], faces = [[0,4,3,2,1],[5,6,7,8,9],[0,1,6,5],[1,2,7,6],[2,3,8,7],[3,4,9,8],[4,0,5,9]] }}\n{rest}"),
    );
    let fh = faces(&hull);
    assert!(
        fl.iter()
            .zip(&fh)
            .any(|(a, b)| rel(a.1, b.1, 1e-6) > 1e-4 || rel(a.2, b.2, 1e-6) > 1e-4),
        "the hull gives the tower the same light: {fl:?}"
    );
}

/// The message of a scene that must be refused.
fn refused(toml: &str) -> String {
    match skylight::scene::parse_str(toml, std::path::Path::new("bad.toml")) {
        Ok(_) => panic!("accepted:\n{toml}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_non_convex_rooms_are_refused() {
    let room = |shape: &str, rest: &str| format!("[room]\n{shape}reflectance = 0.5\n{rest}");
    let l = plan_toml(&L_PLAN);
    let cases: Vec<(String, &str)> = vec![
        (
            room("plan = [[0, 0], [4, 4], [4, 0], [0, 4]]\nheight = 3\n", ""),
            "crosses itself",
        ),
        (room("box = { min = [0, 0, 0], max = [1, 1, 1] }\nheight = 3\n", ""), "apply to a `plan` only"),
        (
            room(&format!("box = {{ min = [0, 0, 0], max = [1, 1, 1] }}\n{l}"), ""),
            "more than one shape",
        ),
        (room("plan = [[0, 0], [4, 0], [0, 4]]\n", ""), "height"),
        (
            room(&l, "[[window]]\npolygon = [[9.5, 4.5, 1], [8.5, 5.5, 1], [8.5, 5.5, 2], [9.5, 4.5, 2]]\n"),
            "over a notch",
        ),
        (
            room(&l, "[[object]]\nbox = { min = [3, 3, 0], max = [5, 5, 1] }\nreflectance = 0.2\n"),
            "room notch 0",
        ),
        (
            // An exterior in a notch is fine; one that reaches into the room is not.
            room(&l, "[[exterior]]\nbox = { min = [3, 5, 0], max = [6, 6, 1] }\nluminance = 10\n"),
            "intersects the room",
        ),
        (
            room(
                &l,
                "[camera]\neye = [6, 5, 1.5]\nlook_at = [1, 1, 1]\nwidth = 8\nheight = 8\nfov_deg = 60\n",
            ),
            "room notch",
        ),
    ];
    for (toml, wanted) in cases {
        let msg = refused(&toml);
        assert!(
            msg.contains(wanted),
            "wanted {wanted:?} in: {msg}\n--- scene ---\n{toml}"
        );
    }
}

#[test]
fn non_prism_meshes_and_notch_points_are_refused() {
    let d = dir("refused");
    // An L on a sloped floor: not a plan extruded from a level floor.
    let sloped: String = l_obj_sloped(1.0, 0.05)
        .lines()
        .map(|line| match line.split(' ').collect::<Vec<_>>()[..] {
            // The floor's corners (z = 0) on the plane z = 0.02 y.
            ["v", x, y, "0.0"] => format!("v {x} {y} {:?}\n", 0.02 * y.parse::<f64>().unwrap()),
            _ => format!("{line}\n"),
        })
        .collect();
    std::fs::write(d.join("sloped.obj"), sloped).unwrap();
    let path = d.join("sloped.toml");
    std::fs::write(&path, "[room]\nmesh = \"sloped.obj\"\nreflectance = 0.5\n").unwrap();
    let msg = skylight::scene::load(&path).err().unwrap().to_string();
    assert!(
        msg.contains("not supported yet") && msg.contains("sloped.obj"),
        "{msg}"
    );
    // A point in the notch: exit status 2, naming the line and the notch.
    let scene_path = d.join("l.toml");
    std::fs::write(
        &scene_path,
        format!(
            "[room]\n{}reflectance = 0.5\n\n[[window]]\npolygon = [[10, 1, 1], [10, 3, 1], [10, 3, 2], [10, 1, 2]]\n",
            plan_toml(&L_PLAN)
        ),
    )
    .unwrap();
    std::fs::write(
        d.join("p.csv"),
        "x,y,z,nx,ny,nz\n2,2,1,0,0,1\n7,7,1,0,0,1\n",
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_skylight"))
        .args([
            "points".as_ref(),
            scene_path.as_os_str(),
            "--points".as_ref(),
            d.join("p.csv").as_os_str(),
            "--backend".as_ref(),
            "cpu".as_ref(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("line 3") && err.contains("room notch"),
        "{err}"
    );
    // The grid keeps its margin from the notch walls too (grid_margin_keeps_clear_of_the_notch_walls).
    for margin in ["0.5", "0"] {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_skylight"))
            .args([
                "grid".as_ref(),
                scene_path.as_os_str(),
                "--margin".as_ref(),
                margin.as_ref(),
                "--backend".as_ref(),
                "cpu".as_ref(),
                "--json".as_ref(),
                d.join(format!("g{margin}.json")).as_os_str(),
            ])
            .output()
            .unwrap();
        assert_eq!(
            o.status.code(),
            Some(0),
            "--margin {margin}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// The L in 0.25 m walls with a framed window in its notch wall y = 4 (facing north into
/// the notch), a window in the hull's east wall, an eave over the notch window and a tower
/// standing in the notch,
/// a desk in the south wing, a cabinet in the west wing (wholly beyond the notch window's
/// plane: it cannot hide that window's light, the facade is met first) and the facade's
/// reflectance.
fn notch_window_l(extra: &str) -> Scene {
    scene("notch-window-l", &notch_window_l_toml(extra))
}

/// The text of [`notch_window_l`].
fn notch_window_l_toml(extra: &str) -> String {
    format!(
        "{}{}reflectance = {{ floor = 0.3, ceiling = 0.8, walls = 0.5 }}\n\
         facade_reflectance = 0.35\nwall_thickness = 0.25\n{NOTCH_WINDOW_FURNISHINGS}\
         [[object]]\nname = \"cabinet\"\nbox = {{ min = [1, 6, 0], max = [2, 8, 2] }}\nreflectance = 0.4\n{extra}",
        header(),
        plan_toml(&L_PLAN)
    )
}

/// What the notch-window L and its twin share.
const NOTCH_WINDOW_FURNISHINGS: &str = "\n\
     [[window]]\npolygon = [[6, 4, 1], [8, 4, 1], [8, 4, 2.2], [6, 4, 2.2]]\ntransmittance = 0.8\n\
     frame = { width = 0.05, mullions = 1 }\n\n\
     [[window]]\npolygon = [[10, 1, 0.9], [10, 3, 0.9], [10, 3, 2.4], [10, 1, 2.4]]\n\n\
     [[object]]\nname = \"desk\"\nbox = { min = [1, 1, 0], max = [2.5, 2, 0.75] }\nreflectance = 0.4\n\n\
     [[exterior]]\nname = \"eave\"\nbox = { min = [5.5, 4, 2.4], max = [8.5, 4.8, 2.55] }\nluminance = 40\n\n\
     [[exterior]]\nname = \"tower\"\nbox = { min = [7, 7, 0], max = [9, 9, 5] }\nluminance = 120\n";

/// The twin of the notch-window L's south wing: the 10 × 4 m box with both windows in its
/// hull, and the west wing as an exterior box showing the L's facade luminance (its wall
/// x = 4 is the only face of it seen through the window).
fn notch_window_twin(facade: f64) -> Scene {
    scene(
        "notch-window-twin",
        &format!(
            "{}box = {{ min = [0, 0, 0], max = [10, 4, 3] }}\n\
             reflectance = {{ floor = 0.3, ceiling = 0.8, walls = 0.5 }}\nwall_thickness = 0.25\n{NOTCH_WINDOW_FURNISHINGS}\
             [[exterior]]\nname = \"west wing\"\nbox = {{ min = [0, 4, 0], max = [4, 10, 3] }}\nluminance = {facade:?}\n",
            header()
        ),
    )
}

/// The L's facade luminance of each plan edge (0 for the hull's), for the brute force.
fn facade_per_edge(s: &Scene, plan: &[(f64, f64)]) -> Vec<f64> {
    let walls = &s.room.plan.as_ref().unwrap().walls;
    (0..plan.len())
        .map(|i| {
            let (a, b) = (plan[i], plan[(i + 1) % plan.len()]);
            let mid = v3(0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1), 1.5);
            walls
                .iter()
                .find(|w| {
                    w.solid.faces[0].plane.distance(mid).abs() < 1e-9
                        && w.solid
                            .vertices
                            .iter()
                            .any(|v| (v.truncate() - DVec2::new(a.0, a.1)).length() < 1e-9)
                })
                .map_or(0.0, |w| w.luminance)
        })
        .collect()
}

/// Random points in the L's south wing (y < 4), clear of the desk by 1 cm.
fn south_wing_points(count: usize, seed: u64) -> Vec<(DVec3, DVec3)> {
    l_points(4 * count, seed)
        .into_iter()
        .filter(|(p, _)| p.y < 3.99)
        .take(count)
        .collect()
}

#[test]
fn a_window_in_a_notch_wall_is_its_twins_and_the_brute_force() {
    let l = notch_window_l("");
    let plan = l.room.plan.as_ref().unwrap();
    // The framed notch window's two panes, then the east window.
    let in_notch: Vec<bool> = l.windows.iter().map(|w| w.notch_wall.is_some()).collect();
    assert_eq!(in_notch, [true, true, false]);
    // The facade wall x = 4 gets sky and ground light in the notch: less than an
    // unobstructed wall's ρ·(E_v sky + ground)/π, more than none.
    let lum = facade_per_edge(&l, &L_PLAN);
    let e_h = l.sky.horizontal_illuminance();
    let open_wall = 0.35 * (0.3961 * e_h + 0.5 * 0.2 * e_h) / std::f64::consts::PI;
    assert!(
        lum[3] > 0.2 * open_wall && lum[3] < open_wall,
        "facade x = 4: {lum:?} (open wall {open_wall})"
    );
    assert_eq!(plan.walls.len(), 2);
    // At every point of the south wing the light is the twin's (f64 1e-9) ...
    let twin = notch_window_twin(lum[3]);
    let pts = south_wing_points(300, 11);
    let lit = same_direct_light(&l, &twin, &pts);
    assert!(lit > 150, "only {lit} points lit");
    // ... and the notch window's light through it: from where its glass is seen (the
    // desk's and the cabinet's sides cannot hide it), against the brute force, which
    // follows rays out through the notch wall and meets the facade and the tower there.
    let corners: Vec<DVec2> = L_PLAN.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
    let brute = BruteScene::with_plan(&l, &corners, 0.0, 3.0).with_facade(lum.clone());
    let ds = DirectScene::new(&l);
    let probe = [
        (v3(8.0, 1.0, 1.5), unit(-0.4, 1.0, 0.1)),
        (v3(5.0, 2.0, 0.0), DVec3::Z),
        (v3(9.0, 3.5, 1.2), unit(-1.0, 0.3, 0.2)),
        (v3(2.0, 3.0, 1.0), unit(1.0, 1.0, 0.0)),
        (v3(9.5, 0.5, 1.2), unit(-1.0, 1.0, 0.0)),
    ];
    agrees_with_brute(&ds, &brute, &probe, 400_000, 5, "");
    // The facade is seen: with it black (the same rays) the light at the last point drops.
    let last = probe[probe.len() - 1];
    let lit = brute.estimate(last.0, last.1, 200_000, 6);
    let black = BruteScene::with_plan(&l, &corners, 0.0, 3.0).estimate(last.0, last.1, 200_000, 6);
    assert!(
        lit.total - black.total > 0.02 * lit.total,
        "the facade adds nothing at {}: {} lx, {} lx with it black",
        last.0,
        lit.total,
        black.total
    );
}

#[test]
fn a_window_in_a_notch_wall_on_the_gpu_and_in_the_interreflection() {
    let l = notch_window_l("\n[interreflection]\nbounces = 2\npatch_size = 0.75\n");
    // The window is a hole in the notch block's face: the patches leave it out, and the
    // light the room sends out through it is counted there.
    let quiet = |_: &str, _: u64, _: u64| {};
    let sol = skylight::radiosity::Solution::solve(&l, quiet).unwrap();
    let p = v3(5.0, 2.0, 0.0);
    let indirect = sol.indirect_exact(p, DVec3::Z);
    assert!(indirect > 0.0 && indirect.is_finite(), "{indirect}");
    // The point factors of every patch partition its hemisphere into patches and windows:
    // a window in a notch wall hidden by its notch's block, or covered by a patch, would
    // leave a hole in that partition or count it twice.
    let enc = skylight::radiosity::Enclosure::build(&l, 0.75, &quiet).unwrap();
    let raw = enc.form_factors.stats.raw_closure_error;
    assert!(raw < 1e-9, "raw closure error {raw}");
    let seen: f64 = enc
        .form_factors
        .to_windows
        .iter()
        .zip(enc.areas())
        .map(|(f, a)| f * a)
        .sum();
    // A_i F_i→win summed is the windows' area times their factor back to the room: every
    // pane sees only the room, so the sum is their area (reciprocity, of centroid factors).
    let glass: f64 = l
        .windows
        .iter()
        .map(|w| {
            (1..w.polygon.len() - 1)
                .map(|k| {
                    0.5 * (w.polygon[k] - w.polygon[0])
                        .cross(w.polygon[k + 1] - w.polygon[0])
                        .length()
                })
                .sum::<f64>()
        })
        .sum();
    assert!(
        (seen - glass).abs() < 0.02 * glass,
        "Σ A_i F_i→win = {seen} m² (glass {glass} m²)"
    );
    // `check` names the window's wall and the facade luminance seen through it.
    let text = skylight::output::summary::scene_summary(&l, &skylight::classify::classify(&l));
    assert!(
        text.contains("in notch wall 1 (outward normal +y)"),
        "{text}"
    );
    assert!(
        text.contains("notch wall 0: outward normal +x, 18 m²"),
        "{text}"
    );
    let Some(ctx) = gpu_or_skip("nonconvex::a_window_in_a_notch_wall_on_the_gpu") else {
        return;
    };
    // A camera in the south wing looking at the notch window: its pixels are window
    // pixels (not the notch block's face) on both paths, showing what is seen through it,
    // and the GPU frame is the CPU's.
    let mut seen = notch_window_l(
        "
[camera]
eye = [7, 1.5, 1.6]
look_at = [7, 4, 1.6]
width = 64
height = 48
fov_deg = 60
",
    );
    seen.interreflection.bounces = skylight::scene::Bounces::Fixed(0);
    let c = skylight::classify::classify(&seen);
    let cpu = skylight::render::render_cpu(&seen, &c, || {}).unwrap();
    let gpu = skylight::render::GpuRenderer::new(&ctx)
        .render(&seen, &c, None)
        .unwrap();
    let window = |f: &skylight::render::Frame| {
        f.pixels
            .iter()
            .filter(|p| p.kind == skylight::render::PixelKind::Window)
            .count()
    };
    assert!(window(&cpu) > 500, "{} window pixels", window(&cpu));
    let (mut differ, mut bright) = (0, 0);
    for (a, b) in cpu.pixels.iter().zip(&gpu.pixels) {
        if a.kind != b.kind || (a.luminance - b.luminance).abs() > 1e-3 * a.luminance.max(1.0) {
            differ += 1;
        }
        bright += usize::from(a.kind == skylight::render::PixelKind::Window && a.luminance > 1.0);
    }
    assert!(differ * 100 <= cpu.pixels.len(), "{differ} pixels differ");
    assert!(bright > 500, "{bright} bright window pixels");
    gpu_matches_f64(&ctx, &l, &l_points(300, 12));
}

#[test]
fn notch_window_rules_are_kept() {
    let l = plan_toml(&L_PLAN);
    let window = "[[window]]\npolygon = [[6, 4, 1], [8, 4, 1], [8, 4, 2], [6, 4, 2]]\n";
    let cases = [
        (format!("[room]\n{l}reflectance = 0.5\n{window}"), "facade_reflectance"),
        (
            "[room]\nbox = { min = [0, 0, 0], max = [4, 4, 3] }\nreflectance = 0.5\nfacade_reflectance = 0.3\n".to_string(),
            "this room is convex",
        ),
        (
            format!("[room]\n{l}reflectance = 0.5\nfacade_reflectance = 1.5\n"),
            "facade_reflectance",
        ),
        (
            // In the notch wall's plane, but past its end.
            format!(
                "[room]\n{l}reflectance = 0.5\nfacade_reflectance = 0.3\n\
                 [[window]]\npolygon = [[9, 4, 1], [11, 4, 1], [11, 4, 2], [9, 4, 2]]\n"
            ),
            "nor in a wall of one of the notches",
        ),
    ];
    for (toml, wanted) in cases {
        let msg = refused(&toml);
        assert!(
            msg.contains(wanted),
            "wanted {wanted:?} in: {msg}\n--- scene ---\n{toml}"
        );
    }
    // A comb of twelve teeth has 33 notch walls (three per gap); windows in 31 of them
    // are more than the 30 windowed walls allowed, refused before any block is cut.
    // A 23 × 2 m base with teeth x = 2k … 2k + 1 up to y = 4, gaps between them.
    let mut comb = vec![(0.0, 0.0), (23.0, 0.0), (23.0, 4.0), (22.0, 4.0)];
    for k in (0..11).rev() {
        let x = 2.0 * k as f64;
        comb.extend([(x + 2.0, 2.0), (x + 1.0, 2.0), (x + 1.0, 4.0), (x, 4.0)]);
    }
    let mut toml = format!(
        "[room]\n{}reflectance = 0.5\nfacade_reflectance = 0.3\n",
        plan_toml(&comb)
    );
    let mut walls = 0;
    for gap in 0..11 {
        let (a, b) = (2.0 * gap as f64 + 1.0, 2.0 * gap as f64 + 2.0);
        for poly in [
            format!(
                "[[{}, 2, 1], [{}, 2, 1], [{}, 2, 2], [{}, 2, 2]]",
                a + 0.2,
                b - 0.2,
                b - 0.2,
                a + 0.2
            ),
            format!("[[{a}, 2.5, 1], [{a}, 3.5, 1], [{a}, 3.5, 2], [{a}, 2.5, 2]]"),
            format!("[[{b}, 2.5, 1], [{b}, 3.5, 1], [{b}, 3.5, 2], [{b}, 2.5, 2]]"),
        ] {
            if walls < 31 {
                toml.push_str(&format!("\n[[window]]\npolygon = {poly}\n"));
                walls += 1;
            }
        }
    }
    let msg = refused(&toml);
    assert!(
        msg.contains("the windows lie in 31 of the room's faces inside its hull; at most 30"),
        "{msg}"
    );
}

/// A staircase plan whose notch is not convex: a window in the notch wall x = 6 (facing
/// east) looks into a notch that also reaches back over the room's side of its plane (the
/// step at x = 3 … 6, y = 6 … 10); the notch's blocks are cut at the window's plane, so
/// the part in front hides what it should and the open air beyond hides nothing. Against
/// the brute force, with the facade's light from its reflectance.
#[test]
fn a_window_looking_into_a_non_convex_notch_against_the_brute_force() {
    let z: [(f64, f64); 8] = [
        (0.0, 0.0),
        (10.0, 0.0),
        (10.0, 3.0),
        (6.0, 3.0),
        (6.0, 6.0),
        (3.0, 6.0),
        (3.0, 10.0),
        (0.0, 10.0),
    ];
    let toml = format!(
        "[sky]\nluminance = 1000\n\n[ground]\nreflectance = 0.25\n\n[room]\n{}\
         reflectance = 0.5\nfacade_reflectance = 0.3\n\n\
         [[window]]\npolygon = [[6, 3.5, 0.8], [6, 5.5, 0.8], [6, 5.5, 2.4], [6, 3.5, 2.4]]\n\n\
         [[exterior]]\nbox = {{ min = [12, 2, 0], max = [14, 12, 8] }}\nluminance = 150\n",
        plan_toml(&z)
    );
    let s = scene("z-room", &toml);
    let facade = facade_per_edge(&s, &z);
    // Lit where the window sees it: the wall y = 3 beyond the window's plane x = 6. The
    // window's own wall and those behind its plane cannot be seen through it and are not
    // computed (0).
    assert!(
        facade[2] > 0.0 && facade.iter().enumerate().all(|(i, l)| i == 2 || *l == 0.0),
        "{facade:?}"
    );
    let pts = [
        (v3(2.0, 2.0, 1.2), unit(1.0, 0.6, 0.1)),
        (v3(1.0, 8.0, 1.0), unit(1.0, -0.5, 0.0)),
        (v3(4.0, 4.5, 0.0), DVec3::Z),
        (v3(5.0, 1.0, 1.5), unit(0.5, 1.0, 0.2)),
    ];
    let corners: Vec<DVec2> = z.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
    let brute = BruteScene::with_plan(&s, &corners, 0.0, 3.0).with_facade(facade);
    let ds = DirectScene::new(&s);
    let exact = agrees_with_brute(&ds, &brute, &pts, 400_000, 9, "");
    let lit = exact.iter().filter(|&&e| e > 1.0).count();
    assert!(lit >= 3, "only {lit} points lit");
}

/// A notch whose far corner lies 1e-7 m on the room's side of the plane of the notch wall
/// that holds the window (a plan drawn slightly off square): below the length tolerance
/// but above the reach an object may have across that plane. The notch block is cut there
/// like any other, so the window's light is that of the square plan to ~1e-7, not hidden
/// by the whole block.
#[test]
fn a_notch_barely_across_a_window_wall_is_cut_too() {
    let toml = |x: f64| {
        format!(
            "[sky]\nluminance = 1000\n\n[room]\n\
             plan = [[0, 0], [10, 0], [10, 3], [6, 3], [6, 6], [{x:?}, 10], [0, 10]]\n\
             height = 3.0\nreflectance = 0.5\nfacade_reflectance = 0.3\n\n\
             [[window]]\npolygon = [[6, 3.5, 0.8], [6, 5.5, 0.8], [6, 5.5, 2.4], [6, 3.5, 2.4]]\n"
        )
    };
    let (off, square) = (
        scene("off-square", &toml(6.0 - 1e-7)),
        scene("square", &toml(6.0)),
    );
    let (a, b) = (DirectScene::new(&off), DirectScene::new(&square));
    for (p, n) in [
        (v3(2.0, 4.5, 1.2), unit(1.0, 0.2, 0.1)),
        (v3(4.0, 8.0, 0.0), DVec3::Z),
        (v3(1.0, 2.0, 1.5), unit(1.0, 0.5, 0.0)),
    ] {
        let (ea, eb) = (
            direct_illuminance(&a, p, n).total(),
            direct_illuminance(&b, p, n).total(),
        );
        assert!(eb > 1.0, "at {p}: {eb} lx");
        assert!(
            rel(ea, eb, 1.0) < 1e-5,
            "at {p} normal {n}: {ea} lx off square, {eb} lx square"
        );
    }
}

/// A desk and a shelf in the west wing reaching across the plane y = 4 of the notch
/// window's wall.
const ACROSS_THE_PLANE: &str = "\n\
     [[object]]\nname = \"long desk\"\nbox = { min = [1, 3, 0], max = [2, 5, 0.75] }\nreflectance = 0.4\n\n\
     [[object]]\nname = \"shelf\"\nbox = { min = [0.2, 3.2, 0], max = [0.6, 4.6, 2.5] }\nreflectance = 0.6\n";

/// The same two objects split at y = 4 by hand, each half a box of its own.
const SPLIT_BY_HAND: &str = "\n\
     [[object]]\nname = \"long desk\"\nbox = { min = [1, 3, 0], max = [2, 4, 0.75] }\nreflectance = 0.4\n\n\
     [[object]]\nname = \"long desk\"\nbox = { min = [1, 4, 0], max = [2, 5, 0.75] }\nreflectance = 0.4\n\n\
     [[object]]\nname = \"shelf\"\nbox = { min = [0.2, 3.2, 0], max = [0.6, 4, 2.5] }\nreflectance = 0.6\n\n\
     [[object]]\nname = \"shelf\"\nbox = { min = [0.2, 4, 0], max = [0.6, 4.6, 2.5] }\nreflectance = 0.6\n";

#[test]
fn an_object_across_a_notch_window_plane_is_cut_there() {
    let cut = notch_window_l(ACROSS_THE_PLANE);
    let by_hand = notch_window_l(SPLIT_BY_HAND);
    let pieces = |s: &Scene, name: &str| s.objects.iter().filter(|o| o.name == name).count();
    assert_eq!((pieces(&cut, "long desk"), pieces(&cut, "shelf")), (2, 2));
    // Each piece lies on one side of the plane: the one in front may hide the notch
    // window, the one beyond may not. The same light as the halves built by hand, at
    // random points of the room and where the desk's far half lies in the window's
    // direction (seen from low in the south wing's north-east corner, through the
    // window's lower panes and on past the wall x = 4 of the notch: the facade is met
    // there, so the far half hides nothing; kept whole, the desk would hide part of the
    // window).
    let mut pts = l_points(300, 21);
    pts.retain(|(p, _)| {
        cut.objects
            .iter()
            .all(|o| o.volume().plane_distance(*p) > 1e-2)
    });
    let probe = [
        (v3(9.9, 3.9, 2.0), unit(-1.0, 0.05, -0.3)),
        (v3(9.5, 3.8, 2.2), unit(-1.0, 0.1, -0.4)),
        (v3(0.5, 3.5, 0.0), DVec3::Z),
    ];
    pts.extend(probe);
    let lit = same_direct_light(&cut, &by_hand, &pts);
    assert!(lit > 100, "only {lit} points lit");
    // Against the brute force, which knows nothing of pieces (its rays meet the boxes).
    let corners: Vec<DVec2> = L_PLAN.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
    let brute =
        BruteScene::with_plan(&cut, &corners, 0.0, 3.0).with_facade(facade_per_edge(&cut, &L_PLAN));
    let ds = DirectScene::new(&cut);
    agrees_with_brute(&ds, &brute, &probe, 400_000, 22, "");
    // The cut lies inside the object: the two faces there cover each other (no patch
    // on either, the point factors still close), and a point on it is inside the desk.
    form_factors_close(&cut, "");
    let dir = scratch_dir("nonconvex", "cut-objects");
    std::fs::write(dir.join("l.toml"), notch_window_l_toml(ACROSS_THE_PLANE)).unwrap();
    std::fs::write(dir.join("p.csv"), "x,y,z,nx,ny,nz\n1.5,4.0,0.5,0,0,1\n").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_skylight"))
        .arg("points")
        .arg(dir.join("l.toml"))
        .arg("--points")
        .arg(dir.join("p.csv"))
        .arg("-o")
        .arg(dir.join("out.csv"))
        .args(["--backend", "cpu"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("inside object \"long desk\""), "{err}");
    // `check` says which objects were cut.
    let text = skylight::output::summary::scene_summary(&cut, &skylight::classify::classify(&cut));
    assert!(text.contains("cut at the plane of a notch wall"), "{text}");
    let Some(ctx) = gpu_or_skip("nonconvex::an_object_across_a_notch_window_plane_is_cut_there")
    else {
        return;
    };
    gpu_matches_f64(&ctx, &cut, &pts);
}

/// The L with a gabled south wing (eaves at z = 3 on y = 0 and y = 4, ridge at z = 4 on
/// y = 2, along x) and a west wing under a level ceiling at z = 3: a ceiling in three
/// planes, as an OBJ mesh (the west wall and the north slope hold the corners where the
/// wings meet).
const GABLED_L_OBJ: &str = "o gabled\n\
    v 0 0 0\nv 10 0 0\nv 10 4 0\nv 4 4 0\nv 4 10 0\nv 0 10 0\n\
    v 0 0 3\nv 10 0 3\nv 10 4 3\nv 4 4 3\nv 4 10 3\nv 0 10 3\nv 0 4 3\n\
    v 0 2 4\nv 10 2 4\n\
    g floor\nf 6 5 4 3 2 1\n\
    g walls\nf 1 2 8 7\nf 2 3 9 15 8\nf 3 4 10 9\nf 4 5 11 10\nf 5 6 12 11\nf 6 1 7 14 13 12\n\
    g ceiling\nf 7 8 15 14\nf 14 15 9 10 13\nf 13 10 11 12\n";

/// The gabled L's ceiling as triangles, for the brute force.
fn gabled_l_roof() -> Vec<[DVec3; 3]> {
    let quads = [
        [
            v3(0.0, 0.0, 3.0),
            v3(10.0, 0.0, 3.0),
            v3(10.0, 2.0, 4.0),
            v3(0.0, 2.0, 4.0),
        ],
        [
            v3(0.0, 2.0, 4.0),
            v3(10.0, 2.0, 4.0),
            v3(10.0, 4.0, 3.0),
            v3(0.0, 4.0, 3.0),
        ],
        [
            v3(0.0, 4.0, 3.0),
            v3(4.0, 4.0, 3.0),
            v3(4.0, 10.0, 3.0),
            v3(0.0, 10.0, 3.0),
        ],
    ];
    quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect()
}

/// What the gabled L and its twin share: windows in the gable end x = 10 (one high under
/// the ridge), in the south wall and in the west wing's north wall; a desk; a tower and a
/// house outside; the ground.
const GABLED_FURNISHINGS: &str = "\
     reflectance = { floor = 0.3, ceiling = 0.8, walls = 0.5 }\n\n\
     [[window]]\npolygon = [[10, 1, 1], [10, 3, 1], [10, 3, 2.5], [10, 1, 2.5]]\ntransmittance = 0.8\n\n\
     [[window]]\npolygon = [[10, 1.6, 3.05], [10, 2.4, 3.05], [10, 2.4, 3.5], [10, 1.6, 3.5]]\n\n\
     [[window]]\npolygon = [[5, 0, 0.9], [8, 0, 0.9], [8, 0, 2.4], [5, 0, 2.4]]\n\n\
     [[window]]\npolygon = [[0.5, 10, 1], [3, 10, 1], [3, 10, 2.5], [0.5, 10, 2.5]]\n\n\
     [[object]]\nname = \"desk\"\nbox = { min = [1, 1, 0], max = [2.5, 2, 0.75] }\nreflectance = 0.4\n\n\
     [[exterior]]\nname = \"tower\"\nbox = { min = [15, -4, 0], max = [19, 6, 14] }\nluminance = 90\n\n\
     [[exterior]]\nname = \"house\"\nbox = { min = [-3, 14, 0], max = [6, 18, 6] }\nluminance = 250\n";

/// The room mesh `obj` written to `d` as `STEM.obj` and loaded from `STEM.toml`: the
/// header, `[room] mesh = "STEM.obj"`, then `rest`.
fn mesh_room(d: &std::path::Path, stem: &str, obj: &str, rest: &str) -> Scene {
    std::fs::write(d.join(format!("{stem}.obj")), obj).unwrap();
    let path = d.join(format!("{stem}.toml"));
    std::fs::write(&path, format!("{}mesh = \"{stem}.obj\"\n{rest}", header())).unwrap();
    match skylight::scene::load(&path) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

/// The gabled L loaded from its mesh (written to `d`), with `extra` appended.
fn gabled_l(d: &std::path::Path, extra: &str) -> Scene {
    mesh_room(
        d,
        "gabled",
        GABLED_L_OBJ,
        &format!("{GABLED_FURNISHINGS}{extra}"),
    )
}

/// Scaled by 1e-3 and moved by about 2 km, `l` gives the same direct light at `pts`
/// (point and normal, mapped with it) within 1e-9.
fn moved_and_scaled_agree(l: &Scene, pts: &[(DVec3, DVec3)]) {
    let shift = v3(1e3, -2e3, 50.0);
    let a = DirectScene::new(l);
    for (s, scale, offset) in [
        (l.scaled(1e-3), 1e-3, DVec3::ZERO),
        (l.translated(shift), 1.0, shift),
    ] {
        let b = DirectScene::new(&s);
        for &(p, n) in pts {
            let (ea, eb) = (
                direct_illuminance(&a, p, n).total(),
                direct_illuminance(&b, p * scale + offset, n).total(),
            );
            assert!(rel(ea, eb, 1.0) <= 1e-9, "at {p}: {ea} against {eb}");
        }
    }
}

/// The gabled L's twin: the L as a plan 4 m high, with the space above the gabled
/// ceiling (two wedges) and above the west wing's ceiling (a box) filled by interior
/// objects of the ceiling's reflectance, written out by hand.
fn gabled_twin() -> Scene {
    let wedge = |a, b, c| wedge_x(0.0, 10.0, a, b, c);
    scene(
        "gabled-twin",
        &format!(
            "{}{}{GABLED_FURNISHINGS}\n\
             [[object]]\nname = \"south attic\"\npolyhedron = {}\nreflectance = 0.8\n\n\
             [[object]]\nname = \"north attic\"\npolyhedron = {}\nreflectance = 0.8\n\n\
             [[object]]\nname = \"west attic\"\nbox = {{ min = [0, 4, 3], max = [4, 10, 4] }}\nreflectance = 0.8\n",
            header(),
            plan_toml(&L_PLAN).replace("height = 3.0", "height = 4.0"),
            wedge((0.0, 3.0), (2.0, 4.0), (0.0, 4.0)),
            wedge((2.0, 4.0), (4.0, 3.0), (4.0, 4.0)),
        ),
    )
}

/// Random points in the gabled L (on its floor, in it, and on its ceiling's slopes,
/// facing down), clear of the desk.
fn gabled_points(count: usize, seed: u64) -> Vec<(DVec3, DVec3)> {
    let mut pts = l_points(count, seed);
    let mut r = rng(seed + 1);
    for pt in pts.iter_mut().take(count / 4) {
        let (x, y) = (0.01 + 9.98 * r.gen::<f64>(), 0.01 + 3.98 * r.gen::<f64>());
        let z = 3.0 + 0.5 * y.min(4.0 - y);
        let n = if y < 2.0 {
            unit(0.0, 1.0, -2.0)
        } else {
            unit(0.0, -1.0, -2.0)
        };
        *pt = (v3(x, y, z), n);
    }
    pts
}

#[test]
fn a_gabled_l_room_is_its_twin_and_the_brute_force() {
    let d = dir("gabled");
    let l = gabled_l(&d, "");
    let plan = l.room.plan.as_ref().unwrap();
    assert_eq!(
        (plan.notches.len(), plan.attics.len(), plan.roof.len()),
        (1, 3, 3)
    );
    // The room's pieces fill it: the plan times the height under each face.
    let volume: f64 = plan.pieces.iter().map(|p| p.volume()).sum();
    assert!(
        (volume - (64.0 * 3.0 + 40.0 * 0.5)).abs() < 1e-9,
        "{volume}"
    );
    // At every point the light is the twin's (f64 1e-9).
    let twin = gabled_twin();
    let pts = gabled_points(300, 31);
    let lit = same_direct_light(&l, &twin, &pts);
    assert!(lit > 200, "only {lit} points lit");
    // Against the independent brute force, which meets the test's own ceiling triangles.
    let corners: Vec<DVec2> = L_PLAN.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
    let brute = BruteScene::with_roof(&l, &corners, 0.0, gabled_l_roof());
    let ds = DirectScene::new(&l);
    let probe = [
        (v3(9.0, 2.0, 1.0), unit(1.0, 0.0, 0.3)),
        (v3(6.0, 1.0, 3.5), unit(0.0, 1.0, -2.0)),
        (v3(2.0, 8.0, 0.0), DVec3::Z),
        (v3(3.0, 3.0, 1.5), unit(1.0, -0.5, 0.2)),
        (v3(8.0, 3.0, 0.0), DVec3::Z),
        // High under the north slope, facing the west wing: its north window is hidden
        // by the space above the west wing's lower ceiling.
        (v3(1.0, 3.0, 3.4), unit(0.0, 1.0, -0.3)),
    ];
    agrees_with_brute(&ds, &brute, &probe, 400_000, 32, "");
    // Moved and scaled, the ceiling moves with it.
    moved_and_scaled_agree(&l, &pts[..60]);
    // The attic blocks have the ceiling's reflectance, and the point factors still close.
    let attic = l.objects.iter().find(|o| o.name == "room attic 0").unwrap();
    assert_eq!(attic.reflectance, 0.8);
    form_factors_close(&l, "");
    let text = skylight::output::summary::scene_summary(&l, &skylight::classify::classify(&l));
    assert!(
        text.contains("3–4 (a ceiling in 3 faces)") && text.contains("3 attic block(s)"),
        "{text}"
    );
    if let Some(ctx) = gpu_or_skip("nonconvex::a_gabled_l_room_is_its_twin_and_the_brute_force") {
        gpu_matches_f64(&ctx, &l, &pts);
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn gabled_l_rules_are_kept() {
    let d = dir("gabled-rules");
    let refused_with = |extra: &str| {
        std::fs::write(d.join("gabled.obj"), GABLED_L_OBJ).unwrap();
        let path = d.join("bad.toml");
        std::fs::write(
            &path,
            format!(
                "{}mesh = \"gabled.obj\"\n{GABLED_FURNISHINGS}{extra}",
                header()
            ),
        )
        .unwrap();
        match skylight::scene::load(&path) {
            Ok(_) => panic!("accepted: {extra}"),
            Err(e) => e.to_string(),
        }
    };
    // A roof light in the north slope (through it the west wing's roof is seen) and a
    // window in the notch wall y = 4 (the west wing's wall) see the room's own facade:
    // they need its reflectance.
    for window in [
        "\n[[window]]\npolygon = [[6, 2.5, 3.75], [8, 2.5, 3.75], [8, 3.5, 3.25], [6, 3.5, 3.25]]\n",
        "\n[[window]]\npolygon = [[6, 4, 1], [8, 4, 1], [8, 4, 2], [6, 4, 2]]\n",
    ] {
        let msg = refused_with(window);
        assert!(
            msg.contains("window[4]") && msg.contains("facade_reflectance"),
            "{msg}"
        );
    }
    // A window in the plane y = 4 reaching past the notch wall's end, over the opening
    // into the west wing: in no face of the room.
    let msg =
        refused_with("\n[[window]]\npolygon = [[3, 4, 1], [5, 4, 1], [5, 4, 2], [3, 4, 2]]\n");
    assert!(
        msg.contains("window[4]") && msg.contains("faces inside its hull"),
        "{msg}"
    );
    // A window in the gable end reaching above the ceiling's slope.
    let msg = refused_with(
        "\n[[window]]\npolygon = [[10, 0.2, 3.0], [10, 1.0, 3.0], [10, 1.0, 3.5], [10, 0.2, 3.5]]\n",
    );
    assert!(msg.contains("above the room's ceiling"), "{msg}");
    // An object reaching into the space above the ceiling.
    let msg = refused_with(
        "\n[[object]]\nname = \"tall cabinet\"\nbox = { min = [6, 0.2, 0], max = [7, 0.8, 3.4] }\nreflectance = 0.4\n",
    );
    assert!(
        msg.contains("tall cabinet") && msg.contains("room attic"),
        "{msg}"
    );
    // A work plane that meets the ceiling.
    let l = gabled_l(&d, "");
    let spec = skylight::grid::PlaneSpec {
        height: 3.2,
        ..Default::default()
    };
    let msg = skylight::grid::Grid::new(&l, &spec)
        .err()
        .unwrap()
        .to_string();
    assert!(msg.contains("meets the ceiling"), "{msg}");
    // A point above the ceiling (under the hull's top) is outside the room.
    std::fs::write(d.join("p.csv"), "x,y,z,nx,ny,nz\n5,0.5,3.5,0,0,-1\n").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_skylight"))
        .arg("points")
        .arg(d.join("gabled.toml"))
        .arg("--points")
        .arg(d.join("p.csv"))
        .arg("-o")
        .arg(d.join("out.csv"))
        .args(["--backend", "cpu"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("above its ceiling"), "{err}");
    // `compare`: one plan and one hull, but a ceiling in three planes against a level
    // one at the ridge's height, are different rooms.
    let level = scene(
        "level",
        &format!(
            "{}{}{GABLED_FURNISHINGS}",
            header(),
            plan_toml(&L_PLAN).replace("height = 3.0", "height = 4.0")
        ),
    );
    let msg = skylight::metrics::compare::sameness::check_same(&l, &level)
        .err()
        .unwrap()
        .to_string();
    assert!(msg.contains("its ceiling: 3 faces there, 1 here"), "{msg}");
    // An overhang: its underside faces down above the floor (no height field).
    let overhang = "v 0 0 0\nv 4 0 0\nv 4 0 2\nv 6 0 2\nv 6 0 3\nv 0 0 3\n\
                    v 0 4 0\nv 4 4 0\nv 4 4 2\nv 6 4 2\nv 6 4 3\nv 0 4 3\n\
                    f 1 2 3 4 5 6\nf 12 11 10 9 8 7\nf 7 8 2 1\nf 8 9 3 2\ng underside\nf 9 10 4 3\n\
                    g rest\nf 10 11 5 4\nf 11 12 6 5\nf 12 7 1 6\n";
    std::fs::write(d.join("overhang.obj"), overhang).unwrap();
    let path = d.join("overhang.toml");
    std::fs::write(
        &path,
        "[room]\nmesh = \"overhang.obj\"\nreflectance = 0.5\n",
    )
    .unwrap();
    let msg = skylight::scene::load(&path).err().unwrap().to_string();
    assert!(
        msg.contains("overhang.obj") && msg.contains("overhangs are not supported yet"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// The L's openings with a roof light in the south slope (whose plane has the whole room
/// below it), without the west wing's window: the gable end's (east wall's) window, the
/// south wall's, a desk, a tower and a house.
const ROOF_LIGHT_FURNISHINGS: &str = "\
     reflectance = { floor = 0.3, ceiling = 0.8, walls = 0.5 }\n\n\
     [[window]]\npolygon = [[10, 1, 1], [10, 3, 1], [10, 3, 2.5], [10, 1, 2.5]]\ntransmittance = 0.8\n\n\
     [[window]]\npolygon = [[5, 0, 0.9], [8, 0, 0.9], [8, 0, 2.4], [5, 0, 2.4]]\n\n\
     [[object]]\nname = \"desk\"\nbox = { min = [1, 1, 0], max = [2.5, 2, 0.75] }\nreflectance = 0.4\n\n\
     [[exterior]]\nname = \"tower\"\nbox = { min = [15, -4, 0], max = [19, 6, 14] }\nluminance = 90\n\n\
     [[exterior]]\nname = \"house\"\nbox = { min = [-3, 14, 0], max = [6, 18, 6] }\nluminance = 250\n";

/// The roof light in the south slope.
const ROOF_LIGHT: &str = "\n[[window]]\npolygon = [[4, 0.5, 3.25], [6, 0.5, 3.25], [6, 1.5, 3.75], [4, 1.5, 3.75]]\ntransmittance = 0.7\n";

/// The L with a hipped south wing: its ridge ends at x = 8 and a hip slopes down to the
/// east wall's eave (the west end keeps its gable).
const HIPPED_L_OBJ: &str = "o hipped\n\
    v 0 0 0\nv 10 0 0\nv 10 4 0\nv 4 4 0\nv 4 10 0\nv 0 10 0\n\
    v 0 0 3\nv 10 0 3\nv 10 4 3\nv 4 4 3\nv 4 10 3\nv 0 10 3\nv 0 4 3\n\
    v 0 2 4\nv 8 2 4\n\
    g floor\nf 6 5 4 3 2 1\n\
    g walls\nf 1 2 8 7\nf 2 3 9 8\nf 3 4 10 9\nf 4 5 11 10\nf 5 6 12 11\nf 6 1 7 14 13 12\n\
    g ceiling\nf 7 8 15 14\nf 8 9 15\nf 14 15 9 10 13\nf 13 10 11 12\n";

/// A roof light in the south slope of the L in `obj` (ridge ending at x = `ridge_end`),
/// against its twin (the south wing alone, a convex room whose slope holds the same
/// window: f64 1e-9 at every point of the wing), the brute force (`roof`: the test's own
/// ceiling triangles) and, on the GPU, the f64 path and a frame looking up at it.
fn roof_light_against_twins(name: &str, obj: &str, ridge_end: f64, roof: Vec<[DVec3; 3]>) {
    let d = dir(name);
    std::fs::write(d.join("l.obj"), obj).unwrap();
    let path = d.join("roof.toml");
    let toml = |extra: &str| {
        format!(
            "{}mesh = \"l.obj\"\n{ROOF_LIGHT_FURNISHINGS}{ROOF_LIGHT}{extra}",
            header()
        )
    };
    std::fs::write(&path, toml("")).unwrap();
    let l = skylight::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        l.windows[2].notch_wall.is_some(),
        "{name}: the roof light's face"
    );
    let wing = [
        v3(0.0, 0.0, 0.0),
        v3(10.0, 0.0, 0.0),
        v3(10.0, 4.0, 0.0),
        v3(0.0, 4.0, 0.0),
        v3(0.0, 0.0, 3.0),
        v3(10.0, 0.0, 3.0),
        v3(10.0, 4.0, 3.0),
        v3(0.0, 4.0, 3.0),
        v3(0.0, 2.0, 4.0),
        v3(ridge_end, 2.0, 4.0),
    ];
    let wing_faces: Vec<Vec<u32>> = if ridge_end == 10.0 {
        vec![
            vec![0, 3, 2, 1],
            vec![0, 1, 5, 4],
            vec![2, 3, 7, 6],
            vec![4, 5, 9, 8],
            vec![8, 9, 6, 7],
            vec![1, 2, 6, 9, 5],
            vec![3, 0, 4, 8, 7],
        ]
    } else {
        vec![
            vec![0, 3, 2, 1],
            vec![0, 1, 5, 4],
            vec![2, 3, 7, 6],
            vec![1, 2, 6, 5],
            vec![4, 5, 9, 8],
            vec![8, 9, 6, 7],
            vec![5, 6, 9],
            vec![3, 0, 4, 8, 7],
        ]
    };
    let wing_scene = |light: &str| {
        scene(
            name,
            &format!(
                "{}polyhedron = {}\n{ROOF_LIGHT_FURNISHINGS}{light}",
                header(),
                tpolyhedron(&wing, &wing_faces)
            ),
        )
    };
    let twin = wing_scene(ROOF_LIGHT);
    let mut pts = south_wing_points(300, 41);
    // Under the roof light, facing it, and high in the west, looking east through it
    // past the ridge's end (open air over a hip, a block's far part if it were not cut).
    let probe = [
        (v3(5.0, 1.0, 0.0), DVec3::Z),
        (v3(5.0, 3.0, 1.0), unit(0.0, -1.0, 1.0)),
        (v3(1.0, 1.0, 3.1), unit(1.0, 0.0, 0.1)),
    ];
    pts.extend(probe);
    let lit = same_direct_light(&l, &twin, &pts);
    assert!(lit > 200, "{name}: only {lit} points lit");
    // The roof light adds light: without it the floor under it gets less.
    let without = wing_scene("");
    let (with_e, without_e) = (
        direct_illuminance(&DirectScene::new(&l), probe[0].0, probe[0].1).total(),
        direct_illuminance(&DirectScene::new(&without), probe[0].0, probe[0].1).total(),
    );
    assert!(
        with_e > 1.2 * without_e,
        "{name}: {with_e} lx with the roof light, {without_e} without"
    );
    // Against the brute force, whose rays leave through the test's own ceiling triangles.
    let corners: Vec<DVec2> = L_PLAN.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
    let brute = BruteScene::with_roof(&l, &corners, 0.0, roof);
    let ds = DirectScene::new(&l);
    let mut far = probe.to_vec();
    far.push((v3(2.0, 6.0, 1.0), unit(0.3, -1.0, 0.6)));
    agrees_with_brute(&ds, &brute, &far, 400_000, 42, &format!("{name}: "));
    // The roof light is a hole in the attic block's face: the point factors close.
    form_factors_close(&l, &format!("{name}: "));
    let text = skylight::output::summary::scene_summary(&l, &skylight::classify::classify(&l));
    assert!(
        text.contains("a roof light, in the ceiling's roof-light face"),
        "{text}"
    );
    let Some(ctx) = gpu_or_skip("nonconvex::a_roof_light_in_a_gabled_or_hipped_l") else {
        return;
    };
    gpu_matches_f64(&ctx, &l, &pts);
    // Looking up at it: window pixels on both paths, the GPU frame the CPU's.
    std::fs::write(
        &path,
        toml("\n[camera]\neye = [5, 2.5, 1.2]\nlook_at = [5, 1, 3.5]\nwidth = 64\nheight = 48\nfov_deg = 70\n"),
    )
    .unwrap();
    let seen = skylight::scene::load(&path).unwrap();
    let c = skylight::classify::classify(&seen);
    let cpu = skylight::render::render_cpu(&seen, &c, || {}).unwrap();
    let gpu = skylight::render::GpuRenderer::new(&ctx)
        .render(&seen, &c, None)
        .unwrap();
    let window = |f: &skylight::render::Frame| {
        f.pixels
            .iter()
            .filter(|p| p.kind == skylight::render::PixelKind::Window)
            .count()
    };
    assert!(window(&cpu) > 300, "{name}: {} window pixels", window(&cpu));
    let differ = cpu
        .pixels
        .iter()
        .zip(&gpu.pixels)
        .filter(|(a, b)| {
            a.kind != b.kind || (a.luminance - b.luminance).abs() > 1e-3 * a.luminance.max(1.0)
        })
        .count();
    assert!(
        differ * 100 <= cpu.pixels.len(),
        "{name}: {differ} pixels differ"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_roof_light_in_a_gabled_or_hipped_l_is_its_twins_and_the_brute_force() {
    roof_light_against_twins("roof-light-gabled", GABLED_L_OBJ, 10.0, gabled_l_roof());
    // Over the hip the block above the ceiling reaches across the roof light's plane: it
    // is cut there, and its part beyond is open air for the roof light.
    let hipped = {
        let (a, b, c, dd) = (
            v3(0.0, 0.0, 3.0),
            v3(10.0, 0.0, 3.0),
            v3(8.0, 2.0, 4.0),
            v3(0.0, 2.0, 4.0),
        );
        let (e, f, g, h) = (
            v3(10.0, 4.0, 3.0),
            v3(4.0, 4.0, 3.0),
            v3(0.0, 4.0, 3.0),
            v3(4.0, 10.0, 3.0),
        );
        vec![
            [a, b, c],
            [a, c, dd],
            [b, e, c],
            [dd, c, e],
            [dd, e, g],
            [g, f, h],
            [g, h, v3(0.0, 10.0, 3.0)],
        ]
    };
    roof_light_against_twins("roof-light-hipped", HIPPED_L_OBJ, 8.0, hipped);
}

/// The gabled L with a flat-roofed dormer in its south slope: over x 6 … 8, y 0 … 1.2 the
/// ceiling is level at z = 3.6, where the slope (z = 3 + y / 2) reaches it. Its front
/// stands on the south wall; its cheeks (x = 6 and x = 8) are vertical triangles inside
/// the plan, steps between the slope and the dormer's ceiling. Faces that meet the
/// dormer carry its corners along their edges.
const DORMER_L_OBJ: &str = "o dormer\n\
    v 0 0 0\nv 10 0 0\nv 10 4 0\nv 4 4 0\nv 4 10 0\nv 0 10 0\n\
    v 0 0 3\nv 10 0 3\nv 10 4 3\nv 4 4 3\nv 4 10 3\nv 0 10 3\nv 0 4 3\n\
    v 0 2 4\nv 10 2 4\n\
    v 6 0 3\nv 8 0 3\nv 6 0 3.6\nv 8 0 3.6\nv 6 1.2 3.6\nv 8 1.2 3.6\nv 6 2 4\nv 8 2 4\n\
    g floor\nf 6 5 4 3 2 1\n\
    g walls\nf 1 2 8 17 16 7\nf 2 3 9 15 8\nf 3 4 10 9\nf 4 5 11 10\nf 5 6 12 11\nf 6 1 7 14 13 12\n\
    g dormer front\nf 16 17 19 18\n\
    g cheeks\nf 16 18 20\nf 17 21 19\n\
    g ceiling\nf 7 16 20 22 14\nf 17 8 15 23 21\nf 20 21 23 22\nf 18 19 21 20\n\
    f 14 22 23 15 9 10 13\nf 13 10 11 12\n";

/// The dormer's window, in its front (the south wall, above the eaves).
const DORMER_WINDOW: &str =
    "\n[[window]]\npolygon = [[6.3, 0, 2.5], [7.7, 0, 2.5], [7.7, 0, 3.4], [6.3, 0, 3.4]]\ntransmittance = 0.75\n";

/// The dormer L's ceiling and cheeks as triangles, for the brute force (the cheeks are
/// met by rays like the ceiling; standing vertical, they hold no point of the plan). In
/// direct light a cheek hides only the space above the slope, where no window is: the
/// cheeks matter in the interreflection, as faces of the walls' reflectance
/// ([`a_step_in_the_ceiling_reflects_as_a_wall`]).
fn dormer_l_roof() -> Vec<[DVec3; 3]> {
    let quads = [
        [
            (0.0, 0.0, 3.0),
            (6.0, 0.0, 3.0),
            (6.0, 2.0, 4.0),
            (0.0, 2.0, 4.0),
        ],
        [
            (8.0, 0.0, 3.0),
            (10.0, 0.0, 3.0),
            (10.0, 2.0, 4.0),
            (8.0, 2.0, 4.0),
        ],
        [
            (6.0, 1.2, 3.6),
            (8.0, 1.2, 3.6),
            (8.0, 2.0, 4.0),
            (6.0, 2.0, 4.0),
        ],
        [
            (6.0, 0.0, 3.6),
            (8.0, 0.0, 3.6),
            (8.0, 1.2, 3.6),
            (6.0, 1.2, 3.6),
        ],
        [
            (0.0, 2.0, 4.0),
            (10.0, 2.0, 4.0),
            (10.0, 4.0, 3.0),
            (0.0, 4.0, 3.0),
        ],
        [
            (0.0, 4.0, 3.0),
            (4.0, 4.0, 3.0),
            (4.0, 10.0, 3.0),
            (0.0, 10.0, 3.0),
        ],
    ];
    let p = |(x, y, z): (f64, f64, f64)| v3(x, y, z);
    let mut out: Vec<[DVec3; 3]> = quads
        .iter()
        .flat_map(|q| [[p(q[0]), p(q[1]), p(q[2])], [p(q[0]), p(q[2]), p(q[3])]])
        .collect();
    for x in [6.0, 8.0] {
        out.push([v3(x, 0.0, 3.0), v3(x, 0.0, 3.6), v3(x, 1.2, 3.6)]);
    }
    out
}

/// The dormer L loaded from its mesh (written to `d`), with the gabled L's openings, the
/// dormer's window and `extra`.
fn dormer_l(d: &std::path::Path, extra: &str) -> Scene {
    mesh_room(
        d,
        "dormer",
        DORMER_L_OBJ,
        &format!("{GABLED_FURNISHINGS}{DORMER_WINDOW}{extra}"),
    )
}

/// A prism along x from `x0` to `x1` over the triangle (y, z) `a`, `b`, `c` (anticlockwise
/// seen from +x), as a `polyhedron` value.
fn wedge_x(x0: f64, x1: f64, a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> String {
    let mut v = Vec::new();
    for x in [x0, x1] {
        for (y, z) in [a, b, c] {
            v.push(v3(x, y, z));
        }
    }
    tpolyhedron(
        &v,
        &[
            vec![0, 1, 2],
            vec![3, 5, 4],
            vec![0, 3, 4, 1],
            vec![1, 4, 5, 2],
            vec![2, 5, 3, 0],
        ],
    )
}

/// The dormer L's twin: the L as a plan 4 m high, the space above its ceiling filled by
/// hand-typed objects of the ceiling's reflectance: the south slope's wedge beside the
/// dormer on both sides and behind it, a box over the dormer, the north wedge and the
/// west wing's box.
fn dormer_twin() -> Scene {
    let south = ((0.0, 3.0), (2.0, 4.0), (0.0, 4.0));
    let object = |name: &str, shape: String| {
        format!("\n[[object]]\nname = \"{name}\"\n{shape}\nreflectance = 0.8\n")
    };
    let attics = [
        object(
            "south-west attic",
            format!(
                "polyhedron = {}",
                wedge_x(0.0, 6.0, south.0, south.1, south.2)
            ),
        ),
        object(
            "south-east attic",
            format!(
                "polyhedron = {}",
                wedge_x(8.0, 10.0, south.0, south.1, south.2)
            ),
        ),
        object(
            "behind the dormer",
            format!(
                "polyhedron = {}",
                wedge_x(6.0, 8.0, (1.2, 3.6), (2.0, 4.0), (1.2, 4.0))
            ),
        ),
        object(
            "over the dormer",
            "box = { min = [6, 0, 3.6], max = [8, 1.2, 4] }".into(),
        ),
        object(
            "north attic",
            format!(
                "polyhedron = {}",
                wedge_x(0.0, 10.0, (2.0, 4.0), (4.0, 3.0), (4.0, 4.0))
            ),
        ),
        object(
            "west attic",
            "box = { min = [0, 4, 3], max = [4, 10, 4] }".into(),
        ),
    ];
    scene(
        "dormer-twin",
        &format!(
            "{}{}{GABLED_FURNISHINGS}{DORMER_WINDOW}{}",
            header(),
            plan_toml(&L_PLAN).replace("height = 3.0", "height = 4.0"),
            attics.concat()
        ),
    )
}

/// Points in the dormer: in its air, on its cheeks (facing into it) and under its
/// ceiling (facing down), with random normals in the air.
fn dormer_points(count: usize, seed: u64) -> Vec<(DVec3, DVec3)> {
    let mut r = rng(seed);
    (0..count)
        .map(|k| {
            let y = 0.01 + 1.18 * r.gen::<f64>();
            let slope = 3.0 + 0.5 * y;
            match k % 3 {
                0 => {
                    let z = slope + (3.6 - slope) * r.gen::<f64>();
                    if k % 2 == 0 {
                        (v3(6.0, y, z), DVec3::X)
                    } else {
                        (v3(8.0, y, z), -DVec3::X)
                    }
                }
                1 => (v3(6.01 + 1.98 * r.gen::<f64>(), y, 3.6), -DVec3::Z),
                _ => (
                    v3(6.01 + 1.98 * r.gen::<f64>(), y, 2.5 + 1.09 * r.gen::<f64>()),
                    unit_vector(&mut r),
                ),
            }
        })
        .collect()
}

#[test]
fn a_dormer_in_the_gabled_l_is_its_twin_and_the_brute_force() {
    let d = dir("dormer");
    let l = dormer_l(&d, "");
    let plan = l.room.plan.as_ref().unwrap();
    assert_eq!(
        (plan.notches.len(), plan.attics.len(), plan.roof.len()),
        (1, 6, 6)
    );
    // The room's pieces fill it: the gabled L's volume and the dormer's 0.72 m³ between
    // the slope and its ceiling (2 m × ∫₀^1.2 (0.6 − y/2) dy).
    let volume: f64 = plan.pieces.iter().map(|p| p.volume()).sum();
    assert!(
        (volume - (64.0 * 3.0 + 40.0 * 0.5 + 0.72)).abs() < 1e-9,
        "{volume}"
    );
    // At every point the light is the twin's (f64 1e-9): through the L and on its
    // slopes, and in the dormer, on its cheeks and under its ceiling.
    let twin = dormer_twin();
    let mut pts = gabled_points(240, 41);
    pts.retain(|(p, _)| !(p.x > 5.99 && p.x < 8.01 && p.y < 1.21 && p.z > 2.99));
    pts.extend(dormer_points(90, 43));
    let lit = same_direct_light(&l, &twin, &pts);
    assert!(lit > 200, "only {lit} points lit");
    // Against the independent brute force, which meets the test's own ceiling and cheeks.
    let corners: Vec<DVec2> = L_PLAN.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
    let brute = BruteScene::with_roof(&l, &corners, 0.0, dormer_l_roof());
    let ds = DirectScene::new(&l);
    let probe = [
        // In the dormer, looking out of its window.
        (v3(7.0, 0.6, 3.0), unit(0.0, -1.0, 0.2)),
        // Beside the cheeks, facing them: each sees the other cheek's window light.
        (v3(6.001, 0.3, 3.3), DVec3::X),
        (v3(7.999, 0.9, 3.5), -DVec3::X),
        // Under the dormer's ceiling, and on the floor in front of its window.
        (v3(7.0, 0.4, 3.599), -DVec3::Z),
        (v3(7.0, 1.0, 0.0), DVec3::Z),
        // On the slope beside the dormer, facing the cheek across.
        (v3(5.5, 0.3, 3.15), unit(1.0, 0.0, -0.5)),
        (v3(9.0, 2.0, 1.0), unit(1.0, 0.0, 0.3)),
    ];
    let exact = agrees_with_brute(&ds, &brute, &probe, 400_000, 47, "");
    assert!(exact[0] > 50.0, "the dormer's window gives {} lx", exact[0]);
    // Moved and scaled, the dormer moves with the room.
    moved_and_scaled_agree(&l, &pts[pts.len() - 60..]);
    form_factors_close(&l, "");
    if let Some(ctx) =
        gpu_or_skip("nonconvex::a_dormer_in_the_gabled_l_is_its_twin_and_the_brute_force")
    {
        gpu_matches_f64(&ctx, &l, &pts);
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A 6 × 4 m room whose ceiling steps from 3 m (x < 3) to 4 m (x > 3): two level faces
/// and the step's face between them, at x = 3.
const STEPPED_OBJ: &str =
    "v 0 0 0\nv 6 0 0\nv 6 4 0\nv 0 4 0\nv 0 0 3\nv 3 0 3\nv 3 4 3\nv 0 4 3\n\
    v 3 0 4\nv 6 0 4\nv 6 4 4\nv 3 4 4\n\
    f 4 3 2 1\nf 5 6 7 8\nf 9 10 11 12\nf 1 2 10 9 6 5\nf 3 4 8 7 12 11\n\
    f 2 3 11 10\nf 4 1 5 8\ng step\nf 7 6 9 12\n";

/// The stepped room's openings: a window under the low part, one in the tall part
/// reaching above the step, a roof light in the high ceiling, a desk, a tower, the ground.
const STEPPED_FURNISHINGS: &str = "\n\
     [[window]]\npolygon = [[0.5, 0, 1], [2.5, 0, 1], [2.5, 0, 2.5], [0.5, 0, 2.5]]\n\n\
     [[window]]\npolygon = [[3.5, 0, 1], [5.5, 0, 1], [5.5, 0, 3.6], [3.5, 0, 3.6]]\ntransmittance = 0.8\n\n\
     [[window]]\npolygon = [[4, 1.5, 4], [5, 1.5, 4], [5, 2.5, 4], [4, 2.5, 4]]\n\n\
     [[object]]\nname = \"desk\"\nbox = { min = [1, 2.5, 0], max = [2.5, 3.5, 0.75] }\nreflectance = 0.4\n\n\
     [[exterior]]\nname = \"tower\"\nbox = { min = [-2, -9, 0], max = [8, -6, 9] }\nluminance = 120\n\n\
     [interreflection]\nbounces = 3\npatch_size = 0.5\n";

/// The stepped room with room reflectances `reflectance` (a TOML value), from its mesh
/// or (`twin`) as a 4 m box with the space over the low part an object of reflectance
/// `attic`.
fn stepped(d: &std::path::Path, reflectance: &str, twin: Option<f64>) -> Scene {
    std::fs::write(d.join("stepped.obj"), STEPPED_OBJ).unwrap();
    let (shape, attic) = match twin {
        None => ("mesh = \"stepped.obj\"".to_string(), String::new()),
        Some(r) => (
            "box = { min = [0, 0, 0], max = [6, 4, 4] }".to_string(),
            format!(
                "\n[[object]]\nname = \"attic\"\nbox = {{ min = [0, 0, 3], max = [3, 4, 4] }}\nreflectance = {r}\n"
            ),
        ),
    };
    let path = d.join(if twin.is_some() {
        "twin.toml"
    } else {
        "stepped.toml"
    });
    std::fs::write(
        &path,
        format!(
            "{}{shape}\nreflectance = {reflectance}\n{STEPPED_FURNISHINGS}{attic}",
            header()
        ),
    )
    .unwrap();
    match skylight::scene::load(&path) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn a_step_in_the_ceiling_reflects_as_a_wall() {
    let d = dir("stepped");
    let quiet = |_: &str, _: u64, _: u64| {};
    let mut r = rng(53);
    let pts: Vec<(DVec3, DVec3)> = (0..60)
        .map(|k| {
            let (x, y) = (0.01 + 5.98 * r.gen::<f64>(), 0.01 + 3.98 * r.gen::<f64>());
            if k % 4 == 0 {
                // On the step's face, facing the tall part.
                (v3(3.0, y, 3.01 + 0.98 * r.gen::<f64>()), DVec3::X)
            } else {
                let top = if x < 3.0 { 3.0 } else { 4.0 };
                let z = 0.8 + (top - 0.81) * r.gen::<f64>();
                (v3(x, y, z), unit_vector(&mut r))
            }
        })
        .collect();
    // With the walls' and the ceiling's reflectance equal, the room is its twin in every
    // respect: direct and interreflected light (1e-9).
    let same = "{ floor = 0.3, ceiling = 0.7, walls = 0.7 }";
    let (room, twin) = (stepped(&d, same, None), stepped(&d, same, Some(0.7)));
    assert_eq!(room.room.plan.as_ref().unwrap().attics.len(), 1);
    let lit = same_direct_light(&room, &twin, &pts);
    assert!(lit > 40, "only {lit} points lit");
    let (sa, sb) = (
        skylight::radiosity::Solution::solve(&room, quiet).unwrap(),
        skylight::radiosity::Solution::solve(&twin, quiet).unwrap(),
    );
    let mut seen = 0.0;
    for &(p, n) in &pts {
        let (a, b) = (sa.indirect_exact(p, n), sb.indirect_exact(p, n));
        assert!(
            rel(a, b, 0.1) <= 1e-9,
            "at {p} normal {n}: {a} lx, twin {b} lx"
        );
        seen += b;
    }
    assert!(
        seen > 60.0,
        "the indirect light is {seen} lx over 60 points"
    );
    // With the walls darker than the ceiling, the step's face (the attic block's side,
    // 4 m × 1 m) is cut into patches of the walls' reflectance, the block's bottom
    // (3 m × 4 m) into patches of the ceiling's; the balance still holds.
    let room = stepped(&d, "{ floor = 0.3, ceiling = 0.8, walls = 0.4 }", None);
    let enc = skylight::radiosity::Enclosure::build(&room, 0.5, &quiet).unwrap();
    let (mut step_area, mut under_area) = (0.0, 0.0);
    for p in &enc.patches.patches {
        let on_step = (p.centroid.x - 3.0).abs() < 1e-9 && p.normal.x > 1.0 - 1e-12;
        let under_attic = (p.centroid.z - 3.0).abs() < 1e-9 && p.normal.z < -1.0 + 1e-12;
        if on_step {
            assert_eq!(p.reflectance, 0.4, "step patch at {}", p.centroid);
            step_area += p.area;
        }
        if under_attic {
            assert_eq!(p.reflectance, 0.8, "ceiling patch at {}", p.centroid);
            under_area += p.area;
        }
    }
    assert!(
        (step_area - 4.0).abs() < 1e-9,
        "step patches {step_area} m²"
    );
    assert!(
        (under_area - 12.0).abs() < 1e-9,
        "low ceiling patches {under_area} m²"
    );
    // `check` counts the patches the solve cuts (the attic block's hidden faces give none).
    let text =
        skylight::output::summary::scene_summary(&room, &skylight::classify::classify(&room));
    let count = format!("patch size 0.5 m ({} patches)", enc.patches.patches.len());
    assert!(text.contains(&count), "{count} not in\n{text}");
    assert!(enc.form_factors.stats.raw_closure_error < 1e-9);
    let s = skylight::radiosity::Solution::solve(&room, quiet).unwrap();
    assert!(s.flux().relative_residual() < 1e-12, "{:?}", s.flux());
    // Facing the darker step, a point gets less light than with a step of the ceiling's
    // reflectance (the twin with its attic at 0.8).
    let brighter = skylight::radiosity::Solution::solve(
        &stepped(&d, "{ floor = 0.3, ceiling = 0.8, walls = 0.4 }", Some(0.8)),
        quiet,
    )
    .unwrap();
    let step_view = v3(4.5, 2.0, 3.5);
    let (e, e_bright) = (
        s.indirect_exact(step_view, -DVec3::X),
        brighter.indirect_exact(step_view, -DVec3::X),
    );
    assert!(e < e_bright * (1.0 - 1e-3), "{e} lx against {e_bright} lx");
    // A window in the step's face (a set-back dormer's front) looks out over the lower
    // roof, the room's own facade: without its reflectance, refused (with it, see
    // `a_clerestory_in_a_step_sees_the_lower_roof`).
    let path = d.join("step-window.toml");
    std::fs::write(
        &path,
        format!(
            "{}mesh = \"stepped.obj\"\nreflectance = 0.5\n{STEPPED_FURNISHINGS}\n\
             [[window]]\npolygon = [[3, 1, 3.2], [3, 2, 3.2], [3, 2, 3.8], [3, 1, 3.8]]\n",
            header()
        ),
    )
    .unwrap();
    let msg = skylight::scene::load(&path).err().unwrap().to_string();
    assert!(
        msg.contains("window[3]") && msg.contains("facade_reflectance"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

// Windows under a ceiling in several planes that see the room's own facade: in a notch
// wall, in a step's face (a clerestory) and in a slope facing another wing. Each against
// a twin (the wing the window lights as a convex room, and the room's outer surfaces it
// sees through the window as flat exterior polygons of the scene's facade luminances) and
// against the brute force, whose rays leave through the test's own walls and ceiling
// triangles and meet them from outside.

/// The room's faces inside its hull (its facade there) as polygons with the luminance of
/// their outer side, for the brute force and the twins.
fn outer_surfaces(s: &Scene) -> Vec<(Vec<DVec3>, f64)> {
    s.room
        .plan
        .as_ref()
        .unwrap()
        .walls
        .iter()
        .map(|w| (first_face(&w.solid), w.luminance))
        .collect()
}

/// The luminance of the facade face of `s` whose plane has outward normal `n` and holds
/// the point `x` (on its polygon).
fn facade_at(s: &Scene, x: DVec3, n: DVec3) -> f64 {
    let walls = &s.room.plan.as_ref().unwrap().walls;
    let found: Vec<f64> = walls
        .iter()
        .filter(|w| {
            let pl = w.solid.faces[0].plane;
            let fp = first_face(&w.solid);
            pl.normal.dot(n) > 1.0 - 1e-9
                && pl.distance(x).abs() < 1e-9
                && (0..fp.len()).all(|i| {
                    let (a, b) = (fp[i], fp[(i + 1) % fp.len()]);
                    (b - a).cross(x - a).dot(pl.normal) >= -1e-9
                })
        })
        .map(|w| w.luminance)
        .collect();
    assert_eq!(found.len(), 1, "facade faces at {x} facing {n}: {found:?}");
    found[0]
}

/// The first face of `solid` (a flat polygon's own) from its raw vertex and index lists.
fn first_face(solid: &skylight::geometry::ConvexSolid) -> Vec<DVec3> {
    solid.faces[0]
        .vertices
        .iter()
        .map(|&i| solid.vertices[i as usize])
        .collect()
}

/// The area of the planar polygon `poly`.
fn area_of(poly: &[DVec3]) -> f64 {
    let mut n = DVec3::ZERO;
    for i in 0..poly.len() {
        n += poly[i].cross(poly[(i + 1) % poly.len()]);
    }
    0.5 * n.length()
}

/// A flat exterior polygon of luminance `l` (both sides), as TOML.
fn flat_exterior(name: &str, poly: &[DVec3], l: f64) -> String {
    let pts: Vec<String> = poly
        .iter()
        .map(|v| format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z))
        .collect();
    format!(
        "\n[[exterior]]\nname = \"{name}\"\npolygon = [{}]\nluminance = {l:?}\n",
        pts.join(", ")
    )
}

/// The gabled L's west wing lit through a window in its east wall x = 4 (a notch wall,
/// facing the notch): through it the south wing's north wall and, over its eave, its north
/// slope are seen from outside. Windows only in the west wing, so that the south wing is
/// dark inside and the west wing alone is the twin's room.
const WEST_WING_WINDOWS: &str = "\
     reflectance = { floor = 0.3, ceiling = 0.8, walls = 0.5 }\n\n\
     [[window]]\npolygon = [[4, 5, 0.8], [4, 8, 0.8], [4, 8, 2.6], [4, 5, 2.6]]\ntransmittance = 0.8\n\n\
     [[window]]\npolygon = [[0.5, 10, 1], [3, 10, 1], [3, 10, 2.5], [0.5, 10, 2.5]]\n\n\
     [[object]]\nname = \"desk\"\nbox = { min = [1, 6, 0], max = [2.5, 7, 0.75] }\nreflectance = 0.4\n\n\
     [[exterior]]\nname = \"tower\"\nbox = { min = [15, -4, 0], max = [19, 6, 14] }\nluminance = 90\n\n\
     [[exterior]]\nname = \"house\"\nbox = { min = [-3, 14, 0], max = [6, 18, 6] }\nluminance = 250\n";

/// A window in the south wing's north wall y = 4 (the other notch wall, facing the west
/// wing's east wall). It gives no light in the west wing (whose points lie behind its
/// plane), so the west wing's twin does without it; through each of the two notch
/// windows the other's wall is seen.
const SOUTH_WING_NOTCH_WINDOW: &str =
    "\n[[window]]\npolygon = [[6, 4, 1], [8, 4, 1], [8, 4, 2.2], [6, 4, 2.2]]\n";

/// Random points in the west wing (x < 4, y > 4), clear of the desk by 1 cm.
fn west_wing_points(count: usize, seed: u64) -> Vec<(DVec3, DVec3)> {
    let mut r = rng(seed);
    let mut out = Vec::new();
    while out.len() < count {
        let (x, y) = (0.01 + 3.98 * r.gen::<f64>(), 4.01 + 5.98 * r.gen::<f64>());
        if (0.99..=2.51).contains(&x) && (5.99..=7.01).contains(&y) {
            continue;
        }
        let floor = out.len() % 4 == 0;
        let z = if floor {
            0.0
        } else {
            0.01 + 2.98 * r.gen::<f64>()
        };
        out.push((
            v3(x, y, z),
            if floor { DVec3::Z } else { unit_vector(&mut r) },
        ));
    }
    out
}

#[test]
fn a_window_in_a_notch_wall_under_a_gabled_roof_sees_the_roof() {
    let d = dir("gabled-notch-window");
    let l = mesh_room(
        &d,
        "gabled",
        GABLED_L_OBJ,
        &format!("facade_reflectance = 0.35\n{WEST_WING_WINDOWS}{SOUTH_WING_NOTCH_WINDOW}"),
    );
    assert!(l.windows[0].notch_wall.is_some(), "the east window's wall");
    assert!(l.windows[2].notch_wall.is_some(), "the north window's wall");
    let plan = l.room.plan.as_ref().unwrap();
    // The faces inside the hull (whose top is level at the ridge): the two notch walls,
    // both slopes and the west wing's lower ceiling.
    let area: f64 = plan
        .walls
        .iter()
        .map(|w| area_of(&first_face(&w.solid)))
        .sum();
    // Walls 6 × 3 and 6 × 3, slopes 10 × √5 each, the west wing's ceiling 4 × 6.
    let expected = 18.0 + 18.0 + 2.0 * 10.0 * 5f64.sqrt() + 24.0;
    assert!(
        (area - expected).abs() < 1e-9,
        "{area} m² against {expected}"
    );
    // The south wing's north wall and north slope, as seen through the window.
    let wall = facade_at(&l, v3(7.0, 4.0, 1.5), DVec3::Y);
    let slope_n = unit(0.0, 1.0, 2.0);
    let slope = facade_at(&l, v3(7.0, 3.0, 3.5), slope_n);
    // The slope sees more sky than the wall below it, which faces the west wing's wall.
    assert!(slope > wall && wall > 0.0, "slope {slope}, wall {wall}");
    let twin = scene(
        "gabled-notch-window-twin",
        &format!(
            "{}box = {{ min = [0, 4, 0], max = [4, 10, 3] }}\n{WEST_WING_WINDOWS}{}{}",
            header(),
            flat_exterior(
                "north wall",
                &[
                    v3(10.0, 4.0, 0.0),
                    v3(4.0, 4.0, 0.0),
                    v3(4.0, 4.0, 3.0),
                    v3(10.0, 4.0, 3.0)
                ],
                wall
            ),
            flat_exterior(
                "north slope",
                &[
                    v3(0.0, 2.0, 4.0),
                    v3(10.0, 2.0, 4.0),
                    v3(10.0, 4.0, 3.0),
                    v3(0.0, 4.0, 3.0)
                ],
                slope
            ),
        ),
    );
    let pts = west_wing_points(300, 61);
    let lit = same_direct_light(&l, &twin, &pts);
    assert!(lit > 200, "only {lit} points lit");
    // Against the brute force: rays out through the window meet the south wing's wall,
    // and over its eave its slope, from outside.
    let corners: Vec<DVec2> = L_PLAN.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
    let brute = BruteScene::with_roof(&l, &corners, 0.0, gabled_l_roof())
        .with_outer_surfaces(&outer_surfaces(&l));
    let ds = DirectScene::new(&l);
    let probe = [
        (v3(3.5, 6.5, 1.0), unit(1.0, -0.8, 0.0)),
        (v3(2.0, 9.0, 0.5), unit(1.0, -1.0, 0.4)),
        (v3(1.0, 5.0, 0.0), DVec3::Z),
        // Low in the far corner: rays through the window's top clear the eave y = 4 and
        // rise more slowly than the north slope, so they meet it.
        (v3(0.2, 9.8, 0.5), unit(3.8, -4.8, 2.1)),
        // In the south wing, facing its notch window: the west wing's wall beyond it.
        (v3(8.0, 2.0, 1.0), unit(-0.6, 1.0, 0.2)),
    ];
    let exact = agrees_with_brute(&ds, &brute, &probe, 400_000, 62, "");
    // The roof is seen: with the slopes black the light at the last point drops (by
    // 0.7 %: exact values, no noise).
    let mut dark = l.clone();
    for w in &mut dark.room.plan.as_mut().unwrap().walls {
        if w.solid.faces[0].plane.normal.z > 0.1 {
            w.luminance = 0.0;
        }
    }
    let (p, n) = probe[3];
    let without = direct_illuminance(&DirectScene::new(&dark), p, n).total();
    assert!(
        exact[3] - without > 0.004 * exact[3],
        "the roof adds nothing at {p}: {} lx, {without} lx with it black",
        exact[3]
    );
    // The facade lies inside the hull: the window in the north wall (a hull face) never
    // meets it (the kernel leaves it out there rather than rely on the blocks in front of
    // it to hide it up to round-off), the notch window meets the faces beyond its plane.
    let first = ds.interior_count as usize + l.exteriors.len();
    // Beyond x = 4: the wall y = 4 and both slopes; beyond y = 4: the wall x = 4 and the
    // west wing's ceiling.
    assert_eq!(ds.solids.len() - first, 5);
    for s in first..ds.solids.len() {
        let beyond = |axis: usize| (ds.solids[s].bbox_max[axis] - 4.0) > 1e-9;
        assert!(
            !ds.hides(s as u32, 1),
            "facade solid {s} through the north window"
        );
        assert_eq!(
            ds.hides(s as u32, 0),
            beyond(0),
            "facade solid {s}, window x = 4"
        );
        assert_eq!(
            ds.hides(s as u32, 2),
            beyond(1),
            "facade solid {s}, window y = 4"
        );
    }
    // Moved and scaled, the facade moves with the room.
    moved_and_scaled_agree(&l, &pts[..60]);
    form_factors_close(&l, "");
    let text = skylight::output::summary::scene_summary(&l, &skylight::classify::classify(&l));
    assert!(
        text.contains("window[0]: 4 vertices, 5.4 m², in notch wall"),
        "{text}"
    );
    if let Some(ctx) = gpu_or_skip("nonconvex::a_window_in_a_notch_wall_under_a_gabled_roof") {
        gpu_matches_f64(&ctx, &l, &pts);
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// The stepped room lit through a clerestory in its step's face (x = 3, facing the low
/// part's roof) and through windows in its tall part only, so that the low part is dark
/// inside and the tall part alone is the twin's room.
const CLERESTORY_WINDOWS: &str = "\
     reflectance = { floor = 0.3, ceiling = 0.8, walls = 0.5 }\n\n\
     [[window]]\npolygon = [[3, 3, 3.2], [3, 1, 3.2], [3, 1, 3.8], [3, 3, 3.8]]\ntransmittance = 0.8\n\n\
     [[window]]\npolygon = [[3.5, 0, 1], [5.5, 0, 1], [5.5, 0, 3.6], [3.5, 0, 3.6]]\n\n\
     [[window]]\npolygon = [[4, 1.5, 4], [5, 1.5, 4], [5, 2.5, 4], [4, 2.5, 4]]\n\n\
     [[exterior]]\nname = \"tower\"\nbox = { min = [-2, -9, 0], max = [8, -6, 9] }\nluminance = 120\n\n\
     [[exterior]]\nname = \"shed\"\nbox = { min = [-6, 0, 0], max = [-4, 4, 5] }\nluminance = 60\n";

/// The stepped room's ceiling and step as triangles, for the brute force.
fn stepped_roof() -> Vec<[DVec3; 3]> {
    let quads = [
        [
            v3(0.0, 0.0, 3.0),
            v3(3.0, 0.0, 3.0),
            v3(3.0, 4.0, 3.0),
            v3(0.0, 4.0, 3.0),
        ],
        [
            v3(3.0, 0.0, 4.0),
            v3(6.0, 0.0, 4.0),
            v3(6.0, 4.0, 4.0),
            v3(3.0, 4.0, 4.0),
        ],
        [
            v3(3.0, 0.0, 3.0),
            v3(3.0, 4.0, 3.0),
            v3(3.0, 4.0, 4.0),
            v3(3.0, 0.0, 4.0),
        ],
    ];
    quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect()
}

#[test]
fn a_clerestory_in_a_step_sees_the_lower_roof() {
    let d = dir("clerestory");
    std::fs::write(d.join("stepped.obj"), STEPPED_OBJ).unwrap();
    let path = d.join("clerestory.toml");
    std::fs::write(
        &path,
        format!(
            "{}mesh = \"stepped.obj\"\nfacade_reflectance = 0.3\n{CLERESTORY_WINDOWS}",
            header()
        ),
    )
    .unwrap();
    let s = skylight::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert!(s.windows[0].notch_wall.is_some(), "the clerestory's face");
    let plan = s.room.plan.as_ref().unwrap();
    // Inside the hull: the low ceiling (seen from above, the low part's roof) and the
    // step's face.
    assert_eq!(plan.walls.len(), 2, "{:?}", outer_surfaces(&s));
    let roof = facade_at(&s, v3(1.5, 2.0, 3.0), DVec3::Z);
    // The low roof sees the sky above the step's plane and the step below it: more than
    // none, less than an open roof's ρ E_h / π.
    let e_h = s.sky.horizontal_illuminance();
    assert!(
        roof > 0.3 * 0.5 * e_h / std::f64::consts::PI && roof < 0.3 * e_h / std::f64::consts::PI,
        "low roof {roof} cd/m²"
    );
    let twin = scene(
        "clerestory-twin",
        &format!(
            "{}box = {{ min = [3, 0, 0], max = [6, 4, 4] }}\n{CLERESTORY_WINDOWS}{}",
            header(),
            flat_exterior(
                "low roof",
                &[
                    v3(0.0, 0.0, 3.0),
                    v3(3.0, 0.0, 3.0),
                    v3(3.0, 4.0, 3.0),
                    v3(0.0, 4.0, 3.0)
                ],
                roof
            ),
        ),
    );
    let mut r = rng(71);
    let pts: Vec<(DVec3, DVec3)> = (0..300)
        .map(|k| {
            let p = v3(
                3.01 + 2.98 * r.gen::<f64>(),
                0.01 + 3.98 * r.gen::<f64>(),
                if k % 4 == 0 {
                    0.0
                } else {
                    0.01 + 3.98 * r.gen::<f64>()
                },
            );
            (
                p,
                if k % 4 == 0 {
                    DVec3::Z
                } else {
                    unit_vector(&mut r)
                },
            )
        })
        .collect();
    let lit = same_direct_light(&s, &twin, &pts);
    assert!(lit > 200, "only {lit} points lit");
    let brute = BruteScene::with_roof(
        &s,
        &[
            DVec2::new(0.0, 0.0),
            DVec2::new(6.0, 0.0),
            DVec2::new(6.0, 4.0),
            DVec2::new(0.0, 4.0),
        ],
        0.0,
        stepped_roof(),
    )
    .with_outer_surfaces(&outer_surfaces(&s));
    let ds = DirectScene::new(&s);
    // Facing the clerestory from below and across: each sees the low roof through it.
    let probe = [
        (v3(5.5, 2.0, 2.0), unit(-1.0, 0.0, 0.5)),
        (v3(4.0, 3.5, 3.0), unit(-1.0, -0.3, 0.1)),
        (v3(5.9, 1.0, 3.7), unit(-1.0, 0.2, -0.2)),
    ];
    let exact = agrees_with_brute(&ds, &brute, &probe, 400_000, 72, "");
    let mut dark = s.clone();
    dark.room.plan.as_mut().unwrap().walls[0].luminance = 0.0;
    dark.room.plan.as_mut().unwrap().walls[1].luminance = 0.0;
    let (p, n) = probe[2];
    let without = direct_illuminance(&DirectScene::new(&dark), p, n).total();
    assert!(
        exact[2] - without > 0.02 * exact[2],
        "the low roof adds nothing at {p}: {} lx, {without} lx with it black",
        exact[2]
    );
    // The clerestory is a hole in the low part's attic block's side: the factors close.
    form_factors_close(&s, "");
    if let Some(ctx) = gpu_or_skip("nonconvex::a_clerestory_in_a_step_sees_the_lower_roof") {
        gpu_matches_f64(&ctx, &s, &pts);
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A roof light in the gabled L's north slope: through it the west wing's lower roof and
/// its east wall are seen from outside.
const NORTH_SLOPE_LIGHT: &str = "\n[[window]]\npolygon = [[6, 2.5, 3.75], [8, 2.5, 3.75], [8, 3.5, 3.25], [6, 3.5, 3.25]]\ntransmittance = 0.7\n";

#[test]
fn a_roof_light_facing_another_wing_sees_its_roof() {
    let d = dir("north-slope-light");
    let l = mesh_room(
        &d,
        "gabled",
        GABLED_L_OBJ,
        &format!("facade_reflectance = 0.35\n{ROOF_LIGHT_FURNISHINGS}{NORTH_SLOPE_LIGHT}"),
    );
    assert!(l.windows[2].notch_wall.is_some(), "the roof light's slope");
    let west_roof = facade_at(&l, v3(2.0, 7.0, 3.0), DVec3::Z);
    let east_wall = facade_at(&l, v3(4.0, 7.0, 1.5), DVec3::X);
    assert!(
        west_roof > east_wall && east_wall > 0.0,
        "{west_roof}, {east_wall}"
    );
    // The twin: the south wing as a convex gabled room, the west wing's roof and east
    // wall as flat exteriors.
    let wing = [
        v3(0.0, 0.0, 0.0),
        v3(10.0, 0.0, 0.0),
        v3(10.0, 4.0, 0.0),
        v3(0.0, 4.0, 0.0),
        v3(0.0, 0.0, 3.0),
        v3(10.0, 0.0, 3.0),
        v3(10.0, 4.0, 3.0),
        v3(0.0, 4.0, 3.0),
        v3(0.0, 2.0, 4.0),
        v3(10.0, 2.0, 4.0),
    ];
    let faces = vec![
        vec![0, 3, 2, 1],
        vec![0, 1, 5, 4],
        vec![2, 3, 7, 6],
        vec![4, 5, 9, 8],
        vec![8, 9, 6, 7],
        vec![1, 2, 6, 9, 5],
        vec![3, 0, 4, 8, 7],
    ];
    let twin = scene(
        "north-slope-light-twin",
        &format!(
            "{}polyhedron = {}\n{ROOF_LIGHT_FURNISHINGS}{NORTH_SLOPE_LIGHT}{}{}",
            header(),
            tpolyhedron(&wing, &faces),
            flat_exterior(
                "west roof",
                &[
                    v3(0.0, 4.0, 3.0),
                    v3(4.0, 4.0, 3.0),
                    v3(4.0, 10.0, 3.0),
                    v3(0.0, 10.0, 3.0)
                ],
                west_roof
            ),
            flat_exterior(
                "west wing's east wall",
                &[
                    v3(4.0, 4.0, 0.0),
                    v3(4.0, 10.0, 0.0),
                    v3(4.0, 10.0, 3.0),
                    v3(4.0, 4.0, 3.0)
                ],
                east_wall
            ),
        ),
    );
    let mut pts = south_wing_points(300, 81);
    let probe = [
        (v3(7.0, 1.5, 1.0), unit(0.0, 1.0, 1.0)),
        // High under the ridge, looking down through it onto the west wing's east wall.
        (v3(9.0, 2.1, 3.8), unit(-1.0, 0.5, -0.2)),
        (v3(9.0, 0.5, 0.0), DVec3::Z),
    ];
    pts.extend(probe);
    let lit = same_direct_light(&l, &twin, &pts);
    assert!(lit > 200, "only {lit} points lit");
    let corners: Vec<DVec2> = L_PLAN.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
    let brute = BruteScene::with_roof(&l, &corners, 0.0, gabled_l_roof())
        .with_outer_surfaces(&outer_surfaces(&l));
    let ds = DirectScene::new(&l);
    let exact = agrees_with_brute(&ds, &brute, &probe, 400_000, 82, "");
    let mut dark = l.clone();
    for w in &mut dark.room.plan.as_mut().unwrap().walls {
        w.luminance = 0.0;
    }
    let (p, n) = probe[1];
    let without = direct_illuminance(&DirectScene::new(&dark), p, n).total();
    assert!(
        exact[1] - without > 0.01 * exact[1],
        "the west wing adds nothing at {p}: {} lx, {without} lx with it black",
        exact[1]
    );
    form_factors_close(&l, "");
    let _ = std::fs::remove_dir_all(&d);
}
