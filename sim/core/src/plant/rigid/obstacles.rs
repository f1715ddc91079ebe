//! Obstacles of the world as rapier colliders: fixed ones attached to the world, dynamic ones
//! as free rigid bodies (they can be knocked over). Meshes are triangle meshes when fixed and
//! their convex hull when dynamic.

use rapier3d_f64::prelude::*;

use super::RigidPlantError;
use super::convert::{arr3, rotation_zyx, vec3};
use crate::plant::ObstaclePose;
use crate::world::{Obstacle, ObstacleShape};

fn shape_builder(o: &Obstacle) -> Result<ColliderBuilder, String> {
    // URDF-style cylinders run along local z; rapier's along local y.
    let y_to_z = Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2);
    Ok(match &o.shape {
        ObstacleShape::Box { size_m } => ColliderBuilder::cuboid(size_m[0] / 2.0, size_m[1] / 2.0, size_m[2] / 2.0),
        ObstacleShape::Cylinder { radius_m, length_m } => {
            ColliderBuilder::cylinder(length_m / 2.0, *radius_m).position(Pose::from_parts(Vector::ZERO, y_to_z))
        }
        ObstacleShape::Sphere { radius_m } => ColliderBuilder::ball(*radius_m),
        ObstacleShape::Mesh { path, scale } => {
            let mesh = crate::world::load_mesh_scaled(path, *scale).map_err(|e| e.to_string())?;
            let vertices: Vec<Vector> = mesh.vertices.iter().map(|v| vec3(*v)).collect();
            if o.dynamic {
                ColliderBuilder::convex_hull(&vertices)
                    .ok_or_else(|| format!("{}: no convex hull (degenerate mesh)", path.display()))?
            } else {
                ColliderBuilder::trimesh(vertices, mesh.triangles).map_err(|e| format!("{}: {e}", path.display()))?
            }
        }
    })
}

/// What [`insert`] added.
pub struct Inserted {
    /// Each obstacle's collider with its name.
    pub names: Vec<(ColliderHandle, String)>,
    /// The bodies of the dynamic obstacles, in the scenario's order.
    pub dynamic: Vec<RigidBodyHandle>,
}

/// Adds the obstacles to the world.
pub fn insert(world: &mut PhysicsWorld, obstacles: &[Obstacle]) -> Result<Inserted, RigidPlantError> {
    let mut names = Vec::with_capacity(obstacles.len());
    let mut dynamic = Vec::new();
    for (i, o) in obstacles.iter().enumerate() {
        let pose = Pose::from_parts(vec3(o.position_m), rotation_zyx(o.rpy_rad));
        let builder = shape_builder(o)
            .map_err(|reason| RigidPlantError::Obstacle {
                key: format!("world.obstacles[{i}].shape"),
                reason,
            })?
            .friction(o.friction)
            .restitution(o.restitution);
        let handle = if o.dynamic {
            let body = world
                .bodies
                .insert(RigidBodyBuilder::dynamic().pose(pose).ccd_enabled(true).build());
            dynamic.push(body);
            let collider = builder.density(o.density_kg_m3).build();
            world.colliders.insert_with_parent(collider, body, &mut world.bodies)
        } else {
            // A fixed collider's own pose composes with its shape's local placement.
            let mut collider = builder.build();
            let local = *collider.position();
            collider.set_position(pose * local);
            world.colliders.insert(collider)
        };
        names.push((handle, o.display_name(i)));
    }
    Ok(Inserted { names, dynamic })
}

/// The pose of each body in `bodies`: its frame's origin and rotation, and its centre of
/// mass's velocity.
pub fn poses(world: &PhysicsWorld, bodies: &[RigidBodyHandle], out: &mut Vec<ObstaclePose>) {
    out.clear();
    out.extend(bodies.iter().map(|h| {
        let rb = &world.bodies[*h];
        let q = *rb.rotation();
        ObstaclePose {
            position_m: arr3(rb.translation()),
            quaternion: [q.w, q.x, q.y, q.z],
            velocity_m_s: arr3(rb.linvel()),
        }
    }));
}
