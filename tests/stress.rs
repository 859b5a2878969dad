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

/// Lambert's sum −1/(2π) Σ atan2(|a×b|, a·b) n·(a×b)/|a×b| over vertices given as 3-D
/// vectors from P (written here, not taken from the crate).
fn lambert(rs: &[DVec3], n: DVec3) -> f64 {
    let m = rs.len();
    let mut s = 0.0;
    for i in 0..m {
        let a = rs[i];
        let b = rs[(i + 1) % m];
        let c = a.cross(b);
        let cl = c.length();
        if cl > 0.0 {
            s += cl.atan2(a.dot(b)) * n.dot(c) / cl;
        }
    }
    -s / (2.0 * PI)
}

/// The parts of the error bound that come from the pieces, in lux per unit roundoff:
/// `beta` = Σ π L τ Σ_edges β / (2π) (the arithmetic of the edge terms) and `vertices` =
/// Σ π L τ Σ_i |∂C/∂v_i|₁ (|v_i| + |q_i|) (every piece vertex v_i, relative to P, off by
/// a few units of roundoff of its magnitude), with `extra` added to every magnitude.
struct PieceTerms {
    beta: f64,
    vertices: f64,
}

fn piece_terms(ds: &DirectScene, parts: &[Part], p: DVec3, n: DVec3, extra: f64) -> PieceTerms {
    let n = n.normalize();
    let mut beta = 0.0;
    let mut vertices = 0.0;
    for part in parts {
        let win = &ds.windows[part.w];
        let o_minus_p = win.origin - p;
        let m = part.poly.len();
        let rs: Vec<DVec3> = part.poly.iter().map(|q| win.lift(*q, o_minus_p)).collect();
        let mut b = 0.0;
        let mut r_min = f64::INFINITY;
        for i in 0..m {
            let (ra, rb) = (rs[i], rs[(i + 1) % m]);
            b += ra.cross(rb).length().atan2(ra.dot(rb));
            let edge = rb - ra;
            if edge.length() > 0.0 {
                r_min = r_min.min(ra.cross(edge).length() / edge.length());
            }
        }
        beta += 0.5 * part.lum * b;
        // Step: small against the nearest edge line (the scale of ∂C/∂v).
        let t = (1e-4 * r_min).max(1e-300);
        let mut moved = rs.clone();
        for i in 0..m {
            let mut g = 0.0;
            for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
                moved[i] = rs[i] + axis * t;
                let hi = lambert(&moved, n);
                moved[i] = rs[i] - axis * t;
                let lo = lambert(&moved, n);
                moved[i] = rs[i];
                g += (hi - lo).abs() / (2.0 * t);
            }
            vertices += PI * part.lum * g * (rs[i].length() + part.poly[i].length() + extra);
        }
    }
    PieceTerms { beta, vertices }
}

// ---------------------------------------------------------------------------------------
// Sensitivities of the f64 reference.

/// Σ_k |∂E/∂x_k| (|x_k − P| + W) over every coordinate of every solid edge endpoint (the
/// silhouette planes are computed from them relative to P), by central differences.
fn solid_sensitivity(ds: &DirectScene, p: DVec3, n: DVec3, t: f64, w: f64) -> f64 {
    let e = |d: &DirectScene| direct_illuminance(d, p, n).total();
    let mut d = ds.clone();
    let mut out = 0.0;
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
                    g += s * e(&d);
                }
                d.edges[i] = edge;
                out += g.abs() / (2.0 * t) * (r + w);
            }
        }
    }
    out
}

/// |∇_n E| (tangential, ℓ1 over two directions) by central differences.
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

/// The first-order error bound of the contour integral in a precision with unit
/// roundoff `u` (docs/numerics.md, "The bound"): `c_e`·u·E for the constants and sums,
/// 16u·Σ (L/2) Σβ for the edge terms, 8u·Σ |∂E/∂v|·(|v| + |q|) for the piece vertices,
/// 8u·Σ |∂E/∂x|(|x − P| + W) for the solids' edges and 4u·|∇_n E| for the normal.
fn contour_bound(u: f64, e: f64, pieces: &PieceTerms, solids: f64, gn: f64, c_e: f64) -> f64 {
    u * (c_e * e + 16.0 * pieces.beta + 8.0 * pieces.vertices + 8.0 * solids + 4.0 * gn)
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
        // Only rounding can make E negative: |E| ≤ 16u·L·Σβ/2 with Σβ ≤ 2π per piece.
        let floor = -16.0 * U64 * PI * L0 * 4.0;
        assert!(b.total() >= floor, "{name}: negative f64 {b:?} at {q:?}");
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
            let floor = -16.0 * U32 * PI * L0 * 4.0;
            assert!(
                b.total() >= floor,
                "{name}: negative GPU {b:?} at {:?}",
                pts[i]
            );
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
            let pieces = piece_terms(&ds32, &parts(&ds32, p32, n32), p32, n32, 0.0);
            let solids = if opts.solids {
                solid_sensitivity(&ds32, p32, n32, t, w)
            } else {
                0.0
            };
            let gn = normal_sensitivity(&ds32, p32, n32);
            let b_int = contour_bound(U32, e32in, &pieces, solids, gn, 4.0);
            let kappa = (pieces.vertices + solids) / e32in.max(1e-300);
            let closed = closed(q).map(|cf| {
                let extra = q.p.length() + ds.windows.iter().map(|w| w.origin.length()).fold(0.0, f64::max);
                let pieces64 = piece_terms(&ds, &parts(&ds, q.p, q.n), q.p, q.n, extra);
                let solids64 = if opts.solids {
                    solid_sensitivity(&ds, q.p, q.n, t, w + q.p.length())
                } else {
                    0.0
                };
                let gn64 = normal_sensitivity(&ds, q.p, q.n);
                (cf, contour_bound(U64, e64, &pieces64, solids64, gn64, 64.0))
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

/// One failure line, or nothing.
fn row_failure(name: &str, r: &Row) -> Option<String> {
    let at = format!("p={:?} n={:?}", r.pt.p, r.pt.n);
    if r.flagged {
        let g = r.gpu.unwrap();
        if (g - r.e64).abs() > 1e-12 * r.e64.abs() {
            return Some(format!(
                "{name}: flagged sample not recomputed in f64: gpu {g:e} f64 {:e} at {at}",
                r.e64
            ));
        }
        return None;
    }
    if r.gpu.is_some() && r.e_int > r.b_int {
        return Some(format!(
            "{name}: GPU error {:.3e} lx beyond its bound {:.3e} lx (×{:.2e}) at {at}: f64 {:.9e} (at the f32 inputs {:.9e}), gpu {:.9e}",
            r.e_int,
            r.b_int,
            r.ratio(),
            r.e64,
            r.e64 + 0.0,
            r.gpu.unwrap()
        ));
    }
    if let Some((c, b)) = r.closed {
        if (r.e64 - c).abs() > b {
            return Some(format!(
                "{name}: f64 {:.17e} differs from the closed form {c:.17e} by {:.3e} > {b:.3e} at {at}",
                r.e64,
                (r.e64 - c).abs()
            ));
        }
    }
    None
}

impl Measured {
    /// Asserts every bound on the rows `keep` selects (and prints the case).
    fn check(&self, keep: impl Fn(&Row) -> bool) {
        self.print();
        let failures: Vec<String> = self
            .rows
            .iter()
            .filter(|r| keep(r))
            .filter_map(|r| row_failure(&self.name, r))
            .collect();
        assert!(
            failures.is_empty(),
            "{} failure(s):\n{}",
            failures.len(),
            failures.join("\n")
        );
    }
}

/// The GPU's window-plane tolerance band: 0 ≤ height ≤ 2 × 1e-6 × scale above some
/// window's plane (the kernel returns 0 from a window when P is within 1e-6 × scale of
/// its plane, see `known_defect_window_plane_tolerance`).
fn in_plane_band(sc: &Scene, p: DVec3) -> bool {
    let tol = 1e-6 * sc.scale();
    sc.windows.iter().any(|w| {
        let h = w.plane.normal.dot(p) - w.plane.offset;
        (-1e-12..=2.0 * tol).contains(&h)
    })
}

fn all(_: &Row) -> bool {
    true
}

const DISTANCES: [f64; 7] = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9];

// ---------------------------------------------------------------------------------------
// Near the window's plane, edges, vertices and the lines through its edges: a 2 × 2 m
// roof light in the ceiling z = 3 of a 4 × 4 × 3 m room (well conditioned: no horizon in
// the window), and a wall window seen with the horizon through P's own foot.

fn roof_scene() -> Scene {
    let win = rect(2, 3.0, (1.0, 3.0), (1.0, 3.0));
    scene(
        "roof",
        &room_toml(v3(0.0, 0.0, 0.0), v3(4.0, 4.0, 3.0), &[win], ""),
    )
}

/// E under the roof light [1, 3]² at z = 3 for a point with normal +z.
fn roof_closed(q: &Pt) -> Option<f64> {
    if q.n != DVec3::Z {
        return None;
    }
    let p = q.p;
    Some(L0 * PI * parallel_rect(1.0 - p.x, 3.0 - p.x, 1.0 - p.y, 3.0 - p.y, 3.0 - p.z))
}

fn near_window_points() -> Vec<(&'static str, Pt)> {
    let mut pts = Vec::new();
    let tilted = unit(0.3, -0.2, 1.0);
    for d in DISTANCES {
        // The plane, above the window's inside.
        pts.push(("plane", pt(v3(1.7, 2.2, 3.0 - d), DVec3::Z, d)));
        pts.push(("plane", pt(v3(1.7, 2.2, 3.0 - d), tilted, d)));
        // The edge x = 1, at angles from the window plane (15°: over the window, 165°:
        // over the ceiling beside it).
        for deg in [15.0f64, 45.0, 90.0, 135.0, 165.0] {
            let a = deg.to_radians();
            let p = v3(1.0 + d * a.cos(), 2.2, 3.0 - d * a.sin());
            pts.push(("edge", pt(p, DVec3::Z, d)));
        }
        pts.push(("edge", pt(v3(1.0 + d * 0.5, 2.2, 3.0 - d), tilted, d)));
        // The vertex (1, 1, 3), from inside and outside the window's outline.
        for dir in [
            unit(1.0, 1.0, -1.0),
            unit(1.0, -0.5, -1.0),
            unit(-1.0, -1.0, -1.0),
            unit(0.2, 0.3, -1.0),
        ] {
            pts.push(("vertex", pt(v3(1.0, 1.0, 3.0) + dir * d, DVec3::Z, d)));
        }
        // The line through the edge x = 1, beyond the window (y = 0.5).
        for deg in [30.0f64, 90.0, 150.0] {
            let a = deg.to_radians();
            let p = v3(1.0 + d * a.cos(), 0.5, 3.0 - d * a.sin());
            pts.push(("line", pt(p, DVec3::Z, d)));
            pts.push(("line", pt(p, unit(0.0, 0.5, 1.0), d)));
        }
    }
    pts
}

fn measure_near_window(ctx: Option<&GpuContext>, kind: &str) -> (Scene, Measured) {
    let sc = roof_scene();
    let pts: Vec<Pt> = near_window_points()
        .into_iter()
        .filter(|(k, _)| *k == kind)
        .map(|(_, q)| q)
        .collect();
    let m = measure(
        ctx,
        &format!("roof light: near its {kind}"),
        &sc,
        &pts,
        PLAIN,
        &roof_closed,
    );
    (sc, m)
}

#[test]
fn near_the_window_plane_edges_vertices_and_edge_lines() {
    let ctx = gpu_support::gpu_or_skip("near_the_window_plane_edges_vertices_and_edge_lines");
    for kind in ["plane", "edge", "vertex", "line"] {
        let (sc, m) = measure_near_window(ctx.as_ref(), kind);
        m.check(|r| !in_plane_band(&sc, r.pt.p));
    }
}

/// A wall window faced squarely with the horizon through P's foot: the sky/black boundary
/// lies h from P, so E is ill-conditioned in P's height (κ ≈ 2 L / E · z / h).
#[test]
fn facing_a_wall_window_with_the_horizon_at_the_foot() {
    let ctx = gpu_support::gpu_or_skip("facing_a_wall_window_with_the_horizon_at_the_foot");
    let win = rect(1, 0.0, (2.0, 4.0), (0.9, 2.4));
    let sc = scene(
        "wall",
        &room_toml(v3(0.0, 0.0, 0.0), v3(6.0, 4.0, 3.0), &[win], ""),
    );
    let pts: Vec<Pt> = DISTANCES
        .iter()
        .map(|&d| pt(v3(3.1, d, 1.5), -DVec3::Y, d))
        .collect();
    let closed = |q: &Pt| {
        let p = q.p;
        Some(L0 * PI * parallel_rect(2.0 - p.x, 4.0 - p.x, 0.0, 2.4 - p.z, p.y))
    };
    let m = measure(
        ctx.as_ref(),
        "wall window faced, horizon at the foot",
        &sc,
        &pts,
        PLAIN,
        &closed,
    );
    m.check(|r| !in_plane_band(&sc, r.pt.p));
}

/// Known defect: within 1e-6 × scale of a window's plane the kernel drops the window
/// (`window_tangent_clip` in shaders/direct.wgsl returns 0 when the height is below
/// `1e-6 * params.scale`) without flagging the sample, while E there is close to its
/// limit, up to π L for a point under a roof light. See docs/numerics.md.
#[test]
#[ignore = "known GPU defect: the window-plane tolerance returns 0 without flagging (docs/numerics.md)"]
fn known_defect_window_plane_tolerance() {
    let ctx = gpu_support::gpu_or_skip("known_defect_window_plane_tolerance");
    for kind in ["plane", "edge", "vertex", "line"] {
        let (sc, m) = measure_near_window(ctx.as_ref(), kind);
        m.check(|r| in_plane_band(&sc, r.pt.p));
    }
}
