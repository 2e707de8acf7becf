// Copies a canvas (the 3D view, drawn offscreen with its own depth buffer) into egui's
// render pass over the view's rectangle: one texel per pixel with textureLoad, no
// filtering, which is far cheaper on a software rasteriser than a filtered image.

@group(0) @binding(0) var canvas: texture_2d<f32>;

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

// A triangle that covers the viewport.
@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> VertexOut {
    let x = f32((i << 1u) & 2u);
    let y = f32(i & 2u);
    var out: VertexOut;
    out.clip = vec4<f32>(x * 2.0 - 1.0, 1.0 - y * 2.0, 0.0, 1.0);
    out.uv = vec2<f32>(x, y);
    return out;
}

fn texel(uv: vec2<f32>) -> vec4<f32> {
    let size = vec2<f32>(textureDimensions(canvas));
    let p = clamp(vec2<i32>(uv * size), vec2<i32>(0), vec2<i32>(size) - vec2<i32>(1));
    return textureLoad(canvas, p, 0);
}

// Non-sRGB target: the canvas is already gamma-encoded.
@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(texel(in.uv).rgb, 1.0);
}

// sRGB target: undo the canvas's gamma-2 encoding; the hardware re-encodes.
@fragment
fn fs_linear(in: VertexOut) -> @location(0) vec4<f32> {
    let c = texel(in.uv).rgb;
    return vec4<f32>(c * c, 1.0);
}
