//! Interreflection: closure and reciprocity of the form factors, energy balance in closed
//! enclosures against the closed form, the flux balance, an independent path tracer
//! against the exact gather, refinement on the scenes in `scenes/`, and the interpolated
//! mode against the exact gather (measured).

use crate::common;
use crate::gpu_support;

use crate::common::*;
use glam::DVec3;
use skylight::radiosity::*;
use skylight::scene::{Bounces, Interreflection, Scene};
use std::f64::consts::PI;
use std::path::Path;
use std::sync::Arc;

fn quiet(_: &str, _: u64, _: u64) {}

fn load(name: &str) -> Scene {
    skylight::scene::load(Path::new(&format!("scenes/{name}.toml"))).unwrap()
}

fn solve(scene: &Scene, bounces: Bounces, patch_size: f64, interpolation: bool) -> Solution {
    let opts = Options {
        bounces,
        patch_size,
        interpolation,
    };
    Solution::solve_with(scene, &opts, &quiet).unwrap()
}

const EMPTY_ROOM: &str = r#"
[sky]
luminance = 1000.0
[room]
box = { min = [0, 0, 0], max = [4, 3, 2.5] }
reflectance = { floor = 0.3, ceiling = 0.7, walls = 0.5 }
[[window]]
polygon = [[1, 0, 0.9], [3, 0, 0.9], [3, 0, 2.1], [1, 0, 2.1]]
[interreflection]
bounces = 4
patch_size = 0.5
"#;

/// The empty room with furniture: a desk on the floor, a box on the desk, a tall cabinet
/// beside the desk (cut by the desk top's plane), a shelf board (a flat polygon) in the
/// air and a box against the window wall.
fn furnished_room() -> Scene {
    let toml = format!(
        "{EMPTY_ROOM}
[[object]]
name = \"desk\"
box = {}
reflectance = 0.4
[[object]]
name = \"box on desk\"
box = {}
reflectance = 0.6
[[object]]
name = \"cabinet\"
box = {}
reflectance = 0.5
[[object]]
name = \"board\"
polygon = {}
reflectance = 0.8
[[object]]
name = \"crate\"
box = {}
reflectance = 0.3
",
        tbox(v3(1.0, 1.0, 0.0), v3(2.6, 1.8, 0.72)),
        tbox(v3(1.4, 1.3, 0.72), v3(1.9, 1.7, 1.1)),
        tbox(v3(2.8, 1.0, 0.0), v3(3.4, 1.5, 1.9)),
        tpoly(&[
            v3(0.3, 2.2, 1.6),
            v3(1.5, 2.2, 1.6),
            v3(1.5, 2.9, 1.7),
            v3(0.3, 2.9, 1.7)
        ]),
        tbox(v3(3.3, 0.0, 0.0), v3(3.9, 0.5, 0.6)),
    );
    scene("furnished", &toml)
}

/// Checks closure of the balanced factors and returns (balanced max error, raw max error).
fn closure_errors(enc: &Enclosure) -> (f64, f64) {
    let ff = &enc.form_factors;
    let mut worst: f64 = 0.0;
    for i in 0..ff.n {
        let s: f64 = ff.row(i).iter().sum::<f64>() + ff.to_windows[i];
        worst = worst.max((s - 1.0).abs());
    }
    (worst, ff.stats.raw_closure_error)
}

fn max_reciprocity_error(enc: &Enclosure) -> f64 {
    let ff = &enc.form_factors;
    let a = enc.areas();
    let mut worst: f64 = 0.0;
    for i in 0..ff.n {
        for j in 0..ff.n {
            let x = a[i] * ff.get(i, j);
            let y = a[j] * ff.get(j, i);
            let m = x.max(y);
            if m > 0.0 {
                worst = worst.max((x - y).abs() / m);
            }
        }
    }
    worst
}

#[test]
fn closure_in_an_empty_room() {
    let scene = scene("empty", EMPTY_ROOM);
    let enc = Enclosure::build(&scene, 0.5, &quiet).unwrap();
    let (balanced, raw) = closure_errors(&enc);
    println!(
        "empty room: {} patches; closure max |Σ_j F_ij + F_i→win − 1|: raw centroid {raw:.2e}, \
         balanced {balanced:.2e}",
        enc.patches.len()
    );
    assert!(balanced < 1e-6, "balanced closure error {balanced}");
    // Point factors partition the hemisphere: the raw closure is exact up to round-off.
    assert!(raw < 1e-9, "raw closure error {raw}");
    // Every patch sees something; the window factors are plausible.
    let fw = &enc.form_factors.to_windows;
    assert!(fw.iter().all(|f| (0.0..0.5).contains(f)));
    assert!(fw.iter().any(|f| *f > 0.05));
}

#[test]
fn closure_with_occluders() {
    // Contact regions (the desk's footprint, the box on the desk, the crate against the
    // wall) are not patches, so closure holds with objects too.
    let scene = furnished_room();
    let enc = Enclosure::build(&scene, 0.4, &quiet).unwrap();
    let (balanced, raw) = closure_errors(&enc);
    println!(
        "furnished room: {} patches, {} clipped occluders; closure: raw {raw:.2e}, balanced \
         {balanced:.2e}",
        enc.patches.len(),
        enc.form_factors.stats.clipped_occluders
    );
    assert!(enc.form_factors.stats.clipped_occluders > 0);
    assert!(balanced < 1e-6, "balanced closure error {balanced}");
    assert!(raw < 1e-9, "raw closure error {raw}");
}

#[test]
fn reciprocity_with_and_without_occluders() {
    for (name, scene) in [
        ("empty room", scene("empty", EMPTY_ROOM)),
        ("furnished room", furnished_room()),
        ("desks.toml", load("desks")),
    ] {
        let enc = Enclosure::build(&scene, 0.5, &quiet).unwrap();
        let st = &enc.form_factors.stats;
        let err = max_reciprocity_error(&enc);
        println!(
            "{name}: {} patches; centroid factors: reciprocity error max {:.3e}, \
             exchange-weighted {:.3e}; balancing: {} iterations, moved at most {:.3e} of a \
             hemisphere (area mean {:.3e}), max relative change {:.3e} (F ≥ 1e-3); balanced \
             reciprocity error {err:.2e}",
            enc.patches.len(),
            st.raw_reciprocity_max,
            st.raw_reciprocity_weighted,
            st.balance_iterations,
            st.balance_max_row_change,
            st.balance_mean_row_change,
            st.balance_max_rel_change
        );
        assert!(err < 1e-6, "{name}: reciprocity error {err}");
        // The centroid factors themselves are not reciprocal: the balancing had work to do.
        assert!(st.raw_reciprocity_weighted > 1e-4);
        assert!(st.closure_error < 1e-6);
    }
}

/// A closed box (no window) of uniform reflectance, with or without objects.
fn closed_box(rho: f64, with_objects: bool) -> Scene {
    let mut toml = format!(
        "[room]\nbox = {{ min = [0, 0, 0], max = [3, 2.5, 2] }}\nreflectance = {rho}\n\
         [interreflection]\nbounces = 3\npatch_size = 0.5\n"
    );
    if with_objects {
        toml += &format!(
            "[[object]]\nbox = {}\nreflectance = {rho}\n[[object]]\nbox = {}\nreflectance = {rho}\n\
             [[object]]\npolygon = {}\nreflectance = {rho}\n",
            tbox(v3(0.5, 0.5, 0.0), v3(1.7, 1.3, 0.7)),
            tbox(v3(0.8, 0.7, 0.7), v3(1.2, 1.1, 1.0)),
            tpoly(&[v3(2.0, 0.4, 1.2), v3(2.7, 0.4, 1.2), v3(2.7, 1.9, 1.5), v3(2.0, 1.9, 1.5)]),
        );
    }
    scene("closed", &toml)
}

#[test]
fn energy_balance_in_a_closed_enclosure() {
    let phi = 1000.0;
    for with_objects in [false, true] {
        let rho = 0.6;
        let scene = closed_box(rho, with_objects);
        let enc = Arc::new(Enclosure::build(&scene, 0.4, &quiet).unwrap());
        let s_total = enc.patches.total_area();
        // The known flux Φ on the floor (receiving face 0 of a box room is z = min).
        let floor = enc.patches.faces[0].face;
        let floor_area = enc.patches.faces[0].area;
        assert!(enc.patches.faces[0].frame.normal.z > 0.99);
        let e_dir: Vec<f64> = enc
            .patches
            .patches
            .iter()
            .map(|p| {
                if p.face == floor {
                    phi / floor_area
                } else {
                    0.0
                }
            })
            .collect();
        for n in [1u32, 2, 3, 4, 7] {
            let s = Solution::from_enclosure(
                enc.clone(),
                e_dir.clone(),
                Bounces::Fixed(n),
                false,
                &quiet,
            );
            let expected = rho * phi * (1.0 - rho.powi(n as i32)) / (s_total * (1.0 - rho));
            let got = s.mean_indirect();
            let rel = (got - expected).abs() / expected;
            println!(
                "closed box (objects: {with_objects}), {} patches, S = {s_total:.4} m², N = {n}: \
                 mean indirect {got:.12} vs ρΦ(1−ρ^N)/(S(1−ρ)) = {expected:.12} (rel {rel:.1e})",
                enc.patches.len()
            );
            assert!(rel < 1e-9, "N = {n}: relative error {rel}");
            let f = s.flux();
            assert!(f.relative_residual() < 1e-9, "{f}");
            assert_eq!(f.escaped, 0.0);
        }
        let s = Solution::from_enclosure(enc.clone(), e_dir, Bounces::Converge, false, &quiet);
        let expected = rho * phi / (s_total * (1.0 - rho));
        let rel = (s.mean_indirect() - expected).abs() / expected;
        println!(
            "  converge: {} orders, mean indirect {:.9} vs ρΦ/(S(1−ρ)) = {expected:.9} (rel {rel:.1e})",
            s.stats().orders,
            s.mean_indirect()
        );
        assert!(s.stats().converged);
        assert!(rel < 1e-4, "converge: relative error {rel}");
        assert!(s.flux().relative_residual() < 1e-9);
    }
}

#[test]
fn flux_balance_adds_up() {
    for (name, scene) in [
        ("computer-room", load("computer-room")),
        ("desks", load("desks")),
    ] {
        for bounces in [Bounces::Fixed(1), Bounces::Fixed(4), Bounces::Converge] {
            let s = solve(&scene, bounces, 0.5, false);
            let f = s.flux();
            println!("{name} {bounces:?}: {f}");
            assert!(f.entered > 0.0 && f.absorbed > 0.0 && f.escaped > 0.0);
            assert!(f.relative_residual() < 1e-9, "{name}: {f}");
            assert_eq!(f.order_flux.len() as u32, s.stats().orders);
            // Each order carries less flux than the one before.
            assert!(f.order_flux.windows(2).all(|w| w[1] < w[0]));
            if bounces == Bounces::Converge {
                let last = *f.order_flux.last().unwrap();
                assert!(last < 1e-4 * f.order_flux[0]);
                assert!(f.remainder < 1e-3 * f.entered);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// An independent path tracer over the patches: its own planes, ray–polygon tests and
// cosine-weighted sampling; it reads only the patch vertex lists and their exitance.

struct TPoly {
    verts: Vec<DVec3>,
    n: DVec3,
    d: f64,
    m: f64,
}

struct TGroup {
    n: DVec3,
    d: f64,
    lo: DVec3,
    hi: DVec3,
    polys: Vec<usize>,
}

pub(crate) struct Tracer {
    polys: Vec<TPoly>,
    groups: Vec<TGroup>,
}

impl Tracer {
    pub(crate) fn new(sol: &Solution) -> Tracer {
        let patches = sol.patches().unwrap();
        let emitters = patches
            .patches
            .iter()
            .zip(sol.exitance())
            .map(|(p, m)| (p.polygon.clone(), *m));
        Tracer::of(emitters)
    }

    /// A tracer over one-sided polygons (vertices anticlockwise seen from the side that
    /// emits) and what each gives a ray that meets it first (an exitance, lm/m²).
    pub(crate) fn of(emitters: impl IntoIterator<Item = (Vec<DVec3>, f64)>) -> Tracer {
        let mut polys = Vec::new();
        for (v, m) in emitters {
            // Own plane: Newell normal.
            let mut nn = DVec3::ZERO;
            for k in 0..v.len() {
                let a = v[k];
                let b = v[(k + 1) % v.len()];
                nn += DVec3::new(
                    (a.y - b.y) * (a.z + b.z),
                    (a.z - b.z) * (a.x + b.x),
                    (a.x - b.x) * (a.y + b.y),
                );
            }
            let n = nn.normalize();
            let d = n.dot(v[0]);
            polys.push(TPoly { verts: v, n, d, m });
        }
        // Group polygons by plane (|n − n'| and |d − d'| below 1e-9).
        let mut groups: Vec<TGroup> = Vec::new();
        for (i, p) in polys.iter().enumerate() {
            let g = groups
                .iter_mut()
                .find(|g| (g.n - p.n).length() < 1e-9 && (g.d - p.d).abs() < 1e-9);
            let (lo, hi) = p.verts.iter().fold(
                (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                |(lo, hi), v| (lo.min(*v), hi.max(*v)),
            );
            match g {
                Some(g) => {
                    g.polys.push(i);
                    g.lo = g.lo.min(lo);
                    g.hi = g.hi.max(hi);
                }
                None => groups.push(TGroup {
                    n: p.n,
                    d: p.d,
                    lo,
                    hi,
                    polys: vec![i],
                }),
            }
        }
        Tracer { polys, groups }
    }

    /// Exitance of the first patch hit by the ray (0 when it leaves through a window).
    pub(crate) fn trace(&self, o: DVec3, dir: DVec3) -> f64 {
        let mut best = (f64::INFINITY, 0.0);
        let slack = 1e-9;
        for g in &self.groups {
            // Patches emit to their front only; a two-sided board's back patches lie in
            // the same plane as its front ones, so back-facing planes are skipped.
            let den = g.n.dot(dir);
            if den >= 0.0 {
                continue;
            }
            let t = (g.d - g.n.dot(o)) / den;
            if t <= 1e-9 || t >= best.0 {
                continue;
            }
            let x = o + dir * t;
            if (x - g.lo).min_element() < -slack || (g.hi - x).min_element() < -slack {
                continue;
            }
            for &i in &g.polys {
                let p = &self.polys[i];
                let m = p.verts.len();
                let inside = (0..m).all(|k| {
                    let a = p.verts[k];
                    let b = p.verts[(k + 1) % m];
                    (b - a).cross(x - a).dot(p.n) >= -1e-12
                });
                if inside {
                    best = (t, p.m);
                    break;
                }
            }
        }
        best.1
    }

    /// Monte Carlo E_ind(P) = π · mean(M/π) with cosine-weighted rays: (mean, std error).
    pub(crate) fn estimate(
        &self,
        p: DVec3,
        n: DVec3,
        rays: usize,
        rng: &mut impl Rng,
    ) -> (f64, f64) {
        let t = if n.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
        let t = (t - n * n.dot(t)).normalize();
        let b = n.cross(t);
        let (mut s, mut s2) = (0.0, 0.0);
        for _ in 0..rays {
            let phi = 2.0 * PI * rng.gen::<f64>();
            let r2 = rng.gen::<f64>();
            let st = r2.sqrt();
            let ct = (1.0 - r2).max(0.0).sqrt();
            let d = t * (st * phi.cos()) + b * (st * phi.sin()) + n * ct;
            let v = self.trace(p, d);
            s += v;
            s2 += v * v;
        }
        let mean = s / rays as f64;
        let var = (s2 / rays as f64 - mean * mean).max(0.0);
        (mean, (var / rays as f64).sqrt())
    }
}

/// A uniformly random point of a convex polygon (fan triangles weighted by area).
pub(crate) fn random_point_in(poly: &[DVec3], rng: &mut impl Rng) -> DVec3 {
    let areas: Vec<f64> = (1..poly.len() - 1)
        .map(|k| 0.5 * (poly[k] - poly[0]).cross(poly[k + 1] - poly[0]).length())
        .collect();
    let total: f64 = areas.iter().sum();
    let mut x = rng.gen::<f64>() * total;
    let mut k = 0;
    while k + 1 < areas.len() && x > areas[k] {
        x -= areas[k];
        k += 1;
    }
    let (mut u, mut v) = (rng.gen::<f64>(), rng.gen::<f64>());
    if u + v > 1.0 {
        u = 1.0 - u;
        v = 1.0 - v;
    }
    poly[0] + (poly[k + 1] - poly[0]) * u + (poly[k + 2] - poly[0]) * v
}

#[test]
fn path_tracer_agrees_with_the_exact_gather() {
    let mut rng = rng(20240611);
    let rays = 40_000;
    let mut checked = 0;
    let mut worst: f64 = 0.0;
    for (name, scene, size) in [
        ("computer-room", load("computer-room"), 0.5),
        ("furnished", furnished_room(), 0.4),
    ] {
        let sol = solve(&scene, Bounces::Fixed(3), size, false);
        let tracer = Tracer::new(&sol);
        let patches = sol.patches().unwrap();
        let (lo, hi) = scene.room.solid.bounds();
        let mut points = Vec::new();
        // Points on surfaces (room faces and objects), at random places in random patches.
        while points.len() < 14 {
            let p = &patches.patches[rng.gen_range(0..patches.len())];
            points.push((random_point_in(&p.polygon, &mut rng), p.normal, "surface"));
        }
        // Points in the air with random normals, outside the objects' bounding boxes.
        while points.len() < 20 {
            let p =
                lo + (hi - lo) * DVec3::new(rng.gen::<f64>(), rng.gen::<f64>(), rng.gen::<f64>());
            let inside_obj = scene.objects.iter().any(|o| {
                let (a, b) = o.solid.bounds();
                (p - a).min_element() > -0.02 && (b - p).min_element() > -0.02
            });
            if inside_obj || (p - lo).min_element() < 0.05 || (hi - p).min_element() < 0.05 {
                continue;
            }
            let n = unit_vector(&mut rng);
            points.push((p, n, "air"));
        }
        for (p, n, kind) in points {
            let exact = sol.indirect_exact(p, n);
            let (mc, se) = tracer.estimate(p, n, rays, &mut rng);
            let z = (exact - mc) / se.max(1e-300);
            println!(
                "{name} {kind} P = {p:.3} n = {n:.3}: exact {exact:.4} lx, path tracer \
                 {mc:.4} ± {se:.4} (z = {z:+.2})"
            );
            assert!(se > 0.0 && exact > 0.0);
            assert!(
                z.abs() < 4.0,
                "{name}: P = {p}: exact {exact} vs {mc} ± {se}"
            );
            worst = worst.max(z.abs());
            checked += 1;
        }
    }
    println!("{checked} points, largest |z| = {worst:.2}");
    assert!(checked >= 20);
}

#[test]
fn exact_gather_at_a_centroid_is_the_point_factor_sum() {
    // The gather at patch i's centroid is Σ_j M_j F_ij with the raw point factors; the
    // patch's own E_ind uses the balanced factors, and the two differ by what the
    // balancing moved (measured here).
    let scene = furnished_room();
    let sol = solve(&scene, Bounces::Fixed(2), 0.5, false);
    let enc = sol.enclosure().unwrap();
    let raw = formfactor::raw_factors(
        &enc.patches,
        &enc.scene,
        &pack::window_scene(&scene),
        &quiet,
    );
    let n = enc.patches.len();
    let m = sol.exitance();
    let (mut worst_raw, mut worst_bal, mut mean_bal, mut count): (f64, f64, f64, usize) =
        (0.0, 0.0, 0.0, 0);
    for i in (0..n).step_by(5) {
        let p = &enc.patches.patches[i];
        let g = sol.indirect_exact(p.centroid, p.normal);
        let by_raw: f64 = (0..n).map(|j| raw.f[i * n + j] * m[j]).sum();
        let e = sol.patch_indirect()[i];
        worst_raw = worst_raw.max((g - by_raw).abs() / by_raw.max(1e-300));
        let rel = (g - e).abs() / e;
        worst_bal = worst_bal.max(rel);
        mean_bal += rel;
        count += 1;
    }
    println!(
        "gather at centroids: vs Σ_j M_j F_ij (raw) max relative {worst_raw:.1e}; vs the patch \
         values (balanced F'): mean relative {:.3e}, max {worst_bal:.3e}",
        mean_bal / count as f64
    );
    assert!(worst_raw < 1e-12);
}

/// Symmetric Sinkhorn on a dense f64 exchange matrix `g` (N × N) to the row sums `t`,
/// written here from the method's definition: d_i ← √(d_i t_i / Σ_j G_ij d_j), rows with
/// no target or no exchange at zero, until the largest relative row residual is 1e-13.
fn dense_sinkhorn(g: &[f64], t: &[f64]) -> Vec<f64> {
    let n = t.len();
    let sums = |d: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|i| (0..n).map(|j| g[i * n + j] * d[j]).sum())
            .collect()
    };
    let s0 = sums(&vec![1.0; n]);
    let mut d: Vec<f64> = (0..n)
        .map(|i| if t[i] > 0.0 && s0[i] > 0.0 { 1.0 } else { 0.0 })
        .collect();
    for _ in 0..20_000 {
        let s = sums(&d);
        let worst = (0..n)
            .filter(|&i| d[i] > 0.0)
            .map(|i| (d[i] * s[i] / t[i] - 1.0).abs())
            .fold(0.0, f64::max);
        if worst < 1e-13 {
            break;
        }
        for i in 0..n {
            if d[i] > 0.0 {
                d[i] = (d[i] * t[i] / s[i]).sqrt();
            }
        }
    }
    d
}

#[test]
fn stored_factors_match_a_dense_f64_balancing() {
    // The solve keeps the raw factors once, in f32, and forms the balanced F' and its
    // products on the fly. Reference: the f64 raw factors, balanced densely in f64 by the
    // test's own Sinkhorn, and the bounces by the test's own matrix products.
    let scene = furnished_room();
    let enc = Arc::new(Enclosure::build(&scene, 0.5, &quiet).unwrap());
    let raw = formfactor::raw_factors(
        &enc.patches,
        &enc.scene,
        &pack::window_scene(&scene),
        &quiet,
    );
    let (n, a) = (enc.patches.len(), enc.areas());
    let g: Vec<f64> = (0..n * n)
        .map(|k| {
            let (i, j) = (k / n, k % n);
            0.5 * (a[i] * raw.f[i * n + j] + a[j] * raw.f[j * n + i])
        })
        .collect();
    let t: Vec<f64> = (0..n)
        .map(|i| a[i] * (1.0 - raw.to_windows[i]).max(0.0))
        .collect();
    let d = dense_sinkhorn(&g, &t);
    let reference = |i: usize, j: usize| d[i] * d[j] * g[i * n + j] / a[i];
    let ff = &enc.form_factors;
    let (mut worst, mut moved): (f64, f64) = (0.0, 0.0);
    for i in 0..n {
        for j in 0..n {
            worst = worst.max((ff.get(i, j) - reference(i, j)).abs());
            moved = moved.max((reference(i, j) - raw.f[i * n + j]).abs());
        }
    }
    // Four bounces from a direct light on the patches facing up (the floor, the tops).
    let rho: Vec<f64> = enc.patches.patches.iter().map(|p| p.reflectance).collect();
    let direct: Vec<f64> = enc
        .patches
        .patches
        .iter()
        .map(|p| if p.normal.z > 0.5 { 100.0 } else { 0.0 })
        .collect();
    let (mut e, mut indirect) = (direct.clone(), vec![0.0; n]);
    for _ in 0..4 {
        let x: Vec<f64> = (0..n).map(|j| rho[j] * e[j]).collect();
        e = (0..n)
            .map(|i| (0..n).map(|j| reference(i, j) * x[j]).sum())
            .collect();
        for i in 0..n {
            indirect[i] += e[i];
        }
    }
    let sol = Solution::from_enclosure(enc.clone(), direct, Bounces::Fixed(4), false, &quiet);
    let worst_e = (0..n)
        .map(|i| (sol.patch_indirect()[i] - indirect[i]).abs() / indirect[i].max(1e-300))
        .fold(0.0, f64::max);
    println!(
        "{n} patches: stored (f32) balanced F' vs dense f64 balancing: max |ΔF'| {worst:.2e} \
         (the balancing itself moved entries by up to {moved:.2e}); 4-bounce patch indirect \
         max relative difference {worst_e:.2e}"
    );
    assert!(moved > 1e-2, "the comparison must see the balancing");
    assert!(worst < 1e-6, "balanced factors differ by {worst}");
    assert!(worst_e < 1e-6, "patch indirect differs by {worst_e}");
}

#[test]
fn refinement_changes_mean_indirect_by_less_than_one_percent() {
    let t0 = std::time::Instant::now();
    for (name, coarse) in [("computer-room", 0.5), ("desks", 0.4), ("simple-room", 0.4)] {
        let mut scene = load(name);
        if scene.interreflection.bounces == Bounces::Fixed(0) {
            // simple-room has no [interreflection]: solve it with 4 bounces.
            scene.interreflection = Interreflection {
                bounces: Bounces::Fixed(4),
                patch_size: coarse,
            };
        }
        let b = scene.interreflection.bounces;
        let a = solve(&scene, b, coarse, false);
        let f = solve(&scene, b, coarse / 2.0, false);
        let (ma, mf) = (a.mean_indirect(), f.mean_indirect());
        let rel = (ma - mf).abs() / mf;
        println!(
            "{name} ({b:?}): patch {coarse} m: {} patches, mean indirect {ma:.4} lx; {} m: {} \
             patches, {mf:.4} lx; change {:.3} %",
            a.stats().patches,
            coarse / 2.0,
            f.stats().patches,
            100.0 * rel
        );
        assert!(
            rel < 0.01,
            "{name}: refinement changed the mean indirect by {rel}"
        );
    }
    println!("refinement test: {:.1} s", t0.elapsed().as_secs_f64());
}

#[test]
fn interpolated_mode_against_exact_gather() {
    let scene = load("computer-room");
    let sol = Solution::solve(&scene, quiet).unwrap();
    let st = sol.stats();
    println!("{st}");
    let patches = sol.patches().unwrap();
    let mut rng = rng(7);
    let (mut sum, mut worst, mut count) = (0.0, 0.0f64, 0);
    let mut sum_abs = 0.0;
    let mut sum_exact = 0.0;
    for _ in 0..400 {
        let p = &patches.patches[rng.gen_range(0..patches.len())];
        let x = random_point_in(&p.polygon, &mut rng);
        let exact = sol.indirect_exact(x, p.normal);
        let interp = sol.indirect_interpolated(p.face, x);
        if exact > 0.0 {
            let rel = (interp - exact).abs() / exact;
            sum += rel;
            worst = worst.max(rel);
            count += 1;
        }
        sum_abs += (interp - exact).abs();
        sum_exact += exact;
    }
    println!(
        "computer room, {} patches: interpolated vs exact gather at {count} random surface \
         points: mean relative difference {:.3} %, max {:.2} %, mean |Δ| / mean E = {:.3} %",
        st.patches,
        100.0 * sum / count as f64,
        100.0 * worst,
        100.0 * sum_abs / sum_exact
    );
    // A loose sanity bound (the interpolation is an approximation; the numbers above are
    // the measurement): bilinear over 0.5 m cells should stay within 10 % on average.
    assert!(sum / (count as f64) < 0.10);
    // At shared grid nodes inside a face the interpolation reproduces the exact gather (up
    // to the corner points' nudge of 1e-6 × room diameter towards each patch's centroid).
    let floor = &patches.faces[0];
    let (a, b) = (floor.nu() / 2, floor.nv() / 2);
    let q = glam::DVec2::new(floor.us[a], floor.vs[b]);
    let x = floor.frame.point(q);
    let (i, e) = (
        sol.indirect_interpolated(floor.face, x),
        sol.indirect_exact(x, floor.frame.normal),
    );
    println!("floor node {x:.3}: interpolated {i:.6}, exact {e:.6}");
    assert!((i - e).abs() <= 1e-5 * e.max(1.0));
    // Continuity across a cell boundary: just left and right of a grid line.
    let y = floor
        .frame
        .point(q + glam::DVec2::new(1e-9, 0.37 * (floor.vs[b + 1] - floor.vs[b])));
    let z = floor
        .frame
        .point(q + glam::DVec2::new(-1e-9, 0.37 * (floor.vs[b + 1] - floor.vs[b])));
    let (iy, iz) = (
        sol.indirect_interpolated(floor.face, y),
        sol.indirect_interpolated(floor.face, z),
    );
    assert!((iy - iz).abs() < 1e-6 * iy.max(1.0), "{iy} vs {iz}");
}

#[test]
fn patch_factor_is_the_kernels_window_factor() {
    // The form-factor evaluation equals the direct kernel's evaluate_window on the packed
    // patches (sky = ground luminance 1/π, transmittance 1) and the closed form of a
    // rectangle for an unoccluded pair.
    let scene = furnished_room();
    let enc = Enclosure::build(&scene, 0.5, &quiet).unwrap();
    let ds = &enc.scene.ds;
    let mut rng = rng(3);
    for _ in 0..200 {
        let i = rng.gen_range(0..enc.patches.len());
        let j = rng.gen_range(0..enc.patches.len());
        let (pi, pj) = (&enc.patches.patches[i], &enc.patches.patches[j]);
        let occ = &enc.scene.face_occluders[pj.face as usize];
        let a = formfactor::polygon_factor(ds, j, pi.centroid, pi.normal, occ);
        let b = skylight::direct::evaluate_window(ds, j, pi.centroid, pi.normal, occ, &[]).total();
        assert!((a - b).abs() < 1e-13, "{a} vs {b}");
    }
    // Closed form: floor point below the middle of a ceiling patch (parallel rectangle,
    // superposed from four corner rectangles), nothing in between in the empty room.
    let empty = common::scene("empty", EMPTY_ROOM);
    let enc = Enclosure::build(&empty, 0.5, &quiet).unwrap();
    let ceiling = enc
        .patches
        .patches
        .iter()
        .position(|p| p.normal.z < -0.99)
        .unwrap();
    let pc = &enc.patches.patches[ceiling];
    let (lo, hi) = pc.polygon.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), v| (lo.min(*v), hi.max(*v)),
    );
    let p = DVec3::new(lo.x + 0.1, lo.y + 0.2, 0.0);
    let f = |a: f64, b: f64, c: f64| {
        let (aa, bb) = (a / c, b / c);
        let (sa, sb) = ((1.0 + aa * aa).sqrt(), (1.0 + bb * bb).sqrt());
        (aa / sa * (bb / sa).atan() + bb / sb * (aa / sb).atan()) / (2.0 * PI)
    };
    let c = hi.z;
    let (x1, x2, y1, y2) = (lo.x - p.x, hi.x - p.x, lo.y - p.y, hi.y - p.y);
    let sg = |x: f64| x.signum();
    let g = |x: f64, y: f64| sg(x) * sg(y) * f(x.abs(), y.abs(), c);
    let expected = g(x2, y2) - g(x1, y2) - g(x2, y1) + g(x1, y1);
    let got = formfactor::polygon_factor(&enc.scene.ds, ceiling, p, DVec3::Z, &[]);
    println!("floor point to ceiling patch: {got:.12} vs closed form {expected:.12}");
    assert!((got - expected).abs() < 1e-12);
}

#[test]
fn objects_behind_a_patch_plane_do_not_hide_it() {
    // The cabinet stands beside the desk and is cut by the desk top's plane: its part
    // below the desk top is behind that plane and must not hide the desk top, its part
    // above may. Seen from a point above the desk on the cabinet's far side, rays through
    // the desk top continue below it into the cabinet's lower half.
    let scene = furnished_room();
    let enc = Enclosure::build(&scene, 0.4, &quiet).unwrap();
    let patches = &enc.patches;
    // The desk top: object 0, face with normal +z.
    let top = patches
        .faces
        .iter()
        .find(|g| g.owner == skylight::classify::FaceOwner::Object(0) && g.frame.normal.z > 0.99)
        .unwrap();
    let occ = &enc.scene.face_occluders[top.face as usize];
    // The cabinet (object 2) is not in the list as it is, but as its clipped upper part.
    assert!(!occ.contains(&2));
    assert!(occ.iter().any(|&k| k >= scene.objects.len() as u32));
    // A point low and far on the other side of the desk, looking across it towards the
    // cabinet: rays through the desk top hit the cabinet's lower half only after passing
    // the desk top.
    let p = DVec3::new(0.3, 1.4, 0.9);
    let n = DVec3::new(1.0, 0.0, -0.3).normalize();
    let mut with_lists = 0.0;
    let mut unclipped = 0.0;
    let mut bare = 0.0;
    let all: Vec<u32> = (0..scene.objects.len() as u32).collect();
    for j in top.first_patch..top.first_patch + top.patch_count {
        let j = j as usize;
        with_lists += formfactor::polygon_factor(&enc.scene.ds, j, p, n, occ);
        let no_self: Vec<u32> = all.iter().copied().filter(|&k| k != 0).collect();
        unclipped += formfactor::polygon_factor(&enc.scene.ds, j, p, n, &no_self);
        // Only the box on the desk can really stand in front of the desk top.
        bare += formfactor::polygon_factor(&enc.scene.ds, j, p, n, &[1]);
    }
    println!(
        "desk top seen from {p}: with clipped occluders {with_lists:.6}, only the box on it \
         {bare:.6}, with the whole cabinet {unclipped:.6}"
    );
    assert!((with_lists - bare).abs() < 1e-12);
    // The whole cabinet would hide part of it: the clipping matters here.
    assert!(unclipped < bare - 1e-4);
}

#[test]
fn trivial_when_interreflection_is_off() {
    let simple = load("simple-room");
    assert!(is_off(&simple));
    let s = Solution::solve(&simple, quiet).unwrap();
    assert!(!s.is_active());
    assert_eq!(s.indirect_exact(DVec3::new(3.0, 2.0, 0.0), DVec3::Z), 0.0);
    assert_eq!(s.indirect_interpolated(0, DVec3::new(3.0, 2.0, 0.0)), 0.0);
    assert_eq!(s.mean_indirect(), 0.0);
    assert_eq!(s.stats().patches, 0);
    let mut black = load("computer-room");
    for r in &mut black.room.face_reflectance {
        *r = 0.0;
    }
    for o in &mut black.objects {
        o.reflectance = 0.0;
    }
    assert!(is_off(&black));
    assert!(!Solution::solve(&black, quiet).unwrap().is_active());
}

#[test]
fn cache_reuses_solutions_by_content() {
    let mut scene = furnished_room();
    scene.interreflection.patch_size = 0.7;
    let a = Solution::cached(&scene, quiet).unwrap();
    let b = Solution::cached(&scene, quiet).unwrap();
    assert!(Arc::ptr_eq(&a, &b));
    // The camera, name and file do not matter; the content does.
    let mut moved_camera = scene.clone();
    moved_camera.name = Some("renamed".into());
    moved_camera.source = "elsewhere.toml".into();
    assert_eq!(cache_key(&moved_camera), cache_key(&scene));
    assert!(Arc::ptr_eq(
        &a,
        &Solution::cached(&moved_camera, quiet).unwrap()
    ));
    let mut brighter = scene.clone();
    brighter.objects[0].reflectance = 0.41;
    assert_ne!(cache_key(&brighter), cache_key(&scene));
    let mut finer = scene.clone();
    finer.interreflection.patch_size = 0.6;
    assert_ne!(cache_key(&finer), cache_key(&scene));
    assert_eq!(a.key(), cache_key(&scene));
}

#[test]
fn gpu_form_factors_and_gather_match_the_cpu() {
    let Some(ctx) = gpu_support::gpu_or_skip("gpu_form_factors_and_gather_match_the_cpu") else {
        return;
    };
    let scene = furnished_room();
    let opts = Options {
        bounces: Bounces::Fixed(4),
        patch_size: 0.5,
        interpolation: false,
    };
    let t = std::time::Instant::now();
    let cpu = Solution::solve_with(&scene, &opts, &quiet).unwrap();
    let t_cpu = t.elapsed();
    let t = std::time::Instant::now();
    let (genc, gst) = Enclosure::build_gpu(&ctx, &scene, 0.5, &quiet).unwrap();
    let t_gpu = t.elapsed();
    let cenc = cpu.enclosure().unwrap();
    assert_eq!(genc.patches.len(), cenc.patches.len());
    // Raw point factors: both sides recomputed for the comparison.
    let raw_cpu = formfactor::raw_factors(
        &cenc.patches,
        &cenc.scene,
        &pack::window_scene(&scene),
        &quiet,
    );
    let (raw_gpu, _) =
        gpu::raw_factors_gpu(&ctx, &scene, &cenc.patches, &cenc.scene, &quiet).unwrap();
    let n = cenc.patches.len();
    let (mut worst, mut worst_row): (f64, f64) = (0.0, 0.0);
    for i in 0..n {
        let mut row = 0.0;
        for j in 0..n {
            let d = (raw_gpu.f[i * n + j] - raw_cpu.f[i * n + j]).abs();
            worst = worst.max(d);
            row += d;
        }
        worst_row = worst_row.max(row);
    }
    println!(
        "GPU ({}) vs CPU point factors, {n} patches, {} samples ({} overflowed → CPU): max \
         |ΔF| {worst:.2e}, max row Σ|ΔF| {worst_row:.2e}; GPU raw closure {:.2e}; enclosure \
         GPU {:.2} s (kernel {:.2} s) vs CPU solve {:.2} s",
        ctx.describe(),
        gst.samples,
        gst.overflowed,
        genc.form_factors.stats.raw_closure_error,
        t_gpu.as_secs_f64(),
        gst.kernel_time.as_secs_f64(),
        t_cpu.as_secs_f64()
    );
    assert!(worst < 1e-5, "point factors differ by {worst}");
    assert!(worst_row < 1e-4);
    // The final indirect values.
    let genc = Arc::new(genc);
    let gsol = Solution::from_enclosure(
        genc.clone(),
        cpu.direct().to_vec(),
        Bounces::Fixed(4),
        false,
        &quiet,
    );
    let rel = (gsol.mean_indirect() - cpu.mean_indirect()).abs() / cpu.mean_indirect();
    let worst_patch = gsol
        .patch_indirect()
        .iter()
        .zip(cpu.patch_indirect())
        .map(|(a, b)| (a - b).abs() / b.max(1e-9))
        .fold(0.0f64, f64::max);
    println!(
        "mean indirect GPU {:.6} vs CPU {:.6} (rel {rel:.1e}); max per-patch relative {worst_patch:.1e}",
        gsol.mean_indirect(),
        cpu.mean_indirect()
    );
    assert!(rel < 1e-5);
    assert!(worst_patch < 1e-3);
    // The exact gather through the kernel.
    let mut rng = rng(11);
    let patches = cpu.patches().unwrap();
    let mut points = Vec::new();
    for _ in 0..200 {
        let p = &patches.patches[rng.gen_range(0..patches.len())];
        points.push((random_point_in(&p.polygon, &mut rng), p.normal));
    }
    points.push((v3(2.0, 2.0, 0.85), DVec3::Z));
    let (g, st) = gpu::gather_gpu(&ctx, &scene, &cpu, &points).unwrap();
    let mut worst: f64 = 0.0;
    for (k, (p, n)) in points.iter().enumerate() {
        let c = cpu.indirect_exact(*p, *n);
        worst = worst.max((g[k] - c).abs() / c.max(1e-9));
    }
    println!(
        "GPU gather at {} points ({} overflowed → CPU, kernel {:.3} s): max relative \
         difference to the f64 gather {worst:.2e}",
        points.len(),
        st.overflowed,
        st.kernel_time.as_secs_f64()
    );
    assert!(worst < 1e-5);
}

#[test]
fn coarse_modes_against_a_fine_solution() {
    // The computer room at its own settings (0.5 m, 4 bounces), interpolated and exact
    // gather, against the exact gather of a 0.25 m solution with 4 bounces (the patch
    // discretisation error) and converged (plus the truncation of the bounces). Measured;
    // the bounds are loose sanity bounds.
    let scene = load("computer-room");
    let t = std::time::Instant::now();
    let coarse = Solution::solve(&scene, quiet).unwrap();
    let t_coarse = t.elapsed();
    let t = std::time::Instant::now();
    let enc = Arc::new(Enclosure::build(&scene, 0.25, &quiet).unwrap());
    let direct = enc.direct(&scene, &quiet);
    let fine4 = Solution::from_enclosure(
        enc.clone(),
        direct.clone(),
        Bounces::Fixed(4),
        false,
        &quiet,
    );
    let fine_conv = Solution::from_enclosure(enc, direct, Bounces::Converge, false, &quiet);
    let t_fine = t.elapsed();
    let patches = coarse.patches().unwrap();
    let mut rng = rng(99);
    let mut pts = Vec::new();
    while pts.len() < 150 {
        let p = &patches.patches[rng.gen_range(0..patches.len())];
        pts.push((random_point_in(&p.polygon, &mut rng), p.normal, p.face));
    }
    let t = std::time::Instant::now();
    let interp: Vec<f64> = pts
        .iter()
        .map(|(x, _, f)| coarse.indirect_interpolated(*f, *x))
        .collect();
    let t_interp = t.elapsed();
    let t = std::time::Instant::now();
    let exact: Vec<f64> = pts
        .iter()
        .map(|(x, n, _)| coarse.indirect_exact(*x, *n))
        .collect();
    let t_exact = t.elapsed();
    let r4: Vec<f64> = pts
        .iter()
        .map(|(x, n, _)| fine4.indirect_exact(*x, *n))
        .collect();
    let rc: Vec<f64> = pts
        .iter()
        .map(|(x, n, _)| fine_conv.indirect_exact(*x, *n))
        .collect();
    let err = |a: &[f64], b: &[f64]| {
        let rel: Vec<f64> = a.iter().zip(b).map(|(x, y)| (x - y).abs() / y).collect();
        (
            rel.iter().sum::<f64>() / rel.len() as f64,
            rel.iter().cloned().fold(0.0, f64::max),
        )
    };
    let (ie4, ie4m) = err(&interp, &r4);
    let (ee4, ee4m) = err(&exact, &r4);
    let (iec, iecm) = err(&interp, &rc);
    let (eec, eecm) = err(&exact, &rc);
    println!(
        "computer room: coarse solve {:.2} s ({} patches), fine 0.25 m solves {:.2} s ({} \
         patches); at {} surface points: interpolated {:.1} µs/point, exact gather {:.0} \
         µs/point",
        t_coarse.as_secs_f64(),
        coarse.stats().patches,
        t_fine.as_secs_f64(),
        fine4.stats().patches,
        pts.len(),
        1e6 * t_interp.as_secs_f64() / pts.len() as f64,
        1e6 * t_exact.as_secs_f64() / pts.len() as f64
    );
    println!(
        "  vs fine, 4 bounces: interpolated mean {:.2} % (max {:.1} %), exact gather mean \
         {:.2} % (max {:.1} %)",
        100.0 * ie4,
        100.0 * ie4m,
        100.0 * ee4,
        100.0 * ee4m
    );
    println!(
        "  vs fine, converged ({} orders): interpolated mean {:.2} % (max {:.1} %), exact \
         gather mean {:.2} % (max {:.1} %)",
        fine_conv.stats().orders,
        100.0 * iec,
        100.0 * iecm,
        100.0 * eec,
        100.0 * eecm
    );
    assert!(ee4 < 0.05 && ie4 < 0.10);
}

/// A room with a sloped ceiling (trapezoid side walls), a window in a side wall and a
/// desk rotated by 30° (its footprint does not align with the floor's grid), with a
/// box on it.
fn sloped_room() -> Scene {
    let room_v = [
        v3(0.0, 0.0, 0.0),
        v3(4.0, 0.0, 0.0),
        v3(4.0, 3.0, 0.0),
        v3(0.0, 3.0, 0.0),
        v3(0.0, 0.0, 2.5),
        v3(4.0, 0.0, 2.5),
        v3(4.0, 3.0, 3.5),
        v3(0.0, 3.0, 3.5),
    ];
    let faces = vec![
        vec![0, 3, 2, 1],
        vec![4, 5, 6, 7],
        vec![0, 1, 5, 4],
        vec![2, 3, 7, 6],
        vec![0, 4, 7, 3],
        vec![1, 2, 6, 5],
    ];
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    let rot = |x: f64, y: f64, z: f64| v3(2.2 + c * x - s * y, 1.6 + s * x + c * y, z);
    let (hx, hy, h) = (0.8, 0.4, 0.72);
    let desk: Vec<DVec3> = [
        (-hx, -hy, 0.0),
        (hx, -hy, 0.0),
        (hx, hy, 0.0),
        (-hx, hy, 0.0),
        (-hx, -hy, h),
        (hx, -hy, h),
        (hx, hy, h),
        (-hx, hy, h),
    ]
    .iter()
    .map(|&(x, y, z)| rot(x, y, z))
    .collect();
    let toml = format!(
        "[sky]\nluminance = 1000.0\n[ground]\nreflectance = 0.2\n[room]\npolyhedron = {}\n\
         reflectance = {{ floor = 0.3, ceiling = 0.7, walls = 0.5 }}\n\
         [[window]]\npolygon = {}\n\
         [[object]]\nname = \"rotated desk\"\npolyhedron = {}\nreflectance = 0.4\n\
         [[object]]\nname = \"box\"\nbox = {}\nreflectance = 0.6\n\
         [interreflection]\nbounces = 4\npatch_size = 0.5\n",
        tpolyhedron(&room_v, &faces),
        tpoly(&[
            v3(4.0, 0.6, 0.8),
            v3(4.0, 2.2, 0.8),
            v3(4.0, 2.2, 2.6),
            v3(4.0, 0.6, 2.6)
        ]),
        tpolyhedron(&desk, &faces),
        tbox(v3(2.0, 1.4, 0.72), v3(2.4, 1.8, 1.0)),
    );
    scene("sloped", &toml)
}

#[test]
fn general_geometry_sloped_room_and_rotated_desk() {
    let scene = sloped_room();
    let sol = solve(&scene, Bounces::Fixed(4), 0.5, true);
    let enc = sol.enclosure().unwrap();
    let (balanced, raw) = closure_errors(enc);
    let rec = max_reciprocity_error(enc);
    let patches = &enc.patches;
    let pieces = patches
        .faces
        .iter()
        .flat_map(|g| g.cell_patches.iter())
        .filter(|c| c.len() > 1)
        .count();
    println!(
        "sloped room: {} patches ({pieces} cells cut into several pieces), closure raw \
         {raw:.2e} balanced {balanced:.2e}, reciprocity {rec:.2e}; {}",
        patches.len(),
        sol.flux()
    );
    assert!(pieces > 0, "the rotated footprint cuts cells into pieces");
    assert!(raw < 1e-9 && balanced < 1e-6 && rec < 1e-6);
    assert!(sol.flux().relative_residual() < 1e-9);
    // Path tracer at points on every face kind.
    let tracer = Tracer::new(&sol);
    let mut rng = rng(5);
    let mut worst: f64 = 0.0;
    let (mut isum, mut icount) = (0.0, 0);
    for k in 0..16 {
        let p = &patches.patches[(k * 7919) % patches.len()];
        let x = random_point_in(&p.polygon, &mut rng);
        let exact = sol.indirect_exact(x, p.normal);
        let (mc, se) = tracer.estimate(x, p.normal, 30_000, &mut rng);
        let z = (exact - mc) / se;
        worst = worst.max(z.abs());
        assert!(z.abs() < 4.0, "P = {x}: exact {exact} vs {mc} ± {se}");
        let interp = sol.indirect_interpolated(p.face, x);
        isum += (interp - exact).abs() / exact;
        icount += 1;
    }
    println!(
        "  path tracer: 16 points, largest |z| = {worst:.2}; interpolated vs exact mean \
         relative difference {:.2} %",
        100.0 * isum / icount as f64
    );
    assert!(isum / (icount as f64) < 0.2);
}
