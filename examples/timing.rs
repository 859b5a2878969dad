//! Ad-hoc timing of the GPU render stages (development aid).
fn main() {
    let scene =
        skylight::scene::load(std::path::Path::new(&std::env::args().nth(1).unwrap())).unwrap();
    let ctx = skylight::gpu::GpuContext::new().unwrap();
    let t = std::time::Instant::now();
    let r = skylight::render::GpuRenderer::new(&ctx);
    eprintln!("compile {:?}", t.elapsed());
    let c = skylight::classify::classify(&scene);
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let f = r.render(&scene, &c, None).unwrap();
        eprintln!(
            "render {:?} kernel {:?} overflow {}",
            t.elapsed(),
            f.stats.kernel_time,
            f.stats.overflowed
        );
    }
    let t = std::time::Instant::now();
    let _ = skylight::render::render_cpu(&scene, &c, || {}).unwrap();
    eprintln!("cpu {:?}", t.elapsed());
}
