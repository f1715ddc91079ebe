// quadsim offscreen renderer: sky, ground grid, lit meshes with sun shadows (a shadow map),
// screen-space lines.
// World frame: Z up, metres. Colours are display values (no sRGB conversion).
// shared.wgsl is prepended (MeshIn, facing, lit).

struct Frame {
    view_proj: mat4x4<f32>,
    inv_view_proj: mat4x4<f32>,
    // World to the sun's clip space (orthographic), for the shadow map.
    light_view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // Unit vector towards the light.
    light_dir: vec4<f32>,
    sky: vec4<f32>,
    // x: half extent of the ground (m), y: ambient term.
    params: vec4<f32>,
    // x: shadow-map texel (uv units), y: normal offset of the lookup (m), z: depth bias.
    shadow: vec4<f32>,
    // Where shadow casters are in the sun's clip x, y: (min x, min y, max x, max y); empty
    // (min > max) without casters. Nothing outside is shadowed.
    shadow_rect: vec4<f32>,
    // The ground under `shadow_rect` (where shadows can fall), a parallelogram at z = 0.
    shadow_quad: array<vec4<f32>, 4>,
};

@group(0) @binding(0) var<uniform> frame: Frame;
// The shadow map, bound in the scene pass only (the shadow pass writes it).
@group(1) @binding(0) var shadow_map: texture_depth_2d;
@group(1) @binding(1) var shadow_sampler: sampler_comparison;

// Share of the sunlight reaching `world` (1 lit, 0 in shadow); `n` is the unit normal of the
// surface on its lit side. One bilinear comparison tap (the sampler's 2x2 texel footprint):
// four taps would soften the edge by another texel at four times the cost, which a software
// rasteriser pays in every shadowed fragment. Fades to lit towards the border of the map and
// outside it.
fn sun_visibility(world: vec3<f32>, n: vec3<f32>) -> f32 {
    let p = frame.light_view_proj * vec4<f32>(world + n * frame.shadow.y, 1.0);
    let r = frame.shadow_rect;
    let edge = max(abs(p.x), abs(p.y));
    if (p.x < r.x || p.y < r.y || p.x > r.z || p.y > r.w || edge >= 1.0 || p.z <= 0.0
        || p.z >= 1.0) {
        return 1.0;
    }
    let uv = vec2<f32>(p.x * 0.5 + 0.5, 0.5 - p.y * 0.5);
    let depth = p.z - frame.shadow.z;
    let lit = textureSampleCompareLevel(shadow_map, shadow_sampler, uv, depth);
    return mix(lit, 1.0, smoothstep(0.85, 1.0, edge));
}

// ---- shadow pass: depth of the opaque meshes seen from the sun ------------------------------

@vertex
fn vs_shadow(
    @location(0) position: vec3<f32>,
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
) -> @builtin(position) vec4<f32> {
    let model = mat4x4<f32>(m0, m1, m2, m3);
    return frame.light_view_proj * (model * vec4<f32>(position, 1.0));
}

fn horizon_colour() -> vec3<f32> {
    return mix(frame.sky.rgb, vec3<f32>(1.0, 1.0, 1.0), 0.55);
}

// ---- sky: a full-screen triangle, drawn where nothing else is ------------------------------

struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    // World direction of the view ray, not normalised. It is linear in the image position (the
    // unprojection of a perspective camera divides by a w that depends on depth only), so
    // interpolating it across the triangle is exact.
    @location(0) dir: vec3<f32>,
};

@vertex
fn vs_sky(@builtin(vertex_index) i: u32) -> SkyOut {
    let xy = vec2<f32>(f32((i << 1u) & 2u) * 2.0 - 1.0, f32(i & 2u) * 2.0 - 1.0);
    let far = frame.inv_view_proj * vec4<f32>(xy, 1.0, 1.0);
    let near = frame.inv_view_proj * vec4<f32>(xy, 0.0, 1.0);
    var out: SkyOut;
    // At the far plane (depth 1): it passes the depth test only where nothing was drawn.
    out.clip = vec4<f32>(xy, 1.0, 1.0);
    out.dir = far.xyz / far.w - near.xyz / near.w;
    return out;
}

@fragment
fn fs_sky(in: SkyOut) -> @location(0) vec4<f32> {
    let dir = normalize(in.dir);
    let up = smoothstep(0.0, 0.45, dir.z);
    let down = smoothstep(0.0, -0.3, dir.z);
    var c = mix(horizon_colour(), frame.sky.rgb, up);
    c = mix(c, horizon_colour() * 0.8, down);
    return vec4<f32>(c, 1.0);
}

// ---- ground: a square at z = 0 with a 1 m grid ----------------------------------------------

struct GroundOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec2<f32>,
};

@vertex
fn vs_ground(@builtin(vertex_index) i: u32) -> GroundOut {
    let h = frame.params.x;
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
    );
    let p = corners[i] * h;
    var out: GroundOut;
    out.clip = frame.view_proj * vec4<f32>(p, 0.0, 1.0);
    out.world = p;
    return out;
}

fn grid_line(p: vec2<f32>, spacing: f32) -> f32 {
    let q = p / spacing;
    let w = max(fwidth(q), vec2<f32>(1e-6, 1e-6));
    let d = abs(fract(q - 0.5) - 0.5) / w;
    return 1.0 - min(min(d.x, d.y), 1.0);
}

// The sunlit ground colour at `p`; `light` scales it (1 in the sun).
fn ground_colour(p: vec2<f32>, light: f32) -> vec4<f32> {
    let base = vec3<f32>(0.42, 0.46, 0.40);
    let minor = grid_line(p, 1.0);
    let major = grid_line(p, 10.0);
    var c = mix(base, vec3<f32>(0.30, 0.33, 0.29), minor * 0.8);
    c = mix(c, vec3<f32>(0.18, 0.20, 0.17), major) * light;
    // Fade into the horizon colour towards the edge of the ground.
    let r = length(p) / frame.params.x;
    c = mix(c, horizon_colour() * 0.8, smoothstep(0.6, 1.0, r));
    return vec4<f32>(c, 1.0);
}

// The whole ground, in the sun: no shadow lookup here, because on a software rasteriser a
// lookup costs every fragment even when a branch skips it.
@fragment
fn fs_ground(in: GroundOut) -> @location(0) vec4<f32> {
    return ground_colour(in.world, 1.0);
}

// ---- ground shadows: the ground again, only where shadows can fall --------------------------

@vertex
fn vs_ground_shadow(@builtin(vertex_index) i: u32) -> GroundOut {
    var corners = array<u32, 6>(0u, 1u, 2u, 0u, 2u, 3u);
    let p = frame.shadow_quad[corners[i]].xy;
    var out: GroundOut;
    out.clip = frame.view_proj * vec4<f32>(p, 0.0, 1.0);
    out.world = p;
    return out;
}

// Drawn before the plain ground, which then fails the depth test here (the pipeline's depth
// bias pulls this draw towards the camera); the discard keeps it inside the ground square.
@fragment
fn fs_ground_shadow(in: GroundOut) -> @location(0) vec4<f32> {
    let h = frame.params.x;
    if (abs(in.world.x) > h || abs(in.world.y) > h) {
        discard;
    }
    // The ground colour is its sunlit look; in shadow only the ambient share remains.
    let ambient = frame.params.y;
    let lambert = max(frame.light_dir.z, 0.0);
    let vis = sun_visibility(vec3<f32>(in.world, 0.0), vec3<f32>(0.0, 0.0, 1.0));
    let light = (ambient + (1.0 - ambient) * lambert * vis) / (ambient + (1.0 - ambient) * lambert);
    return ground_colour(in.world, light);
}

// ---- meshes: instanced, Lambert (shadowed) + ambient --------------------------------------

struct MeshOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) world: vec3<f32>,
    @location(2) colour: vec4<f32>,
};

@vertex
fn vs_mesh(in: MeshIn) -> MeshOut {
    let model = mat4x4<f32>(in.m0, in.m1, in.m2, in.m3);
    let normal_matrix = mat3x3<f32>(in.n0.xyz, in.n1.xyz, in.n2.xyz);
    let world = model * vec4<f32>(in.position, 1.0);
    var out: MeshOut;
    out.clip = frame.view_proj * world;
    out.world = world.xyz;
    out.normal = normal_matrix * in.normal;
    out.colour = in.colour;
    return out;
}

// The lit colour of a mesh fragment; `shadowed` looks the sun up in the shadow map.
fn mesh_colour(in: MeshOut, shadowed: bool) -> vec4<f32> {
    // Two-sided lighting: light the side that faces the camera.
    let n = facing(in.normal, frame.eye.xyz - in.world);
    var lambert = max(dot(n, frame.light_dir.xyz), 0.0);
    if (shadowed && lambert > 0.0) {
        lambert *= sun_visibility(in.world, n);
    }
    return vec4<f32>(lit(in.colour.rgb, lambert, frame.params.y), in.colour.a);
}

@fragment
fn fs_mesh(in: MeshOut) -> @location(0) vec4<f32> {
    return mesh_colour(in, true);
}

// For frames without shadows: no shadow-map lookup in the code at all.
@fragment
fn fs_mesh_unshadowed(in: MeshOut) -> @location(0) vec4<f32> {
    return mesh_colour(in, false);
}

// ---- lines: quads already expanded to screen-space width on the CPU ----------------------

struct LineIn {
    @location(0) clip: vec4<f32>,
    @location(1) colour: vec4<f32>,
};

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) colour: vec4<f32>,
};

@vertex
fn vs_line(in: LineIn) -> LineOut {
    var out: LineOut;
    out.clip = in.clip;
    out.colour = in.colour;
    return out;
}

@fragment
fn fs_line(in: LineOut) -> @location(0) vec4<f32> {
    return in.colour;
}
