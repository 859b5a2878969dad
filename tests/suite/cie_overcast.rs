//! The CIE standard overcast sky against an independent reference: Gauss–Legendre
//! quadrature of E = ∫ L(θ) cos θ_P cos θ_W / r² dA over the window rectangle, with
//! L(θ) = Lz (1 + 2 sin θ) / 3 — sharing no code with the contour integration. The f64
//! reference must agree to 1e-9 relative, the GPU to 1e-4 (where E > 1 lx).

use crate::gpu_support;

use crate::common::{rect, skylight_ok, tbox, RoomToml};
use glam::DVec3;
use skylight::direct::{direct_illuminance, DirectScene};
use std::ffi::OsStr;
use std::path::Path;

/// Gauss–Legendre nodes and weights on [-1, 1] by Newton iteration on P_n.
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let (mut p0, mut p1) = (1.0, x);
        for k in 2..=n {
            let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
            p0 = p1;
            p1 = p2;
        }
        let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out
}

/// Illuminance at P (normal n) from a window rectangle corner + s·eu + t·ev (s, t in [0, 1])
/// under the CIE overcast sky seen straight through it (no obstruction, no ground: the
/// window lies wholly above P's horizon, and in front of P's tangent plane, in these cases:
/// the integrand is smooth), by a tensor Gauss rule on a
/// grid of sub-squares.
fn quadrature(p: DVec3, n: DVec3, corner: DVec3, eu: DVec3, ev: DVec3, lz: f64) -> f64 {
    let rule = gauss_legendre(24);
    let cells = 8;
    let normal_w = eu.cross(ev).normalize();
    let area = eu.cross(ev).length();
    let mut sum = 0.0;
    for ci in 0..cells {
        for cj in 0..cells {
            for (xs, ws) in &rule {
                for (xt, wt) in &rule {
                    let s = (ci as f64 + 0.5 * (xs + 1.0)) / cells as f64;
                    let t = (cj as f64 + 0.5 * (xt + 1.0)) / cells as f64;
                    let q = corner + eu * s + ev * t;
                    let d = q - p;
                    let r2 = d.length_squared();
                    let u = d / r2.sqrt();
                    let cos_p = n.dot(u).max(0.0);
                    let cos_w = normal_w.dot(u).abs();
                    let lum = lz * (1.0 + 2.0 * u.z.max(0.0)) / 3.0;
                    sum += ws * wt * 0.25 / (cells * cells) as f64 * lum * cos_p * cos_w / r2;
                }
            }
        }
    }
    sum * area
}

struct Case {
    name: &'static str,
    window: [[f64; 3]; 4],
    points: Vec<(DVec3, DVec3)>,
}

fn scene_text(window: &[[f64; 3]; 4]) -> String {
    let w: Vec<DVec3> = window.iter().map(|v| DVec3::from_array(*v)).collect();
    RoomToml::new()
        .cie_overcast(2500.0)
        .reflectance(0.5)
        .window(&w)
        .toml()
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "wall window, floor and desk-height points",
            window: [
                [2.0, 0.0, 0.9],
                [4.0, 0.0, 0.9],
                [4.0, 0.0, 2.4],
                [2.0, 0.0, 2.4],
            ],
            points: vec![
                (DVec3::new(3.0, 2.0, 0.0), DVec3::Z),
                (DVec3::new(1.0, 3.0, 0.8), DVec3::Z),
                (
                    DVec3::new(5.5, 1.0, 0.5),
                    DVec3::new(-0.3, -0.5, 0.8).normalize(),
                ),
                (DVec3::new(3.0, 3.9, 0.7), DVec3::new(0.0, -1.0, 0.0)),
            ],
        },
        Case {
            name: "roof light, points on the floor and a wall",
            window: [
                [2.5, 1.5, 3.0],
                [3.5, 1.5, 3.0],
                [3.5, 2.5, 3.0],
                [2.5, 2.5, 3.0],
            ],
            points: vec![
                (DVec3::new(3.0, 2.0, 0.0), DVec3::Z),
                (DVec3::new(0.5, 0.5, 0.0), DVec3::Z),
                (DVec3::new(0.0, 2.0, 1.5), DVec3::X),
            ],
        },
    ]
}

#[test]
fn f64_matches_quadrature_to_1e9() {
    for case in cases() {
        let scene =
            skylight::scene::parse_str(&scene_text(&case.window), Path::new("cie.toml")).unwrap();
        let ds = DirectScene::new(&scene);
        let w = &case.window;
        let corner = DVec3::from_array(w[0]);
        let eu = DVec3::from_array(w[1]) - corner;
        let ev = DVec3::from_array(w[3]) - corner;
        for (p, n) in &case.points {
            let exact = direct_illuminance(&ds, *p, *n).total();
            let q = quadrature(*p, *n, corner, eu, ev, 2500.0);
            let rel = (exact - q).abs() / q;
            eprintln!(
                "{}: p={p:?}: exact {exact:.12} quadrature {q:.12} rel {rel:.2e}",
                case.name
            );
            assert!(
                rel < 1e-9,
                "{}: exact {exact} vs quadrature {q} (rel {rel:.3e})",
                case.name
            );
        }
    }
}

#[test]
fn gpu_matches_quadrature_to_1e4() {
    let Some(ctx) = gpu_support::gpu_or_skip("gpu_matches_quadrature_to_1e4") else {
        return;
    };
    for case in cases() {
        let scene =
            skylight::scene::parse_str(&scene_text(&case.window), Path::new("cie.toml")).unwrap();
        let eval = skylight::gpu::GpuEvaluator::new(&ctx, &scene);
        let (gpu, _) = eval.evaluate_points(&case.points).unwrap();
        let w = &case.window;
        let corner = DVec3::from_array(w[0]);
        let eu = DVec3::from_array(w[1]) - corner;
        let ev = DVec3::from_array(w[3]) - corner;
        for ((p, n), g) in case.points.iter().zip(&gpu) {
            let q = quadrature(*p, *n, corner, eu, ev, 2500.0);
            let rel = (g.total() - q).abs() / q;
            assert!(
                q > 1.0 && rel < 1e-4,
                "{}: gpu {} vs quadrature {q} (rel {rel:.3e})",
                case.name,
                g.total()
            );
        }
    }
}

// ---------------------------------------------------------------------------------------
// The daylight factor as the crate reports it (the `points` library path and the
// `skylight points` command), in a room with obstructions, against an independent
// quadrature.
//
// The reference integrates E = τ ∫∫ L(q) cos θ_P cos θ_W / r² dA over the window
// rectangle (in the wall y = 0), where L is what the ray from P through q meets: the desk
// (interior, black) between P and the window, the exterior building beyond it, the
// ground below the horizon (ρ · E_h / π), or the CIE sky Lz (1 + 2 sin θ) / 3. Its
// ray-versus-box tests and its quadrature are written here. The integrand is only
// piecewise smooth, so the quadrature splits the window where it jumps: in s (along the
// wall) at the projections of the boxes' vertical edges, and for each s in t (up the wall)
// at the horizon, the tangent plane of P and the exact t-interval each box covers; each
// piece gets a Gauss–Legendre rule whose nodes are classified by ray tests. The outer rule also breaks where slanted silhouette lines cross horizontal
// ones (kinks of the inner integral), so every piece is smooth and Gauss–Legendre
// converges fast: the test checks that doubling the subdivision changes the result by
// less than 1e-11 relative, so the 1e-9 tolerance (the f64 reference's, as above) is all
// the crate's.

/// The DF denominator written out: E_h = (7/9) π Lz for the CIE overcast sky (checked by
/// quadrature in `cie_horizontal_illuminance_is_seven_ninths_pi_lz`).
fn cie_e_h(lz: f64) -> f64 {
    7.0 / 9.0 * std::f64::consts::PI * lz
}

#[test]
fn cie_horizontal_illuminance_is_seven_ninths_pi_lz() {
    // E_h = ∫ L(θ) sin θ dω over the upper hemisphere, dω = cos θ dθ dφ (θ: altitude).
    let lz = 2500.0;
    let rule = gauss_legendre(40);
    let h = std::f64::consts::FRAC_PI_2;
    let mut e = 0.0;
    for (x, w) in &rule {
        let th = 0.5 * h * (x + 1.0);
        let l = lz * (1.0 + 2.0 * th.sin()) / 3.0;
        e += 0.5 * h * w * l * th.sin() * th.cos() * 2.0 * std::f64::consts::PI;
    }
    assert!(
        (e - cie_e_h(lz)).abs() < 1e-12 * e,
        "{e} vs {}",
        cie_e_h(lz)
    );
}

/// An axis-aligned box.
#[derive(Clone, Copy, Debug)]
struct Aabb {
    lo: DVec3,
    hi: DVec3,
}

/// The room with obstructions for the daylight-factor check, all in plain numbers so
/// that the reference can use them without the crate.
struct DfRoom {
    lz: f64,
    ground_reflectance: f64,
    transmittance: f64,
    /// Window: x in [s0, s1], z in [t0, t1], in the wall y = 0.
    window: (f64, f64, f64, f64),
    desk: Aabb,
    building: Aabb,
    building_luminance: f64,
}

const DF_ROOM: DfRoom = DfRoom {
    lz: 2500.0,
    ground_reflectance: 0.2,
    transmittance: 0.8,
    window: (2.0, 4.0, 0.9, 2.4),
    desk: Aabb {
        lo: DVec3::new(2.5, 1.0, 0.0),
        hi: DVec3::new(3.5, 1.5, 0.75),
    },
    building: Aabb {
        lo: DVec3::new(-10.0, -30.0, 0.0),
        hi: DVec3::new(20.0, -20.0, 12.0),
    },
    building_luminance: 150.0,
};

fn df_room_text(r: &DfRoom) -> String {
    let (s0, s1, t0, t1) = r.window;
    RoomToml::new()
        .cie_overcast(r.lz)
        .ground(r.ground_reflectance)
        .reflectance(0.5)
        .window_transmittance(&rect(1, 0.0, (s0, s1), (t0, t1)), r.transmittance)
        .extra(&format!(
            "[[object]]\nname = \"desk\"\nbox = {}\nreflectance = 0.4\n\
             [[exterior]]\nname = \"building\"\nbox = {}\nluminance = {:?}\n",
            tbox(r.desk.lo, r.desk.hi),
            tbox(r.building.lo, r.building.hi),
            r.building_luminance
        ))
        .toml()
}

/// Points (position, unit normal) seeing the window with every kind of obstruction: the
/// desk in front of the window, the building, ground below the horizon.
fn df_points() -> Vec<(DVec3, DVec3)> {
    vec![
        // On the floor behind the desk: the desk hides the window's lower part.
        (DVec3::new(3.0, 2.5, 0.0), DVec3::Z),
        (DVec3::new(2.2, 1.8, 0.0), DVec3::Z),
        // Desk height, away from the desk.
        (DVec3::new(1.0, 3.0, 0.8), DVec3::Z),
        // Tilted receiver.
        (
            DVec3::new(5.5, 1.0, 0.5),
            DVec3::new(-0.3, -0.5, 0.8).normalize(),
        ),
        // Above the sill: ground seen below the horizon, the building, the sky.
        (DVec3::new(3.0, 4.0, 1.2), DVec3::new(0.0, -1.0, 0.0)),
        (DVec3::new(2.0, 2.0, 1.8), DVec3::new(0.0, -1.0, 0.0)),
        (
            DVec3::new(4.5, 3.0, 1.5),
            DVec3::new(-0.2, -0.6, 0.3).normalize(),
        ),
    ]
}

/// The λ-range of the line P + λ (q − P) inside the slab lo ≤ coordinate ≤ hi, given the
/// coordinate at P (`p`) and its change per unit λ (`dp`); None if empty.
fn slab(p: f64, dp: f64, lo: f64, hi: f64) -> Option<(f64, f64)> {
    if dp == 0.0 {
        return (lo <= p && p <= hi).then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    let (a, b) = ((lo - p) / dp, (hi - p) / dp);
    Some((a.min(b), a.max(b)))
}

/// Does the ray P + λ d, λ in (lam0, lam1), meet the box? (Slab test.)
fn ray_hits_box(p: DVec3, d: DVec3, b: &Aabb, lam0: f64, lam1: f64) -> bool {
    let (mut a, mut z) = (lam0, lam1);
    for k in 0..3 {
        match slab(p[k], d[k], b.lo[k], b.hi[k]) {
            None => return false,
            Some((l0, l1)) => {
                a = a.max(l0);
                z = z.min(l1);
            }
        }
    }
    a < z
}

/// For the window column x = s: the interval of t (height on the window) whose rays
/// P → (s, 0, t), continued for λ in (lam0, lam1), meet the box; None if none do.
fn box_t_interval(p: DVec3, s: f64, b: &Aabb, lam0: f64, lam1: f64) -> Option<(f64, f64)> {
    // x and y along the ray do not depend on t.
    let (xa, xb) = slab(p.x, s - p.x, b.lo.x, b.hi.x)?;
    let (ya, yb) = slab(p.y, -p.y, b.lo.y, b.hi.y)?;
    let la = xa.max(ya).max(lam0);
    let lb = xb.min(yb).min(lam1);
    if la >= lb {
        return None;
    }
    // (P is never straight above or below a box in these cases, so the ray enters it at
    // λ > 0 and the division below is safe.)
    assert!(
        la > 0.0,
        "P = {p:?} lies over or under the box {b:?}: not handled"
    );
    // z = P.z + λ u with u = t − P.z must reach [zlo, zhi] for some λ in [la, lb].
    let (zlo, zhi) = (b.lo.z - p.z, b.hi.z - p.z);
    let u0 = (zlo / la).min(zlo / lb);
    let u1 = (zhi / la).max(zhi / lb);
    Some((p.z + u0, p.z + u1))
}

/// Luminance (× transmittance) seen from P through window point q = (s, 0, t).
fn df_luminance(r: &DfRoom, p: DVec3, q: DVec3) -> f64 {
    let d = q - p;
    if ray_hits_box(p, d, &r.desk, 0.0, 1.0) {
        return 0.0;
    }
    let l = if ray_hits_box(p, d, &r.building, 1.0, f64::INFINITY) {
        r.building_luminance
    } else if d.z < 0.0 {
        r.ground_reflectance * cie_e_h(r.lz) / std::f64::consts::PI
    } else {
        r.lz * (1.0 + 2.0 * d.z / d.length()) / 3.0
    };
    r.transmittance * l
}

/// Illuminance at P (unit normal n) by the split quadrature described above; `cells`
/// subdivisions of every smooth s-segment.
fn df_quadrature(r: &DfRoom, p: DVec3, n: DVec3, cells: usize) -> f64 {
    let rule = gauss_legendre(20);
    let (s0, s1, t0, t1) = r.window;
    // Outer breakpoints: window edges and the projections of the boxes' vertical edges
    // from P onto the wall y = 0.
    let mut sb = vec![s0, s1];
    for b in [&r.desk, &r.building] {
        for x in [b.lo.x, b.hi.x] {
            for y in [b.lo.y, b.hi.y] {
                if y < p.y {
                    let s = p.x + (x - p.x) * p.y / (p.y - y);
                    sb.push(s);
                }
            }
        }
    }
    // Kinks: where a slanted silhouette line (the projection of a box edge parallel to y,
    // through P's vanishing point (P.x, P.z)) or P's tangent line crosses a horizontal
    // one (the window's sill and head, the horizon, the projections of the boxes' edges
    // parallel to x).
    let mut levels = vec![t0, t1, p.z];
    for b in [&r.desk, &r.building] {
        for y in [b.lo.y, b.hi.y] {
            if y < p.y {
                for z in [b.lo.z, b.hi.z] {
                    levels.push(p.z + (z - p.z) * p.y / (p.y - y));
                }
            }
        }
    }
    sb.push(p.x);
    for h in &levels {
        for b in [&r.desk, &r.building] {
            for x in [b.lo.x, b.hi.x] {
                for z in [b.lo.z, b.hi.z] {
                    if z != p.z {
                        sb.push(p.x + (h - p.z) / (z - p.z) * (x - p.x));
                    }
                }
            }
        }
        if n.x != 0.0 {
            sb.push(p.x + (n.y * p.y - n.z * (h - p.z)) / n.x);
        }
    }
    let mut sb: Vec<f64> = sb.into_iter().filter(|s| *s >= s0 && *s <= s1).collect();
    sb.sort_by(f64::total_cmp);
    let inner = |s: f64| -> f64 {
        let mut tb = vec![t0, t1, p.z];
        // P's tangent plane: n · ((s, 0, t) − P) = 0.
        if n.z != 0.0 {
            tb.push(p.z - (n.x * (s - p.x) - n.y * p.y) / n.z);
        }
        for (b, l0, l1) in [(&r.desk, 0.0, 1.0), (&r.building, 1.0, f64::INFINITY)] {
            if let Some((a, z)) = box_t_interval(p, s, b, l0, l1) {
                tb.push(a);
                tb.push(z);
            }
        }
        let mut tb: Vec<f64> = tb.into_iter().filter(|t| *t >= t0 && *t <= t1).collect();
        tb.sort_by(f64::total_cmp);
        let mut sum = 0.0;
        for w in tb.windows(2) {
            let (a, b) = (w[0], w[1]);
            if b - a <= 0.0 {
                continue;
            }
            // Each piece sees one source, so the integrand is smooth on it.
            for (x, wt) in &rule {
                let t = a + 0.5 * (b - a) * (x + 1.0);
                let q = DVec3::new(s, 0.0, t);
                let d = q - p;
                let r2 = d.length_squared();
                let rr = r2.sqrt();
                let cos_p = (n.dot(d) / rr).max(0.0);
                let cos_w = p.y / rr;
                sum += 0.5 * (b - a) * wt * df_luminance(r, p, q) * cos_p * cos_w / r2;
            }
        }
        sum
    };
    let mut e = 0.0;
    for seg in sb.windows(2) {
        let (a, b) = (seg[0], seg[1]);
        let h = (b - a) / cells as f64;
        for c in 0..cells {
            let lo = a + h * c as f64;
            for (x, w) in &rule {
                e += 0.5 * h * w * inner(lo + 0.5 * h * (x + 1.0));
            }
        }
    }
    e
}

/// Reference daylight factors (percent) with their quadrature convergence.
fn df_reference(pts: &[(DVec3, DVec3)]) -> Vec<f64> {
    let e_h = cie_e_h(DF_ROOM.lz);
    pts.iter()
        .map(|(p, n)| {
            let coarse = df_quadrature(&DF_ROOM, *p, *n, 12);
            let fine = df_quadrature(&DF_ROOM, *p, *n, 24);
            let conv = (fine - coarse).abs() / fine;
            assert!(
                fine > 1.0 && conv < 1e-11,
                "p={p:?}: quadrature not converged: {coarse} vs {fine} (rel {conv:.2e})"
            );
            100.0 * fine / e_h
        })
        .collect()
}

/// The reference's pieces really see what they should: the points see the desk, the
/// building and the ground (else the check below would not test them).
#[test]
fn df_reference_sees_every_obstruction() {
    let r = &DF_ROOM;
    let (s0, s1, t0, t1) = r.window;
    let mut seen = [false; 4]; // desk, building, ground, sky
    for (p, _) in df_points() {
        for i in 0..=40 {
            for j in 0..=40 {
                let q = DVec3::new(
                    s0 + (s1 - s0) * i as f64 / 40.0,
                    0.0,
                    t0 + (t1 - t0) * j as f64 / 40.0,
                );
                let d = q - p;
                if ray_hits_box(p, d, &r.desk, 0.0, 1.0) {
                    seen[0] = true;
                } else if ray_hits_box(p, d, &r.building, 1.0, f64::INFINITY) {
                    seen[1] = true;
                } else if d.z < 0.0 {
                    seen[2] = true;
                } else {
                    seen[3] = true;
                }
            }
        }
    }
    assert_eq!(seen, [true; 4], "desk, building, ground, sky seen");
}

/// `skylight::points::compute_points` (the f64 reference behind `skylight points`)
/// reports DF = 100 E / E_h with E_h = (7/9) π Lz: checked against the quadrature.
#[test]
fn cie_daylight_factor_with_obstructions_matches_quadrature() {
    let scene =
        skylight::scene::parse_str(&df_room_text(&DF_ROOM), Path::new("cie-df.toml")).unwrap();
    let pts = df_points();
    let reference = df_reference(&pts);
    let sample: Vec<skylight::points::SamplePoint> = pts
        .iter()
        .map(|(p, n)| skylight::points::SamplePoint { p: *p, n: *n })
        .collect();
    let got = skylight::points::compute_points(&scene, &sample);
    for (((p, _), want), r) in pts.iter().zip(&reference).zip(&got) {
        let rel = (r.df_percent - want).abs() / want;
        eprintln!(
            "p={p:?}: df {:.12} reference {want:.12} rel {rel:.2e}",
            r.df_percent
        );
        assert!(
            rel < 1e-9,
            "p={p:?}: df_percent {} vs reference {want} (rel {rel:.3e})",
            r.df_percent
        );
    }
}

/// The same through the command line: `skylight points --backend cpu` prints the
/// daylight factor in its last column.
#[test]
fn cie_daylight_factor_from_the_command_line() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cie-df-cli");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("room.toml");
    std::fs::write(&scene, df_room_text(&DF_ROOM)).unwrap();
    let pts = df_points();
    let mut csv = String::from("x,y,z,nx,ny,nz\n");
    for (p, n) in &pts {
        csv += &format!(
            "{:?},{:?},{:?},{:?},{:?},{:?}\n",
            p.x, p.y, p.z, n.x, n.y, n.z
        );
    }
    let input = dir.join("in.csv");
    std::fs::write(&input, csv).unwrap();
    let o = skylight_ok(&[
        OsStr::new("points"),
        scene.as_os_str(),
        OsStr::new("--points"),
        input.as_os_str(),
        OsStr::new("--backend"),
        OsStr::new("cpu"),
    ]);
    let out = String::from_utf8(o.stdout).unwrap();
    let mut lines = out.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "df_percent").unwrap();
    let reference = df_reference(&pts);
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), pts.len());
    for (row, want) in rows.iter().zip(&reference) {
        let df: f64 = row.split(',').nth(col).unwrap().parse().unwrap();
        let rel = (df - want).abs() / want;
        assert!(
            rel < 1e-9,
            "{row}: df {df} vs reference {want} (rel {rel:.3e})"
        );
    }
}
