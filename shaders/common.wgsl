// Shared structs and bindings of the skylight kernels.
// Keep in sync with src/gpu/pack.rs (the #[repr(C)] Pod mirrors; a test checks the layouts
// against naga's reflection). All positions are relative to the scene origin and in units
// of the scene's scale (a power of two near the room's diameter), so that f32 neither
// overflows nor loses its tolerances whatever the scene's units.

// A window: (u, v) frame on its plane, vertices in `window_uv`.
struct Window {
    origin: vec4<f32>,      // xyz: frame origin; w: transmittance
    e1: vec4<f32>,          // xyz: first in-plane axis
    e2: vec4<f32>,          // xyz: second in-plane axis, e1 x e2 = normal
    normal: vec4<f32>,      // xyz: unit normal into the room
    first_vertex: u32,
    vertex_count: u32,
    notch_wall: u32,        // a window in a notch wall: the wall's index (see Solid.unseen_by); else 0xffffffff
    _pad1: u32,
}

// A convex solid: ranges of planes and edges.
struct Solid {
    inner: vec4<f32>,       // xyz: a point inside; w: luminance
    bbox_min: vec4<f32>,    // xyz: lower corner of the bounds
    bbox_max: vec4<f32>,    // xyz: upper corner of the bounds
    first_plane: u32,
    plane_count: u32,
    first_edge: u32,
    edge_count: u32,
    flat: u32,              // 1 for a two-sided polygon
    face_base: u32,         // receiving-face id of its first face (interior objects)
    luminance_back: f32,    // flat polygon: luminance of the side its second plane faces
    unseen_by: u32,         // bit k: hides no window of the k-th windowed notch wall; FACADE_BIT: the room's facade; NOTCH_BLOCK_BIT: a notch block
}

// The bit of Solid.unseen_by that marks a block filling a non-convex room's notch
// (gpu::pack::NOTCH_BLOCK_BIT).
const NOTCH_BLOCK_BIT: u32 = 0x80000000u;

// The bit of Solid.unseen_by that marks the room's own facade, met only through windows
// in notch walls (direct::FACADE_BIT).
const FACADE_BIT: u32 = 0x40000000u;

// The luminance solid si shows to the point p: for a flat polygon, that of the side of
// its plane p is on (a ray from p meets only that side); otherwise inner.w. Mirrors
// DirectScene::luminance_seen.
fn solid_luminance(si: u32, p: vec3<f32>) -> f32 {
    let s = solids[si];
    if (s.flat == 1u) {
        let pl = planes[s.first_plane];
        if (dot(pl.xyz, p) - pl.w < 0.0) { return s.luminance_back; }
    }
    return s.inner.w;
}

// An edge with the planes of its two faces (indices relative to the solid's first plane).
struct Edge {
    a: vec4<f32>,           // xyz: first endpoint
    b: vec4<f32>,           // xyz: second endpoint
    face_left: u32,
    face_right: u32,
    _pad0: u32,
    _pad1: u32,
}

// A sample point: position, receiving normal, and which occluder lists apply.
struct Sample {
    p: vec4<f32>,           // xyz: position
    n: vec4<f32>,           // xyz: unit normal
    list_base: u32,         // index of this sample's first List (one per window); NO_LIST = all
    skip: u32,              // 1: no evaluation (background pixel)
    _pad0: u32,
    _pad1: u32,
}

// Occluder and exterior lists of one (receiving face, window) pair, as ranges in `list_items`.
struct List {
    occ_first: u32,
    occ_count: u32,
    ext_first: u32,
    ext_count: u32,
    unlit: u32,             // 1: the face cannot see this window (E = 0 from it)
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// Per-dispatch constants.
struct Params {
    sample_count: u32,
    window_count: u32,
    interior_count: u32,
    solid_count: u32,
    sky_luminance: f32,
    ground_luminance: f32,
    scale: f32,             // length scale for tolerances (room diameter)
    sample_offset: u32,     // first sample of this dispatch (tiling)
    sky_model: u32,         // SKY_UNIFORM or SKY_CIE_OVERCAST
    work_budget: u32,       // loop iterations a sample may spend before it is flagged
    horizontal_illuminance: f32, // E_h of the sky (lux): the accuracy contract's scale
    max_exterior_luminance: f32, // the largest luminance of the exterior objects (0: none)
}

const NO_LIST: u32 = 0xffffffffu;

// Sky models: the codes of SkyModel::gpu_code in src/sky.rs (a unit test of gpu::pack
// compares them).
const SKY_UNIFORM: u32 = 0u;
const SKY_CIE_OVERCAST: u32 = 1u;

// Luminance toward the unit direction d (d.z >= 0) relative to the sky's reference
// luminance: the twin of SkyModel::relative_luminance, the one place in WGSL where the
// distribution is written. An unknown code counts as uniform (the Rust side cannot make
// one).
fn sky_relative_luminance(model: u32, d: vec3<f32>) -> f32 {
    if (model == SKY_CIE_OVERCAST) { return (1.0 + 2.0 * d.z) / 3.0; }
    return 1.0;
}

// The camera and what primary visibility needs besides the scene buffers.
struct Camera {
    eye: vec4<f32>,         // xyz: eye (room-local)
    forward: vec4<f32>,     // xyz: unit view direction; w: tan(fov/2)
    right: vec4<f32>,       // xyz: unit right; w: aspect (width / height)
    up: vec4<f32>,          // xyz: unit up
    width: u32,
    height: u32,
    room_plane_count: u32,
    window_count: u32,
    interior_count: u32,
    solid_count: u32,
    sky_luminance: f32,
    ground_luminance: f32,
    sky_model: u32,         // SKY_UNIFORM or SKY_CIE_OVERCAST
    has_ground: u32,
    row_offset: u32,        // first image row of this band (large images are tiled)
    band_rows: u32,         // rows in this band
    mc_points: u32,         // montecarlo entry: sample points in `samples`
    mc_chunks: u32,         // montecarlo entry: ray chunks per point (MC_CHUNK rays each)
    mc_seed: u32,           // montecarlo entry: random seed
    mc_first: u32,          // montecarlo entry: first invocation of this dispatch (tiling)
}

// What a pixel shows.
struct PixelInfo {
    kind: u32,              // 0 room face, 1 interior object face, 2 through a window, 3 nothing
    face: u32,              // receiving-face id (kinds 0, 1)
    luminance: f32,         // kind 2: the luminance seen through the window (x transmittance)
    depth: f32,             // distance from the eye
}

const KIND_ROOM: u32 = 0u;
const KIND_OBJECT: u32 = 1u;
const KIND_WINDOW: u32 = 2u;
const KIND_NONE: u32 = 3u;
