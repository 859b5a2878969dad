//! Development aid: writes a large scene to stdout, for timing `skylight check` (validation
//! and classification) against the number of objects (docs/bench.md, "Many objects").
//!
//!     cargo run --release --example desk_grid -- N [EXTERIORS] > big.toml
//!
//! An open-plan office of N interior objects whose floor grows with N so that the density
//! stays that of an office: desks (boxes 1.2 × 0.7 × 0.75 m) on a grid of 2 × 1.8 m, every
//! fourth one with a cabinet standing against its back (touching, face to face), four
//! windows in the wall y = 0 and two in the wall x = 0 (fixed sizes, spread along the
//! walls), and a row of EXTERIORS buildings (default 4) across the street.

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(n) = args.next().and_then(|a| a.parse::<usize>().ok()) else {
        eprintln!("usage: desk_grid N [EXTERIORS]");
        std::process::exit(2);
    };
    let exteriors: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(4);
    print!("{}", scene(n, exteriors));
}

/// The scene text: see the module documentation.
fn scene(n: usize, exteriors: usize) -> String {
    // Desks needed so that desks and cabinets (one per four desks) make n objects.
    let desks = (n * 4).div_ceil(5);
    let cols = ((desks as f64).sqrt().ceil() as usize).max(1);
    let rows = desks.div_ceil(cols).max(1);
    let (pitch_x, pitch_y, margin) = (2.0, 1.8, 1.5);
    let width = 2.0 * margin + cols as f64 * pitch_x;
    let depth = 2.0 * margin + rows as f64 * pitch_y;
    let mut s = format!(
        "name = \"desk grid, {n} desks\"\n\n[sky]\nmodel = \"cie-overcast\"\nluminance = 3000.0\n\n\
         [ground]\nreflectance = 0.2\n\n[room]\nbox = {{ min = [0, 0, 0], max = [{width}, {depth}, 3] }}\n\
         reflectance = {{ floor = 0.2, ceiling = 0.7, walls = 0.5 }}\n\n"
    );
    // Windows: fixed sizes, spread evenly along the two walls.
    for k in 0..4 {
        let x = width * (k as f64 + 0.5) / 4.0;
        s += &format!(
            "[[window]]\npolygon = [[{}, 0, 0.9], [{}, 0, 0.9], [{}, 0, 2.4], [{}, 0, 2.4]]\n\n",
            x - 1.0,
            x + 1.0,
            x + 1.0,
            x - 1.0
        );
    }
    for k in 0..2 {
        let y = depth * (k as f64 + 0.5) / 2.0;
        s += &format!(
            "[[window]]\npolygon = [[0, {}, 1.0], [0, {}, 1.0], [0, {}, 2.2], [0, {}, 2.2]]\n\n",
            y - 0.6,
            y + 0.6,
            y + 0.6,
            y - 0.6
        );
    }
    let mut count = 0;
    for i in 0..desks {
        let (c, r) = (i % cols, i / cols);
        let x0 = margin + c as f64 * pitch_x + 0.4;
        let y0 = margin + r as f64 * pitch_y + 0.5;
        s += &format!(
            "[[object]]\nname = \"desk {i}\"\nbox = {{ min = [{x0}, {y0}, 0], max = [{}, {}, 0.75] }}\nreflectance = 0.4\n\n",
            x0 + 1.2,
            y0 + 0.7
        );
        count += 1;
        if i % 4 == 0 && count < n {
            count += 1;
            // Against the desk's back face y = y0 + 0.7: touching, not overlapping.
            s += &format!(
                "[[object]]\nname = \"cabinet {i}\"\nbox = {{ min = [{x0}, {}, 0], max = [{}, {}, 1.2] }}\nreflectance = 0.5\n\n",
                y0 + 0.7,
                x0 + 0.5,
                y0 + 1.1
            );
        }
    }
    for k in 0..exteriors {
        let x = -20.0 + k as f64 * 15.0;
        s += &format!(
            "[[exterior]]\nname = \"building {k}\"\nbox = {{ min = [{x}, -30, 0], max = [{}, -18, 12] }}\nluminance = 150.0\n\n",
            x + 12.0
        );
    }
    s
}
