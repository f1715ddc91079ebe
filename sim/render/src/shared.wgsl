// Shared by scene.wgsl and sensor.wgsl (prepended to each when the shader module is built):
// the vertex input of instanced meshes, and the lighting (Lambert + ambient, two-sided).

// A mesh vertex (locations 0, 1) and its instance (2..=9: model matrix, normal matrix,
// colour), as `MESH_VERTEX_LAYOUT` and `INSTANCE_ATTRIBUTES` in pipelines.rs lay them out.
struct MeshIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) n0: vec4<f32>,
    @location(7) n1: vec4<f32>,
    @location(8) n2: vec4<f32>,
    @location(9) colour: vec4<f32>,
};

// The unit normal of `normal`, turned towards the viewer (`to_eye`: from the surface to the
// eye), so that both sides of a surface are lit.
fn facing(normal: vec3<f32>, to_eye: vec3<f32>) -> vec3<f32> {
    let n = normalize(normal);
    if (dot(n, to_eye) < 0.0) {
        return -n;
    }
    return n;
}

// `rgb` lit by the sun with Lambert factor `lambert` (0..1, shadow included) and the ambient
// share `ambient` of the light.
fn lit(rgb: vec3<f32>, lambert: f32, ambient: f32) -> vec3<f32> {
    return rgb * (ambient + (1.0 - ambient) * lambert);
}
