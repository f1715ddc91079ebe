//! The mixer: body wrench to rotor speeds, for any rotor count and geometry.
//!
//! # Convention
//!
//! The wrench is `[U1, U2, U3, U4]` = [total thrust along body +z (N), torque about body x, y, z
//! (N m)] about the centre of mass; body frame x forward, y left, z up. Rotor `i` at position
//! `r_i` (body frame, m, relative to the centre of mass) with unit thrust axis `a_i` produces the
//! force `kf_i w_i^2 a_i` at `r_i` and the reaction (drag) torque `s_i km_i w_i^2 a_i`, where `w_i`
//! is its speed (rad/s) and the spin sign `s_i` is -1 for a counter-clockwise rotor (seen from
//! above) and +1 for a clockwise one (the [`Spin::reaction_sign`] of the airframe loader).
//!
//! The wrench is linear in `x_i = w_i^2`: `U = B x` with the 4 x N allocation matrix whose column
//! `i` is `[kf a_z, (r x kf a)_x + s km a_x, (r x kf a)_y + s km a_y, (r x kf a)_z + s km a_z]`.
//! For a tilted rotor (axis not along body z) the thrust row takes only the body-z component of
//! its force; the x and y force components are not allocated (the mixer neither cancels nor
//! uses them), so a tilted airframe sees them as side forces in the plant.
//!
//! For the paper's '+' airframe this is eq. (2): `U2 = (F4 - F2) L`, `U3 = (F1 - F3) L`,
//! `U4 = -tau1 + tau2 - tau3 + tau4`.
//!
//! # Inverse and saturation
//!
//! [`Mixer::mix`] uses the minimum-norm solution in `w^2` space, `x = P U`, with the
//! pseudo-inverse `P` (N x 4) computed once in [`Mixer::new`]; each call is allocation-free and
//! costs a few passes over the rotors. When `P U` leaves the box `[min^2, max^2]` of some rotor,
//! the demand is reduced in this priority order (thrust first, then roll/pitch, then yaw):
//!
//! 1. `x_a = P [U1, U2, U3, 0]` and `x_y = P [0, 0, 0, U4]`. If `x_a` is feasible, keep the
//!    largest `k` in [0, 1] with `x_a + k x_y` feasible for every rotor (closed form per rotor):
//!    thrust, roll and pitch are kept exactly, yaw is scaled by `k`.
//! 2. Otherwise `x_t = P [U1, 0, 0, 0]` and `x_rp = P [0, U2, U3, 0]`. If `x_t` is feasible, keep
//!    the largest `c` in [0, 1] with `x_t + c x_rp` feasible (roll and pitch scaled together, so
//!    the direction of the attitude torque is kept), then apply step 1 on top of the scaled
//!    attitude: `x = x_t + c x_rp + k x_y` with the largest feasible `k` (usually 0, since some
//!    rotor is at a limit, but yaw is kept when the limiting rotors allow it). If even `x_t` is
//!    infeasible (the thrust itself is out of range), `c = k = 0`.
//! 3. Finally each `w^2` is clamped to `[min^2, max^2]` (this only acts when the thrust itself is
//!    out of range, or by rounding) and `w = sqrt(w^2)`.
//!
//! [`Saturation::saturated`] is set when anything was scaled or clamped.
//!
//! [`Spin::reaction_sign`]: crate::airframe::Spin::reaction_sign

use nalgebra::DMatrix;
use thiserror::Error;

use crate::airframe::Rotor;

/// Relative tolerance for the numerical rank of the (row-normalised) allocation matrix.
const RANK_TOL: f64 = 1e-10;
/// Relative tolerance of the feasibility test, as a fraction of `max^2` of the rotor.
const FEAS_TOL: f64 = 1e-12;
/// Pseudo-inverse entries below this fraction of their column's largest entry are set to zero
/// (rounding noise that would otherwise stop a rotor sitting exactly at a limit).
const PINV_CLEAN_TOL: f64 = 1e-12;

/// One rotor as the mixer sees it (body frame, relative to the centre of mass).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorSpec {
    /// Hub position relative to the centre of mass, body frame, m.
    pub position_m: [f64; 3],
    /// Thrust axis, body frame (normalised by [`Mixer::new`]; must be non-zero).
    pub axis: [f64; 3],
    /// Reaction-torque sign: -1 for a counter-clockwise rotor (seen from above), +1 for clockwise.
    pub spin_sign: f64,
    /// Thrust coefficient `kf`, N per (rad/s)^2 (thrust `kf w^2`).
    pub thrust_coeff_n_s2: f64,
    /// Drag-torque coefficient `km`, N m per (rad/s)^2 (reaction torque `km w^2`).
    pub torque_coeff_nm_s2: f64,
    /// Minimum rotor speed, rad/s (>= 0).
    pub min_speed_rad_s: f64,
    /// Maximum rotor speed, rad/s (> minimum).
    pub max_speed_rad_s: f64,
}

impl RotorSpec {
    /// The spec of an airframe rotor, with its position made relative to the centre of mass
    /// `com_m` (m, body frame; [`crate::airframe::Airframe::com_m`]).
    pub fn from_airframe(rotor: &Rotor, com_m: [f64; 3]) -> Self {
        let p = rotor.position_m;
        Self {
            position_m: [p[0] - com_m[0], p[1] - com_m[1], p[2] - com_m[2]],
            axis: rotor.axis,
            spin_sign: rotor.spin.reaction_sign(),
            thrust_coeff_n_s2: rotor.thrust_coeff_n_s2,
            torque_coeff_nm_s2: rotor.torque_coeff_nm_s2,
            min_speed_rad_s: rotor.min_speed_rad_s,
            max_speed_rad_s: rotor.max_speed_rad_s,
        }
    }
}

/// Why a set of rotors cannot be mixed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum MixerError {
    /// A field of a rotor is NaN or infinite.
    #[error("rotor {index}: `{field}` is not finite")]
    NonFinite {
        /// Rotor index (0-based).
        index: usize,
        /// Field name.
        field: &'static str,
    },
    /// The thrust axis has zero length.
    #[error("rotor {index}: the thrust axis has zero length")]
    ZeroAxis {
        /// Rotor index (0-based).
        index: usize,
    },
    /// The spin sign is neither -1 nor +1.
    #[error("rotor {index}: spin_sign = {value}, expected -1 (counter-clockwise) or +1 (clockwise)")]
    BadSpinSign {
        /// Rotor index (0-based).
        index: usize,
        /// The value given.
        value: f64,
    },
    /// A thrust or torque coefficient is zero or negative.
    #[error("rotor {index}: `{field}` = {value} must be > 0")]
    NonPositiveCoefficient {
        /// Rotor index (0-based).
        index: usize,
        /// Field name.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// The speed range is not `0 <= min < max`.
    #[error("rotor {index}: speed range [{min_rad_s}, {max_rad_s}] rad/s, expected 0 <= min < max")]
    BadSpeedRange {
        /// Rotor index (0-based).
        index: usize,
        /// Minimum speed given, rad/s.
        min_rad_s: f64,
        /// Maximum speed given, rad/s.
        max_rad_s: f64,
    },
    /// The allocation matrix has rank < 4: thrust, roll, pitch and yaw cannot be controlled
    /// independently.
    #[error(
        "allocation matrix of {rotor_count} rotors has rank {rank} < 4: thrust, roll, pitch and yaw \
         cannot be controlled independently"
    )]
    RankDeficient {
        /// Number of rotors.
        rotor_count: usize,
        /// Numerical rank of the allocation matrix.
        rank: usize,
    },
}

/// What [`Mixer::mix`] had to give up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saturation {
    /// True when the demand was scaled or a rotor speed was clamped (the produced wrench differs
    /// from the demand), or the demand had a non-finite component (treated as 0).
    pub saturated: bool,
    /// Fraction of the yaw torque U4 kept, in [0, 1] (1 when U4 = 0).
    pub yaw_scale: f64,
    /// Fraction of the roll/pitch torques U2, U3 kept (both scaled alike), in [0, 1] (1 when
    /// U2 = U3 = 0).
    pub attitude_scale: f64,
}

/// Precomputed per-rotor data.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RotorRow {
    /// Column of the allocation matrix: wrench per unit `w^2`, [N, N m, N m, N m] / (rad/s)^2.
    alloc: [f64; 4],
    /// Row of the pseudo-inverse: `w^2` per unit wrench component, (rad/s)^2 / [N, N m, N m, N m].
    pinv: [f64; 4],
    /// `min^2`, (rad/s)^2.
    lo_w2: f64,
    /// `max^2`, (rad/s)^2.
    hi_w2: f64,
    /// Feasibility tolerance, (rad/s)^2.
    tol_w2: f64,
    /// Minimum speed, rad/s.
    min_rad_s: f64,
    /// Maximum speed, rad/s.
    max_rad_s: f64,
}

impl RotorRow {
    fn feasible(&self, x_w2: f64) -> bool {
        x_w2 >= self.lo_w2 - self.tol_w2 && x_w2 <= self.hi_w2 + self.tol_w2
    }

    /// Largest `s` in [0, 1] with `base + s dir` within `[lo, hi]` for this rotor.
    fn ray_limit(&self, base_w2: f64, dir_w2: f64) -> f64 {
        if dir_w2 > 0.0 {
            ((self.hi_w2 - base_w2) / dir_w2).clamp(0.0, 1.0)
        } else if dir_w2 < 0.0 {
            ((self.lo_w2 - base_w2) / dir_w2).clamp(0.0, 1.0)
        } else {
            1.0
        }
    }

    /// `x_w2` clamped to `[lo, hi]` (NaN goes to `lo`).
    fn clamp(&self, x_w2: f64) -> f64 {
        if x_w2 >= self.lo_w2 {
            x_w2.min(self.hi_w2)
        } else {
            self.lo_w2
        }
    }
}

/// Allocation from a body wrench to the speeds of N rotors, and back. See the module docs for
/// the convention and the saturation priority.
#[derive(Debug, Clone, PartialEq)]
pub struct Mixer {
    rows: Vec<RotorRow>,
    max_thrust_n: f64,
    torque_limits_nm: [f64; 3],
}

fn check_finite(index: usize, field: &'static str, values: &[f64]) -> Result<(), MixerError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(MixerError::NonFinite { index, field })
    }
}

fn check_rotor(index: usize, r: &RotorSpec) -> Result<(), MixerError> {
    check_finite(index, "position_m", &r.position_m)?;
    check_finite(index, "axis", &r.axis)?;
    check_finite(index, "spin_sign", &[r.spin_sign])?;
    check_finite(index, "thrust_coeff_n_s2", &[r.thrust_coeff_n_s2])?;
    check_finite(index, "torque_coeff_nm_s2", &[r.torque_coeff_nm_s2])?;
    check_finite(index, "min_speed_rad_s", &[r.min_speed_rad_s])?;
    check_finite(index, "max_speed_rad_s", &[r.max_speed_rad_s])?;
    if r.axis.iter().map(|a| a * a).sum::<f64>() == 0.0 {
        return Err(MixerError::ZeroAxis { index });
    }
    if r.spin_sign != 1.0 && r.spin_sign != -1.0 {
        return Err(MixerError::BadSpinSign {
            index,
            value: r.spin_sign,
        });
    }
    for (field, value) in [
        ("thrust_coeff_n_s2", r.thrust_coeff_n_s2),
        ("torque_coeff_nm_s2", r.torque_coeff_nm_s2),
    ] {
        if value <= 0.0 {
            return Err(MixerError::NonPositiveCoefficient { index, field, value });
        }
    }
    if r.min_speed_rad_s < 0.0 || r.max_speed_rad_s <= r.min_speed_rad_s {
        return Err(MixerError::BadSpeedRange {
            index,
            min_rad_s: r.min_speed_rad_s,
            max_rad_s: r.max_speed_rad_s,
        });
    }
    Ok(())
}

/// Column of the allocation matrix for one (validated) rotor.
fn allocation_column(r: &RotorSpec) -> [f64; 4] {
    let n = r.axis.iter().map(|a| a * a).sum::<f64>().sqrt();
    let a = r.axis.map(|c| c / n);
    let f = a.map(|c| r.thrust_coeff_n_s2 * c);
    let p = r.position_m;
    let moment = [
        p[1] * f[2] - p[2] * f[1],
        p[2] * f[0] - p[0] * f[2],
        p[0] * f[1] - p[1] * f[0],
    ];
    let drag = r.spin_sign * r.torque_coeff_nm_s2;
    [
        f[2],
        moment[0] + drag * a[0],
        moment[1] + drag * a[1],
        moment[2] + drag * a[2],
    ]
}

impl Mixer {
    /// Builds the mixer: validates the rotors, forms the allocation matrix and its pseudo-inverse.
    ///
    /// Errors if a rotor field is non-finite, an axis is zero, a spin sign is not +-1, a
    /// coefficient is not positive, the speed range is not `0 <= min < max`, or the allocation
    /// matrix has rank < 4 (fewer than 4 rotors, or a geometry that cannot control thrust, roll,
    /// pitch and yaw independently).
    pub fn new(rotors: &[RotorSpec]) -> Result<Self, MixerError> {
        for (i, r) in rotors.iter().enumerate() {
            check_rotor(i, r)?;
        }
        let n = rotors.len();
        let cols: Vec<[f64; 4]> = rotors.iter().map(allocation_column).collect();
        let rank_deficient = |rank| MixerError::RankDeficient { rotor_count: n, rank };
        if n < 4 {
            // The rank is at most n; report the actual one for the message.
            let rank = if n == 0 {
                0
            } else {
                numerical_rank(&row_normalised(&cols).0)
            };
            return Err(rank_deficient(rank));
        }
        // Rows have different units (N vs N m) and scales (kf vs km): normalise each row by its
        // largest entry before the rank test and the SVD. The minimum-norm solution of B x = U
        // does not depend on this row scaling (B full row rank), so P = P_n S^-1.
        let (b_n, scale) = row_normalised(&cols);
        let svd = b_n.svd(true, true);
        let s_max = svd.singular_values.max();
        let rank = svd.singular_values.iter().filter(|&&s| s > RANK_TOL * s_max).count();
        if rank < 4 || s_max == 0.0 {
            return Err(rank_deficient(rank));
        }
        let p_n = svd.pseudo_inverse(RANK_TOL * s_max).map_err(|_| rank_deficient(rank))?;
        let mut pinv: Vec<[f64; 4]> = (0..n)
            .map(|i| std::array::from_fn(|j| p_n[(i, j)] / scale[j]))
            .collect();
        for j in 0..4 {
            let big = pinv.iter().map(|p| p[j].abs()).fold(0.0, f64::max);
            for p in &mut pinv {
                if p[j].abs() < PINV_CLEAN_TOL * big {
                    p[j] = 0.0;
                }
            }
        }
        let rows: Vec<RotorRow> = rotors
            .iter()
            .zip(cols.iter().zip(&pinv))
            .map(|(r, (&alloc, &pinv))| {
                let hi_w2 = r.max_speed_rad_s * r.max_speed_rad_s;
                RotorRow {
                    alloc,
                    pinv,
                    lo_w2: r.min_speed_rad_s * r.min_speed_rad_s,
                    hi_w2,
                    tol_w2: FEAS_TOL * hi_w2,
                    min_rad_s: r.min_speed_rad_s,
                    max_rad_s: r.max_speed_rad_s,
                }
            })
            .collect();
        let max_thrust_n = rows.iter().map(|r| r.alloc[0] * r.hi_w2).sum();
        let torque_limits_nm = torque_limits(&rows, 0.5 * max_thrust_n);
        Ok(Self {
            rows,
            max_thrust_n,
            torque_limits_nm,
        })
    }

    /// Number of rotors N (the length of the speed slices).
    pub fn rotor_count(&self) -> usize {
        self.rows.len()
    }

    /// Forward map: the wrench [U1 (N), U2, U3, U4 (N m)] produced by the rotor speeds (rad/s, in
    /// the order given to [`Mixer::new`]; the sign of a speed is ignored, thrust goes with
    /// `w^2`).
    ///
    /// # Panics
    /// If `speeds_rad_s.len() != self.rotor_count()`.
    pub fn wrench(&self, speeds_rad_s: &[f64]) -> [f64; 4] {
        assert_eq!(
            speeds_rad_s.len(),
            self.rows.len(),
            "Mixer::wrench: one speed per rotor"
        );
        let mut u = [0.0; 4];
        for (r, &w) in self.rows.iter().zip(speeds_rad_s) {
            let w2 = w * w;
            for (uj, bj) in u.iter_mut().zip(r.alloc) {
                *uj += bj * w2;
            }
        }
        u
    }

    /// Inverse with saturation: writes into `speeds_out` (rad/s, within each rotor's
    /// [min, max]) the speeds that produce `wrench` [U1 (N), U2, U3, U4 (N m)], or, when that is
    /// out of reach, the reduced wrench of the module docs' priority (thrust, then roll/pitch,
    /// then yaw). Non-finite wrench components are treated as 0 (and flagged as saturated).
    /// Allocation-free.
    ///
    /// # Panics
    /// If `speeds_out.len() != self.rotor_count()`.
    pub fn mix(&self, wrench: [f64; 4], speeds_out: &mut [f64]) -> Saturation {
        assert_eq!(speeds_out.len(), self.rows.len(), "Mixer::mix: one speed per rotor");
        let mut saturated = false;
        let mut u = wrench;
        for v in &mut u {
            if !v.is_finite() {
                *v = 0.0;
                saturated = true;
            }
        }
        let thrust = |r: &RotorRow| r.pinv[0] * u[0];
        let attitude = |r: &RotorRow| r.pinv[1] * u[1] + r.pinv[2] * u[2];
        let yaw = |r: &RotorRow| r.pinv[3] * u[3];

        // Step 1, else step 2: the attitude scale c.
        let attitude_ok = self.rows.iter().all(|r| r.feasible(thrust(r) + attitude(r)));
        let (c, thrust_ok) = if attitude_ok {
            (1.0, true)
        } else if self.rows.iter().all(|r| r.feasible(thrust(r))) {
            (
                self.rows
                    .iter()
                    .map(|r| r.ray_limit(thrust(r), attitude(r)))
                    .fold(1.0, f64::min),
                true,
            )
        } else {
            (0.0, false)
        };
        // Yaw scale k on top of the (scaled) attitude.
        let k = if thrust_ok {
            self.rows
                .iter()
                .map(|r| r.ray_limit(thrust(r) + c * attitude(r), yaw(r)))
                .fold(1.0, f64::min)
        } else {
            0.0
        };
        saturated |= c < 1.0 || k < 1.0;

        // Step 3: clamp and take the square root.
        for (r, w) in self.rows.iter().zip(speeds_out.iter_mut()) {
            // Terms scaled to 0 are skipped (0 * inf would be NaN for overflowing demands).
            let mut x = thrust(r);
            if c > 0.0 {
                x += c * attitude(r);
            }
            if k > 0.0 {
                x += k * yaw(r);
            }
            let xc = r.clamp(x);
            if x.is_nan() || (x - xc).abs() > r.tol_w2 {
                saturated = true;
            }
            *w = xc.sqrt().clamp(r.min_rad_s, r.max_rad_s);
        }
        Saturation {
            saturated,
            yaw_scale: if u[3] == 0.0 { 1.0 } else { k },
            attitude_scale: if u[1] == 0.0 && u[2] == 0.0 { 1.0 } else { c },
        }
    }

    /// Total thrust with every rotor at its maximum speed, N (the U1 row of the allocation at
    /// `w = max`).
    pub fn max_thrust_n(&self) -> f64 {
        self.max_thrust_n
    }

    /// Symmetric torque limits about body x, y, z, N m, at a reference hover of half the maximum
    /// thrust (the vehicle's m g is not known here): for each axis, the largest `T` such that
    /// both `[max_thrust/2, +-T e_axis]` (the other two torques zero) are produced by
    /// [`Mixer::mix`] without saturation, i.e. along the pseudo-inverse. With more than 4 rotors
    /// a different allocation (using the null space) could reach further; the mixer does not.
    /// 0 if the reference hover itself is out of range (large minimum speeds).
    pub fn torque_limits_nm(&self) -> [f64; 3] {
        self.torque_limits_nm
    }
}

/// The allocation matrix (4 x N) with each row divided by its largest |entry| (rows of zeros
/// stay zero), and the row scales.
fn row_normalised(cols: &[[f64; 4]]) -> (DMatrix<f64>, [f64; 4]) {
    let scale: [f64; 4] = std::array::from_fn(|j| {
        let m = cols.iter().map(|c| c[j].abs()).fold(0.0, f64::max);
        if m > 0.0 { m } else { 1.0 }
    });
    (DMatrix::from_fn(4, cols.len(), |j, i| cols[i][j] / scale[j]), scale)
}

fn numerical_rank(m: &DMatrix<f64>) -> usize {
    let s = m.singular_values();
    let s_max = s.max();
    s.iter().filter(|&&v| v > RANK_TOL * s_max).count()
}

/// See [`Mixer::torque_limits_nm`].
fn torque_limits(rows: &[RotorRow], hover_thrust_n: f64) -> [f64; 3] {
    if !rows.iter().all(|r| r.feasible(r.pinv[0] * hover_thrust_n)) {
        return [0.0; 3];
    }
    std::array::from_fn(|axis| {
        let j = axis + 1;
        rows.iter()
            .filter(|r| r.pinv[j] != 0.0)
            .map(|r| {
                let base = r.pinv[0] * hover_thrust_n;
                let d = r.pinv[j].abs();
                ((r.hi_w2 - base) / d).min((base - r.lo_w2) / d).max(0.0)
            })
            .fold(f64::INFINITY, f64::min)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const KF: f64 = 2.9842e-5;
    const KM: f64 = 3.2320e-7;
    const W_MAX: f64 = 348.53;
    const L: f64 = 0.1;

    fn rotor(position_m: [f64; 3], spin_sign: f64) -> RotorSpec {
        RotorSpec {
            position_m,
            axis: [0.0, 0.0, 1.0],
            spin_sign,
            thrust_coeff_n_s2: KF,
            torque_coeff_nm_s2: KM,
            min_speed_rad_s: 0.0,
            max_speed_rad_s: W_MAX,
        }
    }

    /// The paper's '+' airframe: rotor 1 at the back (-L, 0), 2 right, 3 front, 4 left.
    fn plus_quad() -> Vec<RotorSpec> {
        vec![
            rotor([-L, 0.0, 0.0], -1.0),
            rotor([0.0, -L, 0.0], 1.0),
            rotor([L, 0.0, 0.0], -1.0),
            rotor([0.0, L, 0.0], 1.0),
        ]
    }

    fn x_quad() -> Vec<RotorSpec> {
        let a = 0.08;
        vec![
            rotor([a, a, 0.0], -1.0),
            rotor([-a, a, 0.0], 1.0),
            rotor([-a, -a, 0.0], -1.0),
            rotor([a, -a, 0.0], 1.0),
        ]
    }

    fn hexarotor(min_speed_rad_s: f64, tilt_rad: f64) -> Vec<RotorSpec> {
        let r = 0.2;
        (0..6)
            .map(|i| {
                let phi = std::f64::consts::FRAC_PI_3 * i as f64;
                let s = if i % 2 == 0 { -1.0 } else { 1.0 };
                // Tilt about the arm, alternating, so the axes are not all vertical.
                let t = s * tilt_rad;
                let (c, sn) = (phi.cos(), phi.sin());
                RotorSpec {
                    position_m: [r * c, r * sn, 0.02],
                    axis: [-sn * t.sin(), c * t.sin(), t.cos()],
                    min_speed_rad_s,
                    ..rotor([0.0; 3], s)
                }
            })
            .collect()
    }

    fn rel_err(a: [f64; 4], b: [f64; 4]) -> f64 {
        let scale = b.iter().fold(1e-12_f64, |m, v| m.max(v.abs()));
        a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / scale
    }

    /// Deterministic pseudo-random numbers in [-1, 1).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    fn round_trip(m: &Mixer, u: [f64; 4]) {
        let mut w = vec![0.0; m.rotor_count()];
        let sat = m.mix(u, &mut w);
        assert!(!sat.saturated, "{u:?} should be within reach: {sat:?}");
        assert_eq!((sat.yaw_scale, sat.attitude_scale), (1.0, 1.0));
        let back = m.wrench(&w);
        assert!(rel_err(back, u) < 1e-9, "{u:?} -> {w:?} -> {back:?}");
    }

    #[test]
    fn plus_quad_round_trips_and_hovers_on_equal_speeds() {
        let m = Mixer::new(&plus_quad()).unwrap();
        assert_eq!(m.rotor_count(), 4);
        let hover = 0.74 * 9.81;
        round_trip(&m, [hover, 0.1, -0.05, 0.01]);
        round_trip(&m, [hover, -0.2, 0.15, -0.03]);
        round_trip(&m, [4.0, 0.0, 0.0, 0.0]);

        let mut w = [0.0; 4];
        let sat = m.mix([hover, 0.0, 0.0, 0.0], &mut w);
        assert!(!sat.saturated);
        let expect = (hover / 4.0 / KF).sqrt();
        for wi in w {
            assert!((wi - expect).abs() < 1e-9 * expect, "{w:?} vs {expect}");
        }
        assert!((m.max_thrust_n() - 4.0 * KF * W_MAX * W_MAX).abs() < 1e-12);
        // At half the maximum thrust each rotor is at max^2 / 2: roll/pitch +-kf L max^2 (the
        // paper's +-0.35 N m), yaw +-2 km max^2.
        let lim = m.torque_limits_nm();
        let rp = KF * L * W_MAX * W_MAX;
        let yaw = 2.0 * KM * W_MAX * W_MAX;
        assert!(
            (lim[0] - rp).abs() < 1e-9 * rp && (lim[1] - rp).abs() < 1e-9 * rp,
            "{lim:?}"
        );
        assert!((lim[2] - yaw).abs() < 1e-9 * yaw, "{lim:?}");
        assert!((rp - 0.3625).abs() < 1e-3);
    }

    #[test]
    fn plus_quad_forward_map_is_paper_eq_2() {
        let m = Mixer::new(&plus_quad()).unwrap();
        let w = [123.4, 301.2, 57.9, 222.2];
        let f = w.map(|wi| KF * wi * wi);
        let tau = w.map(|wi| KM * wi * wi);
        let expect = [
            f.iter().sum(),
            (f[3] - f[1]) * L,
            (f[0] - f[2]) * L,
            -tau[0] + tau[1] - tau[2] + tau[3],
        ];
        let got = m.wrench(&w);
        for j in 0..4 {
            assert!(
                (got[j] - expect[j]).abs() <= 1e-12 * expect[j].abs().max(1e-3),
                "{got:?} vs {expect:?}"
            );
        }
    }

    #[test]
    fn x_quad_and_hexarotor_round_trip() {
        let x = Mixer::new(&x_quad()).unwrap();
        round_trip(&x, [7.0, 0.1, -0.12, 0.02]);
        round_trip(&x, [3.0, -0.05, 0.05, -0.01]);
        for tilt in [0.0, 0.3] {
            let hex = Mixer::new(&hexarotor(0.0, tilt)).unwrap();
            assert_eq!(hex.rotor_count(), 6);
            round_trip(&hex, [10.0, 0.3, -0.2, 0.05]);
            round_trip(&hex, [8.0, -0.4, 0.1, -0.02]);
        }
        // With min speeds, a hover-ish demand stays unsaturated.
        let hex = Mixer::new(&hexarotor(60.0, 0.0)).unwrap();
        round_trip(&hex, [10.0, 0.3, -0.2, 0.02]);
    }

    #[test]
    fn hexarotor_torque_limits_are_reachable_and_tight() {
        let m = Mixer::new(&hexarotor(0.0, 0.3)).unwrap();
        let t = 0.5 * m.max_thrust_n();
        let mut w = [0.0; 6];
        for (axis, lim) in m.torque_limits_nm().into_iter().enumerate() {
            assert!(lim > 0.0);
            for sign in [1.0, -1.0] {
                let mut u = [t, 0.0, 0.0, 0.0];
                u[axis + 1] = sign * lim * (1.0 - 1e-9);
                assert!(!m.mix(u, &mut w).saturated, "axis {axis} at its limit");
                u[axis + 1] = sign * lim * 1.01;
                assert!(m.mix(u, &mut w).saturated, "axis {axis} beyond its limit");
            }
        }
    }

    #[test]
    fn too_much_yaw_keeps_thrust_roll_pitch_and_scales_yaw() {
        let m = Mixer::new(&plus_quad()).unwrap();
        let u = [0.74 * 9.81, 0.1, -0.08, 0.5];
        let mut w = [0.0; 4];
        let sat = m.mix(u, &mut w);
        assert!(sat.saturated);
        assert_eq!(sat.attitude_scale, 1.0);
        assert!(sat.yaw_scale > 0.0 && sat.yaw_scale < 1.0, "{sat:?}");
        let got = m.wrench(&w);
        for j in 0..3 {
            assert!((got[j] - u[j]).abs() < 1e-9 * u[j].abs(), "{got:?} vs {u:?}");
        }
        assert!((got[3] - sat.yaw_scale * u[3]).abs() < 1e-9 * u[3]);
        assert!(got[3] > 0.0 && got[3] < u[3]);
        // Some rotor sits at a limit (the yaw kept is the most available).
        assert!(w.iter().any(|&wi| wi <= 1e-6 || wi >= W_MAX * (1.0 - 1e-9)), "{w:?}");
    }

    #[test]
    fn too_much_roll_keeps_thrust_and_scales_roll() {
        let m = Mixer::new(&plus_quad()).unwrap();
        let u = [0.74 * 9.81, 2.0, 0.0, 0.0];
        let mut w = [0.0; 4];
        let sat = m.mix(u, &mut w);
        assert!(sat.saturated);
        assert!(sat.attitude_scale > 0.0 && sat.attitude_scale < 1.0, "{sat:?}");
        assert!(w.iter().all(|&wi| (0.0..=W_MAX).contains(&wi)), "{w:?}");
        let got = m.wrench(&w);
        assert!((got[0] - u[0]).abs() < 1e-9 * u[0], "{got:?}");
        assert!((got[1] - sat.attitude_scale * u[1]).abs() < 1e-9, "{got:?} {sat:?}");
        assert!(got[1] > 0.0 && got[1] < u[1]);
        assert!(got[2].abs() < 1e-9 && got[3].abs() < 1e-9, "{got:?}");
        // Roll is limited by rotor 4 reaching its maximum speed (hover is just above half the
        // maximum thrust, so rotor 2 still turns).
        assert!(w[3] >= W_MAX * (1.0 - 1e-12) && w[1] > 1.0, "{w:?}");
    }

    #[test]
    fn roll_and_yaw_too_large_keeps_thrust_first() {
        let m = Mixer::new(&x_quad()).unwrap();
        let u = [6.0, 1.0, 0.5, 0.3];
        let mut w = [0.0; 4];
        let sat = m.mix(u, &mut w);
        assert!(sat.saturated && sat.attitude_scale < 1.0, "{sat:?}");
        let got = m.wrench(&w);
        assert!((got[0] - u[0]).abs() < 1e-9 * u[0], "{got:?}");
        // Roll and pitch scaled together (direction kept), yaw by its own factor.
        let c = sat.attitude_scale;
        assert!(
            (got[1] - c * u[1]).abs() < 1e-9 && (got[2] - c * u[2]).abs() < 1e-9,
            "{got:?}"
        );
        assert!((got[3] - sat.yaw_scale * u[3]).abs() < 1e-9, "{got:?} {sat:?}");
    }

    #[test]
    fn speeds_stay_in_range_for_any_wrench() {
        let airframes = [plus_quad(), x_quad(), hexarotor(0.0, 0.0), hexarotor(80.0, 0.3)];
        let mut rng = Lcg(42);
        let mut w = [0.0; 6];
        let mut saturated = 0;
        for spec in &airframes {
            let m = Mixer::new(spec).unwrap();
            let w = &mut w[..m.rotor_count()];
            for n in 0..2000 {
                let scale = [1.0, 10.0, 1e3, 1e6][n % 4];
                let u = [
                    (rng.next() + 0.5) * 10.0 * scale,
                    rng.next() * scale,
                    rng.next() * scale,
                    rng.next() * 0.1 * scale,
                ];
                let sat = m.mix(u, w);
                saturated += sat.saturated as usize;
                for (wi, r) in w.iter().zip(spec) {
                    assert!(
                        wi.is_finite() && *wi >= r.min_speed_rad_s && *wi <= r.max_speed_rad_s,
                        "{u:?} -> {w:?}"
                    );
                }
                assert!((0.0..=1.0).contains(&sat.yaw_scale) && (0.0..=1.0).contains(&sat.attitude_scale));
                // Whenever the thrust is within reach it is kept.
                let t_min: f64 = spec.iter().map(|r| KF * r.axis[2] * r.min_speed_rad_s.powi(2)).sum();
                if u[0] > t_min * 1.01 + 1e-6 && u[0] < m.max_thrust_n() * 0.99 {
                    let got = m.wrench(w)[0];
                    assert!((got - u[0]).abs() < 1e-9 * u[0], "{u:?}: thrust {got}");
                }
            }
        }
        assert!(saturated > 1000, "the sweep should mostly saturate: {saturated}");
        // Absurd and non-finite demands.
        let m = Mixer::new(&plus_quad()).unwrap();
        let mut w = [0.0; 4];
        for u in [
            [1e6, 0.0, 0.0, 0.0],
            [-1e6, 1e6, -1e6, 1e6],
            [f64::NAN, f64::INFINITY, 0.0, -f64::INFINITY],
            [f64::MAX, -f64::MAX, f64::MAX, -f64::MAX],
        ] {
            let sat = m.mix(u, &mut w);
            assert!(sat.saturated);
            assert!(w.iter().all(|&wi| (0.0..=W_MAX).contains(&wi)), "{u:?} -> {w:?}");
        }
        for u in [
            [1e6, 0.0, 0.0, 0.0],
            [1e6, 1e6, -1e6, 1e6],
            [f64::MAX, -f64::MAX, f64::MAX, -f64::MAX],
        ] {
            m.mix(u, &mut w);
            assert_eq!(
                w, [W_MAX; 4],
                "{u:?}: thrust out of range above keeps every rotor at max"
            );
        }
        m.mix([-1e6, 1e6, 1e6, 1e6], &mut w);
        assert_eq!(w, [0.0; 4]);
    }

    #[test]
    fn rejects_rank_deficient_and_invalid_rotors() {
        let same_point = vec![rotor([0.1, 0.0, 0.0], 1.0); 4];
        assert!(matches!(
            Mixer::new(&same_point),
            Err(MixerError::RankDeficient { rank: 1, .. })
        ));
        // Coaxial pairs on one line cannot roll.
        let line = [
            rotor([0.1, 0.0, 0.0], 1.0),
            rotor([0.1, 0.0, 0.0], -1.0),
            rotor([-0.1, 0.0, 0.0], 1.0),
            rotor([-0.1, 0.0, 0.0], -1.0),
        ];
        assert!(matches!(
            Mixer::new(&line),
            Err(MixerError::RankDeficient { rank: 3, .. })
        ));
        // A '+' quad with all spins alike cannot yaw.
        let mut no_yaw = plus_quad();
        no_yaw.iter_mut().for_each(|r| r.spin_sign = 1.0);
        assert!(matches!(
            Mixer::new(&no_yaw),
            Err(MixerError::RankDeficient { rank: 3, .. })
        ));
        assert!(matches!(
            Mixer::new(&plus_quad()[..3]),
            Err(MixerError::RankDeficient { rank: 3, .. })
        ));
        assert!(matches!(
            Mixer::new(&[]),
            Err(MixerError::RankDeficient { rank: 0, .. })
        ));

        let bad = |f: fn(&mut RotorSpec)| {
            let mut q = plus_quad();
            f(&mut q[2]);
            Mixer::new(&q).unwrap_err()
        };
        assert!(matches!(
            bad(|r| r.thrust_coeff_n_s2 = 0.0),
            MixerError::NonPositiveCoefficient { index: 2, .. }
        ));
        assert!(matches!(
            bad(|r| r.torque_coeff_nm_s2 = -1e-7),
            MixerError::NonPositiveCoefficient { .. }
        ));
        assert!(matches!(
            bad(|r| r.max_speed_rad_s = 0.0),
            MixerError::BadSpeedRange { .. }
        ));
        assert!(matches!(
            bad(|r| r.min_speed_rad_s = W_MAX),
            MixerError::BadSpeedRange { .. }
        ));
        assert!(matches!(bad(|r| r.axis = [0.0; 3]), MixerError::ZeroAxis { .. }));
        assert!(matches!(bad(|r| r.spin_sign = 0.5), MixerError::BadSpinSign { .. }));
        assert!(matches!(
            bad(|r| r.position_m[0] = f64::NAN),
            MixerError::NonFinite {
                field: "position_m",
                ..
            }
        ));
    }

    #[test]
    fn from_airframe_subtracts_the_centre_of_mass() {
        let rotor = Rotor {
            name: "r1".into(),
            position_m: [0.1, 0.2, 0.05],
            axis: [0.0, 0.0, 1.0],
            spin: crate::airframe::Spin::Ccw,
            thrust_coeff_n_s2: KF,
            torque_coeff_nm_s2: KM,
            time_constant_s: 0.02,
            time_constant_down_s: 0.02,
            min_speed_rad_s: 10.0,
            max_speed_rad_s: W_MAX,
            inertia_kg_m2: 6e-5,
            radius_m: None,
        };
        let s = RotorSpec::from_airframe(&rotor, [0.1, 0.0, 0.05]);
        assert_eq!(s.position_m, [0.0, 0.2, 0.0]);
        assert_eq!(s.spin_sign, -1.0);
        assert_eq!((s.min_speed_rad_s, s.max_speed_rad_s), (10.0, W_MAX));
    }
}
