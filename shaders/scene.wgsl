// The 3D view: lit solids, a checkered ground with metre lines and friction patches, planar
// shadows. One uniform block per frame; per-instance model matrix and colour.

struct Frame {
    clip_from_world: mat4x4<f32>,
    // planar projection of a point onto the ground along the light
    shadow_from_world: mat4x4<f32>,
    eye: vec4<f32>,
    light_dir: vec4<f32>,     // xyz: direction the light travels
    light_color: vec4<f32>,
    ambient: vec4<f32>,
    ground_color: vec4<f32>,
    sky_color: vec4<f32>,
    // x: number of patches, y: the ground's lighting factor (z, w unused)
    counts: vec4<f32>,
    // each: from_x, to_x, and its colour in the next array
    patch_range: array<vec4<f32>, 8>,
    patch_color: array<vec4<f32>, 8>,
};

@group(0) @binding(0) var<uniform> frame: Frame;

// Whether to encode sRGB here (a non-sRGB target, as eframe's window): fixed per pipeline, as
// a constant rather than a uniform, since a software rasteriser (llvmpipe) runs both sides of
// a uniform branch for every fragment (docs/tech-notes.md, section 2).
override ENCODE_SRGB: bool = false;

struct Instance {
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) color: vec4<f32>,
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

@vertex
fn vs_solid(@location(0) pos: vec3<f32>, @location(1) normal: vec3<f32>, inst: Instance) -> VsOut {
    let m = mat4x4<f32>(inst.m0, inst.m1, inst.m2, inst.m3);
    let world = m * vec4<f32>(pos, 1.0);
    // inverse-transpose for rotation times scale: R S^-1 n = M (n / s^2)
    let s2 = vec3<f32>(dot(inst.m0.xyz, inst.m0.xyz), dot(inst.m1.xyz, inst.m1.xyz), dot(inst.m2.xyz, inst.m2.xyz));
    let n = (m * vec4<f32>(normal / max(s2, vec3<f32>(1e-12)), 0.0)).xyz;
    var out: VsOut;
    out.clip = frame.clip_from_world * world;
    out.world = world.xyz;
    out.normal = normalize(n);
    out.color = inst.color;
    return out;
}

fn shade(base: vec3<f32>, n_in: vec3<f32>, world: vec3<f32>) -> vec3<f32> {
    var n = normalize(n_in);
    let to_eye = normalize(frame.eye.xyz - world);
    if (dot(n, to_eye) < 0.0) {
        n = -n; // the inside of a translucent cone
    }
    let l = -frame.light_dir.xyz;
    let diffuse = max(dot(n, l), 0.0);
    let h = normalize(l + to_eye);
    let spec = pow(max(dot(n, h), 0.0), 48.0) * 0.25;
    // a little sky light from above
    let hemi = 0.5 + 0.5 * n.z;
    return base * (frame.ambient.xyz * (0.7 + 0.3 * hemi) + frame.light_color.xyz * diffuse) + vec3<f32>(spec) * frame.light_color.xyz;
}

// Linear to the target's encoding: the hardware does it for an sRGB target.
fn out_color(c: vec3<f32>, a: f32) -> vec4<f32> {
    if (ENCODE_SRGB) {
        let lo = c * 12.92;
        let hi = 1.055 * pow(max(c, vec3<f32>(0.0)), vec3<f32>(1.0 / 2.4)) - 0.055;
        return vec4<f32>(select(hi, lo, c <= vec3<f32>(0.0031308)), a);
    }
    return vec4<f32>(c, a);
}

@fragment
fn fs_solid(in: VsOut) -> @location(0) vec4<f32> {
    return out_color(shade(in.color.rgb, in.normal, in.world), in.color.a);
}

// Shadows: the solid squashed onto the ground along the light, drawn dark and blended.
@vertex
fn vs_shadow(@location(0) pos: vec3<f32>, @location(1) normal: vec3<f32>, inst: Instance) -> VsOut {
    let m = mat4x4<f32>(inst.m0, inst.m1, inst.m2, inst.m3);
    let world = m * vec4<f32>(pos, 1.0);
    let flat = frame.shadow_from_world * world;
    var out: VsOut;
    out.clip = frame.clip_from_world * flat;
    out.world = flat.xyz / flat.w;
    out.normal = vec3<f32>(0.0, 0.0, 1.0);
    out.color = vec4<f32>(0.0, 0.0, 0.0, 0.28);
    return out;
}

@fragment
fn fs_shadow(in: VsOut) -> @location(0) vec4<f32> {
    return out_color(in.color.rgb, in.color.a);
}

// Ground: a large quad around the camera's target, checkered by the metre, a line every metre,
// friction patches tinted, fading into the sky with distance.
@vertex
fn vs_ground(@location(0) pos: vec3<f32>, @location(1) normal: vec3<f32>, inst: Instance) -> VsOut {
    let m = mat4x4<f32>(inst.m0, inst.m1, inst.m2, inst.m3);
    let world = m * vec4<f32>(pos, 1.0);
    var out: VsOut;
    out.clip = frame.clip_from_world * world;
    out.world = world.xyz;
    out.normal = vec3<f32>(0.0, 0.0, 1.0);
    out.color = frame.ground_color;
    return out;
}

@fragment
fn fs_ground(in: VsOut) -> @location(0) vec4<f32> {
    var base = frame.ground_color.rgb;
    let n = i32(frame.counts.x);
    for (var i = 0; i < n; i = i + 1) {
        if (in.world.x >= frame.patch_range[i].x && in.world.x <= frame.patch_range[i].y) {
            base = frame.patch_color[i].rgb;
        }
    }
    let cell = floor(in.world.xy);
    if (((i32(cell.x) + i32(cell.y)) & 1) == 1) {
        base = base * 0.86;
    }
    // metre lines about 1.5 pixels wide at any distance (screen-space derivative)
    let d = abs(fract(in.world.xy + 0.5) - 0.5) / fwidth(in.world.xy);
    let line = 1.0 - clamp(min(d.x, d.y) - 0.5, 0.0, 1.0);
    base = mix(base, base * 0.45, line);
    // the ground is flat: its lighting is one number, counts.y, computed on the CPU
    let lit = base * frame.counts.y;
    let fog = clamp((length(in.world - frame.eye.xyz) - 12.0) / 30.0, 0.0, 1.0);
    return out_color(mix(lit, frame.sky_color.rgb, fog), 1.0);
}

// The sky, for a pass not cleared to it (the window's): one triangle covering the view at the
// far plane; the depth test leaves it only where nothing opaque was drawn.
struct SkyOut {
    @builtin(position) clip: vec4<f32>,
};

@vertex
fn vs_sky(@builtin(vertex_index) i: u32) -> SkyOut {
    // (-1, -1), (3, -1), (-1, 3): the view's square and more
    let x = f32(i32(i & 1u) * 4 - 1);
    let y = f32(i32(i >> 1u) * 4 - 1);
    var out: SkyOut;
    out.clip = vec4<f32>(x, y, 1.0, 1.0);
    return out;
}

@fragment
fn fs_sky(in: SkyOut) -> @location(0) vec4<f32> {
    return out_color(frame.sky_color.rgb, 1.0);
}
