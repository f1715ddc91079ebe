//! The world and the vehicles as Foxglove 3D scene entities (`foxglove.SceneUpdate`): the
//! ground, the obstacles (boxes, cylinders, spheres, meshes as triangle lists), each vehicle's
//! airframe visuals and rotor discs in its own frame, and the reference path.
//!
//! Frames: `world` (Z up, metres), `<vehicle>` (the body frame, moved by the transforms of the
//! vehicle's `tf` topic), `obstacle/<name>` for a dynamic obstacle (its own transforms).

use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, LinePrimitive, Point3, Pose, Quaternion, SceneEntity, SpherePrimitive,
    Timestamp, TriangleListPrimitive, Vector3, line_primitive,
};
use nalgebra::UnitQuaternion;
use quadsim_core::world::{Obstacle, ObstacleShape};

use crate::scene::SceneDescription;

/// The fixed frame.
pub const WORLD: &str = "world";
/// Side of the drawn ground square, m (the renderer's).
const GROUND_SIDE_M: f64 = 60.0;
/// Thickness of the drawn ground slab, m (its top at z = 0).
const GROUND_THICKNESS_M: f64 = 0.02;
/// Thickness of a drawn rotor disc, m.
const DISC_THICKNESS_M: f64 = 0.004;

/// A Foxglove timestamp of `t` s of simulation time.
pub fn timestamp(t_s: f64) -> Timestamp {
    let ns = super::nanos(t_s);
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

fn vector(v: [f64; 3]) -> Vector3 {
    Vector3 {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

/// A quaternion of Z-Y-X Euler angles (roll, pitch, yaw), rad.
pub fn quaternion_rpy(rpy: [f64; 3]) -> Quaternion {
    let q = UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]);
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

fn pose(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
    Pose {
        position: Some(vector(xyz)),
        orientation: Some(quaternion_rpy(rpy)),
    }
}

fn color(rgba: [f64; 4]) -> Color {
    Color {
        r: rgba[0],
        g: rgba[1],
        b: rgba[2],
        a: rgba[3],
    }
}

fn entity(id: String, frame_id: String) -> SceneEntity {
    SceneEntity {
        timestamp: Some(timestamp(0.0)),
        frame_id,
        id,
        frame_locked: true,
        ..Default::default()
    }
}

/// Adds `shape` at `at` (in the entity's frame) to `e`.
fn add_shape(e: &mut SceneEntity, shape: &ObstacleShape, at: Pose, rgba: Color) {
    match shape {
        ObstacleShape::Box { size_m } => e.cubes.push(CubePrimitive {
            pose: Some(at),
            size: Some(vector(*size_m)),
            color: Some(rgba),
        }),
        ObstacleShape::Cylinder { radius_m, length_m } => e.cylinders.push(CylinderPrimitive {
            pose: Some(at),
            size: Some(vector([2.0 * radius_m, 2.0 * radius_m, *length_m])),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: Some(rgba),
        }),
        ObstacleShape::Sphere { radius_m } => e.spheres.push(SpherePrimitive {
            pose: Some(at),
            size: Some(vector([2.0 * radius_m; 3])),
            color: Some(rgba),
        }),
        ObstacleShape::Mesh { .. } => match shape.load_mesh() {
            Some(Ok(mesh)) => e.triangles.push(TriangleListPrimitive {
                pose: Some(at),
                points: mesh
                    .vertices
                    .iter()
                    .map(|v| Point3 {
                        x: v[0],
                        y: v[1],
                        z: v[2],
                    })
                    .collect(),
                color: Some(rgba),
                colors: vec![],
                indices: mesh.triangles.iter().flatten().copied().collect(),
            }),
            // The loader was checked before the run; a mesh gone since is drawn as a unit box.
            _ => e.cubes.push(CubePrimitive {
                pose: Some(at),
                size: Some(vector([1.0; 3])),
                color: Some(rgba),
            }),
        },
    }
}

/// The frame of dynamic obstacle `name` (its log columns' name).
pub fn obstacle_frame(name: &str) -> String {
    format!("obstacle/{name}")
}

/// The world's entities: the ground and every obstacle (a dynamic one in its own frame, at
/// its origin; `dynamic_names` are their log names in order).
pub fn world_entities(scene: &SceneDescription, dynamic_names: &[String]) -> Vec<SceneEntity> {
    let mut out = Vec::new();
    if scene.ground {
        let mut g = entity("ground".into(), WORLD.into());
        g.cubes.push(CubePrimitive {
            pose: Some(pose([0.0, 0.0, -GROUND_THICKNESS_M / 2.0], [0.0; 3])),
            size: Some(vector([GROUND_SIDE_M, GROUND_SIDE_M, GROUND_THICKNESS_M])),
            color: Some(color([0.55, 0.6, 0.5, 1.0])),
        });
        out.push(g);
    }
    let mut dynamic = dynamic_names.iter();
    for (i, o) in scene.obstacles.iter().enumerate() {
        out.push(obstacle_entity(i, o, if o.dynamic { dynamic.next() } else { None }));
    }
    out
}

fn obstacle_entity(i: usize, o: &Obstacle, dynamic_name: Option<&String>) -> SceneEntity {
    let rgb = o.color_rgb.unwrap_or([0.6, 0.6, 0.65]);
    let rgba = color([rgb[0], rgb[1], rgb[2], 1.0]);
    let (frame, at) = match dynamic_name {
        Some(n) => (obstacle_frame(n), pose([0.0; 3], [0.0; 3])),
        None => (WORLD.to_string(), pose(o.position_m, o.rpy_rad)),
    };
    let mut e = entity(format!("obstacle/{}", o.display_name(i)), frame);
    add_shape(&mut e, &o.shape, at, rgba);
    e
}

/// A vehicle's entity in its frame `frame`: its airframe visuals and rotor discs (blue
/// counter-clockwise, orange clockwise, half transparent).
pub fn vehicle_entity(scene: &SceneDescription, frame: &str) -> SceneEntity {
    let mut e = entity(format!("vehicle/{frame}"), frame.into());
    for v in &scene.visuals {
        let [r, g, b, a] = v.rgba.map(f64::from);
        add_shape(&mut e, &v.shape, pose(v.xyz_m, v.rpy_rad), color([r, g, b, a]));
    }
    for r in &scene.rotors {
        let rgba = if r.spin > 0.0 {
            [0.2, 0.45, 0.95, 0.5]
        } else {
            [0.95, 0.55, 0.15, 0.5]
        };
        e.cylinders.push(CylinderPrimitive {
            pose: Some(pose(r.position_m, [0.0; 3])),
            size: Some(vector([2.0 * r.radius_m, 2.0 * r.radius_m, DISC_THICKNESS_M])),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: Some(color(rgba)),
        });
    }
    e
}

/// The reference path of a vehicle as a line strip in the world frame.
pub fn reference_entity(frame: &str, points: &[[f64; 3]]) -> SceneEntity {
    let mut e = entity(format!("reference/{frame}"), WORLD.into());
    e.lines.push(LinePrimitive {
        r#type: line_primitive::Type::LineStrip as i32,
        pose: Some(pose([0.0; 3], [0.0; 3])),
        thickness: 2.0,
        scale_invariant: true,
        points: points
            .iter()
            .map(|p| Point3 {
                x: p[0],
                y: p[1],
                z: p[2],
            })
            .collect(),
        color: Some(color([0.1, 0.8, 0.2, 1.0])),
        ..Default::default()
    });
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_quaternion_is_z_y_x() {
        let q = quaternion_rpy([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        assert!((q.z - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12 && (q.w - q.z).abs() < 1e-12);
        let t = timestamp(12.5);
        assert_eq!(t, Timestamp::new(12, 500_000_000));
    }
}
