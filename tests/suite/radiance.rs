//! Held-out comparison with an established lighting simulator: Radiance (the binaries in
//! the PyPI package `pyradiance`) on three small rooms with reflective surfaces under a
//! uniform sky, no ground and no exterior objects; the third has 0.3 m walls, so its
//! window's reveals (grey `plastic` like the wall in Radiance, exteriors lit by the sky
//! and by the room's light in skylight) take part in the interreflection.
//!
//! The Radiance scene is written from the validated skylight [`Scene`]: the room's faces
//! (reversed so that they face inward; a face with a window gets the window cut out as a
//! hole joined by a seam), the objects' faces, grey `plastic` of the given reflectance
//! (no specular, no roughness), and a `glow` sky of radiance L0 / 179 on a `source` of
//! 180° pointing up; nothing below the horizon (no ground = black). Light only reaches the
//! room through Radiance's ambient (indirect) calculation, run without caching
//! (`-aa 0`) so that every value is an independent Monte Carlo estimate.
//!
//! skylight gives direct (exact) + indirect (`bounces = "converge"`, exact gather over
//! 0.25 m patches). Per point the test asserts
//!
//! |skylight − Radiance| ≤ max(4 σ + sys, disc)
//!
//! where σ is Radiance's standard error (std of the passes / √passes), sys Radiance's
//! systematic floor — the orders it leaves out (`-ab 7`: the sky is reached by the
//! first ambient level, so at most 6 reflections; measured as skylight's converged minus
//! its 6-bounce indirect) plus 1e-3 of the value (float colours, the 1 mm offset of the
//! points) — and disc the patch discretisation allowance: twice the change of skylight's
//! value between 0.5 m and 0.25 m patches.
//!
//! Without the binaries the test fails when `CI=true` and skips loudly otherwise.

use glam::DVec3;
use skylight::direct::{direct_illuminance, DirectScene};
use skylight::radiosity::{Options, Solution};
use skylight::scene::{parse_str, Bounces, Scene};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::common::radiance_bin::radiance_or_skip;

/// Luminous efficacy Radiance assumes for its radiometric units, lm/W.
const EFFICACY: f64 = 179.0;
/// Passes over the points in one rtrace process (`-u+`: each pass draws fresh random
/// numbers; separate processes with identical input can repeat the same seed).
const PASSES: usize = 32;
/// rtrace options: no ambient cache, uncorrelated sampling, and no ambient super-sampling
/// (`-as 0`): with `-as 1024` Radiance's indirect came out 8–24 % low at every point here,
/// far outside its noise and not cured by more bounces or a lower `-lw`
/// (docs/interreflection.md, "Comparison with Radiance").
const RTRACE: &[&str] = &[
    "-I", "-h", "-ab", "7", "-ad", "2048", "-as", "0", "-aa", "0", "-ar", "0", "-lw", "1e-5", "-u+",
];
/// Points are moved this far along their normal off the surface (both programs).
const OFFSET: f64 = 1e-3;

fn quiet(_: &str, _: u64, _: u64) {}

fn rad_point(p: DVec3) -> String {
    format!("{:.6} {:.6} {:.6}", p.x, p.y, p.z)
}

fn rad_polygon(out: &mut String, material: &str, name: &str, pts: &[DVec3]) {
    let _ = writeln!(out, "{material} polygon {name}\n0\n0\n{}", pts.len() * 3);
    for p in pts {
        let _ = writeln!(out, "  {}", rad_point(*p));
    }
}

fn rad_plastic(out: &mut String, name: &str, rho: f64) {
    let _ = writeln!(out, "void plastic {name}\n0\n0\n5 {rho} {rho} {rho} 0 0");
}

/// The Radiance scene description of a skylight scene (uniform sky, no ground, no
/// exterior, clear openings).
fn radiance_scene(scene: &Scene) -> String {
    assert_eq!(scene.sky.model, skylight::scene::SkyModel::Uniform);
    // The only exteriors written are a thick wall's reveals (grey like the wall).
    assert!(scene.ground_reflectance.is_none());
    assert!(scene
        .exteriors
        .iter()
        .all(|e| e.name.contains(" reveal ") && e.reflectance.is_some()));
    let mut out = String::new();
    let l = scene.sky.luminance / EFFICACY;
    let _ = writeln!(out, "void glow skyglow\n0\n0\n4 {l} {l} {l} 0");
    let _ = writeln!(out, "skyglow source sky\n0\n0\n4 0 0 1 180");
    let solid = &scene.room.solid;
    for (i, face) in solid.faces.iter().enumerate() {
        let mat = format!("room_m{i}");
        rad_plastic(&mut out, &mat, scene.room.face_reflectance[i]);
        // Inward: reverse the outward (anticlockwise from outside) order.
        let outer: Vec<DVec3> = face
            .vertices
            .iter()
            .rev()
            .map(|&v| solid.vertices[v as usize])
            .collect();
        let mut pts = outer.clone();
        for w in scene.windows.iter().filter(|w| w.room_face == i) {
            assert_eq!(w.transmittance, 1.0, "only clear openings are modelled");
            // The window runs anticlockwise seen from inside, like `outer`: a hole runs
            // the other way. Join it by a seam from outer[0] to its nearest vertex.
            let hole: Vec<DVec3> = w.polygon.iter().rev().copied().collect();
            let k = (0..hole.len())
                .min_by(|&a, &b| {
                    let da = hole[a].distance(outer[0]);
                    let db = hole[b].distance(outer[0]);
                    da.partial_cmp(&db).unwrap()
                })
                .unwrap();
            pts.push(outer[0]);
            for j in 0..=hole.len() {
                pts.push(hole[(k + j) % hole.len()]);
            }
        }
        rad_polygon(&mut out, &mat, &format!("room_f{i}"), &pts);
    }
    for (r, e) in scene.exteriors.iter().enumerate() {
        let mat = format!("reveal_m{r}");
        rad_plastic(&mut out, &mat, e.reflectance.unwrap_or(0.0));
        let s = &e.solid;
        let pts: Vec<DVec3> = s.faces[0]
            .vertices
            .iter()
            .map(|&v| s.vertices[v as usize])
            .collect();
        rad_polygon(&mut out, &mat, &format!("reveal{r}"), &pts);
    }
    for (o, obj) in scene.objects.iter().enumerate() {
        let mat = format!("obj_m{o}");
        rad_plastic(&mut out, &mat, obj.reflectance);
        for (i, face) in obj.solid.faces.iter().enumerate() {
            let pts: Vec<DVec3> = face
                .vertices
                .iter()
                .map(|&v| obj.solid.vertices[v as usize])
                .collect();
            rad_polygon(&mut out, &mat, &format!("obj{o}_f{i}"), &pts);
        }
    }
    out
}

/// Radiance's illuminance at the points: per point (mean, standard error) over PASSES.
fn radiance_illuminance(
    (bin, lib): &(PathBuf, PathBuf),
    dir: &Path,
    scene: &Scene,
    points: &[(&str, DVec3, DVec3)],
) -> Vec<(f64, f64)> {
    std::fs::create_dir_all(dir).unwrap();
    let rad = dir.join("scene.rad");
    std::fs::write(&rad, radiance_scene(scene)).unwrap();
    let raypath = match std::env::var("RAYPATH") {
        Ok(p) if !p.is_empty() => format!(".:{}:{p}", lib.display()),
        _ => format!(".:{}", lib.display()),
    };
    let oct = Command::new(bin.join("oconv"))
        .arg(&rad)
        .env("RAYPATH", &raypath)
        .output()
        .expect("run oconv");
    assert!(
        oct.status.success(),
        "oconv failed: {}",
        String::from_utf8_lossy(&oct.stderr)
    );
    let oct_path = dir.join("scene.oct");
    std::fs::write(&oct_path, &oct.stdout).unwrap();
    let mut input = String::new();
    for _ in 0..PASSES {
        for (_, p, n) in points {
            let q = *p + *n * OFFSET;
            let _ = writeln!(input, "{} {:.6} {:.6} {:.6}", rad_point(q), n.x, n.y, n.z);
        }
    }
    let mut child = Command::new(bin.join("rtrace"))
        .args(RTRACE)
        .arg(&oct_path)
        .env("RAYPATH", &raypath)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run rtrace");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let res = child.wait_with_output().unwrap();
    assert!(
        res.status.success(),
        "rtrace failed: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    let values: Vec<f64> = String::from_utf8_lossy(&res.stdout)
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let c: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
            EFFICACY * (0.265 * c[0] + 0.670 * c[1] + 0.065 * c[2])
        })
        .collect();
    assert_eq!(values.len(), PASSES * points.len(), "rtrace output lines");
    let _ = std::fs::remove_dir_all(dir);
    (0..points.len())
        .map(|i| {
            let v: Vec<f64> = (0..PASSES).map(|r| values[r * points.len() + i]).collect();
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
            (mean, (var / n).sqrt())
        })
        .collect()
}

/// skylight at the points: (direct, indirect converged at the scene's patch size,
/// indirect converged at 0.5 m, indirect after 6 bounces at the scene's patch size).
fn skylight_illuminance(
    scene: &Scene,
    points: &[(&str, DVec3, DVec3)],
) -> Vec<(f64, f64, f64, f64)> {
    let ds = DirectScene::new(scene);
    let fine_opts = Options {
        bounces: scene.interreflection.bounces,
        patch_size: scene.interreflection.patch_size,
        interpolation: false,
    };
    assert_eq!(fine_opts.bounces, Bounces::Converge);
    let fine = Solution::solve_with(scene, &fine_opts, &quiet).unwrap();
    let coarse = Solution::solve_with(
        scene,
        &Options {
            patch_size: 0.5,
            ..fine_opts
        },
        &quiet,
    )
    .unwrap();
    // A fresh solve (not `from_enclosure`): it keeps the coupling to the reveals.
    let six = Solution::solve_with(
        scene,
        &Options {
            bounces: Bounces::Fixed(6),
            ..fine_opts
        },
        &quiet,
    )
    .unwrap();
    eprintln!(
        "  skylight: {} patches at {} m, {} at 0.5 m",
        fine.stats().patches,
        fine_opts.patch_size,
        coarse.stats().patches
    );
    points
        .iter()
        .map(|(_, p, n)| {
            let q = *p + *n * OFFSET;
            (
                direct_illuminance(&ds, q, *n).total(),
                fine.indirect_exact(q, *n),
                coarse.indirect_exact(q, *n),
                six.indirect_exact(q, *n),
            )
        })
        .collect()
}

struct Case {
    name: &'static str,
    toml: &'static str,
    points: Vec<(&'static str, DVec3, DVec3)>,
}

fn v(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z)
}

fn cases() -> Vec<Case> {
    let (up, down) = (v(0.0, 0.0, 1.0), v(0.0, 0.0, -1.0));
    vec![
        Case {
            name: "empty room 4 x 3 x 2.7",
            toml: r#"
[sky]
luminance = 1000.0
[room]
box = { min = [0, 0, 0], max = [4, 3, 2.7] }
reflectance = { floor = 0.3, ceiling = 0.7, walls = 0.5 }
[[window]]
polygon = [[1, 0, 0.9], [3, 0, 0.9], [3, 0, 2.1], [1, 0, 2.1]]
[interreflection]
bounces = "converge"
patch_size = 0.25
"#,
            points: vec![
                ("floor centre", v(2.0, 1.5, 0.0), up),
                ("floor near window", v(2.0, 0.5, 0.0), up),
                ("floor back", v(2.0, 2.6, 0.0), up),
                ("floor corner", v(0.3, 2.7, 0.0), up),
                ("ceiling centre", v(2.0, 1.5, 2.7), down),
                ("ceiling near window", v(2.0, 0.4, 2.7), down),
                ("back wall", v(2.0, 3.0, 1.3), v(0.0, -1.0, 0.0)),
                ("side wall x=0", v(0.0, 1.5, 1.3), v(1.0, 0.0, 0.0)),
                (
                    "side wall x=4 near window",
                    v(4.0, 0.5, 1.5),
                    v(-1.0, 0.0, 0.0),
                ),
                ("window wall below sill", v(2.0, 0.0, 0.5), v(0.0, 1.0, 0.0)),
            ],
        },
        Case {
            name: "room 4.5 x 3.5 x 2.8 with a desk",
            toml: r#"
[sky]
luminance = 1000.0
[room]
box = { min = [0, 0, 0], max = [4.5, 3.5, 2.8] }
reflectance = { floor = 0.3, ceiling = 0.8, walls = 0.6 }
[[window]]
polygon = [[0, 0.75, 0.8], [0, 2.75, 0.8], [0, 2.75, 2.2], [0, 0.75, 2.2]]
[[object]]
name = "desk"
box = { min = [2.0, 1.0, 0], max = [3.2, 1.8, 0.72] }
reflectance = 0.5
[interreflection]
bounces = "converge"
patch_size = 0.25
"#,
            points: vec![
                ("desk top", v(2.6, 1.4, 0.72), up),
                ("desk side to window", v(2.0, 1.4, 0.4), v(-1.0, 0.0, 0.0)),
                ("floor near window", v(0.8, 2.8, 0.0), up),
                ("floor beside desk", v(2.6, 2.6, 0.0), up),
                ("floor behind desk", v(3.8, 1.4, 0.0), up),
                ("ceiling centre", v(2.25, 1.75, 2.8), down),
                ("ceiling over desk", v(2.6, 1.4, 2.8), down),
                ("back wall x=4.5", v(4.5, 1.75, 1.4), v(-1.0, 0.0, 0.0)),
                ("side wall y=3.5", v(2.25, 3.5, 1.4), v(0.0, -1.0, 0.0)),
                ("side wall y=0", v(1.0, 0.0, 1.2), v(0.0, 1.0, 0.0)),
            ],
        },
    ]
}

/// A room in 0.3 m walls: its window's reveals are lit by the sky, by the room's light
/// and (in Radiance, not in skylight) by each other.
fn thick_wall_cases() -> Vec<Case> {
    let (up, down) = (v(0.0, 0.0, 1.0), v(0.0, 0.0, -1.0));
    vec![Case {
        name: "room 4 x 3 x 2.7 in 0.3 m walls",
        toml: r#"
[sky]
luminance = 1000.0
[room]
box = { min = [0, 0, 0], max = [4, 3, 2.7] }
reflectance = { floor = 0.3, ceiling = 0.7, walls = 0.6 }
wall_thickness = { walls = 0.3 }
[[window]]
polygon = [[1, 0, 0.9], [3, 0, 0.9], [3, 0, 2.1], [1, 0, 2.1]]
[interreflection]
bounces = "converge"
patch_size = 0.25
"#,
        points: vec![
            ("floor centre", v(2.0, 1.5, 0.0), up),
            ("floor near window", v(2.0, 0.5, 0.0), up),
            ("floor back", v(2.0, 2.6, 0.0), up),
            ("ceiling near window", v(2.0, 0.4, 2.7), down),
            ("back wall", v(2.0, 3.0, 1.3), v(0.0, -1.0, 0.0)),
            (
                "side wall x=0 near window",
                v(0.0, 0.6, 1.5),
                v(1.0, 0.0, 0.0),
            ),
            ("air facing the window", v(2.0, 0.8, 1.5), v(0.0, -1.0, 0.0)),
            ("window wall below sill", v(2.0, 0.0, 0.5), v(0.0, 1.0, 0.0)),
        ],
    }]
}

#[test]
fn skylight_agrees_with_radiance_on_reflective_rooms() {
    compare_with_radiance("skylight_agrees_with_radiance_on_reflective_rooms", cases());
}

/// The thick-walled room: its reveals light each other and the room, and the room lights
/// them (before the reveals' exchange was computed, skylight was 1.4–1.5 % low at the point
/// facing the window, z −7.9 and −9.1; see `docs/interreflection.md`).
#[test]
fn skylight_agrees_with_radiance_in_a_thick_walled_room() {
    compare_with_radiance(
        "skylight_agrees_with_radiance_in_a_thick_walled_room",
        thick_wall_cases(),
    );
}

/// Runs Radiance and skylight on `cases` and asserts the per-point allowance of the module
/// notes.
fn compare_with_radiance(test: &str, cases: Vec<Case>) {
    let Some(dirs) = radiance_or_skip(test) else {
        return;
    };
    let scenes: Vec<Scene> = cases
        .iter()
        .map(|c| parse_str(c.toml, Path::new(&format!("{}.toml", c.name))).unwrap())
        .collect();
    // Radiance (one process per room) runs beside skylight's solves.
    let (rad, sky) = std::thread::scope(|s| {
        let handles: Vec<_> = scenes
            .iter()
            .zip(&cases)
            .enumerate()
            .map(|(k, (sc, c))| {
                let dirs = &dirs;
                s.spawn(move || {
                    let dir = std::env::temp_dir()
                        .join(format!("skylight-radiance-{}-{k}", std::process::id()));
                    radiance_illuminance(dirs, &dir, sc, &c.points)
                })
            })
            .collect();
        let sky: Vec<_> = scenes
            .iter()
            .zip(&cases)
            .map(|(sc, c)| {
                eprintln!("{}:", c.name);
                skylight_illuminance(sc, &c.points)
            })
            .collect();
        let rad: Vec<_> = handles.into_iter().map(|h| h.join().unwrap()).collect();
        (rad, sky)
    });

    let mut failures = Vec::new();
    let mut table = String::new();
    let _ = writeln!(
        table,
        "| room | point | skylight direct | skylight indirect | skylight total | skylight total, 6 bounces | Radiance (± σ) | diff | diff/σ | allowance |"
    );
    let _ = writeln!(table, "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (k, c) in cases.iter().enumerate() {
        for (i, (label, _, _)) in c.points.iter().enumerate() {
            let (d, ind, ind_coarse, ind6) = sky[k][i];
            let (r, sigma) = rad[k][i];
            let total = d + ind;
            let disc = 2.0 * (ind - ind_coarse).abs();
            let sys = (ind - ind6).max(0.0) + 1e-3 * r;
            let allowance = (4.0 * sigma + sys).max(disc);
            let diff = total - r;
            let _ = writeln!(
                table,
                "| {} | {label} | {d:.1} | {ind:.1} | {total:.1} | {:.1} | {r:.1} ± {sigma:.1} | {diff:+.1} ({:+.2}%) | {:+.1} | {allowance:.1} (4σ+sys {:.1}, disc {disc:.1}) |",
                k + 1,
                d + ind6,
                100.0 * diff / r,
                diff / sigma,
                4.0 * sigma + sys,
            );
            if diff.abs() > allowance {
                failures.push(format!(
                    "{} / {label}: skylight {total:.2} lx vs Radiance {r:.2} ± {sigma:.2} lx (diff {diff:+.2}, allowance {allowance:.2})",
                    c.name
                ));
            }
        }
    }
    eprintln!("\n{table}");
    assert!(
        failures.is_empty(),
        "skylight disagrees with Radiance:\n{}",
        failures.join("\n")
    );
}
