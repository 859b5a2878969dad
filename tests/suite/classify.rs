//! Face classification (`skylight::classify`): the occluder and exterior lists must be
//! conservative (evaluating with them equals evaluating with every solid), unlit pairs must
//! receive nothing, and the lists must still be selective.

use crate::common::{rect, rng, Placed, Rng, RoomToml, TestRng};
use glam::DVec3;
use skylight::classify::{classify, Classification, ConvexSet, FaceClass, FaceOwner};
use skylight::direct::{evaluate_window, Breakdown, DirectScene};
use skylight::scene::{parse_str, Scene};
use std::path::Path;

fn parse(name: &str, toml: &str) -> Scene {
    match parse_str(toml, Path::new(&format!("{name}.toml"))) {
        Ok(s) => s,
        Err(e) => panic!("scene {name} rejected: {e}\n{toml}"),
    }
}

fn v3(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

/// A rigid motion: rotation about z by `angle`, then a translation.
#[derive(Clone, Copy)]
struct Motion {
    angle: f64,
    offset: DVec3,
}

impl Motion {
    const IDENTITY: Motion = Motion {
        angle: 0.0,
        offset: DVec3::ZERO,
    };

    fn apply(&self, p: DVec3) -> DVec3 {
        let (s, c) = self.angle.sin_cos();
        v3(c * p.x - s * p.y, s * p.x + c * p.y, p.z) + self.offset
    }

    fn point(&self, p: DVec3) -> String {
        let q = self.apply(p);
        format!("[{:?}, {:?}, {:?}]", q.x, q.y, q.z)
    }

    fn polygon(&self, pts: &[DVec3]) -> String {
        let s: Vec<String> = pts.iter().map(|p| self.point(*p)).collect();
        format!("[{}]", s.join(", "))
    }

    /// A box as a polyhedron (exactly the box when the motion is the identity).
    fn boxed(&self, min: DVec3, max: DVec3) -> String {
        let v: Vec<DVec3> = (0..8)
            .map(|i| {
                v3(
                    if i & 1 == 0 { min.x } else { max.x },
                    if i & 2 == 0 { min.y } else { max.y },
                    if i & 4 == 0 { min.z } else { max.z },
                )
            })
            .collect();
        format!(
            "{{ vertices = {}, faces = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]] }}",
            self.polygon(&v)
        )
    }
}

/// An office: a 6 × 4 × 3 m room, a window in the wall y = 0 under a flush eave, a
/// floor-level glazed door in the wall x = 6 beside a fin, desks, a cabinet, a partition,
/// a building across the street and one behind the room that no window can show.
fn office(m: Motion) -> String {
    let mut s = String::new();
    s += "[sky]\nluminance = 1000.0\n[ground]\nreflectance = 0.25\n";
    s += &format!(
        "[room]\npolyhedron = {}\nreflectance = {{ floor = 0.2, ceiling = 0.7, walls = 0.5 }}\n",
        m.boxed(v3(0.0, 0.0, 0.0), v3(6.0, 4.0, 3.0))
    );
    let windows = [
        vec![
            v3(2.0, 0.0, 0.9),
            v3(4.0, 0.0, 0.9),
            v3(4.0, 0.0, 2.4),
            v3(2.0, 0.0, 2.4),
        ],
        vec![
            v3(6.0, 1.0, 0.0),
            v3(6.0, 3.0, 0.0),
            v3(6.0, 3.0, 2.2),
            v3(6.0, 1.0, 2.2),
        ],
    ];
    for w in &windows {
        s += &format!("[[window]]\npolygon = {}\n", m.polygon(w));
    }
    let boxes = [
        ("desk 1", v3(0.8, 1.0, 0.0), v3(2.4, 1.8, 0.72)),
        ("desk 2", v3(3.0, 1.0, 0.0), v3(4.6, 1.8, 0.72)),
        ("desk 3", v3(3.0, 2.6, 0.0), v3(4.6, 3.4, 0.72)),
        ("monitor", v3(3.5, 1.5, 0.72), v3(4.0, 1.7, 1.1)),
        ("cabinet", v3(0.1, 3.4, 0.0), v3(1.2, 3.95, 2.0)),
    ];
    for (name, lo, hi) in boxes {
        s += &format!(
            "[[object]]\nname = \"{name}\"\npolyhedron = {}\nreflectance = 0.4\n",
            m.boxed(lo, hi)
        );
    }
    let partition = [
        v3(5.0, 2.0, 0.0),
        v3(5.0, 3.5, 0.0),
        v3(5.0, 3.5, 1.6),
        v3(5.0, 2.0, 1.6),
    ];
    s += &format!(
        "[[object]]\nname = \"partition\"\npolygon = {}\nreflectance = 0.5\n",
        m.polygon(&partition)
    );
    let exteriors = [
        ("eave", v3(1.5, -0.8, 2.4), v3(4.5, 0.0, 2.55), 80.0),
        (
            "building",
            v3(-10.0, -25.0, 0.0),
            v3(20.0, -15.0, 12.0),
            150.0,
        ),
        ("behind", v3(-20.0, 2.0, 0.0), v3(-10.0, 20.0, 15.0), 120.0),
    ];
    for (name, lo, hi, lum) in exteriors {
        s += &format!(
            "[[exterior]]\nname = \"{name}\"\npolyhedron = {}\nluminance = {lum}\n",
            m.boxed(lo, hi)
        );
    }
    let fin = [
        v3(6.0, 0.5, 0.0),
        v3(7.0, 0.5, 0.0),
        v3(7.0, 0.5, 2.6),
        v3(6.0, 0.5, 2.6),
    ];
    s += &format!(
        "[[exterior]]\nname = \"fin\"\npolygon = {}\nluminance = 60.0\n",
        m.polygon(&fin)
    );
    s
}

/// A random point of a convex polygon (a random convex combination of its vertices).
fn sample(rng: &mut TestRng, poly: &[DVec3]) -> DVec3 {
    let w: Vec<f64> = poly
        .iter()
        .map(|_| -(1.0 - rng.gen::<f64>()).ln())
        .collect();
    let sum: f64 = w.iter().sum();
    poly.iter().zip(&w).map(|(p, wi)| *p * (wi / sum)).sum()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()) + 1e-12
}

fn same(a: &Breakdown, b: &Breakdown) -> bool {
    close(a.sky, b.sky) && close(a.ground, b.ground) && close(a.exterior, b.exterior)
}

/// Checks every entry of the classification on `samples` random points per face; returns
/// (number of evaluated points that received light, number of points checked).
fn check_conservative(
    scene: &Scene,
    c: &Classification,
    samples: usize,
    seed: u64,
) -> (usize, usize) {
    let ds = DirectScene::new(scene);
    let all_int = ds.all_interior();
    let all_ext = ds.all_exterior();
    let eh = scene.sky.horizontal_illuminance();
    let mut rng = rng(seed);
    let (mut lit_points, mut checked) = (0, 0);
    for (fi, face) in c.faces.iter().enumerate() {
        for w in 0..c.window_count {
            let e = c.entry(fi, w);
            for s in 0..samples {
                let p = if s == 0 {
                    skylight::geometry::centroid(&face.polygon)
                } else {
                    sample(&mut rng, &face.polygon)
                };
                let full = evaluate_window(&ds, w, p, face.normal, &all_int, &all_ext);
                checked += 1;
                match e.class {
                    FaceClass::Unlit => assert!(
                        full.total().abs() <= 1e-12 * eh,
                        "face {fi} ({:?} face {}) window {w} is unlit but receives {full:?} at {p}",
                        face.owner,
                        face.face
                    ),
                    FaceClass::Lit | FaceClass::PartlyLit => {
                        let listed =
                            evaluate_window(&ds, w, p, face.normal, &e.occluders, &e.exteriors);
                        assert!(
                            same(&listed, &full),
                            "face {fi} ({:?} face {}) window {w} at {p}: lists {:?}/{:?} give {listed:?}, \
                             all solids give {full:?}",
                            face.owner,
                            face.face,
                            e.occluders,
                            e.exteriors
                        );
                        if e.class == FaceClass::Lit {
                            assert!(e.occluders.is_empty());
                        } else {
                            assert!(!e.occluders.is_empty());
                        }
                        if full.total() > 0.0 {
                            lit_points += 1;
                        }
                    }
                }
            }
        }
    }
    (lit_points, checked)
}

#[test]
fn lists_are_conservative_in_an_office() {
    let motions = [
        Motion::IDENTITY,
        Motion {
            angle: 0.5235987755982988,
            offset: v3(100.0, -40.0, 0.0),
        },
        Motion {
            angle: -1.1,
            offset: v3(-3.0, 7.0, 2.0),
        },
    ];
    for (i, m) in motions.iter().enumerate() {
        let scene = parse(&format!("office{i}"), &office(*m));
        let c = classify(&scene);
        let sum = c.summary();
        println!("office {i}: {sum}");
        assert_eq!(c.entries.len(), c.faces.len() * scene.windows.len());
        assert!(sum.lit > 0 && sum.partly_lit > 0 && sum.unlit > 0, "{sum}");
        // The block behind the room (exterior 2) shows through neither window; the floor,
        // which touches the glazed door (the cone test), still drops it.
        let behind = scene.objects.len() as u32 + 2;
        assert!(c.entries.iter().all(|e| !e.exteriors.contains(&behind)));
        let (lit_points, checked) = check_conservative(&scene, &c, 24, 7 + i as u64);
        assert!(
            lit_points > checked / 4,
            "{lit_points} of {checked} points received light"
        );
    }
}

/// Random desks, shelves, panels and outdoor blocks: the same check on scenes nobody
/// arranged by hand.
#[test]
fn lists_are_conservative_in_random_rooms() {
    for seed in 0..6u64 {
        let mut rng = rng(1000 + seed);
        let m = Motion {
            angle: rng.gen_range(-3.0..3.0),
            offset: v3(rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0), 0.0),
        };
        let mut s = String::from("[sky]\nluminance = 1000.0\n[ground]\nreflectance = 0.3\n");
        s += &format!(
            "[room]\npolyhedron = {}\nreflectance = 0.5\n",
            m.boxed(v3(0.0, 0.0, 0.0), v3(7.0, 5.0, 3.0))
        );
        let sill = rng.gen_range(0.0..1.0);
        s += &format!(
            "[[window]]\npolygon = {}\n",
            m.polygon(&[
                v3(1.0, 0.0, sill),
                v3(5.5, 0.0, sill),
                v3(5.5, 0.0, 2.6),
                v3(1.0, 0.0, 2.6)
            ])
        );
        s += &format!(
            "[[window]]\npolygon = {}\ntransmittance = 0.8\n",
            m.polygon(&[
                v3(0.0, 3.0, 1.0),
                v3(0.0, 1.0, 1.0),
                v3(0.0, 1.5, 2.5),
                v3(0.0, 3.5, 2.5)
            ])
        );
        let mut placed = Placed::default();
        for k in 0..8 {
            let lo = v3(
                rng.gen_range(0.0..6.0),
                rng.gen_range(0.0..4.0),
                rng.gen_range(0.0..2.0),
            );
            let size = v3(
                rng.gen_range(0.1..1.5),
                rng.gen_range(0.1..1.5),
                rng.gen_range(0.05..1.2),
            );
            let hi = (lo + size).min(v3(7.0, 5.0, 3.0));
            // Objects may not share volume: boxes that would are left out (in the room's
            // own frame, before the motion, which keeps them apart).
            if !placed.place(&[lo, hi]) {
                continue;
            }
            s += &format!(
                "[[object]]\nname = \"box {k}\"\npolyhedron = {}\nreflectance = 0.4\n",
                m.boxed(lo, hi)
            );
        }
        for k in 0..2 {
            let x = rng.gen_range(0.5..6.5);
            let y0 = rng.gen_range(0.2..3.0);
            let z0 = rng.gen_range(0.0..1.5);
            let p = [
                v3(x, y0, z0),
                v3(x, y0 + 1.2, z0),
                v3(x + 0.3, y0 + 1.2, z0 + 1.0),
                v3(x + 0.3, y0, z0 + 1.0),
            ];
            if !placed.place(&p) {
                continue;
            }
            s += &format!(
                "[[object]]\nname = \"panel {k}\"\npolygon = {}\nreflectance = 0.6\n",
                m.polygon(&p)
            );
        }
        // Disjoint blocks (the kernel's depth rule assumes exteriors do not overlap): one
        // per 7.5 m slot along x, all farther out than the eave.
        for k in 0..4 {
            let lo = v3(
                -15.0 + 7.5 * k as f64 + rng.gen_range(0.0..1.0),
                rng.gen_range(-20.0..-2.0),
                0.0,
            );
            let size = v3(
                rng.gen_range(1.0..6.5),
                rng.gen_range(1.0..10.0),
                rng.gen_range(1.0..15.0),
            );
            let hi = lo + size;
            let hi = v3(
                hi.x.min(-15.0 + 7.5 * (k + 1) as f64 - 0.01),
                hi.y.min(-1.5),
                hi.z,
            );
            s += &format!(
                "[[exterior]]\nname = \"block {k}\"\npolyhedron = {}\nluminance = 100.0\n",
                m.boxed(lo, hi)
            );
        }
        s += &format!(
            "[[exterior]]\nname = \"eave\"\npolyhedron = {}\nluminance = 50.0\n",
            m.boxed(v3(0.5, -1.0, 2.6), v3(6.0, 0.0, 2.7))
        );
        let scene = parse(&format!("random{seed}"), &s);
        let c = classify(&scene);
        println!("random {seed}: {}", c.summary());
        check_conservative(&scene, &c, 20, seed);
    }
}

fn find_face(c: &Classification, owner: FaceOwner, normal: DVec3) -> usize {
    c.faces
        .iter()
        .position(|f| f.owner == owner && f.normal.dot(normal) > 1.0 - 1e-12)
        .unwrap_or_else(|| panic!("no face of {owner:?} with normal {normal}"))
}

/// The standard room with a window in the wall y = 0.
fn plain_room() -> RoomToml {
    RoomToml::new().window(&rect(1, 0.0, (2.0, 4.0), (0.9, 2.4)))
}

#[test]
fn umbra_under_a_table_is_unlit() {
    let toml = plain_room()
        .extra(
            r#"
[[object]]
name = "table top"
box = { min = [1, 0.5, 0.7], max = [5, 3, 0.75] }
reflectance = 0.4
[[object]]
name = "stool"
box = { min = [2.9, 2.0, 0.3], max = [3.1, 2.2, 0.5] }
reflectance = 0.4
"#,
        )
        .toml();
    let scene = parse("table", &toml);
    let c = classify(&scene);
    println!("table: {}", c.summary());
    // The stool's top and its front (facing the window) both see the window only through
    // the table top: every segment from them to the window passes through it.
    for normal in [DVec3::Z, -DVec3::Y] {
        let f = find_face(&c, FaceOwner::Object(1), normal);
        assert_eq!(c.entry(f, 0).class, FaceClass::Unlit, "stool face {normal}");
    }
    // The table's underside faces down, the window is above it: unlit by the horizon.
    let f = find_face(&c, FaceOwner::Object(0), -DVec3::Z);
    assert_eq!(c.entry(f, 0).class, FaceClass::Unlit);
    // The table top's upper face sees the window past nothing.
    let f = find_face(&c, FaceOwner::Object(0), DVec3::Z);
    assert_eq!(c.entry(f, 0).class, FaceClass::Lit);
    // The floor is partly shadowed by both.
    let f = find_face(&c, FaceOwner::Room, DVec3::Z);
    assert_eq!(c.entry(f, 0).class, FaceClass::PartlyLit);
    assert_eq!(c.entry(f, 0).occluders, vec![0, 1]);
    check_conservative(&scene, &c, 30, 3);

    // Without the table top the stool's top is lit.
    let toml = plain_room()
        .extra(
            r#"
[[object]]
name = "stool"
box = { min = [2.9, 2.0, 0.3], max = [3.1, 2.2, 0.5] }
reflectance = 0.4
"#,
        )
        .toml();
    let scene = parse("stool", &toml);
    let c = classify(&scene);
    let f = find_face(&c, FaceOwner::Object(0), DVec3::Z);
    assert_eq!(c.entry(f, 0).class, FaceClass::Lit);
}

#[test]
fn empty_room_ceiling_and_floor_are_lit() {
    let scene = parse("plain", &plain_room().toml());
    let c = classify(&scene);
    println!("plain: {}", c.summary());
    for normal in [-DVec3::Z, DVec3::Z, DVec3::X, -DVec3::X, -DVec3::Y] {
        let f = find_face(&c, FaceOwner::Room, normal);
        let e = c.entry(f, 0);
        assert_eq!(
            e.class,
            FaceClass::Lit,
            "room face receiving along {normal}"
        );
        assert!(e.occluders.is_empty() && e.exteriors.is_empty());
    }
    check_conservative(&scene, &c, 20, 1);
}

#[test]
fn faces_turned_away_are_unlit() {
    let toml = plain_room()
        .extra(
            r#"
[[object]]
name = "desk"
box = { min = [2, 1, 0], max = [3.6, 1.8, 0.72] }
reflectance = 0.4
[[object]]
name = "sign"
polygon = [[1, 2, 1], [1, 3, 1], [1, 3, 2], [1, 2, 2]]
reflectance = 0.4
"#,
        )
        .toml();
    let scene = parse("away", &toml);
    let c = classify(&scene);
    // The window's own wall (receiving normal +y): the window lies in its plane.
    let f = find_face(&c, FaceOwner::Room, DVec3::Y);
    assert_eq!(c.entry(f, 0).class, FaceClass::Unlit);
    // The desk's back and bottom face away from the window.
    for normal in [DVec3::Y, -DVec3::Z] {
        let f = find_face(&c, FaceOwner::Object(0), normal);
        assert_eq!(c.entry(f, 0).class, FaceClass::Unlit, "desk face {normal}");
        assert!(c.entry(f, 0).occluders.is_empty() && c.entry(f, 0).exteriors.is_empty());
    }
    // The desk's front and top see it.
    for normal in [-DVec3::Y, DVec3::Z] {
        let f = find_face(&c, FaceOwner::Object(0), normal);
        assert_ne!(c.entry(f, 0).class, FaceClass::Unlit, "desk face {normal}");
    }
    // A two-sided sign in the plane x = 1, beside the window (x from 2 to 4): its +x side
    // sees the window, its -x side does not.
    let plus = find_face(&c, FaceOwner::Object(1), DVec3::X);
    let minus = find_face(&c, FaceOwner::Object(1), -DVec3::X);
    assert_ne!(c.entry(plus, 0).class, FaceClass::Unlit);
    assert_eq!(c.entry(minus, 0).class, FaceClass::Unlit);
    check_conservative(&scene, &c, 20, 2);
}

#[test]
fn lists_keep_what_is_between_and_drop_what_is_far() {
    let toml = plain_room()
        .ground(0.2)
        .extra(
            r#"
[[object]]
name = "low box at the back"
box = { min = [4.5, 3.0, 0], max = [5.5, 3.8, 0.8] }
reflectance = 0.4
[[object]]
name = "tall cabinet between"
box = { min = [2.5, 1.0, 0], max = [3.5, 1.5, 2.8] }
reflectance = 0.4
[[exterior]]
name = "across the street"
box = { min = [-10, -25, 0], max = [20, -15, 12] }
luminance = 150
[[exterior]]
name = "behind the room"
box = { min = [-5, 10, 0], max = [12, 20, 15] }
luminance = 150
[[exterior]]
name = "far to the side"
box = { min = [-60, -6, 0], max = [-50, -1, 3] }
luminance = 150
"#,
        )
        .toml();
    let scene = parse("far", &toml);
    let c = classify(&scene);
    println!("far: {}", c.summary());
    let ceiling = find_face(&c, FaceOwner::Room, -DVec3::Z);
    let e = c.entry(ceiling, 0);
    assert_eq!(e.class, FaceClass::PartlyLit);
    assert_eq!(
        e.occluders,
        vec![1],
        "the cabinet shadows the ceiling, the low box cannot"
    );
    // Solid indices: objects 0, 1; exteriors 2 (across), 3 (behind), 4 (side).
    assert_eq!(e.exteriors, vec![2]);
    let floor = find_face(&c, FaceOwner::Room, DVec3::Z);
    assert_eq!(c.entry(floor, 0).exteriors, vec![2]);
    for e in &c.entries {
        assert!(
            !e.exteriors.contains(&3),
            "a building behind the room is never seen"
        );
    }
    // The far wall (y = 4, receiving -y) sees the street, and the side block at a grazing
    // angle is out of its reach too.
    let back = find_face(&c, FaceOwner::Room, -DVec3::Y);
    assert_eq!(c.entry(back, 0).exteriors, vec![2]);
    check_conservative(&scene, &c, 20, 4);
}

#[test]
fn separating_axis_basics() {
    let unit = |lo: DVec3| {
        ConvexSet::solid(&skylight::geometry::ConvexSolid::from_box(lo, lo + DVec3::ONE).unwrap())
    };
    let a = unit(DVec3::ZERO);
    assert!(a.separated(&unit(v3(1.1, 0.0, 0.0)), 1e-9));
    assert!(
        !a.separated(&unit(v3(1.0, 0.5, 0.5)), 1e-9),
        "touching counts as intersecting"
    );
    // Diagonal neighbours that only an edge-cross axis separates: two boxes rotated 45°
    // would need it; here a thin slanted polygon beside a box edge.
    let tri = [v3(1.05, 1.05, -1.0), v3(1.05, 1.05, 2.0), v3(2.0, 0.5, 0.5)];
    let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]).normalize();
    let t = ConvexSet::polygon(&tri, n);
    assert!(a.separated(&t, 1e-9));
    // A cone set (a point with rays) reaches far.
    let cone = ConvexSet::polygon(
        &[
            v3(-1.0, -1.0, 5.0),
            v3(-0.9, -1.0, 5.0),
            v3(-1.0, -0.9, 5.0),
        ],
        DVec3::Z,
    );
    assert!(a.separated(&cone, 1e-9));
    let cone = cone.with_rays(vec![v3(0.0, 0.0, -1.0), v3(0.3, 0.3, -1.0)]);
    assert!(!a.separated(&cone, 1e-9));
}

/// The seed paper's example as shipped in `scenes/`: an eave flush with the window head,
/// a building across the street, desks, computers and a cooler.
#[test]
fn computer_room_lists_are_conservative() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/computer-room.toml");
    let scene = skylight::scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let c = classify(&scene);
    let sum = c.summary();
    println!("computer room: {sum}");
    assert_eq!(sum.lit + sum.partly_lit + sum.unlit, c.faces.len());
    // Every computer's back face and every desk's underside faces away from the window.
    assert!(sum.unlit >= 2 * 6);
    check_conservative(&scene, &c, 20, 11);
}

/// A big random room for the index test: boxes on a jittered grid of 1.5 m cells (some with
/// a second box standing on them, face to face), boxes turned about z, slanted panels,
/// boxes against the window wall (some poking through its plane by less than the
/// validation tolerance), windows in two walls and the roof, three exterior blocks; all
/// turned and moved by `m`, so that no face is axis-aligned in the scene's frame.
fn crowded_room(rng: &mut TestRng, m: Motion) -> String {
    let (lx, ly, lz) = (18.0, 12.0, 3.5);
    let mut s = String::from("[sky]\nmodel = \"cie-overcast\"\nluminance = 3000.0\n");
    s += "[ground]\nreflectance = 0.2\n";
    s += &format!(
        "[room]\npolyhedron = {}\nreflectance = 0.5\n",
        m.boxed(v3(0.0, 0.0, 0.0), v3(lx, ly, lz))
    );
    let windows = [
        rect(1, 0.0, (1.0, 4.5), (0.8, 2.6)),
        rect(1, 0.0, (7.0, 9.0), (0.3, 3.0)),
        rect(1, 0.0, (12.0, 17.0), (1.2, 2.2)),
        rect(0, 0.0, (3.0, 8.0), (1.0, 2.5)),
        rect(2, lz, (8.0, 10.0), (5.0, 7.0)),
    ];
    for w in &windows {
        s += &format!("[[window]]\npolygon = {}\n", m.polygon(w));
    }
    let object = |s: &mut String, solid: String| {
        *s += &format!("[[object]]\n{solid}\nreflectance = 0.4\n");
    };
    for i in 0..12 {
        for j in 0..8 {
            let (x0, y0) = (i as f64 * 1.5, j as f64 * 1.5);
            let kind = rng.gen_range(0..10);
            // Room for the objects in the cell: a small gap to its sides.
            let cx = x0 + 0.75 + rng.gen_range(-0.1..0.1);
            let cy = y0 + 0.75 + rng.gen_range(-0.1..0.1);
            let half = v3(rng.gen_range(0.2..0.6), rng.gen_range(0.2..0.6), 0.0);
            let lo = v3(cx - half.x, cy - half.y, 0.0);
            let hi = v3(cx + half.x, cy + half.y, rng.gen_range(0.3..1.6));
            match kind {
                0..=2 => object(&mut s, format!("polyhedron = {}", m.boxed(lo, hi))),
                3 => {
                    // A box with a shelf standing on it (touching face to face).
                    object(&mut s, format!("polyhedron = {}", m.boxed(lo, hi)));
                    let top = v3(hi.x, hi.y, hi.z + rng.gen_range(0.2..1.0));
                    object(
                        &mut s,
                        format!("polyhedron = {}", m.boxed(v3(lo.x, lo.y, hi.z), top)),
                    );
                }
                4 | 5 => {
                    // Turned about z (its corners stay within 0.6 √2 < 0.75 of the centre
                    // only when both halves are small: keep them under 0.45).
                    let t = Motion {
                        angle: rng.gen_range(0.0..3.0),
                        offset: v3(cx, cy, 0.0),
                    };
                    let h = half.min(DVec3::splat(0.45));
                    let mut v = Vec::new();
                    for k in 0..8 {
                        let p = v3(
                            if k & 1 == 0 { -h.x } else { h.x },
                            if k & 2 == 0 { -h.y } else { h.y },
                            if k & 4 == 0 { 0.2 } else { hi.z + 0.2 },
                        );
                        v.push(m.apply(t.apply(p)));
                    }
                    let vs: Vec<String> = v
                        .iter()
                        .map(|q| format!("[{:?}, {:?}, {:?}]", q.x, q.y, q.z))
                        .collect();
                    object(
                        &mut s,
                        format!(
                            "polyhedron = {{ vertices = [{}], faces = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]] }}",
                            vs.join(", ")
                        ),
                    );
                }
                6 => {
                    let z0 = rng.gen_range(0.2..1.5);
                    let p = [
                        v3(lo.x, lo.y, z0),
                        v3(hi.x, lo.y, z0),
                        v3(hi.x, hi.y, z0 + 0.8),
                        v3(lo.x, hi.y, z0 + 0.8),
                    ];
                    object(&mut s, format!("polygon = {}", m.polygon(&p)));
                }
                _ => {}
            }
        }
    }
    // Thin boxes against the window wall y = 0 (4 cm deep: the first row of cells keeps
    // 5 cm clear of the wall), some in front of the windows; half of them reach 1e-5 m
    // through the wall's plane, within the validation tolerance (2.2e-5 m here), so that
    // the lists must also hold what they poke out into.
    for k in 0..6 {
        let x = 0.5 + 3.0 * k as f64;
        let poke = if k % 2 == 0 { -1e-5 } else { 0.0 };
        object(
            &mut s,
            format!(
                "polyhedron = {}",
                m.boxed(v3(x, poke, 0.0), v3(x + 0.8, 0.04, 2.0 + 0.2 * k as f64))
            ),
        );
    }
    for k in 0..3 {
        let x = -6.0 + 9.0 * k as f64;
        s += &format!(
            "[[exterior]]\npolyhedron = {}\nluminance = {}\n",
            m.boxed(v3(x, -20.0, 0.0), v3(x + 7.0, -12.0, 4.0 + 5.0 * k as f64)),
            50.0 + 40.0 * k as f64
        );
    }
    s
}

/// The spatial index only prunes: the classification with it equals the one that tests
/// every object against every (face, window) pair, list for list and in the same order,
/// in crowded random rooms turned off the axes. A query that left out a candidate it
/// should not (too small a box, a slab too tight) changes some list here.
#[test]
fn index_equals_exhaustive_classification() {
    let motions = [
        Motion::IDENTITY,
        Motion {
            angle: 0.7,
            offset: v3(35.0, -12.0, 0.0),
        },
    ];
    for (seed, m) in motions.iter().enumerate() {
        let mut r = rng(4242 + seed as u64);
        let text = crowded_room(&mut r, *m);
        let scene = parse(&format!("crowded{seed}"), &text);
        let n = scene.objects.len();
        assert!(n >= 60, "only {n} objects");
        let fast = classify(&scene);
        let all = skylight::classify::classify_exhaustive(&scene);
        let sum = fast.summary();
        println!("crowded room {seed}: {n} objects, {sum}");
        assert_eq!(fast.faces, all.faces);
        for (i, (a, b)) in fast.entries.iter().zip(&all.entries).enumerate() {
            let (face, w) = (i / fast.window_count, i % fast.window_count);
            assert_eq!(
                a, b,
                "face {face} ({:?} face {}) window {w}: indexed {a:?}, exhaustive {b:?}",
                fast.faces[face].owner, fast.faces[face].face
            );
        }
        assert_eq!(fast, all);
        // Not vacuous: many lists, most of them much shorter than the object count.
        assert!(sum.partly_lit > 100 && sum.unlit > 100, "{sum}");
        assert!(sum.mean_occluders < n as f64 / 4.0, "{sum}");
    }
}
