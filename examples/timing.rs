//! Development aid: wall and process-CPU time of GPU and CPU renders of a scene
//! (process CPU time is steadier than wall time on a shared machine).

fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    let ticks: f64 = fields.get(11).and_then(|v| v.parse().ok()).unwrap_or(0.0)
        + fields.get(12).and_then(|v| v.parse().ok()).unwrap_or(0.0);
    ticks / 100.0
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: timing SCENE [REPEATS]");
    let repeats: usize = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let scene = skylight::scene::load(std::path::Path::new(&path)).unwrap();
    let ctx = skylight::gpu::GpuContext::new().unwrap();
    let r = skylight::render::GpuRenderer::new(&ctx);
    let c = skylight::classify::classify(&scene);
    let _ = r.render(&scene, &c, None).unwrap();
    let (t, u) = (std::time::Instant::now(), cpu_seconds());
    for _ in 0..repeats {
        let _ = r.render(&scene, &c, None).unwrap();
    }
    let gpu = (
        (t.elapsed().as_secs_f64()) / repeats as f64,
        (cpu_seconds() - u) / repeats as f64,
    );
    let (t, u) = (std::time::Instant::now(), cpu_seconds());
    for _ in 0..repeats {
        let _ = skylight::render::render_cpu(&scene, &c, || {}).unwrap();
    }
    let cpu = (
        (t.elapsed().as_secs_f64()) / repeats as f64,
        (cpu_seconds() - u) / repeats as f64,
    );
    println!("gpu render: wall {:.3} s, cpu-time {:.3} s | f64 render: wall {:.3} s, cpu-time {:.3} s | ratio (cpu-time) {:.2}", gpu.0, gpu.1, cpu.0, cpu.1, cpu.1 / gpu.1);
}
