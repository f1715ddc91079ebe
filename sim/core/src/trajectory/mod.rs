//! Smooth references with feed-forward: `[reference.trajectory]`.
//!
//! Each kind gives the world-frame position, velocity, acceleration and jerk at any time, in
//! closed form (`circle`, `figure_eight`) or from its polynomial (`min_snap`); the yaw is fixed
//! (`yaw_rad`) or along the path (`yaw_along_path = true`: the heading of the horizontal
//! velocity, `atan2(vy, vx)`, with rate `(vx ay - vy ax) / (vx^2 + vy^2)`; below
//! [`ALONG_PATH_MIN_SPEED_M_S`] the last heading is held, or `yaw_rad` before any). The yaw is
//! unwrapped in time, so it stays continuous over laps.
//!
//! A trajectory defines the whole reference: before its start it holds its start point at rest,
//! and `reference.initial` is not used. It cannot be combined with `reference.steps` or
//! `reference.waypoints` (rejected at load: the two would disagree on what the derivatives are).

mod circle;
mod figure_eight;
mod min_snap;

use quadsim_controllers::Reference;
use quadsim_controllers::frames::wrap_pi;
use serde::{Deserialize, Serialize};

pub use circle::{Circle, CircleConfig, Plane};
pub use figure_eight::{FigureEight, FigureEightConfig};
pub use min_snap::{MinSnap, MinSnapConfig, MinSnapWaypoint};

/// Below this horizontal speed, m/s, an along-path yaw holds its last heading.
pub const ALONG_PATH_MIN_SPEED_M_S: f64 = 1e-3;

/// Position and its first three time derivatives, world frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Kinematics {
    /// Position, m.
    pub position_m: [f64; 3],
    /// Velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Acceleration, m/s^2.
    pub acceleration_m_s2: [f64; 3],
    /// Jerk, m/s^3.
    pub jerk_m_s3: [f64; 3],
}

impl Kinematics {
    /// At rest at `position_m`.
    pub fn at_rest(position_m: [f64; 3]) -> Self {
        Self {
            position_m,
            ..Default::default()
        }
    }
}

/// `[reference.trajectory]`: the kind and its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TrajectoryConfig {
    /// A circle at constant speed.
    Circle(CircleConfig),
    /// A lemniscate of Gerono (figure eight) in a horizontal plane.
    FigureEight(FigureEightConfig),
    /// A minimum-snap piecewise polynomial through timed waypoints (Mellinger and Kumar 2011).
    MinSnap(MinSnapConfig),
}

/// Yaw options shared by the kinds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct YawPolicy {
    /// The fixed yaw (or the along-path yaw before the vehicle first moves), rad.
    pub yaw_rad: f64,
    /// Head along the horizontal velocity.
    pub along_path: bool,
}

/// A built trajectory.
#[derive(Debug, Clone)]
pub enum Path {
    /// See [`Circle`].
    Circle(Circle),
    /// See [`FigureEight`].
    FigureEight(FigureEight),
    /// See [`MinSnap`].
    MinSnap(MinSnap),
}

impl Path {
    /// Kinematics at `t_s`.
    pub fn at(&self, t_s: f64) -> Kinematics {
        match self {
            Path::Circle(c) => c.at(t_s),
            Path::FigureEight(f) => f.at(t_s),
            Path::MinSnap(m) => m.at(t_s),
        }
    }
}

impl TrajectoryConfig {
    /// Checks the parameters; errors name the dotted key under `prefix`.
    pub fn validate(&self, prefix: &str) -> Result<(), crate::check::Invalid> {
        self.build(prefix).map(|_| ())
    }

    /// Builds the trajectory (solving the min-snap problem); errors as [`Self::validate`].
    pub fn build(&self, prefix: &str) -> Result<Follower, crate::check::Invalid> {
        let (path, yaw) = match self {
            TrajectoryConfig::Circle(c) => (Path::Circle(Circle::new(c, prefix)?), c.yaw()),
            TrajectoryConfig::FigureEight(f) => (Path::FigureEight(FigureEight::new(f, prefix)?), f.yaw()),
            TrajectoryConfig::MinSnap(m) => (Path::MinSnap(MinSnap::new(m, prefix)?), m.yaw()),
        };
        crate::check::finite(format!("{prefix}.yaw_rad"), yaw.yaw_rad)?;
        Ok(Follower {
            path,
            yaw,
            last_yaw: None,
        })
    }
}

/// A trajectory read forward in time: adds the yaw (unwrapped, holding the heading at rest).
#[derive(Debug, Clone)]
pub struct Follower {
    path: Path,
    yaw: YawPolicy,
    last_yaw: Option<f64>,
}

impl Follower {
    /// The trajectory's kinematics without yaw.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The reference at `t_s`; the yaw unwrapping assumes times do not decrease between calls.
    pub fn advance(&mut self, t_s: f64) -> Reference {
        let k = self.path.at(t_s);
        let (mut yaw, mut yaw_rate) = (self.yaw.yaw_rad, 0.0);
        if self.yaw.along_path {
            let [vx, vy, _] = k.velocity_m_s;
            let [ax, ay, _] = k.acceleration_m_s2;
            let speed2 = vx * vx + vy * vy;
            if speed2 > ALONG_PATH_MIN_SPEED_M_S * ALONG_PATH_MIN_SPEED_M_S {
                let heading = vy.atan2(vx);
                yaw = match self.last_yaw {
                    Some(last) => last + wrap_pi(heading - last),
                    None => heading,
                };
                yaw_rate = (vx * ay - vy * ax) / speed2;
            } else if let Some(last) = self.last_yaw {
                yaw = last;
            }
            self.last_yaw = Some(yaw);
        }
        Reference {
            position_m: k.position_m,
            yaw_rad: yaw,
            velocity_m_s: k.velocity_m_s,
            acceleration_m_s2: k.acceleration_m_s2,
            jerk_m_s3: k.jerk_m_s3,
            yaw_rate_rad_s: yaw_rate,
        }
    }
}

#[cfg(test)]
pub(crate) mod test_util {
    use super::{Kinematics, Path};

    /// Checks velocity, acceleration and jerk against central differences of the level below
    /// at the times `ts`. With step h the central difference's error is (h^2 / 6) times the
    /// next derivative; `scale` bounds the derivatives (m/s^k), so the tolerance is
    /// `scale h^2` plus round-off `scale * 1e-9 / h`.
    pub fn check_derivatives(path: &Path, ts: &[f64], scale: f64) {
        let h = 1e-4;
        let tol = scale * (h * h + 1e-9 / h);
        for &t in ts {
            let k = path.at(t);
            let (a, b) = (path.at(t - h), path.at(t + h));
            let levels = |k: &Kinematics| [k.position_m, k.velocity_m_s, k.acceleration_m_s2, k.jerk_m_s3];
            let (la, lb, lk) = (levels(&a), levels(&b), levels(&k));
            for d in 0..3 {
                for i in 0..3 {
                    let fd = (lb[d][i] - la[d][i]) / (2.0 * h);
                    let an = lk[d + 1][i];
                    assert!(
                        (fd - an).abs() <= tol,
                        "derivative {} axis {i} at t = {t}: analytic {an}, difference {fd}, tol {tol}",
                        d + 1
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn along_path_yaw_is_unwrapped_over_laps_and_its_rate_matches() {
        let cfg: TrajectoryConfig = toml::from_str(
            "kind = \"circle\"\ncentre_m = [0.0, 0.0, 1.0]\nradius_m = 1.0\nperiod_s = 4.0\nyaw_along_path = true",
        )
        .expect("parses");
        let mut f = cfg.build("reference.trajectory").expect("builds");
        let dt = 0.01;
        let mut last = f.advance(0.0);
        for i in 1..=1000 {
            let r = f.advance(i as f64 * dt);
            // Counter-clockwise at 2 pi / 4 rad/s: the heading increases at that rate, no jumps.
            let fd = (r.yaw_rad - last.yaw_rad) / dt;
            assert!((fd - std::f64::consts::TAU / 4.0).abs() < 1e-9, "at step {i}: {fd}");
            assert!((r.yaw_rate_rad_s - std::f64::consts::TAU / 4.0).abs() < 1e-9);
            last = r;
        }
        // Starting at phase 0 heading +y (pi / 2), after 10 s = 2.5 laps.
        let expected = std::f64::consts::FRAC_PI_2 + 2.5 * std::f64::consts::TAU;
        assert!((last.yaw_rad - expected).abs() < 1e-9, "{}", last.yaw_rad);
    }

    #[test]
    fn unknown_kind_and_keys_are_rejected() {
        assert!(toml::from_str::<TrajectoryConfig>("kind = \"spiral\"").is_err());
        let e = toml::from_str::<TrajectoryConfig>(
            "kind = \"circle\"\ncentre_m = [0.0, 0.0, 1.0]\nradius_m = 1.0\nperiod_s = 4.0\nradius = 2.0",
        )
        .expect_err("unknown key");
        assert!(e.to_string().contains("radius"), "{e}");
    }
}
