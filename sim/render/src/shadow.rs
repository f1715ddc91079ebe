//! Sun shadows: the shadow map's placement (an orthographic view from the sun), where the
//! casters are in it, and the GPU resources that hold it.

use nalgebra::{Matrix4, Point3, Vector3, Vector4};

use super::pipelines::DEPTH_FORMAT;

/// Direction towards the sun (normalised when used).
pub(super) const LIGHT_DIR: [f64; 3] = [0.35, 0.25, 1.0];
/// Side of the square shadow map, texels.
pub(super) const SHADOW_MAP_SIZE: u32 = 1024;
/// Half the side of the square (across the sun's rays) covered by the shadow map, m.
pub(super) const SHADOW_HALF_EXTENT_M: f64 = 15.0;
/// The shadow lookup is offset along the surface normal by this many shadow-map texels
/// (against acne on surfaces facing the sun at a grazing angle).
pub(super) const SHADOW_NORMAL_OFFSET_TEXELS: f64 = 1.5;
/// Constant depth bias of the shadow comparison, m along the sun's rays.
pub(super) const SHADOW_DEPTH_BIAS_M: f64 = 0.01;

/// Side of a shadow-map texel across the sun's rays, m.
pub(super) fn texel_m() -> f64 {
    2.0 * SHADOW_HALF_EXTENT_M / f64::from(SHADOW_MAP_SIZE)
}

/// Where shadows are computed in one frame.
#[derive(Debug, Clone, Copy)]
pub(super) struct ShadowFrame {
    /// World to the sun's clip space.
    pub(super) light_view_proj: Matrix4<f64>,
    /// Depth range of that view along the sun's rays, m.
    pub(super) depth_m: f64,
    /// Where the casters are in the sun's clip x and y: (min x, min y, max x, max y), empty
    /// (min > max) without casters; nothing outside is shadowed.
    pub(super) rect: [f32; 4],
    /// The ground under `rect` (clamped to the map), a parallelogram at z = 0, where the
    /// ground is drawn again with shadows; zero without casters.
    pub(super) quad: [[f32; 4]; 4],
    /// Whether any caster falls in the map (else the shadow pass and the ground's second
    /// draw are skipped).
    pub(super) has_casters: bool,
}

impl ShadowFrame {
    /// The shadows of `casters` (centre and bounding radius, m) for a camera looking at
    /// `target_m`; `bounds` are every object's centre and radius (the map's depth range
    /// reaches above all of them).
    pub(super) fn new(
        target_m: [f64; 3],
        bounds: impl Iterator<Item = ([f64; 3], f64)>,
        casters: impl Iterator<Item = ([f64; 3], f64)>,
    ) -> Self {
        let light = Vector3::from(LIGHT_DIR).normalize();
        let (light_view_proj, depth_m) = light_view_proj(&light, target_m, bounds);
        let mut rect = [f32::INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY];
        for (p, radius) in casters {
            let c = light_view_proj * Vector4::new(p[0], p[1], p[2], 1.0);
            // The orthographic view maps a sphere to a disc of the same radius; plus the
            // filter's reach and a margin, in clip units.
            let r = radius / SHADOW_HALF_EXTENT_M + 8.0 / f64::from(SHADOW_MAP_SIZE);
            if !(c.x.is_finite() && c.y.is_finite() && r.is_finite()) {
                continue;
            }
            rect[0] = rect[0].min((c.x - r) as f32);
            rect[1] = rect[1].min((c.y - r) as f32);
            rect[2] = rect[2].max((c.x + r) as f32);
            rect[3] = rect[3].max((c.y + r) as f32);
        }
        let clamped = rect.map(|v| v.clamp(-1.0, 1.0));
        let has_casters = clamped[0] < clamped[2] && clamped[1] < clamped[3];
        let mut quad = [[0.0f32; 4]; 4];
        if let Some(inv_light) = light_view_proj.try_inverse().filter(|_| has_casters) {
            let corners = [
                (clamped[0], clamped[1]),
                (clamped[2], clamped[1]),
                (clamped[2], clamped[3]),
                (clamped[0], clamped[3]),
            ];
            for (q, (x, y)) in quad.iter_mut().zip(corners) {
                let w = inv_light * Vector4::new(f64::from(x), f64::from(y), 0.5, 1.0);
                let g = w.xyz() / w.w - light * (w.z / w.w / light.z);
                *q = [g.x as f32, g.y as f32, 0.0, 1.0];
            }
        }
        Self {
            light_view_proj,
            depth_m,
            rect,
            quad,
            has_casters,
        }
    }
}

/// The shadow map texture and the bind group that samples it in the scene pass.
pub(super) struct ShadowMap {
    pub(super) view: wgpu::TextureView,
    pub(super) bind_group: wgpu::BindGroup,
}

impl ShadowMap {
    pub(super) fn new(device: &wgpu::Device, layout: &wgpu::BindGroupLayout) -> Self {
        let view = device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("shadow map"),
                size: wgpu::Extent3d {
                    width: SHADOW_MAP_SIZE,
                    height: SHADOW_MAP_SIZE,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
            .create_view(&Default::default());
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow comparison"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow map"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&sampler),
                },
            ],
        });
        Self { view, bind_group }
    }
}

/// The sun's view-projection matrix for the shadow map (orthographic, wgpu depth range), and
/// the depth range it spans along the sun's rays, m.
///
/// The map covers a square of 2 [`SHADOW_HALF_EXTENT_M`] across the rays, centred on the point
/// where the shadow of `target_m` falls on the ground (so both the target and its shadow are
/// covered), snapped to whole texels so that shadow edges do not shimmer as the camera moves.
/// Its depth range reaches from above every object (`objects`: centre and bounding radius, m)
/// to below the ground.
pub(super) fn light_view_proj(
    light: &Vector3<f64>,
    target_m: [f64; 3],
    objects: impl Iterator<Item = ([f64; 3], f64)>,
) -> (Matrix4<f64>, f64) {
    let target = Vector3::from(target_m).map(|v| if v.is_finite() { v } else { 0.0 });
    let centre = if target.z > 0.0 {
        target - light * (target.z / light.z)
    } else {
        target
    };
    // Orientation of the sun's view (looking along -light); up is any axis not along it.
    let up = if light.z.abs() < 0.99 {
        Vector3::z()
    } else {
        Vector3::y()
    };
    let rotation = Matrix4::look_at_rh(&Point3::origin(), &Point3::from(-light), &up);
    let r = rotation.fixed_view::<3, 3>(0, 0).into_owned();
    let texel = 2.0 * SHADOW_HALF_EXTENT_M / f64::from(SHADOW_MAP_SIZE);
    let mut c = r * centre;
    c.x = (c.x / texel).round() * texel;
    c.y = (c.y / texel).round() * texel;
    let centre = r.transpose() * c;
    // Depth: from above every object (bounding sphere) to below the ground anywhere in the map.
    let margin = 1.0;
    let mut above = SHADOW_HALF_EXTENT_M + margin;
    for (position, radius) in objects {
        let p = Vector3::from(position);
        let d = (p - centre).dot(light) + radius + margin;
        if d.is_finite() && d > above {
            above = d;
        }
    }
    let below = 2.0 * SHADOW_HALF_EXTENT_M + margin;
    let eye = Point3::from(centre + light * above);
    let view = Matrix4::look_at_rh(&eye, &Point3::from(centre), &up);
    let (h, depth) = (SHADOW_HALF_EXTENT_M, above + below);
    #[rustfmt::skip]
    let proj = Matrix4::new(
        1.0 / h, 0.0, 0.0, 0.0,
        0.0, 1.0 / h, 0.0, 0.0,
        0.0, 0.0, -1.0 / depth, 0.0,
        0.0, 0.0, 0.0, 1.0,
    );
    (proj * view, depth)
}
