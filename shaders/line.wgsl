// Unlit lines: tendons, tet edges, the tip trail, contact forces, outlines. Colours are
// given in linear space and gamma-encoded here (gamma 2), like the lit meshes.

struct Globals {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    light: vec4<f32>,
    lamp: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = globals.view_proj * vec4<f32>(v.position, 1.0);
    out.color = v.color;
    return out;
}

// For a non-sRGB target: gamma-encode here.
@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let gamma = sqrt(clamp(in.color.rgb, vec3<f32>(0.0), vec3<f32>(1.0)));
    return vec4<f32>(gamma, in.color.a);
}

// For an sRGB target: the hardware encodes.
@fragment
fn fs_linear(in: VertexOut) -> @location(0) vec4<f32> {
    return in.color;
}
