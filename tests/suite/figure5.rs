//! The seed paper's figure 5 by `skylight figure5`: four images, their mean daylight
//! factors, and the paper's observation that (b) — with the outdoor building, the eave and
//! ground reflection — is darker on the ceiling than (a); all four exposed with one white,
//! as the paper compares them.

use std::path::Path;
use std::process::Command;

#[test]
fn figure5_reproduces_the_papers_ceiling_observation() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = root.join("tests").join("failures").join("figure5");
    std::fs::create_dir_all(&out).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_skylight"))
        .current_dir(root)
        .args(["figure5", "--backend", "cpu", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mean = |label: &str| -> f64 {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(label))
            .unwrap_or_else(|| panic!("no {label} line: {stdout}"));
        let s = &line[line.find("mean DF ").unwrap() + 8..];
        s.split_whitespace().next().unwrap().parse().unwrap()
    };
    let (a, b, c, d) = (mean("(a)"), mean("(b)"), mean("(c)"), mean("(d)"));
    assert!(a > 0.0 && b > 0.0, "{stdout}");
    assert_eq!((a, b), (c, d), "the band images are of the same frames");
    assert!(
        b < a,
        "the outdoor objects should lower the mean DF: {stdout}"
    );
    assert!(
        stdout.contains("(b) is darker on the ceiling than (a)"),
        "{stdout}"
    );
    // One white for all four: the printed one, and (b) is the image `render` makes with it.
    let line = stdout
        .lines()
        .find(|l| l.starts_with("exposure: all four images show "))
        .unwrap_or_else(|| panic!("no exposure line: {stdout}"));
    let white: f64 = line["exposure: all four images show ".len()..]
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        line.contains("the larger of the two automatic whites"),
        "{line}"
    );
    let own = out.join("b-own.png");
    let white_arg = white.to_string();
    crate::common::skylight_ok(&[
        "render".as_ref(),
        root.join("scenes/computer-room.toml").as_os_str(),
        "--backend".as_ref(),
        "cpu".as_ref(),
        "--exposure".as_ref(),
        white_arg.as_ref(),
        "-o".as_ref(),
        own.as_os_str(),
    ]);
    let rgb = |p: &Path| image::open(p).unwrap().to_rgb8();
    assert!(
        rgb(&own) == rgb(&out.join("fig5b.png")),
        "fig5b.png is not (b) exposed with the common white {white}"
    );
    // With one white, (b) — a quarter of (a)'s daylight — looks darker, as in the paper
    // (exposed separately the two looked equally bright).
    let mean_grey = |p: &Path| {
        let img = rgb(p);
        img.pixels().map(|px| px[0] as f64).sum::<f64>() / img.pixels().len() as f64
    };
    let (ga, gb) = (
        mean_grey(&out.join("fig5a.png")),
        mean_grey(&out.join("fig5b.png")),
    );
    assert!(gb < 0.8 * ga, "mean grey (a) {ga:.1}, (b) {gb:.1}");
    // (c) and (d) are the half-tone images with contour lines: mostly grey, some colour.
    for name in ["fig5c.png", "fig5d.png"] {
        let img = rgb(&out.join(name));
        let body = img.pixels().take(512 * 512);
        let grey = body
            .clone()
            .filter(|p| p[0] == p[1] && p[1] == p[2])
            .count();
        assert!(
            grey > 512 * 512 * 8 / 10,
            "{name}: {grey} grey pixels of 512²"
        );
        assert!(grey < 512 * 512, "{name}: no contour line");
    }
    let banded = 512 + skylight::render::df::LEGEND_HEIGHT;
    for (name, h) in [
        ("fig5a.png", 512),
        ("fig5b.png", 512),
        ("fig5c.png", banded),
        ("fig5d.png", banded),
    ] {
        let img = image::open(out.join(name)).unwrap();
        assert_eq!((img.width(), img.height()), (512, h), "{name}");
    }
}
