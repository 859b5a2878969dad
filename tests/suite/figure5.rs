//! The seed paper's figure 5 by `skylight figure5`: four images, their mean daylight
//! factors, and the paper's observation that (b) — with the outdoor building, the eave and
//! ground reflection — is darker on the ceiling than (a).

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
