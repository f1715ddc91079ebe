//! Built-in meshes and the conversion of a [`MeshSource`] into GPU vertices.

use std::f32::consts::TAU;

use wgpu::util::DeviceExt;

use super::MeshSource;

/// One vertex as uploaded: position and unit normal, both in the mesh's own frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Vertex {
    pub(crate) position: [f32; 3],
    pub(crate) normal: [f32; 3],
}

/// A mesh ready for upload: vertices and a triangle list of indices into them.
#[derive(Debug, Clone, Default)]
pub(crate) struct MeshData {
    pub(crate) vertices: Vec<Vertex>,
    pub(crate) indices: Vec<u32>,
}

impl MeshData {
    /// Adds a vertex and returns its index.
    fn push(&mut self, position: [f32; 3], normal: [f32; 3]) -> u32 {
        let index = self.vertices.len() as u32;
        self.vertices.push(Vertex { position, normal });
        index
    }

    /// Adds the quad `a b c d` (counter-clockwise seen from outside) with one flat normal.
    fn quad(&mut self, corners: [[f32; 3]; 4], normal: [f32; 3]) {
        let i: Vec<u32> = corners.iter().map(|&p| self.push(p, normal)).collect();
        self.indices.extend_from_slice(&[i[0], i[1], i[2], i[0], i[2], i[3]]);
    }
}

/// A mesh on the GPU.
pub(crate) struct GpuMesh {
    pub(crate) vertices: wgpu::Buffer,
    pub(crate) indices: wgpu::Buffer,
    pub(crate) index_count: u32,
    /// Largest distance of a vertex from the mesh's origin.
    pub(crate) radius: f32,
}

impl GpuMesh {
    /// Builds `source` ([`build`]) and uploads it to `device`.
    pub(crate) fn upload(device: &wgpu::Device, source: &MeshSource) -> Self {
        let data = build(source);
        let radius = data
            .vertices
            .iter()
            .map(|v| nalgebra::Vector3::from(v.position).norm())
            .filter(|r| r.is_finite())
            .fold(0.0f32, f32::max);
        // Zero-sized buffers are not allowed as vertex buffers: keep one degenerate vertex.
        let placeholder_v = [Vertex {
            position: [0.0; 3],
            normal: [0.0, 0.0, 1.0],
        }];
        let placeholder_i = [0u32; 3];
        let (vertices, indices, index_count): (&[Vertex], &[u32], u32) = if data.indices.is_empty() {
            (&placeholder_v, &placeholder_i, 0)
        } else {
            (&data.vertices, &data.indices, data.indices.len() as u32)
        };
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh vertices"),
            contents: bytemuck::cast_slice(vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh indices"),
            contents: bytemuck::cast_slice(indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        Self {
            vertices,
            indices,
            index_count,
            radius,
        }
    }
}

/// Segments around the circle of cylinders, discs and spheres.
const SEGMENTS: usize = 32;
/// Rings from pole to pole of the sphere.
const RINGS: usize = 16;

/// The triangles of `source`, with per-vertex normals.
///
/// Built-in shapes get smooth normals on curved surfaces and flat normals on flat faces; a
/// [`MeshSource::Triangles`] mesh is flat-shaded (each triangle gets its own three vertices
/// and its face normal), and triangles with an index out of range or zero area are dropped.
pub(crate) fn build(source: &MeshSource) -> MeshData {
    match source {
        MeshSource::UnitBox => unit_box(),
        MeshSource::UnitCylinder => unit_cylinder(),
        MeshSource::UnitSphere => unit_sphere(),
        MeshSource::Disc => disc(),
        MeshSource::Triangles { vertices, triangles } => triangles_flat(vertices, triangles),
    }
}

fn unit_box() -> MeshData {
    let mut m = MeshData::default();
    let h = 0.5;
    // +x, -x, +y, -y, +z, -z faces, counter-clockwise seen from outside.
    m.quad([[h, -h, -h], [h, h, -h], [h, h, h], [h, -h, h]], [1.0, 0.0, 0.0]);
    m.quad([[-h, h, -h], [-h, -h, -h], [-h, -h, h], [-h, h, h]], [-1.0, 0.0, 0.0]);
    m.quad([[h, h, -h], [-h, h, -h], [-h, h, h], [h, h, h]], [0.0, 1.0, 0.0]);
    m.quad([[-h, -h, -h], [h, -h, -h], [h, -h, h], [-h, -h, h]], [0.0, -1.0, 0.0]);
    m.quad([[-h, -h, h], [h, -h, h], [h, h, h], [-h, h, h]], [0.0, 0.0, 1.0]);
    m.quad([[-h, h, -h], [h, h, -h], [h, -h, -h], [-h, -h, -h]], [0.0, 0.0, -1.0]);
    m
}

fn circle(k: usize) -> (f32, f32) {
    let a = TAU * k as f32 / SEGMENTS as f32;
    (a.cos(), a.sin())
}

fn unit_cylinder() -> MeshData {
    let mut m = MeshData::default();
    for k in 0..SEGMENTS {
        let (c0, s0) = circle(k);
        let (c1, s1) = circle(k + 1);
        let a = m.push([c0, s0, -0.5], [c0, s0, 0.0]);
        let b = m.push([c1, s1, -0.5], [c1, s1, 0.0]);
        let c = m.push([c1, s1, 0.5], [c1, s1, 0.0]);
        let d = m.push([c0, s0, 0.5], [c0, s0, 0.0]);
        m.indices.extend_from_slice(&[a, b, c, a, c, d]);
    }
    for (z, nz) in [(0.5f32, 1.0f32), (-0.5, -1.0)] {
        let centre = m.push([0.0, 0.0, z], [0.0, 0.0, nz]);
        let first = m.vertices.len() as u32;
        for k in 0..SEGMENTS {
            let (c, s) = circle(k);
            m.push([c, s, z], [0.0, 0.0, nz]);
        }
        for k in 0..SEGMENTS as u32 {
            let a = first + k;
            let b = first + (k + 1) % SEGMENTS as u32;
            if nz > 0.0 {
                m.indices.extend_from_slice(&[centre, a, b]);
            } else {
                m.indices.extend_from_slice(&[centre, b, a]);
            }
        }
    }
    m
}

fn unit_sphere() -> MeshData {
    let mut m = MeshData::default();
    for ring in 0..=RINGS {
        let theta = std::f32::consts::PI * ring as f32 / RINGS as f32;
        let (st, ct) = theta.sin_cos();
        for k in 0..=SEGMENTS {
            let (c, s) = circle(k);
            let p = [st * c, st * s, ct];
            m.push(p, p);
        }
    }
    let row = SEGMENTS as u32 + 1;
    for ring in 0..RINGS as u32 {
        for k in 0..SEGMENTS as u32 {
            let a = ring * row + k;
            let b = a + row;
            m.indices.extend_from_slice(&[a, b, b + 1, a, b + 1, a + 1]);
        }
    }
    m
}

fn disc() -> MeshData {
    let mut m = MeshData::default();
    let centre = m.push([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]);
    let first = m.vertices.len() as u32;
    for k in 0..SEGMENTS {
        let (c, s) = circle(k);
        m.push([c, s, 0.0], [0.0, 0.0, 1.0]);
    }
    for k in 0..SEGMENTS as u32 {
        m.indices
            .extend_from_slice(&[centre, first + k, first + (k + 1) % SEGMENTS as u32]);
    }
    m
}

fn triangles_flat(vertices: &[[f32; 3]], triangles: &[[u32; 3]]) -> MeshData {
    let mut m = MeshData::default();
    for t in triangles {
        let Some(p) = t
            .iter()
            .map(|&i| vertices.get(i as usize).copied())
            .collect::<Option<Vec<_>>>()
        else {
            continue;
        };
        let u = sub(p[1], p[0]);
        let v = sub(p[2], p[0]);
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if !(len > 0.0 && len.is_finite()) {
            continue;
        }
        let n = [n[0] / len, n[1] / len, n[2] / len];
        for &q in &p {
            let i = m.push(q, n);
            m.indices.push(i);
        }
    }
    m
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every built-in mesh is closed-form correct: indices in range, unit normals, and the
    /// normals of the closed shapes point outwards.
    #[test]
    fn builtin_meshes_are_well_formed() {
        for source in [
            MeshSource::UnitBox,
            MeshSource::UnitCylinder,
            MeshSource::UnitSphere,
            MeshSource::Disc,
        ] {
            let m = build(&source);
            assert!(!m.indices.is_empty() && m.indices.len().is_multiple_of(3), "{source:?}");
            assert!(m.indices.iter().all(|&i| (i as usize) < m.vertices.len()));
            for v in &m.vertices {
                let n = v.normal;
                let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                assert!((len - 1.0).abs() < 1e-5, "{source:?}: normal {n:?}");
                assert!(v.position.iter().all(|c| c.abs() <= 1.0 + 1e-6));
            }
            // Winding: counter-clockwise seen from outside, i.e. geometric normal along the
            // vertex normals.
            for t in m.indices.chunks(3) {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| m.vertices[i as usize]);
                let u = sub(b.position, a.position);
                let v = sub(c.position, a.position);
                let g = [
                    u[1] * v[2] - u[2] * v[1],
                    u[2] * v[0] - u[0] * v[2],
                    u[0] * v[1] - u[1] * v[0],
                ];
                let dot = g[0] * a.normal[0] + g[1] * a.normal[1] + g[2] * a.normal[2];
                let area = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
                assert!(
                    area < 1e-6 || dot > 0.0,
                    "{source:?}: inward triangle {:?} {dot} {area}",
                    [a, b, c]
                );
            }
        }
    }

    #[test]
    fn triangles_drop_bad_indices_and_get_face_normals() {
        let m = build(&MeshSource::Triangles {
            vertices: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            triangles: vec![[0, 1, 2], [0, 1, 7], [0, 0, 1]],
        });
        assert_eq!(m.vertices.len(), 3);
        assert!(m.vertices.iter().all(|v| v.normal == [0.0, 0.0, 1.0]));
    }
}
