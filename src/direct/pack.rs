//! Flat, packed scene data for the evaluation: windows as vertex ranges in their own
//! (u, v) coordinates, solids as ranges of planes and edges. The GPU buffers
//! (`gpu::pack`) are the same layout in f32, relative to a scene origin.

use crate::scene::Scene;
use glam::{DVec2, DVec3};

/// A window, packed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PackedWindow {
    /// Origin of the window's (u, v) frame (its centroid).
    pub origin: DVec3,
    /// First in-plane axis (unit).
    pub e1: DVec3,
    /// Second in-plane axis (unit), with e1 × e2 = normal.
    pub e2: DVec3,
    /// Unit normal pointing into the room.
    pub normal: DVec3,
    /// First vertex in [`DirectScene::window_uv`].
    pub first_vertex: u32,
    /// Number of vertices (anticlockwise in (u, v), i.e. seen from inside).
    pub vertex_count: u32,
    /// Transmittance.
    pub transmittance: f64,
    /// For a window in a notch wall of a non-convex room, its bit (the wall's place among
    /// the notch walls that hold windows, below [`MAX_WINDOWED_WALL`]): the interior
    /// solids with that bit in
    /// [`PackedSolid::unseen_by`] do not hide it, and its light comes through the notch
    /// (the room's facade there is an exterior, see [`Scene::facade`]).
    pub notch_wall: Option<u32>,
}

impl PackedWindow {
    /// The 3-D point of window-plane coordinates `uv`, relative to `p`.
    pub fn lift(&self, uv: DVec2, o_minus_p: DVec3) -> DVec3 {
        o_minus_p + self.e1 * uv.x + self.e2 * uv.y
    }
}

/// An edge of a solid with the two faces beside it (plane indices relative to the solid).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PackedEdge {
    /// First endpoint.
    pub a: DVec3,
    /// Second endpoint.
    pub b: DVec3,
    /// Plane index (relative to the solid's first plane) of one adjacent face.
    pub face_left: u32,
    /// Plane index of the other adjacent face.
    pub face_right: u32,
}

/// A convex solid (interior or exterior object), packed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PackedSolid {
    /// First plane in [`DirectScene::planes`].
    pub first_plane: u32,
    /// Number of planes (faces).
    pub plane_count: u32,
    /// First edge in [`DirectScene::edges`].
    pub first_edge: u32,
    /// Number of edges.
    pub edge_count: u32,
    /// A point strictly inside (centroid for a flat polygon).
    pub inner_point: DVec3,
    /// Luminance seen from the room (0 for interior objects in the direct computation);
    /// for a flat polygon, of the side its first plane points to.
    pub luminance: f64,
    /// For a flat polygon, the luminance of the side its second plane points to (a
    /// reflectance exterior's two sides receive different light); `luminance` otherwise.
    pub luminance_back: f64,
    /// A two-sided polygon (two opposite planes).
    pub flat: bool,
    /// Lower corner of the axis-aligned bounds.
    pub bbox_min: DVec3,
    /// Upper corner of the axis-aligned bounds.
    pub bbox_max: DVec3,
    /// Receiving-face id of the solid's first face: room faces come first, then each
    /// interior object's faces in order (the order of `classify::receiving_faces`).
    pub face_base: u32,
    /// One of the opaque blocks that fill a non-convex room's notches: it hides the
    /// windows in the hull's faces, not those in notch walls.
    pub notch_block: bool,
    /// Bit k: this solid is not met by the light of the windows in the k-th notch wall
    /// that holds windows (an interior notch block or object wholly beyond the wall's
    /// plane, the facade of that wall and behind it); [`FACADE_BIT`]: not by the light of
    /// the windows in the hull's faces either (the room's facade); see
    /// [`DirectScene::hides`].
    pub unseen_by: u32,
}

/// At most this many notch walls hold windows (their bits in
/// [`PackedSolid::unseen_by`]; bit 30 is [`FACADE_BIT`], and the shaders keep bit 31 for
/// [`PackedSolid::notch_block`]).
pub const MAX_WINDOWED_WALL: usize = 30;

/// The bit of [`PackedSolid::unseen_by`] that marks the room's own facade: met only through
/// windows in notch walls. It lies inside the hull, on the room's side of every hull face,
/// so through a window in one nothing of it can be seen; without the bit the kernel would
/// overlay it where its cone meets the window (the blocks in front hide those directions,
/// but only up to round-off). `FACADE_BIT` in shaders/common.wgsl.
pub const FACADE_BIT: u32 = 1 << 30;

/// A face plane `normal · x = offset`, outward normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PackedPlane {
    /// Outward unit normal.
    pub normal: DVec3,
    /// Offset.
    pub offset: f64,
}

/// The packed scene for the direct computation.
#[derive(Clone, Debug, PartialEq)]
pub struct DirectScene {
    /// Windows.
    pub windows: Vec<PackedWindow>,
    /// Window vertices in each window's (u, v) frame.
    pub window_uv: Vec<DVec2>,
    /// Solids: interior objects first (index = object index), then exterior objects.
    pub solids: Vec<PackedSolid>,
    /// Face planes of all solids.
    pub planes: Vec<PackedPlane>,
    /// Edges of all solids.
    pub edges: Vec<PackedEdge>,
    /// The room's face planes (outward normals), for primary visibility.
    pub room_planes: Vec<PackedPlane>,
    /// Number of interior objects (solids `0..interior_count`).
    pub interior_count: u32,
    /// The sky (its model and reference luminance L0 or Lz).
    pub sky: crate::sky::Sky,
    /// Ground luminance (0 without ground).
    pub ground_luminance: f64,
    /// Length scale (room diameter) for tolerances.
    pub scale: f64,
}

impl PackedPlane {
    /// A plane as the kernel reads it.
    pub(crate) fn of(plane: &crate::geometry::Plane) -> Self {
        PackedPlane {
            normal: plane.normal,
            offset: plane.offset,
        }
    }
}

/// The face planes of a solid, in face order.
pub(crate) fn face_planes(s: &crate::geometry::ConvexSolid) -> Vec<PackedPlane> {
    s.faces.iter().map(|f| PackedPlane::of(&f.plane)).collect()
}

/// A solid in the packed form the kernel reads: planes, edges (plane indices relative to
/// the solid), an inner point.
#[derive(Clone, Debug, PartialEq)]
pub struct SolidParts {
    /// Outward face planes.
    pub planes: Vec<PackedPlane>,
    /// Edges with their two faces (indices into `planes`).
    pub edges: Vec<PackedEdge>,
    /// A point strictly inside (a flat polygon: its centroid).
    pub inner_point: DVec3,
    /// A two-sided polygon.
    pub flat: bool,
    /// Vertices (for bounds).
    pub vertices: Vec<DVec3>,
    /// Receiving-face id of the first face of the object it came from (u32::MAX: none).
    pub face_base: u32,
}

impl SolidParts {
    /// The packed form of a solid as it is.
    pub(crate) fn of(s: &crate::geometry::ConvexSolid, face_base: u32) -> Self {
        SolidParts {
            planes: face_planes(s),
            edges: s
                .edges
                .iter()
                .map(|e| PackedEdge {
                    a: s.vertices[e.a as usize],
                    b: s.vertices[e.b as usize],
                    face_left: e.face_left,
                    face_right: e.face_right,
                })
                .collect(),
            inner_point: s.inner_point,
            flat: s.flat,
            vertices: s.vertices.clone(),
            face_base,
        }
    }
}

impl DirectScene {
    /// Packs a validated scene.
    pub fn new(scene: &Scene) -> Self {
        let mut out = DirectScene {
            windows: Vec::new(),
            window_uv: Vec::new(),
            solids: Vec::new(),
            planes: Vec::new(),
            edges: Vec::new(),
            room_planes: face_planes(&scene.room.solid),
            interior_count: scene.objects.len() as u32,
            sky: scene.sky,
            ground_luminance: scene.ground_luminance(),
            scale: scene.scale().max(f64::MIN_POSITIVE),
        };
        // The notch walls that hold windows, in order: a window's bit in `unseen_by` is
        // its wall's place in this list (a room may have more walls than bits).
        let windowed = scene.windowed_notch_walls();
        let bit = |wall: usize| windowed.iter().position(|&k| k == wall).unwrap_or(0) as u32;
        for w in &scene.windows {
            out.push_window(
                &w.polygon,
                w.plane.normal,
                w.transmittance,
                w.notch_wall.map(bit),
            );
        }
        let mut face_base = scene.room.solid.faces.len() as u32;
        let blocks = scene.notch_blocks();
        for (k, o) in scene.objects.iter().enumerate() {
            out.push_solid(&o.solid, 0.0, face_base);
            face_base += o.solid.faces.len() as u32;
            if let Some(last) = out.solids.last_mut() {
                last.notch_block = blocks.contains(&k);
                last.unseen_by = windowed
                    .iter()
                    .filter(|&&wall| !scene.object_hides_notch_wall(k, wall))
                    .fold(0, |m, &wall| m | 1 << bit(wall));
            }
        }
        for e in &scene.exteriors {
            out.push_solid(&e.solid, e.luminance, u32::MAX);
            if let Some(last) = out.solids.last_mut() {
                last.luminance_back = e.luminance_back;
            }
        }
        // The room's facade inside its hull, seen through windows in notch walls: the
        // outer side (the first plane's) shows its luminance, the inner side (the room's
        // wall) none.
        for (face, solid, luminance) in scene.facade() {
            out.push_solid(solid, luminance, u32::MAX);
            if let Some(last) = out.solids.last_mut() {
                last.luminance_back = 0.0;
                // A window's own wall, one in its plane or behind it, is not seen through
                // it; nor is any through the windows in the hull's faces.
                last.unseen_by = windowed
                    .iter()
                    .filter(|&&k| scene.facade_unseen_through(face, k))
                    .fold(FACADE_BIT, |m, &k| m | 1 << bit(k));
            }
        }
        out
    }

    /// Appends a window: the convex polygon `polygon` (anticlockwise seen from `normal`,
    /// the side it gives light to) in a frame at its centroid with `e1` along its first
    /// edge.
    pub(crate) fn push_window(
        &mut self,
        polygon: &[DVec3],
        normal: DVec3,
        transmittance: f64,
        notch_wall: Option<u32>,
    ) {
        let origin = crate::geometry::centroid(polygon);
        let e1 = (polygon[1] - polygon[0]).normalize();
        let e2 = normal.cross(e1).normalize();
        let first = self.window_uv.len() as u32;
        for v in polygon {
            let d = *v - origin;
            self.window_uv.push(DVec2::new(d.dot(e1), d.dot(e2)));
        }
        self.windows.push(PackedWindow {
            origin,
            e1,
            e2,
            normal,
            first_vertex: first,
            vertex_count: polygon.len() as u32,
            transmittance,
            notch_wall,
        });
    }

    /// Whether solid `s` can be met by what comes through window `w`: not for a window in
    /// a notch wall that the solid is unseen by (an interior notch block, or an interior
    /// object wholly beyond the wall's plane: see [`Scene::object_hides_notch_wall`]; the
    /// facade of the window's own wall). `shaders/direct.wgsl`'s `hides` mirrors it.
    pub fn hides(&self, s: u32, w: usize) -> bool {
        let unseen_by = self.solids[s as usize].unseen_by;
        match self.windows[w].notch_wall {
            None => unseen_by & FACADE_BIT == 0,
            Some(k) => unseen_by >> k & 1 == 0,
        }
    }

    fn push_solid(&mut self, s: &crate::geometry::ConvexSolid, luminance: f64, face_base: u32) {
        self.push_parts(&SolidParts::of(s, face_base), luminance);
    }

    /// The luminance solid `s` shows to a point `p`: for a flat polygon, that of the side of
    /// its plane `p` is on (a ray from `p` can only meet that side); otherwise its one
    /// luminance. `shaders/direct.wgsl`'s `solid_luminance` mirrors it.
    pub fn luminance_seen(&self, s: u32, p: DVec3) -> f64 {
        let solid = &self.solids[s as usize];
        if !solid.flat {
            return solid.luminance;
        }
        let pl = &self.planes[solid.first_plane as usize];
        if pl.normal.dot(p) - pl.offset >= 0.0 {
            solid.luminance
        } else {
            solid.luminance_back
        }
    }

    /// Appends a packed solid of the given luminance (0 for an interior object), the same
    /// on both sides.
    pub(crate) fn push_parts(&mut self, s: &SolidParts, luminance: f64) {
        let first_plane = self.planes.len() as u32;
        let first_edge = self.edges.len() as u32;
        self.planes.extend_from_slice(&s.planes);
        self.edges.extend_from_slice(&s.edges);
        let (lo, hi) = s.vertices.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), v| (lo.min(*v), hi.max(*v)),
        );
        self.solids.push(PackedSolid {
            first_plane,
            plane_count: s.planes.len() as u32,
            first_edge,
            edge_count: s.edges.len() as u32,
            inner_point: s.inner_point,
            luminance,
            luminance_back: luminance,
            flat: s.flat,
            bbox_min: lo,
            bbox_max: hi,
            face_base: s.face_base,
            notch_block: false,
            unseen_by: 0,
        });
    }

    /// Indices of all interior solids (the conservative occluder list).
    pub fn all_interior(&self) -> Vec<u32> {
        (0..self.interior_count).collect()
    }

    /// Indices of all exterior solids.
    pub fn all_exterior(&self) -> Vec<u32> {
        (self.interior_count..self.solids.len() as u32).collect()
    }

    /// The sky's unobstructed horizontal illuminance E_h (see
    /// [`crate::scene::Sky::horizontal_illuminance`]).
    pub(crate) fn horizontal_illuminance(&self) -> f64 {
        self.sky.horizontal_illuminance()
    }

    /// The largest luminance of the exterior objects (0 without any; interior solids
    /// have luminance 0 in the direct computation).
    pub(crate) fn max_exterior_luminance(&self) -> f64 {
        self.solids
            .iter()
            .map(|s| s.luminance.max(s.luminance_back))
            .fold(0.0, f64::max)
    }

    /// Vertices of window `w` in its (u, v) frame.
    pub fn window_polygon(&self, w: usize) -> &[DVec2] {
        let win = &self.windows[w];
        &self.window_uv[win.first_vertex as usize..(win.first_vertex + win.vertex_count) as usize]
    }
}
