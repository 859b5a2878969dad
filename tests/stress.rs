//! Numerical stress tests of the direct illuminance: the GPU kernel (f32) against the f64
//! reference, and the f64 reference against closed forms, in configurations chosen to be
//! hard for floating point (see `docs/numerics.md` for the derivation of every bound and
//! the table of measured errors).
//!
//! For each sample the GPU error is split into two parts:
//!
//! - `e_in`: the effect of representing the inputs in f32 at all (room-local positions,
//!   normals, luminances). It is computed exactly: the f64 reference evaluated on the
//!   f32-rounded scene and point, against the f64 reference on the exact inputs. No f32
//!   kernel can do better than this, whatever its arithmetic.
//! - `e_int`: the kernel's own arithmetic, |E_gpu − E_64(rounded inputs)|, which must stay
//!   within the first-order bound `B_int` derived in docs/numerics.md:
//!   `B_int = u·(4E + 16·Σ L τ Σβ) + Σ_k |∂E/∂x_k|·8u(|r_k| + W) + 4u·|∇_n E|`,
//!   u = 2⁻²⁴, the sum over the boundary edges of the visible pieces (β their angles), the
//!   sensitivities ∂E/∂x_k (positions of P, of the window vertices and of the solids' edge
//!   endpoints) by central differences of the f64 reference, r_k the distance of that
//!   quantity from P and W the window size.
//!
//! The f64 reference against a closed form uses the same bound with u = 2⁻⁵³, world
//! coordinates (|P| added to every r_k) and 64·u·E for the closed form's own rounding.
//!
//! Cases where the GPU misses its bound are kept, with the bound unchanged, in `#[ignore]`d
//! tests named `known_defect_*` (run them with `cargo test --release --test stress --
//! --ignored`); docs/numerics.md describes each with a reproduction.

mod common;
mod gpu_support;

use common::*;
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use skylight::direct::{
    area2, clip_halfplane, direct_illuminance, horizon_halfplane, outside_pyramid,
    overlay_exterior, pyramid_planes, silhouette_halfplanes, subtract_convex, window_tangent_clip,
    Breakdown, DirectScene, Piece,
};
use skylight::gpu::pack::{scene_origin, GpuSample, NO_LIST};
use skylight::gpu::{GpuContext, GpuEvaluator, ListSet};
use skylight::scene::Scene;
use std::f64::consts::PI;
use std::sync::Mutex;

/// Unit roundoff of f32 (round to nearest).
const U32: f64 = 1.0 / 16_777_216.0;
/// Unit roundoff of f64.
const U64: f64 = f64::EPSILON / 2.0;
/// Sky luminance of every stress scene (uniform sky).
const L0: f64 = 1000.0;

// ---------------------------------------------------------------------------------------
// Closed forms (DESIGN.md §4), written from the formulas; checked in tests/closed_forms.rs.

/// Differential element facing a parallel rectangle a × b at distance c, normal through a
/// corner.
fn f_parallel(a: f64, b: f64, c: f64) -> f64 {
    let aa = a / c;
    let bb = b / c;
    let sa = (1.0 + aa * aa).sqrt();
    let sb = (1.0 + bb * bb).sqrt();
    (aa / sa * (bb / sa).atan() + bb / sb * (aa / sb).atan()) / (2.0 * PI)
}

fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Parallel rectangle [x1, x2] × [y1, y2] (relative to the foot of the normal) at
/// distance c, by signed superposition of corner-aligned rectangles.
fn parallel_rect(x1: f64, x2: f64, y1: f64, y2: f64, c: f64) -> f64 {
    let g = |x: f64, y: f64| sgn(x) * sgn(y) * f_parallel(x.abs(), y.abs(), c);
    g(x2, y2) - g(x1, y2) - g(x2, y1) + g(x1, y1)
}

/// Element at the origin, normal +z; rectangle in the plane y = b, x ∈ [0, a], z ∈ [0, c].
fn f_perpendicular(a: f64, b: f64, c: f64) -> f64 {
    if c == 0.0 || a == 0.0 {
        return 0.0;
    }
    let r = (b * b + c * c).sqrt();
    ((a / b).atan() - b / r * (a / r).atan()) / (2.0 * PI)
}

/// Perpendicular rectangle at distance b, along-wall range [u1, u2], height range
/// [z1, z2] above the element's plane (0 ≤ z1 < z2).
fn perpendicular_rect(u1: f64, u2: f64, b: f64, z1: f64, z2: f64) -> f64 {
    let g = |u: f64, z: f64| sgn(u) * f_perpendicular(u.abs(), b, z);
    (g(u2, z2) - g(u1, z2)) - (g(u2, z1) - g(u1, z1))
}

// ---------------------------------------------------------------------------------------
// Scenes.

/// A box room with a uniform sky, the given windows and extra TOML (objects, ground).
fn room_toml(min: DVec3, max: DVec3, windows: &[Vec<DVec3>], extra: &str) -> String {
    let mut s = format!(
        "[sky]\nluminance = {L0:?}\n\n[room]\nbox = {}\nreflectance = 0.5\n{extra}\n",
        tbox(min, max)
    );
    for w in windows {
        s += &format!("\n[[window]]\npolygon = {}\n", tpoly(w));
    }
    s
}

fn object_box(name: &str, min: DVec3, max: DVec3) -> String {
    format!(
        "\n[[object]]\nname = \"{name}\"\nbox = {}\nreflectance = 0.4\n",
        tbox(min, max)
    )
}

fn object_polygon(name: &str, pts: &[DVec3]) -> String {
    format!(
        "\n[[object]]\nname = \"{name}\"\npolygon = {}\nreflectance = 0.4\n",
        tpoly(pts)
    )
}

fn exterior_box(name: &str, min: DVec3, max: DVec3, lum: f64) -> String {
    format!(
        "\n[[exterior]]\nname = \"{name}\"\nbox = {}\nluminance = {lum:?}\n",
        tbox(min, max)
    )
}

fn exterior_polygon(name: &str, pts: &[DVec3], lum: f64) -> String {
    format!(
        "\n[[exterior]]\nname = \"{name}\"\npolygon = {}\nluminance = {lum:?}\n",
        tpoly(pts)
    )
}

// ---------------------------------------------------------------------------------------
// The f32 view of the inputs.

fn r32(x: f64) -> f64 {
    x as f32 as f64
}

fn r3(v: DVec3) -> DVec3 {
    DVec3::new(r32(v.x), r32(v.y), r32(v.z))
}

/// A world position as the GPU holds it: room-local in f32.
fn pos32(v: DVec3, o: DVec3) -> DVec3 {
    o + r3(v - o)
}

/// The packed scene with every input rounded the way `gpu::pack` rounds it, back in f64.
fn as_f32_inputs(ds: &DirectScene, o: DVec3) -> DirectScene {
    let mut r = ds.clone();
    for w in &mut r.windows {
        w.origin = pos32(w.origin, o);
        w.e1 = r3(w.e1);
        w.e2 = r3(w.e2);
        w.normal = r3(w.normal);
        w.transmittance = r32(w.transmittance);
    }
    for q in &mut r.window_uv {
        *q = DVec2::new(r32(q.x), r32(q.y));
    }
    for s in &mut r.solids {
        s.inner_point = pos32(s.inner_point, o);
        s.bbox_min = pos32(s.bbox_min, o);
        s.bbox_max = pos32(s.bbox_max, o);
        s.luminance = r32(s.luminance);
    }
    for pl in &mut r.planes {
        let n = r3(pl.normal);
        let w = r32(pl.offset - pl.normal.dot(o));
        pl.normal = n;
        pl.offset = w + n.dot(o);
    }
    for e in &mut r.edges {
        e.a = pos32(e.a, o);
        e.b = pos32(e.b, o);
    }
    r.sky_luminance = r32(r.sky_luminance);
    r.ground_luminance = r32(r.ground_luminance);
    r
}

// ---------------------------------------------------------------------------------------
// The visible pieces (the f64 construction, step by step) and their edge angles.

/// A visible piece with the luminance × transmittance behind it.
struct Part {
    w: usize,
    poly: Vec<DVec2>,
    lum: f64,
}

/// The pieces `direct_illuminance` integrates, split at the horizon.
fn parts(ds: &DirectScene, p: DVec3, n: DVec3) -> Vec<Part> {
    let n = n.normalize();
    let mut out = Vec::new();
    for w in 0..ds.windows.len() {
        let win = &ds.windows[w];
        let visible = window_tangent_clip(ds, w, p, n);
        let a2 = area2(&visible);
        if visible.is_empty() || a2 <= 0.0 {
            continue;
        }
        let min_area2 = 1e-14 * a2;
        let o_minus_p = win.origin - p;
        let pyramid = pyramid_planes(&visible, win, o_minus_p);
        let mut pieces = vec![Piece {
            poly: visible,
            owner: None,
        }];
        for k in ds.all_interior() {
            if outside_pyramid(ds, k, p, &pyramid) {
                continue;
            }
            let hps = silhouette_halfplanes(ds, k, w, p);
            if !hps.is_empty() {
                pieces = subtract_convex(pieces, &hps, min_area2);
            }
        }
        for j in ds.all_exterior() {
            if outside_pyramid(ds, j, p, &pyramid) {
                continue;
            }
            let hps = silhouette_halfplanes(ds, j, w, p);
            if !hps.is_empty() {
                pieces = overlay_exterior(ds, pieces, &hps, j, w, p, min_area2);
            }
        }
        let tau = win.transmittance;
        for piece in pieces {
            match piece.owner {
                Some(j) => out.push(Part {
                    w,
                    poly: piece.poly,
                    lum: tau * ds.solids[j as usize].luminance,
                }),
                None => {
                    let h = horizon_halfplane(win, o_minus_p);
                    if piece.poly.iter().all(|q| h.eval(*q) >= 0.0) {
                        out.push(Part {
                            w,
                            poly: piece.poly,
                            lum: tau * ds.sky_luminance,
                        });
                        continue;
                    }
                    let sky = clip_halfplane(&piece.poly, h, true);
                    if !sky.is_empty() {
                        out.push(Part {
                            w,
                            poly: sky,
                            lum: tau * ds.sky_luminance,
                        });
                    }
                    let ground = clip_halfplane(&piece.poly, h, false);
                    if !ground.is_empty() && ds.ground_luminance > 0.0 {
                        out.push(Part {
                            w,
                            poly: ground,
                            lum: tau * ds.ground_luminance,
                        });
                    }
                }
            }
        }
    }
    out
}

/// Σ over pieces of L τ Σ_edges β (lux·rad / π… see docs): the arithmetic floor of the
/// contour integral.
fn beta_sum(ds: &DirectScene, parts: &[Part], p: DVec3) -> f64 {
    let mut s = 0.0;
    for part in parts {
        let win = &ds.windows[part.w];
        let o_minus_p = win.origin - p;
        let m = part.poly.len();
        let mut b = 0.0;
        for i in 0..m {
            let ra = win.lift(part.poly[i], o_minus_p);
            let rb = win.lift(part.poly[(i + 1) % m], o_minus_p);
            b += ra.cross(rb).length().atan2(ra.dot(rb));
        }
        s += part.lum * b;
    }
    s
}

// ---------------------------------------------------------------------------------------
// Sensitivities of the f64 reference.

/// |∂E/∂x_k| for every position-like input x_k, with the distance r_k of that input from
/// P: P's coordinates (r = the farthest window vertex), window vertices (u, v), and, with
/// `solids`, every coordinate of every solid edge endpoint.
fn sensitivities(ds: &DirectScene, p: DVec3, n: DVec3, t: f64, solids: bool) -> Vec<(f64, f64)> {
    let e = |d: &DirectScene, p: DVec3| direct_illuminance(d, p, n).total();
    let mut out = Vec::new();
    let mut rmax: f64 = 0.0;
    for w in 0..ds.windows.len() {
        let win = &ds.windows[w];
        for q in ds.window_polygon(w) {
            rmax = rmax.max(win.lift(*q, win.origin - p).length());
        }
    }
    for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
        let g = (e(ds, p + axis * t) - e(ds, p - axis * t)).abs() / (2.0 * t);
        out.push((g, rmax));
    }
    let mut d = ds.clone();
    for w in 0..ds.windows.len() {
        let win = ds.windows[w];
        for i in win.first_vertex as usize..(win.first_vertex + win.vertex_count) as usize {
            let q = ds.window_uv[i];
            let r = win.lift(q, win.origin - p).length();
            for axis in [DVec2::X, DVec2::Y] {
                d.window_uv[i] = q + axis * t;
                let hi = e(&d, p);
                d.window_uv[i] = q - axis * t;
                let lo = e(&d, p);
                d.window_uv[i] = q;
                out.push(((hi - lo).abs() / (2.0 * t), r));
            }
        }
    }
    if solids {
        for i in 0..ds.edges.len() {
            let edge = ds.edges[i];
            for (end, at) in [(0, edge.a), (1, edge.b)] {
                let r = (at - p).length();
                for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
                    let mut g = 0.0;
                    for s in [1.0, -1.0] {
                        if end == 0 {
                            d.edges[i].a = at + axis * (s * t);
                        } else {
                            d.edges[i].b = at + axis * (s * t);
                        }
                        g += s * e(&d, p);
                    }
                    d.edges[i] = edge;
                    out.push((g.abs() / (2.0 * t), r));
                }
            }
        }
    }
    out
}

/// |∇_n E| (tangential, ℓ1 over two directions) by central differences of angle `t`.
fn normal_sensitivity(ds: &DirectScene, p: DVec3, n: DVec3) -> f64 {
    let n = n.normalize();
    let a = if n.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let t1 = n.cross(a).normalize();
    let t2 = n.cross(t1);
    let t = 1e-6;
    let e = |m: DVec3| direct_illuminance(ds, p, m).total();
    [t1, t2]
        .iter()
        .map(|d| (e(n + *d * t) - e(n - *d * t)).abs() / (2.0 * t))
        .sum()
}

/// Size of the windows (largest |q| in any window frame, times 2).
fn window_size(ds: &DirectScene) -> f64 {
    2.0 * ds
        .window_uv
        .iter()
        .map(|q| q.length())
        .fold(0.0f64, f64::max)
}

/// The first-order error bound of a contour-integral evaluation in a precision with unit
/// roundoff `u`, with `extra` added to every distance (|P| for world coordinates).
#[allow(clippy::too_many_arguments)]
fn contour_bound(
    u: f64,
    e: f64,
    beta: f64,
    sens: &[(f64, f64)],
    w: f64,
    extra: f64,
    gn: f64,
    c_e: f64,
) -> f64 {
    let pos: f64 = sens
        .iter()
        .map(|(g, r)| g * 8.0 * u * (r + w + extra))
        .sum();
    u * (c_e * e + 16.0 * beta) + pos + 4.0 * u * gn
}

// ---------------------------------------------------------------------------------------
// Running a case.

/// A sample: position, normal, and the distance to the nearest feature (sets the
/// finite-difference step of the sensitivities).
#[derive(Clone, Copy, Debug)]
struct Pt {
    p: DVec3,
    n: DVec3,
    d: f64,
}

fn pt(p: DVec3, n: DVec3, d: f64) -> Pt {
    Pt {
        p,
        n: n.normalize(),
        d,
    }
}

/// One sample's numbers.
#[derive(Clone, Debug)]
struct Row {
    pt: Pt,
    e64: f64,
    gpu: Option<f64>,
    flagged: bool,
    e_in: f64,
    e_int: f64,
    b_int: f64,
    kappa: f64,
    closed: Option<(f64, f64)>,
}

impl Row {
    /// e_int / B_int (0 when both are 0).
    fn ratio(&self) -> f64 {
        if self.e_int == 0.0 {
            0.0
        } else {
            self.e_int / self.b_int
        }
    }
}

/// Everything measured in one case.
struct Measured {
    name: String,
    rows: Vec<Row>,
}

/// Options of a case.
#[derive(Clone, Copy)]
struct Opts {
    /// Include the solids' edges in the sensitivities.
    solids: bool,
}

const PLAIN: Opts = Opts { solids: false };
const WITH_SOLIDS: Opts = Opts { solids: true };

fn finite(b: &Breakdown) -> bool {
    b.sky.is_finite() && b.ground.is_finite() && b.exterior.is_finite()
}

/// Evaluates a case on the GPU (when there is one) and in f64, with the bounds.
/// `closed(p, n)` gives a closed-form E where one exists.
fn measure(
    ctx: Option<&GpuContext>,
    name: &str,
    sc: &Scene,
    pts: &[Pt],
    opts: Opts,
    closed: &(dyn Fn(&Pt) -> Option<f64> + Sync),
) -> Measured {
    let ds = DirectScene::new(sc);
    let origin = scene_origin(sc);
    let ds32 = as_f32_inputs(&ds, origin);
    let w = window_size(&ds);
    let cpu: Vec<Breakdown> = pts
        .par_iter()
        .map(|q| direct_illuminance(&ds, q.p, q.n))
        .collect();
    for (q, b) in pts.iter().zip(&cpu) {
        assert!(finite(b), "{name}: f64 gave {b:?} at {q:?}");
        assert!(b.total() >= 0.0, "{name}: negative f64 {b:?} at {q:?}");
    }
    let mut gpu: Vec<Option<(f64, bool)>> = vec![None; pts.len()];
    if let Some(ctx) = ctx {
        let ev = GpuEvaluator::new(ctx, sc);
        let samples: Vec<GpuSample> = pts
            .iter()
            .map(|q| ev.packed.sample(q.p, q.n, NO_LIST))
            .collect();
        let flagged = Mutex::new(Vec::new());
        let (res, stats) = ev
            .evaluate_samples(&samples, &ListSet::default(), |i| {
                flagged.lock().unwrap().push(i);
                direct_illuminance(&ds, pts[i].p, pts[i].n)
            })
            .unwrap();
        let flagged = flagged.into_inner().unwrap();
        assert_eq!(stats.overflowed, flagged.len());
        for (i, b) in res.iter().enumerate() {
            assert!(finite(b), "{name}: GPU gave {b:?} at {:?}", pts[i]);
            gpu[i] = Some((b.total(), flagged.contains(&i)));
        }
    }
    let rows: Vec<Row> = pts
        .par_iter()
        .enumerate()
        .map(|(i, q)| {
            let e64 = cpu[i].total();
            let p32 = pos32(q.p, origin);
            let n32 = r3(q.n.normalize()).normalize();
            let e32in = direct_illuminance(&ds32, p32, n32).total();
            let t = (1e-2 * q.d).min(1e-4);
            let sens = sensitivities(&ds32, p32, n32, t, opts.solids);
            let gn = normal_sensitivity(&ds32, p32, n32);
            let beta = beta_sum(&ds32, &parts(&ds32, p32, n32), p32);
            let b_int = contour_bound(U32, e32in, beta, &sens, w, 0.0, gn, 4.0);
            let kappa = sens.iter().map(|(g, r)| g * r).sum::<f64>() / e32in.max(1e-300);
            let closed = closed(q).map(|cf| {
                let sens64 = sensitivities(&ds, q.p, q.n, t, opts.solids);
                let gn64 = normal_sensitivity(&ds, q.p, q.n);
                let beta64 = beta_sum(&ds, &parts(&ds, q.p, q.n), q.p);
                let b = contour_bound(U64, e64, beta64, &sens64, w, q.p.length(), gn64, 64.0);
                (cf, b)
            });
            let (g, flagged) = match gpu[i] {
                Some((g, f)) => (Some(g), f),
                None => (None, false),
            };
            Row {
                pt: *q,
                e64,
                gpu: g,
                flagged,
                e_in: (e32in - e64).abs(),
                e_int: g.map(|g| (g - e32in).abs()).unwrap_or(0.0),
                b_int,
                kappa,
                closed,
            }
        })
        .collect();
    Measured {
        name: name.to_string(),
        rows,
    }
}

impl Measured {
    /// One line of the table in docs/numerics.md.
    fn table_row(&self) -> String {
        let n = self.rows.len();
        let flagged = self.rows.iter().filter(|r| r.flagged).count();
        let emax = self.rows.iter().map(|r| r.e64).fold(0.0, f64::max);
        let emin = self
            .rows
            .iter()
            .map(|r| r.e64)
            .fold(f64::INFINITY, f64::min);
        let e_in = self.rows.iter().map(|r| r.e_in).fold(0.0, f64::max);
        let checked: Vec<&Row> = self.rows.iter().filter(|r| !r.flagged).collect();
        let worst = checked
            .iter()
            .max_by(|a, b| a.ratio().total_cmp(&b.ratio()));
        let (e_int, b_int, ratio) = match worst {
            Some(r) => (r.e_int, r.b_int, r.ratio()),
            None => (0.0, 0.0, 0.0),
        };
        let e_int_max = checked.iter().map(|r| r.e_int).fold(0.0, f64::max);
        let kappa = self
            .rows
            .iter()
            .filter(|r| r.e64 > 0.0)
            .map(|r| r.kappa)
            .fold(0.0, f64::max);
        let rel_tot = checked
            .iter()
            .filter_map(|r| r.gpu.map(|g| (g - r.e64).abs() / r.e64.max(1.0)))
            .fold(0.0, f64::max);
        let cf = self
            .rows
            .iter()
            .filter_map(|r| r.closed.map(|(c, b)| ((r.e64 - c).abs(), b, r.e64)))
            .max_by(|a, b| (a.0 / a.1).total_cmp(&(b.0 / b.1)));
        let cf = match cf {
            Some((d, b, e)) => format!("{:.1e} / {:.1e} (rel {:.1e})", d, b, d / e.max(1e-300)),
            None => "—".to_string(),
        };
        format!(
            "| {} | {n} | {flagged} | {emin:.2e} … {emax:.2e} | {kappa:.1e} | {e_in:.1e} | {e_int_max:.1e} | {e_int:.1e} / {b_int:.1e} = {ratio:.2} | {rel_tot:.1e} | {cf} |",
            self.name
        )
    }

    fn print(&self) {
        eprintln!("{}", self.table_row());
        for r in &self.rows {
            eprintln!(
                "    p={:?} n={:?} d={:.0e}: f64 {:.10e} gpu {:?}{} κ {:.1e} e_in {:.2e} e_int {:.2e} B_int {:.2e} ratio {:.3}{}",
                r.pt.p,
                r.pt.n,
                r.pt.d,
                r.e64,
                r.gpu,
                if r.flagged { " (flagged)" } else { "" },
                r.kappa,
                r.e_in,
                r.e_int,
                r.b_int,
                r.ratio(),
                match r.closed {
                    Some((c, b)) => format!(
                        " closed {c:.12e} diff {:.2e} bound {b:.2e}",
                        (r.e64 - c).abs()
                    ),
                    None => String::new(),
                }
            );
        }
    }
}
