//! Conversions between rapier's glam types and the rest of the simulator: plain arrays, and the
//! nalgebra types of [`quadsim_controllers::frames`], where the frame conventions and the
//! rotation math (Z-Y-X Euler angles, quaternions, body and Euler rates) are defined once.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use quadsim_controllers::frames;
use rapier3d_f64::math::{Rotation, Vector};

/// Array to rapier vector.
pub fn vec3(v: [f64; 3]) -> Vector {
    Vector::new(v[0], v[1], v[2])
}

/// Rapier vector to array.
pub fn arr3(v: Vector) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Rapier vector to nalgebra vector.
pub fn na_vec3(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// Rapier (glam) rotation to the same unit quaternion in nalgebra (no renormalisation).
pub fn unit_quat(q: &Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(q.w, q.x, q.y, q.z))
}

/// Rotation from Z-Y-X Euler angles (roll, pitch, yaw), rad: [`frames::quat_from_euler_zyx`]
/// as a rapier rotation.
pub fn rotation_zyx(euler_rad: [f64; 3]) -> Rotation {
    let q = frames::quat_from_euler_zyx(euler_rad);
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rapier rotation of Z-Y-X angles is the composition yaw, then pitch, then roll of
    /// rapier's own elementary rotations, and it converts back to the frames quaternion exactly.
    #[test]
    fn rapier_rotation_follows_the_frames_convention() {
        let e = [0.3, -0.2, 2.5];
        let q = rotation_zyx(e);
        let glam = Rotation::from_rotation_z(e[2]) * Rotation::from_rotation_y(e[1]) * Rotation::from_rotation_x(e[0]);
        let d = (q.w - glam.w).abs() + (q.x - glam.x).abs() + (q.y - glam.y).abs() + (q.z - glam.z).abs();
        assert!(d < 16.0 * f64::EPSILON, "{q:?} vs {glam:?}");
        assert_eq!(unit_quat(&q), frames::quat_from_euler_zyx(e));
        // Rotating a vector gives the same in both libraries.
        let v = Vector3::new(1.0, -2.0, 0.5);
        let a = na_vec3(q * vec3(v.into()));
        let b = frames::quat_from_euler_zyx(e) * v;
        assert!((a - b).amax() < 16.0 * f64::EPSILON * v.norm(), "{a:?} vs {b:?}");
    }
}
