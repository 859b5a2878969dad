//! Development aid: the pixels where GPU and CPU frames differ most.
fn main() {
    let mut scene =
        skylight::scene::load(std::path::Path::new(&std::env::args().nth(1).unwrap())).unwrap();
    if let Some(c) = &mut scene.camera {
        c.width = 160;
        c.height = 120;
    }
    let ctx = skylight::gpu::GpuContext::new().unwrap();
    let c = skylight::classify::classify(&scene);
    let g = skylight::render::GpuRenderer::new(&ctx)
        .render(&scene, &c, None)
        .unwrap();
    let f = skylight::render::render_cpu(&scene, &c, || {}).unwrap();
    let mut v: Vec<(f64, usize)> = g
        .pixels
        .iter()
        .zip(&f.pixels)
        .enumerate()
        .filter(|(_, (a, b))| b.direct.total() > 1.0)
        .map(|(i, (a, b))| {
            (
                (a.direct.total() - b.direct.total()).abs() / b.direct.total(),
                i,
            )
        })
        .collect();
    v.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap());
    let ds = skylight::direct::DirectScene::new(&scene);
    let cam = scene.camera.unwrap();
    let fr = skylight::render::CameraFrame::new(&cam);
    for (e, i) in v.iter().take(5) {
        let (x, y) = ((*i as u32) % 160, (*i as u32) / 160);
        let hit = skylight::render::gbuffer::trace_primary(&ds, &cam, &fr, x, y);
        let all = skylight::direct::direct_illuminance(&ds, hit.p, hit.n);
        println!(
            "rel {e:.3e} px ({x},{y}) face {} gpu {:?} cpu {:?} all-objects {:?} p {:?} n {:?}",
            g.pixels[*i].face, g.pixels[*i].direct, f.pixels[*i].direct, all, hit.p, hit.n
        );
        for w in 0..c.window_count {
            println!(
                "   w{w}: {:?}",
                c.entries[hit.face as usize * c.window_count + w]
            );
        }
    }
}
