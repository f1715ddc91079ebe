//! Conversions between rapier's glam types and the plain arrays of the rest of the simulator,
//! and Z-Y-X Euler angles.

use rapier3d_f64::math::{Rotation, Vector};

/// Array to rapier vector.
pub fn vec3(v: [f64; 3]) -> Vector {
    Vector::new(v[0], v[1], v[2])
}

/// Rapier vector to array.
pub fn arr3(v: Vector) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Z-Y-X Euler angles (roll, pitch, yaw) of a body-to-world rotation, rad.
pub fn euler_zyx(q: &Rotation) -> [f64; 3] {
    let (w, x, y, z) = (q.w, q.x, q.y, q.z);
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    [roll, pitch, yaw]
}

/// Rotation from Z-Y-X Euler angles (roll, pitch, yaw), rad.
pub fn rotation_zyx(euler: [f64; 3]) -> Rotation {
    Rotation::from_rotation_z(euler[2]) * Rotation::from_rotation_y(euler[1]) * Rotation::from_rotation_x(euler[0])
}

/// Euler-angle rates from body rates (Z-Y-X), rad/s.
pub fn euler_rates(euler: [f64; 3], body: [f64; 3]) -> [f64; 3] {
    let (sphi, cphi) = euler[0].sin_cos();
    let (sth, cth) = euler[1].sin_cos();
    let cth = if cth.abs() < 1e-9 { 1e-9_f64.copysign(cth) } else { cth };
    let [p, q, r] = body;
    [
        p + (sphi * q + cphi * r) * sth / cth,
        cphi * q - sphi * r,
        (sphi * q + cphi * r) / cth,
    ]
}

/// Body rates from Euler-angle rates (Z-Y-X), rad/s.
pub fn body_rates(euler: [f64; 3], rate: [f64; 3]) -> [f64; 3] {
    crate::plant::paper::body_rates(euler, rate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_round_trip_and_rate_inverse() {
        let e = [0.3, -0.2, 2.5];
        let back = euler_zyx(&rotation_zyx(e));
        for k in 0..3 {
            assert!((back[k] - e[k]).abs() < 1e-12, "{back:?}");
        }
        let rate = [0.1, -0.4, 0.7];
        let again = euler_rates(e, body_rates(e, rate));
        for k in 0..3 {
            assert!((again[k] - rate[k]).abs() < 1e-12, "{again:?}");
        }
    }

    /// The quaternion of the paper plant and the rotation used here agree.
    #[test]
    fn matches_the_paper_plant_quaternion() {
        let e = [0.3, -0.2, 2.5];
        let q = rotation_zyx(e);
        let p = crate::plant::paper::quaternion_from_euler(e[0], e[1], e[2]);
        let same = (q.w - p[0]).abs() + (q.x - p[1]).abs() + (q.y - p[2]).abs() + (q.z - p[3]).abs();
        assert!(same < 1e-12, "{q:?} vs {p:?}");
    }
}
