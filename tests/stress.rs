mod common;
mod gpu_support;

use common::*;
use glam::DVec3;
use skylight::direct::*;
use skylight::gpu::pack::{GpuSample, NO_LIST};
use skylight::gpu::{GpuContext, GpuEvaluator, ListSet};
use skylight::scene::Scene;
use std::sync::Mutex;

const L0: f64 = 1000.0;

fn room_toml(min: DVec3, max: DVec3, windows: &[Vec<DVec3>], extra: &str) -> String {
    let mut s = format!(
        "[sky]\nluminance = {L0:?}\n\n[room]\nbox = {}\nreflectance = 0.5\n{extra}\n",
        tbox(min, max)
    );
    for w in windows {
        s += &format!("\n[[window]]\npolygon = {}\n", tpoly(w));
    }
    s
}

struct Run {
    cpu: Vec<Breakdown>,
    gpu: Vec<Breakdown>,
    flagged: Vec<usize>,
}

fn run(ctx: &GpuContext, sc: &Scene, pts: &[(DVec3, DVec3)]) -> Run {
    let ds = DirectScene::new(sc);
    let cpu = pts
        .iter()
        .map(|(p, n)| direct_illuminance(&ds, *p, *n))
        .collect();
    let ev = GpuEvaluator::new(ctx, sc);
    let samples: Vec<GpuSample> = pts
        .iter()
        .map(|(p, n)| ev.packed.sample(*p, *n, NO_LIST))
        .collect();
    let flagged = Mutex::new(Vec::new());
    let (gpu, _stats) = ev
        .evaluate_samples(&samples, &ListSet::default(), |i| {
            flagged.lock().unwrap().push(i);
            direct_illuminance(&ds, pts[i].0, pts[i].1)
        })
        .unwrap();
    let mut flagged = flagged.into_inner().unwrap();
    flagged.sort();
    Run { cpu, gpu, flagged }
}

fn show(name: &str, pts: &[(DVec3, DVec3)], r: &Run) {
    for i in 0..pts.len() {
        let c = r.cpu[i].total();
        let g = r.gpu[i].total();
        eprintln!(
            "{name}: p={:?} n={:?} cpu {c:.9e} gpu {g:.9e} abs {:.3e} rel {:.3e}{}",
            pts[i].0,
            pts[i].1,
            (g - c).abs(),
            (g - c).abs() / c.abs().max(1e-300),
            if r.flagged.contains(&i) {
                " FLAGGED"
            } else {
                ""
            }
        );
    }
}

#[test]
fn explore() {
    let Some(ctx) = gpu_support::gpu_or_skip("explore") else {
        return;
    };
    let win = rect(1, 0.0, (2.0, 4.0), (0.9, 2.4));
    let sc = scene(
        "wall",
        &room_toml(v3(0.0, 0.0, 0.0), v3(6.0, 4.0, 3.0), &[win.clone()], ""),
    );
    let mut pts = Vec::new();
    for k in 3..=9 {
        let d = 10f64.powi(-k);
        pts.push((v3(3.0, d, 1.5), -DVec3::Y));
        pts.push((v3(3.0, d, 1.5), DVec3::Z));
        pts.push((v3(2.0 + d * 0.6, d * 0.8, 1.5), -DVec3::Y)); // near edge x=2 in front
        pts.push((v3(2.0 - d * 0.6, d * 0.8, 1.5), -DVec3::Y)); // near edge x=2 outside
        pts.push((v3(2.0 + d * 0.5, d * 0.5, 0.9 + d * 0.5), -DVec3::Y)); // near vertex
        pts.push((v3(1.0, d, 0.9), DVec3::Z)); // near the line through the sill, outside
        pts.push((v3(1.0, d, 0.9 + d), unit(0.0, -1.0, 1.0))); // near the line
    }
    let r = run(&ctx, &sc, &pts);
    show("wall", &pts, &r);
}
