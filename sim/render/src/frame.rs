//! One frame on the GPU: the uniforms, the draw batches, and the shadow and scene passes.

use nalgebra::{Matrix3, Matrix4, Quaternion, UnitQuaternion, Vector3, Vector4};

use super::pipelines::{FrameUniform, Instance, Pipelines};
use super::shadow::{self, SHADOW_DEPTH_BIAS_M, SHADOW_MAP_SIZE, SHADOW_NORMAL_OFFSET_TEXELS, ShadowFrame};
use super::{Camera, GpuMesh, Object, Scene};

/// Half the side of the ground square, m.
const GROUND_HALF_EXTENT_M: f32 = 30.0;
/// Ambient share of the lighting.
pub(super) const AMBIENT: f32 = 0.35;

/// Consecutive instances of one mesh drawn with one call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct DrawBatch {
    /// Index of the mesh in the renderer.
    pub(super) mesh: usize,
    /// First instance.
    pub(super) first: u32,
    /// Number of instances.
    pub(super) count: u32,
    /// Alpha-blended (drawn after the opaque batches, casts no shadow).
    pub(super) blended: bool,
}

/// The instances of a frame, in draw order, and their batches.
#[derive(Debug, Default)]
pub(super) struct Batches {
    pub(super) instances: Vec<Instance>,
    pub(super) draws: Vec<DrawBatch>,
}

/// Column-major f32 copy of a matrix.
pub(super) fn to_f32(m: &Matrix4<f64>) -> [f32; 16] {
    let mut out = [0.0; 16];
    for (o, v) in out.iter_mut().zip(m.as_slice()) {
        *o = *v as f32;
    }
    out
}

/// Bounding radius of an object, m.
pub(super) fn radius_m(o: &Object, meshes: &[GpuMesh]) -> f64 {
    let scale = o.scale.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    f64::from(meshes[o.mesh.0].radius) * scale
}

/// The frame's uniforms for `camera` (whose matrices were checked by the caller).
pub(super) fn uniforms(
    camera: &Camera,
    view_proj: &Matrix4<f64>,
    inv_view_proj: &Matrix4<f64>,
    sky_rgb: [f32; 3],
    shadows: &ShadowFrame,
) -> FrameUniform {
    let light = Vector3::from(shadow::LIGHT_DIR).normalize();
    let eye = camera.eye_m;
    let s = sky_rgb;
    FrameUniform {
        view_proj: to_f32(view_proj),
        inv_view_proj: to_f32(inv_view_proj),
        light_view_proj: to_f32(&shadows.light_view_proj),
        eye: [eye[0] as f32, eye[1] as f32, eye[2] as f32, 1.0],
        light_dir: [light.x as f32, light.y as f32, light.z as f32, 0.0],
        sky: [s[0], s[1], s[2], 1.0],
        params: [GROUND_HALF_EXTENT_M, AMBIENT, 0.0, 0.0],
        shadow: [
            1.0 / SHADOW_MAP_SIZE as f32,
            (SHADOW_NORMAL_OFFSET_TEXELS * shadow::texel_m()) as f32,
            (SHADOW_DEPTH_BIAS_M / shadows.depth_m) as f32,
            0.0,
        ],
        shadow_rect: shadows.rect,
        shadow_quad: shadows.quad,
    }
}

/// Opaque objects grouped by mesh, then blended ones from far to near (one batch each).
pub(super) fn batch_draws(scene: &Scene, view: &Matrix4<f64>) -> Batches {
    let mut opaque: Vec<&Object> = scene.objects.iter().filter(|o| o.rgba[3] >= 1.0).collect();
    opaque.sort_by_key(|o| o.mesh.0);
    let mut blended: Vec<(f64, &Object)> = scene
        .objects
        .iter()
        .filter(|o| o.rgba[3] < 1.0 && o.rgba[3] > 0.0)
        .map(|o| {
            let p = o.position_m;
            ((view * Vector4::new(p[0], p[1], p[2], 1.0)).z, o)
        })
        .collect();
    // View-space z is negative in front of the camera: most negative = farthest first.
    blended.sort_by(|a, b| a.0.total_cmp(&b.0));
    let instances = opaque
        .iter()
        .copied()
        .chain(blended.iter().map(|(_, o)| *o))
        .map(instance)
        .collect();
    let mut draws = mesh_runs(opaque.iter().map(|o| o.mesh.0));
    for (k, (_, o)) in blended.iter().enumerate() {
        draws.push(DrawBatch {
            mesh: o.mesh.0,
            first: (opaque.len() + k) as u32,
            count: 1,
            blended: true,
        });
    }
    Batches { instances, draws }
}

/// Opaque batches of consecutive instances of the same mesh, given each instance's mesh in
/// instance order (sort them by mesh first for the fewest draws).
pub(super) fn mesh_runs(meshes: impl IntoIterator<Item = usize>) -> Vec<DrawBatch> {
    let mut draws: Vec<DrawBatch> = Vec::new();
    for (i, mesh) in meshes.into_iter().enumerate() {
        match draws.last_mut() {
            Some(d) if d.mesh == mesh => d.count += 1,
            _ => draws.push(DrawBatch {
                mesh,
                first: i as u32,
                count: 1,
                blended: false,
            }),
        }
    }
    draws
}

/// Buffers and bind groups a pass reads.
pub(super) struct PassInputs<'a> {
    pub(super) pipelines: &'a Pipelines,
    pub(super) frame_bind_group: &'a wgpu::BindGroup,
    pub(super) shadow_bind_group: &'a wgpu::BindGroup,
    pub(super) instances: &'a wgpu::Buffer,
    pub(super) line_vertices: &'a wgpu::Buffer,
    pub(super) meshes: &'a [GpuMesh],
}

/// Draws the instances of `d` with mesh `m`.
pub(super) fn draw_batch(pass: &mut wgpu::RenderPass<'_>, m: &GpuMesh, d: &DrawBatch) {
    pass.set_vertex_buffer(0, m.vertices.slice(..));
    pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
    pass.draw_indexed(0..m.index_count, 0, d.first..d.first + d.count);
}

/// Depth of the opaque objects seen from the sun, into `shadow_view`.
pub(super) fn encode_shadow_pass(
    encoder: &mut wgpu::CommandEncoder,
    shadow_view: &wgpu::TextureView,
    inputs: &PassInputs<'_>,
    draws: &[DrawBatch],
) {
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("shadow map"),
        color_attachments: &[],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: shadow_view,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    pass.set_bind_group(0, inputs.frame_bind_group, &[]);
    pass.set_pipeline(&inputs.pipelines.shadow);
    pass.set_vertex_buffer(1, inputs.instances.slice(..));
    for d in draws.iter().filter(|d| !d.blended) {
        let m = &inputs.meshes[d.mesh];
        if m.index_count > 0 {
            draw_batch(&mut pass, m, d);
        }
    }
}

/// What the scene pass draws besides the batches.
pub(super) struct SceneDraw<'a> {
    pub(super) colour: (&'a wgpu::TextureView, Option<&'a wgpu::TextureView>),
    pub(super) depth: &'a wgpu::TextureView,
    pub(super) sky_rgb: [f32; 3],
    /// Whether this frame has shadows (the ground's second draw and the meshes' lookup).
    pub(super) shadowed: bool,
    /// Vertices in the line buffer.
    pub(super) line_vertices: u32,
}

/// The opaque meshes, the ground with its shadows, the sky, the blended meshes and the lines
/// (the order of [`Pipelines`]).
pub(super) fn encode_scene_pass(
    encoder: &mut wgpu::CommandEncoder,
    target: &SceneDraw<'_>,
    inputs: &PassInputs<'_>,
    draws: &[DrawBatch],
) {
    let s = target.sky_rgb;
    let p = inputs.pipelines;
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("scene"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: target.colour.0,
            depth_slice: None,
            resolve_target: target.colour.1,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color {
                    r: f64::from(s[0]),
                    g: f64::from(s[1]),
                    b: f64::from(s[2]),
                    a: 1.0,
                }),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: target.depth,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Discard,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    pass.set_bind_group(0, inputs.frame_bind_group, &[]);
    pass.set_bind_group(1, inputs.shadow_bind_group, &[]);
    let draw_meshes = |pass: &mut wgpu::RenderPass<'_>, blended: bool| {
        pass.set_pipeline(match (blended, target.shadowed) {
            (false, true) => &p.opaque,
            (true, true) => &p.blend,
            (false, false) => &p.opaque_unshadowed,
            (true, false) => &p.blend_unshadowed,
        });
        pass.set_vertex_buffer(1, inputs.instances.slice(..));
        for d in draws.iter().filter(|d| d.blended == blended) {
            let m = &inputs.meshes[d.mesh];
            if m.index_count > 0 {
                draw_batch(pass, m, d);
            }
        }
    };
    draw_meshes(&mut pass, false);
    if target.shadowed {
        pass.set_pipeline(&p.ground_shadow);
        pass.draw(0..6, 0..1);
    }
    pass.set_pipeline(&p.ground);
    pass.draw(0..6, 0..1);
    pass.set_pipeline(&p.sky);
    pass.draw(0..3, 0..1);
    draw_meshes(&mut pass, true);
    if target.line_vertices > 0 {
        pass.set_pipeline(&p.line);
        pass.set_vertex_buffer(0, inputs.line_vertices.slice(..));
        pass.draw(0..target.line_vertices, 0..1);
    }
}

/// The rotation of a `[w, x, y, z]` quaternion (body to world, as everywhere in quadsim),
/// normalised; the identity for a zero or non-finite one, so a damaged pose draws unrotated.
fn unit_quaternion(wxyz: [f64; 4]) -> UnitQuaternion<f64> {
    let q = Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
    let n = q.norm();
    if n > 0.0 && n.is_finite() {
        UnitQuaternion::new_unchecked(q / n)
    } else {
        UnitQuaternion::identity()
    }
}

/// The instance data of an object.
pub(super) fn instance(o: &Object) -> Instance {
    let r = unit_quaternion(o.rotation_wxyz).to_rotation_matrix().into_inner();
    let s = Vector3::from(o.scale);
    let rs = r * Matrix3::from_diagonal(&s);
    let inv_s = s.map(|v| if v.abs() > 1e-12 { 1.0 / v } else { 0.0 });
    let normal = r * Matrix3::from_diagonal(&inv_s);
    let p = o.position_m;
    let col = |m: &Matrix3<f64>, c: usize, w: f32| [m[(0, c)] as f32, m[(1, c)] as f32, m[(2, c)] as f32, w];
    Instance {
        model: [
            col(&rs, 0, 0.0),
            col(&rs, 1, 0.0),
            col(&rs, 2, 0.0),
            [p[0] as f32, p[1] as f32, p[2] as f32, 1.0],
        ],
        normal: [col(&normal, 0, 0.0), col(&normal, 1, 0.0), col(&normal, 2, 0.0)],
        colour: o.rgba,
    }
}
