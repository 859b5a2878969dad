//! Exterior objects by reflectance (`[[exterior]] reflectance = ρ`): closed forms of an
//! unobstructed facade and roof, an obstructed facade against an independent brute force
//! written here, the resolved luminances used by the room's evaluation (CPU and GPU), the two
//! sides of a flat polygon, and bad input.

use crate::common::BruteScene;
use crate::common::{rng, scene, scratch_dir, skylight_ok, tbox, tpoly, v3};
use crate::gpu_support;
use glam::DVec3;
use rand::Rng;
use skylight::direct::{direct_illuminance, DirectScene};
use skylight::scene::{Exterior, Scene};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// The room every scene here uses: 6 × 4 × 3 m, one window in the wall y = 0 from z = 0.9
/// to 2.9 (tall, so that points above and below an eave at z = 2.5 both see out).
fn room(sky: &str, ground: Option<f64>) -> String {
    let ground = ground.map_or(String::new(), |g| format!("[ground]\nreflectance = {g}\n"));
    format!(
        "{sky}\n{ground}[room]\nbox = {{ min = [0, 0, 0], max = [6, 4, 3] }}\nreflectance = 0.5\n\
         [[window]]\npolygon = [[1, 0, 0.9], [5, 0, 0.9], [5, 0, 2.9], [1, 0, 2.9]]\n"
    )
}

const UNIFORM: &str = "[sky]\nmodel = \"uniform\"\nluminance = 1000.0";
const CIE: &str = "[sky]\nmodel = \"cie-overcast\"\nluminance = 1000.0";

/// A box exterior with a reflectance.
fn building(name: &str, min: DVec3, max: DVec3, rho: f64) -> String {
    format!(
        "[[exterior]]\nname = \"{name}\"\nbox = {}\nreflectance = {rho}\n",
        tbox(min, max)
    )
}

/// The resolved face of `name` whose vertices all satisfy `on`.
fn face<'a>(s: &'a Scene, name: &str, on: impl Fn(DVec3) -> bool) -> &'a Exterior {
    s.exteriors
        .iter()
        .find(|e| {
            e.name.starts_with(&format!("{name} face")) && e.solid.vertices.iter().all(|v| on(*v))
        })
        .unwrap_or_else(|| panic!("no face of {name} found"))
}

fn close(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got - want).abs() <= rel * want.abs().max(1e-300),
        "{what}: {got} vs {want} (rel {:.3e})",
        (got - want).abs() / want.abs()
    );
}

/// A building far from the room, facing away from it (its face y = −60 looks at nothing),
/// taller than the room (its roof at z = 10 sees the whole sky).
fn far_building(sky: &str, ground: Option<f64>, rho: f64) -> Scene {
    let text =
        room(sky, ground) + &building("b", v3(-10.0, -60.0, 0.0), v3(16.0, -40.0, 10.0), rho);
    scene("far", &text)
}

#[test]
fn a_box_becomes_six_faces_named_after_it() {
    let s = far_building(UNIFORM, None, 0.3);
    assert_eq!(s.exteriors.len(), 6);
    for (f, e) in s.exteriors.iter().enumerate() {
        assert_eq!(e.name, format!("b face {f}"));
        assert!(e.solid.flat);
        assert_eq!(e.reflectance, Some(0.3));
    }
}

#[test]
fn unobstructed_facade_and_roof_uniform_sky() {
    let (rho, l0) = (0.3, 1000.0);
    for ground in [None, Some(0.2)] {
        let s = far_building(UNIFORM, ground, rho);
        let rg = ground.unwrap_or(0.0);
        // Uniform sky: the ground luminance is ρg·L0 (E_h = π·L0).
        close(s.ground_luminance(), rg * l0, 1e-12, "ground luminance");
        let facade = face(&s, "b", |v| v.y == -60.0);
        close(
            facade.luminance,
            rho * (l0 / 2.0 + rg * l0 / 2.0),
            1e-9,
            "vertical facade",
        );
        let roof = face(&s, "b", |v| v.z == 10.0);
        close(roof.luminance, rho * l0, 1e-9, "roof");
        // The floor of the building sees nothing above its horizon: only the ground, which
        // its own solid does not hide (it looks down) → ρ·ρg·L0.
        let floor = face(&s, "b", |v| v.z == 0.0);
        // (Absolute: without ground it is 0 up to the rounding of a horizon coinciding
        // with the face's own plane.)
        let want = rho * rg * l0;
        assert!(
            (floor.luminance - want).abs() <= 1e-9 * l0,
            "floor: {} vs {want}",
            floor.luminance
        );
    }
}

#[test]
fn unobstructed_facade_and_roof_cie_overcast() {
    let (rho, lz, rg) = (0.4, 1000.0, 0.2);
    let s = far_building(CIE, Some(rg), rho);
    let e_h = 7.0 / 9.0 * PI * lz;
    // VSC's constant: an unobstructed vertical plane gets (3π + 8)/(14π) of E_h from the
    // sky; half the ground's view, ρg·E_h/π · π/2, from below.
    let vertical = (3.0 * PI + 8.0) / (14.0 * PI) * e_h + rg * e_h / 2.0;
    let facade = face(&s, "b", |v| v.y == -60.0);
    close(
        facade.luminance,
        rho * vertical / PI,
        1e-9,
        "CIE vertical facade",
    );
    let roof = face(&s, "b", |v| v.z == 10.0);
    close(roof.luminance, rho * e_h / PI, 1e-9, "CIE roof");
}

/// The entry of ray o + t·d into the box [lo, hi], t > 0 (slab test, written here).
fn hits_box(o: DVec3, d: DVec3, lo: DVec3, hi: DVec3) -> bool {
    let (mut t0, mut t1) = (1e-12f64, f64::INFINITY);
    for k in 0..3 {
        if d[k] == 0.0 {
            if o[k] < lo[k] || o[k] > hi[k] {
                return false;
            }
            continue;
        }
        let (a, b) = ((lo[k] - o[k]) / d[k], (hi[k] - o[k]) / d[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    t0 < t1
}

#[test]
fn obstructed_facade_matches_an_independent_brute_force() {
    // Building a's face x = 30 (normal +x) faces a taller, wider building c 4 m away.
    let (rho, l0, rg) = (0.5, 1000.0, 0.2);
    let (a_lo, a_hi) = (v3(20.0, 0.0, 0.0), v3(30.0, 10.0, 8.0));
    let (c_lo, c_hi) = (v3(34.0, -5.0, 0.0), v3(44.0, 12.0, 12.0));
    let text = room(UNIFORM, Some(rg))
        + &building("a", a_lo, a_hi, rho)
        + &format!(
            "[[exterior]]\nname = \"c\"\nbox = {}\nluminance = 100.0\n",
            tbox(c_lo, c_hi)
        );
    let s = scene("obstructed", &text);
    let resolved = face(&s, "a", |v| v.x == 30.0).luminance;
    // Cosine-weighted rays from points uniform on the face; a ray meeting c sees black
    // (first reflection only), else the ground below the horizon, the sky above. The room
    // (x ≤ 6) and a itself lie behind the face.
    let mut r = rng(14);
    let n = 2_000_000;
    let (mut sum, mut sum2) = (0.0, 0.0);
    for _ in 0..n {
        let p = v3(30.0, r.gen_range(0.0..10.0), r.gen_range(0.0..8.0));
        let (r1, r2): (f64, f64) = (r.gen(), r.gen());
        let (phi, rad) = (2.0 * PI * r1, r2.sqrt());
        let d = v3((1.0 - r2).max(0.0).sqrt(), rad * phi.cos(), rad * phi.sin());
        let l = if hits_box(p, d, c_lo, c_hi) {
            0.0
        } else if d.z < 0.0 {
            rg * l0
        } else {
            l0
        };
        sum += l;
        sum2 += l * l;
    }
    let m = n as f64;
    let mean = sum / m;
    let se = ((sum2 / m - mean * mean) / (m - 1.0)).sqrt();
    // E = π·mean(L), luminance = ρ·E/π = ρ·mean(L).
    let (brute, brute_se) = (rho * mean, rho * se);
    let unobstructed = rho * (l0 / 2.0 + rg * l0 / 2.0);
    assert!(
        resolved < 0.9 * unobstructed,
        "the face is obstructed: {resolved} vs unobstructed {unobstructed}"
    );
    assert!(
        (resolved - brute).abs() <= 4.0 * brute_se + 1e-4 * brute,
        "resolved {resolved} vs brute force {brute} ± {brute_se}"
    );
}

/// A polygon's TOML exterior entry with a given luminance.
fn polygon_exterior(name: &str, poly: &[DVec3], luminance: f64) -> String {
    format!(
        "[[exterior]]\nname = \"{name}\"\npolygon = {}\nluminance = {luminance:?}\n",
        tpoly(poly)
    )
}

/// The reflectance building the room sees through its window, and its twin with each
/// resolved face given as a polygon with the luminance computed for it.
fn seen_building() -> (String, String) {
    let base = room(UNIFORM, Some(0.2));
    let with_refl = base.clone()
        + &building("b", v3(-4.0, -25.0, 0.0), v3(10.0, -12.0, 9.0), 0.35)
        + &building("d", v3(12.0, -30.0, 0.0), v3(20.0, -6.0, 6.0), 0.6);
    let s = scene("seen", &with_refl);
    let mut twin = base;
    for e in &s.exteriors {
        twin += &polygon_exterior(&e.name, &e.solid.face_points_public(), e.luminance);
    }
    (with_refl, twin)
}

/// The vertices of a resolved face (flat polygon, face 0), for writing it back out.
trait FacePoints {
    fn face_points_public(&self) -> Vec<DVec3>;
}

impl FacePoints for skylight::geometry::ConvexSolid {
    fn face_points_public(&self) -> Vec<DVec3> {
        self.faces[0]
            .vertices
            .iter()
            .map(|&i| self.vertices[i as usize])
            .collect()
    }
}

fn room_points() -> Vec<(DVec3, DVec3)> {
    vec![
        (v3(3.0, 2.0, 0.85), DVec3::Z),
        (v3(1.5, 1.0, 1.2), DVec3::Z),
        (v3(3.0, 3.99, 1.5), DVec3::NEG_Y),
        (v3(5.0, 0.5, 2.0), DVec3::NEG_Y),
        (v3(2.0, 0.3, 2.8), DVec3::NEG_Y),
    ]
}

fn cpu_values(s: &Scene, pts: &[(DVec3, DVec3)]) -> Vec<(f64, f64)> {
    let ds = DirectScene::new(s);
    pts.iter()
        .map(|(p, n)| {
            let b = direct_illuminance(&ds, *p, *n);
            (b.total(), b.exterior)
        })
        .collect()
}

#[test]
fn room_uses_the_resolved_luminances() {
    let (with_refl, twin) = seen_building();
    let (a, b) = (scene("refl", &with_refl), scene("twin", &twin));
    let pts = room_points();
    for (i, ((ea, xa), (eb, xb))) in cpu_values(&a, &pts)
        .into_iter()
        .zip(cpu_values(&b, &pts))
        .enumerate()
    {
        assert!(xa > 0.0, "point {i} sees the building");
        close(ea, eb, 1e-9, &format!("point {i} total"));
        close(xa, xb, 1e-9, &format!("point {i} exterior part"));
    }
}

fn scratch(name: &str) -> PathBuf {
    scratch_dir("exterior-light", name)
}

/// `skylight points` on `scene_text` at `pts` with `backend`: the total_lux column.
fn points_cli(
    dir: &Path,
    tag: &str,
    scene_text: &str,
    pts: &[(DVec3, DVec3)],
    backend: &str,
) -> Vec<f64> {
    let scene_path = dir.join(format!("{tag}.toml"));
    std::fs::write(&scene_path, scene_text).unwrap();
    let input = dir.join(format!("{tag}-in.csv"));
    let mut csv = String::from("x,y,z,nx,ny,nz\n");
    for (p, n) in pts {
        csv += &format!(
            "{:?},{:?},{:?},{:?},{:?},{:?}\n",
            p.x, p.y, p.z, n.x, n.y, n.z
        );
    }
    std::fs::write(&input, csv).unwrap();
    let out = dir.join(format!("{tag}-{backend}.csv"));
    skylight_ok(&[
        "points".as_ref(),
        scene_path.as_os_str(),
        "--points".as_ref(),
        input.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "--backend".as_ref(),
        backend.as_ref(),
    ]);
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "total_lux").unwrap();
    lines
        .map(|l| l.split(',').nth(col).unwrap().parse::<f64>().unwrap())
        .collect()
}

#[test]
fn gpu_and_cpu_points_use_the_resolved_luminances() {
    let Some(_ctx) = gpu_support::gpu_or_skip("exterior_light::gpu_and_cpu_points") else {
        return;
    };
    let d = scratch("points");
    let (with_refl, twin) = seen_building();
    let pts = room_points();
    let cpu = points_cli(&d, "refl", &with_refl, &pts, "cpu");
    let gpu = points_cli(&d, "refl", &with_refl, &pts, "gpu");
    let twin_cpu = points_cli(&d, "twin", &twin, &pts, "cpu");
    let e_h = PI * 1000.0;
    for i in 0..pts.len() {
        assert!(
            (gpu[i] - cpu[i]).abs() <= 1e-4 * cpu[i].max(1e-3 * e_h),
            "point {i}: gpu {} cpu {}",
            gpu[i],
            cpu[i]
        );
        close(cpu[i], twin_cpu[i], 1e-9, &format!("point {i} vs twin"));
    }
}

/// A light shelf: a horizontal polygon at z = 2.5 touching the wall y = 0 across the
/// window. Its top receives sky, its bottom the ground: two luminances.
fn shelf_scene(extra: &str) -> String {
    room(UNIFORM, Some(0.2))
        + &format!(
            "[[exterior]]\nname = \"shelf\"\npolygon = {}\n{extra}\n",
            tpoly(&[
                v3(0.5, 0.0, 2.5),
                v3(5.5, 0.0, 2.5),
                v3(5.5, -1.2, 2.5),
                v3(0.5, -1.2, 2.5)
            ])
        )
}

#[test]
fn a_flat_polygon_has_a_luminance_per_side() {
    let s = scene("shelf", &shelf_scene("reflectance = 0.8"));
    assert_eq!(s.exteriors.len(), 1);
    let e = &s.exteriors[0];
    let up_is_front = e.solid.faces[0].plane.normal.z > 0.0;
    let (top, bottom) = if up_is_front {
        (e.luminance, e.luminance_back)
    } else {
        (e.luminance_back, e.luminance)
    };
    // Top: the whole upper hemisphere but the wall above it (z 2.5…3, which hides a
    // little); bottom: the lower hemisphere, ground ρg·L0 = 200, less the wall below.
    assert!(top > 0.8 * 1000.0 * 0.8 && top < 0.8 * 1000.0, "top {top}");
    assert!(
        bottom > 0.8 * 200.0 * 0.5 && bottom < 0.8 * 200.0,
        "bottom {bottom}"
    );

    // A point above the shelf's plane sees its top, one below its bottom: each equals the
    // scene with the shelf given that side's luminance.
    let above = (v3(3.0, 0.4, 2.85), DVec3::NEG_Y);
    let below = (v3(3.0, 0.4, 1.2), DVec3::NEG_Y);
    let top_twin = scene("top", &shelf_scene(&format!("luminance = {top:?}")));
    let bottom_twin = scene("bottom", &shelf_scene(&format!("luminance = {bottom:?}")));
    let got = cpu_values(&s, &[above, below]);
    assert!(
        got[0].1 > 0.0 && got[1].1 > 0.0,
        "both points see the shelf: {got:?}"
    );
    close(
        got[0].0,
        cpu_values(&top_twin, &[above])[0].0,
        1e-9,
        "above the shelf",
    );
    close(
        got[1].0,
        cpu_values(&bottom_twin, &[below])[0].0,
        1e-9,
        "below the shelf",
    );

    // The independent oracle learns the two sides too.
    let bs = BruteScene::new(&s);
    let ds = DirectScene::new(&s);
    for (i, (p, n)) in [above, below].into_iter().enumerate() {
        let est = bs.estimate(p, n, 400_000, 7 + i as u64);
        let exact = direct_illuminance(&ds, p, n).total();
        assert!(
            (est.total - exact).abs() <= 4.5 * est.total_se + 1e-9,
            "point {i}: brute {} ± {} vs {exact}",
            est.total,
            est.total_se
        );
    }

    // And the GPU shows each side.
    if let Some(_ctx) =
        gpu_support::gpu_or_skip("exterior_light::a_flat_polygon_has_a_luminance_per_side")
    {
        let d = scratch("shelf");
        let text = shelf_scene("reflectance = 0.8");
        let cpu = points_cli(&d, "shelf", &text, &[above, below], "cpu");
        let gpu = points_cli(&d, "shelf", &text, &[above, below], "gpu");
        for i in 0..2 {
            assert!(
                (gpu[i] - cpu[i]).abs() <= 1e-4 * cpu[i],
                "point {i}: gpu {} cpu {}",
                gpu[i],
                cpu[i]
            );
        }
    }
}

#[test]
fn check_lists_the_face_luminances() {
    let d = scratch("check");
    let path = d.join("shelf.toml");
    std::fs::write(
        &path,
        shelf_scene("reflectance = 0.8")
            + &building("b", v3(-10.0, -60.0, 0.0), v3(16.0, -40.0, 10.0), 0.3),
    )
    .unwrap();
    let o = skylight_ok(&["check".as_ref(), path.as_os_str()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("on the other"), "{text}");
    assert!(text.contains("b face 5"), "{text}");
    assert!(text.contains("reflectance 0.3: luminance"), "{text}");
}

#[test]
fn bad_reflectance_entries_are_refused_naming_them() {
    for (extra, entry, what) in [
        (
            "luminance = 10\nreflectance = 0.3",
            "exterior \"shelf\"",
            "not both",
        ),
        (
            "",
            "exterior \"shelf\"",
            "`luminance` or `reflectance` is required",
        ),
        (
            "reflectance = 1.5",
            "exterior \"shelf\"",
            "`reflectance` must be in [0, 1]",
        ),
        (
            "reflectance = -0.1",
            "exterior \"shelf\"",
            "`reflectance` must be in [0, 1]",
        ),
    ] {
        let text = shelf_scene(extra);
        let e = skylight::scene::parse_str(&text, Path::new("bad.toml")).unwrap_err();
        assert_eq!(e.exit_code(), 2, "{e}");
        let msg = e.to_string();
        assert!(msg.contains(entry) && msg.contains(what), "{msg}");
    }
    // Unnamed: the index.
    let text = room(UNIFORM, None)
        + "[[exterior]]\nbox = { min = [0, -9, 0], max = [6, -8, 2] }\nreflectance = 2\n";
    let e = skylight::scene::parse_str(&text, Path::new("bad.toml")).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("exterior[0]"), "{e}");
}

/// A window's reveals 0.3 m deep (two jambs, head and sill) as flat polygon exteriors with
/// a reflectance, touching the room's face along the window's edges (as wall thickness
/// would build them): each side lit, and the room's illuminance on the CPU against the
/// independent brute force and the GPU.
#[test]
fn reveals_touching_the_room_face_work() {
    let depth = -0.3;
    let reveal = |name: &str, poly: [DVec3; 4]| {
        format!(
            "[[exterior]]\nname = \"{name}\"\npolygon = {}\nreflectance = 0.5\n",
            tpoly(&poly)
        )
    };
    let text = room(UNIFORM, Some(0.2))
        + &reveal(
            "jamb left",
            [
                v3(1.0, 0.0, 0.9),
                v3(1.0, depth, 0.9),
                v3(1.0, depth, 2.9),
                v3(1.0, 0.0, 2.9),
            ],
        )
        + &reveal(
            "jamb right",
            [
                v3(5.0, 0.0, 0.9),
                v3(5.0, 0.0, 2.9),
                v3(5.0, depth, 2.9),
                v3(5.0, depth, 0.9),
            ],
        )
        + &reveal(
            "head",
            [
                v3(1.0, 0.0, 2.9),
                v3(1.0, depth, 2.9),
                v3(5.0, depth, 2.9),
                v3(5.0, 0.0, 2.9),
            ],
        )
        + &reveal(
            "sill",
            [
                v3(1.0, 0.0, 0.9),
                v3(5.0, 0.0, 0.9),
                v3(5.0, depth, 0.9),
                v3(1.0, depth, 0.9),
            ],
        );
    let s = scene("reveals", &text);
    assert_eq!(s.exteriors.len(), 4);
    for e in &s.exteriors {
        assert!(
            e.luminance > 0.0
                && e.luminance_back > 0.0
                && e.luminance <= 500.0
                && e.luminance_back <= 500.0,
            "{}: {} / {}",
            e.name,
            e.luminance,
            e.luminance_back
        );
    }
    let pts = [
        (v3(3.0, 2.0, 0.85), DVec3::Z),
        (v3(1.2, 0.5, 1.5), DVec3::NEG_Y),
        (v3(4.5, 1.0, 2.0), v3(-1.0, -1.0, 0.0)),
    ];
    let bs = BruteScene::new(&s);
    let ds = DirectScene::new(&s);
    for (i, (p, n)) in pts.into_iter().enumerate() {
        let est = bs.estimate(p, n, 200_000, 31 + i as u64);
        let b = direct_illuminance(&ds, p, n);
        assert!(b.exterior > 0.0, "point {i} sees a reveal");
        assert!(
            (est.total - b.total()).abs() <= 4.5 * est.total_se + 1e-9,
            "point {i}: brute {} ± {} vs {}",
            est.total,
            est.total_se,
            b.total()
        );
    }
    if gpu_support::gpu_or_skip("exterior_light::reveals_touching_the_room_face_work").is_some() {
        let d = scratch("reveals");
        let cpu = points_cli(&d, "reveals", &text, &pts, "cpu");
        let gpu = points_cli(&d, "reveals", &text, &pts, "gpu");
        for i in 0..pts.len() {
            assert!(
                (gpu[i] - cpu[i]).abs() <= 1e-4 * cpu[i],
                "point {i}: gpu {} cpu {}",
                gpu[i],
                cpu[i]
            );
        }
    }
}

/// The reveals of a thick wall's opening light each other: each side's luminance is ρ/π
/// times its mean illuminance from the sky and the ground and from the other reveals'
/// luminances, against ray casting from the side (own ray–quadrilateral tests: a ray meets
/// another reveal, or the glass — the room is black in this light, its own share comes
/// with the interreflection — or leaves to the sky or the ground).
#[test]
fn the_reveals_of_one_opening_light_each_other() {
    let text = format!(
        "{UNIFORM}\n[ground]\nreflectance = 0.2\n[room]\n\
         box = {{ min = [0, 0, 0], max = [6, 4, 3] }}\nreflectance = 0.7\nwall_thickness = 0.4\n\
         [[window]]\npolygon = [[1, 0, 0.9], [3, 0, 0.9], [3, 0, 2.1], [1, 0, 2.1]]\n"
    );
    let s = scene("reveal-exchange", &text);
    assert_eq!(s.exteriors.len(), 4);
    let ground = 0.2 * 1000.0; // ρ_g E_h / π with E_h = π L0.
                               // Each reveal's inner side: its polygon, normal (into the opening) and luminance.
    let centre = v3(2.0, -0.2, 1.5);
    let sides: Vec<(Vec<DVec3>, DVec3, f64)> = s
        .exteriors
        .iter()
        .map(|e| {
            let v = e.solid.vertices.clone();
            let n = e.solid.faces[0].plane.normal;
            let c = v.iter().fold(DVec3::ZERO, |a, b| a + *b) / v.len() as f64;
            if n.dot(centre - c) > 0.0 {
                (v, n, e.luminance)
            } else {
                (v, -n, e.luminance_back)
            }
        })
        .collect();
    let hits_quad = |q: &[DVec3], n: DVec3, o: DVec3, d: DVec3| -> Option<f64> {
        let den = n.dot(d);
        if den.abs() < 1e-12 {
            return None;
        }
        let t = n.dot(q[0] - o) / den;
        if t <= 1e-9 {
            return None;
        }
        let x = o + d * t;
        let signs: Vec<f64> = (0..q.len())
            .map(|k| (q[(k + 1) % q.len()] - q[k]).cross(x - q[k]).dot(n))
            .collect();
        (signs.iter().all(|s| *s >= 0.0) || signs.iter().all(|s| *s <= 0.0)).then_some(t)
    };
    let glass = &s.windows[0].polygon;
    let glass_n = DVec3::Y;
    let mut rng = rng(20261227);
    let rays = 80_000;
    for (a, (poly, n, lum)) in sides.iter().enumerate() {
        let t = if n.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
        let t = (t - *n * n.dot(t)).normalize();
        let b = n.cross(t);
        let (mut sum, mut sum2) = (0.0, 0.0);
        let mut from_reveals = 0.0;
        for _ in 0..rays {
            let (u, w) = (rng.gen::<f64>(), rng.gen::<f64>());
            // The reveals are parallelograms: p0 + u (p1 − p0) + w (p3 − p0).
            let o = poly[0] + (poly[1] - poly[0]) * u + (poly[3] - poly[0]) * w + *n * 1e-9;
            let phi = 2.0 * PI * rng.gen::<f64>();
            let r2 = rng.gen::<f64>();
            let d =
                t * (r2.sqrt() * phi.cos()) + b * (r2.sqrt() * phi.sin()) + *n * (1.0 - r2).sqrt();
            let mut best = (f64::INFINITY, None);
            for (k, (q, qn, l)) in sides.iter().enumerate() {
                if k == a || qn.dot(d) >= 0.0 {
                    continue;
                }
                if let Some(tk) = hits_quad(q, *qn, o, d) {
                    if tk < best.0 {
                        best = (tk, Some(PI * l));
                    }
                }
            }
            let v = match best.1 {
                Some(e) => e,
                None if hits_quad(glass, glass_n, o, d).is_some() => 0.0,
                None if d.z > 0.0 => PI * 1000.0,
                None => PI * ground,
            };
            sum += v;
            sum2 += v * v;
            if best.1.is_some() {
                from_reveals += v;
            }
        }
        let from_reveals = from_reveals / rays as f64;
        let mean = sum / rays as f64;
        let se = ((sum2 / rays as f64 - mean * mean).max(0.0) / rays as f64).sqrt();
        let computed = PI * lum / 0.7;
        let z = (computed - mean) / se;
        println!(
            "{}: E from its luminance {computed:.3} lx, ray casting {mean:.3} ± {se:.3} (z = \
             {z:+.2}), of which from the other reveals {from_reveals:.3} lx",
            s.exteriors[a].name
        );
        assert!(from_reveals > 0.05 * mean, "the other reveals light it");
        assert!(
            z.abs() < 4.0,
            "{}: {computed} vs {mean} ± {se}",
            s.exteriors[a].name
        );
    }
}

/// A row of twelve touching blocks, 3 m and 5 m high in turn: one group of 72 touching
/// faces (the low roofs face the tall neighbours' sides), more than the exchange takes.
/// Its faces keep the first reflection, and the scene says so: `check` lists it as a
/// warning, and every command prints it on standard error.
#[test]
fn a_group_too_large_to_exchange_is_said() {
    let mut text = String::from(
        "[room]\nbox = { min = [0, 0, 0], max = [6, 4, 3] }\nreflectance = 0.5\n\n\
         [[window]]\npolygon = [[2, 4, 1], [4, 4, 1], [4, 4, 2], [2, 4, 2]]\n",
    );
    for k in 0..12 {
        let (x, h) = (2.0 * k as f64 - 6.0, if k % 2 == 0 { 3.0 } else { 5.0 });
        text.push_str(&format!(
            "\n[[exterior]]\nname = \"row {k}\"\nbox = {{ min = [{x:?}, 20, 0], max = [{:?}, 24, {h:?}] }}\nreflectance = 0.3\n",
            x + 2.0
        ));
    }
    let s = scene("row", &text);
    assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
    let w = &s.warnings[0];
    assert!(
        w.contains("1 group(s) of touching exterior faces (72 sides in all, the first \"row 0\")")
            && w.contains("1 group(s) of more than 64 sides, 0 past"),
        "{w}"
    );
    let dir = scratch_dir("exterior_light", "row-too-large");
    let path = dir.join("row.toml");
    std::fs::write(&path, &text).unwrap();
    let o = skylight_ok(&[std::ffi::OsStr::new("check"), path.as_os_str()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.starts_with("OK, 2 warning(s)") && out.contains("warning: exterior light: 1 group(s)"),
        "{out}"
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("skylight: warning: ") && err.contains("72 sides"),
        "{err}"
    );
    // (The other warning: no camera.) A row of ten blocks (60 sides) is exchanged.
    let ten: String = text
        .split("\n[[exterior]]")
        .take(11)
        .collect::<Vec<_>>()
        .join("\n[[exterior]]");
    assert!(scene("row of ten", &ten).warnings.is_empty());
}
