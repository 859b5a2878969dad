//! GPU buffers: `#[repr(C)]` Pod mirrors of the WGSL structs in `shaders/common.wgsl`
//! (keep in sync; `tests` below check sizes and offsets against naga's reflection), and
//! the conversion of the f64 [`DirectScene`] into them, relative to a scene origin near
//! the room so that f32 keeps its precision far from (0, 0, 0).

use crate::direct::DirectScene;
use bytemuck::{Pod, Zeroable};
use glam::DVec3;

/// Keep in sync with `struct Window` in shaders/common.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuWindow {
    /// xyz origin (room-local), w transmittance.
    pub origin: [f32; 4],
    /// First in-plane axis.
    pub e1: [f32; 4],
    /// Second in-plane axis.
    pub e2: [f32; 4],
    /// Normal into the room.
    pub normal: [f32; 4],
    /// First vertex in the uv buffer.
    pub first_vertex: u32,
    /// Vertex count.
    pub vertex_count: u32,
    /// For a window in a notch wall of a non-convex room, the wall's index (the solids with
    /// its bit in `unseen_by` do not hide it); u32::MAX otherwise.
    pub notch_wall: u32,
    /// Padding.
    pub _pad: u32,
}

/// The bit of [`GpuSolid::unseen_by`] that marks a notch block (`NOTCH_BLOCK_BIT` in
/// shaders/common.wgsl).
pub const NOTCH_BLOCK_BIT: u32 = 1 << 31;

/// Keep in sync with `struct Solid` in shaders/common.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuSolid {
    /// xyz inner point (room-local), w luminance.
    pub inner: [f32; 4],
    /// Lower corner of the bounds (room-local).
    pub bbox_min: [f32; 4],
    /// Upper corner of the bounds (room-local).
    pub bbox_max: [f32; 4],
    /// First plane.
    pub first_plane: u32,
    /// Plane count.
    pub plane_count: u32,
    /// First edge.
    pub first_edge: u32,
    /// Edge count.
    pub edge_count: u32,
    /// 1 for a two-sided polygon.
    pub flat: u32,
    /// Receiving-face id of the solid's first face (interior objects; see `classify`).
    pub face_base: u32,
    /// For a flat polygon, the luminance of the side its second plane points to.
    pub luminance_back: f32,
    /// Bits 0…30: [`crate::direct::PackedSolid::unseen_by`] (bit 30 its
    /// [`crate::direct::FACADE_BIT`]); bit 31: a block filling a
    /// non-convex room's notch ([`NOTCH_BLOCK_BIT`]).
    pub unseen_by: u32,
}

/// Keep in sync with `struct Edge` in shaders/common.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuEdge {
    /// First endpoint (room-local).
    pub a: [f32; 4],
    /// Second endpoint.
    pub b: [f32; 4],
    /// Plane index of one adjacent face (relative to the solid).
    pub face_left: u32,
    /// Plane index of the other.
    pub face_right: u32,
    /// Padding.
    pub _pad: [u32; 2],
}

/// A node of the interior objects' BVH (see [`crate::geometry::bvh::FlatNode`]).
/// Keep in sync with `struct BvhNode` in shaders/gbuffer.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuBvhNode {
    /// Lower corner of the box (GPU units, grown by [`GPU_BOX_MARGIN`]).
    pub lo: [f32; 3],
    /// A leaf: its first item; an inner node: its second child.
    pub first: u32,
    /// Upper corner of the box.
    pub hi: [f32; 3],
    /// A leaf: its number of items; an inner node: 0.
    pub count: u32,
}

/// Object boxes on the GPU are grown by this fraction of their distance from the origin
/// (at least of one GPU length unit, about the room's size) before the tree is built: the
/// f32 kernel's `ray_enter` reports hits within about 1e-6 units of their objects and the
/// f32 box test itself errs by about 1e-7 of the coordinates, so a box this much larger
/// never loses a hit the loop over every object would find.
pub const GPU_BOX_MARGIN: f64 = 1e-4;

/// The interior objects' BVH for gbuffer.wgsl (`bvh_nodes`, `bvh_items`).
#[derive(Clone, Debug, Default)]
pub struct GpuBvh {
    /// The nodes, depth first, the root first (one empty box when there are no objects:
    /// wgpu needs a non-empty buffer and the kernel's root test then misses).
    pub nodes: Vec<GpuBvhNode>,
    /// Solid indices, each leaf's a contiguous range.
    pub items: Vec<u32>,
}

impl GpuBvh {
    /// The tree over `ds`'s interior solids, in the coordinates of a [`GpuScene`] with
    /// `origin` and `unit`.
    pub(crate) fn new(ds: &DirectScene, origin: DVec3, unit: f64) -> Self {
        use crate::geometry::bvh::{Aabb, Bvh};
        let boxes = ds.solids[..ds.interior_count as usize]
            .iter()
            .map(|s| {
                let b = Aabb {
                    min: (s.bbox_min - origin) / unit,
                    max: (s.bbox_max - origin) / unit,
                };
                let reach = b.min.abs().max(b.max.abs()).max_element().max(1.0);
                b.expanded(GPU_BOX_MARGIN * reach)
            })
            .collect();
        let flat = Bvh::new(boxes).flatten();
        assert!(
            flat.depth as usize <= crate::geometry::bvh::BVH_STACK,
            "BVH depth {}",
            flat.depth
        );
        let f3 = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32];
        let mut nodes: Vec<GpuBvhNode> = flat
            .nodes
            .iter()
            .map(|n| GpuBvhNode {
                lo: f3(n.bounds.min),
                first: n.first,
                hi: f3(n.bounds.max),
                count: n.count,
            })
            .collect();
        if nodes.is_empty() {
            nodes.push(GpuBvhNode {
                lo: [1.0; 3],
                first: 0,
                hi: [-1.0; 3],
                count: 0,
            });
        }
        GpuBvh {
            nodes,
            items: flat.items,
        }
    }
}

/// Keep in sync with `struct Sample` in shaders/common.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuSample {
    /// Position (room-local).
    pub p: [f32; 4],
    /// Unit normal.
    pub n: [f32; 4],
    /// First List of this sample (one per window), or [`NO_LIST`] for all objects.
    pub list_base: u32,
    /// 1: skip (background pixel).
    pub skip: u32,
    /// Padding.
    pub _pad: [u32; 2],
}

/// Keep in sync with `struct List` in shaders/common.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuList {
    /// First occluder in the items buffer.
    pub occ_first: u32,
    /// Occluder count.
    pub occ_count: u32,
    /// First exterior in the items buffer.
    pub ext_first: u32,
    /// Exterior count.
    pub ext_count: u32,
    /// 1 when the face cannot see the window.
    pub unlit: u32,
    /// Padding.
    pub _pad: [u32; 3],
}

/// Keep in sync with `struct Params` in shaders/common.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuParams {
    /// Samples in this dispatch.
    pub sample_count: u32,
    /// Windows.
    pub window_count: u32,
    /// Interior solids (the first ones).
    pub interior_count: u32,
    /// All solids.
    pub solid_count: u32,
    /// Sky luminance.
    pub sky_luminance: f32,
    /// Ground luminance.
    pub ground_luminance: f32,
    /// Length scale for tolerances.
    pub scale: f32,
    /// First sample of this dispatch.
    pub sample_offset: u32,
    /// 0 uniform sky, 1 CIE standard overcast.
    pub sky_model: u32,
    /// Loop iterations a sample may spend before it is flagged for the CPU (see
    /// [`work_budget`]).
    pub work_budget: u32,
    /// The sky's unobstructed horizontal illuminance E_h (lux), the scale of the accuracy
    /// contract's absolute part.
    pub horizontal_illuminance: f32,
    /// The largest luminance of the exterior objects, 0 without any (with the sky's and
    /// the ground's, the largest jump a boundary can carry, for the error estimate).
    pub max_exterior_luminance: f32,
}

/// The per-sample loop budget for an adapter. llvmpipe (lavapipe) silently leaves every
/// loop of a SIMD group of 8 invocations after 65535 iterations in all, which truncates a
/// heavy sample *and its neighbours*; on a CPU adapter a sample that would spend more than
/// 4096 counted iterations is therefore flagged and recomputed on the CPU. Real GPUs have
/// no such limit.
pub(crate) fn work_budget(info: &wgpu::AdapterInfo) -> u32 {
    if info.device_type == wgpu::DeviceType::Cpu {
        4096
    } else {
        u32::MAX
    }
}

/// Keep in sync with `struct Camera` in shaders/common.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub(crate) struct GpuCamera {
    /// Eye (room-local).
    pub eye: [f32; 4],
    /// Unit view direction; w: tan(fov/2).
    pub forward: [f32; 4],
    /// Unit right; w: aspect.
    pub right: [f32; 4],
    /// Unit up.
    pub up: [f32; 4],
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Room faces.
    pub room_plane_count: u32,
    /// Windows.
    pub window_count: u32,
    /// Interior solids.
    pub interior_count: u32,
    /// All solids.
    pub solid_count: u32,
    /// Sky luminance.
    pub sky_luminance: f32,
    /// Ground luminance.
    pub ground_luminance: f32,
    /// 0 uniform, 1 CIE overcast.
    pub sky_model: u32,
    /// 1 when the scene has a ground.
    pub has_ground: u32,
    /// First image row of this band.
    pub row_offset: u32,
    /// Rows in this band.
    pub band_rows: u32,
    /// Monte Carlo entry: sample points.
    pub mc_points: u32,
    /// Monte Carlo entry: ray chunks per point.
    pub mc_chunks: u32,
    /// Monte Carlo entry: seed.
    pub mc_seed: u32,
    /// Monte Carlo entry: first invocation of this dispatch.
    pub mc_first: u32,
}

/// Keep in sync with `struct PixelInfo` in shaders/common.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub(crate) struct GpuPixel {
    /// 0 room face, 1 object face, 2 through a window, 3 nothing.
    pub kind: u32,
    /// Receiving-face id.
    pub face: u32,
    /// Luminance seen through a window (kind 2).
    pub luminance: f32,
    /// Distance from the eye.
    pub depth: f32,
}

/// One sample's result as the direct kernel writes it (`results` in direct.wgsl: a
/// `vec4<f32>` of sky, ground, exterior illuminance and the status).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuResult {
    /// Illuminance from the sky (lux).
    pub sky: f32,
    /// From the ground.
    pub ground: f32,
    /// From the exterior objects.
    pub exterior: f32,
    /// 0, or why the sample was flagged: an index of [`FLAG_REASONS`].
    pub status: f32,
}

impl GpuResult {
    /// The value as the f64 breakdown the CPU reference returns.
    pub(crate) fn breakdown(&self) -> crate::direct::Breakdown {
        crate::direct::Breakdown {
            sky: self.sky as f64,
            ground: self.ground as f64,
            exterior: self.exterior as f64,
        }
    }

    /// Whether the kernel flagged the sample (its value is then not to be used).
    pub(crate) fn is_flagged(&self) -> bool {
        self.status != 0.0
    }
}

/// A batch of kernel results, decoded once for every caller.
#[derive(Clone, Debug, Default)]
pub(crate) struct Decoded {
    /// The kernel's value per sample (flagged ones included: replace them).
    pub values: Vec<crate::direct::Breakdown>,
    /// Indices of the flagged samples, ascending.
    pub flagged: Vec<usize>,
    /// The flagged samples by reason.
    pub flags: FlagCounts,
}

impl Decoded {
    /// Decodes results.
    pub(crate) fn new(results: &[GpuResult]) -> Self {
        let mut out = Decoded {
            values: Vec::with_capacity(results.len()),
            ..Default::default()
        };
        for (i, r) in results.iter().enumerate() {
            out.flags.add(r.status);
            if r.is_flagged() {
                out.flagged.push(i);
            }
            out.values.push(r.breakdown());
        }
        out
    }

    /// Replaces every flagged value by `fallback(i)` (the f64 reference), in parallel.
    pub(crate) fn replace_flagged(
        &mut self,
        fallback: impl Fn(usize) -> crate::direct::Breakdown + Sync,
    ) {
        use rayon::prelude::*;
        let redone: Vec<(usize, crate::direct::Breakdown)> =
            self.flagged.par_iter().map(|&i| (i, fallback(i))).collect();
        for (i, b) in redone {
            self.values[i] = b;
        }
    }
}

/// Why the direct kernel flagged a sample for the f64 fallback, by the status it writes
/// (index 0: not flagged). Keep in sync with the `FLAG_*` constants of shaders/direct.wgsl.
pub(crate) const FLAG_REASONS: [&str; 7] = [
    "not flagged",
    "capacity",
    "loop budget",
    "window plane",
    "near a surface",
    "equal depth",
    "error estimate",
];

/// Samples flagged by the direct kernel, counted by reason (see [`FLAG_REASONS`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FlagCounts(pub [usize; 7]);

impl FlagCounts {
    /// Counts one kernel status (0 or a reason; anything unknown counts as capacity).
    pub(crate) fn add(&mut self, status: f32) {
        let i = status as usize;
        self.0[if i < self.0.len() { i } else { 1 }] += 1;
    }

    /// Flagged samples, all reasons.
    pub fn flagged(&self) -> usize {
        self.0[1..].iter().sum()
    }
}

impl std::fmt::Display for FlagCounts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let parts: Vec<String> = (1..self.0.len())
            .filter(|&i| self.0[i] > 0)
            .map(|i| format!("{} {}", self.0[i], FLAG_REASONS[i]))
            .collect();
        if parts.is_empty() {
            write!(f, "none")
        } else {
            write!(f, "{}", parts.join(", "))
        }
    }
}

/// `list_base` meaning "no list: all objects".
pub const NO_LIST: u32 = u32::MAX;

/// [`GpuPixel::kind`]: a room face (`KIND_ROOM` in `common.wgsl`).
pub(crate) const KIND_ROOM: u32 = 0;
/// [`GpuPixel::kind`]: an interior object's face (`KIND_OBJECT`).
pub(crate) const KIND_OBJECT: u32 = 1;
/// [`GpuPixel::kind`]: sky, ground or an exterior object through a window (`KIND_WINDOW`).
pub(crate) const KIND_WINDOW: u32 = 2;
/// [`GpuPixel::kind`]: nothing (`KIND_NONE`).
pub const KIND_NONE: u32 = 3;

/// The scene's static buffers in f32, relative to `origin` and in units of `unit`.
#[derive(Clone, Debug)]
pub struct GpuScene {
    /// Subtracted from every position before conversion to f32.
    pub origin: DVec3,
    /// The length every position is divided by (a power of two near the room's diameter,
    /// so the division is exact): the kernels work at unit scale, where f32 neither
    /// overflows (a scene in kilometres squared) nor loses its tolerances (in micrometres).
    /// Illuminance is scale-free, so nothing is scaled back but positions.
    pub unit: f64,
    /// Windows.
    pub windows: Vec<GpuWindow>,
    /// Window vertices in (u, v).
    pub window_uv: Vec<[f32; 2]>,
    /// Solids.
    pub solids: Vec<GpuSolid>,
    /// Planes (xyz normal, w offset relative to origin).
    pub planes: Vec<[f32; 4]>,
    /// Edges.
    pub edges: Vec<GpuEdge>,
    /// Room face planes (xyz outward normal, w offset relative to origin).
    pub room_planes: Vec<[f32; 4]>,
    /// The interior objects' BVH (the G-buffer's camera rays).
    pub object_bvh: GpuBvh,
    /// Constants (sample_count and sample_offset are set per dispatch).
    pub params: GpuParams,
}

fn v4(v: DVec3, w: f32) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w]
}

/// The power of two nearest to `scale` (the GPU's length unit).
pub(crate) fn length_unit(scale: f64) -> f64 {
    2f64.powi(scale.log2().round() as i32)
}

impl GpuScene {
    /// Converts the packed f64 scene: positions relative to `origin`, in units of
    /// [`length_unit`]`(scale)`.
    pub(crate) fn new(ds: &DirectScene, origin: DVec3) -> Self {
        let unit = length_unit(ds.scale);
        let inv = 1.0 / unit;
        let local = |x: DVec3, w: f32| v4((x - origin) * inv, w);
        let windows = ds
            .windows
            .iter()
            .map(|w| GpuWindow {
                origin: local(w.origin, w.transmittance as f32),
                e1: v4(w.e1, 0.0),
                e2: v4(w.e2, 0.0),
                normal: v4(w.normal, 0.0),
                first_vertex: w.first_vertex,
                vertex_count: w.vertex_count,
                notch_wall: w.notch_wall.unwrap_or(u32::MAX),
                _pad: 0,
            })
            .collect();
        let window_uv = ds
            .window_uv
            .iter()
            .map(|q| [(q.x * inv) as f32, (q.y * inv) as f32])
            .collect();
        let solids = ds
            .solids
            .iter()
            .map(|s| GpuSolid {
                inner: local(s.inner_point, s.luminance as f32),
                bbox_min: local(s.bbox_min, 0.0),
                bbox_max: local(s.bbox_max, 0.0),
                first_plane: s.first_plane,
                plane_count: s.plane_count,
                first_edge: s.first_edge,
                edge_count: s.edge_count,
                flat: s.flat as u32,
                face_base: s.face_base,
                luminance_back: s.luminance_back as f32,
                unseen_by: s.unseen_by | if s.notch_block { NOTCH_BLOCK_BIT } else { 0 },
            })
            .collect();
        // Plane offsets relative to the origin: n·(x − o) = offset − n·o, computed in f64.
        let rel = |p: &crate::direct::PackedPlane| {
            v4(p.normal, ((p.offset - p.normal.dot(origin)) * inv) as f32)
        };
        let planes = ds.planes.iter().map(rel).collect();
        let room_planes = ds.room_planes.iter().map(rel).collect();
        let edges = ds
            .edges
            .iter()
            .map(|e| GpuEdge {
                a: local(e.a, 0.0),
                b: local(e.b, 0.0),
                face_left: e.face_left,
                face_right: e.face_right,
                _pad: [0; 2],
            })
            .collect();
        let params = GpuParams {
            sample_count: 0,
            window_count: ds.windows.len() as u32,
            interior_count: ds.interior_count,
            solid_count: ds.solids.len() as u32,
            sky_luminance: ds.sky.luminance as f32,
            ground_luminance: ds.ground_luminance as f32,
            scale: (ds.scale * inv) as f32,
            sample_offset: 0,
            sky_model: ds.sky.model.gpu_code(),
            work_budget: u32::MAX,
            horizontal_illuminance: ds.horizontal_illuminance() as f32,
            max_exterior_luminance: ds.max_exterior_luminance() as f32,
        };
        GpuScene {
            object_bvh: GpuBvh::new(ds, origin, unit),
            origin,
            unit,
            windows,
            window_uv,
            solids,
            planes,
            edges,
            room_planes,
            params,
        }
    }

    /// The camera uniform for a scene camera.
    pub(crate) fn camera(&self, cam: &crate::scene::Camera, ground: bool) -> GpuCamera {
        let frame = crate::scene::CameraFrame::new(cam);
        GpuCamera {
            eye: v4((cam.eye - self.origin) / self.unit, 0.0),
            forward: v4(frame.forward, frame.tan_half_fov as f32),
            right: v4(frame.right, frame.aspect as f32),
            up: v4(frame.up, 0.0),
            width: cam.width,
            height: cam.height,
            room_plane_count: self.room_planes.len() as u32,
            window_count: self.params.window_count,
            interior_count: self.params.interior_count,
            solid_count: self.params.solid_count,
            sky_luminance: self.params.sky_luminance,
            ground_luminance: self.params.ground_luminance,
            sky_model: self.params.sky_model,
            has_ground: ground as u32,
            row_offset: 0,
            band_rows: cam.height,
            mc_points: 0,
            mc_chunks: 0,
            mc_seed: 0,
            mc_first: 0,
        }
    }

    /// A sample at world position `p` with normal `n`.
    pub fn sample(&self, p: DVec3, n: DVec3, list_base: u32) -> GpuSample {
        GpuSample {
            p: v4((p - self.origin) / self.unit, 0.0),
            n: v4(
                crate::geometry::unit_direction(n).unwrap_or(DVec3::NAN),
                0.0,
            ),
            list_base,
            skip: 0,
            _pad: [0; 2],
        }
    }
}

impl GpuScene {
    /// The world position of a GPU sample's position.
    pub(crate) fn world_position(&self, s: &GpuSample) -> DVec3 {
        DVec3::new(s.p[0] as f64, s.p[1] as f64, s.p[2] as f64) * self.unit + self.origin
    }
}

/// The origin used for a scene: the centre of the room's bounds, rounded to a multiple of
/// the GPU's length unit (whole metres for rooms of a few metres, so that printed
/// room-local values stay readable).
pub fn scene_origin(scene: &crate::scene::Scene) -> DVec3 {
    let (lo, hi) = scene.room.solid.bounds();
    let unit = length_unit(scene.scale().max(f64::MIN_POSITIVE));
    ((lo + hi) * (0.5 / unit)).round() * unit
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{offset_of, size_of};

    /// Size and member offsets of a struct in the naga module.
    fn naga_layout(name: &str) -> (u32, Vec<(String, u32)>) {
        let src = crate::gpu::shaders::gbuffer_source();
        let (module, _) = crate::gpu::shaders::validate(&src).unwrap();
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        for (handle, ty) in module.types.iter() {
            if ty.name.as_deref() == Some(name) {
                if let naga::TypeInner::Struct { members, span } = &ty.inner {
                    let _ = layouter[handle];
                    return (
                        *span,
                        members
                            .iter()
                            .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                            .collect(),
                    );
                }
            }
        }
        panic!("struct {name} not in the shader");
    }

    macro_rules! check_layout {
        ($rust:ty, $wgsl:expr, [$(($field:ident, $wname:expr)),*]) => {{
            let (size, members) = naga_layout($wgsl);
            assert_eq!(size as usize, size_of::<$rust>(), "size of {}", $wgsl);
            $(
                let off = members.iter().find(|m| m.0 == $wname).unwrap_or_else(|| panic!("{} has no {}", $wgsl, $wname)).1;
                assert_eq!(off as usize, offset_of!($rust, $field), "{}.{}", $wgsl, $wname);
            )*
        }};
    }

    #[test]
    fn layouts_match_naga_reflection() {
        check_layout!(
            GpuWindow,
            "Window",
            [
                (origin, "origin"),
                (e1, "e1"),
                (e2, "e2"),
                (normal, "normal"),
                (first_vertex, "first_vertex"),
                (vertex_count, "vertex_count"),
                (notch_wall, "notch_wall")
            ]
        );
        check_layout!(
            GpuSolid,
            "Solid",
            [
                (inner, "inner"),
                (first_plane, "first_plane"),
                (plane_count, "plane_count"),
                (first_edge, "first_edge"),
                (edge_count, "edge_count"),
                (flat, "flat"),
                (face_base, "face_base"),
                (luminance_back, "luminance_back"),
                (unseen_by, "unseen_by")
            ]
        );
        check_layout!(
            GpuEdge,
            "Edge",
            [
                (a, "a"),
                (b, "b"),
                (face_left, "face_left"),
                (face_right, "face_right")
            ]
        );
        check_layout!(
            GpuBvhNode,
            "BvhNode",
            [(lo, "lo"), (first, "first"), (hi, "hi"), (count, "count")]
        );
        check_layout!(
            GpuSample,
            "Sample",
            [(p, "p"), (n, "n"), (list_base, "list_base"), (skip, "skip")]
        );
        check_layout!(
            GpuList,
            "List",
            [
                (occ_first, "occ_first"),
                (occ_count, "occ_count"),
                (ext_first, "ext_first"),
                (ext_count, "ext_count"),
                (unlit, "unlit")
            ]
        );
        check_layout!(
            GpuCamera,
            "Camera",
            [
                (eye, "eye"),
                (forward, "forward"),
                (right, "right"),
                (up, "up"),
                (width, "width"),
                (height, "height"),
                (room_plane_count, "room_plane_count"),
                (window_count, "window_count"),
                (interior_count, "interior_count"),
                (solid_count, "solid_count"),
                (sky_luminance, "sky_luminance"),
                (ground_luminance, "ground_luminance"),
                (sky_model, "sky_model"),
                (has_ground, "has_ground")
            ]
        );
        check_layout!(
            GpuPixel,
            "PixelInfo",
            [
                (kind, "kind"),
                (face, "face"),
                (luminance, "luminance"),
                (depth, "depth")
            ]
        );
        check_layout!(
            GpuParams,
            "Params",
            [
                (sample_count, "sample_count"),
                (window_count, "window_count"),
                (interior_count, "interior_count"),
                (solid_count, "solid_count"),
                (sky_luminance, "sky_luminance"),
                (ground_luminance, "ground_luminance"),
                (scale, "scale"),
                (sample_offset, "sample_offset"),
                (sky_model, "sky_model"),
                (work_budget, "work_budget"),
                (horizontal_illuminance, "horizontal_illuminance"),
                (max_exterior_luminance, "max_exterior_luminance")
            ]
        );
    }

    /// The value of a `const NAME: u32 = …u;` of a WGSL module.
    fn wgsl_u32(module: &naga::Module, name: &str) -> u32 {
        let (_, c) = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no constant {name} in the shader"));
        match module.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => v,
            ref e => panic!("{name} is not a u32 literal: {e:?}"),
        }
    }

    /// The codes shared by Rust and WGSL: sky models, pixel kinds, the no-list marker and
    /// the flag reasons (whose index in [`FLAG_REASONS`] is the status the kernel writes).
    #[test]
    fn shared_constants_match_the_shaders() {
        let src = crate::gpu::shaders::direct_source();
        let (direct, _) = crate::gpu::shaders::validate(&src).unwrap();
        for (name, v) in [
            ("SKY_UNIFORM", crate::sky::SKY_UNIFORM),
            ("SKY_CIE_OVERCAST", crate::sky::SKY_CIE_OVERCAST),
            ("NO_LIST", NO_LIST),
            ("KIND_ROOM", KIND_ROOM),
            ("KIND_OBJECT", KIND_OBJECT),
            ("KIND_WINDOW", KIND_WINDOW),
            ("KIND_NONE", KIND_NONE),
        ] {
            assert_eq!(wgsl_u32(&direct, name), v, "{name}");
        }
        let codes: Vec<u32> = crate::sky::SkyModel::ALL
            .iter()
            .map(|m| m.gpu_code())
            .collect();
        assert_eq!(
            codes,
            [crate::sky::SKY_UNIFORM, crate::sky::SKY_CIE_OVERCAST]
        );
        for (name, index) in [
            ("FLAG_CAPACITY", 1),
            ("FLAG_BUDGET", 2),
            ("FLAG_PLANE", 3),
            ("FLAG_SURFACE", 4),
            ("FLAG_DEPTH", 5),
            ("FLAG_ESTIMATE", 6),
        ] {
            assert_eq!(wgsl_u32(&direct, name), index as u32, "{name}");
            assert!(index < FLAG_REASONS.len(), "{name} has no reason text");
        }
        assert_eq!(
            FLAG_REASONS.len(),
            7,
            "a new flag needs its WGSL constant here"
        );
        let src = crate::gpu::shaders::gbuffer_source();
        let (gbuffer, _) = crate::gpu::shaders::validate(&src).unwrap();
        assert_eq!(
            wgsl_u32(&gbuffer, "BVH_STACK") as usize,
            crate::geometry::bvh::BVH_STACK
        );
        assert_eq!(
            wgsl_u32(&gbuffer, "NO_OBJECT"),
            crate::render::gbuffer::NO_OBJECT
        );
    }
}
