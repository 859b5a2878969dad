//! Vertical sky component (BR 209): at a point on or outside a facade, the direct
//! illuminance from a CIE standard overcast sky on the plane of the given normal, as a
//! percentage of the unobstructed horizontal illuminance (7/9)·π·Lz. Exterior objects and
//! the room's own box are opaque obstructions with no luminance; the ground is excluded.
//! An unobstructed vertical plane gets (π/6 + 4/9)/(7π/9) = (3π + 8)/(14π) = 39.6177… %
//! (quoted as 39.61 % in the contract, 39.6 % in BR 209).
//!
//! The computation is the seed method unchanged, in f64: the point is put inside a large
//! cube whose five upper faces are windows (together they show every direction above the
//! cube's floor, and the horizon clip keeps the sky above P's horizon), with the room's box
//! and the exteriors as interior occluders of reflectance 0 ([`site_in_sky_cube`], which
//! `exterior_light` uses too, with the floor as a sixth window for the ground). The sky's
//! luminance depends on the direction only, so the cube's size changes no number; it only
//! has to hold the site.

use crate::direct::{direct_illuminance, DirectScene};
use crate::geometry::{ConvexSolid, Plane};
use crate::points::{PointsFile, SamplePoint};
use crate::scene::{Bounces, Interreflection, Object, Room, Scene, Sky, SkyModel, Window};
use crate::{Error, Result};
use glam::DVec3;

/// The output header (the input columns, then the VSC).
pub const OUTPUT_HEADER: &str = "x,y,z,nx,ny,nz,vsc_percent";

/// The cube's half-size in site extents (the site: the room and the exteriors).
const CUBE_EXTENTS: f64 = 10.0;

/// How far from the site's centre a point may be, in site extents (well inside the cube).
pub const REACH_EXTENTS: f64 = 5.0;

/// The scene VSC is computed in: the obstruction-only site inside the sky cube.
pub struct VscScene {
    /// The packed scene of the cube, its windows and the obstructions.
    packed: DirectScene,
    /// (7/9)·π·Lz of its sky.
    e_h: f64,
    /// The site's centre and extent (for the reach check).
    centre: DVec3,
    extent: f64,
}

/// The centre and the extent (the diameter, at least 1 m) of the room and the exteriors.
pub(crate) fn site_bounds(scene: &Scene) -> (DVec3, f64) {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    let solids = std::iter::once(&scene.room.solid).chain(scene.exteriors.iter().map(|e| &e.solid));
    for s in solids {
        let (a, b) = s.bounds();
        lo = lo.min(a);
        hi = hi.max(b);
    }
    ((lo + hi) * 0.5, (hi - lo).length().max(1.0))
}

/// A window covering the whole face `f` of `cube`, ordered as scene windows are
/// (anticlockwise seen from inside, plane normal pointing in).
fn face_window(cube: &ConvexSolid, f: usize) -> Window {
    let face = &cube.faces[f];
    let mut polygon = cube.face_points(f);
    polygon.reverse();
    Window {
        polygon,
        plane: Plane {
            normal: -face.plane.normal,
            offset: -face.plane.offset,
        },
        transmittance: 1.0,
        room_face: f,
        notch_wall: None,
        opening: f,
        depth: 0.0,
    }
}

/// The site of `scene` inside a sky cube: a scene whose "room" is a cube ten site extents
/// across around the site, whose windows are the cube's faces, and whose interior objects
/// are the room's solid and every exterior's solid as opaque black occluders (reflectance
/// 0). Evaluated with the seed method unchanged, a point of the site then receives the
/// light of `sky` from every direction not obstructed by the site. With `ground` (a ground
/// reflectance, or `Some(None)` for none) all six faces are windows, so the kernel's horizon
/// split shows the ground's luminance below the horizontal plane through the point; with
/// `None` the floor is no window (VSC: no ground at all). The sky's and the ground's
/// luminance depend on the direction only, so the cube's size changes no number.
pub(crate) fn site_in_sky_cube(
    scene: &Scene,
    sky: Sky,
    ground: Option<Option<f64>>,
) -> Result<Scene> {
    let (centre, extent) = site_bounds(scene);
    let r = DVec3::splat(CUBE_EXTENTS * extent);
    let cube = ConvexSolid::from_box(centre - r, centre + r)
        .map_err(|e| Error::Runtime(format!("the sky cube: {e:?}")))?;
    // Without ground, the floor (below every horizon in the cube) shows nothing.
    let windows: Vec<Window> = (0..cube.faces.len())
        .filter(|&f| ground.is_some() || cube.faces[f].plane.normal.z > -0.5)
        .map(|f| face_window(&cube, f))
        .collect();
    let obstruction = |name: &str, solid: &ConvexSolid| Object {
        name: name.to_string(),
        solid: solid.clone(),
        reflectance: 0.0,
        mesh: None,
        whole: None,
        side_reflectance: None,
    };
    // A non-convex room hides what its plan's pieces hide, not what its hull would.
    let mut objects: Vec<Object> = scene
        .room
        .outside_solids()
        .into_iter()
        .map(|s| obstruction("room", s))
        .collect();
    objects.extend(
        scene
            .exteriors
            .iter()
            .map(|e| obstruction(&e.name, &e.solid)),
    );
    let faces = cube.faces.len();
    Ok(Scene {
        source: scene.source.clone(),
        name: scene.name.clone(),
        sky,
        ground_reflectance: ground.flatten(),
        room: Room {
            solid: cube,
            face_kind: vec![crate::scene::FaceKind::Wall; faces],
            face_reflectance: vec![0.0; faces],
            plan: None,
        },
        windows,
        objects,
        exteriors: Vec::new(),
        camera: None,
        interreflection: Interreflection {
            bounces: Bounces::Fixed(0),
            patch_size: 1.0,
        },
        site: scene.site,
        warnings: Vec::new(),
    })
}

impl VscScene {
    /// The VSC scene of `scene`: its room's box and exteriors as obstructions under a CIE
    /// overcast sky (of any luminance: VSC is a ratio), whatever the scene's own sky; no
    /// ground.
    pub fn new(scene: &Scene) -> Result<Self> {
        let (centre, extent) = site_bounds(scene);
        let sky = Sky {
            model: SkyModel::CieOvercast,
            luminance: 1000.0,
        };
        let site = site_in_sky_cube(scene, sky, None)?;
        Ok(VscScene {
            packed: DirectScene::new(&site),
            e_h: sky.horizontal_illuminance(),
            centre,
            extent,
        })
    }

    /// The vertical sky component (percent) at `p` on the plane of normal `n` (any
    /// magnitude; for a facade, pointing out).
    pub fn vsc_percent(&self, p: DVec3, n: DVec3) -> f64 {
        100.0 * direct_illuminance(&self.packed, p, n).total() / self.e_h
    }

    /// The VSC at every point, in parallel.
    pub fn evaluate(&self, pts: &[SamplePoint]) -> Vec<f64> {
        use rayon::prelude::*;
        pts.par_iter().map(|s| self.vsc_percent(s.p, s.n)).collect()
    }

    /// Refuses points VSC is not defined at: strictly inside the room (more than the
    /// scene's tolerance), inside an exterior object, or far from the site (more than
    /// [`REACH_EXTENTS`] times its extent from its centre). Errors name the line.
    pub(crate) fn check_points(&self, scene: &Scene, pts: &PointsFile) -> Result<()> {
        let tol = 1e-6 * scene.scale().max(1.0);
        for (pt, &line) in pts.points.iter().zip(&pts.lines) {
            let at = format!("({}, {}, {})", pt.p.x, pt.p.y, pt.p.z);
            let fail = |message: String| Error::Input {
                file: pts.file.clone(),
                location: format!("line {line}"),
                message,
            };
            let depth = scene.room.depth_inside(pt.p);
            if depth > tol {
                return Err(fail(format!(
                    "point lies inside the room: {at} is {depth:.6e} m inside it; VSC points lie on or outside a facade"
                )));
            }
            if let Some(e) = scene
                .exteriors
                .iter()
                .find(|e| !e.solid.flat && e.solid.plane_distance(pt.p) < -tol)
            {
                return Err(fail(format!(
                    "point lies inside exterior \"{}\": {at}",
                    crate::output::number::printable(&e.name, crate::output::number::ECHO_CHARS)
                )));
            }
            let far = (pt.p - self.centre).length();
            if far.is_nan() || far > REACH_EXTENTS * self.extent {
                return Err(fail(format!(
                    "point {at} is {far:.3e} m from the site's centre (at most {:.3e} m: {REACH_EXTENTS} times the extent of the room and the exteriors)",
                    REACH_EXTENTS * self.extent
                )));
            }
        }
        Ok(())
    }
}

/// One point at the outside centre of each window, with the outward normal of its wall
/// (the default points of `skylight vsc`): the area centroid of the window's panes (its
/// glass; the opening's centre for a symmetric frame), moved through a thick wall to its
/// outer face, where BR 209 measures the VSC (not inside the opening, whose reveals would
/// count as obstructions).
pub fn window_points(scene: &Scene) -> Vec<SamplePoint> {
    opening_centres(scene, true)
}

/// The centre of each `[[window]]` entry (the area-weighted centre of its panes) with its
/// outward normal: on the outer face of a thick wall's opening when `outer`, else on the
/// glass.
pub(crate) fn opening_centres(scene: &Scene, outer: bool) -> Vec<SamplePoint> {
    // Panes of one opening are consecutive (they are made together).
    let mut points: Vec<SamplePoint> = Vec::new();
    let mut start = 0;
    while start < scene.windows.len() {
        let w = &scene.windows[start];
        let end = start
            + scene.windows[start..]
                .iter()
                .take_while(|p| p.opening == w.opening)
                .count();
        let centre = if end - start == 1 {
            crate::geometry::centroid(&w.polygon)
        } else {
            let (moment, area) = scene.windows[start..end]
                .iter()
                .map(|p| {
                    let a = crate::geometry::polygon_area(&p.polygon);
                    (crate::geometry::centroid(&p.polygon) * a, a)
                })
                .fold((DVec3::ZERO, 0.0), |(m, s), (c, a)| (m + c, s + a));
            moment / area
        };
        let n = -w.plane.normal;
        let depth = if outer { w.depth } else { 0.0 };
        points.push(SamplePoint {
            p: centre + n * depth,
            n,
        });
        start = end;
    }
    points
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(extra: &str) -> Scene {
        let text = format!(
            "[room]\nbox = {{ min = [0, 0, 0], max = [6, 4, 3] }}\nreflectance = 0.5\n\
             [[window]]\npolygon = [[2, 0, 1], [4, 0, 1], [4, 0, 2], [2, 0, 2]]\n{extra}"
        );
        crate::scene::parse_str(&text, std::path::Path::new("vsc.toml")).unwrap()
    }

    #[test]
    fn unobstructed_vertical_is_39_61_and_horizontal_100() {
        let s = scene("");
        let v = VscScene::new(&s).unwrap();
        let facade = v.vsc_percent(DVec3::new(3.0, 0.0, 1.5), DVec3::NEG_Y);
        // The CIE vertical/horizontal ratio, (3π + 8)/(14π).
        let exact = 100.0 * (3.0 * std::f64::consts::PI + 8.0) / (14.0 * std::f64::consts::PI);
        assert!((facade - exact).abs() < 1e-9 * exact, "{facade} vs {exact}");
        let roof = v.vsc_percent(DVec3::new(3.0, 2.0, 3.0), DVec3::Z);
        assert!((roof - 100.0).abs() < 1e-9, "{roof}");
    }

    #[test]
    fn window_points_are_outside_centres() {
        let s = scene("");
        let p = window_points(&s);
        assert_eq!(p.len(), 1);
        assert!((p[0].p - DVec3::new(3.0, 0.0, 1.5)).length() < 1e-12);
        assert!((p[0].n - DVec3::NEG_Y).length() < 1e-12);
    }
}
