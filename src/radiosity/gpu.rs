//! Form factors and the exact gather on the GPU, through the direct kernel
//! (`shaders/direct.wgsl`) exactly as it is, with the f64 CPU code of this module's
//! siblings as the mirror and the fallback.
//!
//! The kernel evaluates, per sample, Σ_w π τ_w (L_sky C_sky,w + L_ground C_ground,w) over
//! all windows of its scene, each window with the occluders of the sample's list for that
//! window (or skipped when the list says `unlit`). With the patches packed as windows
//! ([`super::pack::patch_scene`]: sky and ground luminance 1/π) that sum is Σ_j τ_j C_j:
//!
//! * **Form factors** need one value per (i, j), not the sum over j. The patches are
//!   taken in blocks of [`BLOCK`]; a block's scene has the block's patches as its windows,
//!   and its lists have one group per patch k of the block in which every window but k is
//!   `unlit`. A sample (centroid of i, normal of i, list group of j) then returns
//!   C(c_i → patch j) with j's occluders. The pairs are the ones the CPU path evaluates
//!   (the same culling).
//! * **Exact gather**: the patches as windows with transmittance = exitance, and a single
//!   list group (each patch's occluders, `unlit` where the exitance is 0) shared by every
//!   sample: the kernel returns Σ_j M_j C_j(P). Dispatched in blocks of
//!   [`GATHER_BLOCK`] patches (see there why) and summed.
//!
//! Samples the kernel flags (a fixed capacity overflowed) are recomputed in f64 on the CPU.
//! The values are f32: see `docs/interreflection.md` for the measured differences.

use super::formfactor::RawFactors;
use super::formfactor::{face_visibility, polygon_factor, row_candidates, window_factor};
use super::pack::{window_scene, PatchScene};
use super::patches::Patches;
use super::Solution;
use crate::gpu::pack::{scene_origin, Decoded, GpuList, GpuSample};
use crate::gpu::{DirectKernel, GpuContext, GpuScene};
use crate::scene::Scene;
use crate::Result;
use glam::DVec3;
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// Patches per block of the form-factor dispatch (each sample loops over the block's
/// windows; all but one are skipped by their `unlit` list entry).
pub(crate) const BLOCK: usize = 32;

/// What a GPU evaluation did besides the numbers.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GpuRunStats {
    /// Samples evaluated on the GPU.
    pub samples: usize,
    /// Samples the kernel flagged and the CPU recomputed.
    pub overflowed: usize,
    /// Kernel time including upload and readback, summed over dispatches.
    pub kernel_time: Duration,
}

fn occluder_items(ps: &PatchScene) -> (Vec<u32>, Vec<u32>) {
    let mut items = Vec::new();
    let mut first = Vec::with_capacity(ps.face_occluders.len());
    for occ in &ps.face_occluders {
        first.push(items.len() as u32);
        items.extend_from_slice(occ);
    }
    (items, first)
}

/// The list groups of one block of patches b0 .. b0 + bw: group k leaves every window
/// but k `unlit`, and gives window k the occluders of its patch's face.
fn block_lists(
    patches: &Patches,
    ps: &PatchScene,
    face_first: &[u32],
    b0: usize,
    bw: usize,
) -> Vec<GpuList> {
    let mut lists = vec![
        GpuList {
            unlit: 1,
            ..Default::default()
        };
        bw * bw
    ];
    for k in 0..bw {
        let face = patches.patches[b0 + k].face as usize;
        lists[k * bw + k] = GpuList {
            occ_first: face_first[face],
            occ_count: ps.face_occluders[face].len() as u32,
            ..Default::default()
        };
    }
    lists
}

/// The f64 factors of the flagged samples `redo` of a block's `pairs`, as (index into
/// the N × N matrix, value).
fn redo_in_f64(
    patches: &Patches,
    ps: &PatchScene,
    pairs: &[(u32, u32)],
    redo: &[usize],
) -> Vec<(usize, f64)> {
    let n = patches.len();
    redo.par_iter()
        .map(|&s| {
            let (i, j) = pairs[s];
            let p = &patches.patches[i as usize];
            let occ = &ps.face_occluders[patches.patches[j as usize].face as usize];
            let idx = i as usize * n + j as usize;
            (
                idx,
                polygon_factor(&ps.ds, j as usize, p.centroid, p.normal, occ),
            )
        })
        .collect()
}

/// The centroid factors on the GPU (F_i→win on the CPU: one evaluation per patch).
pub fn raw_factors_gpu(
    ctx: &GpuContext,
    scene: &Scene,
    patches: &Patches,
    ps: &PatchScene,
    progress: &(dyn Fn(&str, u64, u64) + Sync),
) -> Result<(RawFactors, GpuRunStats)> {
    let start = Instant::now();
    let n = patches.len();
    let vis = face_visibility(patches);
    let scale = ps.ds.scale;
    let cands: Vec<(Vec<u32>, u64)> = (0..n)
        .into_par_iter()
        .map(|i| row_candidates(patches, &vis, scale, i))
        .collect();
    let culled: u64 = cands.iter().map(|c| c.1).sum();
    // Pairs grouped by the block of j.
    let blocks = n.div_ceil(BLOCK);
    let mut by_block: Vec<Vec<(u32, u32)>> = vec![Vec::new(); blocks];
    for (i, (row, _)) in cands.iter().enumerate() {
        for &j in row {
            by_block[j as usize / BLOCK].push((i as u32, j));
        }
    }
    let full = GpuScene::new(&ps.ds, scene_origin(scene));
    let kernel = DirectKernel::new(ctx);
    let (items, face_first) = occluder_items(ps);
    let mut f = vec![0.0; n * n];
    let mut stats = GpuRunStats::default();
    for (b, pairs) in by_block.iter().enumerate() {
        if pairs.is_empty() {
            continue;
        }
        let b0 = b * BLOCK;
        let b1 = (b0 + BLOCK).min(n);
        let bw = b1 - b0;
        let mut bs = full.clone();
        bs.windows = full.windows[b0..b1].to_vec();
        bs.params.window_count = bw as u32;
        let lists = block_lists(patches, ps, &face_first, b0, bw);
        let samples: Vec<GpuSample> = pairs
            .iter()
            .map(|&(i, j)| {
                let p = &patches.patches[i as usize];
                bs.sample(p.centroid, p.normal, (j as usize - b0) as u32 * bw as u32)
            })
            .collect();
        let run = kernel.run(ctx, &bs, &samples, &lists, &items)?;
        stats.kernel_time += run.kernel_time;
        stats.samples += samples.len();
        let decoded = Decoded::new(&run.results);
        let redo = decoded.flagged;
        stats.overflowed += redo.len();
        for (value, &(i, j)) in decoded.values.iter().zip(pairs) {
            f[i as usize * n + j as usize] = value.total();
        }
        for (idx, v) in redo_in_f64(patches, ps, pairs, &redo) {
            f[idx] = v;
        }
        progress("form factors (GPU)", (b + 1) as u64, blocks as u64);
    }
    ctx.check()?;
    let windows = window_scene(scene);
    let to_windows: Vec<f64> = patches
        .patches
        .par_iter()
        .map(|p| window_factor(&windows, p.centroid, p.normal))
        .collect();
    let evaluated = stats.samples as u64;
    let raw = RawFactors::new(f, to_windows, culled, evaluated, start);
    Ok((raw, stats))
}

/// Windows per scene in the gather dispatch: on lavapipe (Mesa 22.3.6, llvmpipe) the
/// direct kernel returns wrong sums once one sample processes occluders for more than
/// about 140 windows (measured: ≤ 129 windows agree with the f64 CPU to 4e-7; 200 lit
/// windows with occluders differ by up to 87 %, and a sample's value depends on the
/// other samples of the dispatch; see `docs/interreflection.md`), so the gather is split
/// into blocks of this many patches and summed.
pub(crate) const GATHER_BLOCK: usize = 64;

/// Exact indirect illuminance at points on the GPU: Σ_j M_j C_j(P) for each (P, n), plus
/// the outside's share ([`Solution::returned_at`], f64 on the CPU).
pub fn gather_gpu(
    ctx: &GpuContext,
    scene: &Scene,
    solution: &Solution,
    points: &[(DVec3, DVec3)],
) -> Result<(Vec<f64>, GpuRunStats)> {
    let Some(ds) = solution.gather_scene() else {
        return Ok((vec![0.0; points.len()], GpuRunStats::default()));
    };
    let full = GpuScene::new(&ds, scene_origin(scene));
    let (entries, items) = solution.gather_lists();
    let kernel = DirectKernel::new(ctx);
    let n = entries.len();
    let mut out = vec![0.0; points.len()];
    let mut flagged = vec![false; points.len()];
    let mut stats = GpuRunStats::default();
    for b0 in (0..n).step_by(GATHER_BLOCK) {
        let b1 = (b0 + GATHER_BLOCK).min(n);
        if entries[b0..b1].iter().all(|e| e.2) {
            continue;
        }
        let mut bs = full.clone();
        bs.windows = full.windows[b0..b1].to_vec();
        bs.params.window_count = (b1 - b0) as u32;
        let lists: Vec<GpuList> = entries[b0..b1]
            .iter()
            .map(|&(first, count, skip)| GpuList {
                occ_first: first,
                occ_count: count,
                unlit: skip as u32,
                ..Default::default()
            })
            .collect();
        let samples: Vec<GpuSample> = points.iter().map(|(p, n)| bs.sample(*p, *n, 0)).collect();
        let run = kernel.run(ctx, &bs, &samples, &lists, &items)?;
        stats.kernel_time += run.kernel_time;
        stats.samples += samples.len();
        let decoded = Decoded::new(&run.results);
        for (k, value) in decoded.values.iter().enumerate() {
            out[k] += value.total();
        }
        for k in decoded.flagged {
            flagged[k] = true;
        }
    }
    ctx.check()?;
    let redo: Vec<usize> = (0..points.len()).filter(|&s| flagged[s]).collect();
    let fixed: Vec<(usize, f64)> = redo
        .par_iter()
        .map(|&s| (s, solution.indirect_exact(points[s].0, points[s].1)))
        .collect();
    // The outside's share (a thick wall's reveals lit by the room) is CPU f64; the
    // redone samples have it already.
    if solution.outside().is_some() {
        let back: Vec<f64> = points
            .par_iter()
            .map(|(p, n)| solution.returned_at(*p, *n))
            .collect();
        for (o, b) in out.iter_mut().zip(back) {
            *o += b;
        }
    }
    for (s, v) in fixed {
        out[s] = v;
    }
    stats.overflowed = redo.len();
    Ok((out, stats))
}
