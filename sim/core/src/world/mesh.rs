//! Triangle meshes from `.obj` (via `tobj`) and `.stl` (via `stl_io`, ASCII or binary) files.
//!
//! Loading never panics on a bad file: every problem is a [`MeshError`] that names the file.

use std::io::Cursor;
use std::path::{Path, PathBuf};

/// A triangle mesh in its file's units (scaled by `scale` when loaded through
/// [`load_mesh_scaled`]). Triangles index `vertices`; every index is in range and every vertex
/// is finite (checked at load time).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    /// Vertex positions.
    pub vertices: Vec<[f64; 3]>,
    /// Vertex indices of each triangle (counter-clockwise seen from outside for a well-formed
    /// closed mesh).
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// The axis-aligned bounding box `(min, max)` of the vertices; `None` without vertices.
    pub fn aabb(&self) -> Option<([f64; 3], [f64; 3])> {
        let first = *self.vertices.first()?;
        Some(self.vertices.iter().fold((first, first), |(lo, hi), v| {
            (
                std::array::from_fn(|k| lo[k].min(v[k])),
                std::array::from_fn(|k| hi[k].max(v[k])),
            )
        }))
    }

    /// The signed volume enclosed by the triangles (divergence theorem), in the mesh's units
    /// cubed. Positive for a closed mesh with outward-facing (counter-clockwise) triangles;
    /// meaningless for an open mesh.
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize]);
                // a . (b x c) / 6
                (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0]))
                    / 6.0
            })
            .sum()
    }

    /// Multiplies every vertex coordinate by `scale` (per axis).
    pub fn scale(&mut self, scale: [f64; 3]) {
        for v in &mut self.vertices {
            *v = std::array::from_fn(|k| v[k] * scale[k]);
        }
    }
}

/// Why a mesh file could not be loaded. Every variant names the file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// The file does not exist.
    #[error("mesh file {}: not found", path.display())]
    Missing {
        /// The file.
        path: PathBuf,
    },
    /// The file exists but cannot be read.
    #[error("mesh file {}: cannot read: {reason}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        reason: String,
    },
    /// The extension is neither `.obj` nor `.stl` (case-insensitive).
    #[error("mesh file {}: unsupported extension {ext:?} (expected .obj or .stl)", path.display())]
    UnsupportedExtension {
        /// The file.
        path: PathBuf,
        /// The extension found (empty if none).
        ext: String,
    },
    /// The content is not valid for its format.
    #[error("mesh file {}: cannot parse as {format}: {reason}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// `OBJ` or `STL`.
        format: &'static str,
        /// What the parser said.
        reason: String,
    },
    /// The file parsed but holds no triangle.
    #[error("mesh file {}: no triangles", path.display())]
    NoTriangles {
        /// The file.
        path: PathBuf,
    },
    /// A vertex (after scaling) is NaN or infinite.
    #[error("mesh file {}: vertex {index} is not finite: {vertex:?}", path.display())]
    NonFiniteVertex {
        /// The file.
        path: PathBuf,
        /// Which vertex (0-based).
        index: usize,
        /// Its coordinates.
        vertex: [f64; 3],
    },
    /// A triangle refers to a vertex that does not exist.
    #[error(
        "mesh file {}: triangle {triangle} refers to vertex {index}, but there are {vertices} vertices",
        path.display()
    )]
    IndexOutOfRange {
        /// The file.
        path: PathBuf,
        /// Which triangle (0-based).
        triangle: usize,
        /// The offending vertex index (0-based).
        index: u64,
        /// How many vertices there are.
        vertices: usize,
    },
}

impl MeshError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            MeshError::Missing { path }
            | MeshError::Read { path, .. }
            | MeshError::UnsupportedExtension { path, .. }
            | MeshError::Parse { path, .. }
            | MeshError::NoTriangles { path }
            | MeshError::NonFiniteVertex { path, .. }
            | MeshError::IndexOutOfRange { path, .. } => path,
        }
    }
}

/// Loads a triangle mesh, choosing the format by the extension (case-insensitive): `.obj`
/// (polygons are triangulated; positions only, normals and texture coordinates are ignored; all
/// objects of the file are merged; materials are not loaded) or `.stl` (ASCII or binary).
/// Coordinates are in the file's units.
pub fn load_mesh(path: &Path) -> Result<TriMesh, MeshError> {
    load_mesh_scaled(path, [1.0; 3])
}

/// [`load_mesh`], then every vertex multiplied by `scale` (per axis). The finiteness check
/// applies to the scaled vertices.
pub fn load_mesh_scaled(path: &Path, scale: [f64; 3]) -> Result<TriMesh, MeshError> {
    let owned = || path.to_path_buf();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext != "obj" && ext != "stl" {
        return Err(MeshError::UnsupportedExtension { path: owned(), ext });
    }
    let bytes = crate::files::read_bytes(path, crate::limits::MAX_MESH_BYTES).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => MeshError::Missing { path: owned() },
        _ => MeshError::Read {
            path: owned(),
            reason: e.to_string(),
        },
    })?;
    let parsed = if ext == "obj" {
        parse_obj(&bytes).map_err(|reason| MeshError::Parse {
            path: owned(),
            format: "OBJ",
            reason,
        })?
    } else {
        parse_stl(&bytes).map_err(|reason| MeshError::Parse {
            path: owned(),
            format: "STL",
            reason,
        })?
    };
    let (vertices, triangles) = parsed;
    check(path, vertices, triangles, scale)
}

/// Positions as f64 and raw triangle indices, before checks.
type Raw = (Vec<[f64; 3]>, Vec<[u64; 3]>);

fn parse_obj(bytes: &[u8]) -> Result<Raw, String> {
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut reader = Cursor::new(bytes);
    // Material libraries are not needed for geometry: answer every `mtllib` with "none".
    let (models, _materials) = tobj::load_obj_buf(&mut reader, &options, |_| Ok((Vec::new(), Default::default())))
        .map_err(|e| e.to_string())?;
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for model in &models {
        let m = &model.mesh;
        if m.positions.len() % 3 != 0 {
            return Err(format!(
                "object {:?}: {} position coordinates, not a multiple of 3",
                model.name,
                m.positions.len()
            ));
        }
        if m.indices.len() % 3 != 0 {
            return Err(format!(
                "object {:?}: {} indices after triangulation, not a multiple of 3",
                model.name,
                m.indices.len()
            ));
        }
        let offset = vertices.len() as u64;
        vertices.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| [f64::from(p[0]), f64::from(p[1]), f64::from(p[2])]),
        );
        triangles.extend(
            m.indices
                .chunks_exact(3)
                .map(|t| [0, 1, 2].map(|k| u64::from(t[k]) + offset)),
        );
    }
    Ok((vertices, triangles))
}

fn parse_stl(bytes: &[u8]) -> Result<Raw, String> {
    let read = |bytes: &[u8]| -> Result<Raw, String> {
        let mesh = stl_io::read_stl(&mut Cursor::new(bytes)).map_err(|e| e.to_string())?;
        let vertices = mesh.vertices.iter().map(|v| v.0.map(f64::from)).collect();
        let triangles = mesh.faces.iter().map(|f| f.vertices.map(|i| i as u64)).collect();
        Ok((vertices, triangles))
    };
    // A binary STL is an 80-byte header, a u32 triangle count, and 50 bytes per triangle.
    let binary_size_ok = bytes.len() >= 84 && {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        bytes.len() as u64 == 84 + 50 * n
    };
    if bytes.starts_with(b"solid ") {
        match read(bytes) {
            Ok(raw) => Ok(raw),
            // Some binary files start their header with "solid": stl_io then tries ASCII.
            Err(ascii_err) if binary_size_ok => {
                let mut patched = bytes.to_vec();
                patched[..6].copy_from_slice(b"binary");
                read(&patched).map_err(|_| ascii_err)
            }
            Err(e) => Err(e),
        }
    } else if binary_size_ok {
        read(bytes)
    } else if bytes.len() < 84 {
        Err(format!(
            "not ASCII (no \"solid \" line) and too short for binary ({} bytes < 84)",
            bytes.len()
        ))
    } else {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]);
        Err(format!(
            "not ASCII (no \"solid \" line), and as binary the header announces {n} triangles \
             ({} bytes) but the file has {} bytes",
            84 + 50 * u64::from(n),
            bytes.len()
        ))
    }
}

fn check(
    path: &Path,
    mut vertices: Vec<[f64; 3]>,
    triangles: Vec<[u64; 3]>,
    scale: [f64; 3],
) -> Result<TriMesh, MeshError> {
    let owned = || path.to_path_buf();
    if triangles.is_empty() {
        return Err(MeshError::NoTriangles { path: owned() });
    }
    for v in &mut vertices {
        *v = std::array::from_fn(|k| v[k] * scale[k]);
    }
    if let Some((index, v)) = vertices
        .iter()
        .enumerate()
        .find(|(_, v)| !v.iter().all(|x| x.is_finite()))
    {
        return Err(MeshError::NonFiniteVertex {
            path: owned(),
            index,
            vertex: *v,
        });
    }
    let n = vertices.len() as u64;
    let mut out = Vec::with_capacity(triangles.len());
    for (triangle, t) in triangles.iter().enumerate() {
        if let Some(&index) = t.iter().find(|&&i| i >= n || i > u64::from(u32::MAX)) {
            return Err(MeshError::IndexOutOfRange {
                path: owned(),
                triangle,
                index,
                vertices: vertices.len(),
            });
        }
        // In range of `vertices` and of u32 (checked just above).
        out.push(t.map(|i| i as u32));
    }
    Ok(TriMesh {
        vertices,
        triangles: out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn asset(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../assets/meshes")
            .join(name)
    }

    /// A path in the temp folder unique to this process and test.
    fn temp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("quadsim_world_{}_{name}", std::process::id()))
    }

    fn assert_close(a: [f64; 3], b: [f64; 3]) {
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() < 1e-6, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn pyramid_obj_loads() {
        let m = load_mesh(&asset("pyramid.obj")).unwrap();
        // 4 base corners + apex; the base quad triangulates into 2, plus 4 sides.
        assert_eq!(m.vertices.len(), 5);
        assert_eq!(m.triangles.len(), 6);
        let (lo, hi) = m.aabb().unwrap();
        assert_close(lo, [-0.5, -0.5, 0.0]);
        assert_close(hi, [0.5, 0.5, 1.0]);
        // Closed and outward-facing: volume = base * height / 3.
        assert!((m.signed_volume() - 1.0 / 3.0).abs() < 1e-9);
    }

    #[test]
    fn wedge_stl_loads() {
        let m = load_mesh(&asset("wedge.stl")).unwrap();
        // A triangular prism: 6 corners, 2 end triangles + 3 rectangles of 2 triangles.
        assert_eq!(m.vertices.len(), 6);
        assert_eq!(m.triangles.len(), 8);
        let (lo, hi) = m.aabb().unwrap();
        assert_close(lo, [0.0, 0.0, 0.0]);
        assert_close(hi, [1.0, 1.0, 0.5]);
        // Cross-section 1 x 0.5 / 2, width 1.
        assert!((m.signed_volume() - 0.25).abs() < 1e-6);
    }

    #[test]
    fn binary_stl_round_trips() {
        let tris = [
            stl_io::Triangle {
                normal: stl_io::Normal::new([0.0, 0.0, 1.0]),
                vertices: [
                    stl_io::Vertex::new([0.0, 0.0, 0.0]),
                    stl_io::Vertex::new([2.0, 0.0, 0.0]),
                    stl_io::Vertex::new([0.0, 3.0, 0.0]),
                ],
            },
            stl_io::Triangle {
                normal: stl_io::Normal::new([0.0, 0.0, 1.0]),
                vertices: [
                    stl_io::Vertex::new([2.0, 0.0, 0.0]),
                    stl_io::Vertex::new([2.0, 3.0, 0.5]),
                    stl_io::Vertex::new([0.0, 3.0, 0.0]),
                ],
            },
        ];
        let mut bytes = Vec::new();
        stl_io::write_stl(&mut bytes, tris.iter()).unwrap();
        assert_eq!(bytes.len(), 84 + 50 * 2);
        let path = temp("roundtrip.stl");
        std::fs::write(&path, &bytes).unwrap();
        let m = load_mesh(&path);
        // A binary file whose header starts with "solid " must load too.
        bytes[..6].copy_from_slice(b"solid ");
        let path_solid = temp("roundtrip_solid.stl");
        std::fs::write(&path_solid, &bytes).unwrap();
        let m_solid = load_mesh(&path_solid);
        std::fs::remove_file(&path).ok();
        std::fs::remove_file(&path_solid).ok();
        let m = m.unwrap();
        assert_eq!(m_solid.unwrap(), m);
        assert_eq!(m.vertices.len(), 4);
        assert_eq!(m.triangles.len(), 2);
        for (t, tri) in m.triangles.iter().zip(&tris) {
            for (i, v) in t.iter().zip(&tri.vertices) {
                assert_eq!(m.vertices[*i as usize], v.0.map(f64::from));
            }
        }
    }

    #[test]
    fn scaling_applies() {
        let m = load_mesh_scaled(&asset("pyramid.obj"), [2.0, 3.0, 0.5]).unwrap();
        let (lo, hi) = m.aabb().unwrap();
        assert_close(lo, [-1.0, -1.5, 0.0]);
        assert_close(hi, [1.0, 1.5, 0.5]);
        assert!((m.signed_volume() - 1.0).abs() < 1e-9);
        let mut plain = load_mesh(&asset("pyramid.obj")).unwrap();
        plain.scale([2.0, 3.0, 0.5]);
        assert_eq!(plain, m);
    }

    #[test]
    fn missing_file_names_it() {
        let path = temp("does_not_exist.obj");
        let e = load_mesh(&path).unwrap_err();
        assert!(matches!(e, MeshError::Missing { .. }), "{e}");
        assert_eq!(e.path(), path);
        assert!(e.to_string().contains("does_not_exist.obj"), "{e}");
    }

    #[test]
    fn unknown_extension_names_it() {
        for name in ["mesh.ply", "mesh"] {
            let e = load_mesh(Path::new(name)).unwrap_err();
            assert!(matches!(e, MeshError::UnsupportedExtension { .. }), "{e}");
            assert!(e.to_string().contains(name), "{e}");
        }
        // Extension match is case-insensitive.
        let upper = temp("UPPER.OBJ");
        std::fs::copy(asset("pyramid.obj"), &upper).unwrap();
        let m = load_mesh(&upper);
        std::fs::remove_file(&upper).ok();
        assert_eq!(m.unwrap().triangles.len(), 6);
    }

    /// Writes `content` to a temp file, loads it and removes it.
    fn load_content(name: &str, content: &[u8]) -> Result<TriMesh, MeshError> {
        let path = temp(name);
        std::fs::write(&path, content).unwrap();
        let r = load_mesh(&path);
        std::fs::remove_file(&path).ok();
        if let Err(e) = &r {
            assert_eq!(e.path(), path);
            assert!(e.to_string().contains(name), "{e}");
        }
        r
    }

    /// Deterministic pseudo-random bytes (xorshift).
    fn garbage(n: usize, mut s: u64) -> Vec<u8> {
        (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 24) as u8
            })
            .collect()
    }

    #[test]
    fn malformed_obj_is_an_error() {
        for seed in 1..20 {
            for n in [0, 10, 83, 84, 500] {
                let r = load_content(&format!("garbage_{seed}_{n}.obj"), &garbage(n, seed));
                // Garbage is either a parse error or (if tobj skips it all) no triangles.
                assert!(r.is_err(), "seed {seed} n {n}: {r:?}");
            }
        }
        type Is = fn(&MeshError) -> bool;
        let parse: Is = |e| matches!(e, MeshError::Parse { format: "OBJ", .. });
        let empty: Is = |e| matches!(e, MeshError::NoTriangles { .. });
        let non_finite: Is = |e| matches!(e, MeshError::NonFiniteVertex { index: 2, .. });
        let cases: &[(&str, &[u8], Is)] = &[
            ("bad_number.obj", b"v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n", parse),
            // tobj checks face indices itself (our own check is the second line of defence).
            ("out_of_range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", parse),
            ("relative_out_of_range.obj", b"v 0 0 0\nv 1 0 0\nf -5 1 2\n", parse),
            ("no_faces.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n", empty),
            ("only_lines.obj", b"v 0 0 0\nv 1 0 0\nl 1 2\n", empty),
            ("nan.obj", b"v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", non_finite),
            ("inf.obj", b"v 0 0 0\nv 1 0 0\nv inf 1 0\nf 1 2 3\n", non_finite),
        ];
        for (name, content, is) in cases {
            let e = load_content(name, content).unwrap_err();
            assert!(is(&e), "{name}: {e:?}");
        }
        let e = load_content("no_faces2.obj", b"v 0 0 0\n").unwrap_err();
        assert!(matches!(e, MeshError::NoTriangles { .. }), "{e}");
        // Materials are not needed: a missing mtllib is fine.
        let ok = load_content("mtl.obj", b"mtllib nope.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        assert_eq!(ok.unwrap().triangles, vec![[0, 1, 2]]);
    }

    #[test]
    fn malformed_stl_is_an_error() {
        for seed in 1..20 {
            for n in [0, 10, 83, 84, 134, 500] {
                let r = load_content(&format!("garbage_{seed}_{n}.stl"), &garbage(n, seed));
                assert!(r.is_err(), "seed {seed} n {n}: {r:?}");
            }
        }
        let e = load_content("garbage.stl", &garbage(300, 7)).unwrap_err();
        assert!(matches!(e, MeshError::Parse { format: "STL", .. }), "{e}");
        let e = load_content(
            "truncated.stl",
            b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n",
        )
        .unwrap_err();
        assert!(matches!(e, MeshError::Parse { .. }), "{e}");
        let e = load_content("empty_solid.stl", b"solid t\nendsolid t\n").unwrap_err();
        assert!(matches!(e, MeshError::NoTriangles { .. }), "{e}");
        // Binary, zero triangles.
        let e = load_content("zero.stl", &[0u8; 84]).unwrap_err();
        assert!(matches!(e, MeshError::NoTriangles { .. }), "{e}");
        // Binary with a NaN vertex.
        let mut b = vec![0u8; 84 + 50];
        b[80] = 1;
        // Triangle 0 starts at byte 84: normal (12 bytes), then vertex 0.
        b[84 + 12..84 + 16].copy_from_slice(&f32::NAN.to_le_bytes());
        let e = load_content("nan.stl", &b).unwrap_err();
        assert!(matches!(e, MeshError::NonFiniteVertex { .. }), "{e}");
    }

    #[test]
    fn index_out_of_range_is_an_error() {
        let path = Path::new("x.stl");
        let v = vec![[0.0; 3]; 3];
        let e = check(path, v.clone(), vec![[0, 1, 2], [0, 3, 1]], [1.0; 3]).unwrap_err();
        assert_eq!(
            e,
            MeshError::IndexOutOfRange {
                path: path.into(),
                triangle: 1,
                index: 3,
                vertices: 3
            }
        );
        assert!(e.to_string().contains("x.stl"), "{e}");
        assert!(check(path, v, vec![[0, 1, 2]], [1.0; 3]).is_ok());
    }

    #[test]
    fn scaling_to_infinity_is_an_error() {
        let e = load_mesh_scaled(&asset("pyramid.obj"), [f64::INFINITY, 1.0, 1.0]).unwrap_err();
        assert!(matches!(e, MeshError::NonFiniteVertex { .. }), "{e}");
    }
}
