//! Face classification: which (receiving face, window) pairs need an evaluation at all, and
//! for those that do, which interior objects can shadow the face and which exterior objects
//! can be seen from it through the window (the seed paper's umbra / penumbra volumes).
//!
//! # What is classified
//!
//! Every surface that receives light is a [`ReceivingFace`]: each face of the room seen
//! from inside, then each face of each interior object seen from outside (a flat polygon
//! object gives both of its sides). For each face and each window the classification gives
//! a [`FaceWindow`]: a [`FaceClass`] and two lists, the interior occluders and the exterior
//! solids to pass to [`crate::direct::evaluate_window`] for any point of that face.
//!
//! # The rule every test follows
//!
//! The lists are **conservative**: for every point P of the face (and the face's receiving
//! normal), evaluating with the lists gives the same result as evaluating with every
//! interior and every exterior solid; an [`FaceClass::Unlit`] pair gives 0 for every point.
//! Each test below can only err towards keeping an object (or towards "needs evaluation"):
//!
//! * A solid changes what P sees through window W only if some ray from P through a point
//!   x of W meets it. The part of that ray up to x is the segment [P, x]; the union of all
//!   such segments over P ∈ F, x ∈ W is exactly conv(F ∪ W) (for convex F and W the hull is
//!   the union of the segments between them). The part beyond x is
//!   `{y : x ∈ [P, y]}`, which meets a solid O exactly when W meets conv(F ∪ O) — provided
//!   F and W do not touch (otherwise P = x makes every y qualify). When F touches W we use
//!   instead the convex, unbounded set R = W + cone{w_j − f_i}, which contains every such
//!   ray beyond the window.
//! * Intersection of two convex sets is decided with a separating-axis test
//!   ([`ConvexSet`]). Any axis whose projections are apart by more than a gap of
//!   1e-9 × scene scale *proves* disjointness; the candidate axes (facet normals and
//!   crosses of edge directions of both sets) make the test complete, so touching or
//!   barely separated sets count as intersecting: we keep them.
//!
//! The tolerances are documented on the constants below; each one is placed so that it
//! moves the decision towards keeping.
//!
//! # The spatial index only prunes
//!
//! An interior object can be an occluder of a pair, or its umbra, only if it meets the
//! hull conv(F ∪ W) (or pokes out through the window's plane, see step 4). Instead of
//! testing every object against every pair, [`classify`] asks a [`Bvh`] over the objects'
//! bounding boxes for those whose box is not beyond one of the hull's *slabs*: axes along
//! which [`ConvexSet::separated`] tests every object against the hull (the coordinate axes,
//! the hull's known normals and its facet normals among the crosses of its generators),
//! each with the hull's extent widened by the separation gap and a slack ([`INDEX_SLACK`]).
//! An object whose box lies beyond a slab is separated from the hull along that very axis
//! by more than the gap, so the exact test would have dropped it too: the candidates are
//! then sorted by index and tested exactly as before, and the lists are identical to those
//! of [`classify_exhaustive`], which tests every object (the tests compare the two).
//! Exterior solids are still tested for every pair: rays beyond the window reach
//! arbitrarily far, so no bounded query box contains what they can meet.

use crate::geometry::bvh::{Aabb, Bvh};
use crate::geometry::{centroid, ConvexSolid};
use crate::scene::Scene;
use glam::DVec3;
use rayon::prelude::*;
use std::fmt;

/// Separating-axis gap, × scene scale: two sets are disjoint only when some axis shows a
/// gap larger than this, so touching (and rounding-level) contact counts as intersecting.
const SEPARATION_GAP: f64 = 1e-9;

/// Horizon test, × scene scale: the window is behind the face only when every window
/// vertex is at most this far in front of the face's plane (measured from every face
/// vertex). A window within this distance of the horizon subtends a configuration factor of
/// order 1e-12, below what the evaluation resolves.
const HORIZON_TOL: f64 = 1e-12;

/// Window-plane test, × scene scale: half the kernel's own plane tolerance
/// (`direct::PLANE_TOL`, relative to |P − O| + scale ≥ scale), so a face we call unlit this
/// way lies behind the window plane or in it, where the kernel evaluates the window from
/// the plane itself.
const WINDOW_PLANE_TOL: f64 = 0.5e-12;

/// Umbra depth, × scene scale: each face-vertex → window-vertex segment must pass through
/// the occluder shrunk by this margin, so the window is hidden with room to spare and the
/// kernel's visible pieces are empty, not rounding-level slivers.
const UMBRA_MARGIN: f64 = 1e-9;

/// Umbra clearance, × scene scale: an umbra object must be separated from the face by
/// this much. The kernel ignores a solid whose faces P does not see (P on or inside it,
/// within 1e-10 × scale of a face plane), so a face touching or entering the object would be
/// treated as lit by the kernel; we then do not call it unlit.
const UMBRA_CLEARANCE: f64 = 1e-6;

/// Perpendicularity tolerance for recession directions (relative): along a unit axis a,
/// R extends to ±∞ only when `|a·d| > PERP_TOL·|d|`. An axis built from a direction d (a
/// facet normal of R) is perpendicular to it exactly, but rounding leaves ~1e-16·|d|, and
/// treating that as "extends to infinity" would throw away exactly the axes that bound R.
/// This is the one tolerance that does not lean towards keeping: a direction at less than
/// 1e-12 rad from an axis's plane counts as lying in it, so along that axis R is taken as
/// reaching about 1e-12 × (ray length) less far than it does. It applies only to faces that
/// touch the window (the cone test), and the SAT gap of 1e-9 × scale absorbs it for rays up
/// to a thousand scene diameters long.
const PERP_TOL: f64 = 1e-12;

/// Index slack, × scene scale, added (with the separation gap and a rounding allowance of
/// [`INDEX_ROUNDING`] × the scene's reach) to the hull's extent along each slab before the
/// index may drop an object: the index then drops only objects that the exact test
/// separates with a wide margin, whatever the rounding of the two computations.
const INDEX_SLACK: f64 = 1e-6;

/// Rounding allowance of the index, × the largest coordinate of the room: a dot product of
/// coordinates up to `reach` errs by a few ulps of `reach` (2.2e-16 each); this is a
/// hundred times that.
const INDEX_ROUNDING: f64 = 1e-13;

/// The common-point proof of step 4 ([`meets_hull`]) is used only while the room's largest
/// coordinate is at most this many times the scene scale: there a dot product errs by at
/// most about 1e-10 × scale, below the separation gap of 1e-9 × scale and the proof's
/// margin, so the proof and the separating-axis test cannot disagree. Farther from the
/// origin every candidate gets the full test.
const WITNESS_MAX_REACH: f64 = 1e5;

/// Who a receiving face belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FaceOwner {
    /// A face of the room, lit on its inside.
    Room,
    /// A face of interior object `i` (index into [`Scene::objects`]), lit on its outside.
    Object(u32),
}

/// A surface that receives light: one face of the room or of an interior object.
#[derive(Clone, Debug, PartialEq)]
pub struct ReceivingFace {
    /// The room or the object it belongs to.
    pub owner: FaceOwner,
    /// Index of the face in its solid's `faces`.
    pub face: usize,
    /// Vertices, anticlockwise seen from the receiving side (the right-hand rule gives
    /// `normal`): room faces are reversed from the solid's outward order.
    pub polygon: Vec<DVec3>,
    /// Unit normal pointing to the side that receives light: into the room for room faces
    /// (the negated outward plane normal), outward for object faces.
    pub normal: DVec3,
    /// Diffuse reflectance of the face.
    pub reflectance: f64,
}

/// All receiving faces of a scene: the room's faces in solid order, then each interior
/// object's faces in order (a flat polygon object has two faces, one per side).
pub(crate) fn receiving_faces(scene: &Scene) -> Vec<ReceivingFace> {
    let mut out = Vec::new();
    let room = &scene.room;
    for (f, face) in room.solid.faces.iter().enumerate() {
        let mut polygon = room.solid.face_points(f);
        polygon.reverse();
        out.push(ReceivingFace {
            owner: FaceOwner::Room,
            face: f,
            polygon,
            normal: -face.plane.normal,
            reflectance: room.face_reflectance[f],
        });
    }
    for (k, o) in scene.objects.iter().enumerate() {
        for (f, face) in o.solid.faces.iter().enumerate() {
            out.push(ReceivingFace {
                owner: FaceOwner::Object(k as u32),
                face: f,
                polygon: o.solid.face_points(f),
                normal: face.plane.normal,
                reflectance: o.face_reflectance(f),
            });
        }
    }
    out
}

/// How much of one window one face can see, as far as interior objects go.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FaceClass {
    /// No interior object can shadow any point of the face from this window (the window
    /// may still be cut by the face's horizon and show exterior objects): the evaluation
    /// needs only the window outline and the exterior list.
    Lit,
    /// Some interior object may shadow part of the face: evaluate with the occluder list.
    PartlyLit,
    /// No point of the face receives anything through this window (it faces away, lies
    /// outside the window's plane, or sits in one object's umbra): skip the evaluation.
    Unlit,
}

/// The classification of one (face, window) pair.
#[derive(Clone, Debug, PartialEq)]
pub struct FaceWindow {
    /// The class.
    pub class: FaceClass,
    /// Interior objects (solid indices `0..interior_count`, ascending) that can shadow some
    /// point of the face from this window; empty for `Lit` and `Unlit`.
    pub occluders: Vec<u32>,
    /// Exterior solids (solid indices `interior_count..`, ascending, as in
    /// [`crate::direct::DirectScene::solids`]) that can be seen through this window from
    /// some point of the face; empty for `Unlit`.
    pub exteriors: Vec<u32>,
}

/// The classification of a whole scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Classification {
    /// Number of windows.
    pub window_count: usize,
    /// The receiving faces, as [`receiving_faces`] returns them.
    pub faces: Vec<ReceivingFace>,
    /// One entry per (face, window): index `face * window_count + window`.
    pub entries: Vec<FaceWindow>,
}

/// Counts over all (face, window) entries, for `skylight check`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ClassSummary {
    /// Entries that are [`FaceClass::Lit`].
    pub lit: usize,
    /// Entries that are [`FaceClass::PartlyLit`].
    pub partly_lit: usize,
    /// Entries that are [`FaceClass::Unlit`].
    pub unlit: usize,
    /// Longest occluder list.
    pub max_occluders: usize,
    /// Mean occluder-list length over the entries that need evaluation (not unlit);
    /// 0 when there are none.
    pub mean_occluders: f64,
    /// Longest exterior list.
    pub max_exteriors: usize,
}

impl fmt::Display for ClassSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} face-window pairs: {} lit, {} partly lit, {} unlit (skipped); \
             occluders per evaluated pair: mean {:.2}, max {}; exteriors per pair: max {}",
            self.lit + self.partly_lit + self.unlit,
            self.lit,
            self.partly_lit,
            self.unlit,
            self.mean_occluders,
            self.max_occluders,
            self.max_exteriors
        )
    }
}

impl Classification {
    /// The entry of face `face` and window `window`.
    pub fn entry(&self, face: usize, window: usize) -> &FaceWindow {
        &self.entries[face * self.window_count + window]
    }

    /// Counts for `skylight check`.
    pub fn summary(&self) -> ClassSummary {
        let mut s = ClassSummary::default();
        let mut occ_sum = 0usize;
        for e in &self.entries {
            match e.class {
                FaceClass::Lit => s.lit += 1,
                FaceClass::PartlyLit => s.partly_lit += 1,
                FaceClass::Unlit => s.unlit += 1,
            }
            if e.class != FaceClass::Unlit {
                occ_sum += e.occluders.len();
            }
            s.max_occluders = s.max_occluders.max(e.occluders.len());
            s.max_exteriors = s.max_exteriors.max(e.exteriors.len());
        }
        let evaluated = s.lit + s.partly_lit;
        if evaluated > 0 {
            s.mean_occluders = occ_sum as f64 / evaluated as f64;
        }
        s
    }
}

/// A convex set for the separating-axis test: the convex hull of `points` plus the cone of
/// the recession directions `rays` (unbounded when `rays` is not empty).
///
/// Axes tried: the coordinate axes, the known facet normals of both sets, the crosses of
/// every pair of generators (edge directions, rays and normals) within each set whose
/// facets are not all known, and the crosses of one generator from each set. Every facet
/// normal of a polyhedral set is the cross of two of its edge or ray directions, and
/// every edge is one of its generators, so the list contains the complete SAT candidate set
/// (facet normals and edge × edge crosses); extra axes can only prove real separations.
#[derive(Clone, Debug)]
pub struct ConvexSet {
    points: Vec<DVec3>,
    rays: Vec<DVec3>,
    /// Unit edge directions (deduplicated up to sign).
    edges: Vec<DVec3>,
    /// Unit facet normals known in advance.
    normals: Vec<DVec3>,
    /// True when `normals` holds every facet normal (a closed polyhedron), so crosses
    /// within this set are not needed.
    facets_known: bool,
}

/// Appends unit `d` to `list` unless it is (anti)parallel to an entry, or zero.
fn push_direction(list: &mut Vec<DVec3>, d: DVec3) {
    let len = d.length();
    if !len.is_finite() || len <= 0.0 {
        return;
    }
    let u = d / len;
    if list.iter().any(|e| e.cross(u).length() <= 1e-12) {
        return;
    }
    list.push(u);
}

impl ConvexSet {
    /// A convex solid (closed polyhedron or flat two-sided polygon).
    pub fn solid(s: &ConvexSolid) -> Self {
        let mut edges = Vec::new();
        for e in &s.edges {
            push_direction(
                &mut edges,
                s.vertices[e.b as usize] - s.vertices[e.a as usize],
            );
        }
        ConvexSet {
            points: s.vertices.clone(),
            rays: Vec::new(),
            edges,
            normals: s.faces.iter().map(|f| f.plane.normal).collect(),
            // A flat polygon's in-plane edge normals are not among its face normals.
            facets_known: !s.flat,
        }
    }

    /// A convex polygon with unit normal `normal`.
    pub fn polygon(poly: &[DVec3], normal: DVec3) -> Self {
        let mut edges = Vec::new();
        for i in 0..poly.len() {
            push_direction(&mut edges, poly[(i + 1) % poly.len()] - poly[i]);
        }
        ConvexSet {
            points: poly.to_vec(),
            rays: Vec::new(),
            edges,
            normals: vec![normal],
            facets_known: false,
        }
    }

    /// conv(self ∪ other) for bounded sets. Its edges are edges of either set or segments
    /// between a point of one and a point of the other.
    pub(crate) fn hull_with(&self, other: &ConvexSet) -> Self {
        let mut edges = self.edges.clone();
        for e in &other.edges {
            push_direction(&mut edges, *e);
        }
        for a in &self.points {
            for b in &other.points {
                push_direction(&mut edges, *b - *a);
            }
        }
        let mut normals = self.normals.clone();
        normals.extend_from_slice(&other.normals);
        let mut points = self.points.clone();
        points.extend_from_slice(&other.points);
        ConvexSet {
            points,
            rays: Vec::new(),
            edges,
            normals,
            facets_known: false,
        }
    }

    /// `self + cone{rays}`: every point of `self` moved along any non-negative combination
    /// of the rays.
    pub fn with_rays(mut self, rays: Vec<DVec3>) -> Self {
        for r in rays {
            if r.length() > 0.0 {
                self.rays.push(r);
            }
        }
        self.facets_known = false;
        self
    }

    /// Extent of the set along unit `axis` (±∞ where a ray points that way).
    fn extent(&self, axis: DVec3) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for p in &self.points {
            let x = axis.dot(*p);
            lo = lo.min(x);
            hi = hi.max(x);
        }
        for r in &self.rays {
            let x = axis.dot(*r);
            let t = PERP_TOL * r.length();
            if x > t {
                hi = f64::INFINITY;
            } else if x < -t {
                lo = f64::NEG_INFINITY;
            }
        }
        (lo, hi)
    }

    /// All generators: edges, rays and known normals (unit, deduplicated).
    fn generators(&self) -> Vec<DVec3> {
        let mut g = self.edges.clone();
        for r in &self.rays {
            push_direction(&mut g, *r);
        }
        for n in &self.normals {
            push_direction(&mut g, *n);
        }
        g
    }

    /// True when some axis proves `self` and `other` disjoint with a gap larger than `gap`.
    /// False means they intersect or touch (or are closer than `gap`).
    pub fn separated(&self, other: &ConvexSet, gap: f64) -> bool {
        let apart = |axis: DVec3| -> bool {
            let Some(a) = unit_axis(axis) else {
                return false;
            };
            let (a0, a1) = self.extent(a);
            let (b0, b1) = other.extent(a);
            b0 - a1 > gap || a0 - b1 > gap
        };
        if [DVec3::X, DVec3::Y, DVec3::Z].into_iter().any(apart) {
            return true;
        }
        if self.normals.iter().chain(&other.normals).any(|n| apart(*n)) {
            return true;
        }
        let ga = self.generators();
        let gb = other.generators();
        for (set, g) in [(self, &ga), (other, &gb)] {
            if set.facets_known {
                continue;
            }
            for i in 0..g.len() {
                for j in i + 1..g.len() {
                    if apart(g[i].cross(g[j])) {
                        return true;
                    }
                }
            }
        }
        for a in &ga {
            for b in &gb {
                if apart(a.cross(*b)) {
                    return true;
                }
            }
        }
        false
    }
}

/// The unit axis [`ConvexSet::separated`] tests for a candidate `axis`, or `None` when it
/// skips it (too short to have a direction). The index's slabs use the same function, so
/// that each slab is exactly an axis the exact test tries.
fn unit_axis(axis: DVec3) -> Option<DVec3> {
    let len = axis.length();
    if !len.is_finite() || len <= 1e-12 {
        return None;
    }
    Some(axis / len)
}

/// One slab of a bounded set for the index: along unit `axis` the set spans `lo..=hi`.
#[derive(Clone, Copy, Debug)]
struct Slab {
    axis: DVec3,
    lo: f64,
    hi: f64,
}

impl ConvexSet {
    /// Slabs of a bounded set along axes that [`ConvexSet::separated`] tries against *any*
    /// other set when called on `self`: the coordinate axes, the known normals and, when
    /// the facets are not known, those crosses of two generators that are facet normals
    /// (at least three points on one extreme within `flat`; the others only slow the query
    /// and are left out). Empty for an unbounded set (every slab would be infinite).
    fn slabs(&self, flat: f64) -> Vec<Slab> {
        if !self.rays.is_empty() {
            return Vec::new();
        }
        let mut slabs: Vec<Slab> = Vec::new();
        let add = |axis: DVec3, facets_only: bool, slabs: &mut Vec<Slab>| {
            let Some(a) = unit_axis(axis) else {
                return;
            };
            if slabs.iter().any(|s| s.axis.cross(a).length() <= 1e-9) {
                return;
            }
            let (lo, hi) = self.extent(a);
            if facets_only {
                let on = |x: f64| {
                    self.points
                        .iter()
                        .filter(|p| (a.dot(**p) - x).abs() <= flat)
                        .count()
                };
                if on(lo) < 3 && on(hi) < 3 {
                    return;
                }
            }
            slabs.push(Slab { axis: a, lo, hi });
        };
        for axis in [DVec3::X, DVec3::Y, DVec3::Z]
            .into_iter()
            .chain(self.normals.iter().copied())
        {
            add(axis, false, &mut slabs);
        }
        if !self.facets_known {
            let g = self.generators();
            for i in 0..g.len() {
                for j in i + 1..g.len() {
                    add(g[i].cross(g[j]), true, &mut slabs);
                }
            }
        }
        slabs
    }
}

/// True when the segment a→b passes through `solid` shrunk by `margin` (every face plane
/// moved inward by `margin`): some parameter t ∈ [0, 1] is at least `margin` inside every
/// face plane, with a non-empty open interval of such t.
fn segment_penetrates(solid: &ConvexSolid, a: DVec3, b: DVec3, margin: f64) -> bool {
    segment_inside(solid, a, b, margin).is_some()
}

/// The parameters `(t0, t1)`, t0 < t1, of the part of the segment a→b inside `solid`
/// shrunk by `margin`, or `None` when there is no such open interval.
fn segment_inside(solid: &ConvexSolid, a: DVec3, b: DVec3, margin: f64) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for f in &solid.faces {
        let da = f.plane.distance(a) + margin;
        let db = f.plane.distance(b) + margin;
        if da >= 0.0 && db >= 0.0 {
            return None;
        }
        if da < 0.0 && db < 0.0 {
            continue;
        }
        let t = da / (da - db);
        if da >= 0.0 {
            t0 = t0.max(t);
        } else {
            t1 = t1.min(t);
        }
        if t0 >= t1 {
            return None;
        }
    }
    Some((t0, t1))
}

/// True when a point of some segment from a point of `face` to a point of `win` (all in
/// the hull conv(F ∪ W)) lies inside `solid` by at least `margin / 2` on every face plane,
/// checked at the point itself: the hull and the solid then share a neighbourhood of that
/// point, their projections overlap on every axis, and [`ConvexSet::separated`] (whatever
/// its gap, as long as it exceeds the rounding of the projections, see
/// [`WITNESS_MAX_REACH`]) would say "not separated". A cheap proof that the solid meets the
/// hull, tried before the full separating-axis test, which must try every axis to say so.
/// The segments tried: centroid to centroid, each centroid to the other's vertices, then
/// vertex to vertex; `false` means no proof was found, not that the sets are apart.
fn meets_hull(face: &ReceivingFace, win: &WindowData, solid: &ConvexSolid, margin: f64) -> bool {
    if solid.flat {
        return false;
    }
    let fc = centroid(&face.polygon);
    let witness = |a: DVec3, b: DVec3| {
        segment_inside(solid, a, b, margin).is_some_and(|(t0, t1)| {
            let p = a + (b - a) * (0.5 * (t0 + t1));
            solid
                .faces
                .iter()
                .all(|f| f.plane.distance(p) <= -0.5 * margin)
        })
    };
    witness(fc, win.origin)
        || win.polygon.iter().any(|x| witness(fc, *x))
        || face.polygon.iter().any(|f| witness(*f, win.origin))
        || face
            .polygon
            .iter()
            .any(|f| win.polygon.iter().any(|x| witness(*f, *x)))
}

/// Per-window data for the classification.
struct WindowData {
    set: ConvexSet,
    polygon: Vec<DVec3>,
    origin: DVec3,
    normal: DVec3,
}

/// Per-solid data: interior objects first, then exteriors (the packed solid order).
struct SolidData<'a> {
    solid: &'a ConvexSolid,
    set: ConvexSet,
}

/// Classifies every (receiving face, window) pair of the scene. See the module docs for
/// why each decision is conservative; interior objects are looked up in a spatial index
/// over their bounds, which only prunes (the result equals [`classify_exhaustive`]).
pub fn classify(scene: &Scene) -> Classification {
    classify_with(scene, true)
}

/// The same classification without the spatial index: every interior object is tested
/// for every pair, in n² time. The reference that the tests compare [`classify`] with.
pub fn classify_exhaustive(scene: &Scene) -> Classification {
    classify_with(scene, false)
}

/// `fast`: the spatial index and the common-point proof (identical results, see the module
/// docs); without, every object gets the full tests.
fn classify_with(scene: &Scene, fast: bool) -> Classification {
    let faces = receiving_faces(scene);
    let scale = scene.scale().max(1e-9);
    let windows: Vec<WindowData> = scene
        .windows
        .iter()
        .map(|w| WindowData {
            set: ConvexSet::polygon(&w.polygon, w.plane.normal),
            polygon: w.polygon.clone(),
            origin: centroid(&w.polygon),
            normal: w.plane.normal,
        })
        .collect();
    let solids: Vec<SolidData> = scene
        .objects
        .iter()
        .map(|o| &o.solid)
        .chain(scene.exteriors.iter().map(|e| &e.solid))
        .chain(scene.facade().into_iter().map(|(_, s, _)| s))
        .map(|s| SolidData {
            solid: s,
            set: ConvexSet::solid(s),
        })
        .collect();
    let index = fast.then(|| {
        Bvh::new(
            scene
                .objects
                .iter()
                .map(|o| Aabb::of_points(&o.solid.vertices))
                .collect(),
        )
    });
    let plane_tol = WINDOW_PLANE_TOL * scale;
    let pokes_out: Vec<Vec<u32>> = windows
        .iter()
        .map(|win| {
            (0..scene.objects.len() as u32)
                .filter(|&k| pokes_out(&solids[k as usize], win, plane_tol))
                .collect()
        })
        .collect();
    // Per window, the interior objects that cannot hide it (for a window in a notch wall:
    // those wholly beyond the wall's plane, the notch blocks' pieces there among them),
    // ascending.
    let unseen_by: Vec<Vec<u32>> = scene
        .windows
        .iter()
        .map(|w| match w.notch_wall {
            None => Vec::new(),
            Some(wall) => (0..scene.objects.len())
                .filter(|&k| !scene.object_hides_notch_wall(k, wall))
                .map(|k| k as u32)
                .collect(),
        })
        .collect();
    let reach = scene.room.solid.reach();
    let ctx = Context {
        scale,
        windows: &windows,
        solids: &solids,
        interior_count: scene.objects.len(),
        index: index.as_ref(),
        pokes_out: &pokes_out,
        unseen_by: &unseen_by,
        prune_margin: (SEPARATION_GAP + INDEX_SLACK) * scale + INDEX_ROUNDING * reach,
        witness: fast && reach <= WITNESS_MAX_REACH * scale,
    };
    let face_sets: Vec<ConvexSet> = faces
        .iter()
        .map(|f| ConvexSet::polygon(&f.polygon, f.normal))
        .collect();
    let wc = windows.len();
    let entries = (0..faces.len() * wc)
        .into_par_iter()
        .map(|i| ctx.classify_pair(&faces[i / wc], &face_sets[i / wc], i % wc))
        .collect();
    Classification {
        window_count: wc,
        faces,
        entries,
    }
}

struct Context<'a> {
    scale: f64,
    windows: &'a [WindowData],
    solids: &'a [SolidData<'a>],
    interior_count: usize,
    /// The index over the interior objects' bounds; `None`: test every object.
    index: Option<&'a Bvh>,
    /// Per window, the interior objects that poke out through its plane (step 4).
    pokes_out: &'a [Vec<u32>],
    /// Per window, the interior objects that cannot hide it (ascending): left out of its
    /// candidates, as the kernel leaves them out ([`crate::direct::DirectScene::hides`]).
    unseen_by: &'a [Vec<u32>],
    /// How far beyond a slab of the hull an object's box must lie to be dropped.
    prune_margin: f64,
    /// Whether step 4 may keep an object on the common-point proof ([`meets_hull`]).
    witness: bool,
}

/// True when validation's tolerance let interior solid `sd` poke out through the window's
/// plane: some vertex strictly outside it (step 4 then also tests what it meets beyond).
fn pokes_out(sd: &SolidData, win: &WindowData, plane_tol: f64) -> bool {
    sd.solid
        .vertices
        .iter()
        .any(|v| win.normal.dot(*v - win.origin) < -plane_tol)
}

/// How rays continue beyond the window, for the test of what they meet there.
enum Beyond {
    /// Face and window are apart: a solid O is met beyond the window exactly when the
    /// window meets conv(face ∪ O).
    Join,
    /// Face and window touch: R = window + cone{w_j − f_i}.
    Cone(ConvexSet),
}

impl Context<'_> {
    fn classify_pair(&self, face: &ReceivingFace, face_set: &ConvexSet, w: usize) -> FaceWindow {
        let win = &self.windows[w];
        let own = match face.owner {
            FaceOwner::Object(k) => Some(k as usize),
            FaceOwner::Room => None,
        };
        let unlit = FaceWindow {
            class: FaceClass::Unlit,
            occluders: Vec::new(),
            exteriors: Vec::new(),
        };
        if self.window_behind_face(face, win) || self.face_outside_window_plane(face, win) {
            return unlit;
        }
        let hull = face_set.hull_with(&win.set);
        let candidates = self.candidates(&hull, w, own);
        if self.in_umbra(face, face_set, win, &candidates) {
            return unlit;
        }
        self.lists(face, face_set, win, &hull, &candidates)
    }

    /// The interior objects that steps 3 and 4 test for a pair, ascending, without the
    /// face's own object: those the index cannot prove far from the hull conv(F ∪ W), and
    /// those that poke out through window `w`'s plane; every object without an index. A
    /// dropped object lies beyond one of the hull's slabs by more than the separation gap,
    /// so `hull.separated` is true for it, it pokes out of no window plane, and no segment
    /// from the face to the window (all inside the hull) reaches it: steps 3 and 4 would
    /// have skipped it.
    fn candidates(&self, hull: &ConvexSet, w: usize, own: Option<usize>) -> Vec<u32> {
        let mut out = match self.index {
            None => (0..self.interior_count as u32).collect(),
            Some(index) => {
                let slabs = hull.slabs(SEPARATION_GAP * self.scale);
                let m = self.prune_margin;
                let mut out = Vec::new();
                index.query(
                    |b| {
                        slabs.iter().all(|s| {
                            let (lo, hi) = b.project(s.axis);
                            lo <= s.hi + m && hi >= s.lo - m
                        })
                    },
                    &mut out,
                );
                out.extend_from_slice(&self.pokes_out[w]);
                out.sort_unstable();
                out.dedup();
                out
            }
        };
        if let Some(k) = own {
            out.retain(|&c| c as usize != k);
        }
        let unseen = &self.unseen_by[w];
        if !unseen.is_empty() {
            out.retain(|c| unseen.binary_search(c).is_err());
        }
        out
    }

    /// Step 1: the window behind the face. n·(x − P) is affine in P and x, so its maximum
    /// over face × window is at a vertex pair. The kernel clips the window to
    /// n·(x − P) ≥ 0, which leaves nothing of positive area.
    fn window_behind_face(&self, face: &ReceivingFace, win: &WindowData) -> bool {
        let horizon = HORIZON_TOL * self.scale;
        face.polygon.iter().all(|f| {
            win.polygon
                .iter()
                .all(|x| face.normal.dot(*x - *f) <= horizon)
        })
    }

    /// Step 2: the face on or outside the window plane. The height is affine in P, so
    /// every point of the face is at most as high as its highest vertex. Behind the plane
    /// the kernel returns 0; in it (within its tolerance) it evaluates the limit from the
    /// room side, which is 0 unless the face looks out through the glass (normal against
    /// the window's: the back of a cabinet pressed on the pane).
    fn face_outside_window_plane(&self, face: &ReceivingFace, win: &WindowData) -> bool {
        let plane_tol = WINDOW_PLANE_TOL * self.scale;
        face.polygon
            .iter()
            .all(|f| win.normal.dot(*f - win.origin) <= plane_tol)
            && face.normal.dot(win.normal) >= 0.0
    }

    /// Step 3: the umbra of one interior object O (not the face's own). For a fixed
    /// window point x, the set of P whose segment to x meets a convex O is convex (it is
    /// x + {t(o − x) : o ∈ O, t ≥ 1}); so if every face vertex's segment to every window
    /// vertex meets O, every face point's segment to every window vertex does, and by the
    /// same argument with the roles swapped, to every window point. The margin makes the
    /// hiding robust; the clearance keeps P where the kernel considers O at all.
    /// Only the `candidates` can hide the window: an umbra object contains a point of
    /// every face-to-window segment, and those lie in the hull.
    fn in_umbra(
        &self,
        face: &ReceivingFace,
        face_set: &ConvexSet,
        win: &WindowData,
        candidates: &[u32],
    ) -> bool {
        let margin = UMBRA_MARGIN * self.scale;
        candidates
            .iter()
            .map(|&k| &self.solids[k as usize])
            .any(|sd| {
                if sd.solid.flat {
                    return false;
                }
                let hides = face.polygon.iter().all(|f| {
                    win.polygon
                        .iter()
                        .all(|x| segment_penetrates(sd.solid, *f, *x, margin))
                });
                hides && face_set.separated(&sd.set, UMBRA_CLEARANCE * self.scale)
            })
    }

    /// Step 4: the lists. A solid matters only if some ray from a face point through a
    /// window point meets it — before the window (`hull` = conv(F ∪ W)) or beyond it.
    /// Interior objects: the `candidates`, in their (ascending) order.
    fn lists(
        &self,
        face: &ReceivingFace,
        face_set: &ConvexSet,
        win: &WindowData,
        hull: &ConvexSet,
        candidates: &[u32],
    ) -> FaceWindow {
        let plane_tol = WINDOW_PLANE_TOL * self.scale;
        let gap = SEPARATION_GAP * self.scale;
        let beyond = if face_set.separated(&win.set, gap) {
            Beyond::Join
        } else {
            let mut rays = Vec::new();
            for x in &win.polygon {
                for f in &face.polygon {
                    rays.push(*x - *f);
                }
            }
            Beyond::Cone(win.set.clone().with_rays(rays))
        };
        let meets_beyond = |sd: &SolidData| match &beyond {
            Beyond::Join => !win.set.separated(&face_set.hull_with(&sd.set), gap),
            Beyond::Cone(r) => !r.separated(&sd.set, gap),
        };
        let mut occluders = Vec::new();
        for &k in candidates {
            let sd = &self.solids[k as usize];
            // Interior objects lie inside the room, so beyond the window (strictly outside
            // its plane) there is nothing of them to meet — unless validation's tolerance
            // let one poke through the window's plane; then test that part too. The
            // common-point proof, when it applies, spares the full test of an object that
            // clearly meets the hull (the test would have to try every axis to say so).
            let meets = (self.witness && meets_hull(face, win, sd.solid, gap))
                || !hull.separated(&sd.set, gap);
            if meets || (pokes_out(sd, win, plane_tol) && meets_beyond(sd)) {
                occluders.push(k);
            }
        }
        let mut exteriors = Vec::new();
        for (j, sd) in self.solids.iter().enumerate().skip(self.interior_count) {
            if !hull.separated(&sd.set, gap) || meets_beyond(sd) {
                exteriors.push(j as u32);
            }
        }
        let class = if occluders.is_empty() {
            FaceClass::Lit
        } else {
            FaceClass::PartlyLit
        };
        FaceWindow {
            class,
            occluders,
            exteriors,
        }
    }
}
