// Lit triangles: the robot, the cut tets, the wall, the box, the target and its region.
// Two-sided Blinn-Phong with a head light, so a surface seen from inside (the stomach) is
// lit too. Output is gamma-encoded because the target is Rgba8Unorm (egui's convention);
// gamma 2 (a square root) stands in for sRGB's 2.2, and the specular power is 32 by
// repeated squaring: both keep a software rasteriser (llvmpipe) fast.

struct Globals {
    view_proj: mat4x4<f32>,
    // Camera position (mm), w unused.
    eye: vec4<f32>,
    // Direction towards the key light (unit), w: ambient share.
    light: vec4<f32>,
    // x: 1 for the endoscope's lamp at the eye instead of the key light; y: the distance
    // (mm) at which the lamp's light has fallen to half.
    lamp: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = globals.view_proj * vec4<f32>(v.position, 1.0);
    out.world = v.position;
    out.normal = v.normal;
    out.color = v.color;
    return out;
}

// Shaded colour in linear space.
fn shade(in: VertexOut) -> vec3<f32> {
    let to_eye = normalize(globals.eye.xyz - in.world);
    var n = in.normal;
    let len = length(n);
    if (len < 1e-6) {
        n = to_eye;
    } else {
        n = n / len;
    }
    // Two-sided: light the side the camera sees.
    if (dot(n, to_eye) < 0.0) {
        n = -n;
    }
    if (globals.lamp.x > 0.5) {
        return lamp_shade(in.color.rgb, n, to_eye, length(globals.eye.xyz - in.world));
    }
    let l = normalize(globals.light.xyz);
    let ambient = globals.light.w;
    let diffuse = max(dot(n, l), 0.0) * 0.55 + max(dot(n, to_eye), 0.0) * 0.35;
    let h = normalize(l + to_eye);
    var s = max(dot(n, h), 0.0);
    s = s * s;
    s = s * s;
    s = s * s;
    s = s * s;
    s = s * s;
    let specular = s * 0.25;
    return clamp(in.color.rgb * (ambient + diffuse) + vec3<f32>(specular), vec3<f32>(0.0), vec3<f32>(1.0));
}

// The endoscope's picture: one lamp at the eye (the tip), falling off with the square of
// the distance beyond `lamp.y`, a faint ambient, and the lamp's highlight.
fn lamp_shade(color: vec3<f32>, n: vec3<f32>, to_eye: vec3<f32>, dist_mm: f32) -> vec3<f32> {
    let r = dist_mm / globals.lamp.y;
    let falloff = 1.0 / (1.0 + r * r);
    let facing = max(dot(n, to_eye), 0.0);
    var s = facing;
    s = s * s;
    s = s * s;
    s = s * s;
    s = s * s;
    s = s * s;
    let lit = color * (0.03 + 1.2 * facing * falloff) + vec3<f32>(0.3 * s * falloff);
    return clamp(lit, vec3<f32>(0.0), vec3<f32>(1.0));
}

// For a non-sRGB target (Rgba8Unorm, Bgra8Unorm): gamma-encode here.
@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(sqrt(shade(in)), in.color.a);
}

// For an sRGB target: the hardware encodes.
@fragment
fn fs_linear(in: VertexOut) -> @location(0) vec4<f32> {
    return vec4<f32>(shade(in), in.color.a);
}
