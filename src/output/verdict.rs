//! The first lines `skylight check` prints: a one-line verdict (OK, or OK with warnings),
//! what the commands will compute, how long it should take, and the warnings — before the
//! details of [`super::scene_summary`].

use crate::radiosity::estimate::SolveEstimate;
use crate::render::estimate::RenderEstimate;
use crate::scene::{Scene, SkyModel};
use std::fmt::Write;
use std::time::Duration;

/// An expected solve above this many seconds is a warning: each render, grid and points
/// run of the scene pays it once per process.
pub const SLOW_SOLVE_S: f64 = 10.0;

/// An expected CPU render above this many seconds is a warning.
pub const SLOW_RENDER_S: f64 = 60.0;

/// What `check` measured for its verdict.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckPlan {
    /// The reduced render, scaled (None without a camera).
    pub render: Option<RenderEstimate>,
    /// The sampled solve, scaled (None without interreflection).
    pub solve: Option<SolveEstimate>,
    /// Threads the CPU paths use.
    pub threads: usize,
    /// What `check` itself took up to the verdict.
    pub elapsed: Duration,
}

/// Seconds for people: two significant digits, "ms" below a second.
fn duration(s: f64) -> String {
    if s < 1.0 {
        format!("{:.0} ms", (s * 1e3).max(1.0))
    } else if s < 100.0 {
        format!("{s:.1} s")
    } else {
        format!("{:.0} s", s)
    }
}

/// The warnings: what the scene's light leaves out ([`Scene::warnings`]), then things that
/// will refuse, or take long.
pub fn warnings(scene: &Scene, plan: &CheckPlan) -> Vec<String> {
    let mut w = scene.warnings.clone();
    if scene.camera.is_none() {
        w.push(
            "no [camera]: render, preview and figure5 refuse this scene (points, grid, vsc \
             and sunlight work)"
                .to_string(),
        );
    }
    if plan.solve.is_none() && !crate::radiosity::is_off(scene) {
        w.push(format!(
            "the interreflection solve will refuse this scene: more than {} patches; use a \
             larger [interreflection] patch_size",
            crate::scene::MAX_PATCHES
        ));
    }
    if let Some(s) = &plan.solve {
        if s.seconds > SLOW_SOLVE_S {
            w.push(format!(
                "the interreflection solve should take about {} ({} patches): a larger \
                 [interreflection] patch_size makes it faster (its time grows as the square \
                 of the patch count)",
                duration(s.seconds),
                s.patches
            ));
        }
    }
    if let Some(r) = &plan.render {
        if r.seconds > SLOW_RENDER_S {
            w.push(format!(
                "render's direct light should take about {} on the CPU: try --backend gpu, \
                 or a smaller [camera]",
                duration(r.seconds)
            ));
        }
    }
    w
}

/// One line naming the light paths the commands will compute.
fn will_compute(scene: &Scene) -> String {
    let sky = match scene.sky.model {
        SkyModel::Uniform => "uniform sky",
        SkyModel::CieOvercast => "CIE overcast sky",
    };
    let mut parts = vec![format!(
        "sky light through {} window(s) ({sky})",
        scene.windows.len()
    )];
    if let Some(r) = scene.ground_reflectance {
        parts.push(format!("ground light (reflectance {r})"));
    }
    if !scene.objects.is_empty() {
        parts.push(format!(
            "shadows of {} interior object(s)",
            scene.objects.len()
        ));
    }
    if !scene.exteriors.is_empty() {
        parts.push(format!(
            "{} exterior object(s) seen through the windows",
            scene.exteriors.len()
        ));
    }
    if !crate::radiosity::is_off(scene) {
        parts.push("interreflection".to_string());
    }
    parts.join(", ")
}

/// The verdict block: `OK` (or `OK, N warning(s)`) first, then what will be computed, the
/// expected times and the warnings.
pub fn verdict(scene: &Scene, plan: &CheckPlan) -> String {
    let warns = warnings(scene, plan);
    let mut s = String::new();
    let _ = match warns.len() {
        0 => writeln!(s, "OK: the scene is valid"),
        n => writeln!(s, "OK, {n} warning(s): the scene is valid"),
    };
    let _ = writeln!(s, "will compute: {}", will_compute(scene));
    let mut times = Vec::new();
    if let (Some(r), Some(c)) = (&plan.render, &scene.camera) {
        times.push(format!(
            "render {}×{} direct light ≈ {}",
            c.width,
            c.height,
            duration(r.seconds)
        ));
    }
    match &plan.solve {
        Some(e) => times.push(format!(
            "interreflection solve ≈ {} ({} patches; paid once per run)",
            duration(e.seconds),
            e.patches
        )),
        None if !crate::radiosity::is_off(scene) => {
            times.push("interreflection solve: refused (see the warning)".to_string())
        }
        None => {}
    }
    if times.is_empty() {
        times.push("nothing to time (no camera, no interreflection)".to_string());
    }
    let _ = writeln!(
        s,
        "expected time (f64 CPU path, {} thread(s), this machine when idle; scaled from a sample timed now): {}",
        plan.threads,
        times.join("; ")
    );
    for w in &warns {
        let _ = writeln!(s, "warning: {w}");
    }
    let _ = writeln!(
        s,
        "(check took {}; the details follow)",
        duration(plan.elapsed.as_secs_f64())
    );
    s
}
