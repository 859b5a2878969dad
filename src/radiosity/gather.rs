//! Indirect illuminance at a point: the exact gather E_ind(P) = Σ_j M_j C_j(P) over the
//! patches with occlusion (the same kernel as the form factors), and the seed's fast mode,
//! bilinear interpolation from exact gathers at the four corners of the patch's cell.
//!
//! # Corner values
//!
//! Each patch's four cell corners are evaluated at the corner moved by [`NUDGE`] ×
//! max(1 m, room diameter) towards the patch's centroid: on a face's rim, a window's edge
//! or a contact footprint's edge the illuminance jumps (a point exactly on the floor–wall
//! line sees the wall edge-on and misses it), and the nudge takes the one-sided limit on
//! the patch's side, the value the interpolation needs. The grid nodes of a face are
//! shared by the cells around them. Where the users are whole cells around the node (four)
//! or side by side along an edge through it (two: the face's rim, a window's or a
//! footprint's straight edge), the field is continuous from their side and the node is
//! evaluated once for all of them, nudged towards the mean of their centroids (this is
//! most of the nodes: 1634 gathers instead of 4016 in the computer room). At the other
//! nodes every user is evaluated: where their values agree to [`NODE_MERGE`] (the
//! nudges differ by microns) they all get their mean, so the interpolation is exactly
//! continuous across cell boundaries; where they differ (the corner of a desk's footprint
//! on the floor, where the limit depends on the side of approach) each cell keeps its own
//! limit. A cell corner that is
//! not in its patch (a cell cut by the face's rim or by a window that does not align with
//! the grid) gets a private value, evaluated at the nearest point of the patch, nudged
//! inwards.

use super::cancel::Cancel;
use super::formfactor::{
    behind_tangent, face_occluders_in_view, polygon_factor_shared, SilhouetteCache,
};
use super::pack::PatchScene;
use super::patches::Patches;
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// The distance corner evaluation points are moved into their patches, × max(1 m, room
/// diameter) (the scene validation's length tolerance).
pub(crate) const NUDGE: f64 = 1e-6;

/// Exact indirect illuminance at P with unit normal `n`: Σ_j M_j C(P → patch j) with the
/// patches' occluders. Patches in P's own plane, behind P's tangent plane or with P behind
/// theirs contribute nothing and are skipped before any work.
pub(crate) fn gather_exact(
    patches: &Patches,
    ps: &PatchScene,
    exitance: &[f64],
    p: DVec3,
    n: DVec3,
) -> f64 {
    let n = n.normalize();
    let tol = 1e-12 * (ps.ds.scale + p.length());
    let mut e = 0.0;
    let mut occ = Vec::new();
    let mut cache = SilhouetteCache::default();
    for (g, grid) in patches.faces.iter().enumerate() {
        if grid.patch_count == 0 || grid.frame.height(p) <= tol {
            continue;
        }
        face_occluders_in_view(patches, ps, g, p, &mut occ);
        cache.reset();
        for (j, &m) in exitance
            .iter()
            .enumerate()
            .take((grid.first_patch + grid.patch_count) as usize)
            .skip(grid.first_patch as usize)
        {
            if m == 0.0 || behind_tangent(&patches.patches[j].polygon, p, n, tol) {
                continue;
            }
            e += m * polygon_factor_shared(&ps.ds, j, p, n, &occ, &mut cache);
        }
    }
    e
}

/// True when q lies in the convex polygon (anticlockwise) or within `tol` of it.
pub(crate) fn contains(poly: &[DVec2], q: DVec2, tol: f64) -> bool {
    let m = poly.len();
    (0..m).all(|k| {
        let a = poly[k];
        let d = poly[(k + 1) % m] - a;
        let len = d.length();
        len == 0.0 || d.perp_dot(q - a) / len >= -tol
    })
}

/// The point of the convex polygon nearest to q (q itself when inside).
pub(crate) fn nearest_point(poly: &[DVec2], q: DVec2) -> DVec2 {
    if contains(poly, q, 0.0) {
        return q;
    }
    let m = poly.len();
    let mut best = (f64::INFINITY, q);
    for k in 0..m {
        let a = poly[k];
        let d = poly[(k + 1) % m] - a;
        let t = if d.length_squared() > 0.0 {
            ((q - a).dot(d) / d.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let x = a + d * t;
        let dist = (x - q).length_squared();
        if dist < best.0 {
            best = (dist, x);
        }
    }
    best.1
}

/// Distance from q to the convex polygon (0 inside).
pub(crate) fn distance(poly: &[DVec2], q: DVec2) -> f64 {
    (nearest_point(poly, q) - q).length()
}

/// Exact gathers at the four corners of every patch's cell.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Corners {
    /// Per patch, the values at cell corners (a, b), (a+1, b), (a+1, b+1), (a, b+1).
    pub values: Vec<[f64; 4]>,
    /// Grid nodes whose users all got one shared value (the field is continuous there).
    pub shared_nodes: usize,
    /// Grid nodes where the users' one-sided limits differ (corners of contact footprints
    /// and windows): each user keeps its own value.
    pub split_nodes: usize,
    /// Corners outside their patch (evaluated at the nearest point of the patch).
    pub private_points: usize,
    /// Gathers evaluated.
    pub evaluations: usize,
    /// Wall time.
    pub time: Duration,
}

/// Relative spread below which the one-sided values at a node are one value: well above
/// the effect of the nudge on a continuous field (∼ NUDGE × diameter × |∇E| / E), well
/// below the jumps at footprint corners (tens of percent).
pub(crate) const NODE_MERGE: f64 = 1e-3;

/// One (patch, corner) of [`corner_values`]: where it would be evaluated on its own.
struct CornerSlot {
    /// Patch index.
    patch: usize,
    /// The corner moved towards the patch's centroid (face coordinates).
    nudged: DVec2,
    /// The grid node (face, index) when the corner lies in its patch, else `None`.
    node: Option<(u32, usize)>,
}

/// Evaluates the corner values (see the module notes). Once `cancel` is requested the
/// remaining points are left at zero (the caller drops the result).
pub(crate) fn corner_values(
    patches: &Patches,
    ps: &PatchScene,
    exitance: &[f64],
    returned: Option<&super::Returned>,
    progress: &(dyn Fn(&str, u64, u64) + Sync),
    cancel: Cancel,
) -> Corners {
    let start = Instant::now();
    let slots = corner_slots(patches);
    let plan = plan_evaluations(patches, &slots);
    let total = plan.points.len() as u64;
    let done = AtomicU64::new(0);
    let evaluated: Vec<f64> = plan
        .points
        .par_iter()
        .map(|(x, n)| {
            if cancel.requested() {
                return 0.0;
            }
            let v = gather_exact(patches, ps, exitance, *x, *n)
                + returned.map_or(0.0, |r| r.at(*x, *n));
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if d.is_multiple_of(64) || d == total {
                progress("interpolation nodes", d, total);
            }
            v
        })
        .collect();
    let mut values: Vec<f64> = plan.of_slot.iter().map(|&e| evaluated[e]).collect();
    let mut split = 0;
    for users in &plan.checked_nodes {
        let (lo, hi, sum) = users.iter().fold(
            (f64::INFINITY, f64::NEG_INFINITY, 0.0),
            |(lo, hi, s), &i| (lo.min(values[i]), hi.max(values[i]), s + values[i]),
        );
        if hi - lo <= NODE_MERGE * hi.abs().max(1e-300) {
            let mean = sum / users.len() as f64;
            for &i in users {
                values[i] = mean;
            }
        } else {
            split += 1;
        }
    }
    Corners {
        values: values.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect(),
        shared_nodes: plan.shared_nodes + plan.checked_nodes.len() - split,
        split_nodes: split,
        private_points: slots.iter().filter(|s| s.node.is_none()).count(),
        evaluations: plan.points.len(),
        time: start.elapsed(),
    }
}

/// Every patch's four cell corners (a, b), (a+1, b), (a+1, b+1), (a, b+1), in patch
/// order: the corner itself when it lies in the patch, else the nearest point of the
/// patch; either moved by the nudge towards the centroid.
fn corner_slots(patches: &Patches) -> Vec<CornerSlot> {
    let eps = NUDGE * (patches.tolerance / 1e-6);
    let ctol = 1e-9 * patches.patch_size.max(patches.tolerance);
    let mut slots = Vec::with_capacity(4 * patches.len());
    for grid in &patches.faces {
        let nu = grid.nu() + 1;
        let range = grid.first_patch as usize..(grid.first_patch + grid.patch_count) as usize;
        for (k, p) in patches.patches[range.clone()].iter().enumerate() {
            let (a, b) = (p.cell.0 as usize, p.cell.1 as usize);
            for (ia, ib) in [(a, b), (a + 1, b), (a + 1, b + 1), (a, b + 1)] {
                let q = DVec2::new(grid.us[ia], grid.vs[ib]);
                let inside = contains(&p.uv, q, ctol);
                let x = if inside { q } else { nearest_point(&p.uv, q) };
                slots.push(CornerSlot {
                    patch: range.start + k,
                    nudged: nudge_towards(x, p.centroid_uv, eps),
                    node: inside.then_some((grid.face, ia + ib * nu)),
                });
            }
        }
    }
    slots
}

/// `x` moved by `eps` towards `c` (at most half-way; `x` itself when they coincide).
fn nudge_towards(x: DVec2, c: DVec2, eps: f64) -> DVec2 {
    let to_c = c - x;
    if to_c.length() > 0.0 {
        x + to_c * (eps / to_c.length()).min(0.5)
    } else {
        x
    }
}

/// Which points [`corner_values`] evaluates and which slot takes which value.
struct Plan {
    /// Evaluation points (point, normal).
    points: Vec<(DVec3, DVec3)>,
    /// Per slot, the index of its value in `points`.
    of_slot: Vec<usize>,
    /// Nodes evaluated once for all users (see [`one_sided_limit_is_unique`]).
    shared_nodes: usize,
    /// Nodes whose users were evaluated each on its own: merged when they agree.
    checked_nodes: Vec<Vec<usize>>,
}

/// Groups the slots by grid node and decides the evaluation points: one per node whose
/// users must agree ([`one_sided_limit_is_unique`]), nudged towards the mean of the
/// users' centroids; one per user elsewhere (the merge test then decides). The shared
/// evaluation replaces the mean of the users' values, which differ only by the nudges
/// (∼ 1e-6 relative), by one of them.
fn plan_evaluations(patches: &Patches, slots: &[CornerSlot]) -> Plan {
    let eps = NUDGE * (patches.tolerance / 1e-6);
    let mut nodes: HashMap<(u32, usize), Vec<usize>> = HashMap::new();
    for (i, s) in slots.iter().enumerate() {
        if let Some(key) = s.node {
            nodes.entry(key).or_default().push(i);
        }
    }
    // A patch fills its cell when all four cell corners lie in it (it is convex).
    let full: Vec<bool> = slots
        .chunks(4)
        .map(|c| c.iter().all(|s| s.node.is_some()))
        .collect();
    let mut plan = Plan {
        points: Vec::with_capacity(slots.len()),
        of_slot: vec![usize::MAX; slots.len()],
        shared_nodes: 0,
        checked_nodes: Vec::new(),
    };
    let mut keys: Vec<_> = nodes.keys().copied().collect();
    keys.sort_unstable();
    for key in keys {
        let users = &nodes[&key];
        let grid = &patches.faces[key.0 as usize];
        if users.len() > 1 && one_sided_limit_is_unique(patches, slots, &full, users) {
            let nu = grid.nu() + 1;
            let q = DVec2::new(grid.us[key.1 % nu], grid.vs[key.1 / nu]);
            let c = users
                .iter()
                .map(|&i| patches.patches[slots[i].patch].centroid_uv)
                .sum::<DVec2>()
                / users.len() as f64;
            let x = nudge_towards(q, c, eps);
            for &i in users {
                plan.of_slot[i] = plan.points.len();
            }
            plan.points.push((grid.frame.point(x), grid.frame.normal));
            plan.shared_nodes += 1;
        } else {
            for &i in users {
                plan.of_slot[i] = plan.points.len();
                plan.points
                    .push((grid.frame.point(slots[i].nudged), grid.frame.normal));
            }
            if users.len() > 1 {
                plan.checked_nodes.push(users.clone());
            }
        }
    }
    for (i, s) in slots.iter().enumerate() {
        if s.node.is_none() {
            let grid = &patches.faces[patches.patches[s.patch].face as usize];
            plan.of_slot[i] = plan.points.len();
            plan.points
                .push((grid.frame.point(s.nudged), grid.frame.normal));
        }
    }
    plan
}

/// True when the users of a node are full cells (each patch its whole cell) that
/// surround it (four cells) or lie side by side along one edge through it (two cells
/// sharing an edge: a node on the face's rim or on a hole's straight edge). The node is
/// then approached from one side only, or lies inside the patched region where the field
/// is continuous, so the users' one-sided limits are one value. Corners of holes (three
/// users, or two diagonal ones) and cut cells are left to the merge test.
fn one_sided_limit_is_unique(
    patches: &Patches,
    slots: &[CornerSlot],
    full: &[bool],
    users: &[usize],
) -> bool {
    if !users.iter().all(|&i| full[slots[i].patch]) {
        return false;
    }
    let cell = |i: usize| patches.patches[slots[i].patch].cell;
    match users {
        [_, _, _, _] => true,
        [x, y] => {
            let ((a, b), (c, d)) = (cell(*x), cell(*y));
            a.abs_diff(c) + b.abs_diff(d) == 1
        }
        _ => false,
    }
}

/// The patch of face `face` that a point with frame coordinates `q` belongs to: the one
/// of its cell containing it, else the nearest patch of the face.
pub(crate) fn patch_at(patches: &Patches, face: u32, q: DVec2) -> Option<u32> {
    let grid = patches.faces.get(face as usize)?;
    if grid.patch_count == 0 {
        return None;
    }
    let (a, b) = grid.cell_of(q);
    let cands = grid.patches_in(a, b);
    let tol = 1e-9 * patches.patch_size;
    if cands.len() == 1 {
        return Some(cands[0]);
    }
    if let Some(&j) = cands
        .iter()
        .find(|&&j| contains(&patches.patches[j as usize].uv, q, tol))
    {
        return Some(j);
    }
    let pick = |ids: &mut dyn Iterator<Item = u32>| {
        ids.map(|j| (distance(&patches.patches[j as usize].uv, q), j))
            .min_by(|x, y| x.0.total_cmp(&y.0))
            .map(|x| x.1)
    };
    if !cands.is_empty() {
        return pick(&mut cands.iter().copied());
    }
    pick(&mut (grid.first_patch..grid.first_patch + grid.patch_count))
}

/// Bilinear interpolation of the corner values of the patch that P (on face `face`)
/// belongs to, in its cell's coordinates (clamped to the cell).
pub(crate) fn interpolate(patches: &Patches, corners: &[[f64; 4]], face: u32, p: DVec3) -> f64 {
    let Some(grid) = patches.faces.get(face as usize) else {
        return 0.0;
    };
    let q = grid.frame.uv(p);
    let Some(j) = patch_at(patches, face, q) else {
        return 0.0;
    };
    let (a, b) = patches.patches[j as usize].cell;
    let (a, b) = (a as usize, b as usize);
    let s = ((q.x - grid.us[a]) / (grid.us[a + 1] - grid.us[a])).clamp(0.0, 1.0);
    let t = ((q.y - grid.vs[b]) / (grid.vs[b + 1] - grid.vs[b])).clamp(0.0, 1.0);
    let c = corners[j as usize];
    (1.0 - s) * (1.0 - t) * c[0] + s * (1.0 - t) * c[1] + s * t * c[2] + (1.0 - s) * t * c[3]
}
