//! Vertical sky component (`skylight vsc`, `skylight::metrics::vsc`) against oracles that
//! share no code with it: the closed form of the unobstructed CIE vertical plane, a
//! quadrature for a continuous obstruction parallel to the facade, and a Monte Carlo ray
//! caster of its own with an eave, a building and a tower.

use crate::common::{rng, Rng};
use glam::DVec3;
use rayon::prelude::*;
use skylight::metrics::vsc::VscScene;
use skylight::scene::{parse_str, Scene};
use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_skylight");

/// (π/6 + 4/9)/(7π/9): an unobstructed vertical plane under the CIE overcast sky.
fn unobstructed() -> f64 {
    100.0 * (PI / 6.0 + 4.0 / 9.0) / (7.0 * PI / 9.0)
}

/// A 6 × 4 × 3 m room with a window in the wall y = 0, a uniform sky of its own (VSC
/// ignores it) and a ground (VSC ignores it too), plus `extra` TOML.
fn site(extra: &str) -> Scene {
    let text = format!(
        "[sky]\nmodel = \"uniform\"\nluminance = 5000\n[ground]\nreflectance = 0.3\n\
         [room]\nbox = {{ min = [0, 0, 0], max = [6, 4, 3] }}\nreflectance = 0.5\n\
         [[window]]\npolygon = [[2, 0, 1], [4, 0, 1], [4, 0, 2], [2, 0, 2]]\n{extra}"
    );
    parse_str(&text, Path::new("site.toml")).unwrap()
}

#[test]
fn unobstructed_facade_is_the_closed_form() {
    let v = VscScene::new(&site("")).unwrap();
    for (p, n) in [
        (DVec3::new(3.0, 0.0, 1.5), DVec3::NEG_Y),
        (DVec3::new(0.0, 2.0, 0.4), DVec3::NEG_X),
        (DVec3::new(6.0, 1.0, 2.9), DVec3::new(5.0, 0.0, 0.0)),
        (DVec3::new(1.0, 4.0, 0.0), DVec3::new(0.0, 1e300, 0.0)),
    ] {
        let got = v.vsc_percent(p, n);
        assert!(
            (got - unobstructed()).abs() < 1e-11 * unobstructed(),
            "at {p:?}: {got} vs {}",
            unobstructed()
        );
    }
    // On the roof, facing up: the whole sky, 100 % by definition.
    let roof = v.vsc_percent(DVec3::new(3.0, 2.0, 3.0), DVec3::Z);
    assert!((roof - 100.0).abs() < 1e-11, "{roof}");
}

/// VSC at a vertical plane facing a continuous horizontal obstruction whose top edge is
/// `rise` above the point at horizontal distance `d`: along azimuth φ from the normal the
/// edge's elevation is α(φ) = atan(rise·cos φ / d), and
/// E / Lz = ∫ cos φ ∫_α^{π/2} (1 + 2 sin γ)/3 · cos² γ dγ dφ, the inner integral in closed
/// form, the outer by composite Simpson over (−π/2, π/2).
fn continuous_obstruction(rise: f64, d: f64) -> f64 {
    let inner = |a: f64| {
        let g = |x: f64| (x + x.sin() * x.cos()) / 2.0 - 2.0 / 3.0 * x.cos().powi(3);
        (g(PI / 2.0) - g(a)) / 3.0
    };
    let f = |phi: f64| phi.cos() * inner((rise * phi.cos() / d).atan());
    let n = 20_000;
    let h = PI / n as f64;
    let mut sum = f(-PI / 2.0) + f(PI / 2.0);
    for k in 1..n {
        let x = -PI / 2.0 + k as f64 * h;
        sum += if k % 2 == 1 { 4.0 } else { 2.0 } * f(x);
    }
    100.0 * (sum * h / 3.0) / (7.0 * PI / 9.0)
}

#[test]
fn a_continuous_obstruction_matches_quadrature() {
    // A block 1e7 m long (infinite to 1e-12 here), 20 m deep, parallel to the facade.
    let (p, d) = (DVec3::new(3.0, 0.0, 1.5), 20.0);
    assert!((continuous_obstruction(0.0, d) - unobstructed()).abs() < 1e-12);
    for deg in [10.0f64, 25.0, 40.0, 60.0] {
        let rise = d * deg.to_radians().tan();
        let block = format!(
            "[[exterior]]\nname = \"block\"\nbox = {{ min = [-1e7, -{}, 0], max = [1e7, -{d}, {}] }}\nluminance = 100\n",
            d + 20.0,
            p.z + rise
        );
        let v = VscScene::new(&site(&block)).unwrap();
        let got = v.vsc_percent(p, DVec3::NEG_Y);
        let want = continuous_obstruction(rise, d);
        eprintln!("obstruction at {deg}°: VSC {got:.6} % (quadrature {want:.6} %)");
        assert!((got - want).abs() < 1e-9 * want, "{deg}°: {got} vs {want}");
    }
    // BR 209's rule of thumb: a 25° obstruction leaves about 27 %.
    let br = continuous_obstruction(20.0 * 25f64.to_radians().tan(), 20.0);
    assert!((br - 27.0).abs() < 1.0, "{br}");
}

/// An axis-aligned box as (min, max).
type Aabb = (DVec3, DVec3);

/// The entry distance of the ray o + t·d into `b` (t > 0), by slabs.
fn ray_box(o: DVec3, d: DVec3, b: &Aabb) -> Option<f64> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        let (lo, hi) = (b.0[k], b.1[k]);
        if d[k] == 0.0 {
            if o[k] < lo || o[k] > hi {
                return None;
            }
            continue;
        }
        let (a, c) = ((lo - o[k]) / d[k], (hi - o[k]) / d[k]);
        t0 = t0.max(a.min(c));
        t1 = t1.min(a.max(c));
    }
    (t0 < t1 && t1 > 1e-9).then_some(t0)
}

/// Monte Carlo VSC: cosine-weighted directions about `n`, each worth the CIE sky's
/// (1 + 2 sin γ)/3 when above the horizon and blocked by no box (the room's box and the
/// exteriors), E = π · mean; returns (VSC %, its standard error).
fn monte_carlo(p: DVec3, n: DVec3, boxes: &[Aabb], rays: usize, seed: u64) -> (f64, f64) {
    let n = n.normalize();
    let t = if n.z.abs() < 0.9 { DVec3::Z } else { DVec3::X };
    let u = t.cross(n).normalize();
    let w = n.cross(u);
    let chunks = 64;
    let sums: Vec<(f64, f64)> = (0..chunks)
        .into_par_iter()
        .map(|c| {
            let mut r = rng(seed * 1000 + c as u64);
            let (mut s, mut s2) = (0.0, 0.0);
            for _ in 0..rays / chunks {
                let (a, b): (f64, f64) = (r.gen(), r.gen());
                let (rad, phi) = (a.sqrt(), 2.0 * PI * b);
                let d = u * rad * phi.cos() + w * rad * phi.sin() + n * (1.0 - a).sqrt();
                // Leave the surface: a point on the room's face starts on its box.
                let o = p + n * 1e-9;
                let blocked = d.z <= 0.0 || boxes.iter().any(|bx| ray_box(o, d, bx).is_some());
                let l = if blocked {
                    0.0
                } else {
                    (1.0 + 2.0 * d.z) / 3.0
                };
                s += l;
                s2 += l * l;
            }
            (s, s2)
        })
        .collect();
    let m = (rays / chunks * chunks) as f64;
    let (s, s2) = sums.iter().fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    let mean = s / m;
    let se = ((s2 / m - mean * mean) / m).sqrt();
    let scale = 100.0 * PI / (7.0 * PI / 9.0);
    (scale * mean, scale * se)
}

#[test]
fn obstructed_facades_match_an_independent_monte_carlo() {
    let room: Aabb = (DVec3::ZERO, DVec3::new(6.0, 4.0, 3.0));
    let eave: Aabb = (DVec3::new(-1.0, -1.2, 3.0), DVec3::new(6.0, 0.0, 3.2));
    let building: Aabb = (DVec3::new(-10.0, -30.0, 0.0), DVec3::new(20.0, -20.0, 12.0));
    let tower: Aabb = (DVec3::new(12.0, -18.0, 0.0), DVec3::new(16.0, -14.0, 30.0));
    let wing: Aabb = (DVec3::new(6.0, -6.0, 0.0), DVec3::new(9.0, 0.0, 8.0));
    let exteriors = [
        ("eave", eave),
        ("building", building),
        ("tower", tower),
        ("wing", wing),
    ];
    let mut extra = String::new();
    for (name, (lo, hi)) in exteriors {
        extra.push_str(&format!(
            "[[exterior]]\nname = \"{name}\"\nbox = {{ min = [{}, {}, {}], max = [{}, {}, {}] }}\nluminance = 100\n",
            lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
        ));
    }
    let v = VscScene::new(&site(&extra)).unwrap();
    let mut boxes = vec![room];
    boxes.extend(exteriors.iter().map(|e| e.1));
    let cases = [
        // The window centre, under the eave, beside the wing.
        (DVec3::new(3.0, 0.0, 1.5), DVec3::NEG_Y),
        // Low on the facade, near the wing's corner.
        (DVec3::new(5.5, 0.0, 0.3), DVec3::NEG_Y),
        // On the wing's side wall, looking at the room's facade... and the street.
        (DVec3::new(6.0, -3.0, 2.0), DVec3::NEG_X),
        // A point on the street in front of the facade, facing up-ish.
        (DVec3::new(2.0, -8.0, 1.0), DVec3::new(0.0, 0.5, 1.0)),
    ];
    for (k, (p, n)) in cases.into_iter().enumerate() {
        let got = v.vsc_percent(p, n);
        let (mc, se) = monte_carlo(p, n, &boxes, 2_000_000, 7 + k as u64);
        let z = (got - mc) / se.max(1e-12);
        eprintln!("{p:?}: VSC {got:.5} %, Monte Carlo {mc:.5} ± {se:.5} % (z = {z:.2})");
        assert!(z.abs() < 4.5, "{p:?}: {got} vs {mc} ± {se}");
        assert!((0.0..=100.0).contains(&got), "{got}");
    }
}

#[test]
fn the_command_writes_the_contract_columns_and_refuses_bad_points() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("vsc-cli");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/simple-room.toml");
    // Without --points: the outside centre of each window.
    let o = Command::new(BIN).arg("vsc").arg(&scene).output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8(o.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("x,y,z,nx,ny,nz,vsc_percent"));
    let row: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|f| f.parse().unwrap())
        .collect();
    assert_eq!(&row[..6], &[3.0, 0.0, 1.6500000000000001, 0.0, -1.0, 0.0]);
    assert!((row[6] - unobstructed()).abs() < 1e-11);
    assert_eq!(lines.next(), None);
    // With points, to a file; a point inside the room is refused naming its line.
    let pts = dir.join("p.csv");
    std::fs::write(&pts, "x,y,z,nx,ny,nz\n3,0,1.5,0,-1,0\n3,-5,0.1,0,1,0\n").unwrap();
    let out = dir.join("vsc.csv");
    let o = Command::new(BIN)
        .arg("vsc")
        .arg(&scene)
        .arg("--points")
        .arg(&pts)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap().lines().count(), 3);
    std::fs::write(&pts, "x,y,z,nx,ny,nz\n3,0,1.5,0,-1,0\n3,2,1.5,0,-1,0\n").unwrap();
    let o = Command::new(BIN)
        .arg("vsc")
        .arg(&scene)
        .arg("--points")
        .arg(&pts)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("p.csv") && err.contains("line 3") && err.contains("inside the room"),
        "{err}"
    );
    assert!(o.stdout.is_empty());
}
