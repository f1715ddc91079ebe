//! `kind = "min_snap"`: the minimum-snap polynomial through timed waypoints (Mellinger and
//! Kumar, "Minimum snap trajectory generation and control for quadrotors", ICRA 2011).
//!
//! Formulation, each axis separately (the three share the matrix):
//! - waypoints `w_0 .. w_N` at times `t_0 < .. < t_N`; segment `i` on `[t_i, t_{i+1}]`, duration
//!   `T_i`, is a 7th-order polynomial in the normalised time `s = (t - t_i) / T_i`:
//!   `p_i(s) = sum_{k=0..7} c_{i,k} s^k`, so `d^n p / dt^n = T_i^-n d^n p_i / ds^n`;
//! - cost: the integral of the squared snap, `J = sum_i T_i^-7 c_i' H c_i` with
//!   `H_jk = j!/(j-4)! k!/(k-4)! / (j + k - 7)` for `j, k >= 4` (zero otherwise);
//! - equality constraints `A c = b`: `p_i(0) = w_i` and `p_i(1) = w_{i+1}` (2N rows); rest at
//!   both ends, velocity, acceleration and jerk zero at `t_0` and `t_N` (6 rows); at each inner
//!   waypoint the 1st to 4th time derivatives (up to snap) are continuous,
//!   `p_i^(n)(1) - (T_i / T_{i+1})^n p_{i+1}^(n)(0) = 0` (4(N-1) rows, scaled by `T_i^n`);
//! - the equality-constrained QP `min c' Q c` s.t. `A c = b` is solved through its KKT system
//!   `[2Q A'; A 0] [c; lambda] = [0; b]` with nalgebra's LU. It is non-singular: a null-space
//!   direction of `Q` is a cubic on every segment, and the rest conditions, zero waypoint
//!   offsets and continuity up to jerk force every such cubic to zero, segment by segment.
//!
//! Before `t_0` and after `t_N` the reference rests at the first and last waypoint.

use nalgebra::DMatrix;
#[cfg(test)]
use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use super::{Kinematics, YawPolicy};
use crate::check::{Invalid, finite3, non_negative};

/// Polynomial order of a segment.
const ORDER: usize = 7;
/// Coefficients per segment.
const COEFFS: usize = ORDER + 1;
/// The derivative minimised (snap).
const MIN_DERIVATIVE: usize = 4;

/// A timed waypoint of `min_snap`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MinSnapWaypoint {
    /// When the trajectory passes the waypoint, s.
    pub time_s: f64,
    /// Position, world frame, m.
    pub position_m: [f64; 3],
}

/// `[reference.trajectory]` with `kind = "min_snap"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MinSnapConfig {
    /// At least two waypoints, times strictly increasing in file order.
    pub waypoints: Vec<MinSnapWaypoint>,
    /// Fixed yaw, rad.
    #[serde(default)]
    pub yaw_rad: f64,
    /// Head along the horizontal velocity instead.
    #[serde(default)]
    pub yaw_along_path: bool,
}

impl MinSnapConfig {
    /// The yaw options.
    pub fn yaw(&self) -> YawPolicy {
        YawPolicy {
            yaw_rad: self.yaw_rad,
            along_path: self.yaw_along_path,
        }
    }
}

/// The solved piecewise polynomial.
#[derive(Debug, Clone)]
pub struct MinSnap {
    /// Waypoint times, s.
    times_s: Vec<f64>,
    /// Per segment and axis, the coefficients in normalised time.
    coeffs: Vec<[[f64; COEFFS]; 3]>,
    /// First and last waypoint, m (the rest positions outside the waypoint times).
    ends_m: [[f64; 3]; 2],
}

/// `k! / (k - n)!` (0 when n > k).
fn falling(k: usize, n: usize) -> f64 {
    if n > k {
        0.0
    } else {
        ((k - n + 1)..=k).map(|v| v as f64).product()
    }
}

/// Row of `d^n p / ds^n` at `s` (coefficients of c_0..c_7).
fn basis(n: usize, s: f64) -> [f64; COEFFS] {
    std::array::from_fn(|k| {
        if k < n {
            0.0
        } else {
            falling(k, n) * s.powi((k - n) as i32)
        }
    })
}

impl MinSnap {
    /// Checks the waypoints and solves the QP; errors name `prefix.key`.
    pub fn new(cfg: &MinSnapConfig, prefix: &str) -> Result<Self, Invalid> {
        let w = &cfg.waypoints;
        if w.len() < 2 {
            return Err(Invalid::new(
                format!("{prefix}.waypoints"),
                format!("needs at least two waypoints, got {}", w.len()),
            ));
        }
        for (i, p) in w.iter().enumerate() {
            let key = format!("{prefix}.waypoints[{i}]");
            finite3(&format!("{key}.position_m"), &p.position_m)?;
            non_negative(format!("{key}.time_s"), p.time_s)?;
            if i > 0 && p.time_s <= w[i - 1].time_s {
                return Err(Invalid::new(
                    format!("{key}.time_s"),
                    format!(
                        "waypoint times must increase strictly, got {} after {}",
                        p.time_s,
                        w[i - 1].time_s
                    ),
                ));
            }
        }
        let times_s: Vec<f64> = w.iter().map(|p| p.time_s).collect();
        let positions: Vec<[f64; 3]> = w.iter().map(|p| p.position_m).collect();
        let coeffs = solve(&times_s, &positions).ok_or_else(|| {
            Invalid::new(
                format!("{prefix}.waypoints"),
                "the minimum-snap system is singular (waypoint times too close together?)",
            )
        })?;
        let ends_m = [positions[0], positions[positions.len() - 1]];
        Ok(Self {
            times_s,
            coeffs,
            ends_m,
        })
    }

    /// Waypoint times, s.
    pub fn times_s(&self) -> &[f64] {
        &self.times_s
    }

    /// The `n`-th time derivative (n <= 7) of segment `seg` at normalised time `s`, per axis.
    pub fn segment_derivative(&self, seg: usize, n: usize, s: f64) -> [f64; 3] {
        let t = self.times_s[seg + 1] - self.times_s[seg];
        let row = basis(n, s);
        let scale = t.powi(-(n as i32));
        std::array::from_fn(|a| scale * row.iter().zip(&self.coeffs[seg][a]).map(|(r, c)| r * c).sum::<f64>())
    }

    /// Kinematics at `t_s`.
    pub fn at(&self, t_s: f64) -> Kinematics {
        let n = self.coeffs.len();
        if t_s <= self.times_s[0] {
            return Kinematics::at_rest(self.ends_m[0]);
        }
        if t_s >= self.times_s[n] {
            return Kinematics::at_rest(self.ends_m[1]);
        }
        let seg = self.times_s.partition_point(|&ti| ti <= t_s) - 1;
        let s = (t_s - self.times_s[seg]) / (self.times_s[seg + 1] - self.times_s[seg]);
        Kinematics {
            position_m: self.segment_derivative(seg, 0, s),
            velocity_m_s: self.segment_derivative(seg, 1, s),
            acceleration_m_s2: self.segment_derivative(seg, 2, s),
            jerk_m_s3: self.segment_derivative(seg, 3, s),
        }
    }
}

/// Snap cost matrix `H` of one segment in normalised time.
fn snap_cost() -> DMatrix<f64> {
    let m = MIN_DERIVATIVE;
    DMatrix::from_fn(COEFFS, COEFFS, |j, k| {
        if j < m || k < m {
            0.0
        } else {
            falling(j, m) * falling(k, m) / (j + k + 1 - 2 * m) as f64
        }
    })
}

/// The equality constraints `A c = b` (b per axis) of the formulation in the module docs.
fn constraints(times_s: &[f64], positions: &[[f64; 3]]) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = times_s.len() - 1;
    let rows = 6 * n + 2;
    let mut a = DMatrix::zeros(rows, COEFFS * n);
    let mut b = DMatrix::zeros(rows, 3);
    let mut r = 0;
    let put = |a: &mut DMatrix<f64>, r: usize, seg: usize, row: [f64; COEFFS], scale: f64| {
        for (k, v) in row.iter().enumerate() {
            a[(r, seg * COEFFS + k)] += scale * v;
        }
    };
    for seg in 0..n {
        for (s, p) in [(0.0, positions[seg]), (1.0, positions[seg + 1])] {
            put(&mut a, r, seg, basis(0, s), 1.0);
            for (ax, v) in p.iter().enumerate() {
                b[(r, ax)] = *v;
            }
            r += 1;
        }
    }
    for d in 1..MIN_DERIVATIVE {
        put(&mut a, r, 0, basis(d, 0.0), 1.0);
        put(&mut a, r + 1, n - 1, basis(d, 1.0), 1.0);
        r += 2;
    }
    for seg in 0..n.saturating_sub(1) {
        let ratio = (times_s[seg + 1] - times_s[seg]) / (times_s[seg + 2] - times_s[seg + 1]);
        for d in 1..=MIN_DERIVATIVE {
            put(&mut a, r, seg, basis(d, 1.0), 1.0);
            put(&mut a, r, seg + 1, basis(d, 0.0), -ratio.powi(d as i32));
            r += 1;
        }
    }
    debug_assert_eq!(r, rows);
    (a, b)
}

/// The block-diagonal cost `Q` (segment blocks `T_i^-7 H`).
fn cost(times_s: &[f64]) -> DMatrix<f64> {
    let n = times_s.len() - 1;
    let h = snap_cost();
    let mut q = DMatrix::zeros(COEFFS * n, COEFFS * n);
    for seg in 0..n {
        let t = times_s[seg + 1] - times_s[seg];
        let scale = t.powi(1 - 2 * MIN_DERIVATIVE as i32);
        q.view_mut((seg * COEFFS, seg * COEFFS), (COEFFS, COEFFS))
            .copy_from(&(h.clone() * scale));
    }
    q
}

/// Solves the KKT system; None when it is singular or the solution is not finite.
fn solve(times_s: &[f64], positions: &[[f64; 3]]) -> Option<Vec<[[f64; COEFFS]; 3]>> {
    let n = times_s.len() - 1;
    let vars = COEFFS * n;
    let (a, b) = constraints(times_s, positions);
    let rows = a.nrows();
    let mut kkt = DMatrix::zeros(vars + rows, vars + rows);
    kkt.view_mut((0, 0), (vars, vars)).copy_from(&(cost(times_s) * 2.0));
    kkt.view_mut((0, vars), (vars, rows)).copy_from(&a.transpose());
    kkt.view_mut((vars, 0), (rows, vars)).copy_from(&a);
    let mut rhs = DMatrix::zeros(vars + rows, 3);
    rhs.view_mut((vars, 0), (rows, 3)).copy_from(&b);
    let x = kkt.full_piv_lu().solve(&rhs)?;
    if !x.iter().all(|v| v.is_finite()) {
        return None;
    }
    Some(
        (0..n)
            .map(|seg| std::array::from_fn(|ax| std::array::from_fn(|k| x[(seg * COEFFS + k, ax)])))
            .collect(),
    )
}

/// Snap cost `J` of coefficients laid out as in the KKT system, one axis (for tests).
#[cfg(test)]
fn cost_of(times_s: &[f64], c: &DVector<f64>) -> f64 {
    (c.transpose() * cost(times_s) * c)[(0, 0)]
}

#[cfg(test)]
mod tests {
    use super::super::{Path, test_util::check_derivatives};
    use super::*;

    fn config() -> MinSnapConfig {
        let wp = |time_s, position_m| MinSnapWaypoint { time_s, position_m };
        MinSnapConfig {
            waypoints: vec![
                wp(1.0, [0.0, 0.0, 1.0]),
                wp(4.0, [2.0, 1.0, 1.5]),
                wp(6.5, [3.0, -1.0, 1.2]),
                wp(10.0, [0.0, -2.0, 1.0]),
                wp(12.0, [0.0, 0.0, 1.0]),
            ],
            yaw_rad: 0.0,
            yaw_along_path: false,
        }
    }

    #[test]
    fn passes_the_waypoints_at_their_times_and_rests_at_the_ends() {
        let cfg = config();
        let m = MinSnap::new(&cfg, "t").expect("solves");
        for w in &cfg.waypoints {
            let k = m.at(w.time_s);
            for i in 0..3 {
                assert!(
                    (k.position_m[i] - w.position_m[i]).abs() < 1e-9,
                    "{:?} vs {:?}",
                    k.position_m,
                    w
                );
            }
        }
        for t in [1.0, 12.0] {
            let k = m.at(t);
            for v in k.velocity_m_s.iter().chain(&k.acceleration_m_s2).chain(&k.jerk_m_s3) {
                assert!(v.abs() < 1e-9, "at {t}: {k:?}");
            }
        }
        assert_eq!(m.at(0.0), Kinematics::at_rest([0.0, 0.0, 1.0]));
        assert_eq!(m.at(20.0).velocity_m_s, [0.0; 3]);
    }

    #[test]
    fn derivatives_up_to_snap_are_continuous_at_inner_waypoints() {
        let m = MinSnap::new(&config(), "t").expect("solves");
        for seg in 0..m.coeffs.len() - 1 {
            for n in 1..=4 {
                let (l, r) = (m.segment_derivative(seg, n, 1.0), m.segment_derivative(seg + 1, n, 0.0));
                for i in 0..3 {
                    assert!(
                        (l[i] - r[i]).abs() < 1e-8 * (1.0 + l[i].abs()),
                        "seg {seg} n {n}: {l:?} {r:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let m = MinSnap::new(&config(), "t").expect("solves");
        let ts: Vec<f64> = m
            .times_s()
            .windows(2)
            .flat_map(|w| [0.2, 0.5, 0.8].map(|f| w[0] + f * (w[1] - w[0])))
            .collect();
        // The solved snap stays below 10 m/s^4 on these few-metre, few-second segments.
        let snap = ts
            .iter()
            .map(|&t| {
                let seg = m.times_s.partition_point(|&ti| ti <= t) - 1;
                let s = (t - m.times_s[seg]) / (m.times_s[seg + 1] - m.times_s[seg]);
                m.segment_derivative(seg, 4, s)
                    .iter()
                    .fold(0.0f64, |a, v| a.max(v.abs()))
            })
            .fold(0.0, f64::max);
        assert!(snap < 10.0, "{snap}");
        check_derivatives(&Path::MinSnap(m), &ts, 10.0);
    }

    /// One segment with rest at both ends is the unique degree-7 polynomial
    /// `35 s^4 - 84 s^5 + 70 s^6 - 20 s^7` of the displacement.
    #[test]
    fn a_single_segment_is_the_rest_to_rest_septic() {
        let cfg = MinSnapConfig {
            waypoints: vec![
                MinSnapWaypoint {
                    time_s: 0.0,
                    position_m: [0.0, 1.0, 2.0],
                },
                MinSnapWaypoint {
                    time_s: 3.0,
                    position_m: [3.0, -1.0, 2.0],
                },
            ],
            yaw_rad: 0.0,
            yaw_along_path: false,
        };
        let m = MinSnap::new(&cfg, "t").expect("solves");
        for i in 0..=30 {
            let s = i as f64 / 30.0;
            let f = 35.0 * s.powi(4) - 84.0 * s.powi(5) + 70.0 * s.powi(6) - 20.0 * s.powi(7);
            let p = m.at(3.0 * s).position_m;
            assert!((p[0] - 3.0 * f).abs() < 1e-9 && (p[1] - (1.0 - 2.0 * f)).abs() < 1e-9 && p[2] == 2.0);
        }
    }

    /// The solution minimises the snap cost: moving along any direction that keeps the
    /// constraints (the null space of A) raises J.
    #[test]
    fn perturbations_that_keep_the_constraints_raise_the_snap_cost() {
        let cfg = config();
        let m = MinSnap::new(&cfg, "t").expect("solves");
        let times = m.times_s().to_vec();
        let positions: Vec<[f64; 3]> = cfg.waypoints.iter().map(|w| w.position_m).collect();
        let (a, _) = constraints(&times, &positions);
        let c = DVector::from_iterator(m.coeffs.len() * COEFFS, m.coeffs.iter().flat_map(|s| s[0]));
        let j0 = cost_of(&times, &c);
        // A padded with zero rows to a square matrix: its right singular vectors with zero
        // singular values span the null space of A.
        let mut square = DMatrix::zeros(a.ncols(), a.ncols());
        square.view_mut((0, 0), (a.nrows(), a.ncols())).copy_from(&a);
        let svd = square.svd(false, true);
        let v_t = svd.v_t.as_ref().expect("v");
        let null: Vec<DVector<f64>> = (0..a.ncols())
            .filter(|&i| svd.singular_values[i] < 1e-9)
            .map(|i| v_t.row(i).transpose())
            .collect();
        // A is full row rank: the null space has 8N - (6N + 2) dimensions.
        assert_eq!(null.len(), 2 * (times.len() - 1) - 2);
        for z in &null {
            assert!((&a * z).norm() < 1e-9);
            for eps in [1e-3, -1e-3] {
                let j = cost_of(&times, &(&c + z * eps));
                assert!(j > j0, "J {j} <= J0 {j0}");
            }
        }
    }

    #[test]
    fn bad_waypoints_name_their_key() {
        let mut cfg = config();
        cfg.waypoints[2].time_s = 4.0;
        let e = MinSnap::new(&cfg, "reference.trajectory").unwrap_err();
        assert_eq!(e.key, "reference.trajectory.waypoints[2].time_s");
        assert!(e.reason.contains("increase strictly"), "{}", e.reason);
        cfg.waypoints.truncate(1);
        assert_eq!(MinSnap::new(&cfg, "r").unwrap_err().key, "r.waypoints");
    }
}
