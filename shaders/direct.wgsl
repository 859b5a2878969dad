// Exact direct sky light at sample points: E = pi * sum L_i C_i over the visible convex
// pieces of each window. Each function mirrors the Rust function of the same name in
// src/direct/kernel.rs (the f64 reference); see the module documentation there for the
// construction. Prepended at load time: common.wgsl.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> windows: array<Window>;
@group(0) @binding(2) var<storage, read> window_uv: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> solids: array<Solid>;
@group(0) @binding(4) var<storage, read> planes: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read> edges: array<Edge>;
@group(0) @binding(6) var<storage, read> samples: array<Sample>;
@group(0) @binding(7) var<storage, read> lists: array<List>;
@group(0) @binding(8) var<storage, read> list_items: array<u32>;
// Per sample: x sky, y ground, z exterior (lux), w status (0 ok, else the FLAG_* reason
// the f64 fallback must recompute it for).
@group(0) @binding(9) var<storage, read_write> results: array<vec4<f32>>;

// Fixed per-invocation capacities; a sample that exceeds one is flagged and recomputed on
// the CPU (never silently wrong).
const MAX_V: u32 = 12u;          // vertices per convex piece
const MAX_PIECES: u32 = 64u;     // convex pieces per window
const POOL: u32 = 256u;          // vertices of all pieces of a window together
const MAX_HP: u32 = 16u;         // silhouette half-planes per solid
const PI: f32 = 3.14159265358979;

// The construction's tolerances: the f32 twins of the constants of the same names in
// src/direct/kernel.rs (docs/numerics.md, "Tolerances"). Positions are in units of the
// scene's scale (gpu::pack), areas in P's unit-distance frame.
const PLANE_TOL: f32 = 4.8e-7;       // P on a window's plane: |h| <= PLANE_TOL (|P| + |O| + scale);
                                     // also the rounding band of P on a solid's surface and of equal depths
const FACE_TOL: f32 = 1e-5;          // P on a solid's face plane: distance <= FACE_TOL (scale + |P|)
const EDGE_LINE_TOL: f32 = 1e-6;     // P on an edge's line (relative)
const MIN_PIECE_AREA2: f32 = 1e-12;  // pieces with a smaller doubled frame area are dropped

// The accuracy contract a sample must meet or be flagged (docs/numerics.md): relative
// REL_TOL where E > ABS_TOL E_h, else ABS_TOL E_h absolute.
const REL_TOL: f32 = 1e-4;
const ABS_TOL: f32 = 1e-7;
// The per-sample error estimate (GPU only: it estimates f32 rounding, which the f64 path
// does not have; docs/numerics.md, "The error model"). U is f32's unit roundoff; K_POS the
// roundings of a position or a direction built from positions, each counted at the sum of
// the magnitudes involved; K_ARITH those of one edge term, relative to its angle; a clipped
// vertex made from endpoints more than FAR_RATIO times farther from P's foot than itself
// carries their rounding.
const U: f32 = 5.9604645e-8;
const K_POS: f32 = 1.0;
const K_ARITH: f32 = 4.0;
const FAR_RATIO: f32 = 16.0;

alias Poly = array<vec2<f32>, 12>;

// The pieces' vertices live in one pool (piece i: pool[piece_first[i] ..][.. piece_n[i]]),
// so that capacity goes where the vertices are: private memory is zeroed at every
// invocation, and a fixed 12 vertices per piece would triple what is zeroed.
var<private> pool: array<vec2<f32>, 256>;
var<private> pool_used: u32;
var<private> piece_first: array<u32, 64>;
var<private> piece_n: array<u32, 64>;
var<private> piece_owner: array<i32, 64>;
var<private> piece_count: u32;
var<private> hp: array<vec3<f32>, 16>;
var<private> hp_eps: array<f32, 16>;   // angular uncertainty of each half-plane's plane
var<private> hp_count: u32;
var<private> poly_a: Poly;
var<private> poly_b: Poly;
var<private> poly_c: Poly;
var<private> overflow: bool;
// Why the sample was flagged (the first reason; 0: not flagged). Keep in sync with the
// FLAG_* constants of src/gpu/pack.rs.
var<private> flag: u32;
const FLAG_CAPACITY: u32 = 1u;   // a fixed capacity (vertices, pieces, half-planes) overflowed
const FLAG_BUDGET: u32 = 2u;     // the per-sample loop budget (CPU adapters) ran out
const FLAG_PLANE: u32 = 3u;      // P within rounding of a window's plane, over the window
const FLAG_SURFACE: u32 = 4u;    // P near a solid's surface but not on it within rounding
const FLAG_DEPTH: u32 = 5u;      // two exterior objects at equal depth within rounding
const FLAG_ESTIMATE: u32 = 6u;   // the error estimate exceeds the accuracy contract

fn raise(reason: u32) {
    if (!overflow) { flag = reason; }
    overflow = true;
}
// Loop iterations this invocation has spent. lavapipe (llvmpipe) leaves every loop of a
// SIMD group of 8 invocations after 65535 iterations in all, silently; past the budget
// the sample is flagged and stops, so that neither it nor its neighbours are truncated.
// The budget is `params.work_budget`: 4096 on CPU adapters (8 lanes × 4096 and the
// uncounted short loops stay below 65535), unlimited on real GPUs.
var<private> work: u32;

// P's unit-distance frame of the current window (see window_frame): a window-plane point
// with frame coordinates g is seen from P in direction lift(g) = e1 g.x + e2 g.y - nw.
var<private> fr_e1: vec3<f32>;
var<private> fr_e2: vec3<f32>;
var<private> fr_nw: vec3<f32>;
var<private> fr_foot: vec2<f32>;
var<private> fr_h: f32;
// The error estimate of this sample (lux), and what feeds it for the current window: the
// uncertainty of P's position (scene units) and the crossing points of the last split
// (cut_n of them, the first two kept).
var<private> err: f32;                // sum of squares of the contributions (add_error)
var<private> s_normal: vec3<f32>;     // the sample's unit normal
var<private> pos_eps: f32;
var<private> cut_n: u32;
var<private> far_possible: bool;      // the window reaches FAR_RATIO frame units from the foot
var<private> cut_a: vec2<f32>;
var<private> cut_b: vec2<f32>;

fn hp_eval(h: vec3<f32>, q: vec2<f32>) -> f32 {
    return h.x * q.x + h.y * q.y + h.z;
}

// HalfPlane::through_p: the trace in P's frame of the half-space normal.(x - P) >= 0
// (directions only: no position enters).
fn through_p(normal: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(normal, fr_e1), dot(normal, fr_e2), -dot(normal, fr_nw));
}

// ViewFrame::lift: the direction from P of frame point g.
fn lift(g: vec2<f32>) -> vec3<f32> {
    return fr_e1 * g.x + fr_e2 * g.y - fr_nw;
}

// ViewFrame::lift_edge: the direction of a frame-coordinate difference.
fn lift_edge(dg: vec2<f32>) -> vec3<f32> {
    return fr_e1 * dg.x + fr_e2 * dg.y;
}

// GPU only: a vertex made on edge (a, b) at x is known to a few roundings of |a|, |b|;
// made far from them (P near the glass, the window's far vertices a million frame units
// away) that is an angle of that over |x|, which the estimate must carry.
fn far_crossing(a: vec2<f32>, b: vec2<f32>, x: vec2<f32>) {
    if (!far_possible) { return; }
    let far2 = max(dot(a, a), dot(b, b));
    let near2 = 1.0 + dot(x, x);
    if (far2 > FAR_RATIO * FAR_RATIO * near2) {
        // An angle of that over |x| at the vertex, sweeping about a radian of boundary.
        add_error(max_luminance() * K_POS * U * sqrt(far2 / near2));
    }
}

// GPU only: adds one independent contribution to the error estimate. Each is the effect of
// a few roundings of unknown sign, so they add in quadrature (`err` holds the sum of
// squares); a single ill-conditioned one still dominates.
fn add_error(e: f32) {
    err += e * e;
}

// GPU only: the angle between the directions of the last split's two crossing points (the
// length of the cut), 0 when it had fewer than two.
fn cut_angle() -> f32 {
    if (cut_n < 2u) { return 0.0; }
    let a = lift(cut_a);
    let b = lift(cut_b);
    return edge_angle(length(cross(a, b)), dot(a, b));
}

fn area2(poly: ptr<private, Poly>, n: u32) -> f32 {
    var s = 0.0;
    for (var i = 0u; i < n; i++) { work++;
        let a = (*poly)[i];
        let b = (*poly)[(i + 1u) % n];
        s += a.x * b.y - a.y * b.x;
    }
    return s;
}

// Sutherland-Hodgman clip of src to h >= 0 (sign 1) or h <= 0 (sign -1) into dst;
// returns the vertex count (0 when fewer than 3 remain).
fn clip_halfplane(src: ptr<private, Poly>, n: u32, h: vec3<f32>, sign: f32, dst: ptr<private, Poly>) -> u32 {
    var m = 0u;
    for (var i = 0u; i < n; i++) { work++;
        let a = (*src)[i];
        let b = (*src)[(i + 1u) % n];
        let sa = sign * hp_eval(h, a);
        let sb = sign * hp_eval(h, b);
        if (sa >= 0.0) {
            if (m == MAX_V) { raise(FLAG_CAPACITY); return 0u; }
            (*dst)[m] = a;
            m++;
        }
        if ((sa > 0.0 && sb < 0.0) || (sa < 0.0 && sb > 0.0)) {
            if (m == MAX_V) { raise(FLAG_CAPACITY); return 0u; }
            let x = a + (b - a) * (sa / (sa - sb));
            far_crossing(a, b, x);
            (*dst)[m] = x;
            m++;
        }
    }
    if (m < 3u) { return 0u; }
    return m;
}

// Splits src by h in one pass: the part with h >= 0 into `inside`, the part with h <= 0
// into `outside` (vertices on the line go to both); returns (inside count, outside count),
// 0 for a side with fewer than 3 vertices.
fn split_halfplane(src: ptr<private, Poly>, n: u32, h: vec3<f32>, inside: ptr<private, Poly>, outside: ptr<private, Poly>) -> vec2<u32> {
    var ni = 0u;
    var no = 0u;
    var a = (*src)[n - 1u];
    var sa = hp_eval(h, a);
    cut_n = 0u;
    for (var i = 0u; i < n; i++) { work++;
        let b = (*src)[i];
        let sb = hp_eval(h, b);
        if ((sa > 0.0 && sb < 0.0) || (sa < 0.0 && sb > 0.0)) {
            if (ni == MAX_V || no == MAX_V) { raise(FLAG_CAPACITY); return vec2<u32>(0u); }
            let x = a + (b - a) * (sa / (sa - sb));
            far_crossing(a, b, x);
            record_cut(x);
            (*inside)[ni] = x;
            ni++;
            (*outside)[no] = x;
            no++;
        }
        if (sb == 0.0) { record_cut(b); }
        if (sb >= 0.0) {
            if (ni == MAX_V) { raise(FLAG_CAPACITY); return vec2<u32>(0u); }
            (*inside)[ni] = b;
            ni++;
        }
        if (sb <= 0.0) {
            if (no == MAX_V) { raise(FLAG_CAPACITY); return vec2<u32>(0u); }
            (*outside)[no] = b;
            no++;
        }
        a = b;
        sa = sb;
    }
    if (ni < 3u) { ni = 0u; }
    if (no < 3u) { no = 0u; }
    return vec2<u32>(ni, no);
}

// GPU only: the unit normal of the plane through P whose trace is half-plane h.
fn hp_normal(h: vec3<f32>) -> vec3<f32> {
    return normalize(fr_e1 * h.x + fr_e2 * h.y - fr_nw * h.z);
}

// GPU only: keeps the first two points of a split that lie on its line.
fn record_cut(x: vec2<f32>) {
    if (cut_n == 0u) { cut_a = x; } else if (cut_n == 1u) { cut_b = x; }
    cut_n++;
}

fn copy_poly(src: ptr<private, Poly>, dst: ptr<private, Poly>, n: u32) {
    for (var i = 0u; i < n; i++) { work++; (*dst)[i] = (*src)[i]; }
}

fn push_piece(src: ptr<private, Poly>, n: u32, owner: i32) {
    if (piece_count == MAX_PIECES || pool_used + n > POOL) { raise(FLAG_CAPACITY); return; }
    for (var i = 0u; i < n; i++) { work++; pool[pool_used + i] = (*src)[i]; }
    piece_first[piece_count] = pool_used;
    piece_n[piece_count] = n;
    piece_owner[piece_count] = owner;
    piece_count++;
    pool_used += n;
}

fn load_piece(i: u32) -> u32 {
    let n = piece_n[i];
    let first = piece_first[i];
    for (var k = 0u; k < n; k++) { work++; poly_a[k] = pool[first + k]; }
    return n;
}

// Drops pieces marked dead (count 0) and their vertices, keeping the order of the others
// (vertices only move towards the front, so copying forward in place is safe).
fn compact_pieces() {
    var m = 0u;
    var used = 0u;
    for (var i = 0u; i < piece_count; i++) { work++;
        let n = piece_n[i];
        if (n > 0u) {
            let first = piece_first[i];
            if (first != used) {
                for (var k = 0u; k < n; k++) { work++; pool[used + k] = pool[first + k]; }
            }
            piece_first[m] = used;
            piece_n[m] = n;
            piece_owner[m] = piece_owner[i];
            used += n;
            m++;
        }
    }
    piece_count = m;
    pool_used = used;
}

// P's foot in window w's (u, v) frame inside its polygon grown by tol.
fn foot_in_window(w: Window, q: vec2<f32>, tol: f32) -> bool {
    for (var i = 0u; i < w.vertex_count; i++) {
        work++;
        let a = window_uv[w.first_vertex + i];
        let b = window_uv[w.first_vertex + (i + 1u) % w.vertex_count];
        let e = b - a;
        if (e.x * (q.y - a.y) - e.y * (q.x - a.x) < -tol * length(e)) { return false; }
    }
    return true;
}

// Sets P's frame for window w (the fr_* variables); false when the window gives P nothing
// (P behind its plane). Within rounding of the plane the f32 height cannot say on which
// side of the glass P is: over the window (where the f64 reference evaluates the limit from
// the room) the sample is flagged; beside it (the window's own wall) P is lifted to the
// rounding's height and the lift joins P's uncertainty in the error estimate.
fn window_frame(w: Window, p: vec3<f32>) -> bool {
    let d = p - w.origin.xyz;
    let h = dot(w.normal.xyz, d);
    // P, the window's origin and its vertices are each rounded to f32 and subtracted: the
    // side of the plane P is on is certain only beyond a few roundings of them.
    let tol = PLANE_TOL * (length(p) + length(w.origin.xyz) + params.scale);
    let foot = vec2<f32>(dot(d, w.e1.xyz), dot(d, w.e2.xyz));
    if (h <= -tol) { return false; }
    if (h < tol && foot_in_window(w, foot, tol)) { raise(FLAG_PLANE); return false; }
    fr_e1 = w.e1.xyz;
    fr_e2 = w.e2.xyz;
    fr_nw = w.normal.xyz;
    fr_foot = foot;
    fr_h = max(h, tol);
    pos_eps = K_POS * U * (length(p) + length(d)) + (fr_h - h);
    return true;
}

// The window in P's frame clipped to P's tangent half-space, left in poly_a; returns its
// vertex count.
fn window_tangent_clip(w: Window, n: vec3<f32>) -> u32 {
    if (w.vertex_count > MAX_V) { raise(FLAG_CAPACITY); return 0u; }
    let inv_h = 1.0 / fr_h;
    var reach2 = 0.0;
    for (var i = 0u; i < w.vertex_count; i++) { work++;
        poly_b[i] = (window_uv[w.first_vertex + i] - fr_foot) * inv_h;
        reach2 = max(reach2, dot(poly_b[i], poly_b[i]));
    }
    // Every vertex made later lies in the window: no crossing can be far (see
    // far_crossing) unless the window reaches that far.
    far_possible = reach2 > FAR_RATIO * FAR_RATIO;
    return clip_halfplane(&poly_b, w.vertex_count, through_p(n), 1.0, &poly_a);
}

// GPU only: the visible window's edges (in poly_a) lie on the planes through P and the
// window's edges (or P's tangent plane), each turned by P's position uncertainty over its
// distance from P. Returns the solid angle they sweep, cosine-weighted; times the
// brightest luminance left in the pieces at the end (none when the window is hidden) and
// the transmittance, it is the estimate's window term.
fn window_edge_error(nv: u32) -> f32 {
    var swept = 0.0;
    for (var i = 0u; i < nv; i++) { work++;
        let ga = poly_a[i];
        let gb = poly_a[(i + 1u) % nv];
        let ra = lift(ga);
        let edge = lift_edge(gb - ga);
        let c = cross(ra, edge);
        let cl = length(c);
        if (cl <= 0.0) { continue; }
        let beta = edge_angle(cl, dot(ra, ra + edge));
        // Distance from P to the edge's line: cl / |edge| frame units, i.e. that times h.
        let eps = pos_eps * length(edge) / (fr_h * cl) + K_POS * U;
        swept += beta * eps * arc_cosine(c / cl);
    }
    return swept;
}

// GPU only: the luminance jump across the last cut between exterior luminance lj and what
// the piece showed before: another exterior's (lk >= 0), else the sky's above P's horizon
// and the ground's below it, judged by where the cut's ends lie.
fn cut_jump(lj: f32, lk: f32) -> f32 {
    if (lk >= 0.0) { return abs(lj - lk); }
    let h = horizon_halfplane();
    let sa = hp_eval(h, cut_a);
    let sb = hp_eval(h, cut_b);
    var j = 0.0;
    if (sa > 0.0 || sb > 0.0) { j = abs(lj - params.sky_luminance); }
    if (sa < 0.0 || sb < 0.0) { j = max(j, abs(lj - params.ground_luminance)); }
    return j;
}

// GPU only: the largest luminance anything seen through a window has.
fn max_luminance() -> f32 {
    return max(params.max_exterior_luminance, max(params.sky_luminance, params.ground_luminance));
}

// GPU only: the largest cosine to P's normal along an arc in the plane of unit normal m
// (the weight of the solid angle a small turn of that plane sweeps).
fn arc_cosine(m: vec3<f32>) -> f32 {
    let c = dot(s_normal, m);
    return sqrt(max(1.0 - c * c, 0.0));
}

fn sees_face(s: Solid, f: u32, p: vec3<f32>, tol: f32) -> bool {
    let pl = planes[s.first_plane + f];
    return dot(pl.xyz, p) - pl.w > tol;
}

fn face_seen(seen: u32, s: Solid, f: u32, p: vec3<f32>, tol: f32) -> bool {
    if (f < 32u) { return (seen & (1u << f)) != 0u; }
    return sees_face(s, f, p, tol);
}

// The visual cone of solid `si` from P as half-planes (in `hp`); returns their count.
fn silhouette_halfplanes(si: u32, p: vec3<f32>) -> u32 {
    let s = solids[si];
    let tol = FACE_TOL * (params.scale + length(p));
    // Which faces P sees, as bits (solids with more than 32 faces test the rest again).
    var max_dist = -3.0e38;
    var seen = 0u;
    for (var f = 0u; f < s.plane_count; f++) { work++;
        let pl = planes[s.first_plane + f];
        let d = dot(pl.xyz, p) - pl.w;
        max_dist = max(max_dist, d);
        if (d > tol && f < 32u) { seen |= 1u << f; }
    }
    if (max_dist <= tol) { return tangent_cone_halfplanes(si, p, tol, max_dist); }
    let to_inner = s.inner.xyz - p;
    var count = 0u;
    for (var k = 0u; k < s.edge_count; k++) { work++;
        let e = edges[s.first_edge + k];
        if (face_seen(seen, s, e.face_left, p, tol) == face_seen(seen, s, e.face_right, p, tol)) { continue; }
        let ra = e.a.xyz - p;
        let ed = e.b.xyz - e.a.xyz;
        var normal = cross(ra, ed);
        let len = length(normal);
        let led = length(ed);
        if (len <= EDGE_LINE_TOL * length(ra) * led) { continue; }
        if (dot(normal, to_inner) < 0.0) { normal = -normal; }
        if (count == MAX_HP) { raise(FLAG_CAPACITY); return 0u; }
        hp[count] = through_p(normal / len);
        // The plane through P and the edge turns by P's and the endpoints' rounding over
        // the distance from P to the edge's line (len / |ed|).
        hp_eps[count] = (K_POS * U * (length(ra) + led) + pos_eps) * led / len + K_POS * U;
        count++;
    }
    return count;
}

// The tangent cone of solid si at a point P on its surface (see the Rust mirror).
fn tangent_cone_halfplanes(si: u32, p: vec3<f32>, tol: f32, max_dist: f32) -> u32 {
    let s = solids[si];
    // Off the surface by more than rounding but within the tolerance, the f64 reference
    // (whose tolerance is far smaller) may see the solid's own cone: flag.
    if (abs(max_dist) > PLANE_TOL * (length(p) + params.scale) && abs(max_dist) <= tol) {
        raise(FLAG_SURFACE);
        return 0u;
    }
    if (s.flat == 1u || max_dist < -tol) { return 0u; }
    var count = 0u;
    for (var f = 0u; f < s.plane_count; f++) { work++;
        let pl = planes[s.first_plane + f];
        if (dot(pl.xyz, p) - pl.w >= -tol) {
            if (count == MAX_HP) { raise(FLAG_CAPACITY); return 0u; }
            hp[count] = through_p(-pl.xyz);
            hp_eps[count] = K_POS * U;
            count++;
        }
    }
    return count;
}

// The side planes of the pyramid from P over the visible window (in poly_a), pointing
// inwards, into `pyramid`.
var<private> pyramid: array<vec3<f32>, 12>;

fn pyramid_planes(n: u32) {
    let inside = lift(poly_centroid(&poly_a, n));
    for (var i = 0u; i < n; i++) { work++;
        let ra = lift(poly_a[i]);
        let rb = lift(poly_a[(i + 1u) % n]);
        var nrm = cross(ra, rb - ra);
        if (dot(nrm, inside) < 0.0) { nrm = -nrm; }
        // An edge shorter than rounding (a repeated vertex) has no reliable plane.
        if (length(rb - ra) <= EDGE_LINE_TOL * length(ra)) { nrm = vec3<f32>(0.0); }
        pyramid[i] = nrm;
    }
}

// True when solid si's bounds lie wholly outside one side plane of the pyramid.
fn outside_pyramid(si: u32, p: vec3<f32>, n: u32) -> bool {
    let s = solids[si];
    let lo = s.bbox_min.xyz - p;
    let hi = s.bbox_max.xyz - p;
    for (var i = 0u; i < n; i++) { work++;
        let nrm = pyramid[i];
        let far = select(lo, hi, nrm > vec3<f32>(0.0));
        if (dot(nrm, far) < 0.0) { return true; }
    }
    return false;
}

// True when poly_a lies entirely on the outer side of one of the half-planes.
fn misses_cone(n: u32, count: u32) -> bool {
    for (var k = 0u; k < count; k++) { work++;
        var all_out = true;
        for (var i = 0u; i < n; i++) { work++;
            if (hp_eval(hp[k], poly_a[i]) > 0.0) { all_out = false; break; }
        }
        if (all_out) { return true; }
    }
    return false;
}

// Cuts the cone in `hp` out of the piece of n vertices in poly_a: the parts outside it go
// to the pool with `owner`; returns the vertex count of the part inside every half-plane,
// left in poly_a (count even) or poly_c (count odd). Each cut adds its error term: the
// luminance jump across it is an exterior's against the owner's (`exterior`: lj, lk, see
// cut_jump) or, for an interior object, the brightest luminance behind the window.
fn carve(n0: u32, count: u32, owner: i32, exterior: bool, lj: f32, lk: f32, min_area2: f32, tau: f32) -> u32 {
    var n = n0;
    // The rest inside the cone so far alternates between poly_a and poly_c.
    for (var k = 0u; k < count; k++) { work++;
        var m = vec2<u32>(0u);
        if (k % 2u == 0u) {
            m = split_halfplane(&poly_a, n, hp[k], &poly_c, &poly_b);
        } else {
            m = split_halfplane(&poly_c, n, hp[k], &poly_a, &poly_b);
        }
        if (m.y > 0u && m.x > 0u) {
            var jump = 0.0;
            if (exterior) { jump = cut_jump(lj, lk); } else { jump = max_luminance(); }
            add_error(hp_eps[k] * cut_angle() * arc_cosine(hp_normal(hp[k])) * jump * tau);
        }
        if (m.y > 0u && area2(&poly_b, m.y) > min_area2) { push_piece(&poly_b, m.y, owner); }
        n = m.x;
        if (n == 0u) { break; }
    }
    return n;
}

// Cuts the cone in `hp` (an interior object, luminance 0) out of every piece.
fn subtract_convex(count: u32, min_area2: f32, tau: f32) {
    let start = piece_count;
    for (var i = 0u; i < start; i++) { work++;
        if (work > params.work_budget) { raise(FLAG_BUDGET); break; }
        var n = load_piece(i);
        if (misses_cone(n, count)) { continue; }
        piece_n[i] = 0u;
        // What is left inside every half-plane is hidden by the object.
        carve(n, count, piece_owner[i], false, 0.0, 0.0, min_area2, tau);
    }
    compact_pieces();
}

// Distance along P + t d to where the ray enters solid `si` (a large number on a miss).
fn entry_depth(si: u32, p: vec3<f32>, d: vec3<f32>) -> f32 {
    let s = solids[si];
    let miss = 3.0e38;
    if (s.flat == 1u) {
        let pl = planes[s.first_plane];
        let denom = dot(pl.xyz, d);
        if (denom == 0.0) { return miss; }
        let t = (pl.w - dot(pl.xyz, p)) / denom;
        if (t > 0.0) { return t; }
        return miss;
    }
    var t_in = 0.0;
    var t_out = miss;
    for (var f = 0u; f < s.plane_count; f++) { work++;
        let pl = planes[s.first_plane + f];
        let denom = dot(pl.xyz, d);
        let dist = pl.w - dot(pl.xyz, p);
        if (denom < 0.0) { t_in = max(t_in, dist / denom); }
        else if (denom > 0.0) { t_out = min(t_out, dist / denom); }
    }
    if (t_in <= t_out) { return t_in; }
    return miss;
}

fn poly_centroid(poly: ptr<private, Poly>, n: u32) -> vec2<f32> {
    var c = vec2<f32>(0.0);
    for (var i = 0u; i < n; i++) { work++; c += (*poly)[i]; }
    return c / f32(n);
}

// Overlays exterior solid j (cone in `hp`): where it covers a piece and is nearer than
// the piece's current owner, it takes that part over.
fn overlay_exterior(count: u32, j: u32, p: vec3<f32>, min_area2: f32, tau: f32) {
    let start = piece_count;
    for (var i = 0u; i < start; i++) { work++;
        if (work > params.work_budget) { raise(FLAG_BUDGET); break; }
        var n = load_piece(i);
        if (misses_cone(n, count)) { continue; }
        // The part inside the cone, in poly_b.
        copy_poly(&poly_a, &poly_b, n);
        var ni = n;
        for (var k = 0u; k < count; k++) { work++;
            ni = clip_halfplane(&poly_b, ni, hp[k], 1.0, &poly_c);
            if (ni == 0u) { break; }
            copy_poly(&poly_c, &poly_b, ni);
        }
        if (ni == 0u || area2(&poly_b, ni) <= min_area2) { continue; }
        let d = lift(poly_centroid(&poly_b, ni));
        let owner = piece_owner[i];
        if (owner >= 0) {
            let dj = entry_depth(j, p, d);
            let dk = entry_depth(u32(owner), p, d);
            // Depths equal to rounding: the owner is decided by noise (touching objects:
            // the faces of a mesh or of a split reflectance solid, a window's reveals, an
            // eave against a fin). The current owner keeps the part, and the estimate
            // carries what giving it to the wrong one can cost: the luminance jump times
            // the part's configuration factor, at most its solid angle / π, which is at
            // most its frame area (area2 / 2) / π: E changes by at most τ |ΔL| area2 / 2.
            // A real tie over a large part (coincident faces of unlike luminance) then
            // fails the contract and is flagged by the estimate; a sliver along a shared
            // edge costs nothing measurable.
            if (abs(dj - dk) <= PLANE_TOL * (dj + dk)) {
                let lk_tie = solid_luminance(u32(owner), p);
                add_error(tau * abs(solid_luminance(j, p) - lk_tie) * 0.5 * area2(&poly_b, ni));
                continue;
            }
            if (dj >= dk) { continue; }
        }
        piece_n[i] = 0u;
        // The luminance jump across the cone's boundary: this object's against the owner's
        // (sky or ground when there is none: see cut_jump).
        let lj = solid_luminance(j, p);
        var lk = -1.0;
        if (owner >= 0) { lk = solid_luminance(u32(owner), p); }
        n = carve(n, count, owner, true, lj, lk, min_area2, tau);
        if (n > 0u) {
            if (count % 2u == 1u) { copy_poly(&poly_c, &poly_a, n); }
            if (area2(&poly_a, n) > min_area2) { push_piece(&poly_a, n, i32(j)); }
        }
    }
    compact_pieces();
}

// The angle of the vector (x, y), y >= 0, in [0, pi]: atan2 with a few-ULP error.
// The driver's atan2 may be off by thousands of ULP (Vulkan allows 4096), which would
// dominate the error of the configuration factor, so it is computed here: octant
// reduction to |z| <= tan(pi/8), then the odd Taylor series to z^19 (|z|^21/21 < 2e-10).
fn edge_angle(y: f32, x: f32) -> f32 {
    let ax = abs(x);
    let swap = y > ax;
    let den = max(ax, y);
    if (den <= 0.0) { return 0.0; }
    let a = min(ax, y) / den;
    var z = a;
    var base = 0.0;
    if (a > 0.41421356) {
        z = (a - 1.0) / (a + 1.0);
        base = 0.78539816;
    }
    let z2 = z * z;
    var poly = 1.0 / 19.0;
    poly = 1.0 / 17.0 - z2 * poly;
    poly = 1.0 / 15.0 - z2 * poly;
    poly = 1.0 / 13.0 - z2 * poly;
    poly = 1.0 / 11.0 - z2 * poly;
    poly = 1.0 / 9.0 - z2 * poly;
    poly = 1.0 / 7.0 - z2 * poly;
    poly = 1.0 / 5.0 - z2 * poly;
    poly = 1.0 / 3.0 - z2 * poly;
    var r = base + (z - z * z2 * poly);
    if (swap) { r = 1.5707963 - r; }
    if (x < 0.0) { r = PI - r; }
    return r;
}

// Lambert's boundary integral, C = 1/(2 pi) sum beta_l cos delta_l, of a polygon on the
// window plane seen from P with normal n.
fn configuration_factor(poly: ptr<private, Poly>, m: u32, n: vec3<f32>) -> f32 {
    var sum = 0.0;
    var beta_sum = 0.0;
    for (var i = 0u; i < m; i++) { work++; work++;
        let qa = (*poly)[i];
        let qb = (*poly)[(i + 1u) % m];
        let ra = lift(qa);
        // Edge vector from the 2-D difference: no cancellation between two long vectors.
        let edge = lift_edge(qb - qa);
        let rb = ra + edge;
        let c = cross(ra, edge);
        let cl = length(c);
        if (cl <= 0.0) { continue; }
        // The angle from |a x b| and a.b: accurate at small angles, unlike acos.
        let beta = edge_angle(cl, dot(ra, rb));
        let term = beta * dot(n, c) / cl;
        sum += term;
        // GPU only, for the error estimate: the terms' magnitudes (their rounding).
        beta_sum += abs(term) + U * beta;
    }
    cf_err = 0.5 * K_ARITH * U * beta_sum;
    return -sum / (2.0 * PI);
}

// The error estimate of the last configuration_factor per unit luminance and
// transmittance: the rounding of its edge terms (which cancel where P sees the polygon at
// a grazing angle).
var<private> cf_err: f32;

// atan2 for any sign of y, from edge_angle.
fn atan2_accurate(y: f32, x: f32) -> f32 {
    if (y < 0.0) { return -edge_angle(-y, x); }
    return edge_angle(y, x);
}

// Unit directions of the piece in poly_a, reversed (positive orientation for the moments).
var<private> dirs: array<vec3<f32>, 12>;

// Solid angle of the spherical polygon in `dirs` by a triangle fan.
fn solid_angle(m: u32) -> f32 {
    let a = dirs[0];
    var omega = 0.0;
    for (var k = 1u; k + 1u < m; k++) { work++;
        let b = dirs[k];
        let c = dirs[k + 1u];
        omega += 2.0 * atan2_accurate(dot(a, cross(b, c)), 1.0 + dot(a, b) + dot(b, c) + dot(c, a));
    }
    return omega;
}

// M2(w) = integral of (w.u)^2 over the spherical polygon in `dirs` (Arvo 1995).
fn second_moment(m: u32, omega: f32, w: vec3<f32>) -> f32 {
    var s = omega * dot(w, w);
    for (var i = 0u; i < m; i++) { work++;
        let a = dirs[i];
        let b = dirs[(i + 1u) % m];
        let cr = cross(a, b);
        let sin_t = length(cr);
        if (sin_t <= 0.0) { continue; }
        let cos_t = dot(a, b);
        var one_minus_cos = 1.0 - cos_t;
        if (cos_t > 0.0) { one_minus_cos = sin_t * sin_t / (1.0 + cos_t); }
        let ni = cr / sin_t;
        let ti = cross(ni, a);
        s += dot(w, ni) * (dot(w, a) * sin_t + dot(w, ti) * one_minus_cos);
    }
    return s / 3.0;
}

// Integral of (n.u)(z.u) over the polygon `poly` (count m) seen from P.
fn zenith_moment(poly: ptr<private, Poly>, m: u32, n: vec3<f32>) -> f32 {
    for (var i = 0u; i < m; i++) { work++;
        dirs[i] = normalize(lift((*poly)[m - 1u - i]));
    }
    let omega = solid_angle(m);
    let z = vec3<f32>(0.0, 0.0, 1.0);
    return 0.25 * (second_moment(m, omega, n + z) - second_moment(m, omega, n - z));
}

// Sky part of a piece per unit sky luminance, divided by pi (see sky_factor in Rust).
fn sky_factor(poly: ptr<private, Poly>, m: u32, n: vec3<f32>) -> f32 {
    let c = configuration_factor(poly, m, n);
    if (params.sky_model != SKY_CIE_OVERCAST) { return c; }
    return (c + 2.0 / PI * zenith_moment(poly, m, n)) / 3.0;
}

fn horizon_halfplane() -> vec3<f32> {
    return through_p(vec3<f32>(0.0, 0.0, 1.0));
}

// Sky and ground configuration factors of the piece in poly_a (count n); adds the
// rounding of their edge terms to the estimate (per unit luminance, times `lum_tau`).
fn horizon_split(n: u32, nrm: vec3<f32>, with_ground: bool, lum_tau: f32) -> vec2<f32> {
    let h = horizon_halfplane();
    var above = true;
    for (var i = 0u; i < n; i++) { work++;
        if (hp_eval(h, poly_a[i]) < 0.0) { above = false; break; }
    }
    if (above) {
        let c = sky_factor(&poly_a, n, nrm);
        add_error(lum_tau * params.sky_luminance * cf_err);
        return vec2<f32>(c, 0.0);
    }
    var c_sky = 0.0;
    let ms = clip_halfplane(&poly_a, n, h, 1.0, &poly_b);
    if (ms > 0u) {
        c_sky = sky_factor(&poly_b, ms, nrm);
        add_error(lum_tau * params.sky_luminance * cf_err);
    }
    var c_ground = 0.0;
    if (with_ground) {
        let mg = clip_halfplane(&poly_a, n, h, -1.0, &poly_c);
        if (mg > 0u) {
            c_ground = configuration_factor(&poly_c, mg, nrm);
            add_error(lum_tau * params.ground_luminance * cf_err);
        }
    }
    return vec2<f32>(c_sky, c_ground);
}

// The contribution of window wi: (sky, ground, exterior) in lux.
// Whether solid si can be met by what comes through window w: not for a window in a
// notch wall the solid is unseen by (an interior notch block or object wholly beyond the
// wall's plane, the facade of the window's own wall and behind it), nor, for a window in
// a hull face, the room's facade. Mirrors DirectScene::hides.
fn hides(si: u32, w: Window) -> bool {
    if (w.notch_wall == 0xffffffffu) { return (solids[si].unseen_by & FACADE_BIT) == 0u; }
    return ((solids[si].unseen_by >> w.notch_wall) & 1u) == 0u;
}

fn evaluate_window(wi: u32, p: vec3<f32>, n: vec3<f32>, list: List, use_list: bool) -> vec3<f32> {
    if (use_list && list.unlit == 1u) { return vec3<f32>(0.0); }
    let w = windows[wi];
    if (!window_frame(w, p)) { return vec3<f32>(0.0); }
    let tau = w.origin.w;
    let nv = window_tangent_clip(w, n);
    if (nv == 0u) { return vec3<f32>(0.0); }
    let a2 = area2(&poly_a, nv);
    if (a2 <= 0.0) { return vec3<f32>(0.0); }
    let min_area2 = MIN_PIECE_AREA2;
    let window_swept = window_edge_error(nv);
    pyramid_planes(nv);
    piece_count = 0u;
    pool_used = 0u;
    push_piece(&poly_a, nv, -1);
    var occ_count = params.interior_count;
    var ext_count = params.solid_count - params.interior_count;
    if (use_list) { occ_count = list.occ_count; ext_count = list.ext_count; }
    for (var k = 0u; k < occ_count; k++) { work++;
        if (overflow || work > params.work_budget) { raise(FLAG_BUDGET); return vec3<f32>(0.0); }
        var si = k;
        if (use_list) { si = list_items[list.occ_first + k]; }
        if (!hides(si, w)) { continue; }
        if (outside_pyramid(si, p, nv)) { continue; }
        let count = silhouette_halfplanes(si, p);
        if (count == 0u) { continue; }
        subtract_convex(count, min_area2, tau);
        if (piece_count == 0u) { return vec3<f32>(0.0); }
    }
    for (var k = 0u; k < ext_count; k++) { work++;
        if (overflow || work > params.work_budget) { raise(FLAG_BUDGET); return vec3<f32>(0.0); }
        var sj = params.interior_count + k;
        if (use_list) { sj = list_items[list.ext_first + k]; }
        if (!hides(sj, w)) { continue; }
        if (outside_pyramid(sj, p, nv)) { continue; }
        let count = silhouette_halfplanes(sj, p);
        if (count == 0u) { continue; }
        overlay_exterior(count, sj, p, min_area2, tau);
    }
    let with_ground = params.ground_luminance > 0.0;
    var out = vec3<f32>(0.0);
    var brightest = 0.0;
    for (var i = 0u; i < piece_count; i++) { work++;
        let m = load_piece(i);
        let owner = piece_owner[i];
        if (owner >= 0) {
            let lum = solid_luminance(u32(owner), p);
            out.z += lum * configuration_factor(&poly_a, m, n);
            add_error(tau * lum * cf_err);
            brightest = max(brightest, lum);
        } else {
            let c = horizon_split(m, n, with_ground, tau);
            out.x += params.sky_luminance * c.x;
            out.y += params.ground_luminance * c.y;
            brightest = max(brightest, select(0.0, params.sky_luminance, c.x != 0.0));
            brightest = max(brightest, select(0.0, params.ground_luminance, c.y != 0.0));
        }
    }
    add_error(tau * brightest * window_swept);
    // Integrals of non-negative luminances: a negative part is rounding, never light.
    return max(PI * tau * out, vec3<f32>(0.0));
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let idx = gid.x + params.sample_offset;
    if (gid.x >= params.sample_count) { return; }
    let s = samples[idx];
    if (s.skip == 1u) { results[idx] = vec4<f32>(0.0); return; }
    overflow = false;
    flag = 0u;
    err = 0.0;
    let n = normalize(s.n.xyz);
    s_normal = n;
    var total = vec3<f32>(0.0);
    work = 0u;
    for (var wi = 0u; wi < params.window_count; wi++) { work++;
        if (overflow) { break; }
        var list = List(0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u);
        let use_list = s.list_base != NO_LIST;
        if (use_list) { list = lists[s.list_base + wi]; }
        total += evaluate_window(wi, s.p.xyz, n, list, use_list);
    }
    // The accuracy contract: flag the sample for the f64 fallback when the estimate of its
    // rounding error exceeds what the contract allows.
    let e = total.x + total.y + total.z;
    let e_h = params.horizontal_illuminance;
    var allowed = ABS_TOL * e_h;
    if (e > ABS_TOL * e_h) { allowed = REL_TOL * e; }
    if (err > allowed * allowed) { raise(FLAG_ESTIMATE); }
    results[idx] = vec4<f32>(total, f32(flag));
}
