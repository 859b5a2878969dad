use skylight::gpu::pack::{scene_origin, NO_LIST};
use skylight::gpu::{DirectKernel, GpuScene};
fn main() {
    let ctx = skylight::gpu::GpuContext::new().unwrap();
    for path in std::env::args().skip(1) {
        let scene = skylight::scene::load(std::path::Path::new(&path)).unwrap();
        let c = skylight::classify::classify(&scene);
        let f = skylight::render::render_gpu(&ctx, &scene, &c).unwrap();
        println!("{path}: {} of {} flagged: {}", f.stats.overflowed, f.pixels.len(), f.stats.flags);
        let ds = skylight::direct::DirectScene::new(&scene);
        let gs = GpuScene::new(&ds, scene_origin(&scene));
        let pts: Vec<_> = f.pixels.iter().filter(|p| matches!(p.kind, skylight::render::PixelKind::Room | skylight::render::PixelKind::Object)).step_by(7).map(|p| (p.position, p.normal)).collect();
        let samples: Vec<_> = pts.iter().map(|(p, n)| gs.sample(*p, *n, NO_LIST)).collect();
        let k = DirectKernel::new(&ctx);
        let run = k.run(&ctx, &gs, &samples, &[], &[]).unwrap();
        let eh = scene.sky.horizontal_illuminance();
        let (mut fl, mut worst_unfl, mut hist) = (0, 0.0f64, [0usize; 8]);
        for (i, r) in run.results.iter().enumerate() {
            // f64 at the f32 inputs
            let s = &samples[i];
            let p = gs.world_position(s);
            let n = glam::DVec3::new(s.n[0] as f64, s.n[1] as f64, s.n[2] as f64);
            let e = skylight::direct::direct_illuminance(&ds, p, n).total();
            let g = (r[0] + r[1] + r[2]) as f64;
            let allowed = if e > 1e-7 * eh { 1e-4 * e } else { 1e-7 * eh };
            let ratio = (g - e).abs() / allowed;
            if r[3] != 0.0 { fl += 1; let b = ((ratio.log10() + 4.0).floor().max(0.0) as usize).min(7); hist[b] += 1; }
            else { worst_unfl = worst_unfl.max(ratio); }
        }
        println!("  {} samples, {fl} flagged; worst unflagged err/allowed {worst_unfl:.3}; flagged by err/allowed decade from 1e-4: {hist:?}", samples.len());
    }
}
