//! `kind = "figure_eight"`: a lemniscate of Gerono in a horizontal plane.
//!
//! With `w = 2 pi / period_s` and `tau = t - start_s`, the position is
//! `x = cx + a_x sin(w tau)`, `y = cy + a_y sin(2 w tau)`, `z = cz`, where
//! `half_size_m = [a_x, a_y]` are the half-extents along x and y. With `a_y = a_x / 2` this is
//! the lemniscate of Gerono `x^4 = a^2 (x^2 - y^2)` exactly (`y = a sin(u) cos(u)`); other
//! ratios stretch it along y. One lap per period: the y lobes run at twice the frequency of x,
//! so the loop must follow `2 w` on y. The path crosses the centre at tau = 0 heading +x (and
//! +y); before `start_s` the reference rests at the centre, and at `start_s` the velocity jumps
//! to `(a_x w, 2 a_y w)`.

use serde::{Deserialize, Serialize};

use super::{Kinematics, YawPolicy};
use crate::check::{Invalid, finite3, non_negative, positive};

/// `[reference.trajectory]` with `kind = "figure_eight"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FigureEightConfig {
    /// Centre (the crossing point), world frame, m.
    pub centre_m: [f64; 3],
    /// Half-extents along x and y, m (positive).
    pub half_size_m: [f64; 2],
    /// Time of one lap (both lobes), s (positive).
    pub period_s: f64,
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

impl FigureEightConfig {
    /// The yaw options.
    pub fn yaw(&self) -> YawPolicy {
        YawPolicy {
            yaw_rad: self.yaw_rad,
            along_path: self.yaw_along_path,
        }
    }
}

/// A built figure eight.
#[derive(Debug, Clone)]
pub struct FigureEight {
    cfg: FigureEightConfig,
    omega_rad_s: f64,
}

/// Value and first three derivatives of `a sin(w tau)`.
fn sine(a: f64, w: f64, tau: f64) -> [f64; 4] {
    let (s, c) = (w * tau).sin_cos();
    [a * s, a * w * c, -a * w * w * s, -a * w * w * w * c]
}

impl FigureEight {
    /// Checks and builds; errors name `prefix.key`.
    pub fn new(cfg: &FigureEightConfig, prefix: &str) -> Result<Self, Invalid> {
        finite3(&format!("{prefix}.centre_m"), &cfg.centre_m)?;
        for (i, a) in cfg.half_size_m.iter().enumerate() {
            positive(format!("{prefix}.half_size_m[{i}]"), *a)?;
        }
        positive(format!("{prefix}.period_s"), cfg.period_s)?;
        non_negative(format!("{prefix}.start_s"), cfg.start_s)?;
        Ok(Self {
            cfg: cfg.clone(),
            omega_rad_s: std::f64::consts::TAU / cfg.period_s,
        })
    }

    /// Kinematics at `t_s`.
    pub fn at(&self, t_s: f64) -> Kinematics {
        let c = &self.cfg;
        let mut k = Kinematics::at_rest(c.centre_m);
        if t_s < c.start_s {
            return k;
        }
        let tau = t_s - c.start_s;
        let w = self.omega_rad_s;
        for (axis, d) in [sine(c.half_size_m[0], w, tau), sine(c.half_size_m[1], 2.0 * w, tau)]
            .into_iter()
            .enumerate()
        {
            k.position_m[axis] += d[0];
            k.velocity_m_s[axis] = d[1];
            k.acceleration_m_s2[axis] = d[2];
            k.jerk_m_s3[axis] = d[3];
        }
        k
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Path, test_util::check_derivatives};
    use super::*;

    fn eight(half: [f64; 2]) -> FigureEight {
        FigureEight::new(
            &FigureEightConfig {
                centre_m: [0.5, 0.0, 1.0],
                half_size_m: half,
                period_s: 8.0,
                start_s: 2.0,
                yaw_rad: 0.0,
                yaw_along_path: false,
            },
            "t",
        )
        .expect("valid")
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let f = eight([2.0, 1.0]);
        // |d^k y / dt^k| <= a_y (2 w)^k, 4 w = pi: at most pi^4 / 16 < 7 up to snap.
        let ts: Vec<f64> = (0..50).map(|i| 2.05 + 0.29 * i as f64).collect();
        check_derivatives(&Path::FigureEight(f), &ts, 7.0);
    }

    #[test]
    fn with_half_height_it_is_the_lemniscate_of_gerono() {
        let a = 2.0;
        let f = eight([a, a / 2.0]);
        for i in 0..200 {
            let k = f.at(2.0 + i as f64 * 0.04);
            let (x, y) = (k.position_m[0] - 0.5, k.position_m[1]);
            // x^4 = a^2 (x^2 - y^2)
            assert!((x.powi(4) - a * a * (x * x - y * y)).abs() < 1e-12, "{x} {y}");
            assert_eq!(k.position_m[2], 1.0);
        }
        // Back at the centre after a lap, at rest before the start.
        let lap = f.at(10.0).position_m;
        assert!((lap[0] - 0.5).abs() < 1e-12 && lap[1].abs() < 1e-12);
        assert_eq!(f.at(1.0), Kinematics::at_rest([0.5, 0.0, 1.0]));
    }

    #[test]
    fn bad_sizes_name_their_key() {
        let mut cfg = eight([1.0, 1.0]).cfg;
        cfg.half_size_m[1] = -1.0;
        assert_eq!(FigureEight::new(&cfg, "r").unwrap_err().key, "r.half_size_m[1]");
        cfg.half_size_m[1] = 1.0;
        cfg.period_s = 0.0;
        assert_eq!(FigureEight::new(&cfg, "r").unwrap_err().key, "r.period_s");
    }
}
