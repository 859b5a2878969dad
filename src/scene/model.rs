//! The validated scene: what every later stage (classification, evaluation, rendering)
//! reads. Built only by [`crate::scene::load`] / [`crate::scene::parse_str`], so every value
//! here has passed the rules of `SCENE_FORMAT.md`.

use crate::geometry::{ConvexSolid, Plane};
use glam::{DVec2, DVec3};
use std::path::PathBuf;

pub use crate::sky::{Sky, SkyModel};

/// Which kind of room face (for the reflectance table).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaceKind {
    /// Outward normal points down.
    Floor,
    /// Outward normal points up.
    Ceiling,
    /// Anything else.
    Wall,
}

/// The room: one convex polyhedron seen from inside — for a non-convex room (a [`RoomPlan`]),
/// its convex hull, whose notches are filled by opaque interior objects.
#[derive(Clone, Debug, PartialEq)]
pub struct Room {
    /// The solid; face planes point outward (away from the room's inside).
    pub solid: ConvexSolid,
    /// Kind of each face of `solid`.
    pub face_kind: Vec<FaceKind>,
    /// Reflectance of each face of `solid`.
    pub face_reflectance: Vec<f64>,
    /// For a non-convex room: its plan (None for a convex room).
    pub plan: Option<RoomPlan>,
}

/// A non-convex room's shape: a plan (a simple polygon in x-y) extruded from a flat floor
/// to a ceiling in one plane, level or sloped (see [`crate::scene::plan`]). The kernels work in the plan's convex
/// hull ([`Room::solid`]); the hull's notches (the parts of it outside the plan) are opaque
/// interior objects named `room notch k` at the end of [`Scene::objects`], whose sides are
/// exactly the room's notch walls seen from inside.
#[derive(Clone, Debug, PartialEq)]
pub struct RoomPlan {
    /// The plan's corners, anticlockwise seen from above, no straight corners.
    pub corners: Vec<DVec2>,
    /// The floor's height (m).
    pub floor: f64,
    /// The ceiling's height (m) over the point x = y = 0 of its plane (the height
    /// everywhere for a level ceiling; see [`RoomPlan::ceiling_at`]).
    pub ceiling: f64,
    /// The ceiling plane's slope (dz/dx, dz/dy): zero for a level ceiling.
    pub ceiling_slope: DVec2,
    /// The room as convex prisms that touch (the plan's convex pieces): what the room
    /// hides from a point outside it (VSC, the light on exterior objects).
    pub pieces: Vec<ConvexSolid>,
    /// The hull's notches as convex prisms (the solids of the `room notch k` objects).
    pub notches: Vec<ConvexSolid>,
    /// For a ceiling in more than one plane (gables, hips: see [`RoomPlan::roof`]):
    /// the space between the ceiling and the hull's level top at the ceiling's highest
    /// point, as one convex block over each ceiling face below that top (the solids of
    /// the `room attic k` objects, after the notch blocks). Empty for a ceiling in one
    /// plane.
    pub attics: Vec<ConvexSolid>,
    /// The ceiling's faces when it is in more than one plane: convex polygons, each with
    /// its outward (upward) normal, that cover the plan once seen from above (the ceiling
    /// is a height field over it). Empty for a ceiling in one plane ([`RoomPlan::ceiling`],
    /// [`RoomPlan::ceiling_slope`]); then the hull's top is that plane, otherwise it is
    /// level at the highest ceiling point and `ceiling` is that height.
    pub roof: Vec<Vec<DVec3>>,
    /// The room's faces inside its hull, each a flat convex polygon whose first plane's
    /// normal points out of the room: seen from inside they are faces of the blocks that
    /// fill the hull outside the room, seen through a window in one of them they are the
    /// room's own facade. Under a ceiling in one plane, the walls that bound the notches
    /// (the plan's edges off the hull, floor to ceiling); under a ceiling in several
    /// planes ([`RoomPlan::roof`]) also the ceiling faces below the hull's top and the
    /// steps' faces, and the walls reach up to the ceiling over their edge (see
    /// `plan::facade_faces`). The "notch walls" of windows and messages.
    pub walls: Vec<NotchWall>,
    /// `[room] facade_reflectance`: the reflectance of the walls' outer sides (required
    /// when some of the facade can be seen through a window in a notch wall, unused
    /// otherwise).
    pub facade_reflectance: Option<f64>,
}

/// How far (× the room's size) an interior object may reach across the plane of a notch
/// wall with a window and still count as wholly on one side of it. An object beyond the
/// plane cannot hide the window's light (the room's facade is met first), one in front of
/// it can; one across it would need to be cut at the plane, and is refused at load. A
/// reach of ε across moves the light by ~ε of the room's size: 1e-9 is the f64 contract.
pub const NOTCH_PLANE_TOL: f64 = 1e-9;

/// How far from 0 the z component of a unit face normal may be for the face to count as
/// vertical (a wall, or an attic block's side; the sides are built from corners with the
/// same x and y, so theirs are 0 to round-off).
pub const VERTICAL_TOL: f64 = 1e-9;

/// The notch walls that the `windows` lie in (indices in [`RoomPlan::walls`]), ascending,
/// each once.
pub(crate) fn windowed_notch_walls(windows: &[Window]) -> Vec<usize> {
    let mut walls: Vec<usize> = windows.iter().filter_map(|w| w.notch_wall).collect();
    walls.sort_unstable();
    walls.dedup();
    walls
}

/// [`Scene::facade_unseen_through`] for `room` (true for a convex room).
pub(crate) fn facade_unseen_through(room: &Room, face: usize, wall: usize) -> bool {
    let Some(plan) = &room.plan else {
        return true;
    };
    let plane = plan.walls[wall].solid.faces[0].plane;
    let reach = room.notch_plane_reach();
    plan.walls[face]
        .solid
        .vertices
        .iter()
        .all(|v| plane.distance(*v) <= reach)
}

/// A wall of a non-convex room that bounds one of its hull's notches.
#[derive(Clone, Debug, PartialEq)]
pub struct NotchWall {
    /// The wall as a flat polygon (floor to ceiling plane); its first plane's normal
    /// points out of the room.
    pub solid: ConvexSolid,
    /// The luminance of its outer side (cd/m²): ρ·Ē/π of the sky and ground light it gets
    /// in the notch, from `facade_reflectance` (`crate::exterior_light::resolve`, only
    /// when some window lies in a notch wall; 0 otherwise). Its inner side shows 0.
    pub luminance: f64,
}

impl RoomPlan {
    /// The ceiling's height over the plan point `q`, for a ceiling in one plane (with a
    /// [`RoomPlan::roof`], the hull's level top).
    pub fn ceiling_at(&self, q: DVec2) -> f64 {
        self.ceiling + self.ceiling_slope.dot(q)
    }
}

impl Room {
    /// How far an interior object or a notch block may reach across the plane of a notch
    /// wall with a window and still count as wholly on one side of it:
    /// [`NOTCH_PLANE_TOL`] × the room's diameter.
    pub fn notch_plane_reach(&self) -> f64 {
        NOTCH_PLANE_TOL * crate::geometry::diameter(&self.solid.vertices)
    }

    /// The convex solids that make up the room as seen from outside: the room's solid for
    /// a convex room, its plan's pieces for a non-convex one.
    pub fn outside_solids(&self) -> Vec<&ConvexSolid> {
        match &self.plan {
            None => vec![&self.solid],
            Some(plan) => plan.pieces.iter().collect(),
        }
    }

    /// How far `p` lies inside the room (m, positive inside, negative outside): minus the
    /// largest face-plane distance, for a non-convex room of the piece that holds it best.
    pub fn depth_inside(&self, p: DVec3) -> f64 {
        self.outside_solids()
            .iter()
            .map(|s| -s.plane_distance(p))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    fn map_solids(&mut self, f: impl Fn(&ConvexSolid) -> ConvexSolid) {
        self.solid = f(&self.solid);
        if let Some(plan) = &mut self.plan {
            for s in plan
                .pieces
                .iter_mut()
                .chain(plan.notches.iter_mut())
                .chain(plan.attics.iter_mut())
            {
                *s = f(s);
            }
            for w in &mut plan.walls {
                w.solid = f(&w.solid);
            }
        }
    }
}

/// A window: a convex polygon lying in one face of the room.
#[derive(Clone, Debug, PartialEq)]
pub struct Window {
    /// Vertices, re-ordered so that they run anticlockwise seen from inside the room
    /// (the normal by the right-hand rule points into the room).
    pub polygon: Vec<DVec3>,
    /// Plane of the window with its normal pointing *into* the room.
    pub plane: Plane,
    /// Transmittance in [0, 1].
    pub transmittance: f64,
    /// Index of the room face the window lies in (for a window in a notch wall of a
    /// non-convex room, `usize::MAX`: it lies in no face of the hull).
    pub room_face: usize,
    /// For a window in a notch wall of a non-convex room: the wall's index in
    /// [`RoomPlan::walls`]; None for a window in a face of the room's (hull) solid.
    pub notch_wall: Option<usize>,
    /// Index of the `[[window]]` entry this is (a pane of, when the entry has a frame).
    pub opening: usize,
    /// Thickness of the wall at the window (0 for a thin wall): its reveals reach this far
    /// outward from the glass.
    pub depth: f64,
}

/// An interior object: convex, opaque, diffuse.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Name used in messages (given, or `object[i]`).
    pub name: String,
    /// Its shape.
    pub solid: ConvexSolid,
    /// Diffuse reflectance in [0, 1].
    pub reflectance: f64,
    /// For a piece of a `mesh` entry: the closed mesh it belongs to, shared by all its
    /// pieces (each piece is a flat polygon, so only the mesh can tell a point inside).
    pub mesh: Option<std::sync::Arc<MeshVolume>>,
    /// For a piece of an object cut at the plane of a notch wall that holds a window: the
    /// whole object, shared by its pieces. The pieces touch along the cut, which lies
    /// inside the object: only the whole can tell a point there inside (see
    /// [`Object::volume`]).
    pub whole: Option<std::sync::Arc<ConvexSolid>>,
    /// For an attic block of a room whose ceiling is in several planes: the reflectance
    /// of its vertical faces, the room's walls'. Seen from the room, such a face is a step
    /// in the ceiling (a dormer's cheek); everywhere else it lies against the hull, a
    /// notch block or another attic block. None: every face has [`Object::reflectance`].
    pub side_reflectance: Option<f64>,
}

impl Object {
    /// The diffuse reflectance of face `f` of [`Object::solid`]: the object's, or for a
    /// vertical face of an attic block, [`Object::side_reflectance`].
    pub fn face_reflectance(&self, f: usize) -> f64 {
        match self.side_reflectance {
            Some(side) if self.solid.faces[f].plane.normal.z.abs() <= VERTICAL_TOL => side,
            _ => self.reflectance,
        }
    }

    /// True when some face of the object reflects light.
    pub fn reflects(&self) -> bool {
        self.reflectance > 0.0 || self.side_reflectance.is_some_and(|r| r > 0.0)
    }

    /// The solid that tells whether a point is inside this object: the object's own, or,
    /// for a piece of a cut object, the whole object (a point on the cut is inside it, not
    /// on its surface).
    pub fn volume(&self) -> &ConvexSolid {
        self.whole.as_deref().unwrap_or(&self.solid)
    }
}

/// Moves or scales `objects`: their solids by `f`, their meshes' points by `g` (the same
/// map). The pieces of one mesh, and of one cut object, keep sharing one whole.
fn map_objects(
    objects: &mut [Object],
    f: impl Fn(&ConvexSolid) -> ConvexSolid,
    g: impl Fn(DVec3) -> DVec3,
) {
    use std::sync::Arc;
    /// `old` mapped by `map`, once per shared value: `done` holds the pairs so far.
    fn remap<T>(
        done: &mut Vec<(Arc<T>, Arc<T>)>,
        old: &Arc<T>,
        map: impl FnOnce(&T) -> T,
    ) -> Arc<T> {
        if let Some((_, new)) = done.iter().find(|(o, _)| Arc::ptr_eq(o, old)) {
            return new.clone();
        }
        let new = Arc::new(map(old));
        done.push((old.clone(), new.clone()));
        new
    }
    let mut meshes = Vec::new();
    let mut wholes = Vec::new();
    for o in objects {
        o.solid = f(&o.solid);
        if let Some(w) = &mut o.whole {
            *w = remap(&mut wholes, w, &f);
        }
        if let Some(m) = &mut o.mesh {
            *m = remap(&mut meshes, m, |m| m.mapped(&g));
        }
    }
}

/// A closed mesh's surface as triangles, for telling whether a point is inside it (ray
/// parity).
#[derive(Clone, PartialEq)]
pub struct MeshVolume {
    /// The entry's name, for messages.
    pub name: String,
    triangles: Vec<[DVec3; 3]>,
    lo: DVec3,
    hi: DVec3,
}

impl std::fmt::Debug for MeshVolume {
    // Every piece holds the mesh: its triangles would repeat once per piece.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "MeshVolume({:?}, {} triangles)",
            self.name,
            self.triangles.len()
        )
    }
}

impl MeshVolume {
    /// The mesh whose surface is the convex polygons `pieces`.
    pub(crate) fn new(name: String, pieces: &[Vec<DVec3>]) -> Self {
        let mut triangles = Vec::new();
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for p in pieces {
            for v in p {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
            for i in 1..p.len().saturating_sub(1) {
                triangles.push([p[0], p[i], p[i + 1]]);
            }
        }
        MeshVolume {
            name,
            triangles,
            lo,
            hi,
        }
    }

    /// The same mesh with every point moved by `g` (a translation or a scaling).
    fn mapped(&self, g: impl Fn(DVec3) -> DVec3) -> Self {
        let (a, b) = (g(self.lo), g(self.hi));
        MeshVolume {
            name: self.name.clone(),
            triangles: self.triangles.iter().map(|t| t.map(&g)).collect(),
            lo: a.min(b),
            hi: a.max(b),
        }
    }

    /// True when `p` is inside the closed mesh: a ray from `p` in a fixed direction of no
    /// special orientation crosses its surface an odd number of times. Points on the
    /// surface are undecided (callers test the pieces' surfaces first).
    pub fn contains(&self, p: DVec3) -> bool {
        if (p - self.lo).min_element() < 0.0 || (self.hi - p).min_element() < 0.0 {
            return false;
        }
        let d = DVec3::new(0.5773502691896258, 0.5819018761427412, 0.5726198523851216);
        let mut crossings = 0usize;
        for [a, b, c] in &self.triangles {
            // Möller–Trumbore.
            let (e1, e2) = (*b - *a, *c - *a);
            let q = d.cross(e2);
            let det = e1.dot(q);
            if det == 0.0 {
                continue;
            }
            let s = p - *a;
            let u = s.dot(q) / det;
            if !(0.0..=1.0).contains(&u) {
                continue;
            }
            let r = s.cross(e1);
            let v = d.dot(r) / det;
            if v < 0.0 || u + v > 1.0 {
                continue;
            }
            if e2.dot(r) / det > 0.0 {
                crossings += 1;
            }
        }
        crossings % 2 == 1
    }
}

/// The mesh of `objects` that `p` is inside, if any: inside by ray parity and not within
/// `tol` of any of its pieces (on the surface is not inside). Each mesh is tested once.
pub fn inside_mesh(objects: &[Object], p: DVec3, tol: f64) -> Option<&MeshVolume> {
    let mut last: Option<&std::sync::Arc<MeshVolume>> = None;
    for o in objects {
        let Some(m) = &o.mesh else { continue };
        if last.is_some_and(|l| std::sync::Arc::ptr_eq(l, m)) {
            continue;
        }
        last = Some(m);
        let on_surface = || {
            objects
                .iter()
                .filter(|q| {
                    q.mesh
                        .as_ref()
                        .is_some_and(|n| std::sync::Arc::ptr_eq(n, m))
                })
                .any(|q| q.solid.on_surface(p, tol))
        };
        if m.contains(p) && !on_surface() {
            return Some(m);
        }
    }
    None
}

/// An exterior object (building, eave, fin) with a uniform luminance: given (`luminance`,
/// measured), or resolved from its `reflectance` by [`crate::exterior_light`] (then a
/// solid has been split into its faces, one flat polygon exterior each).
#[derive(Clone, Debug, PartialEq)]
pub struct Exterior {
    /// Name used in messages (given, or `exterior[i]`; `… face f` for a split face).
    pub name: String,
    /// Its shape.
    pub solid: ConvexSolid,
    /// Luminance seen from the room, cd/m²; for a flat polygon, of the side its first face
    /// plane (`solid.faces[0]`) points to.
    pub luminance: f64,
    /// For a flat polygon, the luminance of its other side (the side `solid.faces[1]`
    /// points to); equal to `luminance` otherwise.
    pub luminance_back: f64,
    /// The diffuse reflectance when the luminance is computed from the sky and ground
    /// light the object receives (`[[exterior]] reflectance`, and the reveals of thick
    /// walls); None for a given luminance.
    pub reflectance: Option<f64>,
}

/// The camera for `render` and `preview`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub eye: DVec3,
    /// Point looked at.
    pub look_at: DVec3,
    /// Up direction (need not be orthogonal to the view direction).
    pub up: DVec3,
    /// Vertical field of view in degrees.
    pub fov_deg: f64,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

/// An orthonormal camera frame from a scene camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraFrame {
    /// Unit view direction.
    pub forward: DVec3,
    /// Unit right.
    pub right: DVec3,
    /// Unit up (orthogonal to forward).
    pub up: DVec3,
    /// tan(vertical fov / 2).
    pub tan_half_fov: f64,
    /// Width / height.
    pub aspect: f64,
}

impl CameraFrame {
    /// The frame of `cam`.
    pub fn new(cam: &Camera) -> Self {
        let forward = (cam.look_at - cam.eye).normalize();
        let right = forward.cross(cam.up).normalize();
        let up = right.cross(forward);
        CameraFrame {
            forward,
            right,
            up,
            tan_half_fov: (cam.fov_deg.to_radians() * 0.5).tan(),
            aspect: cam.width as f64 / cam.height as f64,
        }
    }
}

/// The most fixed bounces a scene may ask for (`"converge"` iterates until the light is
/// spent, up to 10 000 orders, stopping early).
pub const MAX_BOUNCES: u32 = 1000;

/// The most patches an interreflection solve may cut (the form factors are N × N).
pub const MAX_PATCHES: usize = 20_000;

/// The most windows a scene may have (every sample visits every window).
pub const MAX_WINDOWS: usize = 1_000;

/// The most interior objects a scene may have (`check` on 3 000 takes ~6 s here).
pub const MAX_OBJECTS: usize = 20_000;

/// The most exterior objects a scene may have (classification tests each against every
/// (face, window) pair).
pub const MAX_EXTERIORS: usize = 5_000;

/// The most vertices (and the most faces) one shape may list.
pub const MAX_SHAPE_VERTICES: usize = 1_024;

/// Number of interreflection bounces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bounces {
    /// A fixed number of bounces (0 = direct light only).
    Fixed(u32),
    /// Iterate until the residual flux is below 1e-4 of the first bounce.
    Converge,
}

/// Interreflection settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interreflection {
    /// Bounces.
    pub bounces: Bounces,
    /// Maximum patch edge length in metres.
    pub patch_size: f64,
}

/// Where the scene stands on the Earth and which way it faces (the `[site]` section), for
/// sun positions (`skylight sunlight`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Site {
    /// Geographic latitude in degrees, north positive, in [−90, 90].
    pub latitude_deg: f64,
    /// Geographic longitude in degrees, east positive, in [−180, 180].
    pub longitude_deg: f64,
    /// The angle of true north measured clockwise from the scene's +y axis, seen from
    /// above (x to the right, y up), in degrees, in [−360, 360]: 0 puts north on +y,
    /// 90 on +x, −90 (or 270) on −x.
    pub north_deg: f64,
}

impl Site {
    /// The unit horizontal vectors of true north and east in scene coordinates (z up).
    pub fn north_east(&self) -> (DVec3, DVec3) {
        let t = self.north_deg.to_radians();
        // North is +y turned clockwise (towards +x) by `north_deg`; east is north turned
        // clockwise by another 90°.
        let north = DVec3::new(t.sin(), t.cos(), 0.0);
        let east = DVec3::new(t.cos(), -t.sin(), 0.0);
        (north, east)
    }
}

/// The shortest room diameter and the longest coordinate the f64 evaluation accepts:
/// squares and cross products of lengths stay far inside f64's range (1e±308).
pub(crate) const MIN_LENGTH: f64 = 1e-100;
/// See [`MIN_LENGTH`].
pub(crate) const MAX_LENGTH: f64 = 1e100;
/// How far from the origin a room may be, in room diameters: f64's spacing there is
/// 2.2e-16 × that = 2.2e-9 of the room, about what the 1e-9 contract allows.
pub(crate) const MAX_OFFSET_RATIO: f64 = 1e7;

/// A validated scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The file it came from (for messages); `<string>` when parsed from memory.
    pub source: PathBuf,
    /// Optional display name.
    pub name: Option<String>,
    /// The sky.
    pub sky: Sky,
    /// Ground reflectance, if the scene has a ground.
    pub ground_reflectance: Option<f64>,
    /// The room.
    pub room: Room,
    /// Windows, in file order.
    pub windows: Vec<Window>,
    /// Interior objects, in file order.
    pub objects: Vec<Object>,
    /// Exterior objects, in file order.
    pub exteriors: Vec<Exterior>,
    /// Camera, if given.
    pub camera: Option<Camera>,
    /// Interreflection settings (bounces 0 when absent).
    pub interreflection: Interreflection,
    /// Where the scene is on the Earth, if a `[site]` section is given.
    pub site: Option<Site>,
    /// What the computation leaves out for this scene, found at load, one sentence each
    /// (touching exterior faces whose exchange was not computed): `check` lists them as
    /// warnings, the commands print them on standard error.
    pub warnings: Vec<String>,
}

impl Scene {
    /// Ground luminance (cd/m²): reflectance × unobstructed horizontal sky illuminance / π;
    /// 0 without ground.
    pub fn ground_luminance(&self) -> f64 {
        match self.ground_reflectance {
            Some(r) => r * self.sky.horizontal_illuminance() / std::f64::consts::PI,
            None => 0.0,
        }
    }

    /// The indices in [`Scene::objects`] of the blocks that fill a non-convex room's
    /// notches (the last objects; empty for a convex room).
    /// With a ceiling in several planes, the attic blocks follow them: every block that
    /// fills the hull outside the room, whose faces may hold a window in a notch wall or
    /// a roof light.
    pub fn notch_blocks(&self) -> std::ops::Range<usize> {
        let n = self
            .room
            .plan
            .as_ref()
            .map_or(0, |p| p.notches.len() + p.attics.len());
        self.objects.len() - n.min(self.objects.len())..self.objects.len()
    }

    /// The notch walls (indices in [`RoomPlan::walls`]) that hold a window, ascending.
    pub fn windowed_notch_walls(&self) -> Vec<usize> {
        windowed_notch_walls(&self.windows)
    }

    /// Whether interior object `k` can hide light coming through a window in notch wall
    /// `wall`: only if some of it lies on the room's side of the wall's plane. Beyond the
    /// plane, an object in the room is only reached past the room's facade (which is then
    /// what a ray meets), and a notch block is open air (the light comes through it); the
    /// notch blocks are cut at the plane (`plan::cut_notches`), and interior objects
    /// reaching across it are refused at load ([`NOTCH_PLANE_TOL`]).
    pub fn object_hides_notch_wall(&self, k: usize, wall: usize) -> bool {
        let Some(plan) = &self.room.plan else {
            return true;
        };
        let plane = plan.walls[wall].solid.faces[0].plane;
        let tol = self.room.notch_plane_reach();
        // The plane's normal points out of the room: into the room is negative.
        self.objects[k]
            .solid
            .vertices
            .iter()
            .any(|v| plane.distance(*v) < -tol)
    }

    /// The room's own facade inside its hull as exterior flat polygons with the luminance
    /// of their outer side (their first plane's), each with its index in
    /// [`RoomPlan::walls`]: the notch walls that can be seen through a window in one of
    /// them (some of it beyond the plane of a notch wall that holds a window; through the
    /// windows in the hull's faces nothing outside the hull is seen). Empty when no window
    /// lies in a notch wall.
    pub fn facade(&self) -> Vec<(usize, &ConvexSolid, f64)> {
        let Some(plan) = &self.room.plan else {
            return Vec::new();
        };
        let windowed = self.windowed_notch_walls();
        plan.walls
            .iter()
            .enumerate()
            .filter(|&(face, _)| {
                windowed
                    .iter()
                    .any(|&wall| !self.facade_unseen_through(face, wall))
            })
            .map(|(face, w)| (face, &w.solid, w.luminance))
            .collect()
    }

    /// Whether notch wall `face`, as the room's facade, cannot be seen through a window in
    /// notch wall `wall`: nothing of it lies beyond that wall's plane (by more than
    /// [`Room::notch_plane_reach`]): the wall itself, a wall in its plane, and every face
    /// behind it (a roof light's own slope's neighbours under a ridge). Through the
    /// window only what lies beyond its plane is met.
    pub fn facade_unseen_through(&self, face: usize, wall: usize) -> bool {
        facade_unseen_through(&self.room, face, wall)
    }

    /// Whether some of the room's facade can be seen through a window in a notch wall
    /// (then `[room] facade_reflectance` is needed).
    pub fn facade_seen(&self) -> bool {
        !self.facade().is_empty()
    }

    /// A length scale of the scene (the room's diameter), for tolerances.
    pub fn scale(&self) -> f64 {
        crate::geometry::diameter(&self.room.solid.vertices)
    }

    /// The same scene with every length multiplied by `factor` (> 0) about the origin (the
    /// ground stays at z = 0; the patch size scales too). Illuminance is scale-free: at
    /// points scaled alike every value is the same.
    pub fn scaled(&self, factor: f64) -> Scene {
        let mut s = self.clone();
        s.room.map_solids(|x| x.scaled(factor));
        if let Some(plan) = &mut s.room.plan {
            for c in &mut plan.corners {
                *c *= factor;
            }
            plan.floor *= factor;
            plan.ceiling *= factor;
            for v in plan.roof.iter_mut().flatten() {
                *v *= factor;
            }
        }
        for w in &mut s.windows {
            for v in &mut w.polygon {
                *v *= factor;
            }
            w.plane.offset *= factor;
        }
        map_objects(&mut s.objects, |x| x.scaled(factor), |p| p * factor);
        for e in &mut s.exteriors {
            e.solid = e.solid.scaled(factor);
        }
        if let Some(c) = &mut s.camera {
            c.eye *= factor;
            c.look_at *= factor;
        }
        s.interreflection.patch_size *= factor;
        s
    }

    /// Refuses a scene whose coordinates the f64 evaluation cannot resolve to its accuracy
    /// contract (1e-9 relative): lengths whose squares leave f64's range, or a room so far
    /// from the origin, for its size, that f64's spacing there is more than 1e-9 of it
    /// ([`MAX_OFFSET_RATIO`]). A runtime limit, not bad input: [`crate::Error::Precision`].
    pub fn check_precision(&self) -> crate::Result<()> {
        let scale = self.scale();
        let reach = std::iter::once(&self.room.solid)
            .chain(self.objects.iter().map(|o| &o.solid))
            .chain(self.exteriors.iter().map(|e| &e.solid))
            .map(|s| s.reach())
            .fold(0.0, f64::max);
        let fail = |what: String| {
            Err(crate::Error::Precision(format!(
                "{}: {what}; the f64 evaluation cannot meet its 1e-9 accuracy there",
                self.source.display()
            )))
        };
        if !(MIN_LENGTH..=MAX_LENGTH).contains(&scale) || reach > MAX_LENGTH {
            return fail(format!(
                "the room is {scale:.3e} m across and coordinates reach {reach:.3e} m \
                 (lengths must lie within {MIN_LENGTH:e} … {MAX_LENGTH:e} m)"
            ));
        }
        let room_reach = self.room.solid.reach();
        if room_reach > MAX_OFFSET_RATIO * scale {
            return fail(format!(
                "the room is {scale:.3e} m across but {room_reach:.3e} m from the origin \
                 (at most {MAX_OFFSET_RATIO:e} times its size: move the origin near the room)"
            ));
        }
        Ok(())
    }

    /// The same scene moved by `offset` (ground stays at z = 0 only if offset.z = 0).
    pub fn translated(&self, offset: DVec3) -> Scene {
        let mut s = self.clone();
        s.room.map_solids(|x| x.translated(offset));
        if let Some(plan) = &mut s.room.plan {
            for c in &mut plan.corners {
                *c += offset.truncate();
            }
            plan.floor += offset.z;
            // The plane keeps its slope; its height over the new origin moves.
            plan.ceiling += offset.z - plan.ceiling_slope.dot(offset.truncate());
            for v in plan.roof.iter_mut().flatten() {
                *v += offset;
            }
        }
        for w in &mut s.windows {
            for v in &mut w.polygon {
                *v += offset;
            }
            w.plane.offset += w.plane.normal.dot(offset);
        }
        map_objects(&mut s.objects, |x| x.translated(offset), |p| p + offset);
        for e in &mut s.exteriors {
            e.solid = e.solid.translated(offset);
        }
        if let Some(c) = &mut s.camera {
            c.eye += offset;
            c.look_at += offset;
        }
        s
    }
}
