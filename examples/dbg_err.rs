use skylight::gpu::pack::{scene_origin, NO_LIST};
use skylight::gpu::{DirectKernel, GpuScene};
fn main() {
    let ctx = skylight::gpu::GpuContext::new().unwrap();
    let path = std::env::args().nth(1).unwrap();
    let scene = skylight::scene::load(std::path::Path::new(&path)).unwrap();
    let c = skylight::classify::classify(&scene);
    let f = skylight::render::render_gpu(&ctx, &scene, &c).unwrap();
    let ds = skylight::direct::DirectScene::new(&scene);
    let gs = GpuScene::new(&ds, scene_origin(&scene));
    let pts: Vec<_> = f.pixels.iter().filter(|p| matches!(p.kind, skylight::render::PixelKind::Room | skylight::render::PixelKind::Object)).step_by(7).map(|p| (p.position, p.normal)).collect();
    let samples: Vec<_> = pts.iter().map(|(p, n)| gs.sample(*p, *n, NO_LIST)).collect();
    let k = DirectKernel::new(&ctx);
    let run = k.run(&ctx, &gs, &samples, &[], &[]).unwrap();
    let eh = scene.sky.horizontal_illuminance();
    let mut shown = 0;
    for (i, r) in run.results.iter().enumerate() {
        let e = r[3] as f64;
        let allowed = if e > 1e-7 * eh { 1e-4 * e } else { 1e-7 * eh };
        let tot = (r[0] + r[1] + r[2]) as f64;
        if r[1] == 6.0 && shown < 15 { shown += 1; println!("p {:?} n {:?} E {e:.4} pieces {:.3e} cuts {:.3e} far {:.3e} allowed {allowed:.3e}", pts[i].0, pts[i].1, r[0], r[1], r[2]); }
    }
}
