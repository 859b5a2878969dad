//! An independent Monte Carlo oracle for the direct illuminance: cosine-weighted ray
//! casting against the scene, E = π · mean(L of what each ray sees).
//!
//! It shares no code with `skylight::direct` or `skylight::geometry`: it reads only the raw
//! vertex lists and face index lists of the validated [`Scene`] (plus the window
//! transmittances, the luminances and `Scene::ground_luminance`), recomputes every plane
//! itself from the vertices, and does its own ray–plane, ray–convex-polygon and
//! ray–convex-polyhedron intersections.
//!
//! What a ray from P sees: if it hits an interior object first, 0 (interior objects are
//! black in the direct computation); otherwise it leaves the (convex) room through exactly
//! one face (or, for a non-convex room the test describes with [`BruteScene::with_plan`],
//! through its own walls, floor or ceiling); if the exit point lies in a window, it continues outside and sees the nearest
//! exterior object (its luminance), else the ground if it points downward (0 without
//! ground), else the sky (uniform, or the CIE overcast L = Lz (1 + 2 sin θ) / 3) — times
//! the window's transmittance. A wall gives 0.

use super::{rng, Rng};
use glam::DVec3;
use rayon::prelude::*;
use skylight::scene::Scene;
use std::f64::consts::PI;

/// A plane `n · x = d` with unit normal.
#[derive(Clone, Copy, Debug)]
struct BPlane {
    n: DVec3,
    d: f64,
}

/// A convex polygon: its plane (normal by the right-hand rule of the vertex order) and its
/// edges as inward half-planes `m · x ≥ c` inside the plane.
#[derive(Clone, Debug)]
struct BPolygon {
    plane: BPlane,
    edges: Vec<BPlane>,
}

#[derive(Clone, Debug)]
enum Shape {
    /// A closed convex polyhedron: outward face planes.
    Solid(Vec<BPlane>),
    /// A two-sided convex polygon.
    Flat(BPolygon),
}

#[derive(Clone, Debug)]
struct BWindow {
    poly: BPolygon,
    transmittance: f64,
}

/// The scene in the estimator's own representation.
#[derive(Clone, Debug)]
pub struct BruteScene {
    room: Vec<BPlane>,
    windows: Vec<BWindow>,
    objects: Vec<Shape>,
    /// Each exterior's shape and luminances: (front, back, front normal). A ray meets the
    /// front of a flat polygon when it runs against the front normal (the side that
    /// normal points to, as the scene file's reflectance exteriors define it); a solid's
    /// two luminances are equal.
    exteriors: Vec<(Shape, f64, f64, DVec3)>,
    sky: f64,
    /// CIE standard overcast sky: L = Lz (1 + 2 sin θ) / 3; else uniform.
    cie: bool,
    ground: f64,
    /// Length tolerance (scale × 1e-10).
    eps: f64,
    /// A non-convex room given by the test itself: plan corners (either winding), floor
    /// height, and the ceiling plane z = c + s · (x, y) as (c, s). Rays then leave the
    /// room through its own walls, floor or ceiling, not through the scene's convex room
    /// solid.
    plan: Option<(Vec<glam::DVec2>, f64, (f64, glam::DVec2))>,
    /// With `plan`: the luminance of each plan edge's wall seen from outside (edge i runs
    /// from corner i to corner i + 1), met by rays that leave through a window in a notch
    /// wall; empty: black.
    facade: Vec<f64>,
    /// With `plan`: a ceiling in several planes as triangles (the test's own), met by rays
    /// going up instead of the ceiling plane; empty: the plane.
    roof: Vec<[DVec3; 3]>,
    /// With `plan` and `roof`: the luminance of the room's outer surfaces by where they
    /// are met (each a polygon with the luminance of its outer side, which the test takes
    /// from the scene: only the values, the rays meet the test's own walls and ceiling
    /// triangles): rays that leave through a window meet the walls and, from outside, the
    /// ceiling's triangles. A point met that no polygon holds panics. Empty: `facade`.
    outer: Vec<(BPolygon, f64)>,
}

pub fn mean(pts: &[DVec3]) -> DVec3 {
    let mut c = DVec3::ZERO;
    for p in pts {
        c += *p;
    }
    c / pts.len() as f64
}

/// Newell's normal, unit length, right-handed with the vertex order.
pub fn polygon_normal(pts: &[DVec3]) -> DVec3 {
    let c = mean(pts);
    let mut n = DVec3::ZERO;
    for i in 0..pts.len() {
        let a = pts[i] - c;
        let b = pts[(i + 1) % pts.len()] - c;
        n += a.cross(b);
    }
    n.normalize()
}

fn make_polygon(pts: &[DVec3]) -> BPolygon {
    let n = polygon_normal(pts);
    let c = mean(pts);
    let plane = BPlane { n, d: n.dot(c) };
    let mut edges = Vec::with_capacity(pts.len());
    for i in 0..pts.len() {
        let a = pts[i];
        let b = pts[(i + 1) % pts.len()];
        let m = n.cross(b - a).normalize();
        edges.push(BPlane { n: m, d: m.dot(a) });
    }
    // Inward half-planes: the centroid must be inside every one (flip if the winding ran
    // the other way round the computed normal, which Newell's normal excludes, but cheap).
    for e in &mut edges {
        if e.n.dot(c) < e.d {
            e.n = -e.n;
            e.d = -e.d;
        }
    }
    BPolygon { plane, edges }
}

/// Outward face planes of a convex polyhedron from raw vertices and face index lists.
fn solid_planes(vertices: &[DVec3], faces: &[Vec<u32>]) -> Vec<BPlane> {
    let inner = mean(vertices);
    faces
        .iter()
        .map(|f| {
            let pts: Vec<DVec3> = f.iter().map(|&i| vertices[i as usize]).collect();
            let n = polygon_normal(&pts);
            let d = n.dot(mean(&pts));
            if n.dot(inner) > d {
                BPlane { n: -n, d: -d }
            } else {
                BPlane { n, d }
            }
        })
        .collect()
}

fn shape_of(solid: &skylight::geometry::ConvexSolid) -> Shape {
    // Only the public raw data: vertex positions and face index lists.
    let faces: Vec<Vec<u32>> = solid.faces.iter().map(|f| f.vertices.clone()).collect();
    if solid.flat {
        let pts: Vec<DVec3> = faces[0]
            .iter()
            .map(|&i| solid.vertices[i as usize])
            .collect();
        Shape::Flat(make_polygon(&pts))
    } else {
        Shape::Solid(solid_planes(&solid.vertices, &faces))
    }
}

/// Where the ray p + t·d crosses the triangle `tri` (Möller–Trumbore, edges included): t
/// of any sign; None when it misses or runs parallel to it.
fn ray_triangle(p: DVec3, d: DVec3, [a, b, c]: [DVec3; 3]) -> Option<f64> {
    let (e1, e2) = (b - a, c - a);
    let q = d.cross(e2);
    let det = e1.dot(q);
    if det == 0.0 {
        return None;
    }
    let s = p - a;
    let (u, r) = (s.dot(q) / det, s.cross(e1));
    let v = d.dot(r) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0).then(|| e2.dot(r) / det)
}

/// Where the ray p + t·d crosses the walls of the plan `corners` in plan view: (edge i,
/// from corner i to corner i + 1, and t) for each edge whose segment its trace meets
/// (t of any sign; a trace parallel to an edge meets none).
fn wall_crossings<'a>(
    corners: &'a [glam::DVec2],
    p: DVec3,
    d: DVec3,
) -> impl Iterator<Item = (usize, f64)> + 'a {
    let n = corners.len();
    (0..n).filter_map(move |i| {
        let (a, b) = (corners[i], corners[(i + 1) % n]);
        let e = b - a;
        let denom = d.x * e.y - d.y * e.x;
        if denom == 0.0 {
            return None;
        }
        let ap = glam::DVec2::new(a.x - p.x, a.y - p.y);
        let t = (ap.x * e.y - ap.y * e.x) / denom;
        let s = (ap.x * d.y - ap.y * d.x) / denom;
        (0.0..=1.0).contains(&s).then_some((i, t))
    })
}

impl BruteScene {
    /// Builds the estimator's representation of a validated scene.
    pub fn new(scene: &Scene) -> Self {
        let rv = &scene.room.solid.vertices;
        let rf: Vec<Vec<u32>> = scene
            .room
            .solid
            .faces
            .iter()
            .map(|f| f.vertices.clone())
            .collect();
        let mut diam: f64 = 0.0;
        for a in rv {
            for b in rv {
                diam = diam.max((*a - *b).length());
            }
        }
        BruteScene {
            room: solid_planes(rv, &rf),
            windows: scene
                .windows
                .iter()
                .map(|w| BWindow {
                    poly: make_polygon(&w.polygon),
                    transmittance: w.transmittance,
                })
                .collect(),
            objects: scene.objects.iter().map(|o| shape_of(&o.solid)).collect(),
            exteriors: scene
                .exteriors
                .iter()
                .map(|e| {
                    (
                        shape_of(&e.solid),
                        e.luminance,
                        e.luminance_back,
                        e.solid.faces[0].plane.normal,
                    )
                })
                .collect(),
            sky: scene.sky.luminance,
            cie: scene.sky.model == skylight::scene::SkyModel::CieOvercast,
            ground: scene.ground_luminance(),
            eps: 1e-10 * diam.max(1.0),
            plan: None,
            facade: Vec::new(),
            roof: Vec::new(),
            outer: Vec::new(),
        }
    }

    /// The oracle for a non-convex room that the test describes itself: the plan
    /// `corners` extruded from `floor` to `ceiling`. The scene's own representation of the
    /// room (its convex solid and the `room notch` objects that fill it) is not used.
    pub fn with_plan(scene: &Scene, corners: &[glam::DVec2], floor: f64, ceiling: f64) -> Self {
        Self::with_sloped_plan(scene, corners, floor, (ceiling, glam::DVec2::ZERO))
    }

    /// [`BruteScene::with_plan`] under a ceiling plane z = c + s · (x, y), `top` = (c, s).
    pub fn with_sloped_plan(
        scene: &Scene,
        corners: &[glam::DVec2],
        floor: f64,
        top: (f64, glam::DVec2),
    ) -> Self {
        let mut b = BruteScene::new(scene);
        let notches = scene
            .objects
            .iter()
            .map(|o| o.name.starts_with("room notch") || o.name.starts_with("room attic"))
            .collect::<Vec<_>>();
        let mut k = 0;
        b.objects.retain(|_| {
            k += 1;
            !notches[k - 1]
        });
        b.plan = Some((corners.to_vec(), floor, top));
        b
    }

    /// [`BruteScene::with_plan`] under a ceiling in several planes, the triangles `roof`
    /// (a height field over the plan, which the test describes itself).
    pub fn with_roof(
        scene: &Scene,
        corners: &[glam::DVec2],
        floor: f64,
        roof: Vec<[DVec3; 3]>,
    ) -> Self {
        let top = roof.iter().flatten().map(|v| v.z).fold(f64::MIN, f64::max);
        let mut b = Self::with_plan(scene, corners, floor, top);
        b.roof = roof;
        b
    }

    /// The same oracle with the plan's walls, seen from outside, of luminance `facade[i]`
    /// (edge i from corner i to corner i + 1).
    pub fn with_facade(mut self, facade: Vec<f64>) -> Self {
        self.facade = facade;
        self
    }

    /// The same oracle with the room's outer surfaces (walls and ceiling seen from outside)
    /// of the luminances of `faces` (polygon, luminance of the side its right-hand normal
    /// points to), looked up where a ray meets them.
    pub fn with_outer_surfaces(mut self, faces: &[(Vec<DVec3>, f64)]) -> Self {
        self.outer = faces
            .iter()
            .map(|(poly, l)| (make_polygon(poly), *l))
            .collect();
        self
    }

    /// The luminance of the room's outer surface at `x` (on a wall or a ceiling triangle),
    /// from [`BruteScene::with_outer_surfaces`].
    fn outer_luminance(&self, x: DVec3) -> f64 {
        let tol = 1e-7 * (1.0 + x.length());
        self.outer
            .iter()
            .find(|(poly, _)| {
                (poly.plane.n.dot(x) - poly.plane.d).abs() <= tol
                    && poly.edges.iter().all(|e| e.n.dot(x) >= e.d - tol)
            })
            .map(|(_, l)| *l)
            .unwrap_or_else(|| panic!("no outer surface of the scene holds {x}"))
    }

    /// With a plan: the nearest wall the ray p + t·d meets from outside beyond `t_min`
    /// (a wall's face is met where the ray's trace crosses its edge in plan between the
    /// floor and the ceiling plane), as (t, the edge's facade luminance).
    fn facade_hit(&self, p: DVec3, d: DVec3, t_min: f64) -> Option<(f64, f64)> {
        let (corners, floor, (ceiling, slope)) = self.plan.as_ref()?;
        let mut best: Option<(f64, usize)> = None;
        for (i, t) in wall_crossings(corners, p, d) {
            if t <= t_min {
                continue;
            }
            let x = p + d * t;
            let top = if self.roof.is_empty() {
                ceiling + slope.dot(glam::DVec2::new(x.x, x.y))
            } else {
                self.roof_height(x)
            };
            if x.z < *floor || x.z > top {
                continue;
            }
            if best.is_none_or(|(bt, _)| t < bt) {
                best = Some((t, i));
            }
        }
        let mut best: Option<(f64, Option<usize>)> = best.map(|(t, i)| (t, Some(i)));
        if !self.outer.is_empty() {
            // The ceiling's triangles from outside (Möller–Trumbore): from the space above
            // it, only their outer sides can be met.
            for [a, b, c] in &self.roof {
                if let Some(t) = ray_triangle(p, d, [*a, *b, *c]) {
                    if t > t_min && best.is_none_or(|(bt, _)| t < bt) {
                        best = Some((t, None));
                    }
                }
            }
        }
        // The luminance of the nearest surface met: its wall's, or where it is met.
        best.map(|(t, wall)| {
            let l = match wall {
                Some(i) if self.outer.is_empty() => self.facade.get(i).copied().unwrap_or(0.0),
                _ => self.outer_luminance(p + d * t),
            };
            (t, l)
        })
    }

    /// The height of the test's ceiling triangles over the plan point of `x` (the highest
    /// of the triangles that hold it, edges included; −∞ over none).
    fn roof_height(&self, x: DVec3) -> f64 {
        let q = glam::DVec2::new(x.x, x.y);
        let mut best = f64::NEG_INFINITY;
        for [a, b, c] in &self.roof {
            let (a2, b2, c2) = (a.truncate(), b.truncate(), c.truncate());
            let det = (b2 - a2).perp_dot(c2 - a2);
            if det == 0.0 {
                continue;
            }
            let u = (q - a2).perp_dot(c2 - a2) / det;
            let v = (b2 - a2).perp_dot(q - a2) / det;
            let slack = 1e-9;
            if u >= -slack && v >= -slack && u + v <= 1.0 + slack {
                best = best.max(a.z + u * (b.z - a.z) + v * (c.z - a.z));
            }
        }
        best
    }

    /// Where the ray p + t·d (p inside the room) leaves it: the nearest exit distance.
    fn exit_distance(&self, p: DVec3, d: DVec3) -> f64 {
        let Some((corners, floor, (ceiling, slope))) = &self.plan else {
            let mut t_exit = f64::INFINITY;
            for pl in &self.room {
                let denom = pl.n.dot(d);
                if denom > 0.0 {
                    let t = (pl.d - pl.n.dot(p)).max(0.0) / denom;
                    t_exit = t_exit.min(t);
                }
            }
            return t_exit;
        };
        // Through the floor or the ceiling plane (the plan is the same at both) ...
        let p_xy = glam::DVec2::new(p.x, p.y);
        let d_xy = glam::DVec2::new(d.x, d.y);
        let up = d.z - slope.dot(d_xy); // how fast the ray climbs over the ceiling plane
        let mut t_exit = if d.z < 0.0 {
            (floor - p.z) / d.z
        } else {
            f64::INFINITY
        };
        if !self.roof.is_empty() {
            // The nearest ceiling triangle ahead (Möller–Trumbore).
            for [a, b, c] in &self.roof {
                if let Some(t) = ray_triangle(p, d, [*a, *b, *c]).filter(|t| *t > 0.0) {
                    t_exit = t_exit.min(t);
                }
            }
        } else if up > 0.0 {
            t_exit = t_exit.min((ceiling + slope.dot(p_xy) - p.z) / up);
        }
        // ... unless the ray's trace in plan leaves the polygon first, through a wall.
        for (_, t) in wall_crossings(corners, p, d) {
            if t > 0.0 {
                t_exit = t_exit.min(t);
            }
        }
        t_exit.max(0.0)
    }

    /// Entry distance of the ray o + t·d into a shape, if it hits at t > 0.
    fn hit(&self, s: &Shape, o: DVec3, d: DVec3) -> Option<f64> {
        match s {
            Shape::Solid(planes) => {
                let mut t_in = 0.0f64;
                let mut t_out = f64::INFINITY;
                for pl in planes {
                    let denom = pl.n.dot(d);
                    let dist = pl.d - pl.n.dot(o); // ≥ 0 on the inner side
                    if denom == 0.0 {
                        if dist < 0.0 {
                            return None;
                        }
                        continue;
                    }
                    let t = dist / denom;
                    if denom < 0.0 {
                        t_in = t_in.max(t);
                    } else {
                        t_out = t_out.min(t);
                    }
                    if t_out <= t_in + self.eps {
                        return None;
                    }
                }
                Some(t_in)
            }
            Shape::Flat(poly) => {
                let denom = poly.plane.n.dot(d);
                if denom == 0.0 {
                    return None;
                }
                let t = (poly.plane.d - poly.plane.n.dot(o)) / denom;
                if t <= self.eps {
                    return None;
                }
                let x = o + d * t;
                if poly.edges.iter().all(|e| e.n.dot(x) >= e.d) {
                    Some(t)
                } else {
                    None
                }
            }
        }
    }

    /// What the unit direction `d` from `p` sees: (source, luminance × transmittance),
    /// source 0 = sky, 1 = ground, 2 = exterior object (the value is 0 for walls and
    /// interior objects, whatever the source index).
    pub fn radiance(&self, p: DVec3, d: DVec3) -> (usize, f64) {
        // Leave the room: nearest boundary ahead.
        let t_exit = self.exit_distance(p, d);
        if !t_exit.is_finite() {
            return (0, 0.0);
        }
        // An interior object met before the ray leaves the room (after it, through a
        // window in a notch wall, the ray meets the room's walls from outside first).
        for s in &self.objects {
            if self.hit(s, p, d).is_some_and(|t| t < t_exit) {
                return (0, 0.0);
            }
        }
        let x = p + d * t_exit;
        let Some(win) = self.window_at(x) else {
            return (0, 0.0);
        };
        let mut best = f64::INFINITY;
        let mut lum = 0.0;
        for (s, front, back, n) in &self.exteriors {
            if let Some(t) = self.hit(s, p, d) {
                if t < best {
                    best = t;
                    lum = if d.dot(*n) <= 0.0 { *front } else { *back };
                }
            }
        }
        // Out through a window in a notch wall, the room's own walls may be met.
        if let Some((t, l)) = self.facade_hit(p, d, t_exit + 1e3 * self.eps) {
            if t < best {
                best = t;
                lum = l;
            }
        }
        if best.is_finite() {
            return (2, win.transmittance * lum);
        }
        if d.z < 0.0 {
            (1, win.transmittance * self.ground)
        } else if self.cie {
            (0, win.transmittance * self.sky * (1.0 + 2.0 * d.z) / 3.0)
        } else {
            (0, win.transmittance * self.sky)
        }
    }

    fn window_at(&self, x: DVec3) -> Option<&BWindow> {
        let tol = 1e3 * self.eps;
        self.windows.iter().find(|w| {
            (w.poly.plane.n.dot(x) - w.poly.plane.d).abs() <= tol
                && w.poly.edges.iter().all(|e| e.n.dot(x) >= e.d)
        })
    }

    /// True when `x` lies in (the closed polygon of) some window.
    pub fn in_window(&self, x: DVec3) -> bool {
        self.window_at(x).is_some()
    }

    /// Monte Carlo estimate of the direct illuminance at `p` with normal `n` from `rays`
    /// cosine-weighted rays, drawn from [`rng`]`(seed)`.
    pub fn estimate(&self, p: DVec3, n: DVec3, rays: usize, seed: u64) -> Estimate {
        self.estimate_with(p, n, rays, &mut rng(seed))
    }

    /// [`BruteScene::estimate`] with the rays drawn from `rng`.
    pub fn estimate_with(&self, p: DVec3, n: DVec3, rays: usize, rng: &mut impl Rng) -> Estimate {
        let n = n.normalize();
        // Orthonormal basis (Duff et al. 2017).
        let s = if n.z >= 0.0 { 1.0 } else { -1.0 };
        let a = -1.0 / (s + n.z);
        let b = n.x * n.y * a;
        let t1 = DVec3::new(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
        let t2 = DVec3::new(b, s + n.y * n.y * a, -n.y);
        let mut sum = [0.0f64; 3];
        let mut sum2 = [0.0f64; 3];
        let mut tot2 = 0.0f64;
        for _ in 0..rays {
            let r1 = rng.gen::<f64>();
            let r2 = rng.gen::<f64>();
            let phi = 2.0 * PI * r1;
            let r = r2.sqrt();
            let z = (1.0 - r2).max(0.0).sqrt();
            let d = t1 * (r * phi.cos()) + t2 * (r * phi.sin()) + n * z;
            let (k, l) = self.radiance(p, d);
            sum[k] += l;
            sum2[k] += l * l;
            tot2 += l * l;
        }
        let m = rays as f64;
        let stats = |s: f64, s2: f64| {
            let mu = s / m;
            let var = ((s2 / m - mu * mu) * m / (m - 1.0)).max(0.0);
            (PI * mu, PI * (var / m).sqrt())
        };
        let mut e = [0.0; 3];
        let mut se = [0.0; 3];
        for k in 0..3 {
            (e[k], se[k]) = stats(sum[k], sum2[k]);
        }
        let (total, total_se) = stats(sum[0] + sum[1] + sum[2], tot2);
        Estimate {
            parts: e,
            parts_se: se,
            total,
            total_se,
        }
    }

    /// [`BruteScene::estimate`] over many points in parallel; seeds derive from `seed` and
    /// the point's index.
    pub fn estimate_all(&self, pts: &[(DVec3, DVec3)], rays: usize, seed: u64) -> Vec<Estimate> {
        self.estimate_all_with(pts, rays, seed, rng)
    }

    /// [`BruteScene::estimate_all`] with each point's generator made by `new_rng` from its
    /// seed.
    pub fn estimate_all_with<R: Rng>(
        &self,
        pts: &[(DVec3, DVec3)],
        rays: usize,
        seed: u64,
        new_rng: impl Fn(u64) -> R + Sync,
    ) -> Vec<Estimate> {
        pts.par_iter()
            .enumerate()
            .map(|(i, (p, n))| {
                let seed = seed.wrapping_mul(0x1000_0000_01B3).wrapping_add(i as u64);
                self.estimate_with(*p, *n, rays, &mut new_rng(seed))
            })
            .collect()
    }

    /// Room face `f`: its vertices and its outward unit normal (computed here).
    pub fn room_face(&self, scene: &Scene, f: usize) -> (Vec<DVec3>, DVec3) {
        let pts: Vec<DVec3> = scene.room.solid.faces[f]
            .vertices
            .iter()
            .map(|&i| scene.room.solid.vertices[i as usize])
            .collect();
        let n = polygon_normal(&pts);
        let c = mean(&scene.room.solid.vertices);
        let n = if n.dot(c - mean(&pts)) > 0.0 { -n } else { n };
        (pts, n)
    }

    /// Faces of interior object `k` (non-flat): vertices and outward unit normal; for a flat
    /// polygon its one polygon with the right-handed normal.
    pub fn object_faces(&self, scene: &Scene, k: usize) -> Vec<(Vec<DVec3>, DVec3)> {
        let s = &scene.objects[k].solid;
        let c = mean(&s.vertices);
        let nf = if s.flat { 1 } else { s.faces.len() };
        (0..nf)
            .map(|f| {
                let pts: Vec<DVec3> = s.faces[f]
                    .vertices
                    .iter()
                    .map(|&i| s.vertices[i as usize])
                    .collect();
                let n = polygon_normal(&pts);
                let n = if !s.flat && n.dot(c - mean(&pts)) > 0.0 {
                    -n
                } else {
                    n
                };
                (pts, n)
            })
            .collect()
    }

    /// True when `p` is inside or on interior object `k` (closed, within `margin`); flat
    /// polygons never contain points.
    pub fn in_object(&self, k: usize, p: DVec3, margin: f64) -> bool {
        match &self.objects[k] {
            Shape::Solid(planes) => planes.iter().all(|pl| pl.n.dot(p) - pl.d < margin),
            Shape::Flat(_) => false,
        }
    }

    /// Number of interior objects.
    pub fn object_count(&self) -> usize {
        self.objects.len()
    }

    /// True when `p` is inside the room by at least `margin`.
    pub fn in_room(&self, p: DVec3, margin: f64) -> bool {
        self.room.iter().all(|pl| pl.n.dot(p) - pl.d <= -margin)
    }
}

/// A Monte Carlo estimate: E per source (sky, ground, exterior) and in total, with the
/// standard errors.
#[derive(Clone, Copy, Debug)]
pub struct Estimate {
    /// E from sky, ground, exterior objects (lux).
    pub parts: [f64; 3],
    /// Their standard errors.
    pub parts_se: [f64; 3],
    /// Total E.
    pub total: f64,
    /// Its standard error.
    pub total_se: f64,
}
