//! The evaluation steps, one function each, mirrored by `shaders/direct.wgsl`.

use super::pack::DirectScene;
use crate::sky::SkyModel;
use glam::{DVec2, DVec3};
use std::f64::consts::PI;

// The construction's tolerances, named once (the f32 twins are the constants of the same
// names in shaders/direct.wgsl; docs/numerics.md, "Tolerances", derives each). Lengths are
// relative to the scene's scale and P's distances, areas are in P's unit-distance frame
// (an upper bound of the solid angle), so no tolerance depends on the units of the scene,
// on the window's size or on how close P is to the glass.

/// P is on a window's plane when its height is within `PLANE_TOL · (|P − O| + scale)`;
/// there the window is evaluated at that height (the limit h → 0⁺, see [`window_frame`]).
pub(crate) const PLANE_TOL: f64 = 1e-12;
/// P is on a solid's face plane when its distance is within `FACE_TOL · (scale + |P|)`.
pub(crate) const FACE_TOL: f64 = 1e-10;
/// P is on the line through a solid's edge when `|(a − P) × (b − a)|` is within
/// `EDGE_LINE_TOL · |a − P| |b − a|` (the edge then projects to a point).
pub(crate) const EDGE_LINE_TOL: f64 = 1e-14;
/// A piece whose doubled area in P's unit-distance frame (at least twice its solid angle)
/// is at most this is dropped.
pub const MIN_PIECE_AREA2: f64 = 1e-24;
/// A window reaching further than this from P's foot in P's frame (P closer to the glass
/// than 1e-6 of the window's size) is split at a square of half-size √(its reach) before
/// anything else ([`far_split`]), so that no vertex near P's foot is made from vertices
/// that far away.
pub(crate) const FAR_SPLIT: f64 = 1e6;

/// P's unit-distance (gnomonic) frame for one window: a window-plane point with (u, v)
/// coordinates q has frame coordinates g = (q − foot) / height, and the direction from P
/// to it is [`ViewFrame::lift`]`(g) = e1 g.x + e2 g.y − normal`, i.e. the window plane
/// seen at unit distance from P. Whatever the scene's units and however close P is to the
/// glass, what P sees through the window has the size of its solid angle here.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewFrame {
    /// The window's first in-plane axis.
    pub e1: DVec3,
    /// The window's second in-plane axis.
    pub e2: DVec3,
    /// The window's unit normal (into the room).
    pub normal: DVec3,
    /// P's foot on the window plane, in the window's (u, v) coordinates.
    pub foot: DVec2,
    /// P's height above the window plane (at least the plane tolerance, so > 0).
    pub height: f64,
}

impl ViewFrame {
    /// The direction from P (not normalised; unit distance to the plane) of frame point g.
    pub(crate) fn lift(&self, g: DVec2) -> DVec3 {
        self.e1 * g.x + self.e2 * g.y - self.normal
    }

    /// Frame coordinates of the window-plane point with (u, v) coordinates `q`.
    pub(crate) fn to_frame(self, q: DVec2) -> DVec2 {
        (q - self.foot) / self.height
    }

    /// The direction from P of a window-plane edge vector given by its frame-coordinate
    /// difference (no cancellation between two long vectors).
    pub(crate) fn lift_edge(&self, dg: DVec2) -> DVec3 {
        self.e1 * dg.x + self.e2 * dg.y
    }
}

/// P's frame for window `w`, or None when the window gives P nothing: P behind the
/// window's plane (outside the room), or in the plane beside the window (on its own wall,
/// where the window is seen edge-on: the limit is 0). P in the plane over the window (on
/// the glass, within the plane tolerance) is evaluated at the tolerance's height: the limit
/// of E as P approaches the glass from the room, continuous in the height.
pub fn window_frame(scene: &DirectScene, w: usize, p: DVec3) -> Option<ViewFrame> {
    let win = &scene.windows[w];
    let d = p - win.origin;
    let h = win.normal.dot(d);
    let tol = PLANE_TOL * (d.length() + scene.scale);
    let foot = DVec2::new(d.dot(win.e1), d.dot(win.e2));
    if h <= -tol || (h < tol && !foot_in_window(scene.window_polygon(w), foot, tol)) {
        return None;
    }
    Some(ViewFrame {
        e1: win.e1,
        e2: win.e2,
        normal: win.normal,
        foot,
        height: h.max(tol),
    })
}

/// True when `q` lies in the convex window polygon (anticlockwise) grown by `tol`.
pub(crate) fn foot_in_window(poly: &[DVec2], q: DVec2, tol: f64) -> bool {
    let m = poly.len();
    (0..m).all(|i| {
        let e = poly[(i + 1) % m] - poly[i];
        e.perp_dot(q - poly[i]) >= -tol * e.length()
    })
}

/// A half-plane `a·u + b·v + c ≥ 0` in a window's (u, v) coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfPlane {
    /// Coefficient of u.
    pub a: f64,
    /// Coefficient of v.
    pub b: f64,
    /// Constant.
    pub c: f64,
}

impl HalfPlane {
    /// Value at `q` (≥ 0 inside).
    pub fn eval(&self, q: DVec2) -> f64 {
        self.a * q.x + self.b * q.y + self.c
    }

    /// The half-plane of window-plane points x with `normal · (x − P) ≥ 0`: the trace of a
    /// half-space through P on the window plane, in P's unit-distance frame. It depends on
    /// directions only, not on where P is.
    pub(crate) fn through_p(normal: DVec3, frame: &ViewFrame) -> Self {
        HalfPlane {
            a: normal.dot(frame.e1),
            b: normal.dot(frame.e2),
            c: -normal.dot(frame.normal),
        }
    }
}

/// A convex piece of the visible window and what owns it.
#[derive(Clone, Debug, PartialEq)]
pub struct Piece {
    /// Vertices in (u, v), anticlockwise.
    pub poly: Vec<DVec2>,
    /// The exterior solid seen through this piece, if any (else sky / ground).
    pub owner: Option<u32>,
}

/// Direct illuminance at a point, split by source (lux).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Breakdown {
    /// From the sky.
    pub sky: f64,
    /// From the ground.
    pub ground: f64,
    /// From exterior objects.
    pub exterior: f64,
}

impl std::ops::AddAssign for Breakdown {
    fn add_assign(&mut self, b: Breakdown) {
        self.sky += b.sky;
        self.ground += b.ground;
        self.exterior += b.exterior;
    }
}

impl Breakdown {
    /// Total direct illuminance.
    pub fn total(&self) -> f64 {
        self.sky + self.ground + self.exterior
    }
}

/// Twice the signed area of a polygon (positive anticlockwise): the shared
/// [`crate::geometry::polygon::area2`], the twin of `area2` in direct.wgsl.
pub use crate::geometry::polygon::area2;

/// Sutherland–Hodgman clip of a convex polygon to `h ≥ 0` (`keep_inside`) or `h ≤ 0`.
/// Vertices on the line belong to both sides, so no duplicate vertices are made.
pub fn clip_halfplane(poly: &[DVec2], h: HalfPlane, keep_inside: bool) -> Vec<DVec2> {
    let sign = if keep_inside { 1.0 } else { -1.0 };
    let n = poly.len();
    let mut out = Vec::with_capacity(n + 1);
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        let sa = sign * h.eval(a);
        let sb = sign * h.eval(b);
        if sa >= 0.0 {
            out.push(a);
        }
        if (sa > 0.0 && sb < 0.0) || (sa < 0.0 && sb > 0.0) {
            out.push(a + (b - a) * (sa / (sa - sb)));
        }
    }
    if out.len() < 3 {
        out.clear();
    }
    out
}

/// Splits a convex polygon by `h` in one pass: (part with h ≥ 0, part with h ≤ 0);
/// vertices on the line go to both, a side with fewer than 3 vertices is empty. The same
/// result as [`clip_halfplane`] to each side.
pub(crate) fn split_halfplane(poly: &[DVec2], h: HalfPlane) -> (Vec<DVec2>, Vec<DVec2>) {
    let n = poly.len();
    let mut inside = Vec::with_capacity(n + 1);
    let mut outside = Vec::with_capacity(n + 1);
    let mut a = poly[n - 1];
    let mut sa = h.eval(a);
    for &b in poly {
        let sb = h.eval(b);
        if (sa > 0.0 && sb < 0.0) || (sa < 0.0 && sb > 0.0) {
            let x = a + (b - a) * (sa / (sa - sb));
            inside.push(x);
            outside.push(x);
        }
        if sb >= 0.0 {
            inside.push(b);
        }
        if sb <= 0.0 {
            outside.push(b);
        }
        a = b;
        sa = sb;
    }
    if inside.len() < 3 {
        inside.clear();
    }
    if outside.len() < 3 {
        outside.clear();
    }
    (inside, outside)
}

/// The window in P's frame clipped to P's tangent half-space; empty when the window lies
/// below P's horizon.
pub(crate) fn window_tangent_clip(
    scene: &DirectScene,
    w: usize,
    frame: &ViewFrame,
    n: DVec3,
) -> Vec<DVec2> {
    clip_halfplane(
        &window_in_frame(scene, w, frame),
        HalfPlane::through_p(n, frame),
        true,
    )
}

/// Window `w`'s vertices in P's frame.
pub(crate) fn window_in_frame(scene: &DirectScene, w: usize, frame: &ViewFrame) -> Vec<DVec2> {
    scene
        .window_polygon(w)
        .iter()
        .map(|q| frame.to_frame(*q))
        .collect()
}

/// Splits a convex polygon of P's frame that reaches further than [`FAR_SPLIT`] from the
/// origin (P's foot) into the part inside the square |g|∞ ≤ R, R = √reach, and up to four
/// convex parts outside it; otherwise returns it whole.
///
/// Why: a vertex made by clipping an edge is known to a few units of roundoff of the
/// edge's endpoints' magnitudes, so a cut near the origin through an edge whose endpoints
/// are 1e9 away (P 1e-9 of the window's size from the glass) would be off by 1e-7 there,
/// the same order in the solid angle. After the split every vertex of the inner part is
/// within √2 R of the origin (errors ~u·R) and every vertex of the outer parts at least R
/// from it, where an error of u·reach is an angle of u·reach/R = u·R. f64 only: the GPU
/// flags such samples instead (`far_crossing` in shaders/direct.wgsl).
pub(crate) fn far_split(poly: Vec<DVec2>) -> Vec<Vec<DVec2>> {
    let reach = poly
        .iter()
        .map(|g| g.abs().max_element())
        .fold(0.0, f64::max);
    if reach <= FAR_SPLIT {
        return vec![poly];
    }
    let r = reach.sqrt();
    let square = [
        HalfPlane {
            a: -1.0,
            b: 0.0,
            c: r,
        },
        HalfPlane {
            a: 1.0,
            b: 0.0,
            c: r,
        },
        HalfPlane {
            a: 0.0,
            b: -1.0,
            c: r,
        },
        HalfPlane {
            a: 0.0,
            b: 1.0,
            c: r,
        },
    ];
    let mut out = Vec::with_capacity(5);
    let mut rest = poly;
    for h in square {
        let (inside, outside) = split_halfplane(&rest, h);
        if !outside.is_empty() {
            out.push(outside);
        }
        rest = inside;
        if rest.is_empty() {
            break;
        }
    }
    if !rest.is_empty() {
        out.push(rest);
    }
    out
}

/// What P sees of window `w` before any object: the window in P's frame, split far from
/// P's foot ([`far_split`]), clipped to P's tangent half-space, as pieces owned by the sky;
/// and the side planes of the pyramid over the visible window (for culling). None when
/// nothing of the window is above P's horizon.
pub fn visible_window(
    scene: &DirectScene,
    w: usize,
    frame: &ViewFrame,
    n: DVec3,
) -> Option<(Vec<Piece>, Vec<DVec3>)> {
    let visible = window_tangent_clip(scene, w, frame, n);
    if visible.is_empty() || area2(&visible) <= 0.0 {
        return None;
    }
    let pyramid = pyramid_planes(&visible, frame);
    let tangent = HalfPlane::through_p(n, frame);
    let pieces: Vec<Piece> = far_split(window_in_frame(scene, w, frame))
        .into_iter()
        .map(|part| clip_halfplane(&part, tangent, true))
        .filter(|part| !part.is_empty() && area2(part) > MIN_PIECE_AREA2)
        .map(|poly| Piece { poly, owner: None })
        .collect();
    (!pieces.is_empty()).then_some((pieces, pyramid))
}

/// The visual cone of solid `s` from P as half-planes in P's frame of a window; empty
/// when P sees none of its faces (P on or in it, or edge-on to a flat polygon).
pub fn silhouette_halfplanes(
    scene: &DirectScene,
    s: u32,
    frame: &ViewFrame,
    p: DVec3,
) -> Vec<HalfPlane> {
    let solid = &scene.solids[s as usize];
    let tol = FACE_TOL * (scene.scale + p.length());
    let planes =
        &scene.planes[solid.first_plane as usize..(solid.first_plane + solid.plane_count) as usize];
    // A face is seen from P when P is strictly in front of its plane; P on the plane
    // counts as not seen, and the silhouette plane through that face's edges is then the
    // face plane itself, which bounds the solid correctly.
    let dist = |f: u32| {
        let pl = &planes[f as usize];
        pl.normal.dot(p) - pl.offset
    };
    let sees = |f: u32| dist(f) > tol;
    let max_dist = (0..solid.plane_count)
        .map(dist)
        .fold(f64::NEG_INFINITY, f64::max);
    if max_dist <= tol {
        return tangent_cone_halfplanes(scene, s, frame, p, tol, max_dist);
    }
    let to_inner = solid.inner_point - p;
    let mut out = Vec::new();
    let edges =
        &scene.edges[solid.first_edge as usize..(solid.first_edge + solid.edge_count) as usize];
    for e in edges {
        if sees(e.face_left) == sees(e.face_right) {
            continue;
        }
        let ra = e.a - p;
        let mut normal = ra.cross(e.b - e.a);
        let len = normal.length();
        // P on the line through the edge: the edge projects to a point and bounds nothing.
        if len <= EDGE_LINE_TOL * ra.length() * (e.b - e.a).length() {
            continue;
        }
        if normal.dot(to_inner) < 0.0 {
            normal = -normal;
        }
        normal /= len;
        out.push(HalfPlane::through_p(normal, frame));
    }
    out
}

/// The cone of a solid seen from a point P on its surface (no face strictly in front of
/// P): its tangent cone, the intersection of the inner half-spaces of the faces whose
/// planes pass through P. On a face's interior that is the half-space behind the face,
/// which P's own horizon removes anyway; on an edge (a point on the floor at the foot of a
/// desk) it is the wedge the solid fills. Empty when P is strictly inside (`max_dist <
/// −tol`), or in the plane of a flat polygon (a zero-width wedge).
pub(crate) fn tangent_cone_halfplanes(
    scene: &DirectScene,
    s: u32,
    frame: &ViewFrame,
    p: DVec3,
    tol: f64,
    max_dist: f64,
) -> Vec<HalfPlane> {
    let solid = &scene.solids[s as usize];
    if solid.flat || max_dist < -tol {
        return Vec::new();
    }
    let planes =
        &scene.planes[solid.first_plane as usize..(solid.first_plane + solid.plane_count) as usize];
    planes
        .iter()
        .filter(|pl| pl.normal.dot(p) - pl.offset >= -tol)
        .map(|pl| HalfPlane::through_p(-pl.normal, frame))
        .collect()
}

/// The side planes of the pyramid from P over the visible window (normals through P,
/// pointing inwards; zero for an edge too short to have one): a solid wholly outside one of
/// them cannot be seen through it.
pub(crate) fn pyramid_planes(poly: &[DVec2], frame: &ViewFrame) -> Vec<DVec3> {
    let inside = frame.lift(poly_centroid(poly));
    let m = poly.len();
    (0..m)
        .map(|i| {
            let ra = frame.lift(poly[i]);
            let rb = frame.lift(poly[(i + 1) % m]);
            // An edge shorter than rounding (a repeated vertex) has no reliable plane: it
            // culls nothing.
            if (rb - ra).length() <= EDGE_LINE_TOL * ra.length() {
                return DVec3::ZERO;
            }
            let nrm = ra.cross(rb - ra);
            if nrm.dot(inside) < 0.0 {
                -nrm
            } else {
                nrm
            }
        })
        .collect()
}

/// True when solid `s`'s bounding box lies wholly outside one side plane of the pyramid:
/// the solid's projection misses the window, so the point does not need it.
pub fn outside_pyramid(scene: &DirectScene, s: u32, p: DVec3, pyramid: &[DVec3]) -> bool {
    let solid = &scene.solids[s as usize];
    let (lo, hi) = (solid.bbox_min - p, solid.bbox_max - p);
    pyramid.iter().any(|nrm| {
        // The box corner furthest along the normal.
        let far = DVec3::new(
            if nrm.x > 0.0 { hi.x } else { lo.x },
            if nrm.y > 0.0 { hi.y } else { lo.y },
            if nrm.z > 0.0 { hi.z } else { lo.z },
        );
        nrm.dot(far) < 0.0
    })
}

/// True when the polygon lies entirely on the outer side (h ≤ 0) of one of the half-planes,
/// i.e. it does not overlap their intersection.
pub(crate) fn misses_cone(poly: &[DVec2], hps: &[HalfPlane]) -> bool {
    hps.iter().any(|h| poly.iter().all(|q| h.eval(*q) <= 0.0))
}

/// Cuts the cone `hps` out of `piece`: the parts outside it (one per half-plane, those of
/// doubled area above `min_area2`) go to `out` with the piece's owner; returns the part
/// inside every half-plane (possibly empty).
pub(crate) fn carve(
    piece: Piece,
    hps: &[HalfPlane],
    min_area2: f64,
    out: &mut Vec<Piece>,
) -> Vec<DVec2> {
    let mut rest = piece.poly;
    for h in hps {
        let (inside, outside) = split_halfplane(&rest, *h);
        if area2(&outside) > min_area2 {
            out.push(Piece {
                poly: outside,
                owner: piece.owner,
            });
        }
        rest = inside;
        if rest.is_empty() {
            break;
        }
    }
    rest
}

/// Cuts the cone `hps` (an interior object, luminance 0) out of every piece.
pub fn subtract_convex(pieces: Vec<Piece>, hps: &[HalfPlane], min_area2: f64) -> Vec<Piece> {
    let mut out = Vec::with_capacity(pieces.len());
    for piece in pieces {
        if misses_cone(&piece.poly, hps) {
            out.push(piece);
            continue;
        }
        // What is left inside the cone is hidden by the object.
        carve(piece, hps, min_area2, &mut out);
    }
    out
}

/// Distance (in units of |d|) along the ray P + t·d to where it enters solid `s`;
/// infinite when it misses.
pub(crate) fn entry_depth(scene: &DirectScene, s: u32, p: DVec3, d: DVec3) -> f64 {
    let solid = &scene.solids[s as usize];
    let planes =
        &scene.planes[solid.first_plane as usize..(solid.first_plane + solid.plane_count) as usize];
    if solid.flat {
        let pl = &planes[0];
        let denom = pl.normal.dot(d);
        let t = (pl.offset - pl.normal.dot(p)) / denom;
        return if denom != 0.0 && t > 0.0 {
            t
        } else {
            f64::INFINITY
        };
    }
    let mut t_in = 0.0f64;
    let mut t_out = f64::INFINITY;
    for pl in planes {
        let denom = pl.normal.dot(d);
        let dist = pl.offset - pl.normal.dot(p);
        if denom < 0.0 {
            t_in = t_in.max(dist / denom);
        } else if denom > 0.0 {
            t_out = t_out.min(dist / denom);
        }
    }
    if t_in <= t_out {
        t_in
    } else {
        f64::INFINITY
    }
}

/// Mean of the vertices (a point strictly inside a non-degenerate convex polygon).
pub(crate) fn poly_centroid(poly: &[DVec2]) -> DVec2 {
    poly.iter().copied().sum::<DVec2>() / poly.len() as f64
}

/// Overlays exterior solid `j` (cone `hps`) on the pieces: where it covers a piece and is
/// nearer than the piece's current owner, it takes that part over.
#[allow(clippy::too_many_arguments)]
pub fn overlay_exterior(
    scene: &DirectScene,
    pieces: Vec<Piece>,
    hps: &[HalfPlane],
    j: u32,
    frame: &ViewFrame,
    p: DVec3,
    min_area2: f64,
) -> Vec<Piece> {
    let mut out = Vec::with_capacity(pieces.len());
    for piece in pieces {
        if misses_cone(&piece.poly, hps) {
            out.push(piece);
            continue;
        }
        let mut inside = piece.poly.clone();
        for h in hps {
            inside = clip_halfplane(&inside, *h, true);
            if inside.is_empty() {
                break;
            }
        }
        if area2(&inside) <= min_area2 {
            out.push(piece);
            continue;
        }
        let d = frame.lift(poly_centroid(&inside));
        let nearer = match piece.owner {
            None => true,
            Some(k) => entry_depth(scene, j, p, d) < entry_depth(scene, k, p, d),
        };
        if !nearer {
            out.push(piece);
            continue;
        }
        let rest = carve(piece, hps, min_area2, &mut out);
        if area2(&rest) > min_area2 {
            out.push(Piece {
                poly: rest,
                owner: Some(j),
            });
        }
    }
    out
}

/// The angle of the vector (x, y), y ≥ 0, in [0, π] (atan2; the WGSL mirror computes it
/// itself because drivers' atan2 may be thousands of ULP off).
pub(crate) fn edge_angle(y: f64, x: f64) -> f64 {
    y.atan2(x)
}

/// Lambert's boundary integral: the configuration factor from P (normal `n`) of a polygon
/// in P's frame of a window, C = 1/(2π) Σ β_l cos δ_l (the appendix of the seed paper).
pub(crate) fn configuration_factor(poly: &[DVec2], frame: &ViewFrame, n: DVec3) -> f64 {
    let m = poly.len();
    let mut sum = 0.0;
    for i in 0..m {
        let qa = poly[i];
        let qb = poly[(i + 1) % m];
        let ra = frame.lift(qa);
        // The edge vector from the 2-D difference: no cancellation between two long vectors.
        let edge = frame.lift_edge(qb - qa);
        let rb = ra + edge;
        let c = ra.cross(edge);
        let cl = c.length();
        if cl == 0.0 {
            continue;
        }
        let beta = edge_angle(cl, ra.dot(rb));
        sum += beta * n.dot(c) / cl;
    }
    // Pieces run anticlockwise seen from the room, so the edge normals point back at P.
    -sum / (2.0 * PI)
}

/// The sky half-plane in P's frame of a window: window-plane points above P's horizontal
/// plane.
pub fn horizon_halfplane(frame: &ViewFrame) -> HalfPlane {
    HalfPlane::through_p(DVec3::Z, frame)
}

/// The solid angle of a spherical polygon given by unit directions in positive
/// orientation (anticlockwise seen from outside the sphere), by a triangle fan of
/// 2·atan2(a·(b×c), 1 + a·b + b·c + c·a) (Van Oosterom & Strackee).
pub(crate) fn solid_angle(dirs: &[DVec3]) -> f64 {
    let a = dirs[0];
    let mut omega = 0.0;
    for k in 1..dirs.len() - 1 {
        let b = dirs[k];
        let c = dirs[k + 1];
        omega += 2.0
            * a.dot(b.cross(c))
                .atan2(1.0 + a.dot(b) + b.dot(c) + c.dot(a));
    }
    omega
}

/// The second moment M2(w) = ∫ (w·u)² dω over a spherical polygon (unit directions,
/// positive orientation) with solid angle `omega` (Arvo 1995, irradiance tensors):
/// ⅓ [Ω|w|² + Σ_i (w·n_i)((w·u_i) sin Θ_i + (w·t_i)(1 − cos Θ_i))].
pub(crate) fn second_moment(dirs: &[DVec3], omega: f64, w: DVec3) -> f64 {
    let m = dirs.len();
    let mut s = omega * w.length_squared();
    for i in 0..m {
        let a = dirs[i];
        let b = dirs[(i + 1) % m];
        let cr = a.cross(b);
        let sin_t = cr.length();
        if sin_t == 0.0 {
            continue;
        }
        let cos_t = a.dot(b);
        // 1 − cos Θ without cancellation at small angles.
        let one_minus_cos = if cos_t > 0.0 {
            sin_t * sin_t / (1.0 + cos_t)
        } else {
            1.0 - cos_t
        };
        let ni = cr / sin_t;
        let ti = ni.cross(a);
        s += w.dot(ni) * (w.dot(a) * sin_t + w.dot(ti) * one_minus_cos);
    }
    s / 3.0
}

/// ∫ (n·u)(z·u) dω over a polygon on window `w`'s plane seen from P: the first moment
/// about the zenith that the CIE overcast sky adds to Lambert's integral,
/// ¼ [M2(n + z) − M2(n − z)].
pub(crate) fn zenith_moment(poly: &[DVec2], frame: &ViewFrame, n: DVec3) -> f64 {
    // Pieces run anticlockwise seen from P; the moment formulas want the opposite.
    let dirs: Vec<DVec3> = poly
        .iter()
        .rev()
        .map(|q| frame.lift(*q).normalize())
        .collect();
    let omega = solid_angle(&dirs);
    0.25 * (second_moment(&dirs, omega, n + DVec3::Z) - second_moment(&dirs, omega, n - DVec3::Z))
}

/// The sky's part of a piece above the horizon, per unit sky luminance and divided by π:
/// C for the uniform sky; (C + 2/π ∫(n·u)(z·u)dω)/3 for the CIE overcast sky,
/// L(θ) = Lz (1 + 2 sin θ)/3 with sin θ = z·u.
pub(crate) fn sky_factor(poly: &[DVec2], frame: &ViewFrame, n: DVec3, model: SkyModel) -> f64 {
    let c = configuration_factor(poly, frame, n);
    match model {
        SkyModel::Uniform => c,
        SkyModel::CieOvercast => (c + 2.0 / PI * zenith_moment(poly, frame, n)) / 3.0,
    }
}

/// Splits a piece that shows no exterior object into its sky part (above the horizon) and
/// ground part; returns (sky factor (see [`sky_factor`]), C_ground). The ground part is
/// skipped without ground.
pub(crate) fn horizon_split(
    poly: &[DVec2],
    frame: &ViewFrame,
    n: DVec3,
    with_ground: bool,
    model: SkyModel,
) -> (f64, f64) {
    let h = horizon_halfplane(frame);
    let above = poly.iter().all(|q| h.eval(*q) >= 0.0);
    if above {
        return (sky_factor(poly, frame, n, model), 0.0);
    }
    let sky = clip_halfplane(poly, h, true);
    let s_sky = if sky.is_empty() {
        0.0
    } else {
        sky_factor(&sky, frame, n, model)
    };
    let c_ground = if with_ground {
        let ground = clip_halfplane(poly, h, false);
        if ground.is_empty() {
            0.0
        } else {
            configuration_factor(&ground, frame, n)
        }
    } else {
        0.0
    };
    (s_sky, c_ground)
}

/// Exact direct illuminance at P with normal `n` from all windows, with the given
/// interior occluders and exterior solids (indices into `scene.solids`).
pub fn evaluate_sample(
    scene: &DirectScene,
    p: DVec3,
    n: DVec3,
    occluders: &[u32],
    exteriors: &[u32],
) -> Breakdown {
    // Any magnitude is a direction (a normal of 1e300 too); a zero normal gives NaN, loudly.
    let n = crate::geometry::unit_direction(n).unwrap_or(DVec3::NAN);
    let mut total = Breakdown::default();
    for w in 0..scene.windows.len() {
        total += evaluate_window(scene, w, p, n, occluders, exteriors);
    }
    total
}

/// The contribution of one window.
pub fn evaluate_window(
    scene: &DirectScene,
    w: usize,
    p: DVec3,
    n: DVec3,
    occluders: &[u32],
    exteriors: &[u32],
) -> Breakdown {
    let win = &scene.windows[w];
    let Some((pieces, frame)) = window_pieces(scene, w, p, n, occluders, exteriors) else {
        return Breakdown::default();
    };
    let with_ground = scene.ground_luminance > 0.0;
    let mut out = Breakdown::default();
    for piece in &pieces {
        match piece.owner {
            Some(j) => {
                out.exterior +=
                    scene.luminance_seen(j, p) * configuration_factor(&piece.poly, &frame, n)
            }
            None => {
                let (c_sky, c_ground) =
                    horizon_split(&piece.poly, &frame, n, with_ground, scene.sky.model);
                out.sky += scene.sky.luminance * c_sky;
                out.ground += scene.ground_luminance * c_ground;
            }
        }
    }
    // Every part is an integral of a non-negative luminance: a negative sum is rounding
    // (at most a few units of roundoff of the edge terms), never light.
    let k = PI * win.transmittance;
    Breakdown {
        sky: (k * out.sky).max(0.0),
        ground: (k * out.ground).max(0.0),
        exterior: (k * out.exterior).max(0.0),
    }
}

/// For each exterior solid seen from P through the windows: π τ C, the illuminance at P
/// (normal `n`) that the solid would give if the side P sees had luminance 1, summed over
/// the windows, appended to `out` as (solid, value) in window and piece order (a solid
/// seen through two windows or in two pieces appears more than once). The pieces are
/// those of [`evaluate_window`], so Σ L_j · value over the list is its `exterior` part.
/// CPU only: the interreflection's coupling to reflectance exteriors
/// (`crate::radiosity::outside`).
pub fn exterior_shares(
    scene: &DirectScene,
    p: DVec3,
    n: DVec3,
    occluders: &[u32],
    exteriors: &[u32],
    out: &mut Vec<(u32, f64)>,
) {
    let n = crate::geometry::unit_direction(n).unwrap_or(DVec3::NAN);
    for w in 0..scene.windows.len() {
        let Some((pieces, frame)) = window_pieces(scene, w, p, n, occluders, exteriors) else {
            continue;
        };
        let k = PI * scene.windows[w].transmittance;
        for piece in &pieces {
            if let Some(j) = piece.owner {
                let c = configuration_factor(&piece.poly, &frame, n);
                if c > 0.0 {
                    out.push((j, k * c));
                }
            }
        }
    }
}

/// The visible part of window `w` from P cut into pieces, each owned by the nearest
/// exterior solid seen through it (or by sky and ground), and P's frame of the window;
/// `None` when nothing of the window is seen.
fn window_pieces(
    scene: &DirectScene,
    w: usize,
    p: DVec3,
    n: DVec3,
    occluders: &[u32],
    exteriors: &[u32],
) -> Option<(Vec<Piece>, ViewFrame)> {
    let frame = window_frame(scene, w, p)?;
    let (mut pieces, pyramid) = visible_window(scene, w, &frame, n)?;
    // The visual cone of solid k, or None when it cannot meet the visible window.
    let cone = |k: u32| {
        let hps = (!outside_pyramid(scene, k, p, &pyramid))
            .then(|| silhouette_halfplanes(scene, k, &frame, p))?;
        (!hps.is_empty()).then_some(hps)
    };
    for &k in occluders {
        if !scene.hides(k, w) {
            continue;
        }
        let Some(hps) = cone(k) else { continue };
        pieces = subtract_convex(pieces, &hps, MIN_PIECE_AREA2);
        if pieces.is_empty() {
            return None;
        }
    }
    for &j in exteriors {
        if !scene.hides(j, w) {
            continue;
        }
        let Some(hps) = cone(j) else { continue };
        pieces = overlay_exterior(scene, pieces, &hps, j, &frame, p, MIN_PIECE_AREA2);
    }
    Some((pieces, frame))
}

/// Direct illuminance at P with every interior and exterior object considered.
pub fn direct_illuminance(scene: &DirectScene, p: DVec3, n: DVec3) -> Breakdown {
    evaluate_sample(scene, p, n, &scene.all_interior(), &scene.all_exterior())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The upper hemisphere as four spherical triangles (zenith and two horizon points).
    fn quarter_triangles(azimuths: &[(f64, f64)]) -> Vec<Vec<DVec3>> {
        azimuths
            .iter()
            .map(|(a0, a1)| {
                vec![
                    DVec3::Z,
                    DVec3::new(a0.cos(), a0.sin(), 0.0),
                    DVec3::new(a1.cos(), a1.sin(), 0.0),
                ]
            })
            .collect()
    }

    /// CIE sky integral ∫ (n·u)(1 + 2 z·u)/3 dω over spherical triangles (positive orientation).
    fn cie_integral(tris: &[Vec<DVec3>], n: DVec3) -> f64 {
        let mut e = 0.0;
        for t in tris {
            let omega = solid_angle(t);
            // Lambert: ∫ (n·u) dω = ½ Σ Θ_i (n·n_i).
            let mut lambert = 0.0;
            for i in 0..3 {
                let a = t[i];
                let b = t[(i + 1) % 3];
                let cr = a.cross(b);
                lambert += 0.5 * cr.length().atan2(a.dot(b)) * n.dot(cr.normalize());
            }
            let z = 0.25
                * (second_moment(t, omega, n + DVec3::Z) - second_moment(t, omega, n - DVec3::Z));
            e += (lambert + 2.0 * z) / 3.0;
        }
        e
    }

    #[test]
    fn unobstructed_horizontal_cie_is_seven_ninths_pi() {
        use std::f64::consts::FRAC_PI_2 as Q;
        let tris = quarter_triangles(&[
            (0.0, Q),
            (Q, 2.0 * Q),
            (2.0 * Q, 3.0 * Q),
            (3.0 * Q, 4.0 * Q),
        ]);
        let e = cie_integral(&tris, DVec3::Z);
        assert!((e - 7.0 * PI / 9.0).abs() < 1e-12, "{e}");
        let omega: f64 = tris.iter().map(|t| solid_angle(t)).sum();
        assert!((omega - 2.0 * PI).abs() < 1e-12);
    }

    #[test]
    fn vertical_unobstructed_cie_ratio() {
        use std::f64::consts::FRAC_PI_2 as Q;
        // Facing +x: the sky quarter-sphere from azimuth -90° to +90°.
        let tris = quarter_triangles(&[(-Q, 0.0), (0.0, Q)]);
        let ratio = cie_integral(&tris, DVec3::X) / (7.0 * PI / 9.0);
        let expected = (PI / 6.0 + 4.0 / 9.0) / (7.0 * PI / 9.0);
        assert!((ratio - expected).abs() < 1e-12, "{ratio}");
        assert!((ratio - 0.3961).abs() < 1e-4);
    }

    #[test]
    fn second_moment_matches_quadrature_on_a_triangle() {
        let t = vec![
            DVec3::new(0.3, 0.1, 1.0).normalize(),
            DVec3::new(1.0, 0.4, 0.6).normalize(),
            DVec3::new(0.2, 1.0, 0.5).normalize(),
        ];
        let omega = solid_angle(&t);
        assert!(omega > 0.0);
        let w = DVec3::new(0.3, -0.5, 0.8);
        // Quadrature over the triangle by barycentric subdivision of its gnomonic image.
        let k = 600;
        let mut q = 0.0;
        let (a, b, c) = (t[0], t[1], t[2]);
        for i in 0..k {
            for j in 0..k - i {
                for up in [true, false] {
                    if !up && j == k - i - 1 {
                        continue;
                    }
                    let f = |ii: f64, jj: f64| {
                        a + (b - a) * (ii / k as f64) + (c - a) * (jj / k as f64)
                    };
                    let (p0, p1, p2) = if up {
                        (
                            f(i as f64, j as f64),
                            f(i as f64 + 1.0, j as f64),
                            f(i as f64, j as f64 + 1.0),
                        )
                    } else {
                        (
                            f(i as f64 + 1.0, j as f64),
                            f(i as f64 + 1.0, j as f64 + 1.0),
                            f(i as f64, j as f64 + 1.0),
                        )
                    };
                    let tri = [p0.normalize(), p1.normalize(), p2.normalize()];
                    let dom = solid_angle(&tri);
                    let u = (p0 + p1 + p2).normalize();
                    q += w.dot(u).powi(2) * dom;
                }
            }
        }
        let exact = second_moment(&t, omega, w);
        assert!(
            (q - exact).abs() < 1e-6 * exact.abs(),
            "quadrature {q} exact {exact}"
        );
    }
}
