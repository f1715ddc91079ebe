//! The meshes a replay draws with ([`Meshes`]: unit primitives, the rotor disc, loaded mesh
//! files) and the world's static objects (obstacles at their start pose), uploaded to any
//! [`AddMesh`]: the video's [`Renderer`] or the onboard cameras' renderers.

use quadsim_controllers::frames;

use crate::error::Error;
use crate::render::{MeshId, MeshSource, Object, Renderer, SensorRenderer};
use crate::scene::VisualShape;
use crate::world::{Obstacle, ObstacleShape};

/// Quaternion `[w, x, y, z]` of fixed-axis roll, pitch, yaw (URDF rpy = Z-Y-X Euler).
pub(crate) fn q_rpy(rpy: [f64; 3]) -> [f64; 4] {
    frames::quat_to_wxyz(&frames::quat_from_euler_zyx(rpy))
}

/// A renderer that meshes are uploaded to, once, and then referred to by id.
pub(crate) trait AddMesh {
    /// Uploads `source`; objects then refer to it by the returned id.
    fn add_mesh(&mut self, source: MeshSource) -> MeshId;
}

impl AddMesh for Renderer {
    fn add_mesh(&mut self, source: MeshSource) -> MeshId {
        Renderer::add_mesh(self, source)
    }
}

impl AddMesh for SensorRenderer {
    fn add_mesh(&mut self, source: MeshSource) -> MeshId {
        SensorRenderer::add_mesh(self, source)
    }
}

/// The unit meshes of a replay, uploaded once to one renderer.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Meshes {
    /// A unit cube.
    pub cube: MeshId,
    /// A cylinder of radius 1 and length 1 along z.
    pub cyl: MeshId,
    /// A unit sphere.
    pub ball: MeshId,
    /// A unit disc, uploaded on first use ([`Meshes::disc`]).
    disc: Option<MeshId>,
}

impl Meshes {
    /// Uploads the cube, cylinder and sphere to `renderer`.
    pub fn new(renderer: &mut impl AddMesh) -> Self {
        Self {
            cube: renderer.add_mesh(MeshSource::UnitBox),
            cyl: renderer.add_mesh(MeshSource::UnitCylinder),
            ball: renderer.add_mesh(MeshSource::UnitSphere),
            disc: None,
        }
    }

    /// The rotor disc (uploaded once).
    pub fn disc(&mut self, renderer: &mut impl AddMesh) -> MeshId {
        *self.disc.get_or_insert_with(|| renderer.add_mesh(MeshSource::Disc))
    }

    /// The mesh of `shape` and its scale (a mesh file is loaded and uploaded).
    pub fn shape(&self, shape: &VisualShape, renderer: &mut impl AddMesh) -> Result<(MeshId, [f64; 3]), Error> {
        Ok(match shape {
            VisualShape::Box { size_m } => (self.cube, *size_m),
            VisualShape::Cylinder { radius_m, length_m } => (self.cyl, [*radius_m, *radius_m, *length_m]),
            VisualShape::Sphere { radius_m } => (self.ball, [*radius_m; 3]),
            VisualShape::Mesh { path, scale } => {
                let m = crate::world::load_mesh(path).map_err(|e| Error::Render {
                    path: path.clone(),
                    source: Box::new(e),
                })?;
                let id = renderer.add_mesh(MeshSource::Triangles {
                    vertices: m.vertices.iter().map(|v| v.map(|x| x as f32)).collect(),
                    triangles: m.triangles,
                });
                (id, *scale)
            }
        })
    }

    /// The obstacles as objects at their start pose.
    pub fn statics(&self, obstacles: &[Obstacle], renderer: &mut impl AddMesh) -> Result<Vec<Object>, Error> {
        let mut statics = Vec::new();
        for o in obstacles {
            let rgba = o
                .color_rgb
                .map_or([0.6, 0.6, 0.62, 1.0], |c| [c[0] as f32, c[1] as f32, c[2] as f32, 1.0]);
            let (mesh, scale) = match &o.shape {
                ObstacleShape::Box { size_m } => (self.cube, *size_m),
                ObstacleShape::Cylinder { radius_m, length_m } => (self.cyl, [*radius_m, *radius_m, *length_m]),
                ObstacleShape::Sphere { radius_m } => (self.ball, [*radius_m; 3]),
                ObstacleShape::Mesh { path, scale } => self.shape(
                    &VisualShape::Mesh {
                        path: path.clone(),
                        scale: *scale,
                    },
                    renderer,
                )?,
            };
            statics.push(Object {
                mesh,
                position_m: o.position_m,
                rotation_wxyz: q_rpy(o.rpy_rad),
                scale,
                rgba,
            });
        }
        Ok(statics)
    }
}
