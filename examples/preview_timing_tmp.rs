use glam::DVec3;
use std::time::Instant;
fn main() {
    let ctx = skylight::gpu::GpuContext::new().unwrap();
    let scene = skylight::scene::load(std::path::Path::new("scenes/simple-room.toml")).unwrap();
    let cl = skylight::classify::classify(&scene);
    let r = skylight::render::GpuRenderer::new(&ctx);
    let mut cam = scene.camera.unwrap();
    cam.width = 100;
    cam.height = 75;
    for i in 0..12 {
        if i % 3 == 0 {
            cam.eye += DVec3::new(-0.05, -0.05, 0.0);
            cam.look_at += DVec3::new(-0.05, -0.05, 0.0);
        } else {
            cam.look_at += DVec3::new(0.02, 0.0, 0.0);
        }
        let t = Instant::now();
        let f = r.render(&scene, &cl, Some(cam)).unwrap();
        println!(
            "{} {} {:?} kernel {:?}",
            i,
            if i % 3 == 0 { "translate" } else { "rotate" },
            t.elapsed(),
            f.stats.kernel_time
        );
    }
}
