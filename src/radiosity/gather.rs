//! Indirect illuminance at a point: the exact gather E_ind(P) = Σ_j M_j C_j(P) over the
//! patches with occlusion (the same kernel as the form factors), and the seed's fast mode,
//! bilinear interpolation from exact gathers at the four corners of the patch's cell.
//!
//! # Corner values
//!
//! The grid nodes of a face are shared by the cells around them. A node that lies in a
//! patch (inside or on its boundary) is evaluated once per face, at the node moved by
//! [`NUDGE`] × max(1 m, room diameter) towards the mean centroid of the patches that use
//! it: on a face's rim, a window's edge or a contact footprint's edge the illuminance
//! jumps (a point exactly on the floor–wall line sees the wall edge-on), and the nudge
//! takes the value on the patches' side, the limit the interpolation needs. Inside a face
//! the mean centroid is the node itself and nothing moves. A cell corner that is not in
//! its patch (a cell cut by the face's rim or by a window that does not align with the
//! grid) gets a private value, evaluated at the nearest point of the patch, nudged
//! inwards.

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
pub const NUDGE: f64 = 1e-6;

/// Exact indirect illuminance at P with unit normal `n`: Σ_j M_j C(P → patch j) with the
/// patches' occluders. Patches in P's own plane, behind P's tangent plane or with P behind
/// theirs contribute nothing and are skipped before any work.
pub fn gather_exact(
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
        for j in grid.first_patch as usize..(grid.first_patch + grid.patch_count) as usize {
            let m = exitance[j];
            if m == 0.0 || behind_tangent(&patches.patches[j].polygon, p, n, tol) {
                continue;
            }
            e += m * polygon_factor(&ps.ds, j, p, n, occ);
        }
    }
    e
}

/// True when q lies in the convex polygon (anticlockwise) or within `tol` of it.
pub fn contains(poly: &[DVec2], q: DVec2, tol: f64) -> bool {
    let m = poly.len();
    (0..m).all(|k| {
        let a = poly[k];
        let d = poly[(k + 1) % m] - a;
        let len = d.length();
        len == 0.0 || d.perp_dot(q - a) / len >= -tol
    })
}

/// The point of the convex polygon nearest to q (q itself when inside).
pub fn nearest_point(poly: &[DVec2], q: DVec2) -> DVec2 {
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
pub fn distance(poly: &[DVec2], q: DVec2) -> f64 {
    (nearest_point(poly, q) - q).length()
}

/// Exact gathers at the four corners of every patch's cell.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Corners {
    /// Per patch, the values at cell corners (a, b), (a+1, b), (a+1, b+1), (a, b+1).
    pub values: Vec<[f64; 4]>,
    /// Shared grid nodes evaluated.
    pub shared_nodes: usize,
    /// Private corner points evaluated (corners outside their patch).
    pub private_points: usize,
    /// Wall time.
    pub time: Duration,
}

enum CornerRef {
    Shared(usize),
    Private(usize),
}

/// Evaluates the corner values (see the module notes).
pub fn corner_values(
    patches: &Patches,
    ps: &PatchScene,
    exitance: &[f64],
    progress: &(dyn Fn(&str, u64, u64) + Sync),
) -> Corners {
    let start = Instant::now();
    let eps = NUDGE * (patches.tolerance / 1e-6);
    // Points to evaluate: (position, normal).
    let mut points: Vec<(DVec3, DVec3)> = Vec::new();
    let mut refs: Vec<[CornerRef; 4]> = Vec::with_capacity(patches.len());
    let mut shared = 0;
    let mut private = 0;
    for grid in &patches.faces {
        let nu = grid.nu() + 1;
        let frame = &grid.frame;
        // Shared node → (point index, Σ user centroids, users).
        let mut nodes: HashMap<usize, (usize, DVec2, u32)> = HashMap::new();
        let range = grid.first_patch as usize..(grid.first_patch + grid.patch_count) as usize;
        let ctol = 1e-9 * patches.patch_size.max(patches.tolerance);
        for p in &patches.patches[range] {
            let (a, b) = (p.cell.0 as usize, p.cell.1 as usize);
            let corner_ids = [(a, b), (a + 1, b), (a + 1, b + 1), (a, b + 1)];
            let r = corner_ids.map(|(ia, ib)| {
                let q = DVec2::new(grid.us[ia], grid.vs[ib]);
                if contains(&p.uv, q, ctol) {
                    let key = ia + ib * nu;
                    let e = nodes.entry(key).or_insert_with(|| {
                        points.push((frame.point(q), frame.normal));
                        shared += 1;
                        (points.len() - 1, DVec2::ZERO, 0)
                    });
                    e.1 += p.centroid_uv;
                    e.2 += 1;
                    CornerRef::Shared(e.0)
                } else {
                    let x = nearest_point(&p.uv, q);
                    let to_c = p.centroid_uv - x;
                    let x = if to_c.length() > 0.0 {
                        x + to_c * (eps / to_c.length()).min(0.5)
                    } else {
                        x
                    };
                    points.push((frame.point(x), frame.normal));
                    private += 1;
                    CornerRef::Private(points.len() - 1)
                }
            });
            refs.push(r);
        }
        // Move each shared node towards its users' mean centroid.
        for (key, (idx, sum, count)) in nodes {
            let q = DVec2::new(grid.us[key % nu], grid.vs[key / nu]);
            let d = sum / count as f64 - q;
            let cell = (grid.us[1] - grid.us[0]).min(grid.vs[1] - grid.vs[0]);
            if d.length() > 1e-6 * cell {
                points[idx].0 = frame.point(q + d * (eps / d.length()));
            }
        }
    }
    let total = points.len() as u64;
    let done = AtomicU64::new(0);
    let values: Vec<f64> = points
        .par_iter()
        .map(|(x, n)| {
            let v = gather_exact(patches, ps, exitance, *x, *n);
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if d % 64 == 0 || d == total {
                progress("interpolation nodes", d, total);
            }
            v
        })
        .collect();
    let values = refs
        .iter()
        .map(|r| {
            r.each_ref().map(|c| match c {
                CornerRef::Shared(i) | CornerRef::Private(i) => values[*i],
            })
        })
        .collect();
    Corners {
        values,
        shared_nodes: shared,
        private_points: private,
        time: start.elapsed(),
    }
}

/// The patch of face `face` that a point with frame coordinates `q` belongs to: the one
/// of its cell containing it, else the nearest patch of the face.
pub fn patch_at(patches: &Patches, face: u32, q: DVec2) -> Option<u32> {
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
pub fn interpolate(patches: &Patches, corners: &[[f64; 4]], face: u32, p: DVec3) -> f64 {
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
