//! How long the interreflection solve will take, found in a fraction of a second, for
//! `skylight check`.
//!
//! The patches are cut (cheap: milliseconds) and the two stages that dominate the solve are
//! timed on a sample, then scaled to their full counts:
//! - the form factors: one row per patch (`N` rows, each Σ over the patches it may see);
//! - the interpolation nodes: one exact gather per patch corner (`4 N` gathers).
//!
//! The sample is spread evenly over the patches (so every face is represented) and runs on
//! one thread, timed in CPU time ([`crate::cputime`]: a busy machine would otherwise
//! inflate it); the solve runs both stages on every thread rayon has, so the scaled time is
//! divided by that count. The result is the solve's time on this machine when it is
//! otherwise idle. The balancing and the bounces are not sampled: in the scenes of
//! `scenes/` they took 4–8 % and under 1 % of the solve. With reflectance exteriors
//! (reveals) each gather also evaluates the light they return (`super::outside`), one
//! direct evaluation at the point, and the sample times it too.

use super::formfactor::{face_visibility, polygon_factor, row_candidates, window_factor};
use super::gather::gather_exact;
use super::pack;
use crate::cputime::CpuClock;
use crate::direct::{direct_illuminance, DirectScene};
use crate::scene::Scene;
use std::time::{Duration, Instant};

/// A timed sample of the solve, scaled to the whole.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveEstimate {
    /// Patches the solve will cut.
    pub patches: usize,
    /// Expected seconds of the form factors and interpolation nodes on this machine.
    pub seconds: f64,
    /// Form-factor rows timed.
    pub sampled_rows: usize,
    /// Corner gathers timed.
    pub sampled_gathers: usize,
    /// Wall time the sample took.
    pub sample_time: Duration,
}

/// Times form-factor rows and corner gathers, alternately, until `budget` is spent or the
/// whole work has been done, and scales the mean times to `N` rows and `4 N` gathers.
/// `None` when the scene has no interreflection or more patches than a solve accepts (the
/// solve itself then says why).
pub fn estimate_solve(scene: &Scene, budget: Duration) -> Option<SolveEstimate> {
    if super::is_off(scene) {
        return None;
    }
    let start = Instant::now();
    let patches = super::cut_patches(scene, scene.interreflection.patch_size).ok()?;
    let n = patches.len();
    if n == 0 {
        return None;
    }
    let ps = pack::patch_scene(scene, &patches);
    let windows = pack::window_scene(scene);
    let vis = face_visibility(&patches);
    // Every patch lit: a patch of exitance 0 is skipped by the gather, so this is the
    // most work a gather can be.
    let exitance = vec![1.0; n];
    let returned = super::outside::reflects_the_room(scene).then(|| DirectScene::new(scene));
    let (mut rows, mut gathers) = (0usize, 0usize);
    let (mut row_time, mut gather_time) = (Duration::ZERO, Duration::ZERO);
    // An odd stride visits the patches in an order spread over every face.
    let stride = (n / 7).max(1) | 1;
    let pick = |k: usize| (k.wrapping_mul(stride) + k / n) % n;
    let mut sink = 0.0;
    while (rows < n || gathers < 4 * n) && start.elapsed() < budget {
        if rows < n {
            let t = CpuClock::start();
            let i = pick(rows);
            let p = &patches.patches[i];
            let (cands, _) = row_candidates(&patches, &vis, ps.ds.scale, i);
            for &j in &cands {
                let occ = &ps.face_occluders[patches.patches[j as usize].face as usize];
                sink += polygon_factor(&ps.ds, j as usize, p.centroid, p.normal, occ);
            }
            sink += window_factor(&windows, p.centroid, p.normal);
            row_time += t.elapsed();
            rows += 1;
        }
        if gathers < 4 * n {
            let t = CpuClock::start();
            let p = &patches.patches[pick(gathers) % n];
            sink += gather_exact(&patches, &ps, &exitance, p.centroid, p.normal);
            if let Some(ds) = &returned {
                sink += direct_illuminance(ds, p.centroid, p.normal).total();
            }
            gather_time += t.elapsed();
            gathers += 1;
        }
    }
    std::hint::black_box(sink);
    let threads = rayon::current_num_threads().max(1) as f64;
    let mean = |t: Duration, k: usize| t.as_secs_f64() / k.max(1) as f64;
    let seconds =
        (n as f64 * mean(row_time, rows) + 4.0 * n as f64 * mean(gather_time, gathers)) / threads;
    Some(SolveEstimate {
        patches: n,
        seconds,
        sampled_rows: rows,
        sampled_gathers: gathers,
        sample_time: start.elapsed(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2 × 2 × 2 m room, one window, patches of 1 m: a few dozen patches, small enough
    /// for the sample to be the whole work.
    fn small_room(bounces: u32) -> Scene {
        let text = format!(
            r#"
[room]
box = {{ min = [0, 0, 0], max = [2, 2, 2] }}
reflectance = {{ floor = 0.2, ceiling = 0.7, walls = 0.5 }}
[[window]]
polygon = [[0.5, 0, 0.5], [1.5, 0, 0.5], [1.5, 0, 1.5], [0.5, 0, 1.5]]
[sky]
model = "uniform"
luminance = 1000
[interreflection]
bounces = {bounces}
patch_size = 1.0
"#
        );
        crate::scene::parse_str(&text, std::path::Path::new("small.toml")).unwrap()
    }

    #[test]
    fn a_generous_budget_samples_the_whole_work() {
        let scene = small_room(2);
        let e = estimate_solve(&scene, Duration::from_secs(60)).unwrap();
        let solved = super::super::Solution::solve(&scene, |_, _, _| {}).unwrap();
        assert_eq!(e.patches, solved.stats().patches, "the solve's own patches");
        assert_eq!(e.sampled_rows, e.patches, "one form-factor row per patch");
        assert_eq!(
            e.sampled_gathers,
            4 * e.patches,
            "one gather per patch corner"
        );
        assert!(e.seconds > 0.0 && e.seconds.is_finite());
    }

    #[test]
    fn no_interreflection_no_estimate() {
        assert_eq!(estimate_solve(&small_room(0), Duration::from_secs(1)), None);
    }
}
