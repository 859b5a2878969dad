//! The evaluation steps, one function each, mirrored by `shaders/direct.wgsl`.

use super::pack::{DirectScene, PackedWindow};
use glam::{DVec2, DVec3};
use std::f64::consts::PI;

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
    /// half-space through P on the window plane.
    pub fn through_p(normal: DVec3, win: &PackedWindow, o_minus_p: DVec3) -> Self {
        HalfPlane { a: normal.dot(win.e1), b: normal.dot(win.e2), c: normal.dot(o_minus_p) }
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

impl Breakdown {
    /// Total direct illuminance.
    pub fn total(&self) -> f64 {
        self.sky + self.ground + self.exterior
    }
}

/// Twice the signed area of a polygon (positive anticlockwise).
pub fn area2(poly: &[DVec2]) -> f64 {
    let n = poly.len();
    let mut s = 0.0;
    for i in 0..n {
        let a = poly[i];
        let b = poly[(i + 1) % n];
        s += a.perp_dot(b);
    }
    s
}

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

/// The window clipped to P's tangent half-space, in (u, v); empty when P is not on the
/// room side of the window plane or the window lies below P's horizon.
pub fn window_tangent_clip(scene: &DirectScene, w: usize, p: DVec3, n: DVec3) -> Vec<DVec2> {
    let win = &scene.windows[w];
    let tol = 1e-12 * (scene.scale + p.length());
    if win.height(p) <= tol {
        return Vec::new();
    }
    let tangent = HalfPlane::through_p(n, win, win.origin - p);
    clip_halfplane(scene.window_polygon(w), tangent, true)
}

/// The visual cone of solid `s` from P as half-planes in window `w`'s (u, v) frame;
/// empty when P sees none of its faces (P on or in it, or edge-on to a flat polygon).
pub fn silhouette_halfplanes(scene: &DirectScene, s: u32, w: usize, p: DVec3) -> Vec<HalfPlane> {
    let solid = &scene.solids[s as usize];
    let win = &scene.windows[w];
    let o_minus_p = win.origin - p;
    let tol = 1e-10 * (scene.scale + p.length());
    let planes = &scene.planes[solid.first_plane as usize..(solid.first_plane + solid.plane_count) as usize];
    // A face is seen from P when P is strictly in front of its plane; P on the plane
    // counts as not seen, and the silhouette plane through that face's edges is then the
    // face plane itself, which bounds the solid correctly.
    let sees = |f: u32| {
        let pl = &planes[f as usize];
        pl.normal.dot(p) - pl.offset > tol
    };
    if !(0..solid.plane_count).any(sees) {
        return Vec::new();
    }
    let to_inner = solid.inner_point - p;
    let mut out = Vec::new();
    let edges = &scene.edges[solid.first_edge as usize..(solid.first_edge + solid.edge_count) as usize];
    for e in edges {
        if sees(e.face_left) == sees(e.face_right) {
            continue;
        }
        let ra = e.a - p;
        let mut normal = ra.cross(e.b - e.a);
        let len = normal.length();
        // P on the line through the edge: the edge projects to a point and bounds nothing.
        if len <= 1e-14 * ra.length() * (e.b - e.a).length() {
            continue;
        }
        if normal.dot(to_inner) < 0.0 {
            normal = -normal;
        }
        normal /= len;
        out.push(HalfPlane::through_p(normal, win, o_minus_p));
    }
    out
}

/// True when the polygon lies entirely on the outer side (h ≤ 0) of one of the half-planes,
/// i.e. it does not overlap their intersection.
pub fn misses_cone(poly: &[DVec2], hps: &[HalfPlane]) -> bool {
    hps.iter().any(|h| poly.iter().all(|q| h.eval(*q) <= 0.0))
}

/// Cuts the cone `hps` (an interior object, luminance 0) out of every piece.
pub fn subtract_convex(pieces: Vec<Piece>, hps: &[HalfPlane], min_area2: f64) -> Vec<Piece> {
    let mut out = Vec::with_capacity(pieces.len());
    for piece in pieces {
        if misses_cone(&piece.poly, hps) {
            out.push(piece);
            continue;
        }
        let mut rest = piece.poly;
        for h in hps {
            let outside = clip_halfplane(&rest, *h, false);
            if area2(&outside) > min_area2 {
                out.push(Piece { poly: outside, owner: piece.owner });
            }
            rest = clip_halfplane(&rest, *h, true);
            if rest.is_empty() {
                break;
            }
        }
        // What is left of `rest` is hidden by the object.
    }
    out
}

/// Distance (in units of |d|) along the ray P + t·d to where it enters solid `s`;
/// infinite when it misses.
pub fn entry_depth(scene: &DirectScene, s: u32, p: DVec3, d: DVec3) -> f64 {
    let solid = &scene.solids[s as usize];
    let planes = &scene.planes[solid.first_plane as usize..(solid.first_plane + solid.plane_count) as usize];
    if solid.flat {
        let pl = &planes[0];
        let denom = pl.normal.dot(d);
        let t = (pl.offset - pl.normal.dot(p)) / denom;
        return if denom != 0.0 && t > 0.0 { t } else { f64::INFINITY };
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
pub fn poly_centroid(poly: &[DVec2]) -> DVec2 {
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
    w: usize,
    p: DVec3,
    min_area2: f64,
) -> Vec<Piece> {
    let win = &scene.windows[w];
    let o_minus_p = win.origin - p;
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
        let d = win.lift(poly_centroid(&inside), o_minus_p);
        let nearer = match piece.owner {
            None => true,
            Some(k) => entry_depth(scene, j, p, d) < entry_depth(scene, k, p, d),
        };
        if !nearer {
            out.push(piece);
            continue;
        }
        let mut rest = piece.poly;
        for h in hps {
            let outside = clip_halfplane(&rest, *h, false);
            if area2(&outside) > min_area2 {
                out.push(Piece { poly: outside, owner: piece.owner });
            }
            rest = clip_halfplane(&rest, *h, true);
            if rest.is_empty() {
                break;
            }
        }
        if area2(&rest) > min_area2 {
            out.push(Piece { poly: rest, owner: Some(j) });
        }
    }
    out
}

/// The angle of the vector (x, y), y ≥ 0, in [0, π] (atan2; the WGSL mirror computes it
/// itself because drivers' atan2 may be thousands of ULP off).
pub fn edge_angle(y: f64, x: f64) -> f64 {
    y.atan2(x)
}

/// Lambert's boundary integral: the configuration factor from P (normal `n`) of a polygon
/// on window `w`'s plane, C = 1/(2π) Σ β_l cos δ_l (the appendix of the seed paper).
pub fn configuration_factor(poly: &[DVec2], win: &PackedWindow, o_minus_p: DVec3, n: DVec3) -> f64 {
    let m = poly.len();
    let mut sum = 0.0;
    for i in 0..m {
        let qa = poly[i];
        let qb = poly[(i + 1) % m];
        let ra = win.lift(qa, o_minus_p);
        // The edge vector from the 2-D difference: no cancellation between two long vectors.
        let edge = win.e1 * (qb.x - qa.x) + win.e2 * (qb.y - qa.y);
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

/// The sky half-plane of window `w` for P: window-plane points above P's horizontal plane.
pub fn horizon_halfplane(win: &PackedWindow, o_minus_p: DVec3) -> HalfPlane {
    HalfPlane::through_p(DVec3::Z, win, o_minus_p)
}

/// Splits a piece that shows no exterior object into its sky part (above the horizon) and
/// ground part; returns (C_sky, C_ground). The ground part is skipped without ground.
pub fn horizon_split(
    poly: &[DVec2],
    win: &PackedWindow,
    o_minus_p: DVec3,
    n: DVec3,
    with_ground: bool,
) -> (f64, f64) {
    let h = horizon_halfplane(win, o_minus_p);
    let above = h.eval(poly[0]) >= 0.0 && poly.iter().all(|q| h.eval(*q) >= 0.0);
    if above {
        return (configuration_factor(poly, win, o_minus_p, n), 0.0);
    }
    let sky = clip_halfplane(poly, h, true);
    let c_sky = if sky.is_empty() { 0.0 } else { configuration_factor(&sky, win, o_minus_p, n) };
    let c_ground = if with_ground {
        let ground = clip_halfplane(poly, h, false);
        if ground.is_empty() {
            0.0
        } else {
            configuration_factor(&ground, win, o_minus_p, n)
        }
    } else {
        0.0
    };
    (c_sky, c_ground)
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
    let n = n.normalize();
    let mut total = Breakdown::default();
    for w in 0..scene.windows.len() {
        let b = evaluate_window(scene, w, p, n, occluders, exteriors);
        total.sky += b.sky;
        total.ground += b.ground;
        total.exterior += b.exterior;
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
    let visible = window_tangent_clip(scene, w, p, n);
    let a2 = area2(&visible);
    if visible.is_empty() || a2 <= 0.0 {
        return Breakdown::default();
    }
    let min_area2 = 1e-14 * a2;
    let mut pieces = vec![Piece { poly: visible, owner: None }];
    for &k in occluders {
        let hps = silhouette_halfplanes(scene, k, w, p);
        if hps.is_empty() {
            continue;
        }
        pieces = subtract_convex(pieces, &hps, min_area2);
        if pieces.is_empty() {
            return Breakdown::default();
        }
    }
    for &j in exteriors {
        let hps = silhouette_halfplanes(scene, j, w, p);
        if hps.is_empty() {
            continue;
        }
        pieces = overlay_exterior(scene, pieces, &hps, j, w, p, min_area2);
    }
    let o_minus_p = win.origin - p;
    let with_ground = scene.ground_luminance > 0.0;
    let mut out = Breakdown::default();
    for piece in &pieces {
        match piece.owner {
            Some(j) => {
                out.exterior += scene.solids[j as usize].luminance
                    * configuration_factor(&piece.poly, win, o_minus_p, n)
            }
            None => {
                let (c_sky, c_ground) = horizon_split(&piece.poly, win, o_minus_p, n, with_ground);
                out.sky += scene.sky_luminance * c_sky;
                out.ground += scene.ground_luminance * c_ground;
            }
        }
    }
    let k = PI * win.transmittance;
    Breakdown { sky: k * out.sky, ground: k * out.ground, exterior: k * out.exterior }
}

/// Direct illuminance at P with every interior and exterior object considered.
pub fn direct_illuminance(scene: &DirectScene, p: DVec3, n: DVec3) -> Breakdown {
    evaluate_sample(scene, p, n, &scene.all_interior(), &scene.all_exterior())
}
