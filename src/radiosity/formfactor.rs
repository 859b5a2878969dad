//! Form factors between patches with occlusion, by the direct kernel's exact
//! point-to-polygon machinery, and their balancing to exact reciprocity and closure.
//!
//! # Point factors
//!
//! F_ij = C(c_i → patch j): the configuration factor of patch j seen from patch i's area
//! centroid c_i (normal n_i), with patch j's occluders ([`super::pack`]); F_i→win the same
//! for the scene's windows. For a point, the visible patches and windows partition the
//! hemisphere, so Σ_j F_ij + F_i→win = 1 in a closed room up to round-off (the measured
//! raw closure error is in [`FormFactorStats::raw_closure_error`]).
//!
//! # Balancing
//!
//! The true patch-to-patch factor is the area mean of the point factor over patch i;
//! taking the centroid value is a one-point quadrature, and its error shows up as a
//! violation of reciprocity A_i F_ij = A_j F_ji. We restore reciprocity and closure
//! together with the least change that a diagonal scaling can make:
//!
//! 1. G_ij = (A_i F_ij + A_j F_ji) / 2 (symmetric: the mean of the two estimates of the
//!    exchange area);
//! 2. d_i > 0 from the symmetric Sinkhorn iteration d_i ← √(d_i t_i / Σ_j G_ij d_j) so that
//!    G'_ij = d_i d_j G_ij has row sums t_i = A_i (1 − F_i→win);
//! 3. F'_ij = G'_ij / A_i: reciprocal by construction, closed to the iteration's residual
//!    (about 1e-15).
//!
//! The change the balancing makes ([`FormFactorStats::balance_max_row_change`] and
//! friends) is the measured quadrature error of the centroid factors; see
//! `docs/interreflection.md`.

use super::cancel::Cancel;
use super::pack::PatchScene;
use super::patches::Patches;
use crate::direct::{
    configuration_factor, outside_pyramid, silhouette_halfplanes, subtract_convex, visible_window,
    window_frame, DirectScene, MIN_PIECE_AREA2,
};
use glam::DVec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Configuration factor of window `w` of `ds` seen from P (unit normal `n`) with the given
/// interior occluders: [`crate::direct::evaluate_window`] without exterior objects and
/// without the sky/ground split (with sky = ground luminance 1/π and transmittance 1 the
/// two are equal; see the unit test).
pub fn polygon_factor(ds: &DirectScene, w: usize, p: DVec3, n: DVec3, occluders: &[u32]) -> f64 {
    let Some(frame) = window_frame(ds, w, p) else {
        return 0.0;
    };
    let Some((mut pieces, pyramid)) = visible_window(ds, w, &frame, n) else {
        return 0.0;
    };
    for &k in occluders {
        if outside_pyramid(ds, k, p, &pyramid) {
            continue;
        }
        let hps = silhouette_halfplanes(ds, k, &frame, p);
        if hps.is_empty() {
            continue;
        }
        pieces = subtract_convex(pieces, &hps, MIN_PIECE_AREA2);
        if pieces.is_empty() {
            return 0.0;
        }
    }
    pieces
        .iter()
        .map(|pc| configuration_factor(&pc.poly, &frame, n))
        .sum()
}

/// Culling tolerance for a point of height `h` above a plane, of the order of the kernel's
/// own plane tolerance (`direct::PLANE_TOL`).
fn plane_tol(scale: f64, p: DVec3) -> f64 {
    1e-12 * (scale + p.length())
}

/// True when polygon `poly` lies wholly on or behind the tangent plane of (p, n).
pub(crate) fn behind_tangent(poly: &[DVec3], p: DVec3, n: DVec3, tol: f64) -> bool {
    poly.iter().all(|v| n.dot(*v - p) <= tol)
}

/// Raw (centroid) factors: row-major N × N, and F_i→win.
pub struct RawFactors {
    /// F_ij, row-major.
    pub f: Vec<f64>,
    /// F_i→windows.
    pub to_windows: Vec<f64>,
    /// Directed pairs culled before any work (back-facing, same plane).
    pub culled: u64,
    /// Directed pairs evaluated with the kernel.
    pub evaluated: u64,
    /// Evaluated pairs with a non-zero factor.
    pub nonzero: u64,
    /// Wall time.
    pub time: Duration,
}

impl RawFactors {
    /// The factors of a run that started at `start`; `nonzero` is counted from `f`.
    pub(crate) fn new(
        f: Vec<f64>,
        to_windows: Vec<f64>,
        culled: u64,
        evaluated: u64,
        start: Instant,
    ) -> Self {
        let nonzero = f.iter().filter(|v| **v != 0.0).count() as u64;
        RawFactors {
            f,
            to_windows,
            culled,
            evaluated,
            nonzero,
            time: start.elapsed(),
        }
    }
}

/// Which faces can see each other at all: `vis[f * nf + g]` is false when face g lies
/// wholly on or behind face f's plane or f behind g's (then no patch pair can exchange).
pub(crate) fn face_visibility(patches: &Patches) -> Vec<bool> {
    let nf = patches.faces.len();
    let tol = patches.tolerance;
    let mut vis = vec![false; nf * nf];
    let pts: Vec<Vec<DVec3>> = patches
        .faces
        .iter()
        .map(|g| g.polygon_uv.iter().map(|q| g.frame.point(*q)).collect())
        .collect();
    for f in 0..nf {
        for g in 0..nf {
            let ff = &patches.faces[f].frame;
            let gf = &patches.faces[g].frame;
            let g_in_front = pts[g].iter().any(|v| ff.height(*v) > tol);
            let f_in_front = pts[f].iter().any(|v| gf.height(*v) > tol);
            vis[f * nf + g] = f != g && g_in_front && f_in_front;
        }
    }
    vis
}

/// The patches j that patch i's centroid may see (ascending), and how many were culled:
/// faces that cannot see i's face, faces whose plane i's centroid is not strictly in front
/// of, and patches wholly behind i's tangent plane (each of those gives exactly 0).
pub(crate) fn row_candidates(
    patches: &Patches,
    vis: &[bool],
    scale: f64,
    i: usize,
) -> (Vec<u32>, u64) {
    let nf = patches.faces.len();
    let pi = &patches.patches[i];
    let (c, nrm) = (pi.centroid, pi.normal);
    let tol = plane_tol(scale, c);
    let mut out = Vec::new();
    let mut culled = 0u64;
    for (g, grid) in patches.faces.iter().enumerate() {
        let range = grid.first_patch..grid.first_patch + grid.patch_count;
        if !vis[pi.face as usize * nf + g] || grid.frame.height(c) <= tol {
            culled += range.len() as u64;
            continue;
        }
        for j in range {
            if behind_tangent(&patches.patches[j as usize].polygon, c, nrm, tol) {
                culled += 1;
            } else {
                out.push(j);
            }
        }
    }
    (out, culled)
}

/// Σ_w C(P → window w) with every interior object as occluder (`windows` from
/// [`super::pack::window_scene`]).
pub(crate) fn window_factor(windows: &DirectScene, p: DVec3, n: DVec3) -> f64 {
    let all = windows.all_interior();
    (0..windows.windows.len())
        .map(|w| polygon_factor(windows, w, p, n, &all))
        .sum()
}

/// Computes the centroid factors F_ij and F_i→win, in parallel over i.
pub fn raw_factors(
    patches: &Patches,
    ps: &PatchScene,
    windows: &DirectScene,
    progress: &(dyn Fn(&str, u64, u64) + Sync),
) -> RawFactors {
    raw_factors_with(patches, ps, windows, progress, Cancel::NEVER)
}

/// [`raw_factors`], stopping early when `cancel` is requested: the result is then empty
/// (no rows), so the caller must check `cancel` and drop it.
pub(crate) fn raw_factors_with(
    patches: &Patches,
    ps: &PatchScene,
    windows: &DirectScene,
    progress: &(dyn Fn(&str, u64, u64) + Sync),
    cancel: Cancel,
) -> RawFactors {
    let start = Instant::now();
    let n = patches.len();
    let vis = face_visibility(patches);
    let scale = ps.ds.scale;
    let done = AtomicU64::new(0);
    let rows: Vec<(Vec<f64>, f64, u64, u64)> = (0..n)
        .into_par_iter()
        .map(|i| {
            if cancel.requested() {
                return (Vec::new(), 0.0, 0, 0);
            }
            let pi = &patches.patches[i];
            let (c, nrm) = (pi.centroid, pi.normal);
            let (cands, culled) = row_candidates(patches, &vis, scale, i);
            let mut row = vec![0.0; n];
            for &j in &cands {
                let j = j as usize;
                let occ = &ps.face_occluders[patches.patches[j].face as usize];
                row[j] = polygon_factor(&ps.ds, j, c, nrm, occ);
            }
            let fw = window_factor(windows, c, nrm);
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if d.is_multiple_of(64) || d == n as u64 {
                progress("form factors", d, n as u64);
            }
            (row, fw, culled, cands.len() as u64)
        })
        .collect();
    if cancel.requested() {
        // Some rows are missing: assembling the matrix would only waste memory.
        return RawFactors::new(Vec::new(), Vec::new(), 0, 0, start);
    }
    let mut f = Vec::with_capacity(n * n);
    let mut to_windows = Vec::with_capacity(n);
    let (mut culled, mut evaluated) = (0, 0);
    for (row, fw, c, e) in rows {
        f.extend_from_slice(&row);
        to_windows.push(fw);
        culled += c;
        evaluated += e;
    }
    RawFactors::new(f, to_windows, culled, evaluated, start)
}

/// What the form-factor step measured.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FormFactorStats {
    /// Patches.
    pub patches: usize,
    /// Directed pairs N².
    pub pairs: u64,
    /// Directed pairs culled before any work.
    pub culled: u64,
    /// Directed pairs evaluated.
    pub evaluated: u64,
    /// Evaluated pairs with a non-zero factor.
    pub nonzero: u64,
    /// Occluders clipped to a patch plane (objects cut by a face's plane).
    pub clipped_occluders: usize,
    /// Time of the point factors.
    pub form_factor_time: Duration,
    /// Time of the balancing.
    pub balance_time: Duration,
    /// Sinkhorn iterations.
    pub balance_iterations: u32,
    /// Largest relative row-sum residual left by the iteration.
    pub balance_residual: f64,
    /// Rows that could not be balanced (no exchange at all but a non-zero target); their
    /// factors are left at zero.
    pub unbalanced_rows: usize,
    /// max_i |Σ_j F_ij + F_i→win − 1| of the centroid factors.
    pub raw_closure_error: f64,
    /// max over pairs of |A_i F_ij − A_j F_ji| / max(A_i F_ij, A_j F_ji), centroid factors
    /// (pairs where both are 0 skipped; 1 where only one direction sees the other).
    pub raw_reciprocity_max: f64,
    /// Σ_ij |A_i F_ij − A_j F_ji| / Σ_ij (A_i F_ij + A_j F_ji): the exchange-weighted mean
    /// relative reciprocity error of the centroid factors.
    pub raw_reciprocity_weighted: f64,
    /// max |F'_ij − F_ij| / F_ij over pairs with F_ij ≥ 1e-3.
    pub balance_max_rel_change: f64,
    /// max_i Σ_j |F'_ij − F_ij|: the largest fraction of a patch's hemisphere the
    /// balancing moved.
    pub balance_max_row_change: f64,
    /// Area-weighted mean over i of Σ_j |F'_ij − F_ij|.
    pub balance_mean_row_change: f64,
    /// max_i |Σ_j F'_ij + F_i→win − 1| after balancing (rows with a target).
    pub closure_error: f64,
    /// max over pairs of |A_i F'_ij − A_j F'_ji| / (A_i F'_ij) after balancing.
    pub reciprocity_error: f64,
}

/// Balanced form factors F' (dense, row-major) and F_i→win.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FormFactors {
    /// Number of patches.
    pub n: usize,
    /// F'_ij, row-major.
    pub f: Vec<f64>,
    /// F_i→windows (centroid value).
    pub to_windows: Vec<f64>,
    /// Measurements.
    pub stats: FormFactorStats,
}

impl FormFactors {
    /// F'_ij.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.f[i * self.n + j]
    }

    /// Row i of F'.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.f[i * self.n..(i + 1) * self.n]
    }

    /// y = F' x, in parallel over rows.
    pub(crate) fn apply(&self, x: &[f64]) -> Vec<f64> {
        (0..self.n)
            .into_par_iter()
            .map(|i| {
                let row = self.row(i);
                row.iter().zip(x).map(|(a, b)| a * b).sum()
            })
            .collect()
    }
}

/// Balances raw centroid factors (see the module notes) and measures the change.
/// A requested `cancel` stops the iteration where it is (the factors are then not
/// balanced: the caller drops them).
pub(crate) fn balance(
    raw: RawFactors,
    area: &[f64],
    progress: &(dyn Fn(&str, u64, u64) + Sync),
    cancel: Cancel,
) -> FormFactors {
    let start = Instant::now();
    let n = area.len();
    let rf = &raw.f;
    let raw_err = raw_errors(rf, &raw.to_windows, area);
    let mut g = exchange_areas(rf, area);
    let target: Vec<f64> = (0..n)
        .map(|i| area[i] * (1.0 - raw.to_windows[i]).max(0.0))
        .collect();
    let sk = sinkhorn(&g, &target, progress, cancel);
    // F'_ij = d_i d_j G_ij / A_i, in place of G.
    let d = &sk.d;
    g.par_chunks_mut(n).enumerate().for_each(|(i, row)| {
        for j in 0..n {
            row[j] = if area[i] > 0.0 {
                d[i] * d[j] * row[j] / area[i]
            } else {
                0.0
            };
        }
    });
    let f = g;
    let mut st = FormFactorStats {
        patches: n,
        pairs: (n * n) as u64,
        culled: raw.culled,
        evaluated: raw.evaluated,
        nonzero: raw.nonzero,
        form_factor_time: raw.time,
        balance_iterations: sk.iterations,
        balance_residual: if n == 0 { 0.0 } else { sk.residual },
        unbalanced_rows: sk.unbalanced,
        raw_closure_error: raw_err.closure,
        raw_reciprocity_max: raw_err.reciprocity_max,
        raw_reciprocity_weighted: raw_err.reciprocity_weighted,
        ..Default::default()
    };
    measure_change(&mut st, rf, &f, &raw.to_windows, &sk.d, area);
    st.balance_time = start.elapsed();
    FormFactors {
        n,
        f,
        to_windows: raw.to_windows,
        stats: st,
    }
}

/// Closure and reciprocity errors of the raw centroid factors (see
/// [`FormFactorStats::raw_closure_error`] and the reciprocity fields).
struct RawErrors {
    /// max_i |Σ_j F_ij + F_i→win − 1|.
    closure: f64,
    /// The largest relative reciprocity error of a pair.
    reciprocity_max: f64,
    /// The exchange-weighted mean relative reciprocity error.
    reciprocity_weighted: f64,
}

/// Measures the raw factors `rf` (row-major, N × N with N = `area.len()`) before any
/// change.
fn raw_errors(rf: &[f64], to_windows: &[f64], area: &[f64]) -> RawErrors {
    let n = area.len();
    let mut raw_closure: f64 = 0.0;
    for i in 0..n {
        let s: f64 = rf[i * n..(i + 1) * n].iter().sum::<f64>() + to_windows[i];
        raw_closure = raw_closure.max((s - 1.0).abs());
    }
    let (mut rec_max, mut rec_num, mut rec_den): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for i in 0..n {
        for j in i + 1..n {
            let a = area[i] * rf[i * n + j];
            let b = area[j] * rf[j * n + i];
            let m = a.max(b);
            if m > 0.0 {
                rec_max = rec_max.max((a - b).abs() / m);
                rec_num += 2.0 * (a - b).abs();
                rec_den += 2.0 * (a + b);
            }
        }
    }
    RawErrors {
        closure: raw_closure,
        reciprocity_max: rec_max,
        reciprocity_weighted: if rec_den > 0.0 {
            rec_num / rec_den
        } else {
            0.0
        },
    }
}

/// G_ij = (A_i F_ij + A_j F_ji) / 2: the symmetric mean of the two estimates of the
/// exchange area, row-major.
fn exchange_areas(rf: &[f64], area: &[f64]) -> Vec<f64> {
    let n = area.len();
    let mut g = vec![0.0; n * n];
    g.par_chunks_mut(n).enumerate().for_each(|(i, row)| {
        for j in 0..n {
            row[j] = 0.5 * (area[i] * rf[i * n + j] + area[j] * rf[j * n + i]);
        }
    });
    g
}

/// The outcome of the symmetric Sinkhorn iteration.
struct Sinkhorn {
    /// The scale factors d_i (0 for rows left out).
    d: Vec<f64>,
    /// Iterations made.
    iterations: u32,
    /// The largest relative row-sum residual at the end.
    residual: f64,
    /// Rows with a target but no exchange at all (left at zero).
    unbalanced: usize,
}

/// The row sums Σ_j G_ij d_j of the N × N matrix `g`, in parallel over rows (each row
/// summed in order, so the result does not depend on the thread count).
fn row_sums(g: &[f64], d: &[f64]) -> Vec<f64> {
    let n = d.len();
    g.par_chunks(n)
        .map(|row| row.iter().zip(d).map(|(a, b)| a * b).sum())
        .collect()
}

/// Scale factors d with Σ_j d_i d_j G_ij = `target[i]` by d_i ← √(d_i t_i / Σ_j G_ij d_j).
/// Rows with no target or no exchange are left out (d_i = 0). It stops at a residual
/// below 1e-14, or when rounding stops the progress (no 0.1 % gain in 50 iterations once
/// below 1e-11, or in 1000), or after 20 000 iterations.
fn sinkhorn(
    g: &[f64],
    target: &[f64],
    progress: &(dyn Fn(&str, u64, u64) + Sync),
    cancel: Cancel,
) -> Sinkhorn {
    let n = target.len();
    let mut d = vec![1.0; n];
    let s0 = row_sums(g, &d);
    let mut unbalanced = 0;
    for i in 0..n {
        if target[i] <= 0.0 || s0[i] <= 0.0 {
            if target[i] > 0.0 {
                unbalanced += 1;
            }
            d[i] = 0.0;
        }
    }
    let mut iterations = 0u32;
    let mut residual = f64::INFINITY;
    let mut best = f64::INFINITY;
    let mut stall = 0;
    const MAX_ITER: u32 = 20_000;
    while iterations < MAX_ITER && !cancel.requested() {
        let s = row_sums(g, &d);
        residual = 0.0;
        for i in 0..n {
            if d[i] > 0.0 {
                residual = residual.max((d[i] * s[i] / target[i] - 1.0).abs());
            }
        }
        if residual < 1e-14 {
            break;
        }
        // Stop when rounding stops the progress.
        if residual < best * 0.999 {
            best = residual;
            stall = 0;
        } else {
            stall += 1;
            if (stall > 50 && residual < 1e-11) || stall > 1000 {
                break;
            }
        }
        for i in 0..n {
            if d[i] > 0.0 && s[i] > 0.0 {
                d[i] = (d[i] * target[i] / s[i]).sqrt();
            }
        }
        iterations += 1;
        if iterations.is_multiple_of(16) {
            progress("balancing", iterations as u64, MAX_ITER as u64);
        }
    }
    Sinkhorn {
        d,
        iterations,
        residual,
        unbalanced,
    }
}

/// Fills the change the balancing made (raw `rf` → balanced `f`) and the balanced
/// closure and reciprocity errors into `st`; rows left out of the balancing (d_i = 0)
/// have no closure to meet.
fn measure_change(
    st: &mut FormFactorStats,
    rf: &[f64],
    f: &[f64],
    to_windows: &[f64],
    d: &[f64],
    area: &[f64],
) {
    let n = area.len();
    let per_row: Vec<(f64, f64, f64, f64, f64)> = (0..n)
        .into_par_iter()
        .map(|i| {
            let (mut rel, mut row_change, mut sum, mut rec) = (0.0f64, 0.0, 0.0, 0.0f64);
            for j in 0..n {
                let (a, b) = (rf[i * n + j], f[i * n + j]);
                row_change += (a - b).abs();
                sum += b;
                if a >= 1e-3 {
                    rel = rel.max((a - b).abs() / a);
                }
                let x = area[i] * b;
                if x > 0.0 {
                    rec = rec.max((x - area[j] * f[j * n + i]).abs() / x);
                }
            }
            let closure = if d[i] > 0.0 {
                (sum + to_windows[i] - 1.0).abs()
            } else {
                0.0
            };
            (rel, row_change, closure, rec, area[i] * row_change)
        })
        .collect();
    let total_area: f64 = area.iter().sum();
    let mut weighted = 0.0;
    for (rel, row, clo, rec, w) in per_row {
        st.balance_max_rel_change = st.balance_max_rel_change.max(rel);
        st.balance_max_row_change = st.balance_max_row_change.max(row);
        st.closure_error = st.closure_error.max(clo);
        st.reciprocity_error = st.reciprocity_error.max(rec);
        weighted += w;
    }
    st.balance_mean_row_change = if total_area > 0.0 {
        weighted / total_area
    } else {
        0.0
    };
}
