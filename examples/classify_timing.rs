//! Development aid: the time of loading (parsing and validation), of the classification
//! with the spatial index and, unless `--no-exhaustive`, of the exhaustive one (every
//! object against every pair) for one scene, and whether the two agree
//! (docs/bench.md, "Many objects").
//!
//!     cargo run --release --example classify_timing -- SCENE [--no-exhaustive]

use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(path) = args.next() else {
        eprintln!("usage: classify_timing SCENE [--no-exhaustive]");
        std::process::exit(2);
    };
    let exhaustive = args.next().as_deref() != Some("--no-exhaustive");
    let t = Instant::now();
    let scene = match skylight::scene::load(std::path::Path::new(&path)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(e.exit_code());
        }
    };
    let load_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let fast = skylight::classify::classify(&scene);
    let classify_s = t.elapsed().as_secs_f64();
    print!(
        "{} objects: load {load_s:.3} s, classify {classify_s:.3} s",
        scene.objects.len()
    );
    if exhaustive {
        let t = Instant::now();
        let all = skylight::classify::classify_exhaustive(&scene);
        let all_s = t.elapsed().as_secs_f64();
        print!(
            ", exhaustive {all_s:.3} s, identical: {}",
            if fast == all { "yes" } else { "NO" }
        );
    }
    println!();
}
