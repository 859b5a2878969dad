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
//!   within the first-order bound `B_int` derived in docs/numerics.md,
//!   `B_int = u·[4E + 16·Σ (Lτ/2)Σβ + 8·Σ_v |∂E/∂v|(|v| + |q|)/sin θ_v +
//!   8·Σ_x |∂E/∂x|(|x − P| + W) + 4·|∇_n E|]`, u = 2⁻²⁴: β the edge angles of the visible
//!   pieces, v their vertices relative to P (q in the window plane; θ_v the angle at a
//!   vertex made by clipping), x the solids' edge endpoints, W the window size, and the
//!   sensitivities by central differences of the f64 reference.
//!
//! The f64 reference against a closed form uses the same bound with u = 2⁻⁵³, world
//! coordinates (|P| and |O| added to every magnitude) and 64·u·E for the closed form's
//! own rounding.
//!
//! Cases where the GPU missed its bound are kept, with the bound unchanged, as tests
//! named `known_defect_*`; the kernel was fixed and they pass (docs/numerics.md describes
//! each defect and its fix).

use crate::common;
use crate::gpu_support;

use crate::common::*;
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use skylight::direct::{
    clip_halfplane, direct_illuminance, horizon_halfplane, outside_pyramid, overlay_exterior,
    silhouette_halfplanes, subtract_convex, visible_window, window_frame, Breakdown, DirectScene,
    MIN_PIECE_AREA2,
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
// Closed forms (DESIGN.md §4), written from the formulas; checked in tests/suite/closed_forms.rs.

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
    RoomToml::new()
        .sky(L0)
        .bounds(min, max)
        .reflectance(0.5)
        .windows(windows)
        .extra(extra)
        .toml()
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
    r.sky.luminance = r32(r.sky.luminance);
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
        let Some(frame) = window_frame(ds, w, p) else {
            continue;
        };
        let Some((mut pieces, pyramid)) = visible_window(ds, w, &frame, n) else {
            continue;
        };
        for k in ds.all_interior() {
            if outside_pyramid(ds, k, p, &pyramid) {
                continue;
            }
            let hps = silhouette_halfplanes(ds, k, &frame, p);
            if !hps.is_empty() {
                pieces = subtract_convex(pieces, &hps, MIN_PIECE_AREA2);
            }
        }
        for j in ds.all_exterior() {
            if outside_pyramid(ds, j, p, &pyramid) {
                continue;
            }
            let hps = silhouette_halfplanes(ds, j, &frame, p);
            if !hps.is_empty() {
                pieces = overlay_exterior(ds, pieces, &hps, j, &frame, p, MIN_PIECE_AREA2);
            }
        }
        // Back to the window's (u, v) coordinates, where the bound's magnitudes are taken.
        let to_uv = |poly: Vec<DVec2>| -> Vec<DVec2> {
            poly.iter()
                .map(|g| frame.foot + *g * frame.height)
                .collect()
        };
        let tau = win.transmittance;
        for piece in pieces {
            match piece.owner {
                Some(j) => out.push(Part {
                    w,
                    poly: to_uv(piece.poly.clone()),
                    lum: tau * ds.solids[j as usize].luminance,
                }),
                None => {
                    let h = horizon_halfplane(&frame);
                    if piece.poly.iter().all(|q| h.eval(*q) >= 0.0) {
                        out.push(Part {
                            w,
                            poly: to_uv(piece.poly.clone()),
                            lum: tau * ds.sky.luminance,
                        });
                        continue;
                    }
                    let sky = clip_halfplane(&piece.poly, h, true);
                    if !sky.is_empty() {
                        out.push(Part {
                            w,
                            poly: to_uv(sky),
                            lum: tau * ds.sky.luminance,
                        });
                    }
                    let ground = clip_halfplane(&piece.poly, h, false);
                    if !ground.is_empty() && ds.ground_luminance > 0.0 {
                        out.push(Part {
                            w,
                            poly: to_uv(ground),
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
/// Σ π L τ Σ_i |∂C/∂v_i|₁ (|v_i| + |q_i|) / sin θ_i (every piece vertex v_i, relative to
/// P, off by a few units of roundoff of its magnitude, and by that over sin θ_i along its
/// edges when it was made by clipping, θ_i the angle between its two edges), with
/// `extra` added to every magnitude.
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
            // A vertex made by clipping lies where two lines cross, each known to a few
            // units of roundoff: along the lines it is known only to that over sin θ.
            let q = part.poly[i];
            let input = ds.window_polygon(part.w).contains(&q);
            let d1 = q - part.poly[(i + m - 1) % m];
            let d2 = part.poly[(i + 1) % m] - q;
            let sin = (d1.perp_dot(d2) / (d1.length() * d2.length())).abs();
            let along = if !input && sin > 0.0 { 1.0 / sin } else { 1.0 };
            vertices += PI * part.lum * g * along * (rs[i].length() + q.length() + extra);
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
    /// The f64 reference at the f32-rounded inputs.
    e32: f64,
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
                let extra = q.p.length()
                    + ds.windows
                        .iter()
                        .map(|w| w.origin.length())
                        .fold(0.0, f64::max);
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
                e32: e32in,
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
    if let Some(g) = r.gpu {
        if r.e_int > r.b_int {
            return Some(format!(
                "{name}: GPU error {:.3e} lx beyond its bound {:.3e} lx (×{:.2e}) at {at}: f64 {:.9e} (at the f32 inputs {:.9e}), gpu {g:.9e}",
                r.e_int,
                r.b_int,
                r.ratio(),
                r.e64,
                r.e32,
            ));
        }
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
    /// The rows `keep` selects, under a new name.
    fn subset(&self, name: &str, keep: impl Fn(&Row) -> bool) -> Measured {
        Measured {
            name: name.to_string(),
            rows: self.rows.iter().filter(|r| keep(r)).cloned().collect(),
        }
    }

    /// Prints the case and lists every bound it misses.
    fn failures(&self) -> Vec<String> {
        self.print();
        assert!(!self.rows.is_empty(), "{}: no samples", self.name);
        self.rows
            .iter()
            .filter_map(|r| row_failure(&self.name, r))
            .collect()
    }

    /// Prints the case and asserts every bound on it.
    fn check(&self) {
        let failures = self.failures();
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
        m.subset(&format!("{}, outside the band", m.name), |r| {
            !in_plane_band(&sc, r.pt.p)
        })
        .check();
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
    m.subset(&format!("{}, outside the band", m.name), |r| {
        !in_plane_band(&sc, r.pt.p)
    })
    .check();
}

/// Known defect: within 1e-6 × scale of a window's plane the kernel drops the window
/// (`window_tangent_clip` in shaders/direct.wgsl returns 0 when the height is below
/// `1e-6 * params.scale`) without flagging the sample, while E there is close to its
/// limit, up to π L for a point under a roof light. See docs/numerics.md.
#[test]
fn known_defect_window_plane_tolerance() {
    let ctx = gpu_support::gpu_or_skip("known_defect_window_plane_tolerance");
    let mut failures = Vec::new();
    for kind in ["plane", "edge", "vertex", "line"] {
        let (sc, m) = measure_near_window(ctx.as_ref(), kind);
        failures.extend(
            m.subset(&format!("{}, in the band", m.name), |r| {
                in_plane_band(&sc, r.pt.p)
            })
            .failures(),
        );
    }
    assert!(
        failures.is_empty(),
        "{} failure(s):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

// ---------------------------------------------------------------------------------------
// Grazing normals: a wall window (y = 0, x ∈ [2, 4], z ∈ [0.9, 2.4]) seen from
// P = (3.2, 1.5, 1.2) with the normal nearly in the window's plane and nearly
// perpendicular to the direction to the window, and a window just above P's horizon.

fn wall_scene(extra: &str) -> Scene {
    let win = rect(1, 0.0, (2.0, 4.0), (0.9, 2.4));
    scene(
        "wall",
        &room_toml(v3(0.0, 0.0, 0.0), v3(6.0, 4.0, 3.0), &[win], extra),
    )
}

#[test]
fn grazing_normals() {
    let ctx = gpu_support::gpu_or_skip("grazing_normals");
    let sc = wall_scene("");
    let p = v3(3.2, 1.5, 1.2);
    let mut pts = Vec::new();
    for eps in [0.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7] {
        // Facing along the wall (tangent plane x = 3.2 cuts the window), tilted towards
        // or away from it.
        pts.push(pt(p, v3(1.0, -eps, 0.0), 1.0));
        pts.push(pt(p, v3(1.0, eps, 0.0), 1.0));
        pts.push(pt(p, v3(-1.0, -eps, 0.1 * eps), 1.0));
        // Facing up (the normal in the window's plane), tilted towards the window.
        pts.push(pt(p, v3(0.0, -eps, 1.0), 1.0));
        // The window's head just above P's tangent plane: a sliver of height δ.
        let d = eps.max(1e-9);
        pts.push(pt(v3(3.0, 1.5, 2.4 - d), DVec3::Z, 1.0));
        pts.push(pt(v3(3.0, 1.5, 2.4 - d), v3(0.0, -eps, 1.0), 1.0));
    }
    // A normal exactly perpendicular to the window's normal and to the direction to a
    // vertex: the tangent plane passes through that vertex.
    let corner = v3(4.0, 0.0, 2.4);
    let to = (corner - p).normalize();
    pts.push(pt(p, to.cross(DVec3::Y).normalize(), 1.0));
    pts.push(pt(p, -to.cross(DVec3::Y).normalize(), 1.0));
    let closed = |q: &Pt| {
        let p = q.p;
        if q.n == DVec3::X {
            // Normal +x: the perpendicular closed form with the wall as the receiving
            // plane's neighbour: along z above P (the sky part), height x − p.x.
            Some(L0 * PI * perpendicular_rect(0.0, 2.4 - p.z, p.y, 0.0, 4.0 - p.x))
        } else if q.n == DVec3::Z {
            Some(L0 * PI * perpendicular_rect(2.0 - p.x, 4.0 - p.x, p.y, 0.0, 2.4 - p.z))
        } else {
            None
        }
    };
    measure(ctx.as_ref(), "grazing normals", &sc, &pts, PLAIN, &closed).check();
}

// ---------------------------------------------------------------------------------------
// Extreme sizes: a 1 mm window 100 m away, and a roof light filling almost the whole
// hemisphere just above P.

#[test]
fn a_one_millimetre_window_one_hundred_metres_away() {
    let ctx = gpu_support::gpu_or_skip("a_one_millimetre_window_one_hundred_metres_away");
    let s = 1e-3;
    // A roof light in a 1 × 1 × 100 m shaft.
    let roof = rect(2, 100.0, (0.5, 0.5 + s), (0.5, 0.5 + s));
    let shaft = scene(
        "shaft",
        &room_toml(v3(0.0, 0.0, 0.0), v3(1.0, 1.0, 100.0), &[roof], ""),
    );
    let pts = vec![
        pt(v3(0.5005, 0.5005, 0.0), DVec3::Z, 1.0),
        pt(v3(0.2, 0.7, 0.0), DVec3::Z, 1.0),
        pt(v3(0.9, 0.1, 0.0), DVec3::Z, 1.0),
        pt(v3(0.5005, 0.5005, 50.0), DVec3::Z, 1.0),
        pt(v3(0.3, 0.6, 1.0), unit(0.1, -0.05, 1.0), 1.0),
    ];
    let closed = |q: &Pt| {
        let p = q.p;
        (q.n == DVec3::Z).then(|| {
            L0 * PI
                * parallel_rect(
                    0.5 - p.x,
                    0.5 + s - p.x,
                    0.5 - p.y,
                    0.5 + s - p.y,
                    100.0 - p.z,
                )
        })
    };
    let m1 = measure(
        ctx.as_ref(),
        "1 mm roof light 100 m up",
        &shaft,
        &pts,
        PLAIN,
        &closed,
    );
    // A wall window at the end of a 100 m corridor, above P's horizon.
    let wall = rect(0, 0.0, (1.0, 1.0 + s), (1.5, 1.5 + s));
    let corridor = scene(
        "corridor",
        &room_toml(v3(0.0, 0.0, 0.0), v3(100.0, 2.0, 3.0), &[wall], ""),
    );
    let pts = vec![
        pt(v3(100.0, 1.0005, 1.4), -DVec3::X, 1.0),
        pt(v3(100.0, 0.3, 0.5), -DVec3::X, 1.0),
        pt(v3(60.0, 1.7, 1.0), unit(-1.0, 0.2, 0.3), 1.0),
    ];
    let closed = |q: &Pt| {
        let p = q.p;
        (q.n == -DVec3::X).then(|| {
            L0 * PI * parallel_rect(1.0 - p.y, 1.0 + s - p.y, 1.5 - p.z, 1.5 + s - p.z, p.x)
        })
    };
    let m2 = measure(
        ctx.as_ref(),
        "1 mm wall window 100 m away",
        &corridor,
        &pts,
        PLAIN,
        &closed,
    );
    m1.check();
    m2.check();
}

#[test]
fn a_roof_light_filling_almost_the_hemisphere() {
    let ctx = gpu_support::gpu_or_skip("a_roof_light_filling_almost_the_hemisphere");
    let a = 99.9;
    let roof = rect(2, 1.0, (-a, a), (-a, a));
    let sc = scene(
        "hall",
        &room_toml(v3(-100.0, -100.0, 0.0), v3(100.0, 100.0, 1.0), &[roof], ""),
    );
    let pts = vec![
        pt(v3(0.3, -0.2, 0.0), DVec3::Z, 1.0),
        pt(v3(0.3, -0.2, 0.5), DVec3::Z, 0.5),
        pt(v3(0.3, -0.2, 0.99), DVec3::Z, 1e-2),
        pt(v3(0.3, -0.2, 0.999), DVec3::Z, 1e-3),
        pt(v3(37.0, 81.0, 0.0), DVec3::Z, 1.0),
        pt(v3(99.8, 0.0, 0.5), DVec3::Z, 0.1),
        pt(v3(0.3, -0.2, 0.0), unit(0.5, 0.0, 1.0), 1.0),
        pt(v3(0.3, -0.2, 0.9), unit(1.0, 0.2, 1e-3), 0.1),
    ];
    let closed = |q: &Pt| {
        let p = q.p;
        (q.n == DVec3::Z)
            .then(|| L0 * PI * parallel_rect(-a - p.x, a - p.x, -a - p.y, a - p.y, 1.0 - p.z))
    };
    measure(
        ctx.as_ref(),
        "roof light filling the hemisphere",
        &sc,
        &pts,
        PLAIN,
        &closed,
    )
    .check();
}

// ---------------------------------------------------------------------------------------
// Far from the origin.

/// The office of tests/suite/properties.rs (`common::office`): desks, a computer, a tilted
/// screen, an eave, a fin, a building opposite, and the wall window; ground 0.25 or none.
fn office(ground: bool) -> String {
    common::office(
        &[rect(1, 0.0, (1.5, 4.5), (0.9, 2.4))],
        ground.then_some(0.25),
        "",
    )
}

/// Sample points of the office: on the floor, walls, ceiling, desk tops and inside.
fn office_points(sc: &Scene, seed: u64) -> Vec<Pt> {
    let bs = BruteScene::new(sc);
    let counts = Counts {
        floor: 12,
        walls: 8,
        ceiling: 4,
        tops: 6,
        interior: 12,
    };
    sample_points(sc, &bs, seed, counts)
        .into_iter()
        .map(|s| pt(s.p, s.n, 1e-2))
        .collect()
}

#[test]
fn scenes_far_from_the_origin() {
    let ctx = gpu_support::gpu_or_skip("scenes_far_from_the_origin");
    let mut failures = Vec::new();
    for ground in [true, false] {
        let base = scene("office", &office(ground));
        let pts = office_points(&base, 7);
        let at_origin = measure(
            ctx.as_ref(),
            &format!(
                "office{}, at the origin",
                if ground { "" } else { " without ground" }
            ),
            &base,
            &pts,
            WITH_SOLIDS,
            &|_| None,
        );
        failures.extend(at_origin.failures());
        for k in [3, 4, 5] {
            let t = 10f64.powi(k);
            // With a ground the scene may only move horizontally.
            // Fractional offsets, so that the room-local f32 values round differently.
            let offset = if ground {
                v3(1.123_456_789 * t, -0.712_345_678 * t, 0.0)
            } else {
                v3(-0.612_345_678 * t, 0.812_345_678 * t, 0.512_345_678 * t)
            };
            let moved = base.translated(offset);
            let moved_pts: Vec<Pt> = pts
                .iter()
                .map(|q| Pt {
                    p: q.p + offset,
                    ..*q
                })
                .collect();
            let m = measure(
                ctx.as_ref(),
                &format!(
                    "office{}, moved by {offset:?}",
                    if ground { "" } else { " without ground" }
                ),
                &moved,
                &moved_pts,
                WITH_SOLIDS,
                &|_| None,
            );
            failures.extend(m.failures());
            // f64: the result does not depend on where the scene is, to 1e-9.
            let mut worst: f64 = 0.0;
            for (a, b) in at_origin.rows.iter().zip(&m.rows) {
                let d = rel(a.e64, b.e64, 1.0);
                worst = worst.max(d);
                if d > 1e-9 {
                    failures.push(format!(
                        "f64 moved by {offset:?}: {:.17e} vs {:.17e} at the origin (rel {d:.2e}) at {:?}",
                        b.e64, a.e64, a.pt
                    ));
                }
            }
            eprintln!("f64 moved by {offset:?}: worst relative change {worst:.2e}");
            // GPU: it works room-local, so it keeps its accuracy: the same bound as at the
            // origin (B_int depends on room-local magnitudes only), and its error against
            // f64 within e_in + B_int (checked in `m.failures()`). For comparison, what
            // rounding the *world* coordinates to f32 would cost (not asserted).
            let ds = DirectScene::new(&moved);
            let mut world: f64 = 0.0;
            let mut gpu_rel: f64 = 0.0;
            for (a, b) in at_origin.rows.iter().zip(&m.rows) {
                if b.b_int > 2.0 * a.b_int + 1e-9 {
                    failures.push(format!(
                        "GPU moved by {offset:?}: bound {:.3e} grew from {:.3e} at {:?}",
                        b.b_int, a.b_int, a.pt
                    ));
                }
                if let Some(g) = b.gpu {
                    gpu_rel = gpu_rel.max((g - b.e64).abs() / b.e64.max(1.0));
                }
                let w = direct_illuminance(&ds, r3(b.pt.p), b.pt.n).total();
                world = world.max((w - b.e64).abs() / b.e64.max(1.0));
            }
            eprintln!(
                "moved by {offset:?}: GPU worst error {gpu_rel:.2e} (relative, 1 lx floor); world coordinates rounded to f32 alone would cost {world:.2e}"
            );
        }
    }
    assert!(
        failures.is_empty(),
        "{} failure(s):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

// ---------------------------------------------------------------------------------------
// Occluders touching the window or coplanar with it.

/// Points in front of the wall window y = 0 (x ∈ [2, 4], z ∈ [0.9, 2.4]): facing it at
/// several distances, near the lines where occluders meet it, and anywhere.
fn touching_points(sc: &Scene) -> Vec<Pt> {
    let mut pts = Vec::new();
    for y in [2.0, 0.5, 1e-1, 1e-2, 1e-3] {
        for (x, z) in [
            (3.0, 1.5),
            (2.5, 1.2),
            (3.5, 2.0),
            (3.99, 0.95),
            (2.01, 2.3),
        ] {
            pts.push(pt(v3(x, y, z), -DVec3::Y, y));
        }
        pts.push(pt(v3(3.1, y, 1.0), DVec3::Z, y));
    }
    for d in [1e-2, 1e-3, 1e-4] {
        // Near the edge lines shared by the window and the occluders.
        pts.push(pt(v3(2.5 + d, 0.3, 1.5), -DVec3::Y, d));
        pts.push(pt(v3(2.5 - d, 0.3, 1.5), -DVec3::Y, d));
        pts.push(pt(v3(3.5 + d, 0.2, 1.5), unit(0.2, -1.0, 0.1), d));
        pts.push(pt(v3(3.0, 0.4, 2.4 - d), unit(0.0, -1.0, 0.3), d));
    }
    let bs = BruteScene::new(sc);
    let counts = Counts {
        floor: 6,
        walls: 4,
        ceiling: 2,
        tops: 4,
        interior: 10,
    };
    for s in sample_points(sc, &bs, 11, counts) {
        pts.push(pt(s.p, s.n, 1e-2));
    }
    pts
}

#[test]
fn occluders_touching_or_coplanar_with_the_window() {
    let ctx = gpu_support::gpu_or_skip("occluders_touching_or_coplanar_with_the_window");
    // A blind in the window's plane over its left quarter (an interior polygon sharing
    // three of the window's edges) and a shutter in the plane over its right part (an
    // exterior polygon, luminance 200).
    let blind = rect(1, 0.0, (2.0, 2.5), (0.9, 2.4));
    let shutter = rect(1, 0.0, (3.5, 4.5), (0.5, 2.8));
    let coplanar = wall_scene(&format!(
        "{}{}",
        object_polygon("blind", &blind),
        exterior_polygon("shutter", &shutter, 200.0)
    ));
    let closed = |q: &Pt| {
        let p = q.p;
        (q.n == -DVec3::Y).then(|| {
            let sky = if p.z < 2.4 {
                parallel_rect(2.5 - p.x, 3.5 - p.x, (0.9 - p.z).max(0.0), 2.4 - p.z, p.y)
            } else {
                0.0
            };
            let shutter = parallel_rect(3.5 - p.x, 4.0 - p.x, 0.9 - p.z, 2.4 - p.z, p.y);
            PI * (L0 * sky + 200.0 * shutter)
        })
    };
    let m1 = measure(
        ctx.as_ref(),
        "blind and shutter in the window's plane",
        &coplanar,
        &touching_points(&coplanar),
        WITH_SOLIDS,
        &closed,
    );
    // An eave flush with the window head (its underside in the plane of the head, its
    // back against the wall), a cabinet against the wall covering the window's lower
    // right corner, a fin in the plane of the left jamb, and ground.
    let touching = wall_scene(&format!(
        "{}{}{}\n[ground]\nreflectance = 0.2\n",
        exterior_box("eave", v3(1.5, -1.2, 2.4), v3(4.5, 0.0, 2.6), 40.0),
        object_box("cabinet", v3(3.6, 0.0, 0.0), v3(4.4, 0.4, 1.3)),
        exterior_polygon("fin", &rect(0, 2.0, (-0.8, 0.0), (0.5, 2.4)), 300.0)
    ));
    let mut pts = touching_points(&touching);
    // On the cabinet's top, against the glass.
    for y in [1e-1, 1e-2, 1e-3] {
        pts.push(pt(v3(3.9, y, 1.3), DVec3::Z, y));
    }
    let m2 = measure(
        ctx.as_ref(),
        "eave flush with the head, cabinet against the glass, fin in the jamb's plane",
        &touching,
        &pts,
        WITH_SOLIDS,
        &|_| None,
    );
    m1.check();
    m2.check();
}

// ---------------------------------------------------------------------------------------
// Slivers.

#[test]
fn sliver_windows_and_objects() {
    let ctx = gpu_support::gpu_or_skip("sliver_windows_and_objects");
    let w = 1e-4;
    // A 0.1 mm × 1.5 m slot and a 4 m × 0.1 mm strip in one wall, and a thin triangle.
    let slot = rect(1, 0.0, (3.0, 3.0 + w), (0.9, 2.4));
    let strip = rect(1, 0.0, (1.0, 5.0), (2.6, 2.6 + w));
    let sliver = vec![v3(0.5, 0.0, 0.5), v3(2.5, 0.0, 0.5), v3(1.5, 0.0, 0.5 + w)];
    let sc = scene(
        "slivers",
        &room_toml(
            v3(0.0, 0.0, 0.0),
            v3(6.0, 4.0, 3.0),
            &[slot, strip, sliver],
            "",
        ),
    );
    let mut pts = vec![
        pt(v3(3.00005, 1.0, 1.2), -DVec3::Y, 1.0),
        pt(v3(2.5, 2.0, 1.0), -DVec3::Y, 1.0),
        pt(v3(3.00005, 1e-2, 1.2), -DVec3::Y, 1e-2),
        pt(v3(3.00005, 1e-3, 1.2), -DVec3::Y, 1e-3),
        pt(v3(3.0, 3.0, 2.0), -DVec3::Y, 1.0),
        pt(v3(1.5, 1.0, 0.45), -DVec3::Y, 1e-1),
    ];
    for (x, y, z) in [(3.0, 2.0, 0.0), (1.0, 3.5, 0.8), (5.0, 0.5, 1.5)] {
        pts.push(pt(v3(x, y, z), DVec3::Z, 1.0));
        pts.push(pt(v3(x, y, z + 0.1), unit(0.3, -1.0, 0.2), 1.0));
    }
    let m1 = measure(
        ctx.as_ref(),
        "sliver windows",
        &sc,
        &pts,
        PLAIN,
        &|q: &Pt| {
            let p = q.p;
            // Above the triangle (P higher than its apex) the triangle is below the horizon
            // and contributes nothing without ground, so the two rectangles are all.
            (q.n == -DVec3::Y && p.z > 0.5 + w && p.z < 2.4).then(|| {
                let slot = parallel_rect(
                    3.0 - p.x,
                    3.0 + w - p.x,
                    (0.9 - p.z).max(0.0),
                    2.4 - p.z,
                    p.y,
                );
                let strip = parallel_rect(1.0 - p.x, 5.0 - p.x, 2.6 - p.z, 2.6 + w - p.z, p.y);
                L0 * PI * (slot + strip)
            })
        },
    );
    // Thin objects: a 0.1 mm sheet parallel to the window, a 0.1 mm fin across it, a
    // needle-thin triangle, and a 1 mm cable outside.
    let objects = format!(
        "{}{}{}{}",
        object_box("sheet", v3(2.5, 0.5, 0.5), v3(3.5, 0.5 + w, 2.5)),
        object_box("fin", v3(3.0, 0.6, 0.3), v3(3.0 + w, 1.6, 2.8)),
        object_polygon(
            "needle",
            &[v3(2.2, 1.8, 1.0), v3(3.8, 1.8, 1.0), v3(3.0, 1.8, 1.0 + w)]
        ),
        exterior_box(
            "cable",
            v3(-2.0, -2.0 - 1e-3, 2.0 - 1e-3),
            v3(8.0, -2.0, 2.0),
            50.0
        )
    );
    let thin = wall_scene(&objects);
    let mut pts = Vec::new();
    for (x, y, z) in [
        (3.0, 2.5, 1.5),
        (3.00005, 2.0, 1.5),
        (2.9, 3.5, 1.0),
        (3.2, 1.0, 1.0),
        (3.0, 2.2, 1.00005),
        (3.0, 1.81, 1.0),
    ] {
        pts.push(pt(v3(x, y, z), -DVec3::Y, 1e-3));
        pts.push(pt(v3(x, y, z), unit(0.1, -0.5, 1.0), 1e-3));
    }
    for d in [1e-3, 1e-5] {
        // In the fin's plane and in the sheet's plane.
        pts.push(pt(v3(3.0 - d, 2.0, 1.5), -DVec3::Y, d));
        pts.push(pt(v3(3.0, 0.5 + w + d, 1.5), -DVec3::Y, d));
    }
    let m2 = measure(
        ctx.as_ref(),
        "sliver objects",
        &thin,
        &pts,
        WITH_SOLIDS,
        &|_| None,
    );
    m1.check();
    m2.check();
}

// ---------------------------------------------------------------------------------------
// Many occluders, and samples beyond the kernel's capacities.

/// 200 cubes of 5 cm on the floor (a 20 × 10 grid) in front of a low window.
fn cubes_scene() -> Scene {
    let mut objects = String::new();
    for i in 0..20 {
        for j in 0..10 {
            let x = 0.6 + 0.25 * i as f64;
            let y = 0.3 + 0.25 * j as f64;
            objects += &object_box(
                &format!("cube {i} {j}"),
                v3(x, y, 0.0),
                v3(x + 0.05, y + 0.05, 0.05),
            );
        }
    }
    let win = rect(1, 0.0, (1.0, 5.0), (0.02, 1.5));
    scene(
        "cubes",
        &room_toml(v3(0.0, 0.0, 0.0), v3(6.0, 4.0, 3.0), &[win], &objects),
    )
}

/// 200 occluders on one face: the GPU must flag the sample or be right. Known defect on
/// lavapipe (Mesa's llvmpipe): its shader compiler caps the loop iterations of one SIMD
/// group of 8 invocations at 65535 (`LP_MAX_TGSI_LOOP_ITERATIONS`, shared by every loop
/// of the shader) and silently leaves all loops beyond that, so heavy samples come back
/// wrong (usually 0) with status 0, and so do the other samples of their group of 8.
/// See docs/numerics.md and `known_defect_lavapipe_loop_limit_contaminates_neighbours`.
#[test]
fn known_defect_two_hundred_occluders_on_one_face() {
    let ctx = gpu_support::gpu_or_skip("known_defect_two_hundred_occluders_on_one_face");
    let sc = cubes_scene();
    let m = measure(
        ctx.as_ref(),
        "200 cubes on the floor",
        &sc,
        &cube_floor_points(),
        PLAIN,
        &|_| None,
    );
    m.check();
}

/// Floor points between the cubes (some 2 cm up) and points on cube tops.
fn cube_floor_points() -> Vec<Pt> {
    let mut pts = Vec::new();
    let mut rng = rng(5);
    while pts.len() < 60 {
        let p = v3(rng.gen_range(0.5..5.5), rng.gen_range(0.2..3.9), 0.0);
        // Not inside a cube.
        let fx = (p.x - 0.6).rem_euclid(0.25);
        let fy = (p.y - 0.3).rem_euclid(0.25);
        if fx < 0.06 && fy < 0.06 {
            continue;
        }
        let z = if pts.len() % 3 == 0 { 0.02 } else { 0.0 };
        pts.push(pt(v3(p.x, p.y, z), DVec3::Z, 1e-2));
    }
    for (i, j) in [(3, 9), (10, 5), (17, 2)] {
        let x = 0.6 + 0.25 * i as f64 + 0.025;
        let y = 0.3 + 0.25 * j as f64 + 0.025;
        pts.push(pt(v3(x, y, 0.05), DVec3::Z, 1e-2));
    }
    pts
}

/// The minimal reproduction of the lavapipe defect: sample A (a floor point near the
/// window, 5 pieces) is right alone, and comes back 0 with status 0 when dispatched
/// together with sample B (a floor point behind the cubes, whose pieces fill the kernel's
/// capacity), whatever their lanes within one group of 8.
#[test]
fn known_defect_lavapipe_loop_limit_contaminates_neighbours() {
    let Some(ctx) =
        gpu_support::gpu_or_skip("known_defect_lavapipe_loop_limit_contaminates_neighbours")
    else {
        return;
    };
    let sc = cubes_scene();
    let ds = DirectScene::new(&sc);
    let ev = GpuEvaluator::new(&ctx, &sc);
    let a = (v3(1.1789963417685185, 0.38396248272736994, 0.0), DVec3::Z);
    let b = (v3(3.2877400960164787, 3.4652549824792116, 0.02), DVec3::Z);
    let run = |pts: &[(DVec3, DVec3)]| {
        let samples: Vec<GpuSample> = pts
            .iter()
            .map(|(p, n)| ev.packed.sample(*p, *n, NO_LIST))
            .collect();
        let flagged = Mutex::new(Vec::new());
        let (res, _) = ev
            .evaluate_samples(&samples, &ListSet::default(), |i| {
                flagged.lock().unwrap().push(i);
                direct_illuminance(&ds, pts[i].0, pts[i].1)
            })
            .unwrap();
        (res, flagged.into_inner().unwrap())
    };
    let want = direct_illuminance(&ds, a.0, a.1).total();
    let (alone, _) = run(&[a]);
    let (together, flagged) = run(&[a, b]);
    eprintln!(
        "A alone: {:.6} lx; A with B: {:.6} lx (flagged: {flagged:?}); f64 {want:.6} lx",
        alone[0].total(),
        together[0].total()
    );
    assert!((alone[0].total() - want).abs() < 1e-4 * want);
    assert!(
        flagged.contains(&0) || (together[0].total() - want).abs() < 1e-4 * want,
        "sample A is {} lx next to sample B, {want} lx alone, and not flagged",
        together[0].total()
    );
}

/// A regular polygon of `k` vertices, radius r, centre c, in the plane z = c.z.
fn regular_polygon(c: DVec3, r: f64, k: usize) -> Vec<DVec3> {
    (0..k)
        .map(|i| {
            let a = 2.0 * PI * i as f64 / k as f64;
            c + v3(r * a.cos(), r * a.sin(), 0.0)
        })
        .collect()
}

/// A vertical prism over a regular `k`-gon, as a polyhedron.
fn prism(c: DVec3, r: f64, k: usize, height: f64) -> String {
    let mut vs = regular_polygon(c, r, k);
    vs.extend(regular_polygon(c + v3(0.0, 0.0, height), r, k));
    let k32 = k as u32;
    let mut faces: Vec<Vec<u32>> = vec![(0..k32).collect(), (k32..2 * k32).collect()];
    for i in 0..k32 {
        let j = (i + 1) % k32;
        faces.push(vec![i, j, j + k32, i + k32]);
    }
    tpolyhedron(&vs, &faces)
}

#[test]
fn samples_beyond_the_kernels_capacities() {
    let Some(ctx) = gpu_support::gpu_or_skip("samples_beyond_the_kernels_capacities") else {
        return;
    };
    let mut cases = Vec::new();
    // A 16-gon roof light: more vertices than a piece may have (MAX_V = 12).
    let round = regular_polygon(v3(2.0, 2.0, 3.0), 0.8, 16);
    let sc = scene(
        "round",
        &room_toml(v3(0.0, 0.0, 0.0), v3(4.0, 4.0, 3.0), &[round], ""),
    );
    let pts: Vec<Pt> = [(2.0, 2.0), (1.1, 3.2), (3.5, 0.4)]
        .iter()
        .map(|&(x, y)| pt(v3(x, y, 0.0), DVec3::Z, 1.0))
        .collect();
    cases.push((
        measure(Some(&ctx), "16-gon roof light", &sc, &pts, PLAIN, &|_| None),
        pts.len(),
    ));
    // A 24-sided tower outside: more silhouette half-planes than a solid may have
    // (MAX_HP = 16).
    let tower = format!(
        "\n[[exterior]]\nname = \"tower\"\npolyhedron = {}\nluminance = 120.0\n",
        prism(v3(3.0, -10.0, 0.0), 3.0, 24, 20.0)
    );
    let sc = wall_scene(&tower);
    let pts: Vec<Pt> = [(3.0, 2.0, 1.0), (2.0, 3.5, 0.5), (4.5, 1.0, 1.5)]
        .iter()
        .map(|&(x, y, z)| pt(v3(x, y, z), -DVec3::Y, 1.0))
        .collect();
    cases.push((
        measure(Some(&ctx), "24-sided tower", &sc, &pts, PLAIN, &|_| None),
        pts.len(),
    ));
    // More pieces than the kernel keeps (MAX_PIECES = 64, POOL = 256 vertices): a
    // lattice of thin rods in front of the window cuts it into hundreds of pieces.
    let mut rods = String::new();
    for i in 0..12 {
        let x = 2.05 + 0.16 * i as f64;
        rods += &object_box(
            &format!("post {i}"),
            v3(x, 0.3, 0.5),
            v3(x + 0.01, 0.31, 2.8),
        );
    }
    for k in 0..10 {
        let z = 0.95 + 0.15 * k as f64;
        rods += &object_box(
            &format!("rail {k}"),
            v3(1.5, 0.4, z),
            v3(4.5, 0.41, z + 0.01),
        );
    }
    let sc = wall_scene(&rods);
    let pts: Vec<Pt> = [(3.0, 3.0, 1.6), (2.5, 2.0, 1.2), (3.7, 3.8, 2.0)]
        .iter()
        .map(|&(x, y, z)| pt(v3(x, y, z), -DVec3::Y, 1.0))
        .collect();
    cases.push((
        measure(Some(&ctx), "lattice of 22 rods", &sc, &pts, PLAIN, &|_| {
            None
        }),
        pts.len(),
    ));
    for (m, n) in &cases {
        let flagged = m.rows.iter().filter(|r| r.flagged).count();
        assert_eq!(
            flagged, *n,
            "{}: every sample overflows a capacity and must be flagged",
            m.name
        );
        m.check();
    }
}
