// Primary visibility: one camera ray per pixel against the room (convex, seen from inside)
// and the interior objects (through a BVH over their boxes); writes the direct kernel's
// samples and what each pixel shows.
// Each function mirrors the Rust function of the same name in src/render/gbuffer.rs.
// Prepended at load time: common.wgsl.

// A node of the interior objects' BVH (gpu::pack::GpuBvhNode), depth first: a leaf
// (count > 0) holds bvh_items[first .. first + count]; an inner node's children are the
// next node and node `first`. Boxes are grown by gpu::pack::GPU_BOX_MARGIN.
struct BvhNode {
    lo: vec3<f32>,
    first: u32,
    hi: vec3<f32>,
    count: u32,
}

// The nearest object a ray meets before the room face (solid = NO_OBJECT: none).
struct ObjectHit {
    t: f32,
    solid: u32,
    face: u32,
}

@group(0) @binding(0) var<uniform> camera: Camera;
@group(0) @binding(1) var<storage, read> room_planes: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> windows: array<Window>;
@group(0) @binding(3) var<storage, read> window_uv: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> solids: array<Solid>;
@group(0) @binding(5) var<storage, read> planes: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> edges: array<Edge>;
@group(0) @binding(7) var<storage, read_write> samples: array<Sample>;
@group(0) @binding(8) var<storage, read_write> pixels: array<PixelInfo>;
@group(0) @binding(9) var<storage, read> bvh_nodes: array<BvhNode>;
@group(0) @binding(10) var<storage, read> bvh_items: array<u32>;

const FAR: f32 = 3.0e38;
const NO_OBJECT: u32 = 0xffffffffu;
// The walk's fixed stack (geometry::bvh::BVH_STACK): it never holds more than the
// tree's depth, at most 32.
const BVH_STACK: u32 = 32u;

// The unit direction of the ray through the centre of pixel (x, y).
fn primary_ray(x: u32, y: u32) -> vec3<f32> {
    let ndc_x = (2.0 * (f32(x) + 0.5) / f32(camera.width) - 1.0) * camera.forward.w * camera.right.w;
    let ndc_y = (1.0 - 2.0 * (f32(y) + 0.5) / f32(camera.height)) * camera.forward.w;
    return normalize(camera.forward.xyz + camera.right.xyz * ndc_x + camera.up.xyz * ndc_y);
}

// Where the ray from inside the room leaves it: (t, face) with face in the x of a vec2.
fn room_exit(o: vec3<f32>, d: vec3<f32>) -> vec2<f32> {
    var t_best = FAR;
    var face = 0u;
    for (var f = 0u; f < camera.room_plane_count; f++) {
        let pl = room_planes[f];
        let denom = dot(pl.xyz, d);
        if (denom > 0.0) {
            let t = (pl.w - dot(pl.xyz, o)) / denom;
            if (t < t_best) { t_best = t; face = f; }
        }
    }
    return vec2<f32>(t_best, f32(face));
}

// Entry of the ray into solid si: (t, face index within the solid); t = FAR on a miss.
fn ray_enter(si: u32, o: vec3<f32>, d: vec3<f32>) -> vec2<f32> {
    let s = solids[si];
    if (s.flat == 1u) {
        let pl = planes[s.first_plane];
        let denom = dot(pl.xyz, d);
        if (denom == 0.0) { return vec2<f32>(FAR, 0.0); }
        let t = (pl.w - dot(pl.xyz, o)) / denom;
        if (t <= 0.0) { return vec2<f32>(FAR, 0.0); }
        let x = o + d * t;
        for (var k = 0u; k < s.edge_count; k++) {
            let e = edges[s.first_edge + k];
            if (dot(cross(e.b.xyz - e.a.xyz, x - e.a.xyz), pl.xyz) < 0.0) { return vec2<f32>(FAR, 0.0); }
        }
        var face = 0.0;
        if (denom > 0.0) { face = 1.0; }
        return vec2<f32>(t, face);
    }
    var t_in = 0.0;
    var t_out = FAR;
    var face = 0u;
    for (var f = 0u; f < s.plane_count; f++) {
        let pl = planes[s.first_plane + f];
        let denom = dot(pl.xyz, d);
        let dist = pl.w - dot(pl.xyz, o);
        if (denom < 0.0) {
            let t = dist / denom;
            if (t > t_in) { t_in = t; face = f; }
        } else if (denom > 0.0) {
            t_out = min(t_out, dist / denom);
        } else if (dist < 0.0) {
            return vec2<f32>(FAR, 0.0);
        }
    }
    if (t_in > 0.0 && t_in <= t_out) { return vec2<f32>(t_in, f32(face)); }
    return vec2<f32>(FAR, 0.0);
}

// Where the ray o + t d enters the box lo..hi within [0, t_max], or -1. inv_d is 1 / d
// with components of magnitude below 1e-20 replaced by 1e-20 (no 0 * inf; such a ray
// stays far inside the boxes' margin of the one tested).
fn box_entry(lo: vec3<f32>, hi: vec3<f32>, o: vec3<f32>, inv_d: vec3<f32>, t_max: f32) -> f32 {
    let t1 = (lo - o) * inv_d;
    let t2 = (hi - o) * inv_d;
    let tn = min(t1, t2);
    let tf = max(t1, t2);
    let near = max(max(max(tn.x, tn.y), tn.z), 0.0);
    let far = min(min(tf.x, tf.y), tf.z);
    if (near <= far && near <= t_max) { return near; }
    return -1.0;
}

// The nearest interior object along the ray before t_room (the room face's distance),
// walking the BVH nearer child first. A subtree is skipped only when the ray enters its
// box strictly beyond the nearest hit so far; a hit wins when nearer, or as near with a
// lower index than another object: the loop over every object in index order, exactly.
fn nearest_object(o: vec3<f32>, d: vec3<f32>, t_room: f32) -> ObjectHit {
    var best = ObjectHit(t_room, NO_OBJECT, 0u);
    if (camera.interior_count == 0u) { return best; }
    let tiny = vec3<f32>(1e-20);
    let inv_d = 1.0 / select(d, tiny, abs(d) < tiny);
    let root = bvh_nodes[0];
    let t_root = box_entry(root.lo, root.hi, o, inv_d, best.t);
    if (t_root < 0.0) { return best; }
    var stack_node: array<u32, BVH_STACK>;
    var stack_t: array<f32, BVH_STACK>;
    stack_node[0] = 0u;
    stack_t[0] = t_root;
    var sp = 1u;
    while (sp > 0u) {
        sp -= 1u;
        let n = stack_node[sp];
        if (stack_t[sp] > best.t) { continue; }
        let node = bvh_nodes[n];
        if (node.count > 0u) {
            for (var k = node.first; k < node.first + node.count; k++) {
                let si = bvh_items[k];
                let hit = ray_enter(si, o, d);
                if (hit.x < best.t || (hit.x == best.t && best.solid != NO_OBJECT && si < best.solid)) {
                    best = ObjectHit(hit.x, si, u32(hit.y));
                }
            }
            continue;
        }
        let a = n + 1u;
        let b = node.first;
        let na = bvh_nodes[a];
        let nb = bvh_nodes[b];
        let ta = box_entry(na.lo, na.hi, o, inv_d, best.t);
        let tb = box_entry(nb.lo, nb.hi, o, inv_d, best.t);
        // Push the farther first so that the nearer is walked first (-1: missed).
        var first_node = b;
        var first_t = tb;
        var second_node = a;
        var second_t = ta;
        if (ta >= 0.0 && (tb < 0.0 || tb < ta)) {
            first_node = a;
            first_t = ta;
            second_node = b;
            second_t = tb;
        }
        if (first_t >= 0.0 && sp < BVH_STACK) { stack_node[sp] = first_node; stack_t[sp] = first_t; sp += 1u; }
        if (second_t >= 0.0 && sp < BVH_STACK) { stack_node[sp] = second_node; stack_t[sp] = second_t; sp += 1u; }
    }
    return best;
}

// The window (index) containing room-boundary point x, or -1.
fn window_at(x: vec3<f32>) -> i32 {
    let tol = 1e-4;
    for (var wi = 0u; wi < camera.window_count; wi++) {
        let w = windows[wi];
        let rel = x - w.origin.xyz;
        if (abs(dot(rel, w.normal.xyz)) > tol) { continue; }
        let q = vec2<f32>(dot(rel, w.e1.xyz), dot(rel, w.e2.xyz));
        var inside = true;
        for (var k = 0u; k < w.vertex_count; k++) {
            let a = window_uv[w.first_vertex + k];
            let b = window_uv[w.first_vertex + (k + 1u) % w.vertex_count];
            let e = b - a;
            let r = q - a;
            if (e.x * r.y - e.y * r.x < 0.0) { inside = false; break; }
        }
        if (inside) { return i32(wi); }
    }
    return -1;
}

// The luminance seen along a ray leaving the room at x through window wi.
fn outside_luminance(wi: u32, x: vec3<f32>, d: vec3<f32>) -> f32 {
    var t_best = FAR;
    var lum = 0.0;
    let w = windows[wi];
    for (var si = camera.interior_count; si < camera.solid_count; si++) {
        // The facade of a window's own notch wall is not seen through it, and none through a
        // window in a hull face (DirectScene::hides).
        if (w.notch_wall == 0xffffffffu && (solids[si].unseen_by & FACADE_BIT) != 0u) { continue; }
        if (w.notch_wall != 0xffffffffu && ((solids[si].unseen_by >> w.notch_wall) & 1u) != 0u) { continue; }
        let hit = ray_enter(si, x, d);
        if (hit.x < t_best) { t_best = hit.x; lum = solid_luminance(si, x); }
    }
    if (t_best == FAR) {
        if (d.z < 0.0) {
            lum = camera.ground_luminance;
        } else {
            lum = camera.sky_luminance * sky_relative_luminance(camera.sky_model, d);
        }
    }
    return lum * windows[wi].origin.w;
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= camera.width || gid.y >= camera.band_rows) { return; }
    // Band-local index: large images are rendered in bands of rows.
    let idx = gid.y * camera.width + gid.x;
    let o = camera.eye.xyz;
    let d = primary_ray(gid.x, gid.y + camera.row_offset);
    let exit = room_exit(o, d);
    var t = exit.x;
    var kind = KIND_ROOM;
    var face = u32(exit.y);
    var normal = -room_planes[face].xyz;
    let obj = nearest_object(o, d, t);
    if (obj.solid != NO_OBJECT) {
        t = obj.t;
        kind = KIND_OBJECT;
        face = solids[obj.solid].face_base + obj.face;
        normal = planes[solids[obj.solid].first_plane + obj.face].xyz;
    }
    var info = PixelInfo(KIND_NONE, 0u, 0.0, t);
    var sample = Sample(vec4<f32>(0.0), vec4<f32>(0.0, 0.0, 1.0, 0.0), NO_LIST, 1u, 0u, 0u);
    if (t < FAR) {
        let x = o + d * t;
        info.kind = kind;
        info.face = face;
        // A window lies in a room face, or (in a non-convex room) in a notch block's face.
        var in_wall = kind == KIND_ROOM;
        if (kind == KIND_OBJECT) { in_wall = (solids[obj.solid].unseen_by & NOTCH_BLOCK_BIT) != 0u; }
        if (in_wall) {
            let wi = window_at(x);
            if (wi >= 0) {
                info.kind = KIND_WINDOW;
                info.luminance = outside_luminance(u32(wi), x, d);
            }
        }
        if (info.kind != KIND_WINDOW) {
            sample = Sample(vec4<f32>(x, 0.0), vec4<f32>(normal, 0.0), face * camera.window_count, 0u, 0u, 0u);
        }
    }
    samples[idx] = sample;
    pixels[idx] = info;
}

// ---------------------------------------------------------------------------------------
// Monte Carlo estimate of the same direct illuminance, for `skylight bench`: cosine-
// weighted rays from each sample point, E = pi * mean(L of what the ray meets first)
// (interior objects black, walls black, through a window: outside_luminance). Mirrored by
// `montecarlo` in src/montecarlo.rs. One invocation traces MC_CHUNK rays of one point and
// writes their sum of L to pixels[invocation].luminance; chunks stay short because
// llvmpipe stops a SIMD group's loops after 65535 iterations in all.

const MC_CHUNK: u32 = 32u;

// PCG hash (O'Neill), one u32 from one u32.
fn pcg_hash(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// A uniform number in [0, 1) from a counter.
fn uniform01(v: u32) -> f32 {
    return f32(pcg_hash(v) >> 8u) / 16777216.0;
}

// The luminance a ray from o in direction d meets first.
fn trace_luminance(o: vec3<f32>, d: vec3<f32>) -> f32 {
    let exit = room_exit(o, d);
    // The nearest interior object before the room's exit: black, unless it is a notch
    // block and the ray meets it in a window (in a notch wall).
    var t = exit.x;
    var in_wall = true;
    for (var si = 0u; si < camera.interior_count; si++) {
        let te = ray_enter(si, o, d).x;
        if (te < t) { t = te; in_wall = (solids[si].unseen_by & NOTCH_BLOCK_BIT) != 0u; }
    }
    if (!in_wall || t >= FAR) { return 0.0; }
    let x = o + d * t;
    let wi = window_at(x);
    if (wi < 0) { return 0.0; }
    return outside_luminance(u32(wi), x, d);
}

@compute @workgroup_size(64)
fn montecarlo(@builtin(global_invocation_id) gid: vec3<u32>) {
    let inv = gid.x + camera.mc_first;
    if (inv >= camera.mc_points * camera.mc_chunks) { return; }
    let point = inv / camera.mc_chunks;
    let chunk = inv % camera.mc_chunks;
    let s = samples[point];
    let n = normalize(s.n.xyz);
    // An orthonormal frame around n (Frisvad's construction, branch-free enough).
    var t = vec3<f32>(1.0, 0.0, 0.0);
    if (abs(n.x) > 0.9) { t = vec3<f32>(0.0, 1.0, 0.0); }
    let b1 = normalize(cross(n, t));
    let b2 = cross(n, b1);
    var sum = 0.0;
    for (var k = 0u; k < MC_CHUNK; k++) {
        let ray = chunk * MC_CHUNK + k;
        let key = camera.mc_seed ^ pcg_hash(point * 9781u + pcg_hash(ray));
        let u1 = uniform01(key);
        let u2 = uniform01(key ^ 0x9e3779b9u);
        let r = sqrt(u1);
        let phi = 6.28318530718 * u2;
        let d = normalize(b1 * (r * cos(phi)) + b2 * (r * sin(phi)) + n * sqrt(max(0.0, 1.0 - u1)));
        sum += trace_luminance(s.p.xyz, d);
    }
    pixels[inv] = PixelInfo(0u, 0u, sum, 0.0);
}
