//! Non-convex rooms: a plan (a simple polygon in x-y: L-, T-, U-shaped, with any angles)
//! extruded from a flat floor to a ceiling in one plane (level, or sloped as under a
//! mono-pitch roof), given as `[room] plan` (level) or as a mesh of that shape. Over the
//! hull the same plane bounds the notches, so each notch piece is a convex prism with the
//! same sloped top: the construction below holds unchanged.
//!
//! The kernels, the G-buffer and the patches work in one convex room. A non-convex room is
//! computed as its plan's **convex hull** with the hull's **notches** (the parts of it
//! outside the plan) filled by opaque interior blocks, each notch cut into convex prisms.
//! This is exact, not a model: the blocks' sides are the room's notch walls, seen from
//! inside exactly as the walls are; a block's faces on the hull's boundary lie against the
//! hull's faces (the patches drop such contact parts), and nothing inside the room can see
//! past a block, so every direct and interreflected value at a point of the room is the
//! room's own. Points, cameras and objects in a notch are refused as inside an object.
//!
//! A room mesh may also have a ceiling in several planes (a height field over the plan:
//! gables, hips): the hull's top is then level at the ceiling's highest point, and the
//! space between the ceiling and that top is filled by one convex **attic block** over
//! each ceiling face ([`from_roof`]), exact for the same reason. The ceiling may step
//! (a dormer's flat roof above a slope): the step's face is then the exposed part of the
//! lower face's attic block's side, which has the walls' reflectance.
//!
//! Windows in a notch wall see the room's own facade (see [`cut_notches`]). Under a ceiling
//! in several planes the "notch walls" are all the room's faces inside its hull (see
//! [`facade_faces`]: ceiling faces below the top, walls up to the ceiling, steps' faces),
//! and a window in one of them sees the others from outside. Windows over a notch or over
//! an attic block are refused, as are split levels and overhangs.

use super::mesh::{self, ClosedMesh};
use super::model::{NotchWall, Object, RoomPlan, VERTICAL_TOL};
use super::parse::{fmt_num, fmt_point};
use super::validate::Msg;
use crate::geometry::polygon::{area2, clip_halfplane, convex_hull};
use crate::geometry::split::split;
use crate::geometry::ConvexSolid;
use glam::{DVec2, DVec3};
use std::collections::HashMap;

/// A room's shape from its plan: the convex solid the kernels work in (the plan's convex
/// hull, extruded) and, for a non-convex plan, the plan itself.
pub(super) struct PlanShape {
    /// The hull's prism.
    pub hull: ConvexSolid,
    /// None when the plan is convex (the room is then an ordinary convex room).
    pub plan: Option<RoomPlan>,
}

/// The shape of a room with plan `corners` (either winding) from `floor` to `ceiling`,
/// with length tolerance `tol`.
pub(super) fn from_corners(
    corners: &[DVec2],
    floor: f64,
    (ceiling, slope): (f64, DVec2),
    tol: f64,
) -> Msg<PlanShape> {
    if corners.len() < 3 {
        return Err(format!(
            "plan: a plan needs at least 3 corners, found {}",
            corners.len()
        ));
    }
    let top = |q: DVec2| ceiling + slope.dot(q);
    // The lowest height over the plan is at a corner (the ceiling is a plane).
    let height = corners
        .iter()
        .map(|&q| top(q) - floor)
        .fold(f64::INFINITY, f64::min);
    if height <= tol || height.is_nan() {
        return Err(format!(
            "height: the ceiling must lie above the floor (height {} m)",
            fmt_num(height)
        ));
    }
    let mut ring = corners.to_vec();
    if area2(&ring) < 0.0 {
        ring.reverse();
    }
    let ring = without_straight_corners(ring).map_err(|m| format!("plan: {m}"))?;
    let pieces = prisms(&ring, floor, &top).map_err(|m| format!("plan: {m}"))?;
    let hull = convex_hull(ring.clone());
    let hull_prism = prism(&hull, floor, &top).map_err(|m| format!("plan: {m}"))?;
    if hull.len() == ring.len() {
        return Ok(PlanShape {
            hull: hull_prism,
            plan: None,
        });
    }
    let mut notches = Vec::new();
    let mut walls = Vec::new();
    for notch in notch_polygons(&ring, &hull, tol) {
        notches.extend(prisms(&notch, floor, &top).map_err(|m| format!("plan: a notch: {m}"))?);
        walls.extend(notch_walls(&notch, floor, &top).map_err(|m| format!("plan: a notch: {m}"))?);
    }
    Ok(PlanShape {
        hull: hull_prism,
        plan: Some(RoomPlan {
            corners: ring,
            floor,
            ceiling,
            ceiling_slope: slope,
            pieces,
            notches,
            attics: Vec::new(),
            roof: Vec::new(),
            walls,
            facade_reflectance: None,
        }),
    })
}

/// The shape of a room with plan `corners` (either winding) from `floor` up to a ceiling
/// in more than one plane, given by its faces `roof` (convex polygons facing up that cover
/// the plan once seen from above; see [`mesh_plan`]), with length tolerance `tol`.
///
/// The hull is the plan's convex hull extruded from the floor to the ceiling's highest
/// point, level. What of it lies outside the room is the notches (prisms from the floor
/// to that top, as under a level ceiling) and, over each ceiling face below the top, the
/// block from the face up to the top (an **attic block**: convex, as it lies above one
/// plane, below another, over a convex polygon). Seen from inside, an attic block's
/// bottom is exactly that ceiling face; its other faces lie against the hull, against
/// the notch blocks or against each other, except where the ceiling steps up from its
/// face to a higher one beside it: there the part of its vertical side between the two
/// is the step's face (the other block covers the rest of that side). The room's own
/// pieces are the prisms from the floor up to each ceiling face.
pub(super) fn from_roof(
    corners: &[DVec2],
    floor: f64,
    roof: Vec<Vec<DVec3>>,
    tol: f64,
) -> Msg<PlanShape> {
    let (low, top) = roof
        .iter()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v.z), b.max(v.z))
        });
    if low - floor <= tol || low.is_nan() {
        return Err(format!(
            "height: the ceiling must lie above the floor everywhere (its lowest point is {} \
             m above it)",
            fmt_num(low - floor)
        ));
    }
    let mut ring = corners.to_vec();
    if area2(&ring) < 0.0 {
        ring.reverse();
    }
    let ring = without_straight_corners(ring).map_err(|m| format!("plan: {m}"))?;
    let level = |_: DVec2| top;
    let hull = convex_hull(ring.clone());
    let hull_prism = prism(&hull, floor, &level).map_err(|m| format!("plan: {m}"))?;
    let mut pieces = Vec::with_capacity(roof.len());
    let mut attics = Vec::new();
    let mut faces = Vec::with_capacity(roof.len());
    for mut face in roof {
        let foot: Vec<DVec2> = face.iter().map(|v| v.truncate()).collect();
        if area2(&foot) < 0.0 {
            face.reverse();
        }
        pieces.push(prism_under(&face, floor).map_err(|m| format!("ceiling: {m}"))?);
        if face.iter().any(|v| top - v.z > tol) {
            attics.push(attic_over(&face, top, tol).map_err(|m| format!("ceiling: {m}"))?);
        }
        faces.push(face);
    }
    let mut notches = Vec::new();
    for notch in notch_polygons(&ring, &hull, tol) {
        notches.extend(prisms(&notch, floor, &level).map_err(|m| format!("plan: a notch: {m}"))?);
    }
    // The room's faces inside the hull: its facade there, and the faces that may hold a
    // window besides the hull's own.
    let walls = facade_faces(&hull, &faces, floor, top, tol)?;
    Ok(PlanShape {
        hull: hull_prism,
        plan: Some(RoomPlan {
            corners: ring,
            floor,
            ceiling: top,
            ceiling_slope: DVec2::ZERO,
            pieces,
            notches,
            attics,
            roof: faces,
            walls,
            facade_reflectance: None,
        }),
    })
}

/// The prism from `floor` up to the convex polygon `top` (anticlockwise seen from above),
/// its top exactly those corners (a ceiling face's, so that the prism meets the attic
/// block above it exactly).
fn prism_under(top: &[DVec3], floor: f64) -> Msg<ConvexSolid> {
    let n = top.len() as u32;
    let vertices: Vec<DVec3> = top
        .iter()
        .map(|v| v.truncate().extend(floor))
        .chain(top.iter().copied())
        .collect();
    let mut faces = vec![(0..n).rev().collect::<Vec<u32>>(), (n..2 * n).collect()];
    for i in 0..n {
        let j = (i + 1) % n;
        faces.push(vec![i, j, n + j, n + i]);
    }
    ConvexSolid::from_faces(vertices, faces).map_err(|e| e.to_string())
}

/// The block over the convex ceiling face `face` (anticlockwise seen from above) up to the
/// level `top`: its bottom exactly the face's corners, and a corner that lies within `tol`
/// of the top shared by both (a wedge under a ridge has no side there).
fn attic_over(face: &[DVec3], top: f64, tol: f64) -> Msg<ConvexSolid> {
    let n = face.len();
    let mut vertices: Vec<DVec3> = face.to_vec();
    let upper: Vec<u32> = (0..n)
        .map(|i| {
            if top - face[i].z <= tol {
                i as u32
            } else {
                vertices.push(face[i].truncate().extend(top));
                vertices.len() as u32 - 1
            }
        })
        .collect();
    let mut faces = vec![(0..n as u32).rev().collect::<Vec<u32>>(), upper.clone()];
    for i in 0..n {
        let j = (i + 1) % n;
        let mut side = vec![i as u32, j as u32, upper[j], upper[i]];
        side.dedup();
        if side.len() > 1 && side.first() == side.last() {
            side.pop();
        }
        if side.len() >= 3 {
            faces.push(side);
        }
    }
    ConvexSolid::from_faces(vertices, faces).map_err(|e| e.to_string())
}

/// Under a ceiling in several planes: the room's faces that lie inside its hull (in no
/// face of the hull `hull`), each a convex polygon wound anticlockwise seen from outside
/// the room (its first plane's normal points out of the room): the ceiling faces `faces`
/// below the hull's level `top`, the walls on the plan's edges off the hull (from `floor`
/// up to the ceiling over the edge) and the steps' faces (the part of a ceiling face's
/// side above the lower ceiling beside it). Parts in one plane that share an edge are
/// merged where their union is convex (a wall under a gable's ridge is one pentagon).
/// These are the room's own facade seen through a window in one of them, and the faces
/// such windows may lie in.
fn facade_faces(
    hull: &[DVec2],
    faces: &[Vec<DVec3>],
    floor: f64,
    top: f64,
    tol: f64,
) -> Msg<Vec<NotchWall>> {
    let on_line = |a: DVec2, b: DVec2, q: DVec2| {
        let e = (b - a).normalize_or_zero();
        e.perp_dot(q - a).abs() <= tol
    };
    let on_hull = |a: DVec2, b: DVec2| {
        (0..hull.len()).any(|k| {
            let (h0, h1) = (hull[k], hull[(k + 1) % hull.len()]);
            on_line(h0, h1, a) && on_line(h0, h1, b)
        })
    };
    // A ceiling face's height over the plan point q (its plane; faces are not vertical).
    let height = |face: &[DVec3], q: DVec2| {
        let n = crate::geometry::newell_normal(face);
        let o = face[0];
        o.z - (n.x * (q.x - o.x) + n.y * (q.y - o.y)) / n.z
    };
    let mut parts: Vec<Vec<DVec3>> = faces
        .iter()
        .filter(|f| f.iter().any(|v| top - v.z > tol))
        .cloned()
        .collect();
    for (i, face) in faces.iter().enumerate() {
        for e in 0..face.len() {
            let (a, b) = (face[e], face[(e + 1) % face.len()]);
            let (pa, pb) = (a.truncate(), b.truncate());
            let len = (pb - pa).length();
            if len <= tol || on_hull(pa, pb) {
                continue;
            }
            let u = (pb - pa) / len;
            // The stretches of the edge that other ceiling faces' edges run along, with
            // the face whose edge it is.
            let mut beside: Vec<(f64, f64, usize)> = Vec::new();
            for (j, other) in faces.iter().enumerate().filter(|&(j, _)| j != i) {
                for k in 0..other.len() {
                    let (c, d) = (other[k].truncate(), other[(k + 1) % other.len()].truncate());
                    if !(on_line(pa, pb, c) && on_line(pa, pb, d)) {
                        continue;
                    }
                    let (tc, td) = (u.dot(c - pa) / len, u.dot(d - pa) / len);
                    let (lo, hi) = (tc.min(td).max(0.0), tc.max(td).min(1.0));
                    if (hi - lo) * len > tol {
                        beside.push((lo, hi, j));
                    }
                }
            }
            let mut cuts: Vec<f64> = vec![0.0, 1.0];
            cuts.extend(beside.iter().flat_map(|&(lo, hi, _)| [lo, hi]));
            cuts.sort_by(f64::total_cmp);
            cuts.dedup_by(|x, y| (*x - *y) * len <= tol);
            let at = |t: f64| pa + (pb - pa) * t;
            for w in cuts.windows(2) {
                let mid = 0.5 * (w[0] + w[1]);
                // Below the face's side: the floor on the plan's boundary, the lower
                // ceiling beside it inside the plan.
                let below = beside
                    .iter()
                    .find(|&&(lo, hi, _)| lo <= mid && mid <= hi)
                    .map(|&(_, _, j)| j);
                let lower = |t: f64| below.map_or(floor, |j| height(&faces[j], at(t)));
                let upper = |t: f64| a.z + (b.z - a.z) * t;
                let (mut t0, mut t1) = (w[0], w[1]);
                let (d0, d1) = (upper(t0) - lower(t0), upper(t1) - lower(t1));
                if d0 <= tol && d1 <= tol {
                    continue;
                }
                // Where the two cross, only the part with the face above.
                if d0 < 0.0 {
                    t0 += (t1 - t0) * d0 / (d0 - d1);
                } else if d1 < 0.0 {
                    t1 = t0 + (t1 - t0) * d0 / (d0 - d1);
                }
                let mut poly = vec![
                    at(t0).extend(lower(t0)),
                    at(t1).extend(lower(t1)),
                    at(t1).extend(upper(t1)),
                    at(t0).extend(upper(t0)),
                ];
                poly.dedup_by(|x, y| (*x - *y).length() <= tol);
                if poly.len() > 2 && (poly[0] - poly[poly.len() - 1]).length() <= tol {
                    poly.pop();
                }
                if poly.len() >= 3 {
                    parts.push(poly);
                }
            }
        }
    }
    merge_coplanar(&mut parts, tol);
    parts
        .into_iter()
        .map(|poly| {
            let solid = ConvexSolid::from_polygon(poly)
                .map_err(|p| format!("ceiling: a face of the room inside its hull: {p:?}"))?;
            Ok(NotchWall {
                solid,
                luminance: 0.0,
            })
        })
        .collect()
}

/// Merges the convex polygons `parts` (each anticlockwise seen from its normal) that lie
/// in one plane, facing the same way, and share an edge, wherever their union is convex
/// (its convex hull has the two areas' sum). Corners are kept as they are (the hull is
/// taken over their indices). Each part takes in its neighbours one by one, rescanning
/// after each (its grown outline may now join others), in passes until one changes
/// nothing: work about quadratic in the parts, not cubic, for a finely triangulated
/// ceiling of a mesh's ≤ 1 024 faces.
fn merge_coplanar(parts: &mut Vec<Vec<DVec3>>, tol: f64) {
    let plane = |p: &[DVec3]| {
        let n = crate::geometry::newell_normal(p).normalize();
        (n, n.dot(p[0]))
    };
    let planes: Vec<(DVec3, f64)> = parts.iter().map(|p| plane(p)).collect();
    let mut alive = vec![true; parts.len()];
    // The union of parts i and j when it is one convex polygon.
    let union = |a: &[DVec3], b: &[DVec3], n: DVec3| -> Option<Vec<DVec3>> {
        let shared = a
            .iter()
            .filter(|v| b.iter().any(|w| (**v - *w).length() <= tol))
            .count();
        if shared < 2 {
            return None;
        }
        let pts: Vec<DVec3> = a.iter().chain(b).copied().collect();
        let e1 = (pts[1] - pts[0]).normalize();
        let e2 = n.cross(e1);
        let flat: Vec<DVec2> = pts
            .iter()
            .map(|v| DVec2::new((*v - pts[0]).dot(e1), (*v - pts[0]).dot(e2)))
            .collect();
        let straight =
            |o: DVec2, p: DVec2, q: DVec2| (p - o).perp_dot(q - o) <= tol * (q - o).length();
        let hull: Vec<DVec3> = crate::geometry::polygon::convex_hull_indices(&flat, straight)
            .into_iter()
            .map(|k| pts[k])
            .collect();
        let sum = crate::geometry::polygon_area(a) + crate::geometry::polygon_area(b);
        let slack = tol * crate::geometry::diameter(&pts);
        (hull.len() >= 3 && crate::geometry::polygon_area(&hull) <= sum + slack).then_some(hull)
    };
    let mut changed = true;
    while changed {
        changed = false;
        for i in 0..parts.len() {
            let mut j = 0;
            while alive[i] && j < parts.len() {
                let ((ni, ci), (nj, cj)) = (planes[i], planes[j]);
                let candidate =
                    j != i && alive[j] && ni.dot(nj) >= 1.0 - 1e-9 && (ci - cj).abs() <= tol;
                match candidate.then(|| union(&parts[i], &parts[j], ni)).flatten() {
                    Some(merged) => {
                        parts[i] = merged;
                        alive[j] = false;
                        changed = true;
                        j = 0;
                    }
                    None => j += 1,
                }
            }
        }
    }
    let mut k = 0;
    parts.retain(|_| {
        k += 1;
        alive[k - 1]
    });
}

/// The walls of the notch `notch` (anticlockwise; its last edge, back to its first
/// corner, lies on the hull): one flat polygon per other edge, from `floor` up to the
/// ceiling plane `top`, wound so that its first plane's normal points into the notch (out
/// of the room).
fn notch_walls(notch: &[DVec2], floor: f64, top: &impl Fn(DVec2) -> f64) -> Msg<Vec<NotchWall>> {
    notch
        .windows(2)
        .map(|e| {
            let (a, b) = (e[0], e[1]);
            // The notch lies left of a → b: seen from it, b then a runs anticlockwise.
            let quad = vec![
                b.extend(floor),
                a.extend(floor),
                a.extend(top(a)),
                b.extend(top(b)),
            ];
            let solid = ConvexSolid::from_polygon(quad).map_err(|p| format!("{p:?}"))?;
            Ok(NotchWall {
                solid,
                luminance: 0.0,
            })
        })
        .collect()
}

/// Cuts the notch blocks of `plan` at the (vertical) planes of the notch walls `walls`
/// (those that hold a window), so that each block lies wholly on one side of each: a
/// window in a notch wall is hidden by the part of a notch on the room's side of its plane
/// (its light would cross the notch's wall), not by the part beyond (open air, seen
/// through the window). `tol` is the reach across a plane that
/// [`crate::scene::Scene::object_hides_notch_wall`] allows (`NOTCH_PLANE_TOL` × the room's
/// size): a block reaching further across on both sides is cut, so that each piece is
/// classified by where it lies, not by a sliver; pieces of area below `tol²` are dropped.
pub(super) fn cut_notches(plan: &mut RoomPlan, walls: &[usize], tol: f64) -> Msg<()> {
    if !plan.roof.is_empty() {
        return cut_blocks(plan, walls, tol);
    }
    let (ceiling, slope) = (plan.ceiling, plan.ceiling_slope);
    let top = move |q: DVec2| ceiling + slope.dot(q);
    for &k in walls {
        let plane = plan.walls[k].solid.faces[0].plane;
        let (a, c) = (plane.normal.truncate(), plane.offset);
        let mut cut = Vec::with_capacity(plan.notches.len());
        for block in &plan.notches {
            let Some(bottom) = block.faces.iter().position(|f| f.plane.normal.z < -0.5) else {
                return Err("a notch block has no floor".into());
            };
            // Anticlockwise seen from above.
            let mut foot: Vec<DVec2> = block
                .face_points(bottom)
                .iter()
                .map(|v| v.truncate())
                .collect();
            foot.reverse();
            let (lo, hi) = foot
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), q| {
                    (lo.min(a.dot(*q) - c), hi.max(a.dot(*q) - c))
                });
            if lo >= -tol || hi <= tol {
                cut.push(block.clone());
                continue;
            }
            for side in [clip_halfplane(&foot, a, c), clip_halfplane(&foot, -a, -c)] {
                if side.len() >= 3 && area2(&side) > tol * tol {
                    cut.push(prism(&side, plan.floor, &top).map_err(|m| format!("a notch: {m}"))?);
                }
            }
        }
        plan.notches = cut;
    }
    Ok(())
}

/// Under a ceiling in several planes: cuts the notch and attic blocks of `plan` at the
/// planes of the roof-light faces `walls` (as [`cut_notches`] does for notch walls, by
/// any plane), so that each piece lies on one side: beyond the plane it is open air for
/// those roof lights, in front it hides them.
fn cut_blocks(plan: &mut RoomPlan, walls: &[usize], tol: f64) -> Msg<()> {
    for &k in walls {
        let plane = plan.walls[k].solid.faces[0].plane;
        for blocks in [&mut plan.notches, &mut plan.attics] {
            let mut cut = Vec::with_capacity(blocks.len());
            for block in blocks.iter() {
                let pieces = split(block, plane, tol).map_err(|e| {
                    format!("a block above the ceiling cut at a roof light's plane: {e}")
                })?;
                cut.extend(pieces.into_iter().flatten());
            }
            *blocks = cut;
        }
    }
    Ok(())
}

/// Cuts the interior objects `objects` (named in messages by `entries`, one each) at the
/// planes of the notch walls `walls` (those that hold a window) wherever one reaches
/// across a plane by more than `tol` on both sides (the reach
/// [`crate::scene::Scene::object_hides_notch_wall`] allows): the piece on the room's side
/// of the plane may hide that wall's windows, the piece beyond cannot (the room's facade
/// is met first), so each piece must lie on one side. The pieces keep the object's name,
/// reflectance and mesh, and share the whole object ([`Object::whole`]) for telling a
/// point on the cut (inside the object) from one on its surface. Returns the pieces with
/// their entries, or the entry and the reason when a cut does not give valid solids.
pub(super) fn cut_objects(
    plan: &RoomPlan,
    walls: &[usize],
    mut objects: Vec<Object>,
    mut entries: Vec<String>,
    tol: f64,
) -> Result<(Vec<Object>, Vec<String>), (String, String)> {
    for &k in walls {
        let plane = plan.walls[k].solid.faces[0].plane;
        let mut cut = Vec::with_capacity(objects.len());
        let mut cut_entries = Vec::with_capacity(objects.len());
        for (o, entry) in objects.into_iter().zip(entries) {
            let pieces = split(&o.solid, plane, tol).map_err(|e| {
                (
                    entry.clone(),
                    format!(
                        "reaches across the plane of notch wall {k}, which holds a window \
                         (outward normal {}), and cutting it there gives no valid solid \
                         ({e}); split it at the plane",
                        fmt_point(plane.normal)
                    ),
                )
            })?;
            let whole = match &pieces {
                [Some(_), Some(_)] if !o.solid.flat => Some(
                    o.whole
                        .clone()
                        .unwrap_or_else(|| std::sync::Arc::new(o.solid.clone())),
                ),
                _ => o.whole.clone(),
            };
            for solid in pieces.into_iter().flatten() {
                cut.push(Object {
                    solid,
                    whole: whole.clone(),
                    ..o.clone()
                });
                cut_entries.push(entry.clone());
            }
        }
        (objects, entries) = (cut, cut_entries);
    }
    Ok((objects, entries))
}

/// The notch wall of `plan` a window (a valid convex polygon `pts`) lies in, if any: every
/// vertex within `tol` of the wall's plane and inside it (within `tol` of its edges).
/// Returns the vertices projected onto the wall's plane, ordered anticlockwise seen from
/// inside the room, the plane with its normal pointing into the room, and the wall's index.
pub(super) fn place_in_notch_wall(
    plan: &RoomPlan,
    pts: &[DVec3],
    tol: f64,
) -> Option<(Vec<DVec3>, crate::geometry::Plane, usize)> {
    plan.walls.iter().enumerate().find_map(|(k, wall)| {
        let plane = wall.solid.faces[0].plane;
        // NaN distances fail the test too.
        if !pts.iter().all(|p| plane.distance(*p).abs() <= tol) {
            return None;
        }
        let fp = wall.solid.face_points(0);
        let inside = pts.iter().all(|p| {
            (0..fp.len()).all(|i| {
                let (a, b) = (fp[i], fp[(i + 1) % fp.len()]);
                let e = (b - a).normalize_or_zero();
                e.cross(*p - a).dot(plane.normal) >= -tol
            })
        });
        if !inside {
            return None;
        }
        let n_in = -plane.normal;
        let mut polygon: Vec<DVec3> = pts
            .iter()
            .map(|p| *p - plane.normal * plane.distance(*p))
            .collect();
        if crate::geometry::newell_normal(&polygon).dot(n_in) < 0.0 {
            polygon.reverse();
        }
        Some((
            polygon,
            crate::geometry::Plane {
                normal: n_in,
                offset: -plane.offset,
            },
            k,
        ))
    })
}

/// The plan `ring` (anticlockwise) without its straight corners, checked to be a simple
/// polygon of non-zero area.
fn without_straight_corners(ring: Vec<DVec2>) -> Msg<Vec<DVec2>> {
    // convex_pieces drops straight corners and checks simplicity; the corners it keeps are
    // the ones its pieces use.
    let pieces = mesh::convex_pieces(&ring)?;
    let mut used = vec![false; ring.len()];
    for p in &pieces {
        for &i in p {
            used[i] = true;
        }
    }
    Ok(ring
        .into_iter()
        .zip(used)
        .filter_map(|(c, u)| u.then_some(c))
        .collect())
}

/// The notches of the plan `ring` in its convex `hull` (both anticlockwise), each an
/// anticlockwise simple polygon: between two hull corners that follow each other on the
/// hull, the plan's chain of corners and the hull's edge; a chain that touches the hull's
/// edge within `tol` is cut there into notches that meet at a point.
fn notch_polygons(ring: &[DVec2], hull: &[DVec2], tol: f64) -> Vec<Vec<DVec2>> {
    let n = ring.len();
    // The plan corners that are hull corners, in the plan's order (which is the hull's).
    let on_hull: Vec<usize> = (0..n).filter(|&i| hull.contains(&ring[i])).collect();
    let mut out = Vec::new();
    for (k, &a) in on_hull.iter().enumerate() {
        let b = on_hull[(k + 1) % on_hull.len()];
        let len = (b + n - a) % n;
        if len < 2 {
            continue;
        }
        let chain: Vec<DVec2> = (0..=len).map(|j| ring[(a + j) % n]).collect();
        let (p, q) = (chain[0], chain[len]);
        let dir = (q - p).normalize();
        let mut start = 0;
        for j in 1..=len {
            let touches = j == len || dir.perp_dot(chain[j] - p).abs() <= tol;
            if touches {
                if j - start >= 2 {
                    // The chain bends into the hull: its notch lies to its right, so the
                    // reversed chain runs anticlockwise round it.
                    let mut notch: Vec<DVec2> = chain[start..=j].to_vec();
                    notch.reverse();
                    out.push(notch);
                }
                start = j;
            }
        }
    }
    out
}

/// The simple polygon `poly` (anticlockwise) as convex prisms from `floor` up to the
/// ceiling plane `top` (its height over a plan point).
fn prisms(poly: &[DVec2], floor: f64, top: &impl Fn(DVec2) -> f64) -> Msg<Vec<ConvexSolid>> {
    mesh::convex_pieces(poly)?
        .iter()
        .map(|piece| {
            let corners: Vec<DVec2> = piece.iter().map(|&i| poly[i]).collect();
            prism(&corners, floor, top)
        })
        .collect()
}

/// The prism over the convex polygon `poly` (anticlockwise) from `floor` up to the
/// ceiling plane `top`.
fn prism(poly: &[DVec2], floor: f64, top: &impl Fn(DVec2) -> f64) -> Msg<ConvexSolid> {
    let corners: Vec<DVec3> = poly.iter().map(|&c| c.extend(top(c))).collect();
    prism_under(&corners, floor)
}

/// Refuses a window (placed in a face of the room's hull) that lies partly over one of a
/// non-convex room's notches: that part is not in a wall of the room (its light would come
/// through the notch's block). A strip narrower than `tol` along a notch's edge is allowed.
pub(super) fn window_clear_of_notches(
    room: &super::model::Room,
    window: &[DVec3],
    tol: f64,
) -> Msg<()> {
    let Some(plan) = &room.plan else {
        return Ok(());
    };
    let reach = crate::geometry::diameter(window);
    for (k, notch) in plan.notches.iter().chain(&plan.attics).enumerate() {
        let mut part = window.to_vec();
        for f in &notch.faces {
            part = clip_below(&part, f.plane.normal, f.plane.offset + tol);
            if part.len() < 3 {
                break;
            }
        }
        let area = if part.len() < 3 {
            0.0
        } else {
            crate::geometry::polygon_area(&part)
        };
        if area > tol * reach {
            let (lo, hi) = notch.bounds();
            let over = if k < plan.notches.len() {
                "a notch of the room's plan"
            } else {
                "the space above the room's ceiling (under its hull's level top)"
            };
            return Err(format!(
                "lies partly ({} m²) over {over} (x {} … {}, y {} … {}): a window must lie in \
                 a wall, the floor or the ceiling of the room",
                fmt_num(area),
                fmt_num(lo.x),
                fmt_num(hi.x),
                fmt_num(lo.y),
                fmt_num(hi.y)
            ));
        }
    }
    Ok(())
}

/// The part of the convex polygon `poly` with n · x ≤ c (Sutherland–Hodgman).
fn clip_below(poly: &[DVec3], n: DVec3, c: f64) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (da, db) = (n.dot(a) - c, n.dot(b) - c);
        if da <= 0.0 {
            out.push(a);
        }
        if (da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0) {
            out.push(a + (b - a) * (da / (da - db)));
        }
    }
    out
}

/// The ceiling of a room mesh read by [`mesh_plan`].
pub(super) enum MeshCeiling {
    /// In one plane: its height over x = y = 0 and its slope (dz/dx, dz/dy).
    Plane(f64, DVec2),
    /// In several planes: its faces as convex polygons facing up (for [`from_roof`]).
    Faces(Vec<Vec<DVec3>>),
}

/// The plan, floor and ceiling of a closed room mesh that is a plan extruded up to a
/// ceiling: a level floor at the lowest z, vertical walls, and every face that faces up
/// part of the ceiling, which is then one plane (level or sloped; [`from_corners`] checks
/// that it stays above the floor) or a height field of several (gables, hips: every face
/// facing down lies in the floor, so each vertical line through the plan meets the
/// ceiling once; a vertical face inside the plan is then a step between two of its
/// faces, a dormer's cheek; [`from_roof`]); the floor's faces one simple polygon. `shown`
/// names the file in messages.
pub(super) fn mesh_plan(
    m: &ClosedMesh,
    shown: &str,
    tol: f64,
) -> Msg<(Vec<DVec2>, f64, MeshCeiling)> {
    let not_prism = |what: String| {
        format!(
            "{shown}: the room mesh is not convex, and a non-convex room must be a plan \
             extruded from one flat floor up to its ceiling (vertical walls, every face that \
             faces down in the floor), but {what}; split levels and overhangs are not \
             supported yet"
        )
    };
    let floor = m.vertices.iter().map(|v| v.z).fold(f64::INFINITY, f64::min);
    // The ceiling: the faces facing up, in one plane n · x = d or in several.
    let mut top: Option<(DVec3, f64)> = None;
    let mut several = false;
    let mut on_ceiling = vec![false; m.vertices.len()];
    for f in &m.faces {
        if f.normal.z <= VERTICAL_TOL {
            continue;
        }
        for &v in &f.vertices {
            on_ceiling[v as usize] = true;
        }
        let d = f.normal.dot(m.vertices[f.vertices[0] as usize]);
        match top {
            None => top = Some((f.normal, d)),
            Some((n, d0)) => {
                several |= !f
                    .vertices
                    .iter()
                    .all(|&v| (n.dot(m.vertices[v as usize]) - d0).abs() <= tol);
            }
        }
    }
    let Some((top_n, top_d)) = top else {
        return Err(not_prism("it has no ceiling".into()));
    };
    // z = (d − n_x x − n_y y) / n_z over the plan.
    let ceiling = top_d / top_n.z;
    let slope = DVec2::new(-top_n.x / top_n.z, -top_n.y / top_n.z);
    let top_at = |q: DVec2| ceiling + slope.dot(q);
    let off = |v: &&DVec3| (v.z - floor).abs() > tol && (v.z - top_at(v.truncate())).abs() > tol;
    let stray = if several {
        m.vertices
            .iter()
            .zip(&on_ceiling)
            .find(|(v, on)| !**on && (v.z - floor).abs() > tol)
            .map(|(v, _)| v)
    } else {
        m.vertices.iter().find(off)
    };
    if let Some(v) = stray {
        return Err(not_prism(format!(
            "vertex {} lies neither on the floor (z = {}) nor on the ceiling",
            fmt_point(*v),
            fmt_num(floor)
        )));
    }
    let mut floor_edges: HashMap<u32, u32> = HashMap::new();
    let mut directed = Vec::new();
    for (k, f) in m.faces.iter().enumerate() {
        let down = f.normal.z < -VERTICAL_TOL;
        if down && f.normal.z > -(1.0 - 1e-9) {
            return Err(not_prism(format!("{} is a sloped floor", m.labels[k])));
        }
        if down {
            if let Some(&v) = f
                .vertices
                .iter()
                .find(|&&v| (m.vertices[v as usize].z - floor).abs() > tol)
            {
                return Err(not_prism(format!(
                    "{} faces down at {}, above the floor (z = {})",
                    m.labels[k],
                    fmt_point(m.vertices[v as usize]),
                    fmt_num(floor)
                )));
            }
            let vs = &f.vertices;
            for i in 0..vs.len() {
                directed.push((vs[i], vs[(i + 1) % vs.len()]));
            }
        }
    }
    let all: std::collections::HashSet<(u32, u32)> = directed.iter().copied().collect();
    for &(a, b) in &directed {
        if !all.contains(&(b, a)) && floor_edges.insert(a, b).is_some() {
            return Err(not_prism("its floor is not one simple polygon".into()));
        }
    }
    let Some(&first) = floor_edges.keys().min() else {
        return Err(not_prism("it has no floor".into()));
    };
    let mut loop_ = vec![first];
    let mut at = first;
    while let Some(&next) = floor_edges.get(&at) {
        if next == first {
            break;
        }
        if loop_.len() > floor_edges.len() {
            break;
        }
        loop_.push(next);
        at = next;
    }
    if loop_.len() != floor_edges.len() || floor_edges.get(&at) != Some(&first) {
        return Err(not_prism(
            "its floor is not one simple polygon (its outline is several loops)".into(),
        ));
    }
    let corners: Vec<DVec2> = loop_
        .iter()
        .map(|&v| m.vertices[v as usize].truncate())
        .collect();
    let plan_area = 0.5 * area2(&corners).abs();
    // A closed surface of vertical walls between the floor and the ceiling is the plan
    // extruded up to it; its volume says so once more (a wall bent back over the floor
    // would not): under one plane, the plan's area times the height over its centroid;
    // under several, the same sum over the ceiling's faces, whose plan areas add up to
    // the plan's (they cover it once).
    let volume = mesh_volume(m);
    let (prism_volume, ceiling) = if several {
        let roof: Vec<Vec<DVec3>> = mesh::face_pieces(m, shown)?
            .into_iter()
            .filter(|(k, _)| m.faces[*k].normal.z > VERTICAL_TOL)
            .map(|(_, p)| p)
            .collect();
        let (mut area, mut under) = (0.0, 0.0);
        for face in &roof {
            let mut foot: Vec<DVec2> = face.iter().map(|v| v.truncate()).collect();
            if area2(&foot) < 0.0 {
                foot.reverse();
            }
            let a = 0.5 * area2(&foot);
            let c = crate::geometry::polygon::area_centroid(&foot);
            // The face's plane over its centroid (a linear function averages there).
            let n = crate::geometry::newell_normal(face).normalize();
            let z = face[0].z - (n.x * (c.x - face[0].x) + n.y * (c.y - face[0].y)) / n.z;
            area += a;
            under += a * (z - floor);
        }
        if (area - plan_area).abs() > 1e-9 * plan_area.max(f64::MIN_POSITIVE) {
            return Err(not_prism(format!(
                "its ceiling's faces cover {} m² of plan, not the floor's {} m² (a ceiling \
                 that folds over itself)",
                fmt_num(area),
                fmt_num(plan_area)
            )));
        }
        (under, MeshCeiling::Faces(roof))
    } else {
        let centroid = {
            // area_centroid wants the anticlockwise order (the fan's signed areas then sum
            // to the area, for any simple polygon).
            let mut ccw = corners.clone();
            if area2(&ccw) < 0.0 {
                ccw.reverse();
            }
            crate::geometry::polygon::area_centroid(&ccw)
        };
        (
            plan_area * (top_at(centroid) - floor),
            MeshCeiling::Plane(ceiling, slope),
        )
    };
    if (volume - prism_volume).abs() > 1e-9 * prism_volume.abs().max(f64::MIN_POSITIVE) {
        return Err(not_prism(format!(
            "its volume ({} m³) is not its floor's area times its height ({} m³)",
            fmt_num(volume),
            fmt_num(prism_volume)
        )));
    }
    Ok((corners, floor, ceiling))
}

/// The volume enclosed by a closed, outward oriented mesh (divergence theorem).
fn mesh_volume(m: &ClosedMesh) -> f64 {
    let mut six = 0.0;
    for f in &m.faces {
        let p0 = m.vertices[f.vertices[0] as usize];
        for i in 1..f.vertices.len() - 1 {
            let a = m.vertices[f.vertices[i] as usize];
            let b = m.vertices[f.vertices[i + 1] as usize];
            six += p0.dot(a.cross(b));
        }
    }
    six / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn l_plan() -> Vec<DVec2> {
        [
            (0.0, 0.0),
            (10.0, 0.0),
            (10.0, 4.0),
            (4.0, 4.0),
            (4.0, 10.0),
            (0.0, 10.0),
        ]
        .iter()
        .map(|&(x, y)| DVec2::new(x, y))
        .collect()
    }

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    /// The gabled L of the integration tests (south wing x 0…10, y 0…4, ridge y = 2 at
    /// 4 m, eaves at 3 m; west wing level at 3 m), its slopes each cut in two at x = 7.
    fn gabled_l_cut_at_7() -> Vec<Vec<DVec3>> {
        let mut roof = Vec::new();
        for (x0, x1) in [(0.0, 7.0), (7.0, 10.0)] {
            roof.push(vec![
                v(x0, 0.0, 3.0),
                v(x1, 0.0, 3.0),
                v(x1, 2.0, 4.0),
                v(x0, 2.0, 4.0),
            ]);
            let north = if x0 == 0.0 {
                // Its eave runs along the notch wall (x 4…7) and on along the west wing.
                vec![
                    v(0.0, 2.0, 4.0),
                    v(7.0, 2.0, 4.0),
                    v(7.0, 4.0, 3.0),
                    v(0.0, 4.0, 3.0),
                ]
            } else {
                vec![
                    v(7.0, 2.0, 4.0),
                    v(10.0, 2.0, 4.0),
                    v(10.0, 4.0, 3.0),
                    v(7.0, 4.0, 3.0),
                ]
            };
            roof.push(north);
        }
        roof.push(vec![
            v(0.0, 4.0, 3.0),
            v(4.0, 4.0, 3.0),
            v(4.0, 10.0, 3.0),
            v(0.0, 10.0, 3.0),
        ]);
        roof
    }

    #[test]
    fn the_faces_inside_the_hull_are_the_facade_merged_where_convex() {
        let shape = from_roof(&l_plan(), 0.0, gabled_l_cut_at_7(), 1e-9).unwrap();
        let walls = shape.plan.unwrap().walls;
        let faces: Vec<(DVec3, f64)> = walls
            .iter()
            .map(|w| {
                let pts = w.solid.face_points(0);
                (
                    w.solid.faces[0].plane.normal,
                    crate::geometry::polygon_area(&pts),
                )
            })
            .collect();
        // Both slopes (each merged from its two halves), the west wing's ceiling, and
        // the notch walls y = 4 (merged from the parts under the two halves) and x = 4.
        assert_eq!(faces.len(), 5, "{faces:?}");
        let slope = 10.0 * 5f64.sqrt();
        let north = DVec3::new(0.0, 1.0, 2.0).normalize();
        let south = DVec3::new(0.0, -1.0, 2.0).normalize();
        for (n, area) in [
            (south, slope),
            (north, slope),
            (DVec3::Z, 24.0),
            (DVec3::Y, 18.0),
            (DVec3::X, 18.0),
        ] {
            assert!(
                faces
                    .iter()
                    .any(|(m, a)| m.dot(n) > 1.0 - 1e-12 && (a - area).abs() < 1e-9),
                "no face facing {n} of {area} m²: {faces:?}"
            );
        }
    }

    #[test]
    fn a_step_in_the_ceiling_is_a_face_of_the_facade() {
        let plan = [(0.0, 0.0), (6.0, 0.0), (6.0, 4.0), (0.0, 4.0)].map(|(x, y)| DVec2::new(x, y));
        let roof = vec![
            vec![
                v(0.0, 0.0, 3.0),
                v(3.0, 0.0, 3.0),
                v(3.0, 4.0, 3.0),
                v(0.0, 4.0, 3.0),
            ],
            vec![
                v(3.0, 0.0, 4.0),
                v(6.0, 0.0, 4.0),
                v(6.0, 4.0, 4.0),
                v(3.0, 4.0, 4.0),
            ],
        ];
        let walls = from_roof(&plan, 0.0, roof, 1e-9)
            .unwrap()
            .plan
            .unwrap()
            .walls;
        // The low ceiling (the high one is the hull's top) and the step, facing the low
        // part: 4 m long, 1 m high.
        assert_eq!(walls.len(), 2);
        let step = &walls[1].solid;
        assert_eq!(step.faces[0].plane.normal, -DVec3::X);
        assert!((crate::geometry::polygon_area(&step.face_points(0)) - 4.0).abs() < 1e-12);
        assert!(step.vertices.iter().all(|p| p.x == 3.0 && p.z >= 3.0));
    }

    #[test]
    fn coplanar_parts_merge_only_into_convex_polygons() {
        let square = vec![
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(1.0, 1.0, 0.0),
            v(0.0, 1.0, 0.0),
        ];
        let beside = vec![
            v(1.0, 0.0, 0.0),
            v(2.0, 0.0, 0.0),
            v(2.0, 1.0, 0.0),
            v(1.0, 1.0, 0.0),
        ];
        let mut parts = vec![square.clone(), beside];
        merge_coplanar(&mut parts, 1e-9);
        assert_eq!(parts.len(), 1);
        assert_eq!(
            parts[0].len(),
            4,
            "the straight corners are dropped: {:?}",
            parts[0]
        );
        assert!((crate::geometry::polygon_area(&parts[0]) - 2.0).abs() < 1e-12);
        // A reflex union stays in two; so do parts facing the other way.
        let spur = vec![v(1.0, 0.0, 0.0), v(3.0, -1.0, 0.0), v(1.0, 1.0, 0.0)];
        let mut parts = vec![square.clone(), spur];
        merge_coplanar(&mut parts, 1e-9);
        assert_eq!(parts.len(), 2);
        let back: Vec<DVec3> = [
            v(1.0, 0.0, 0.0),
            v(1.0, 1.0, 0.0),
            v(2.0, 1.0, 0.0),
            v(2.0, 0.0, 0.0),
        ]
        .to_vec();
        let mut parts = vec![square, back];
        merge_coplanar(&mut parts, 1e-9);
        assert_eq!(parts.len(), 2);
        // A finely triangulated level ceiling (a 16 × 16 grid of squares, 512 triangles,
        // shuffled) becomes the one square it covers.
        let mut tris = Vec::new();
        for i in 0..16 {
            for j in 0..16 {
                let (x, y) = (i as f64, j as f64);
                tris.push(vec![
                    v(x, y, 3.0),
                    v(x + 1.0, y, 3.0),
                    v(x + 1.0, y + 1.0, 3.0),
                ]);
                tris.push(vec![
                    v(x, y, 3.0),
                    v(x + 1.0, y + 1.0, 3.0),
                    v(x, y + 1.0, 3.0),
                ]);
            }
        }
        let n = tris.len();
        let mut parts: Vec<Vec<DVec3>> = (0..n).map(|k| tris[k * 389 % n].clone()).collect();
        merge_coplanar(&mut parts, 1e-9);
        assert_eq!(parts.len(), 1);
        assert_eq!(parts[0].len(), 4, "{:?}", parts[0]);
        assert!((crate::geometry::polygon_area(&parts[0]) - 256.0).abs() < 1e-9);
    }

    #[test]
    fn an_l_plan_is_its_hull_less_one_notch_and_its_pieces_fill_it() {
        let shape = from_corners(&l_plan(), 0.0, (3.0, DVec2::ZERO), 1e-9).unwrap();
        let plan = shape.plan.expect("an L is not convex");
        // Hull: the pentagon (0,0) (10,0) (10,4) (4,10) (0,10): area 100 − 18 = 82.
        assert!((shape.hull.volume() - 82.0 * 3.0).abs() < 1e-9);
        let notch: f64 = plan.notches.iter().map(ConvexSolid::volume).sum();
        assert!((notch - 18.0 * 3.0).abs() < 1e-9, "{notch}");
        let room: f64 = plan.pieces.iter().map(ConvexSolid::volume).sum();
        assert!((room - 64.0 * 3.0).abs() < 1e-9, "{room}");
        assert_eq!(plan.corners.len(), 6);
    }

    #[test]
    fn a_clockwise_plan_with_straight_corners_is_the_same_room() {
        let mut plan = l_plan();
        plan.insert(1, DVec2::new(5.0, 0.0));
        plan.reverse();
        let shape = from_corners(&plan, 0.0, (3.0, DVec2::ZERO), 1e-9).unwrap();
        assert_eq!(shape.plan.unwrap().corners.len(), 6);
    }

    #[test]
    fn a_convex_plan_is_a_convex_room() {
        let square =
            [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)].map(|(x, y)| DVec2::new(x, y));
        assert!(from_corners(&square, 0.0, (3.0, DVec2::ZERO), 1e-9)
            .unwrap()
            .plan
            .is_none());
    }

    #[test]
    fn a_u_plan_has_two_notch_regions_and_a_chain_touching_the_hull_splits() {
        // A U: the notch between its arms is one region.
        let u = [
            (0.0, 0.0),
            (9.0, 0.0),
            (9.0, 6.0),
            (6.0, 6.0),
            (6.0, 2.0),
            (3.0, 2.0),
            (3.0, 6.0),
            (0.0, 6.0),
        ]
        .map(|(x, y)| DVec2::new(x, y));
        let plan = from_corners(&u, 0.0, (3.0, DVec2::ZERO), 1e-9)
            .unwrap()
            .plan
            .unwrap();
        let notch: f64 = plan.notches.iter().map(ConvexSolid::volume).sum();
        assert!((notch - 12.0 * 3.0).abs() < 1e-9, "{notch}");
        // Two notches on one hull edge that meet at a corner on it.
        let w = [
            (0.0, 0.0),
            (8.0, 0.0),
            (8.0, 4.0),
            (6.0, 2.0),
            (4.0, 4.0),
            (2.0, 2.0),
            (0.0, 4.0),
        ]
        .map(|(x, y)| DVec2::new(x, y));
        let plan = from_corners(&w, 0.0, (3.0, DVec2::ZERO), 1e-9)
            .unwrap()
            .plan
            .unwrap();
        let notch: f64 = plan.notches.iter().map(ConvexSolid::volume).sum();
        assert!((notch - 8.0 * 3.0).abs() < 1e-9, "{notch}");
    }

    #[test]
    fn bad_plans_are_refused() {
        let bow = [(0.0, 0.0), (4.0, 4.0), (4.0, 0.0), (0.0, 4.0)].map(|(x, y)| DVec2::new(x, y));
        let e = from_corners(&bow, 0.0, (3.0, DVec2::ZERO), 1e-9)
            .err()
            .unwrap();
        assert!(e.contains("crosses itself"), "{e}");
        let e = from_corners(&l_plan(), 3.0, (3.0, DVec2::ZERO), 1e-9)
            .err()
            .unwrap();
        assert!(e.contains("above the floor"), "{e}");
        let e = from_corners(&l_plan()[..2], 0.0, (3.0, DVec2::ZERO), 1e-9)
            .err()
            .unwrap();
        assert!(e.contains("at least 3"), "{e}");
    }
}
