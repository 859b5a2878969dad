// The preview window's blit: one fullscreen triangle that samples the composed frame
// (tone-mapped image + overlays, already sRGB-encoded bytes) into the window's surface.
// Stand-alone: common.wgsl is not prepended.

@group(0) @binding(0) var frame_tex: texture_2d<f32>;
@group(0) @binding(1) var frame_sampler: sampler;

struct VsOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

// Vertices 0, 1, 2 → uv (0, 0), (2, 0), (0, 2): a triangle covering the whole viewport,
// uv (0, 0) at the top-left corner and (1, 1) at the bottom-right.
@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> VsOut {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var out: VsOut;
    out.pos = vec4<f32>(uv.x * 2.0 - 1.0, 1.0 - uv.y * 2.0, 0.0, 1.0);
    out.uv = uv;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    return vec4<f32>(textureSample(frame_tex, frame_sampler, in.uv).rgb, 1.0);
}
