//! Frame conventions and rotation math, defined once for both crates.
//!
//! # Conventions
//!
//! - **World frame**: right-handed, Z up (gravity along -Z), metres.
//! - **Body frame**: right-handed, fixed to the airframe: x forward, y left, z up along the
//!   collective thrust. An attitude maps body coordinates to world coordinates:
//!   `v_world = R v_body` (body to world).
//! - **Z-Y-X Euler angles** `[roll, pitch, yaw]` (phi, theta, psi), rad: starting from the world
//!   frame, yaw about z, then pitch about the new y, then roll about the newest x, so
//!   `R = Rz(yaw) Ry(pitch) Rx(roll)`. This is also URDF's fixed-axis `rpy` and nalgebra's
//!   `from_euler_angles(roll, pitch, yaw)`. Extraction returns roll and yaw in (-pi, pi] and pitch
//!   in [-pi/2, pi/2].
//! - **Quaternions** are unit quaternions `(w, x, y, z)` with `w` the scalar part, as
//!   [`UnitQuaternion`] inside the code and `[w, x, y, z]` arrays at the serde, log and render
//!   boundary ([`quat_to_wxyz`], [`quat_from_wxyz`]).
//! - **Body rates** `(p, q, r)`, rad/s: the angular velocity expressed in the body frame (what a
//!   gyro reads). **Euler rates** `(roll_dot, pitch_dot, yaw_dot)`, rad/s: the time derivatives of
//!   the Z-Y-X angles. [`euler_rates_to_body`] and [`body_to_euler_rates`] convert between them;
//!   the second is singular at pitch = +-pi/2 (gimbal lock) and guards it with
//!   [`GIMBAL_LOCK_COS`].
//! - **Tilt**: the angle between the body z axis and the world z axis, rad.
//!
//! Products and rotations of vectors use nalgebra directly (`q1 * q2`, `q * v`,
//! `Vector3::cross`). The functions here are written component by component in the order that
//! the simulator's results were first computed with, so that moving to this module changed no
//! logged bit.

use nalgebra::{Quaternion, Rotation3, UnitQuaternion, Vector3};

/// `|cos(pitch)|` below which [`body_to_euler_rates`] treats the pitch as at the gimbal lock and
/// divides by `1e-9` (with the sign of `cos(pitch)`) instead, so that the rates stay finite.
pub const GIMBAL_LOCK_COS: f64 = 1e-9;

/// Unit quaternion of Z-Y-X Euler angles `[roll, pitch, yaw]` (rad), body to world.
pub fn quat_from_euler_zyx(euler_rad: [f64; 3]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(euler_rad[0], euler_rad[1], euler_rad[2])
}

/// Rotation matrix of Z-Y-X Euler angles `[roll, pitch, yaw]` (rad), body to world.
pub fn rotation_from_euler_zyx(euler_rad: [f64; 3]) -> Rotation3<f64> {
    Rotation3::from_euler_angles(euler_rad[0], euler_rad[1], euler_rad[2])
}

/// Z-Y-X Euler angles `[roll, pitch, yaw]` (rad) of a body-to-world unit quaternion. The sine
/// of the pitch is clamped to [-1, 1], so a quaternion a few ulps off unit length at the gimbal
/// lock gives +-pi/2, not NaN.
pub fn euler_zyx_from_quat(q: &UnitQuaternion<f64>) -> [f64; 3] {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    [roll, pitch, yaw]
}

/// Z-Y-X Euler angles `[roll, pitch, yaw]` (rad) of a body-to-world rotation matrix
/// (nalgebra's extraction; at the gimbal lock it returns yaw 0).
pub fn euler_zyx_from_rotation(r: &Rotation3<f64>) -> [f64; 3] {
    let (roll, pitch, yaw) = r.euler_angles();
    [roll, pitch, yaw]
}

/// Body rates `(p, q, r)` (rad/s) of Z-Y-X Euler angles (rad) changing at `euler_rate_rad_s`:
/// `p = roll_dot - sin(pitch) yaw_dot`, `q = cos(roll) pitch_dot + sin(roll) cos(pitch) yaw_dot`,
/// `r = -sin(roll) pitch_dot + cos(roll) cos(pitch) yaw_dot`. Defined everywhere.
pub fn euler_rates_to_body(euler_rad: [f64; 3], euler_rate_rad_s: [f64; 3]) -> Vector3<f64> {
    let (sphi, cphi) = euler_rad[0].sin_cos();
    let (sth, cth) = euler_rad[1].sin_cos();
    let [dphi, dth, dpsi] = euler_rate_rad_s;
    Vector3::new(
        dphi - sth * dpsi,
        cphi * dth + sphi * cth * dpsi,
        -sphi * dth + cphi * cth * dpsi,
    )
}

/// Euler-angle rates `(roll_dot, pitch_dot, yaw_dot)` (rad/s) of Z-Y-X angles `euler_rad` (rad)
/// under body rates `body_rad_s`: the inverse of [`euler_rates_to_body`]. At the gimbal lock
/// (`|cos(pitch)| <` [`GIMBAL_LOCK_COS`]) the cosine is replaced by `GIMBAL_LOCK_COS` with its
/// sign: the result stays finite (and large) instead of infinite or NaN.
pub fn body_to_euler_rates(euler_rad: [f64; 3], body_rad_s: &Vector3<f64>) -> [f64; 3] {
    let (sphi, cphi) = euler_rad[0].sin_cos();
    let (sth, cth) = euler_rad[1].sin_cos();
    let cth = if cth.abs() < GIMBAL_LOCK_COS {
        GIMBAL_LOCK_COS.copysign(cth)
    } else {
        cth
    };
    let (p, q, r) = (body_rad_s.x, body_rad_s.y, body_rad_s.z);
    [
        p + (sphi * q + cphi * r) * sth / cth,
        cphi * q - sphi * r,
        (sphi * q + cphi * r) / cth,
    ]
}

/// The body z axis in world coordinates for Z-Y-X angles `[roll, pitch, yaw]` (rad): the third
/// column of `R`, `(cos roll sin pitch cos yaw + sin roll sin yaw, cos roll sin pitch sin yaw -
/// sin roll cos yaw, cos roll cos pitch)`.
pub fn body_z_from_euler_zyx(euler_rad: [f64; 3]) -> Vector3<f64> {
    let (sphi, cphi) = euler_rad[0].sin_cos();
    let (sth, cth) = euler_rad[1].sin_cos();
    let (spsi, cpsi) = euler_rad[2].sin_cos();
    Vector3::new(
        cphi * sth * cpsi + sphi * spsi,
        cphi * sth * spsi - sphi * cpsi,
        cphi * cth,
    )
}

/// The body z axis of a body-to-world unit quaternion in world coordinates:
/// `(2 (x z + w y), 2 (y z - w x), 1 - 2 (x^2 + y^2))`.
pub fn body_z(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    Vector3::new(
        2.0 * (x * z + w * y),
        2.0 * (y * z - w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// Cosine of the tilt of Z-Y-X angles: the world z component of the body z axis,
/// `cos(roll) cos(pitch)` (yaw does not tilt).
pub fn cos_tilt_zyx(roll_rad: f64, pitch_rad: f64) -> f64 {
    roll_rad.cos() * pitch_rad.cos()
}

/// Angle (rad, in [0, pi]) between a unit vector and the world z axis; the z component is
/// clamped to [-1, 1] so that a vector a few ulps long gives 0 or pi, not NaN.
pub fn tilt_of_axis(axis: &Vector3<f64>) -> f64 {
    axis.z.clamp(-1.0, 1.0).acos()
}

/// Tilt (rad, in [0, pi]) of a body-to-world unit quaternion: the angle between its body z axis
/// and the world z axis.
pub fn tilt(q: &UnitQuaternion<f64>) -> f64 {
    tilt_of_axis(&body_z(q))
}

/// `[w, x, y, z]` of a unit quaternion, for logs, serde and the renderer.
pub fn quat_to_wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// The unit quaternion of `[w, x, y, z]`, divided by its norm; an array whose norm is zero or
/// not finite (as a damaged log could hold) gives the identity.
pub fn quat_from_wxyz(wxyz: [f64; 4]) -> UnitQuaternion<f64> {
    let q = Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
    let n = q.norm();
    if n > 0.0 && n.is_finite() {
        UnitQuaternion::new_unchecked(q / n)
    } else {
        UnitQuaternion::identity()
    }
}

/// An angle difference (rad) wrapped into [-pi, pi): the shortest way round. Angles already
/// in [-pi, pi) are returned unchanged, bit for bit.
pub fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if (-PI..PI).contains(&a) {
        a
    } else {
        (a + PI).rem_euclid(TAU) - PI
    }
}

#[cfg(test)]
mod tests {
    //! Round trips of every conversion, checked against independent nalgebra constructions.
    //! Tolerances are a few ulps (`f64::EPSILON`) times the magnitude of the quantity, divided
    //! by `cos(pitch)` (or its square) where the conversion itself is that ill-conditioned
    //! (asin and atan2 of the pitch, the `1 / cos(pitch)` of the Euler-rate matrix).

    use super::*;
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    use std::f64::consts::{FRAC_PI_2, PI};

    const EPS: f64 = f64::EPSILON;

    /// Angle difference wrapped into (-pi, pi], so that -pi and pi count as equal.
    fn angle_diff(a: f64, b: f64) -> f64 {
        let d = (a - b).rem_euclid(2.0 * PI);
        if d > PI { d - 2.0 * PI } else { d }
    }

    fn max_abs(v: &[f64]) -> f64 {
        v.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    /// `R = Rz(yaw) Ry(pitch) Rx(roll)` built from the three elementary rotations.
    fn composed(e: [f64; 3]) -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), e[2])
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), e[1])
            * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), e[0])
    }

    /// Body rates of Euler rates from the definition: the yaw rate about world z seen through
    /// the pitch and roll rotations, the pitch rate about the intermediate y seen through the
    /// roll rotation, and the roll rate about body x.
    fn body_rates_by_composition(e: [f64; 3], de: [f64; 3]) -> Vector3<f64> {
        let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), e[0]);
        let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), e[1]);
        Vector3::x() * de[0] + rx.inverse() * (Vector3::y() * de[1] + ry.inverse() * (Vector3::z() * de[2]))
    }

    /// Checks every conversion at one attitude `e` (pitch inside the gimbal guard), Euler rates
    /// `de` and vector `v`; returns the first violated claim.
    fn check_all(e: [f64; 3], de: [f64; 3], v: [f64; 3]) -> Result<(), String> {
        let cth = e[1].cos().abs();
        let q = quat_from_euler_zyx(e);
        let r = rotation_from_euler_zyx(e);

        // Euler -> quaternion -> Euler, and Euler -> matrix -> Euler.
        let tol_angle = 64.0 * EPS / cth;
        for (what, back) in [
            ("quat", euler_zyx_from_quat(&q)),
            ("matrix", euler_zyx_from_rotation(&r)),
        ] {
            let d = [0, 1, 2].map(|k| angle_diff(back[k], e[k]));
            if max_abs(&d) > tol_angle {
                return Err(format!(
                    "{what} round trip of {e:?}: {back:?}, off by {d:?} > {tol_angle:e}"
                ));
            }
        }

        // The quaternion, the matrix and the composition of elementary rotations agree.
        let tol_rot = 16.0 * EPS;
        let rq = q.to_rotation_matrix();
        let rc = composed(e).to_rotation_matrix();
        let d_qr = (rq.matrix() - r.matrix()).amax();
        let d_cr = (rc.matrix() - r.matrix()).amax();
        if d_qr > tol_rot || d_cr > tol_rot {
            return Err(format!(
                "{e:?}: quat vs matrix {d_qr:e}, composition vs matrix {d_cr:e}"
            ));
        }

        // Rotating a vector with the quaternion (q v q*) and with the matrix.
        let v = Vector3::from(v);
        let tol_v = 16.0 * EPS * v.norm();
        let by_q = q * v;
        let by_q_sandwich = (q.quaternion() * Quaternion::from_imag(v) * q.quaternion().conjugate()).imag();
        let d1 = (by_q - r * v).amax();
        let d2 = (by_q_sandwich - r * v).amax();
        if d1 > tol_v || d2 > tol_v {
            return Err(format!(
                "rotating {v:?} by {e:?}: q * v off by {d1:e}, q v q* off by {d2:e} > {tol_v:e}"
            ));
        }
        // The quaternion product is the composition of rotations.
        let q2 = quat_from_euler_zyx([e[2], -e[0], 0.5 * e[1]]);
        let d_prod = ((q * q2) * v - q * (q2 * v)).amax();
        if d_prod > 2.0 * tol_v {
            return Err(format!("(q q2) v vs q (q2 v) at {e:?}: {d_prod:e}"));
        }

        // Body z axis and tilt.
        let bz_e = body_z_from_euler_zyx(e);
        let bz_q = body_z(&q);
        let bz_r = r * Vector3::z();
        if (bz_e - bz_r).amax() > tol_rot || (bz_q - bz_r).amax() > tol_rot {
            return Err(format!(
                "body z at {e:?}: euler {bz_e:?}, quat {bz_q:?}, matrix {bz_r:?}"
            ));
        }
        if cos_tilt_zyx(e[0], e[1]).to_bits() != bz_e.z.to_bits() {
            return Err(format!("cos tilt {} vs body z {}", cos_tilt_zyx(e[0], e[1]), bz_e.z));
        }

        // Euler rates <-> body rates, against the definition and as an inverse pair.
        let scale = max_abs(&de).max(f64::MIN_POSITIVE);
        let w = euler_rates_to_body(e, de);
        let w_def = body_rates_by_composition(e, de);
        let d_def = (w - w_def).amax();
        if d_def > 16.0 * EPS * scale {
            return Err(format!("body rates of {de:?} at {e:?}: {w:?} vs {w_def:?}"));
        }
        let de_back = body_to_euler_rates(e, &w);
        let tol_back = 32.0 * EPS * scale / (cth * cth);
        let d_back = max_abs(&[0, 1, 2].map(|k| de_back[k] - de[k]));
        if d_back > tol_back {
            return Err(format!(
                "Euler rates {de:?} -> body -> {de_back:?} at {e:?}: {d_back:e} > {tol_back:e}"
            ));
        }
        let w_back = euler_rates_to_body(e, body_to_euler_rates(e, &w_def));
        let tol_w = 32.0 * EPS * w_def.amax().max(f64::MIN_POSITIVE) / cth;
        if (w_back - w_def).amax() > tol_w {
            return Err(format!("body {w_def:?} -> Euler -> {w_back:?} at {e:?} > {tol_w:e}"));
        }

        // The log boundary.
        let back = quat_from_wxyz(quat_to_wxyz(&q));
        if (back.coords - q.coords).amax() > 4.0 * EPS {
            return Err(format!("wxyz round trip of {q:?}: {back:?}"));
        }
        Ok(())
    }

    #[test]
    fn known_attitudes_pass_every_round_trip() {
        for e in [
            [0.0, 0.0, 0.0],
            [0.3, -0.2, 2.5],
            [-3.0, 1.4, -3.1],
            [PI, 0.0, 0.0],
            [0.0, 1.5, 0.0],
            [2.0, -1.5, 1.0],
        ] {
            check_all(e, [0.1, -0.4, 0.7], [1.0, -2.0, 0.5]).unwrap();
        }
    }

    /// Random angles over the whole range (pitch up to 86 deg), rates and vectors of any
    /// magnitude; the seed is fixed so that a failure reproduces.
    #[test]
    fn random_attitudes_pass_every_round_trip() {
        let config = Config {
            cases: 2000,
            failure_persistence: None,
            ..Config::default()
        };
        let mut runner = TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[3; 32]));
        let angle = -PI..PI;
        let pitch = -1.5..1.5;
        let mag = prop_oneof![-1e3..1e3, -1e-3..1e-3];
        let strategy = (
            (angle.clone(), pitch, angle),
            [mag.clone(), mag.clone(), mag.clone()],
            [mag.clone(), mag.clone(), mag],
        );
        runner
            .run(&strategy, |((roll, pitch, yaw), de, v)| {
                check_all([roll, pitch, yaw], de, v).map_err(TestCaseError::fail)
            })
            .unwrap();
    }

    /// Z-Y-X order: a yaw of 90 deg then a pitch of 90 deg about the new y points body x down
    /// and body y along world -x.
    #[test]
    fn order_is_yaw_then_pitch_then_roll() {
        let q = quat_from_euler_zyx([0.0, FRAC_PI_2, FRAC_PI_2]);
        let x = q * Vector3::x();
        let y = q * Vector3::y();
        assert!((x - Vector3::new(0.0, 0.0, -1.0)).amax() < 4.0 * EPS, "{x:?}");
        assert!((y - Vector3::new(-1.0, 0.0, 0.0)).amax() < 4.0 * EPS, "{y:?}");
        // A pure yaw of 90 deg: (cos 45, 0, 0, sin 45).
        let [w, i, j, k] = quat_to_wxyz(&quat_from_euler_zyx([0.0, 0.0, FRAC_PI_2]));
        assert!((w - k).abs() <= EPS && i == 0.0 && j == 0.0, "{w} {i} {j} {k}");
    }

    /// At pitch = +-90 deg the Euler rates stay finite: the cosine is replaced by +-1e-9.
    #[test]
    fn gimbal_lock_guard_keeps_euler_rates_finite() {
        let w = Vector3::new(0.1, 0.2, 0.3);
        let roll: f64 = 0.3;
        let (s, c) = roll.sin_cos();
        let lateral = s * w.y + c * w.z;
        for (pitch, sign) in [(FRAC_PI_2, 1.0), (-FRAC_PI_2, 1.0), (FRAC_PI_2 + 1e-12, -1.0)] {
            assert!(pitch.cos().abs() < GIMBAL_LOCK_COS);
            let de = body_to_euler_rates([roll, pitch, 0.1], &w);
            assert!(de.iter().all(|x| x.is_finite()), "{de:?}");
            let yaw_rate = sign * lateral / GIMBAL_LOCK_COS;
            assert!(
                (de[2] - yaw_rate).abs() <= 4.0 * EPS * yaw_rate.abs(),
                "{de:?} vs {yaw_rate}"
            );
            assert!((de[1] - (c * w.y - s * w.z)).abs() <= 4.0 * EPS, "{de:?}");
        }
        // Just outside the guard the exact inverse still holds (|cos| = 1e-8).
        let e = [roll, (1e-8f64).acos(), 0.0];
        let de = [0.1, -0.2, 1e-3];
        let back = body_to_euler_rates(e, &euler_rates_to_body(e, de));
        let cth = e[1].cos();
        for k in 0..3 {
            assert!((back[k] - de[k]).abs() <= 32.0 * EPS * 0.2 / (cth * cth), "{back:?}");
        }
    }

    #[test]
    fn tilt_of_known_attitudes() {
        // Yaw does not tilt.
        assert_eq!(tilt(&quat_from_euler_zyx([0.0, 0.0, 2.0])), 0.0);
        // A pure roll or pitch tilts by its magnitude; upside down is pi.
        for a in [0.3, -1.2, 2.5] {
            let t = tilt(&quat_from_euler_zyx([a, 0.0, 0.7]));
            assert!(
                (t - f64::abs(a)).abs() <= 16.0 * EPS / f64::abs(a).sin(),
                "roll {a}: {t}"
            );
            let t = tilt(&quat_from_euler_zyx([0.0, a, -0.7]));
            assert!(
                (t - f64::abs(a)).abs() <= 16.0 * EPS / f64::abs(a).sin(),
                "pitch {a}: {t}"
            );
        }
        assert!(
            (tilt(&quat_from_euler_zyx([PI, 0.0, 0.0])) - PI).abs() <= 1e-7,
            "upside down"
        );
        // Roll 0.3, pitch 0.4: cos(tilt) = cos 0.3 cos 0.4.
        let expected = (0.3f64.cos() * 0.4f64.cos()).acos();
        let t = tilt(&quat_from_euler_zyx([0.3, 0.4, 2.0]));
        assert!((t - expected).abs() <= 16.0 * EPS / expected.sin(), "{t} vs {expected}");
        // A vector a few ulps longer than 1 along z is not NaN.
        assert_eq!(tilt_of_axis(&Vector3::new(0.0, 0.0, 1.0 + 2.0 * EPS)), 0.0);
        assert_eq!(tilt_of_axis(&Vector3::new(0.0, 0.0, -1.0 - 2.0 * EPS)), PI);
    }

    #[test]
    fn damaged_quaternion_arrays_give_the_identity_or_normalise() {
        for bad in [
            [0.0; 4],
            [f64::NAN, 0.0, 0.0, 0.0],
            [f64::INFINITY, 1.0, 0.0, 0.0],
            [1e300, 1e300, 0.0, 0.0],
        ] {
            assert_eq!(quat_from_wxyz(bad), UnitQuaternion::identity(), "{bad:?}");
        }
        let q = quat_from_wxyz([2.0, 0.0, 0.0, 2.0]);
        let expected = quat_from_euler_zyx([0.0, 0.0, FRAC_PI_2]);
        assert!((q.coords - expected.coords).amax() <= 2.0 * EPS, "{q:?}");
    }
}
