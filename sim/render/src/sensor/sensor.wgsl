// quadsim sensor cameras: lit colour, optical-axis depth (m) and segmentation label, written
// to three targets in one pass. One camera per render pass (its uniforms at a dynamic
// offset). World frame: Z up, metres. shared.wgsl is prepended (MeshIn, facing, lit).

struct Cam {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // Unit optical axis, world frame.
    forward: vec4<f32>,
    // Unit vector towards the sun.
    light_dir: vec4<f32>,
    // Ground colour; w: ambient share of the light.
    ground_rgb: vec4<f32>,
    // Ground square: centre x, y and half side, m.
    ground: vec4<f32>,
    // x: the camera's vehicle + 1 (0: none), y: the ground's label.
    ids: vec4<u32>,
};

@group(0) @binding(0) var<uniform> cam: Cam;

struct Targets {
    @location(0) colour: vec4<f32>,
    // Distance along the optical axis, m.
    @location(1) depth_m: f32,
    @location(2) label: u32,
};

struct Surface {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    // From the surface to the eye, m.
    @location(1) to_eye: vec3<f32>,
    @location(2) rgb: vec3<f32>,
    // Linear in the world position, so perspective-correct interpolation keeps it exact.
    @location(3) depth_m: f32,
    @location(4) @interpolate(flat) label: u32,
};

// A surface point at `world` (not yet lit).
fn surface(world: vec3<f32>, normal: vec3<f32>, rgb: vec3<f32>, label: u32) -> Surface {
    var out: Surface;
    out.clip = cam.view_proj * vec4<f32>(world, 1.0);
    let rel = world - cam.eye.xyz;
    out.to_eye = -rel;
    out.depth_m = dot(rel, cam.forward.xyz);
    out.normal = normal;
    out.rgb = rgb;
    out.label = label;
    return out;
}

fn shade(in: Surface) -> Targets {
    let n = facing(in.normal, in.to_eye);
    let lambert = max(dot(n, cam.light_dir.xyz), 0.0);
    var out: Targets;
    out.colour = vec4<f32>(lit(in.rgb, lambert, cam.ground_rgb.w), 1.0);
    out.depth_m = in.depth_m;
    out.label = in.label;
    return out;
}

// ---- meshes: instanced ---------------------------------------------------------------------

@vertex
// `ids`: x the label, y the owner + 1 (0: none).
fn vs_mesh(in: MeshIn, @location(10) ids: vec2<u32>) -> Surface {
    if (ids.y != 0u && ids.y == cam.ids.x) {
        // The camera's own vehicle: every vertex at one point behind the far plane, so the
        // triangle is clipped away.
        var hidden: Surface;
        hidden.clip = vec4<f32>(0.0, 0.0, -1.0, 1.0);
        return hidden;
    }
    let model = mat4x4<f32>(in.m0, in.m1, in.m2, in.m3);
    let normal_matrix = mat3x3<f32>(in.n0.xyz, in.n1.xyz, in.n2.xyz);
    let world = (model * vec4<f32>(in.position, 1.0)).xyz;
    return surface(world, normal_matrix * in.normal, in.colour.rgb, ids.x);
}

@fragment
fn fs_mesh(in: Surface) -> Targets {
    return shade(in);
}

// ---- ground: the plane z = 0, a square under the camera -----------------------------------

@vertex
fn vs_ground(@builtin(vertex_index) i: u32) -> Surface {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
    );
    let p = cam.ground.xy + corners[i] * cam.ground.z;
    return surface(vec3<f32>(p, 0.0), vec3<f32>(0.0, 0.0, 1.0), cam.ground_rgb.rgb, cam.ids.y);
}

@fragment
fn fs_ground(in: Surface) -> Targets {
    return shade(in);
}
