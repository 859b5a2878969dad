//! The readable summary printed by `skylight check`: what the scene contains and what the
//! computation will need and skip.

use crate::classify::Classification;
use crate::geometry::{polygon_area, ConvexSolid};
use crate::scene::{Bounces, FaceKind, Scene, SkyModel};
use glam::DVec3;
use std::fmt::Write;

/// A name from the scene file, safe to print: control characters escaped, cut to
/// [`super::number::ECHO_CHARS`] characters.
fn printable(name: &str) -> String {
    super::number::printable(name, super::number::ECHO_CHARS)
}

/// A number for people: at most 3 decimals, trailing zeros dropped.
fn num(x: f64) -> String {
    super::number::trimmed(x, 3)
}

fn vec3(v: DVec3) -> String {
    format!("({}, {}, {})", num(v.x), num(v.y), num(v.z))
}

/// `-y`, `+z`, … for an axis direction, else the vector.
fn direction(n: DVec3) -> String {
    for (axis, name) in [(DVec3::X, "x"), (DVec3::Y, "y"), (DVec3::Z, "z")] {
        let d = n.dot(axis);
        if (d.abs() - 1.0).abs() < 1e-9 {
            return format!("{}{}", if d > 0.0 { "+" } else { "-" }, name);
        }
    }
    vec3(n)
}

fn kind_name(k: FaceKind) -> &'static str {
    match k {
        FaceKind::Floor => "floor",
        FaceKind::Ceiling => "ceiling",
        FaceKind::Wall => "wall",
    }
}

fn solid_shape(s: &ConvexSolid) -> String {
    let (lo, hi) = s.bounds();
    let e = hi - lo;
    if s.flat {
        format!(
            "polygon, {} vertices, {} m², within {}–{}",
            s.vertices.len(),
            num(polygon_area(&s.vertices)),
            vec3(lo),
            vec3(hi)
        )
    } else {
        format!(
            "{} faces, {} × {} × {} m, {}–{}",
            s.faces.len(),
            num(e.x),
            num(e.y),
            num(e.z),
            vec3(lo),
            vec3(hi)
        )
    }
}

/// Cells of at most `size` × `size` needed to cover a planar convex polygon: its extents
/// along its longest edge and across it, each divided by `size` and rounded up (exact for
/// rectangles, an overestimate otherwise).
fn cells(poly: &[DVec3], size: f64) -> usize {
    let m = poly.len();
    let (mut best, mut e1) = (0.0, DVec3::X);
    for i in 0..m {
        let d = poly[(i + 1) % m] - poly[i];
        if d.length() > best {
            best = d.length();
            e1 = d / best;
        }
    }
    let n = crate::geometry::newell_normal(poly).normalize_or_zero();
    let e2 = n.cross(e1);
    let extent = |axis: DVec3| {
        let (lo, hi) = poly
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                (lo.min(v.dot(axis)), hi.max(v.dot(axis)))
            });
        hi - lo
    };
    let count = |len: f64| ((len / size - 1e-9).ceil() as usize).max(1);
    count(extent(e1)) * count(extent(e2))
}

/// Estimated number of interreflection patches: every room face and every face of every
/// interior object (both sides of a flat polygon) cut into cells of at most `size`.
pub(crate) fn estimate_patches(scene: &Scene, size: f64) -> usize {
    let faces = |s: &ConvexSolid| {
        (0..s.faces.len())
            .map(|f| cells(&s.face_points(f), size))
            .sum::<usize>()
    };
    faces(&scene.room.solid) + scene.objects.iter().map(|o| faces(&o.solid)).sum::<usize>()
}

/// The summary text (several lines, ending with a newline): the scene's contents section
/// by section, then what the computation will do with them, with the scene's
/// `classification` (the caller has it already: `check` times a reduced render with it).
pub fn scene_summary(scene: &Scene, classification: &Classification) -> String {
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(
        w,
        "scene: {} ({})",
        printable(scene.name.as_deref().unwrap_or("(unnamed)")),
        scene.source.display()
    );
    write_room(w, scene);
    write_windows(w, scene);
    write_solids(w, scene);
    write_sky(w, scene);
    let bounces = bounces_text(scene.interreflection.bounces);
    write_interreflection(w, scene, bounces.as_deref());
    write_camera(w, scene);
    write_computation(w, scene, classification, bounces.as_deref());
    s
}

/// The room's size and bounds, then one line per face.
/// A plan room's ceiling height: one number when level, else the range over its corners
/// ("3–3.5", a sloped ceiling).
fn ceiling_range(plan: &crate::scene::RoomPlan) -> String {
    if !plan.roof.is_empty() {
        let (lo, hi) = plan
            .roof
            .iter()
            .flatten()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v.z), b.max(v.z))
            });
        return format!(
            "{}–{} (a ceiling in {} faces)",
            num(lo),
            num(hi),
            plan.roof.len()
        );
    }
    let hs: Vec<f64> = plan.corners.iter().map(|&c| plan.ceiling_at(c)).collect();
    let (lo, hi) = hs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &h| {
            (a.min(h), b.max(h))
        });
    if hi - lo <= 1e-12 * hi.abs().max(1.0) {
        num(lo)
    } else {
        format!("{}–{} (a sloped ceiling)", num(lo), num(hi))
    }
}

fn write_room(w: &mut String, scene: &Scene) {
    let room = &scene.room;
    let (lo, hi) = room.solid.bounds();
    let e = hi - lo;
    let _ = writeln!(
        w,
        "room: {} × {} × {} m, {}–{}, {} faces",
        num(e.x),
        num(e.y),
        num(e.z),
        vec3(lo),
        vec3(hi),
        room.solid.faces.len()
    );
    if let Some(plan) = &room.plan {
        let _ = writeln!(
            w,
            "  not convex: a plan of {} corners, {} m², from z = {} to {} m; computed as its \
             convex hull (the faces below, {} m² of plan) with {} notch block(s) filling the rest \
             (interior objects `room notch k`){}",
            plan.corners.len(),
            num(0.5 * crate::geometry::polygon::area2(&plan.corners)),
            num(plan.floor),
            ceiling_range(plan),
            num(0.5
                * crate::geometry::polygon::area2(&crate::geometry::polygon::convex_hull(
                    plan.corners.clone()
                ))),
            plan.notches.len(),
            if plan.attics.is_empty() {
                String::new()
            } else {
                format!(
                    " and {} attic block(s) between the ceiling and the hull's level top \
                     (`room attic k`)",
                    plan.attics.len()
                )
            }
        );
    }
    // Through windows in notch walls the room's own facade is seen.
    let facade = scene.facade();
    if let (Some(plan), false) = (&room.plan, facade.is_empty()) {
        for (k, wall) in plan.walls.iter().enumerate() {
            let normal = wall.solid.faces[0].plane.normal;
            let outer = if facade.iter().any(|(f, _, _)| *f == k) {
                format!(
                    "its outer side (the facade seen through windows in notch walls) {} cd/m² \
                     (facade reflectance {})",
                    num(wall.luminance),
                    num(plan.facade_reflectance.unwrap_or(0.0))
                )
            } else {
                "its outer side is seen through no window".to_string()
            };
            let _ = writeln!(
                w,
                "  notch wall {k}{}: outward normal {}, {} m²; {outer}",
                if normal.z.abs() > crate::scene::VERTICAL_TOL {
                    " (a ceiling face: the roof over it)"
                } else {
                    ""
                },
                direction(normal),
                num(crate::geometry::polygon_area(&wall.solid.face_points(0))),
            );
        }
    }
    for (f, face) in room.solid.faces.iter().enumerate() {
        let _ = writeln!(
            w,
            "  face {f}: {}, outward normal {}, {} m², reflectance {}",
            kind_name(room.face_kind[f]),
            direction(face.plane.normal),
            num(polygon_area(&room.solid.face_points(f))),
            num(room.face_reflectance[f])
        );
    }
}

/// The windows' count and total area, then one line per window with the room face it is
/// in and its height range.
fn write_windows(w: &mut String, scene: &Scene) {
    let room = &scene.room;
    let total_area: f64 = scene
        .windows
        .iter()
        .map(|win| polygon_area(&win.polygon))
        .sum();
    let _ = writeln!(
        w,
        "windows: {}, total area {} m²",
        scene.windows.len(),
        num(total_area)
    );
    for (i, win) in scene.windows.iter().enumerate() {
        let f = win.room_face;
        let (zl, zh) = win
            .polygon
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v.z), b.max(v.z))
            });
        // One height when the window is horizontal (as printed, so that round-off
        // does not make a range).
        let z = if num(zl) == num(zh) {
            format!("z {} m", num(zl))
        } else {
            format!("z {}–{} m", num(zl), num(zh))
        };
        // A pane of a framed window, a window numbered apart from its `[[window]]` entry
        // (after a framed one), or a window in a thick wall says so (a plain window's line
        // is as it always was).
        let panes = scene
            .windows
            .iter()
            .filter(|o| o.opening == win.opening)
            .count();
        let mut of = if panes > 1 {
            format!(" (a pane of the frame of [[window]] {})", win.opening)
        } else if win.opening != i {
            format!(" ([[window]] {})", win.opening)
        } else {
            String::new()
        };
        if win.depth > 0.0 {
            of.push_str(&format!(", in a wall {} m thick", num(win.depth)));
        }
        let place = match (win.notch_wall, &room.plan) {
            (Some(k), Some(plan)) => format!(
                "{} {k} (outward normal {})",
                if plan.walls[k].solid.faces[0].plane.normal.z.abs() <= crate::scene::VERTICAL_TOL {
                    "in notch wall"
                } else {
                    "a roof light, in the ceiling's roof-light face"
                },
                direction(plan.walls[k].solid.faces[0].plane.normal)
            ),
            _ => format!(
                "in room face {f} ({}, outward normal {})",
                kind_name(room.face_kind[f]),
                direction(room.solid.faces[f].plane.normal)
            ),
        };
        let _ = writeln!(
            w,
            "  window[{i}]{of}: {} vertices, {} m², {place}, {z}, transmittance {}",
            win.polygon.len(),
            num(polygon_area(&win.polygon)),
            num(win.transmittance)
        );
    }
}

/// The interior objects and the exterior objects, one line each.
fn write_solids(w: &mut String, scene: &Scene) {
    let objects = scene.objects.iter().map(|o| {
        let mut what = format!("reflectance {}", num(o.reflectance));
        if let Some(side) = o.side_reflectance {
            what += &format!(" ({} on its vertical faces, the walls')", num(side));
        }
        if o.whole.is_some() {
            what += "; a piece of it, cut at the plane of a notch wall that holds a window";
        }
        (&o.name, &o.solid, what)
    });
    write_solid_list(w, "objects", scene.objects.len(), objects);
    let exteriors = scene.exteriors.iter().map(|x| {
        // A reflectance exterior shows the luminance resolved for it (per face; a flat
        // polygon per side: the side its normal points to, then the other).
        let what = match x.reflectance {
            None => format!("luminance {} cd/m²", num(x.luminance)),
            Some(r) if x.solid.flat && x.luminance_back != x.luminance => format!(
                "reflectance {}: luminance {} cd/m² on the side of normal {}, {} cd/m² on the other",
                num(r),
                num(x.luminance),
                vec3(x.solid.faces[0].plane.normal),
                num(x.luminance_back)
            ),
            Some(r) => format!(
                "reflectance {}: luminance {} cd/m² (sky and ground light it receives)",
                num(r),
                num(x.luminance)
            ),
        };
        (&x.name, &x.solid, what)
    });
    write_solid_list(w, "exteriors", scene.exteriors.len(), exteriors);
}

/// `title: count`, then one line per solid: its name, shape and `what`.
fn write_solid_list<'a>(
    w: &mut String,
    title: &str,
    count: usize,
    solids: impl Iterator<Item = (&'a String, &'a crate::geometry::ConvexSolid, String)>,
) {
    let _ = writeln!(w, "{title}: {count}");
    for (name, solid, what) in solids {
        let _ = writeln!(
            w,
            "  \"{}\": {}, {what}",
            printable(name),
            solid_shape(solid)
        );
    }
}

/// The sky model, the ground and E_h.
fn write_sky(w: &mut String, scene: &Scene) {
    match scene.sky.model {
        SkyModel::Uniform => {
            let _ = writeln!(
                w,
                "sky: uniform, luminance L0 = {} cd/m²",
                num(scene.sky.luminance)
            );
        }
        SkyModel::CieOvercast => {
            let _ = writeln!(
                w,
                "sky: CIE standard overcast, zenith luminance Lz = {} cd/m² (horizon {} cd/m²)",
                num(scene.sky.luminance),
                num(scene.sky.luminance_toward(DVec3::X))
            );
        }
    }
    match scene.ground_reflectance {
        Some(r) => {
            let _ = writeln!(
                w,
                "ground: reflectance {}, luminance {} cd/m²",
                num(r),
                num(scene.ground_luminance())
            );
        }
        None => {
            let _ = writeln!(
                w,
                "ground: none: below-horizon parts of windows show luminance 0"
            );
        }
    }
    let _ = writeln!(
        w,
        "E_h (unobstructed horizontal sky illuminance, the daylight-factor denominator): {} lux",
        num(scene.sky.horizontal_illuminance())
    );
}

/// The bounce setting as printed, or None when there is no interreflection (0 bounces).
fn bounces_text(bounces: Bounces) -> Option<String> {
    match bounces {
        Bounces::Fixed(0) => None,
        Bounces::Fixed(n) => Some(format!("{n} bounces")),
        Bounces::Converge => Some("bounces until converged".to_string()),
    }
}

/// The interreflection settings and the patch count (`bounces` from [`bounces_text`]):
/// the patches the solve will cut (milliseconds), or, where it would refuse their number,
/// the estimate from the faces' extents.
fn write_interreflection(w: &mut String, scene: &Scene, bounces: Option<&str>) {
    let ir = scene.interreflection;
    match bounces {
        Some(b) => {
            let patches = match crate::radiosity::cut_patches(scene, ir.patch_size) {
                Ok(p) => format!("{} patches", p.len()),
                Err(_) => format!(
                    "about {} patches, more than a solve accepts",
                    estimate_patches(scene, ir.patch_size)
                ),
            };
            let _ = writeln!(
                w,
                "interreflection: {b}, patch size {} m ({patches})",
                num(ir.patch_size)
            );
        }
        None => {
            let _ = writeln!(w, "interreflection: none (direct light only)");
        }
    }
}

/// The camera, or that there is none.
fn write_camera(w: &mut String, scene: &Scene) {
    match &scene.camera {
        Some(c) => {
            let _ = writeln!(
                w,
                "camera: eye {}, looking at {}, vertical field of view {}°, {} × {} pixels",
                vec3(c.eye),
                vec3(c.look_at),
                num(c.fov_deg),
                c.width,
                c.height
            );
        }
        None => {
            let _ = writeln!(w, "camera: none (render and preview need one)");
        }
    }
}

/// What the computation will need and skip: the ground split, exterior layers, the
/// occluder classification and whether interreflection runs (`bounces` from
/// [`bounces_text`]).
fn write_computation(
    w: &mut String,
    scene: &Scene,
    classification: &Classification,
    bounces: Option<&str>,
) {
    let _ = writeln!(w, "the computation:");
    if scene.windows.is_empty() {
        let _ = writeln!(w, "  no windows: every direct illuminance is 0");
    }
    match scene.ground_reflectance {
        Some(_) => {
            let _ = writeln!(
                w,
                "  ground horizon split: yes (points above a window's lowest point see ground below their horizon)"
            );
        }
        None => {
            let _ = writeln!(w, "  ground horizon split: no (no ground)");
        }
    }
    if scene.exteriors.is_empty() {
        let _ = writeln!(w, "  exterior layers: no (no exterior objects)");
    } else {
        let _ = writeln!(
            w,
            "  exterior layers: yes, {} exterior object(s); each visible piece of a window shows the nearest one, or sky/ground",
            scene.exteriors.len()
        );
    }
    write_classification(w, scene, classification);
    let any_reflectance = scene.room.face_reflectance.iter().any(|&r| r > 0.0)
        || scene.objects.iter().any(|o| o.reflects());
    match (bounces, any_reflectance) {
        (None, _) => {
            let _ = writeln!(
                w,
                "  interreflection: off (bounces = 0 or no [interreflection] table)"
            );
        }
        (Some(_), false) => {
            let _ = writeln!(w, "  interreflection: off (every reflectance is 0)");
        }
        (Some(_), true) => {
            let _ = writeln!(
                w,
                "  interreflection: on: patches, occluded form factors, bounces (`check --solve` prints the solution)"
            );
        }
    }
}

/// The shadow-volume classification of the receiving faces: its summary, then per face
/// each window's class.
fn write_classification(w: &mut String, scene: &Scene, classification: &Classification) {
    let _ = writeln!(
        w,
        "  occluders: {} interior object(s); shadow-volume classification of the receiving faces:",
        scene.objects.len()
    );
    let _ = writeln!(w, "    {}", classification.summary());
    let _ = writeln!(
        w,
        "    (render evaluates each pixel with its face's lists; unlit pairs are skipped, lit pairs need only the window outline; points and grid test every object)"
    );
    for (fi, face) in classification.faces.iter().enumerate() {
        let who = match face.owner {
            crate::classify::FaceOwner::Room => format!("room face {}", face.face),
            crate::classify::FaceOwner::Object(k) => {
                format!(
                    "\"{}\" face {}",
                    printable(&scene.objects[k as usize].name),
                    face.face
                )
            }
        };
        let mut parts = Vec::new();
        for wi in 0..classification.window_count {
            let e = classification.entry(fi, wi);
            parts.push(match e.class {
                crate::classify::FaceClass::Unlit => format!("window[{wi}] unlit"),
                crate::classify::FaceClass::Lit => {
                    format!("window[{wi}] lit, {} exterior(s)", e.exteriors.len())
                }
                crate::classify::FaceClass::PartlyLit => format!(
                    "window[{wi}] partly lit, {} occluder(s), {} exterior(s)",
                    e.occluders.len(),
                    e.exteriors.len()
                ),
            });
        }
        let _ = writeln!(w, "    {who}: {}", parts.join("; "));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(0.25), "0.25");
        assert_eq!(num(3141.5926), "3141.593");
        assert_eq!(num(-0.0001), "0");
        assert_eq!(direction(DVec3::NEG_Y), "-y");
        assert_eq!(direction(DVec3::new(0.6, 0.8, 0.0)), "(0.6, 0.8, 0)");
    }

    #[test]
    fn cells_of_a_rectangle() {
        let r = [
            DVec3::ZERO,
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 1.0),
            DVec3::new(0.0, 0.0, 1.0),
        ];
        assert_eq!(cells(&r, 0.5), 8);
        assert_eq!(cells(&r, 0.3), 7 * 4);
        assert_eq!(cells(&r, 5.0), 1);
    }

    /// A framed window's panes name their entry; a plain window after it names its own
    /// entry, not a frame.
    #[test]
    fn window_lines_name_their_entries() {
        let text = "[room]\nbox = { min = [0, 0, 0], max = [6, 4, 3] }\nreflectance = 0.5\n\
             [[window]]\npolygon = [[1, 0, 1], [3, 0, 1], [3, 0, 2], [1, 0, 2]]\n\
             frame = { width = 0.05, mullions = 1 }\n\
             [[window]]\npolygon = [[6, 1, 1], [6, 3, 1], [6, 3, 2], [6, 1, 2]]\n";
        let scene = crate::scene::parse_str(text, std::path::Path::new("w.toml")).unwrap();
        let mut w = String::new();
        write_windows(&mut w, &scene);
        let lines: Vec<&str> = w.lines().filter(|l| l.contains("window[")).collect();
        assert_eq!(lines.len(), 3, "{w}");
        assert!(
            lines[0].contains("(a pane of the frame of [[window]] 0)"),
            "{w}"
        );
        assert!(
            lines[1].contains("(a pane of the frame of [[window]] 0)"),
            "{w}"
        );
        assert!(
            lines[2].contains("window[2] ([[window]] 1):") && !lines[2].contains("pane"),
            "{w}"
        );
    }
}
