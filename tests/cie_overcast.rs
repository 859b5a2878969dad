//! The CIE standard overcast sky against an independent reference: Gauss–Legendre
//! quadrature of E = ∫ L(θ) cos θ_P cos θ_W / r² dA over the window rectangle, with
//! L(θ) = Lz (1 + 2 sin θ) / 3 — sharing no code with the contour integration. The f64
//! reference must agree to 1e-9 relative, the GPU to 1e-4 (where E > 1 lx).

mod gpu_support;

use glam::DVec3;
use skylight::direct::{direct_illuminance, DirectScene};
use std::path::Path;

/// Gauss–Legendre nodes and weights on [-1, 1] by Newton iteration on P_n.
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let (mut p0, mut p1) = (1.0, x);
        for k in 2..=n {
            let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
            p0 = p1;
            p1 = p2;
        }
        let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out
}

/// Illuminance at P (normal n) from a window rectangle corner + s·eu + t·ev (s, t in [0, 1])
/// under the CIE overcast sky seen straight through it (no obstruction, no ground: the
/// window lies wholly above P's horizon, and in front of P's tangent plane, in these cases:
/// the integrand is smooth), by a tensor Gauss rule on a
/// grid of sub-squares.
fn quadrature(p: DVec3, n: DVec3, corner: DVec3, eu: DVec3, ev: DVec3, lz: f64) -> f64 {
    let rule = gauss_legendre(24);
    let cells = 8;
    let normal_w = eu.cross(ev).normalize();
    let area = eu.cross(ev).length();
    let mut sum = 0.0;
    for ci in 0..cells {
        for cj in 0..cells {
            for (xs, ws) in &rule {
                for (xt, wt) in &rule {
                    let s = (ci as f64 + 0.5 * (xs + 1.0)) / cells as f64;
                    let t = (cj as f64 + 0.5 * (xt + 1.0)) / cells as f64;
                    let q = corner + eu * s + ev * t;
                    let d = q - p;
                    let r2 = d.length_squared();
                    let u = d / r2.sqrt();
                    let cos_p = n.dot(u).max(0.0);
                    let cos_w = normal_w.dot(u).abs();
                    let lum = lz * (1.0 + 2.0 * u.z.max(0.0)) / 3.0;
                    sum += ws * wt * 0.25 / (cells * cells) as f64 * lum * cos_p * cos_w / r2;
                }
            }
        }
    }
    sum * area
}

struct Case {
    name: &'static str,
    window: [[f64; 3]; 4],
    points: Vec<(DVec3, DVec3)>,
}

fn scene_text(window: &[[f64; 3]; 4]) -> String {
    let w: Vec<String> = window
        .iter()
        .map(|v| format!("[{}, {}, {}]", v[0], v[1], v[2]))
        .collect();
    format!(
        "[sky]\nmodel = \"cie-overcast\"\nluminance = 2500\n[room]\nbox = {{ min = [0, 0, 0], max = [6, 4, 3] }}\nreflectance = 0.5\n[[window]]\npolygon = [{}]\n",
        w.join(", ")
    )
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "wall window, floor and desk-height points",
            window: [
                [2.0, 0.0, 0.9],
                [4.0, 0.0, 0.9],
                [4.0, 0.0, 2.4],
                [2.0, 0.0, 2.4],
            ],
            points: vec![
                (DVec3::new(3.0, 2.0, 0.0), DVec3::Z),
                (DVec3::new(1.0, 3.0, 0.8), DVec3::Z),
                (
                    DVec3::new(5.5, 1.0, 0.5),
                    DVec3::new(-0.3, -0.5, 0.8).normalize(),
                ),
                (DVec3::new(3.0, 3.9, 0.7), DVec3::new(0.0, -1.0, 0.0)),
            ],
        },
        Case {
            name: "roof light, points on the floor and a wall",
            window: [
                [2.5, 1.5, 3.0],
                [3.5, 1.5, 3.0],
                [3.5, 2.5, 3.0],
                [2.5, 2.5, 3.0],
            ],
            points: vec![
                (DVec3::new(3.0, 2.0, 0.0), DVec3::Z),
                (DVec3::new(0.5, 0.5, 0.0), DVec3::Z),
                (DVec3::new(0.0, 2.0, 1.5), DVec3::X),
            ],
        },
    ]
}

#[test]
fn f64_matches_quadrature_to_1e9() {
    for case in cases() {
        let scene =
            skylight::scene::parse_str(&scene_text(&case.window), Path::new("cie.toml")).unwrap();
        let ds = DirectScene::new(&scene);
        let w = &case.window;
        let corner = DVec3::from_array(w[0]);
        let eu = DVec3::from_array(w[1]) - corner;
        let ev = DVec3::from_array(w[3]) - corner;
        for (p, n) in &case.points {
            let exact = direct_illuminance(&ds, *p, *n).total();
            let q = quadrature(*p, *n, corner, eu, ev, 2500.0);
            let rel = (exact - q).abs() / q;
            eprintln!(
                "{}: p={p:?}: exact {exact:.12} quadrature {q:.12} rel {rel:.2e}",
                case.name
            );
            assert!(
                rel < 1e-9,
                "{}: exact {exact} vs quadrature {q} (rel {rel:.3e})",
                case.name
            );
        }
    }
}

#[test]
fn gpu_matches_quadrature_to_1e4() {
    let Some(ctx) = gpu_support::gpu_or_skip("gpu_matches_quadrature_to_1e4") else {
        return;
    };
    for case in cases() {
        let scene =
            skylight::scene::parse_str(&scene_text(&case.window), Path::new("cie.toml")).unwrap();
        let eval = skylight::gpu::GpuEvaluator::new(&ctx, &scene);
        let (gpu, _) = eval.evaluate_points(&case.points).unwrap();
        let w = &case.window;
        let corner = DVec3::from_array(w[0]);
        let eu = DVec3::from_array(w[1]) - corner;
        let ev = DVec3::from_array(w[3]) - corner;
        for ((p, n), g) in case.points.iter().zip(&gpu) {
            let q = quadrature(*p, *n, corner, eu, ev, 2500.0);
            let rel = (g.total() - q).abs() / q;
            assert!(
                q > 1.0 && rel < 1e-4,
                "{}: gpu {} vs quadrature {q} (rel {rel:.3e})",
                case.name,
                g.total()
            );
        }
    }
}
