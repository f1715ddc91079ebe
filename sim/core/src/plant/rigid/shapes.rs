//! Collision shapes of an airframe as rapier colliders. Colliders carry no mass (density 0): the
//! URDF's inertial defines the body. Meshes are approximated by the sphere that encloses the
//! rotors (exact mesh collision comes with the world of obstacles).

use rapier3d_f64::prelude::*;

use super::convert::{rotation_zyx, vec3};
use crate::airframe::{Airframe, Pose as UrdfPose, Shape};
use crate::plant::force_model;

fn pose(p: &UrdfPose) -> Pose {
    Pose::from_parts(vec3(p.xyz_m), rotation_zyx(p.rpy_rad))
}

/// Colliders of the base link, each with the half extents of its axis-aligned box in the body
/// frame (ignoring rotation: used only for drag areas), m. The extents are the force model's
/// ([`force_model::placed_half_extents_m`]), so the drag areas of both plants agree.
pub fn colliders(af: &Airframe) -> Result<Vec<(Collider, [f64; 3])>, String> {
    // URDF cylinders and capsules run along local z; rapier's cylinder along local y.
    let y_to_z = Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2);
    let mut out = Vec::new();
    for c in &af.collision {
        let at = pose(&c.pose);
        let half = force_model::placed_half_extents_m(&c.shape, c.pose.xyz_m, af)?;
        let builder = match &c.shape {
            Shape::Box { size_m } => {
                ColliderBuilder::cuboid(size_m[0] / 2.0, size_m[1] / 2.0, size_m[2] / 2.0).position(at)
            }
            Shape::Cylinder { radius_m, length_m } => ColliderBuilder::cylinder(length_m / 2.0, *radius_m)
                .position(Pose::from_parts(at.translation, at.rotation * y_to_z)),
            Shape::Capsule { radius_m, length_m } => ColliderBuilder::capsule_z(length_m / 2.0, *radius_m).position(at),
            Shape::Sphere { radius_m } => ColliderBuilder::ball(*radius_m).position(at),
            Shape::Mesh { .. } => ColliderBuilder::ball(force_model::enclosing_radius_m(af, false)).position(at),
        };
        out.push((builder.density(0.0).friction(0.8).restitution(0.1).build(), half));
    }
    if out.is_empty() {
        // No collision geometry: a small sphere enclosing the rotors keeps ground contact.
        let r = force_model::enclosing_radius_m(af, true);
        out.push((ColliderBuilder::ball(r).density(0.0).build(), [r, r, r / 4.0]));
    }
    Ok(out)
}
