//! Interreflection (radiosity) between the room's faces and the interior objects, after
//! the seed paper: patches, exact occluded point-to-patch form factors, bounces, and the
//! indirect illuminance at any point. See `docs/interreflection.md`.
//!
//! The steps, one file each:
//!
//! 1. [`patches`]: every receiving face cut into a grid of cells of edge ≤ `patch_size`,
//!    minus windows and covered (contact) parts; grid nodes shared between neighbours.
//! 2. [`pack`]: the patches packed as the direct kernel's "windows"
//!    ([`crate::direct::DirectScene`]), with per-face occluder lists (objects cut by a
//!    patch's plane are clipped to its front).
//! 3. [`formfactor`]: F_ij = C(centroid_i → patch j) and F_i→win with occlusion, by the
//!    kernel's clipped-contour machinery in f64, in parallel, stored once in f32 (the one
//!    N² buffer, 4 N² bytes); then symmetric Sinkhorn balancing to exact reciprocity and
//!    closure (the balanced F' is formed from F on the fly), measuring the change it makes.
//! 4. [`solve`]: the Neumann series (fixed bounces or converge) and the flux balance.
//! 5. [`gather`]: the exact gather E_ind(P) = Σ_j M_j C_j(P) and the interpolated mode.
//!
//! [`outside`] couples the patches to the reflectance exteriors that they see through the
//! windows (a thick wall's reveals, a neighbouring building): the light the room sends
//! out onto them comes back in as one more reflection in the bounces and in every gather.
//!
//! The solution does not depend on the camera; [`Solution::cached`] keeps solutions per
//! scene content ([`cache_key`]) for the whole process.
//!
//! **Cancellation.** The preview's solves can be stopped between rows, iterations and
//! bounces ([`cancel`]); every other caller's solve runs to the end as before.
//!
//! **GPU.** [`gpu`] runs the form factors ([`Enclosure::build_gpu`]) and the exact gather
//! ([`gpu::gather_gpu`]) through the WGSL direct kernel unchanged: the patches are packed
//! as its windows, per-window occluder lists select each patch's occluders, and `unlit`
//! list entries single out one window per sample for the per-pair factors. The f64 CPU
//! path is the default and the reference; see `docs/interreflection.md` for the measured
//! differences and a lavapipe problem with scenes of more than ~130 windows.
//!
//! Progress stages reported through the callback: "patches", "form factors" (or "form
//! factors (GPU)"), "balancing", "direct at patches", "bounces" (total 0 in converge
//! mode), "interpolation nodes".

pub(crate) mod cancel;
pub mod estimate;
pub mod formfactor;
pub mod gather;
pub mod gpu;
pub mod outside;
pub mod pack;
pub mod patches;
pub mod solve;

pub use formfactor::{FormFactorStats, FormFactors};
pub use gather::Corners;
pub use outside::{OutsideSide, Returned, SideOwner};
pub use pack::PatchScene;
pub use patches::{FaceGrid, Patch, Patches};
pub use solve::{Bounced, FluxBalance};

pub(crate) use cancel::Cancel;

use crate::classify::receiving_faces;
use crate::direct::{direct_illuminance, DirectScene};
use crate::scene::{Bounces, Scene};
use crate::{Error, Result};
use glam::DVec3;
use rayon::prelude::*;
use std::hash::{Hash, Hasher};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

/// Most patches a solution may have (the raw factors are stored dense, once, in f32:
/// 4 N² bytes, 1.6 GB at 20 000 patches; see `formfactor::FormFactors`).
pub(crate) const MAX_PATCHES: usize = crate::scene::MAX_PATCHES;

/// Progress callback: (stage, done, total); total 0 when unknown.
pub(crate) type Progress<'a> = &'a (dyn Fn(&str, u64, u64) + Sync);

/// How to solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Bounces.
    pub bounces: Bounces,
    /// Maximum patch edge, m.
    pub patch_size: f64,
    /// Evaluate the corner values for the interpolated mode (an exact gather per grid
    /// node; about as much work as the form factors).
    pub interpolation: bool,
}

impl Options {
    /// The scene's `[interreflection]` settings, with interpolation nodes.
    pub(crate) fn of(scene: &Scene) -> Self {
        Options {
            bounces: scene.interreflection.bounces,
            patch_size: scene.interreflection.patch_size,
            interpolation: true,
        }
    }
}

/// True when the scene needs no interreflection: bounces = 0, every reflectance 0, or no
/// window (no light enters).
pub fn is_off(scene: &Scene) -> bool {
    scene.interreflection.bounces == Bounces::Fixed(0)
        || scene.windows.is_empty()
        || (scene.room.face_reflectance.iter().all(|r| *r == 0.0)
            && scene.objects.iter().all(|o| !o.reflects()))
}

/// The geometry part of a solution, independent of the light: patches, their packing and
/// the balanced form factors.
#[derive(Clone, Debug, PartialEq)]
pub struct Enclosure {
    /// The patches.
    pub patches: Patches,
    /// The patches packed as kernel windows, with per-face occluder lists.
    pub scene: PatchScene,
    /// Balanced form factors.
    pub form_factors: FormFactors,
    /// Time to cut the patches.
    pub patch_time: Duration,
}

impl Enclosure {
    /// Cuts the scene's faces into patches and computes the balanced form factors (f64,
    /// CPU).
    pub fn build(scene: &Scene, patch_size: f64, progress: Progress) -> Result<Enclosure> {
        Self::build_cancellable(scene, patch_size, progress, Cancel::NEVER)
    }

    /// [`Enclosure::build`], stopped with an error when `cancel` is requested.
    pub(crate) fn build_cancellable(
        scene: &Scene,
        patch_size: f64,
        progress: Progress,
        cancel: Cancel,
    ) -> Result<Enclosure> {
        Self::build_inner(scene, patch_size, progress, cancel, |patches, ps| {
            let windows = pack::window_scene(scene);
            Ok(formfactor::raw_factors_compact(
                patches, ps, &windows, progress, cancel,
            ))
        })
    }

    /// As [`Enclosure::build`] with the point factors from the GPU kernel (f32; flagged
    /// samples and the window factors in f64 on the CPU), and what the GPU did.
    pub fn build_gpu(
        ctx: &crate::gpu::GpuContext,
        scene: &Scene,
        patch_size: f64,
        progress: Progress,
    ) -> Result<(Enclosure, gpu::GpuRunStats)> {
        let mut stats = gpu::GpuRunStats::default();
        let e = Self::build_inner(scene, patch_size, progress, Cancel::NEVER, |patches, ps| {
            let (raw, st) = gpu::raw_factors_gpu(ctx, scene, patches, ps, progress)?;
            stats = st;
            Ok(formfactor::CompactRaw::from(raw))
        })?;
        Ok((e, stats))
    }

    fn build_inner(
        scene: &Scene,
        patch_size: f64,
        progress: Progress,
        cancel: Cancel,
        mut raw_factors: impl FnMut(&Patches, &PatchScene) -> Result<formfactor::CompactRaw>,
    ) -> Result<Enclosure> {
        if !(patch_size > 0.0 && patch_size.is_finite()) {
            return Err(Error::Runtime(format!(
                "interreflection: patch_size must be a finite number > 0, found {patch_size}"
            )));
        }
        let start = Instant::now();
        let patches = cut_patches(scene, patch_size)?;
        let ps = pack::patch_scene(scene, &patches);
        let patch_time = start.elapsed();
        progress("patches", patches.len() as u64, patches.len() as u64);
        cancel.check()?;
        let raw = raw_factors(&patches, &ps)?;
        cancel.check()?;
        let area: Vec<f64> = patches.patches.iter().map(|p| p.area).collect();
        let mut ff = formfactor::balance(raw, &area, progress, cancel);
        cancel.check()?;
        ff.stats.clipped_occluders = ps.clipped;
        Ok(Enclosure {
            patches,
            scene: ps,
            form_factors: ff,
            patch_time,
        })
    }

    /// Patch areas.
    pub fn areas(&self) -> Vec<f64> {
        self.patches.patches.iter().map(|p| p.area).collect()
    }

    /// Patch reflectances.
    pub(crate) fn reflectances(&self) -> Vec<f64> {
        self.patches.patches.iter().map(|p| p.reflectance).collect()
    }

    /// Exact direct illuminance of `scene` at every patch centroid (all interior and
    /// exterior objects, the scene's sky and ground), in parallel.
    pub fn direct(&self, scene: &Scene, progress: Progress) -> Vec<f64> {
        let ds = DirectScene::new(scene);
        let n = self.patches.len() as u64;
        let done = AtomicU64::new(0);
        self.patches
            .patches
            .par_iter()
            .map(|p| {
                let e = direct_illuminance(&ds, p.centroid, p.normal).total();
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                if d.is_multiple_of(64) || d == n {
                    progress("direct at patches", d, n);
                }
                e
            })
            .collect()
    }
}

/// The scene's receiving faces cut into patches of at most `patch_size`, refused (before
/// cutting, from an estimate, when it is far over) when there would be more than
/// [`MAX_PATCHES`]: the one cut of the solve and of its estimate for `check`.
pub(crate) fn cut_patches(scene: &Scene, patch_size: f64) -> Result<Patches> {
    let faces = receiving_faces(scene);
    let estimate = patches::estimate_patch_count(&faces, patch_size);
    if estimate > 4 * MAX_PATCHES {
        return Err(too_many(estimate, patch_size));
    }
    let patches = patches::build_patches(scene, &faces, patch_size);
    if patches.len() > MAX_PATCHES {
        return Err(too_many(patches.len(), patch_size));
    }
    Ok(patches)
}

fn too_many(n: usize, size: f64) -> Error {
    Error::Runtime(format!(
        "interreflection: patch_size {size:.3e} m makes about {n} patches, more than the limit \
         of {MAX_PATCHES}; use a larger patch_size"
    ))
}

/// What a solve measured.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SolveStats {
    /// Patches.
    pub patches: usize,
    /// Directed patch pairs N².
    pub pairs: u64,
    /// Pairs culled before any work (back-facing, same plane).
    pub culled_pairs: u64,
    /// Pairs evaluated with the kernel.
    pub evaluated_pairs: u64,
    /// Form-factor details (balancing change, raw closure and reciprocity, ...).
    pub form_factors: FormFactorStats,
    /// Time to cut patches.
    pub patch_time: Duration,
    /// Time of the direct illuminance at the patch centroids.
    pub direct_time: Duration,
    /// Time of the point form factors.
    pub form_factor_time: Duration,
    /// Time of the balancing.
    pub balance_time: Duration,
    /// Time of the bounces.
    pub bounce_time: Duration,
    /// Time of the interpolation nodes.
    pub node_time: Duration,
    /// Orders propagated.
    pub orders: u32,
    /// Converge mode met its criterion (always true for fixed bounces).
    pub converged: bool,
    /// Interpolation corner gathers evaluated (one per shared grid node, one per user
    /// elsewhere; at most 4 per patch).
    pub nodes: usize,
}

impl std::fmt::Display for SolveStats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = &self.form_factors;
        writeln!(
            f,
            "interreflection: {} patches, {} pairs ({} culled, {} evaluated), {} orders{}",
            self.patches,
            self.pairs,
            self.culled_pairs,
            self.evaluated_pairs,
            self.orders,
            if self.converged {
                ""
            } else {
                " (not converged)"
            }
        )?;
        writeln!(
            f,
            "  times: patches {:.3} s, direct {:.3} s, form factors {:.3} s, balancing {:.3} s, \
             bounces {:.3} s, interpolation nodes {:.3} s ({} points)",
            self.patch_time.as_secs_f64(),
            self.direct_time.as_secs_f64(),
            self.form_factor_time.as_secs_f64(),
            self.balance_time.as_secs_f64(),
            self.bounce_time.as_secs_f64(),
            self.node_time.as_secs_f64(),
            self.nodes
        )?;
        write!(
            f,
            "  centroid factors: closure error {:.1e}, reciprocity error max {:.2e} \
             (exchange-weighted {:.2e}); balancing ({} iterations) moved at most {:.2e} of a \
             hemisphere (mean {:.2e}), max relative change {:.2e} (F ≥ 1e-3); after: closure \
             {:.1e}, reciprocity {:.1e}",
            s.raw_closure_error,
            s.raw_reciprocity_max,
            s.raw_reciprocity_weighted,
            s.balance_iterations,
            s.balance_max_row_change,
            s.balance_mean_row_change,
            s.balance_max_rel_change,
            s.closure_error,
            s.reciprocity_error
        )
    }
}

/// An interreflection solution: patch values and what is needed to gather at any point.
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    enclosure: Option<Arc<Enclosure>>,
    direct: Vec<f64>,
    bounced: Bounced,
    corners: Vec<[f64; 4]>,
    returned: Option<Returned>,
    stats: SolveStats,
    key: u64,
}

impl Solution {
    /// The solution with nothing to do (interreflection off): every value 0.
    pub fn trivial() -> Solution {
        Solution {
            enclosure: None,
            direct: Vec::new(),
            bounced: Bounced {
                converged: true,
                ..Default::default()
            },
            corners: Vec::new(),
            returned: None,
            stats: SolveStats {
                converged: true,
                ..Default::default()
            },
            key: 0,
        }
    }

    /// Solves the scene with its `[interreflection]` settings (trivial when
    /// [`is_off`]).
    pub fn solve(scene: &Scene, progress: impl Fn(&str, u64, u64) + Sync) -> Result<Solution> {
        Self::solve_with(scene, &Options::of(scene), &progress)
    }

    /// Solves with explicit options (trivial when [`is_off`] for the scene's windows and
    /// reflectances, or `opts.bounces` is 0).
    pub fn solve_with(scene: &Scene, opts: &Options, progress: Progress) -> Result<Solution> {
        Self::solve_cancellable(scene, opts, progress, Cancel::NEVER)
    }

    /// [`Solution::solve_with`], stopped with an error ([`cancel::CANCELLED`]) when
    /// `cancel` is requested before it is done.
    pub(crate) fn solve_cancellable(
        scene: &Scene,
        opts: &Options,
        progress: Progress,
        cancel: Cancel,
    ) -> Result<Solution> {
        if let Some(s) = Self::nothing_to_solve(scene, opts) {
            return Ok(s);
        }
        let enc = Arc::new(Enclosure::build_cancellable(
            scene,
            opts.patch_size,
            progress,
            cancel,
        )?);
        let s = Self::from_scene_enclosure(scene, enc, opts, progress, cancel);
        // The stages after the form factors leave zeros where they stopped.
        cancel.check()?;
        Ok(s)
    }

    /// As [`Solution::solve_with`] with the form factors from the GPU kernel (the direct
    /// illuminance at the patches, the bounces and the interpolation nodes stay on the CPU
    /// in f64).
    pub fn solve_gpu(
        ctx: &crate::gpu::GpuContext,
        scene: &Scene,
        opts: &Options,
        progress: Progress,
    ) -> Result<Solution> {
        if let Some(s) = Self::nothing_to_solve(scene, opts) {
            return Ok(s);
        }
        let (enc, _) = Enclosure::build_gpu(ctx, scene, opts.patch_size, progress)?;
        Ok(Self::from_scene_enclosure(
            scene,
            Arc::new(enc),
            opts,
            progress,
            Cancel::NEVER,
        ))
    }

    /// The trivial solution (keyed to the scene) when there is nothing to solve with
    /// `opts`: [`is_off`] for the scene with `opts.bounces`.
    fn nothing_to_solve(scene: &Scene, opts: &Options) -> Option<Solution> {
        let mut probe = scene.clone();
        probe.interreflection.bounces = opts.bounces;
        is_off(&probe).then(|| {
            let mut s = Solution::trivial();
            s.key = cache_key(scene);
            s
        })
    }

    fn from_scene_enclosure(
        scene: &Scene,
        enc: Arc<Enclosure>,
        opts: &Options,
        progress: Progress,
        cancel: Cancel,
    ) -> Solution {
        let t = Instant::now();
        let direct = enc.direct(scene, progress);
        let outside = outside::Coupling::build(scene, &enc.patches);
        let direct_time = t.elapsed();
        let mut s = Solution::from_enclosure_with(
            enc,
            outside,
            direct,
            opts.bounces,
            opts.interpolation,
            progress,
            cancel,
        );
        s.stats.direct_time = direct_time;
        s.key = cache_key(scene);
        s
    }

    /// Solves with a given direct illuminance per patch (`direct[i]` at patch i's
    /// centroid), e.g. a known flux on one face of a closed enclosure.
    pub fn from_enclosure(
        enclosure: Arc<Enclosure>,
        direct: Vec<f64>,
        bounces: Bounces,
        interpolation: bool,
        progress: Progress,
    ) -> Solution {
        Self::from_enclosure_with(
            enclosure,
            None,
            direct,
            bounces,
            interpolation,
            progress,
            Cancel::NEVER,
        )
    }

    /// [`Solution::from_enclosure`] with the coupling to the outside (if any), cut short
    /// when `cancel` is requested (the values are then incomplete: the caller checks
    /// `cancel` and drops them).
    fn from_enclosure_with(
        enclosure: Arc<Enclosure>,
        outside: Option<outside::Coupling>,
        direct: Vec<f64>,
        bounces: Bounces,
        interpolation: bool,
        progress: Progress,
        cancel: Cancel,
    ) -> Solution {
        assert_eq!(
            direct.len(),
            enclosure.patches.len(),
            "one direct value per patch"
        );
        let area = enclosure.areas();
        let rho = enclosure.reflectances();
        let bounced = solve::bounce(
            &enclosure.form_factors,
            outside.as_ref(),
            &area,
            &rho,
            &direct,
            bounces,
            progress,
            cancel,
        );
        let returned = outside.map(|c| {
            let lum = c.luminances(&bounced.exitance, &area);
            c.returned(lum)
        });
        let corners = if interpolation {
            gather::corner_values(
                &enclosure.patches,
                &enclosure.scene,
                &bounced.exitance,
                returned.as_ref(),
                progress,
                cancel,
            )
        } else {
            Corners::default()
        };
        let ffs = &enclosure.form_factors.stats;
        let stats = SolveStats {
            patches: enclosure.patches.len(),
            pairs: ffs.pairs,
            culled_pairs: ffs.culled,
            evaluated_pairs: ffs.evaluated,
            form_factors: ffs.clone(),
            patch_time: enclosure.patch_time,
            direct_time: Duration::ZERO,
            form_factor_time: ffs.form_factor_time,
            balance_time: ffs.balance_time,
            bounce_time: bounced.time,
            node_time: corners.time,
            orders: bounced.orders,
            converged: bounced.converged,
            nodes: corners.evaluations,
        };
        Solution {
            enclosure: Some(enclosure),
            direct,
            bounced,
            corners: corners.values,
            returned,
            stats,
            key: 0,
        }
    }

    /// The process-wide cached solution for this scene's content ([`cache_key`]),
    /// computed on first use. The cache keeps the [`CACHE_SIZE`] most recently used.
    pub fn cached(
        scene: &Scene,
        progress: impl Fn(&str, u64, u64) + Sync,
    ) -> Result<Arc<Solution>> {
        Self::cached_cancellable(scene, &progress, Cancel::NEVER)
    }

    /// [`Solution::cached`], stopped with an error when `cancel` is requested before the
    /// solve is done (a cancelled solve is not cached).
    pub(crate) fn cached_cancellable(
        scene: &Scene,
        progress: Progress,
        cancel: Cancel,
    ) -> Result<Arc<Solution>> {
        let key = cache_key(scene);
        let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
        {
            let mut c = cache.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(pos) = c.iter().position(|(k, _)| *k == key) {
                let entry = c.remove(pos);
                let s = entry.1.clone();
                c.push(entry);
                return Ok(s);
            }
        }
        let s = Arc::new(Solution::solve_cancellable(
            scene,
            &Options::of(scene),
            progress,
            cancel,
        )?);
        let mut c = cache.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, existing)) = c.iter().find(|(k, _)| *k == key) {
            return Ok(existing.clone());
        }
        c.push((key, s.clone()));
        if c.len() > CACHE_SIZE {
            c.remove(0);
        }
        Ok(s)
    }

    /// True when there is interreflection (not the trivial solution).
    pub fn is_active(&self) -> bool {
        self.enclosure.is_some()
    }

    /// The enclosure (patches, packing, form factors); `None` for the trivial solution.
    pub fn enclosure(&self) -> Option<&Arc<Enclosure>> {
        self.enclosure.as_ref()
    }

    /// The patches (`None` for the trivial solution).
    pub fn patches(&self) -> Option<&Patches> {
        self.enclosure.as_ref().map(|e| &e.patches)
    }

    /// Direct illuminance at each patch centroid (lux).
    pub fn direct(&self) -> &[f64] {
        &self.direct
    }

    /// Indirect illuminance of each patch (lux).
    pub fn patch_indirect(&self) -> &[f64] {
        &self.bounced.indirect
    }

    /// Exitance each patch emits into the final gather, ρ (E_dir + E_ind^(N−1)) (lm/m²).
    pub fn exitance(&self) -> &[f64] {
        &self.bounced.exitance
    }

    /// Area-weighted mean of the patches' indirect illuminance (lux); 0 when trivial.
    pub fn mean_indirect(&self) -> f64 {
        let Some(p) = self.patches() else {
            return 0.0;
        };
        let a = p.total_area();
        if a <= 0.0 {
            return 0.0;
        }
        p.patches
            .iter()
            .zip(&self.bounced.indirect)
            .map(|(p, e)| p.area * e)
            .sum::<f64>()
            / a
    }

    /// Interpolated indirect illuminance at P on receiving face `face` (bilinear from the
    /// exact values at the four corners of P's cell). 0 for the trivial solution, for a
    /// face without patches, or when the solution was made without interpolation nodes.
    pub fn indirect_interpolated(&self, face: u32, p: DVec3) -> f64 {
        match &self.enclosure {
            Some(e) if !self.corners.is_empty() => {
                gather::interpolate(&e.patches, &self.corners, face, p)
            }
            _ => 0.0,
        }
    }

    /// Exact indirect illuminance at P with normal `n`: Σ_j M_j C_j(P) with occlusion,
    /// plus what the reflectance exteriors send back of the room's light
    /// ([`Solution::returned_at`]).
    pub fn indirect_exact(&self, p: DVec3, n: DVec3) -> f64 {
        match &self.enclosure {
            Some(e) => {
                gather::gather_exact(&e.patches, &e.scene, &self.bounced.exitance, p, n)
                    + self.returned_at(p, n)
            }
            None => 0.0,
        }
    }

    /// The part of the indirect illuminance at P that the reflectance exteriors seen
    /// through the windows send back of the room's own light (0 without any).
    pub fn returned_at(&self, p: DVec3, n: DVec3) -> f64 {
        self.returned.as_ref().map_or(0.0, |r| r.at(p, n))
    }

    /// The outside sides the room lights through its windows and their added luminance
    /// (`None` without any).
    pub fn outside(&self) -> Option<&Returned> {
        self.returned.as_ref()
    }

    /// Per patch, the exact indirect illuminance at its cell's corners (a, b), (a+1, b),
    /// (a+1, b+1), (a, b+1) that [`Solution::indirect_interpolated`] interpolates (empty
    /// without interpolation nodes).
    pub fn corner_values(&self) -> &[[f64; 4]] {
        &self.corners
    }

    /// The flux balance.
    pub fn flux(&self) -> FluxBalance {
        self.bounced.flux.clone()
    }

    /// Measurements.
    pub fn stats(&self) -> SolveStats {
        self.stats.clone()
    }

    /// The cache key of the scene it was solved for (0 for [`Solution::from_enclosure`]).
    pub fn key(&self) -> u64 {
        self.key
    }

    /// For a GPU exact gather through the direct kernel: the patches as windows with
    /// transmittance = exitance (sky and ground luminance 1/π, uniform sky, no exterior
    /// solids), so the kernel's Σ_w π τ_w L C_w is Σ_j M_j C_j(P). Use it with
    /// [`Solution::gather_lists`]. `None` for the trivial solution.
    pub(crate) fn gather_scene(&self) -> Option<DirectScene> {
        let e = self.enclosure.as_ref()?;
        let mut ds = e.scene.ds.clone();
        for (w, m) in ds.windows.iter_mut().zip(&self.bounced.exitance) {
            w.transmittance = *m;
        }
        Some(ds)
    }

    /// Per-window occluder lists for [`Solution::gather_scene`]: (occluder first, count)
    /// into the returned items, one entry per patch, the same for every sample (a single
    /// list group), and a flag per patch that is true when its exitance is 0 (skip it).
    pub(crate) fn gather_lists(&self) -> (Vec<(u32, u32, bool)>, Vec<u32>) {
        let Some(e) = self.enclosure.as_ref() else {
            return (Vec::new(), Vec::new());
        };
        let mut items = Vec::new();
        let mut face_first = Vec::new();
        for occ in &e.scene.face_occluders {
            face_first.push(items.len() as u32);
            items.extend_from_slice(occ);
        }
        let lists = e
            .patches
            .patches
            .iter()
            .zip(&self.bounced.exitance)
            .map(|(p, m)| {
                let f = p.face as usize;
                (
                    face_first[f],
                    e.scene.face_occluders[f].len() as u32,
                    *m == 0.0,
                )
            })
            .collect();
        (lists, items)
    }
}

/// How many solutions [`Solution::cached`] keeps.
pub(crate) const CACHE_SIZE: usize = 4;

type Cache = Mutex<Vec<(u64, Arc<Solution>)>>;
static CACHE: OnceLock<Cache> = OnceLock::new();

/// A hash of everything a solution depends on: sky, ground, room, windows, interior and
/// exterior objects and the `[interreflection]` settings (not the camera, name or file),
/// from their `Debug` text (f64 printed to round-trip precision), with a fixed-key hasher.
pub fn cache_key(scene: &Scene) -> u64 {
    let text = format!(
        "radiosity v1|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}",
        scene.sky,
        scene.ground_reflectance,
        scene.room,
        scene.windows,
        scene.objects,
        scene.exteriors,
        scene.interreflection
    );
    let mut h = std::collections::hash_map::DefaultHasher::new();
    text.hash(&mut h);
    h.finish()
}
