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
//! shared by the cells around them: where the users' values at a node agree to
//! [`NODE_MERGE`] (the field is continuous there, the nudges differ by microns) they all
//! get their mean, so the interpolation is exactly continuous across cell boundaries;
//! where they differ (the corner of a desk's footprint on the floor, where the limit
//! depends on the side of approach) each cell keeps its own limit. A cell corner that is
//! not in its patch (a cell cut by the face's rim or by a window that does not align with
//! the grid) gets a private value, evaluated at the nearest point of the patch, nudged
//! inwards.

use super::cancel::Cancel;
use super::formfactor::{behind_tangent, polygon_factor};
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
    for (g, grid) in patches.faces.iter().enumerate() {
        if grid.patch_count == 0 || grid.frame.height(p) <= tol {
            continue;
        }
        let occ = &ps.face_occluders[g];
        for (j, &m) in exitance
            .iter()
            .enumerate()
            .take((grid.first_patch + grid.patch_count) as usize)
            .skip(grid.first_patch as usize)
        {
            if m == 0.0 || behind_tangent(&patches.patches[j].polygon, p, n, tol) {
                continue;
            }
            e += m * polygon_factor(&ps.ds, j, p, n, occ);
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

/// Evaluates the corner values (see the module notes). Once `cancel` is requested the
/// remaining points are left at zero (the caller drops the result).
pub(crate) fn corner_values(
    patches: &Patches,
    ps: &PatchScene,
    exitance: &[f64],
    progress: &(dyn Fn(&str, u64, u64) + Sync),
    cancel: Cancel,
) -> Corners {
    let start = Instant::now();
    let eps = NUDGE * (patches.tolerance / 1e-6);
    // One evaluation point per (patch, corner), moved towards the patch's centroid.
    let mut points: Vec<(DVec3, DVec3)> = Vec::with_capacity(4 * patches.len());
    // Grid node (face, index) → the evaluation points of its users.
    let mut nodes: HashMap<(u32, usize), Vec<usize>> = HashMap::new();
    let mut private = 0;
    for grid in &patches.faces {
        let nu = grid.nu() + 1;
        let frame = &grid.frame;
        let range = grid.first_patch as usize..(grid.first_patch + grid.patch_count) as usize;
        let ctol = 1e-9 * patches.patch_size.max(patches.tolerance);
        for p in &patches.patches[range] {
            let (a, b) = (p.cell.0 as usize, p.cell.1 as usize);
            for (ia, ib) in [(a, b), (a + 1, b), (a + 1, b + 1), (a, b + 1)] {
                let q = DVec2::new(grid.us[ia], grid.vs[ib]);
                let inside = contains(&p.uv, q, ctol);
                let x = if inside { q } else { nearest_point(&p.uv, q) };
                let to_c = p.centroid_uv - x;
                let x = if to_c.length() > 0.0 {
                    x + to_c * (eps / to_c.length()).min(0.5)
                } else {
                    x
                };
                if inside {
                    nodes
                        .entry((grid.face, ia + ib * nu))
                        .or_default()
                        .push(points.len());
                } else {
                    private += 1;
                }
                points.push((frame.point(x), frame.normal));
            }
        }
    }
    let total = points.len() as u64;
    let done = AtomicU64::new(0);
    let mut values: Vec<f64> = points
        .par_iter()
        .map(|(x, n)| {
            if cancel.requested() {
                return 0.0;
            }
            let v = gather_exact(patches, ps, exitance, *x, *n);
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if d.is_multiple_of(64) || d == total {
                progress("interpolation nodes", d, total);
            }
            v
        })
        .collect();
    let (mut shared, mut split) = (0, 0);
    for users in nodes.values() {
        let (lo, hi, sum) = users.iter().fold(
            (f64::INFINITY, f64::NEG_INFINITY, 0.0),
            |(lo, hi, s), &i| (lo.min(values[i]), hi.max(values[i]), s + values[i]),
        );
        if hi - lo <= NODE_MERGE * hi.abs().max(1e-300) {
            let mean = sum / users.len() as f64;
            for &i in users {
                values[i] = mean;
            }
            shared += 1;
        } else {
            split += 1;
        }
    }
    Corners {
        values: values.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect(),
        shared_nodes: shared,
        split_nodes: split,
        private_points: private,
        evaluations: points.len(),
        time: start.elapsed(),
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
