//! Exterior objects by reflectance: `[[exterior]] reflectance = ρ` instead of a measured
//! `luminance`. Each face gets the uniform luminance L_f = ρ·Ē_f/π, where Ē_f is the
//! average **over the face** of the illuminance it receives from the scene's sky (its
//! model) and from the ground (`Scene::ground_luminance`, seen below the horizontal plane
//! through the point; 0 without ground), obstructed by the room's solid, by every exterior
//! object and by the exterior itself (all opaque and black). Light reflected by other
//! exteriors is not counted (the first reflection of sky and ground light only), except
//! between exterior faces that touch (share a corner), such as the reveals of one thick
//! wall's opening, which light each other (see "Touching faces' exchange" below).
//! A non-convex room's facade in its notches (seen through windows in notch walls) is lit
//! the same way, from `[room] facade_reflectance`.
//!
//! # How the light a face receives is computed
//!
//! With the seed method unchanged, in f64: the site is put in a sky cube whose six faces
//! are windows ([`crate::metrics::vsc::site_in_sky_cube`], shared with VSC), the room's
//! solid and every exterior's solid are black interior occluders, and the kernel's horizon
//! split shows the sky above and the ground below the horizontal plane through the point.
//! A point on a face of a convex solid lies on that solid's surface, where the kernel takes
//! its tangent cone (the half-space behind the face, which the point's own horizon removes),
//! so a face sees none of its own solid; a point on a flat polygon lies in its plane, where
//! the polygon hides nothing.
//!
//! # The average (per face)
//!
//! Each face polygon is cut into a fan of triangles; each triangle is integrated with the
//! 7-point degree-5 rule (Strang & Fix / Dunavant), then again on its uniform subdivision
//! into 4, 16, 64 triangles, until two successive estimates of the face's total agree to
//! [`REL_TOL`] relative (or to 1e-12 of the unobstructed horizontal illuminance times the
//! area), or [`MAX_LEVEL`] is reached. Where the illuminance is constant or smooth over the
//! face (unobstructed, or obstructions far away) the estimate converges at the first
//! refinement; a face 4 m from a taller block converges to 2e-7 at the third (a unit test
//! below). Only the solids with a vertex in front of a face's plane are its obstructions
//! (the others are below the horizon of all its points). The work is bounded per load: the
//! first estimates of all faces must fit [`FIRST_WORK_LIMIT`] (else the scene is refused,
//! exit status 2), and the refinements, level by level over the faces not yet converged,
//! stop when [`REFINE_BUDGET`] is spent (a street of many reflectance buildings keeps the
//! coarser estimates of the faces it could not refine).
//!
//! # Touching faces' exchange
//!
//! The jambs, head and sill of one opening face each other at close range: the head sees
//! the sill and the jambs as much as it sees the ground. Exterior faces (sides) that share a
//! corner, directly or through others, form a group (a thick wall's reveals, the same
//! reveals typed as polygons, a fin against a canopy, the faces of a mesh building); in a
//! group of at most [`MAX_EXCHANGE_SIDES`] sides the mean illuminances of the sides that
//! face each other solve E_a = E¹_a + Σ_b F̄_ab ρ_b E_b (E¹ the first
//! reflection above, F̄_ab the mean over side a of its configuration factor to side b,
//! past the site's other solids cut to b's front), iterated to round-off. F̄ comes from the
//! kernel itself, side b packed as a window under a uniform sky of 1/π, integrated over
//! a's fan triangles subdivided [`EXCHANGE_LEVEL`] times. Tests: each side's illuminance
//! against ray casting from it (`the_reveals_of_one_opening_light_each_other`: |z| < 1,
//! the other reveals giving 10–45 % of it), and the thick-walled room against Radiance
//! (where skylight was 1.4 % low at a point facing the window without it). Not counted:
//! exchange between faces that do not touch (two buildings across a street), in larger
//! groups, or between faces that meet only part-way along an edge (no shared corner). The
//! work is bounded per load ([`EXCHANGE_BUDGET`]); groups past it keep the first
//! reflection. Groups left out (larger, or past the bound) with two sides that face each
//! other are said: one sentence in [`crate::scene::Scene::warnings`], which `check` lists
//! and every command prints on standard error (`an_exchange_past_its_work_bound_is_said`,
//! `exterior_light::a_group_too_large_to_exchange_is_said`).
//!
//! # Per-face luminance in the direct computation
//!
//! The kernel gives every exterior solid one luminance, and a convex solid's piece of a
//! window may show several of its faces. The smallest exact construction: a reflectance
//! solid is split here, once, into its faces as flat convex polygon exteriors, each with its
//! own luminance. The kernel's pairwise depth rule (the nearer of two solids at a piece owns
//! it) stays exact for disjoint or touching convex pieces, so a box's front faces hide its
//! back faces. A flat polygon with reflectance has two sides that receive different light:
//! the kernel (f64 and WGSL alike) shows the luminance of the side of its plane the
//! evaluation point is on ([`crate::direct::DirectScene::luminance_seen`]).

use crate::direct::{evaluate_sample, DirectScene};
use crate::geometry::ConvexSolid;
use crate::scene::{Exterior, Scene};
use crate::{Error, Result};
use glam::DVec3;
use std::f64::consts::PI;

/// The relative agreement of two successive estimates at which a face's average stops.
pub const REL_TOL: f64 = 1e-6;

/// The most subdivision levels per face (level k: 4^k triangles per fan triangle).
pub const MAX_LEVEL: u32 = 3;

/// The most faces (sides, for a flat polygon) computed from reflectances in one scene.
pub const MAX_FACES: usize = 20_000;

/// The most work the first estimates (7 points per fan triangle) of all faces may take,
/// counted as evaluation points × (obstructions + 1); a scene over it is refused.
pub const FIRST_WORK_LIMIT: f64 = 3e6;

/// The work the refinements of one load may take, in the same units (about a second on one core here):
/// a load with many reflectance faces refines those it can and keeps the first estimates of
/// the others.
pub const REFINE_BUDGET: f64 = 6e5;

/// The 7-point degree-5 rule on a triangle: barycentric (a, b, b) and its permutations,
/// with weights summing to 1.
const RULE: [(f64, f64, f64); 3] = [
    (1.0 / 3.0, 1.0 / 3.0, 0.225),
    (
        0.059_715_871_789_770,
        0.470_142_064_105_115,
        0.132_394_152_788_506,
    ),
    (
        0.797_426_985_353_087,
        0.101_286_507_323_456,
        0.125_939_180_544_827,
    ),
];

/// What the resolution found for one face (or side): listed by `check`.
#[derive(Clone, Debug, PartialEq)]
pub struct FaceLight {
    /// The face's average illuminance Ē_f (lux).
    pub illuminance: f64,
    /// The relative change of the last refinement (≤ [`REL_TOL`] when converged).
    pub last_change: f64,
    /// Evaluation points used.
    pub points: usize,
}

/// The cube scene every face point is evaluated in.
struct Site {
    packed: DirectScene,
    /// The unobstructed horizontal illuminance, for the absolute floor of the tolerance.
    e_h: f64,
    /// The vertices of each of its interior solids (the room's, then each exterior's), for
    /// choosing a face's obstructions.
    vertices: Vec<Vec<DVec3>>,
    /// A length tolerance for "in front of a face's plane" (1e-9 of the cube).
    tol: f64,
}

/// Resolves every reflectance exterior of `scene`: a flat polygon keeps its shape and gets
/// a luminance per side; a solid is replaced by its faces as flat polygon exteriors named
/// `NAME face F`, in place (file order is kept). A non-convex room with a window in a notch
/// wall gets the luminance of its facade: each notch wall's outer side, lit alike with
/// `[room] facade_reflectance` ([`crate::scene::NotchWall::luminance`]). Scenes with
/// neither are returned unchanged. Errors (exit status 2) name the first exterior over the
/// limits (or the room, when its notch walls pass them).
pub fn resolve(scene: Scene) -> Result<Scene> {
    resolve_within(scene, EXCHANGE_BUDGET)
}

/// [`resolve`] with the touching faces' exchange bounded by `exchange_budget` (point ×
/// occluder evaluations, as [`EXCHANGE_BUDGET`]).
fn resolve_within(mut scene: Scene, exchange_budget: f64) -> Result<Scene> {
    let facade = facade_to_light(&scene);
    if scene.exteriors.iter().all(|e| e.reflectance.is_none()) && facade.is_none() {
        return Ok(scene);
    }
    let file = scene.source.display().to_string();
    let entry = |i: usize, e: &Exterior| {
        if e.name == format!("exterior[{i}]") {
            e.name.clone()
        } else {
            let shown =
                crate::output::number::printable(&e.name, crate::output::number::ECHO_CHARS);
            format!("exterior \"{shown}\"")
        }
    };
    let site = Site::new(&scene)?;
    // Every face (side) to light, with the solids that can obstruct it; the first
    // estimates must fit the hard limit, which is checked before any of them is computed.
    let mut faces: Vec<FaceState> = Vec::new();
    // The exterior each face belongs to (usize::MAX for the room's notch walls).
    let mut owner: Vec<usize> = Vec::new();
    let mut first_work = 0.0;
    for (i, e) in scene.exteriors.iter().enumerate() {
        if e.reflectance.is_none() {
            continue;
        }
        for (poly, n) in sides(&e.solid) {
            let face = site.face(i, poly, n);
            first_work += face.work(&face.tris);
            faces.push(face);
            owner.push(i);
        }
        if faces.len() > MAX_FACES || first_work > FIRST_WORK_LIMIT {
            return Err(Error::scene(
                &file,
                entry(i, e),
                format!(
                    "the reflectance exteriors up to this one have {} faces to light, more \
                     than one load may compute (at most {MAX_FACES} faces and \
                     {FIRST_WORK_LIMIT:e} point × obstruction evaluations); give measured \
                     `luminance` values or fewer faces",
                    faces.len()
                ),
            ));
        }
    }
    // A non-convex room's notch walls, on their outer side, when a window lies in one
    // (the room's own facade seen through it).
    let exterior_faces = faces.len();
    if let Some((_, walls)) = &facade {
        for (_, (poly, n)) in walls {
            let face = site.face(usize::MAX, poly.clone(), *n);
            first_work += face.work(&face.tris);
            faces.push(face);
        }
        if faces.len() > MAX_FACES || first_work > FIRST_WORK_LIMIT {
            return Err(Error::scene(
                &file,
                "room",
                format!(
                    "the reflectance exteriors and the room's notch walls (its facade, seen \
                     through a window in a notch wall) have {} faces to light, more than one \
                     load may compute (at most {MAX_FACES} faces and {FIRST_WORK_LIMIT:e} \
                     point × obstruction evaluations)",
                    faces.len()
                ),
            ));
        }
    }
    // The first estimates, then refinements level by level over all the faces that have
    // not converged, while the budget lasts (breadth first: no face is refined twice
    // before every unconverged face has been refined once).
    for f in &mut faces {
        f.total = site.integrate(&f.tris, f.normal, &f.occluders);
        f.points = RULE_POINTS * f.tris.len();
    }
    let mut budget = REFINE_BUDGET;
    for _ in 0..MAX_LEVEL {
        for f in faces.iter_mut().filter(|f| !f.converged) {
            let finer: Vec<[DVec3; 3]> = f.tris.iter().flat_map(subdivide).collect();
            let cost = f.work(&finer);
            if cost > budget {
                continue;
            }
            budget -= cost;
            let next = site.integrate(&finer, f.normal, &f.occluders);
            f.points += RULE_POINTS * finer.len();
            let change = (next - f.total).abs();
            f.last_change = change / next.abs().max(f64::MIN_POSITIVE);
            f.converged = change <= REL_TOL * next.abs() || change <= f.floor;
            f.total = next;
            f.tris = finer;
        }
    }
    let (exchanged, left_out) = site.reveal_exchange(&scene, &owner, &faces, exchange_budget);
    if let Some(w) = left_out_warning(&scene, &owner, &left_out) {
        scene.warnings.push(w);
    }
    let mut lights: Vec<FaceLight> = faces
        .into_iter()
        .zip(exchanged.iter().copied().chain(std::iter::repeat(0.0)))
        .map(|(f, added)| FaceLight {
            illuminance: if f.area > 0.0 {
                f.total / f.area + added
            } else {
                0.0
            },
            last_change: f.last_change,
            points: f.points,
        })
        .collect();
    if let (Some((rho, walls)), Some(plan)) = (facade, scene.room.plan.as_mut()) {
        for ((k, _), light) in walls.iter().zip(&lights[exterior_faces..]) {
            plan.walls[*k].luminance = rho * light.illuminance / PI;
        }
    }
    lights.truncate(exterior_faces);
    let mut lights = lights.into_iter();
    let mut out = Vec::with_capacity(scene.exteriors.len());
    for e in std::mem::take(&mut scene.exteriors) {
        let Some(rho) = e.reflectance else {
            out.push(e);
            continue;
        };
        let lum = |l: Option<FaceLight>| rho * l.map_or(0.0, |l| l.illuminance) / PI;
        if e.solid.flat {
            out.push(Exterior {
                luminance: lum(lights.next()),
                luminance_back: lum(lights.next()),
                ..e
            });
            continue;
        }
        for f in 0..e.solid.faces.len() {
            // The face of a valid convex solid is a valid convex polygon.
            let solid = ConvexSolid::from_polygon(e.solid.face_points(f))
                .map_err(|p| Error::Runtime(format!("{}: face {f} as a polygon: {p:?}", e.name)))?;
            let l = lum(lights.next());
            out.push(Exterior {
                name: format!("{} face {f}", e.name),
                solid,
                luminance: l,
                luminance_back: l,
                reflectance: Some(rho),
            });
        }
    }
    scene.exteriors = out;
    Ok(scene)
}

/// A face (or side) to light: its polygon and the normal it receives light on.
type Side = (Vec<DVec3>, DVec3);

/// The facade reflectance and the notch walls that can be seen through a window in one
/// (their index in `RoomPlan::walls`, outer side: polygon and outward normal, see
/// [`Scene::facade`]); None when none can.
fn facade_to_light(scene: &Scene) -> Option<(f64, Vec<(usize, Side)>)> {
    let walls: Vec<(usize, Side)> = scene
        .facade()
        .iter()
        .map(|(k, s, _)| (*k, (s.face_points(0), s.faces[0].plane.normal)))
        .collect();
    let rho = scene.room.plan.as_ref()?.facade_reflectance.unwrap_or(0.0);
    (!walls.is_empty()).then_some((rho, walls))
}

/// A group of touching exterior faces whose exchange was left out (they keep the first
/// reflection).
struct LeftOut {
    /// Its number of sides.
    sides: usize,
    /// Its first face (index in the faces being lit).
    first: usize,
    /// More than [`MAX_EXCHANGE_SIDES`] sides; otherwise past the work bound.
    too_many: bool,
}

/// The warning for the groups `left_out` (faces owned by `owner`'s exteriors of `scene`),
/// or None when every group was exchanged.
fn left_out_warning(scene: &Scene, owner: &[usize], left_out: &[LeftOut]) -> Option<String> {
    let first = left_out.first()?;
    let too_many = left_out.iter().filter(|g| g.too_many).count();
    let sides: usize = left_out.iter().map(|g| g.sides).sum();
    let name = crate::output::number::printable(
        &scene.exteriors[owner[first.first]].name,
        crate::output::number::ECHO_CHARS,
    );
    Some(format!(
        "exterior light: {} group(s) of touching exterior faces ({sides} sides in all, the \
         first \"{name}\") keep the first reflection of their sky and ground light: the \
         light they send each other is left out, so their luminances are too low ({too_many} \
         group(s) of more than {MAX_EXCHANGE_SIDES} sides, {} past the exchange's work bound \
         of {EXCHANGE_BUDGET:e} point evaluations per load)",
        left_out.len(),
        left_out.len() - too_many
    ))
}

/// Points per triangle of [`RULE`].
const RULE_POINTS: usize = 7;

/// One face (side) being averaged.
struct FaceState {
    /// The polygon (anticlockwise seen from the side it receives light on).
    poly: Vec<DVec3>,
    /// The triangles of the current level.
    tris: Vec<[DVec3; 3]>,
    /// The normal it receives light on.
    normal: DVec3,
    /// The cube scene's solids that can obstruct it (some vertex in front of its plane).
    occluders: Vec<u32>,
    /// Its area, and the absolute floor of the convergence test.
    area: f64,
    floor: f64,
    /// ∫ E dA at the current level.
    total: f64,
    last_change: f64,
    converged: bool,
    points: usize,
}

impl FaceState {
    /// The work of integrating over `tris`: points × (obstructions + 1).
    fn work(&self, tris: &[[DVec3; 3]]) -> f64 {
        (RULE_POINTS * tris.len() * (self.occluders.len() + 1)) as f64
    }
}

/// The faces (or, for a flat polygon, its two sides) of a solid with the outward normal of
/// each: the normal the face receives light on.
fn sides(solid: &ConvexSolid) -> Vec<(Vec<DVec3>, DVec3)> {
    if solid.flat {
        let poly = solid.face_points(0);
        let n = solid.faces[0].plane.normal;
        return vec![(poly.clone(), n), (poly, -n)];
    }
    (0..solid.faces.len())
        .map(|f| (solid.face_points(f), solid.faces[f].plane.normal))
        .collect()
}

impl Site {
    fn new(scene: &Scene) -> Result<Self> {
        // The exteriors are still as given (solids unsplit): they obstruct as they are.
        let cube = crate::metrics::vsc::site_in_sky_cube(
            scene,
            scene.sky,
            Some(scene.ground_reflectance),
        )?;
        let vertices = cube
            .objects
            .iter()
            .map(|o| o.solid.vertices.clone())
            .collect();
        Ok(Site {
            packed: DirectScene::new(&cube),
            e_h: scene.sky.horizontal_illuminance(),
            vertices,
            tol: 1e-9 * crate::geometry::diameter(&cube.room.solid.vertices),
        })
    }

    /// The state of face `poly` (normal `n`) of exterior `i` before any estimate. Its
    /// obstructions are the solids with a vertex in front of its plane: a solid wholly on
    /// or behind the plane lies below the horizon of every point of the face and hides
    /// nothing there (the face's own solid is one of them).
    fn face(&self, _i: usize, poly: Vec<DVec3>, n: DVec3) -> FaceState {
        let tris: Vec<[DVec3; 3]> = (1..poly.len() - 1)
            .map(|k| [poly[0], poly[k], poly[k + 1]])
            .collect();
        let area: f64 = tris.iter().map(tri_area).sum();
        let d0 = n.dot(poly[0]);
        let occluders = (0..self.vertices.len() as u32)
            .filter(|&k| {
                self.vertices[k as usize]
                    .iter()
                    .any(|v| n.dot(*v) - d0 > self.tol)
            })
            .collect();
        let mut poly = poly;
        if crate::geometry::newell_normal(&poly).dot(n) < 0.0 {
            poly.reverse();
        }
        FaceState {
            poly,
            tris,
            normal: n,
            occluders,
            area,
            floor: 1e-12 * self.e_h * area,
            total: 0.0,
            last_change: f64::INFINITY,
            converged: false,
            points: 0,
        }
    }

    /// The average illuminance over the convex polygon `poly` on its side of normal `n`,
    /// refined as the module doc says, alone (for tests).
    #[cfg(test)]
    fn face_average(&self, poly: &[DVec3], n: DVec3) -> FaceLight {
        let mut f = self.face(0, poly.to_vec(), n);
        f.total = self.integrate(&f.tris, n, &f.occluders);
        f.points = RULE_POINTS * f.tris.len();
        for _ in 0..MAX_LEVEL {
            let finer: Vec<[DVec3; 3]> = f.tris.iter().flat_map(subdivide).collect();
            let next = self.integrate(&finer, n, &f.occluders);
            f.points += RULE_POINTS * finer.len();
            let change = (next - f.total).abs();
            f.last_change = change / next.abs().max(f64::MIN_POSITIVE);
            f.total = next;
            f.tris = finer;
            if change <= REL_TOL * next.abs() || change <= f.floor {
                break;
            }
        }
        FaceLight {
            illuminance: f.total / f.area,
            last_change: f.last_change,
            points: f.points,
        }
    }

    /// ∫ E dA over the triangles by [`RULE`] with the given obstructions, the triangles
    /// in parallel.
    fn integrate(&self, tris: &[[DVec3; 3]], n: DVec3, occluders: &[u32]) -> f64 {
        integrate_with(tris, |p| {
            evaluate_sample(&self.packed, p, n, occluders, &[]).total()
        })
    }
}

impl Site {
    /// The light touching exterior faces add to each other: per face (in `faces` order; 0
    /// outside the groups of [`touching_groups`] up to [`MAX_EXCHANGE_SIDES`]), the added
    /// mean illuminance E − E¹ that solves E_a = E¹_a + Σ_b F̄_ab ρ_b E_b over a group,
    /// where E¹ is the first reflection's (sky and ground) and F̄_ab the mean over side a of
    /// its configuration factor to side b, past the site's other solids cut to b's front:
    /// the kernel with side b as its one window under a uniform sky of 1/π (so its result
    /// is b's configuration factor), integrated over a's fan triangles subdivided
    /// [`EXCHANGE_LEVEL`] times by [`RULE`]. Groups are computed in order while their work
    /// fits what is left of `budget` ([`EXCHANGE_BUDGET`]); a group past it, or of more than
    /// [`MAX_EXCHANGE_SIDES`] sides, keeps the first reflection and is returned as left out
    /// (when two of its sides face each other: otherwise there is nothing to exchange).
    fn reveal_exchange(
        &self,
        scene: &Scene,
        owner: &[usize],
        faces: &[FaceState],
        mut budget: f64,
    ) -> (Vec<f64>, Vec<LeftOut>) {
        let mut added = vec![0.0; faces.len()];
        let mut left_out = Vec::new();
        let groups = touching_groups(owner.len(), |i| &faces[i].poly);
        // The site's solids: the room's pieces, then one per exterior in scene order.
        let site_solids: Vec<&ConvexSolid> = scene
            .room
            .outside_solids()
            .into_iter()
            .chain(scene.exteriors.iter().map(|e| &e.solid))
            .collect();
        let first_exterior = site_solids.len() - scene.exteriors.len();
        let points = RULE_POINTS as f64 * 4f64.powi(EXCHANGE_LEVEL as i32);
        // Whether sides a and b (of different exteriors) see each other: each has a vertex
        // in front of the other's plane (never two sides of one polygon, or two faces of
        // one convex solid).
        let sees = |a: usize, b: usize| {
            let (fa, fb) = (&faces[a], &faces[b]);
            let (da, db) = (fa.normal.dot(fa.poly[0]), fb.normal.dot(fb.poly[0]));
            owner[a] != owner[b]
                && fb.poly.iter().any(|v| fa.normal.dot(*v) - da > self.tol)
                && fa.poly.iter().any(|v| fb.normal.dot(*v) - db > self.tol)
        };
        for members in &groups {
            let m = members.len();
            if m > MAX_EXCHANGE_SIDES {
                if members.iter().any(|&a| members.iter().any(|&b| sees(a, b))) {
                    left_out.push(LeftOut {
                        sides: m,
                        first: members[0],
                        too_many: true,
                    });
                }
                continue;
            }
            let mut f = vec![0.0; m * m];
            // A path from one face of the group to another stays in their convex hull: only
            // solids that reach its bounding box can block one.
            let (lo, hi) = members.iter().flat_map(|&i| faces[i].poly.iter()).fold(
                (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
                |(lo, hi), v| (lo.min(*v), hi.max(*v)),
            );
            let (lo, hi) = (lo - DVec3::splat(self.tol), hi + DVec3::splat(self.tol));
            let near: Vec<usize> = (0..site_solids.len())
                .filter(|&k| {
                    let (a, b) = site_solids[k].bounds();
                    (a - hi).max_element() <= 0.0 && (lo - b).max_element() <= 0.0
                })
                .collect();
            let facing_of =
                |b: usize| -> Vec<usize> { (0..m).filter(|&ia| sees(members[ia], b)).collect() };
            let facing: Vec<Vec<usize>> = members.iter().map(|&b| facing_of(b)).collect();
            // The work, counted as the first reflection's is: points × (occluders + 1).
            let work: f64 = facing
                .iter()
                .zip(members)
                .map(|(fs, _)| {
                    fs.iter()
                        .map(|&ia| {
                            let fan = (faces[members[ia]].poly.len() - 2) as f64;
                            fan * points * (near.len() + 1) as f64
                        })
                        .sum::<f64>()
                })
                .sum();
            if work > budget {
                left_out.push(LeftOut {
                    sides: m,
                    first: members[0],
                    too_many: false,
                });
                continue;
            }
            budget -= work;
            for (ib, &b) in members.iter().enumerate() {
                let fb = &faces[b];
                let db = fb.normal.dot(fb.poly[0]);
                let facing = &facing[ib];
                if facing.is_empty() {
                    continue;
                }
                // Side b as the one window of a scene of uniform sky 1/π (so the kernel's
                // result is b's configuration factor), whose occluders are the site's
                // solids cut to b's front: the kernel takes an occluder to lie between the
                // point and the window, which a solid reaching behind b's plane (the room
                // behind the glass, beside a jamb) does not.
                let mut emit = self.packed.clone();
                emit.windows.clear();
                emit.window_uv.clear();
                emit.solids.clear();
                emit.planes.clear();
                emit.edges.clear();
                emit.push_window(&fb.poly, fb.normal, 1.0, None);
                emit.sky = crate::sky::Sky {
                    model: crate::sky::SkyModel::Uniform,
                    luminance: 1.0 / PI,
                };
                emit.ground_luminance = 1.0 / PI;
                let plane = crate::geometry::Plane {
                    normal: fb.normal,
                    offset: db,
                };
                // (site solid, index in `emit`) of each occluder kept.
                let mut kept: Vec<(usize, u32)> = Vec::new();
                for &k in &near {
                    let solid = site_solids[k];
                    if k == first_exterior + owner[b] {
                        continue;
                    }
                    let front = match crate::geometry::split::split(solid, plane, self.tol) {
                        Ok([_, Some(front)]) => front,
                        Ok([_, None]) => continue,
                        // A cut through a near-degenerate corner: keep it whole (it then
                        // hides at least what it hides; the exchange is a small share).
                        Err(_) => solid.clone(),
                    };
                    kept.push((k, emit.solids.len() as u32));
                    emit.push_parts(&crate::direct::SolidParts::of(&front, u32::MAX), 0.0);
                }
                emit.interior_count = emit.solids.len() as u32;
                for &ia in facing {
                    let a = members[ia];
                    let fa = &faces[a];
                    let occ: Vec<u32> = kept
                        .iter()
                        .filter(|(k, _)| *k != first_exterior + owner[a])
                        .map(|(_, i)| *i)
                        .collect();
                    let mut tris: Vec<[DVec3; 3]> = (1..fa.poly.len() - 1)
                        .map(|k| [fa.poly[0], fa.poly[k], fa.poly[k + 1]])
                        .collect();
                    for _ in 0..EXCHANGE_LEVEL {
                        tris = tris.iter().flat_map(subdivide).collect();
                    }
                    let integral = integrate_with(&tris, |p| {
                        crate::direct::evaluate_window(&emit, 0, p, fa.normal, &occ, &[]).total()
                    });
                    f[ia * m + ib] = integral / fa.area;
                }
            }
            let e1: Vec<f64> = members
                .iter()
                .map(|&i| faces[i].total / faces[i].area)
                .collect();
            let rho: Vec<f64> = members
                .iter()
                .map(|&i| scene.exteriors[owner[i]].reflectance.unwrap_or(0.0))
                .collect();
            // E = E¹ + F (ρ ⊙ E): a contraction (ρ < 1, each row of F at most a
            // hemisphere), iterated to round-off.
            let mut e = e1.clone();
            for _ in 0..EXCHANGE_ITERATIONS {
                let next: Vec<f64> = (0..m)
                    .map(|a| e1[a] + (0..m).map(|b| f[a * m + b] * rho[b] * e[b]).sum::<f64>())
                    .collect();
                let change = next
                    .iter()
                    .zip(&e)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
                let scale = next.iter().cloned().fold(0.0, f64::max);
                e = next;
                if change <= 1e-15 * scale {
                    break;
                }
            }
            for (k, &i) in members.iter().enumerate() {
                added[i] = e[k] - e1[k];
            }
        }
        (added, left_out)
    }
}

/// The exterior faces (sides) `0..count` in groups that touch: two are in one group when
/// they share a corner (the same coordinates), directly or through others. Groups of one
/// are left out.
fn touching_groups<'a>(count: usize, poly: impl Fn(usize) -> &'a Vec<DVec3>) -> Vec<Vec<usize>> {
    let mut parent: Vec<usize> = (0..count).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let mut first_at: std::collections::HashMap<[u64; 3], usize> = Default::default();
    for i in 0..count {
        for v in poly(i) {
            // + 0.0 makes −0 and 0 one key.
            let key = [
                (v.x + 0.0).to_bits(),
                (v.y + 0.0).to_bits(),
                (v.z + 0.0).to_bits(),
            ];
            match first_at.get(&key) {
                Some(&j) => {
                    let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                    parent[a] = b;
                }
                None => {
                    first_at.insert(key, i);
                }
            }
        }
    }
    let mut groups: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for i in 0..count {
        let r = root(&mut parent, i);
        groups.entry(r).or_default().push(i);
    }
    groups.into_values().filter(|g| g.len() > 1).collect()
}

/// The most sides a group of touching exterior faces may have for their exchange to be
/// computed (a thick wall's opening has 8; a larger group, such as a mesh building's
/// faces, keeps the first reflection).
pub const MAX_EXCHANGE_SIDES: usize = 64;

/// Subdivision levels of a side's fan triangles for the reveals' exchange (4^k triangles
/// each, 7 points per triangle).
pub const EXCHANGE_LEVEL: u32 = 2;

/// The most work the exchange of touching faces may take in one load, counted as
/// [`FIRST_WORK_LIMIT`] is (points × (occluders + 1); about two seconds on one core here):
/// an opening's reveals take about 2e4, so a scene with more than about a hundred openings,
/// or with large concave mesh buildings, keeps the first reflection for the groups past it.
pub const EXCHANGE_BUDGET: f64 = 2e6;

/// Most iterations of the reveals' exchange (it converges geometrically, by ρ · F per
/// iteration: a few dozen suffice).
const EXCHANGE_ITERATIONS: usize = 1000;

/// ∫ g dA over the triangles by [`RULE`], the triangles in parallel.
fn integrate_with(tris: &[[DVec3; 3]], g: impl Fn(DVec3) -> f64 + Sync) -> f64 {
    use rayon::prelude::*;
    tris.par_iter()
        .map(|t| {
            let mut sum = 0.0;
            for &(a, b, w) in &RULE {
                for (ca, cb, cc) in [(a, b, b), (b, a, b), (b, b, a)] {
                    sum += w * g(t[0] * ca + t[1] * cb + t[2] * cc);
                    // The centroid appears once.
                    if a == b {
                        break;
                    }
                }
            }
            sum * tri_area(t)
        })
        .sum()
}

/// The area of a triangle.
fn tri_area(t: &[DVec3; 3]) -> f64 {
    0.5 * (t[1] - t[0]).cross(t[2] - t[0]).length()
}

/// A triangle's four midpoint sub-triangles.
fn subdivide(t: &[DVec3; 3]) -> [[DVec3; 3]; 4] {
    let (a, b, c) = (t[0], t[1], t[2]);
    let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
    [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rule_integrates_quintics_exactly() {
        // ∫ x^5 over the unit right triangle (0,0),(1,0),(0,1) = 1/42.
        let t = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let mut sum = 0.0;
        for &(a, b, w) in &RULE {
            for (ca, cb, cc) in [(a, b, b), (b, a, b), (b, b, a)] {
                let p = t[0] * ca + t[1] * cb + t[2] * cc;
                sum += w * p.x.powi(5);
                if a == b {
                    break;
                }
            }
        }
        let got = sum * tri_area(&t);
        assert!((got - 1.0 / 42.0).abs() < 1e-12, "{got}");
    }

    #[test]
    fn weights_sum_to_one() {
        let s: f64 = RULE
            .iter()
            .map(|&(a, b, w)| if a == b { w } else { 3.0 * w })
            .sum();
        assert!((s - 1.0).abs() < 1e-12, "{s}");
    }

    #[test]
    fn an_exchange_past_its_work_bound_is_said() {
        // A window in a 0.3 m wall: its four reveals touch and light each other.
        let text = "[room]\nbox = { min = [0, 0, 0], max = [6, 4, 3] }\nreflectance = 0.5\n\
             wall_thickness = 0.3\n\
             [[window]]\npolygon = [[2, 0, 1], [4, 0, 1], [4, 0, 2], [2, 0, 2]]\n";
        let s = crate::scene::parse_str(text, std::path::Path::new("x.toml")).unwrap();
        assert!(s.warnings.is_empty(), "{:?}", s.warnings);
        let lit = resolve_within(s.clone(), EXCHANGE_BUDGET).unwrap();
        let total = |s: &Scene| {
            s.exteriors
                .iter()
                .map(|e| e.luminance + e.luminance_back)
                .sum::<f64>()
        };
        // With no work allowed the group keeps its first reflection, darker, and says so.
        let bounded = resolve_within(s, 0.0).unwrap();
        assert!(
            total(&bounded) < total(&lit),
            "{} {}",
            total(&bounded),
            total(&lit)
        );
        assert_eq!(bounded.warnings.len(), 1, "{:?}", bounded.warnings);
        let w = &bounded.warnings[0];
        assert!(
            w.contains("1 group(s) of touching exterior faces (8 sides in all, the first \"window[0] reveal 0\")")
                && w.contains("0 group(s) of more than 64 sides, 1 past the exchange's work bound"),
            "{w}"
        );
    }

    #[test]
    fn an_obstructed_face_converges() {
        // Building a's face x = 30 faces a taller, wider block 4 m away: shadow edges of
        // the block's silhouette move across the face's illuminance.
        let text = "[ground]\nreflectance = 0.2\n\
             [room]\nbox = { min = [0, 0, 0], max = [6, 4, 3] }\nreflectance = 0.5\n\
             [[window]]\npolygon = [[2, 0, 1], [4, 0, 1], [4, 0, 2], [2, 0, 2]]\n\
             [[exterior]]\nname = \"a\"\nbox = { min = [20, 0, 0], max = [30, 10, 8] }\n\
             luminance = 1\n\
             [[exterior]]\nname = \"c\"\nbox = { min = [34, -5, 0], max = [44, 12, 12] }\n\
             luminance = 1\n";
        let s = crate::scene::parse_str(text, std::path::Path::new("x.toml")).unwrap();
        let site = Site::new(&s).unwrap();
        let face = [
            DVec3::new(30.0, 0.0, 0.0),
            DVec3::new(30.0, 10.0, 0.0),
            DVec3::new(30.0, 10.0, 8.0),
            DVec3::new(30.0, 0.0, 8.0),
        ];
        let light = site.face_average(&face, DVec3::X);
        eprintln!("obstructed face: {light:?}");
        assert!(light.last_change <= REL_TOL, "{light:?}");
    }

    #[test]
    fn exterior_roof_sees_the_whole_sky() {
        let text = "[room]\nbox = { min = [0, 0, 0], max = [6, 4, 3] }\nreflectance = 0.5\n\
             [[window]]\npolygon = [[2, 0, 1], [4, 0, 1], [4, 0, 2], [2, 0, 2]]\n\
             [[exterior]]\nname = \"b\"\nbox = { min = [0, -30, 0], max = [6, -20, 5] }\n\
             reflectance = 0.5\n";
        let s = crate::scene::parse_str(text, std::path::Path::new("x.toml")).unwrap();
        assert_eq!(s.exteriors.len(), 6);
        let roof = s
            .exteriors
            .iter()
            .find(|e| e.solid.faces[0].plane.normal.z.abs() > 0.9 && e.solid.vertices[0].z > 4.0)
            .unwrap();
        // Uniform sky 1000 cd/m², whole hemisphere: E = π·1000, L = ρ·1000.
        assert!(
            (roof.luminance - 500.0).abs() < 1e-6 * 500.0,
            "{}",
            roof.luminance
        );
    }
}
