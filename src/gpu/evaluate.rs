//! Direct illuminance at arbitrary samples on the GPU, with the CPU f64 reference taking
//! over the samples that overflow the kernel's fixed capacities.

use super::pack::{scene_origin, Decoded, GpuList, GpuResult, GpuSample};
use super::{DirectKernel, GpuContext, GpuScene};
use crate::direct::{evaluate_sample, Breakdown, DirectScene};
use crate::scene::Scene;
use crate::Result;
use glam::DVec3;
use std::time::Duration;

/// Occluder lists for GPU samples: per (face, window) entries and the flat item array.
#[derive(Clone, Debug, Default)]
pub struct ListSet {
    /// One entry per (list group, window).
    pub lists: Vec<GpuList>,
    /// Solid indices referenced by the lists.
    pub items: Vec<u32>,
}

/// What a GPU evaluation did besides producing numbers.
#[derive(Clone, Debug, Default)]
pub struct GpuStats {
    /// Samples the kernel flagged and the CPU recomputed in f64.
    pub overflowed: usize,
    /// Their indices (ascending): these values are the f64 reference's, not the kernel's.
    pub flagged: Vec<usize>,
    /// The same, by reason.
    pub flags: super::pack::FlagCounts,
    /// Kernel time including upload and readback.
    pub kernel_time: Duration,
}

/// A scene uploaded for GPU evaluation.
pub struct GpuEvaluator<'a> {
    ctx: &'a GpuContext,
    kernel: DirectKernel,
    /// The f64 packed scene (for the CPU fallback).
    pub direct: DirectScene,
    /// The f32 packed scene.
    pub packed: GpuScene,
    /// At most this many samples per upload (None: as many as the device's buffer limits
    /// allow). Tests set it to check that batching changes nothing.
    pub max_batch: Option<usize>,
}

impl<'a> GpuEvaluator<'a> {
    /// Packs the scene and compiles the kernel.
    pub fn new(ctx: &'a GpuContext, scene: &Scene) -> Self {
        let direct = DirectScene::new(scene);
        let packed = GpuScene::new(&direct, scene_origin(scene));
        GpuEvaluator {
            ctx,
            kernel: DirectKernel::new(ctx),
            direct,
            packed,
            max_batch: None,
        }
    }

    /// Direct illuminance at points (world coordinates) with every object considered.
    pub fn evaluate_points(&self, points: &[(DVec3, DVec3)]) -> Result<(Vec<Breakdown>, GpuStats)> {
        let samples: Vec<GpuSample> = points
            .iter()
            .map(|(p, n)| self.packed.sample(*p, *n, super::pack::NO_LIST))
            .collect();
        let cpu_fallback = |i: usize| {
            let (p, n) = points[i];
            evaluate_sample(
                &self.direct,
                p,
                n,
                &self.direct.all_interior(),
                &self.direct.all_exterior(),
            )
        };
        self.evaluate_samples(&samples, &ListSet::default(), cpu_fallback)
    }

    /// Evaluates prepared samples; `fallback(i)` computes sample i on the CPU when the
    /// kernel flags it.
    pub fn evaluate_samples(
        &self,
        samples: &[GpuSample],
        lists: &ListSet,
        fallback: impl Fn(usize) -> Breakdown + Sync,
    ) -> Result<(Vec<Breakdown>, GpuStats)> {
        // Batches whose sample and result buffers fit the device's limits.
        let limits = &self.ctx.limits;
        let limit = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let fits = (limit / std::mem::size_of::<GpuSample>() as u64).max(1) as usize;
        let batch = self.max_batch.unwrap_or(usize::MAX).min(fits).max(1);
        let mut results: Vec<GpuResult> = Vec::with_capacity(samples.len());
        let mut kernel_time = std::time::Duration::ZERO;
        for chunk in samples.chunks(batch) {
            let run = self
                .kernel
                .run(self.ctx, &self.packed, chunk, &lists.lists, &lists.items)?;
            kernel_time += run.kernel_time;
            results.extend(run.results);
        }
        let mut decoded = Decoded::new(&results);
        decoded.replace_flagged(fallback);
        Ok((
            decoded.values,
            GpuStats {
                overflowed: decoded.flagged.len(),
                flagged: decoded.flagged,
                flags: decoded.flags,
                kernel_time,
            },
        ))
    }
}
