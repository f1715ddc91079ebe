//! Polylines expanded on the CPU into screen-space quads of constant pixel width.

use nalgebra::{Matrix4, Vector2, Vector4};

use super::Polyline;
use super::pipelines::LineVertex;

/// Expands the polylines into screen-space quads (two triangles per segment, extended by half
/// the width at both ends so that joints close), clipped to the near plane.
pub(super) fn line_vertices(
    lines: &[Polyline],
    view: &Matrix4<f64>,
    proj: &Matrix4<f64>,
    near: f64,
    width: u32,
    height: u32,
) -> Vec<LineVertex> {
    let (w, h) = (f64::from(width), f64::from(height));
    let mut out = Vec::new();
    for line in lines {
        let half = f64::from(line.width_px.max(0.0)) / 2.0;
        if half.is_nan() || half <= 0.0 {
            continue;
        }
        for seg in line.points_m.windows(2) {
            let to_view = |p: [f64; 3]| view * Vector4::new(p[0], p[1], p[2], 1.0);
            let (mut a, mut b) = (to_view(seg[0]), to_view(seg[1]));
            // Clip to z <= -near (in front of the near plane).
            let limit = -near;
            if a.z > limit && b.z > limit {
                continue;
            }
            if a.z > limit || b.z > limit {
                let t = (limit - a.z) / (b.z - a.z);
                let c = a + (b - a) * t;
                if a.z > limit { a = c } else { b = c }
            }
            let (ca, cb) = (proj * a, proj * b);
            let pa = Vector2::new(ca.x / ca.w * w / 2.0, ca.y / ca.w * h / 2.0);
            let pb = Vector2::new(cb.x / cb.w * w / 2.0, cb.y / cb.w * h / 2.0);
            let d = pb - pa;
            let len = d.norm();
            let dir = if len > 1e-9 { d / len } else { Vector2::new(1.0, 0.0) };
            let along = dir * half;
            let across = Vector2::new(-dir.y, dir.x) * half;
            // Pixel offsets to clip offsets (scaled by w for perspective-correct depth).
            let corner = |c: &Vector4<f64>, off: Vector2<f64>| LineVertex {
                clip: [
                    (c.x + off.x * 2.0 / w * c.w) as f32,
                    (c.y + off.y * 2.0 / h * c.w) as f32,
                    c.z as f32,
                    c.w as f32,
                ],
                colour: line.rgba,
            };
            let v0 = corner(&ca, -along - across);
            let v1 = corner(&ca, -along + across);
            let v2 = corner(&cb, along + across);
            let v3 = corner(&cb, along - across);
            out.extend_from_slice(&[v0, v1, v2, v0, v2, v3]);
        }
    }
    out
}
