//! `kind = "circle"`: constant speed around a circle in a coordinate plane.
//!
//! With `w = 2 pi / period_s`, `theta = w (t - start_s) + phase_rad` and the plane's axes
//! (e1, e2) (`xy`: x, y; `xz`: x, z; `yz`: y, z), the position is
//! `centre_m + radius_m (cos(theta) e1 + sin(theta) e2)`, counter-clockwise about e1 x e2.
//! Velocity `r w (-sin, cos)`, acceleration `-r w^2 (cos, sin)`, jerk `r w^3 (sin, -cos)`.
//! Before `start_s` the reference rests at the start point (theta = phase_rad); at `start_s`
//! the velocity jumps to `r w`.

use serde::{Deserialize, Serialize};

use super::{Kinematics, YawPolicy};
use crate::check::{Invalid, finite, finite3, non_negative, positive};

/// The plane a circle lies in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Plane {
    /// Horizontal (x, y).
    #[default]
    Xy,
    /// Vertical (x, z).
    Xz,
    /// Vertical (y, z).
    Yz,
}

impl Plane {
    /// Indices of the plane's axes e1, e2.
    fn axes(self) -> (usize, usize) {
        match self {
            Plane::Xy => (0, 1),
            Plane::Xz => (0, 2),
            Plane::Yz => (1, 2),
        }
    }
}

/// `[reference.trajectory]` with `kind = "circle"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CircleConfig {
    /// Centre, world frame, m.
    pub centre_m: [f64; 3],
    /// Radius, m (positive).
    pub radius_m: f64,
    /// Time of one lap, s (positive).
    pub period_s: f64,
    /// Plane of the circle.
    #[serde(default)]
    pub plane: Plane,
    /// Angle of the start point from e1 towards e2, rad.
    #[serde(default)]
    pub phase_rad: f64,
    /// When the motion starts, s.
    #[serde(default)]
    pub start_s: f64,
    /// Fixed yaw, rad.
    #[serde(default)]
    pub yaw_rad: f64,
    /// Head along the horizontal velocity instead.
    #[serde(default)]
    pub yaw_along_path: bool,
}

impl CircleConfig {
    /// The yaw options.
    pub fn yaw(&self) -> YawPolicy {
        YawPolicy {
            yaw_rad: self.yaw_rad,
            along_path: self.yaw_along_path,
        }
    }
}

/// A built circle.
#[derive(Debug, Clone)]
pub struct Circle {
    cfg: CircleConfig,
    omega_rad_s: f64,
}

impl Circle {
    /// Checks and builds; errors name `prefix.key`.
    pub fn new(cfg: &CircleConfig, prefix: &str) -> Result<Self, Invalid> {
        finite3(&format!("{prefix}.centre_m"), &cfg.centre_m)?;
        positive(format!("{prefix}.radius_m"), cfg.radius_m)?;
        positive(format!("{prefix}.period_s"), cfg.period_s)?;
        finite(format!("{prefix}.phase_rad"), cfg.phase_rad)?;
        non_negative(format!("{prefix}.start_s"), cfg.start_s)?;
        Ok(Self {
            cfg: cfg.clone(),
            omega_rad_s: std::f64::consts::TAU / cfg.period_s,
        })
    }

    /// Kinematics at `t_s`.
    pub fn at(&self, t_s: f64) -> Kinematics {
        let c = &self.cfg;
        let moving = t_s >= c.start_s;
        let w = self.omega_rad_s;
        let theta = if moving { w * (t_s - c.start_s) } else { 0.0 } + c.phase_rad;
        let (s, co) = theta.sin_cos();
        let (e1, e2) = c.plane.axes();
        let r = c.radius_m;
        let mut k = Kinematics::at_rest(c.centre_m);
        k.position_m[e1] += r * co;
        k.position_m[e2] += r * s;
        if moving {
            k.velocity_m_s[e1] = -r * w * s;
            k.velocity_m_s[e2] = r * w * co;
            k.acceleration_m_s2[e1] = -r * w * w * co;
            k.acceleration_m_s2[e2] = -r * w * w * s;
            k.jerk_m_s3[e1] = r * w * w * w * s;
            k.jerk_m_s3[e2] = -r * w * w * w * co;
        }
        k
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Path, test_util::check_derivatives};
    use super::*;

    fn circle(plane: Plane) -> Circle {
        Circle::new(
            &CircleConfig {
                centre_m: [1.0, -2.0, 1.5],
                radius_m: 2.0,
                period_s: 5.0,
                plane,
                phase_rad: 0.4,
                start_s: 1.0,
                yaw_rad: 0.0,
                yaw_along_path: false,
            },
            "t",
        )
        .expect("valid")
    }

    #[test]
    fn derivatives_match_finite_differences_and_radius_holds() {
        for plane in [Plane::Xy, Plane::Xz, Plane::Yz] {
            let c = circle(plane);
            // |d^k p / dt^k| = r w^k <= 2 (2 pi / 5)^4 < 6.
            let ts: Vec<f64> = (0..40).map(|i| 1.05 + 0.37 * i as f64).collect();
            check_derivatives(&Path::Circle(c.clone()), &ts, 6.0);
            let (e1, e2) = plane.axes();
            for &t in &ts {
                let k = c.at(t);
                let d = [
                    k.position_m[e1] - c.cfg.centre_m[e1],
                    k.position_m[e2] - c.cfg.centre_m[e2],
                ];
                assert!((d[0].hypot(d[1]) - 2.0).abs() < 1e-12);
                let speed = k.velocity_m_s.iter().map(|v| v * v).sum::<f64>().sqrt();
                assert!((speed - 2.0 * std::f64::consts::TAU / 5.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn rests_at_the_start_point_before_start_and_repeats_each_period() {
        let c = circle(Plane::Xy);
        let before = c.at(0.5);
        assert_eq!(before.velocity_m_s, [0.0; 3]);
        assert_eq!(before.position_m, c.at(1.0).position_m);
        let (a, b) = (c.at(2.3), c.at(7.3));
        for i in 0..3 {
            assert!((a.position_m[i] - b.position_m[i]).abs() < 1e-12);
            assert!((a.jerk_m_s3[i] - b.jerk_m_s3[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn bad_parameters_name_their_key() {
        let mut cfg = circle(Plane::Xy).cfg;
        cfg.radius_m = 0.0;
        assert_eq!(
            Circle::new(&cfg, "reference.trajectory").unwrap_err().key,
            "reference.trajectory.radius_m"
        );
        cfg.radius_m = 1.0;
        cfg.period_s = -1.0;
        assert_eq!(
            Circle::new(&cfg, "reference.trajectory").unwrap_err().key,
            "reference.trajectory.period_s"
        );
    }
}
