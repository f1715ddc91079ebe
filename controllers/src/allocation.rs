//! Attitude-priority saturation of a wrench command against what the rotors can make.
//!
//! A box clamp of `[U1, U2, U3, U4]` (the paper's input saturation) lets a controller ask for
//! full thrust and full roll torque at once, which no set of rotor speeds produces; the mixer
//! behind it then keeps the thrust and drops the torque. After an upset or during a fall the
//! altitude loop asks for full thrust exactly when the attitude loop needs its torque, and the
//! vehicle is lost. [`Allocation::saturate`] instead keeps, in this order:
//!
//! 1. the roll/pitch torque, scaled by the largest `c` in [0, 1] (direction kept) for which
//!    some total thrust within the box limits and the bounds of step 2 makes it with every
//!    rotor within its speeds;
//! 2. the thrust, the nearest to the one asked for among those that make `c` (U2, U3): it
//!    gives way down to the weight m g, never below the one asked for nor above it (no "air
//!    mode"), so near hover the torque is scaled as the plant's mixer would;
//! 3. the yaw torque, scaled by the largest `k` in [0, 1] that still fits.
//!
//! The box clamp of [`InputLimits::saturate`] comes first; a wrench inside it that the rotors
//! can make is returned unchanged. The rotors are
//! mixed along the minimum-norm pseudo-inverse in `w^2` space, as the rigid plant's mixer
//! does, so a returned wrench is one the plant produces without further saturation.

use nalgebra::DMatrix;

use crate::types::{Actuation, AirframeInfo, InputLimits};

/// Bisection steps for the attitude scale (2^-40 of the torque asked for).
const BISECTION_STEPS: u32 = 40;
/// Relative rank tolerance of the allocation matrix.
const RANK_TOL: f64 = 1e-10;

/// One rotor as the allocation sees it.
#[derive(Debug, Clone, Copy)]
struct Row {
    /// `w^2` per unit of U1, U2, U3, U4 ((rad/s)^2 per N or N m).
    per_unit: [f64; 4],
    /// Smallest and largest `w^2`, (rad/s)^2.
    lo: f64,
    hi: f64,
    /// Feasibility tolerance, (rad/s)^2.
    tol: f64,
    /// Spin sign times the body-z component of the axis: the rotor's share of the paper's
    /// residual rotor speed Omega_m.
    spin_z: f64,
}

/// The rotors of an airframe as limits on its wrench (see the module docs).
#[derive(Debug, Clone)]
pub struct Allocation {
    rows: Vec<Row>,
    limits: InputLimits,
    /// Weight m g, N: the thrust gives way to the torque down to it.
    weight_n: f64,
}

impl Allocation {
    /// The allocation of `af`'s rotors, or `None` when it has no rotors or they cannot make
    /// every wrench direction (allocation matrix of rank below 4): the caller then keeps the
    /// box clamp of [`InputLimits::saturate`].
    pub fn of(af: &AirframeInfo) -> Option<Self> {
        if af.rotors.len() < 4 {
            return None;
        }
        let cols: Vec<[f64; 4]> = af.rotors.iter().map(|r| r.allocation_column()).collect();
        let svd = DMatrix::from_fn(4, cols.len(), |r, c| cols[c][r]).svd(true, true);
        let s_max = svd.singular_values.max();
        if !(s_max.is_finite() && s_max > 0.0) || svd.rank(RANK_TOL * s_max) < 4 {
            return None;
        }
        let p = svd.pseudo_inverse(RANK_TOL * s_max).ok()?;
        let rows = af
            .rotors
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let hi = r.max_speed_rad_s * r.max_speed_rad_s;
                Row {
                    per_unit: std::array::from_fn(|j| p[(i, j)]),
                    lo: r.min_speed_rad_s * r.min_speed_rad_s,
                    hi,
                    tol: 1e-12 * hi.max(1.0),
                    spin_z: r.spin_sign * r.axis[2],
                }
            })
            .collect();
        Some(Self {
            rows,
            limits: af.limits,
            weight_n: af.weight_n(),
        })
    }

    /// The range of total thrust (N) for which `c` times the roll/pitch torque `(u2, u3)` is
    /// made with every rotor within its speeds and the thrust within the box; empty (`lo > hi`)
    /// when there is none.
    fn thrust_range(&self, c: f64, u2: f64, u3: f64) -> (f64, f64) {
        let (mut lo, mut hi) = (self.limits.u1_min_n, self.limits.u1_max_n);
        for r in &self.rows {
            let a = c * (r.per_unit[1] * u2 + r.per_unit[2] * u3);
            let t = r.per_unit[0];
            if t.abs() <= f64::EPSILON * (r.per_unit[1].abs() + r.per_unit[2].abs() + 1.0) {
                // The thrust does not move this rotor: the torque alone must fit.
                if a < r.lo - r.tol || a > r.hi + r.tol {
                    return (1.0, 0.0);
                }
                continue;
            }
            let (a_lo, a_hi) = ((r.lo - r.tol - a) / t, (r.hi + r.tol - a) / t);
            let (a_lo, a_hi) = if t > 0.0 { (a_lo, a_hi) } else { (a_hi, a_lo) };
            lo = lo.max(a_lo);
            hi = hi.min(a_hi);
        }
        (lo, hi)
    }

    /// The wrench [U1 (N), U2, U3, U4 (N m)] the rotors can make that is nearest to `wrench` in
    /// the priority of the module docs. Non-finite components are treated as 0.
    pub fn saturate(&self, wrench: [f64; 4]) -> [f64; 4] {
        let w = self
            .limits
            .saturate(wrench.map(|v| if v.is_finite() { v } else { 0.0 }));
        let (u2, u3) = (w[1], w[2]);
        // The thrust may give way to the torque down to the weight, never below the one asked
        // for nor above it (no "air mode": raising it would climb whenever a rotor sits at its
        // minimum). Near hover the torque is thus scaled as the plant's mixer would; where the
        // altitude loop asks for more than the weight (after an upset, in a fall) the torque
        // takes what it needs of the excess.
        let cap = w[0];
        let floor = cap.min(self.weight_n);
        let fits = |c: f64| {
            let (lo, hi) = self.thrust_range(c, u2, u3);
            lo.max(floor) <= hi.min(cap)
        };
        let c = if fits(1.0) {
            1.0
        } else if !fits(0.0) {
            0.0
        } else {
            let (mut ok, mut bad) = (0.0, 1.0);
            for _ in 0..BISECTION_STEPS {
                let mid = 0.5 * (ok + bad);
                if fits(mid) { ok = mid } else { bad = mid }
            }
            ok
        };
        let (lo, hi) = self.thrust_range(c, u2, u3);
        let thrust = if lo.max(floor) <= hi.min(cap) {
            w[0].min(hi)
        } else {
            // Not even the thrust alone fits (it is outside the rotors' range): the nearest
            // thrust they make, without torque.
            w[0].clamp(lo.min(hi), hi.max(lo))
        };
        // The yaw scale on top: per rotor, the largest k in [0, 1] that keeps w^2 in range.
        let k = self.rows.iter().fold(1.0f64, |k, r| {
            let base = r.per_unit[0] * thrust + c * (r.per_unit[1] * u2 + r.per_unit[2] * u3);
            let dy = r.per_unit[3] * w[3];
            let room = if dy > 0.0 {
                (r.hi + r.tol - base) / dy
            } else if dy < 0.0 {
                (r.lo - r.tol - base) / dy
            } else {
                1.0
            };
            k.min(room.max(0.0))
        });
        [thrust, c * u2, c * u3, k.min(1.0) * w[3]]
    }
}

impl Allocation {
    /// The paper's residual rotor speed `Omega_m` (rad/s) for the wrench `wrench`, on this
    /// layout: the rotors' speeds along the allocation (negative `w^2` read as 0), summed
    /// with the sign of their reaction torque about body z (`-Omega1 + Omega2 - Omega3 + Omega4`
    /// on the paper's '+' frame, eq. (2)). `I_r Omega_m` is the rotors' angular momentum about
    /// -z that the gyroscopic terms of (1) act through.
    pub fn residual_rotor_speed_rad_s(&self, wrench: [f64; 4]) -> f64 {
        self.rows
            .iter()
            .map(|r| {
                let x: f64 = (0..4).map(|j| r.per_unit[j] * wrench[j]).sum();
                r.spin_z * x.max(0.0).sqrt()
            })
            .sum()
    }

    /// The largest torque (N m) about body x, y, z that the rotors make along the allocation
    /// while the total thrust is `thrust_n` and the other two torques are zero: the smaller of
    /// the two signs, 0 when `thrust_n` alone is out of the rotors' range.
    pub fn pure_torque_limits_nm(&self, thrust_n: f64) -> [f64; 3] {
        std::array::from_fn(|axis| {
            let j = axis + 1;
            let mut limit = f64::INFINITY;
            for r in &self.rows {
                let base = r.per_unit[0] * thrust_n;
                if base < r.lo - r.tol || base > r.hi + r.tol {
                    return 0.0;
                }
                let d = r.per_unit[j].abs();
                if d > 0.0 {
                    // Both signs: one moves this rotor up by d T, the other down.
                    limit = limit.min((r.hi - base).max(0.0) / d).min((base - r.lo).max(0.0) / d);
                }
            }
            if limit.is_finite() { limit } else { 0.0 }
        })
    }
}

/// The output stage of a wrench controller and its view of the rotors: an [`Allocation`] made
/// at the first step from the airframe flown (none without usable rotors).
#[derive(Debug, Clone, Default)]
pub struct OutputStage {
    allocation: Option<Option<Allocation>>,
}

impl OutputStage {
    fn allocation(&mut self, af: &AirframeInfo) -> Option<&Allocation> {
        self.allocation.get_or_insert_with(|| Allocation::of(af)).as_ref()
    }

    /// Saturates `wrench` for `af`: with `attitude_priority` where the wrench is mixed onto
    /// rotors ([`Actuation::Rotors`]) by [`Allocation::saturate`], else by the box clamp
    /// [`InputLimits::saturate`] (the paper plant, an airframe without usable rotors, or the
    /// priority off).
    pub fn saturate(&mut self, af: &AirframeInfo, attitude_priority: bool, wrench: [f64; 4]) -> [f64; 4] {
        if attitude_priority
            && af.actuation == Actuation::Rotors
            && let Some(a) = self.allocation(af)
        {
            return a.saturate(wrench);
        }
        af.limits.saturate(wrench)
    }

    /// The residual rotor speed Omega_m (rad/s) of `wrench`: where the wrench is mixed onto
    /// rotors, on `af`'s own layout ([`Allocation::residual_rotor_speed_rad_s`]); on the paper
    /// plant (which computes it so) or without usable rotors, by the '+' inversion of eq. (2)
    /// ([`crate::paper::model::residual_rotor_speed`]).
    pub fn residual_rotor_speed_rad_s(&mut self, af: &AirframeInfo, wrench: [f64; 4]) -> f64 {
        if af.actuation == Actuation::Rotors
            && let Some(a) = self.allocation(af)
        {
            return a.residual_rotor_speed_rad_s(wrench);
        }
        crate::paper::model::residual_rotor_speed(wrench, af)
    }

    /// Forgets the allocation (made again at the next step).
    pub fn reset(&mut self) {
        self.allocation = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn speeds_squared(a: &Allocation, w: [f64; 4]) -> Vec<f64> {
        a.rows
            .iter()
            .map(|r| (0..4).map(|j| r.per_unit[j] * w[j]).sum())
            .collect()
    }

    fn feasible(a: &Allocation, w: [f64; 4]) -> bool {
        speeds_squared(a, w)
            .iter()
            .zip(&a.rows)
            .all(|(x, r)| *x >= r.lo - 1e-9 * r.hi && *x <= r.hi * (1.0 + 1e-9))
    }

    #[test]
    fn a_wrench_the_rotors_make_is_kept_exactly() {
        let af = AirframeInfo::paper();
        let a = Allocation::of(&af).expect("four rotors");
        let w = [af.weight_n(), 0.05, -0.04, 0.001];
        assert!(feasible(&a, w));
        assert_eq!(a.saturate(w), w);
    }

    #[test]
    fn full_thrust_gives_way_to_the_roll_torque() {
        // The paper's '+' frame: each rotor makes at most 3.625 N, L = 0.1 m. Full thrust
        // (14.5 N) leaves no torque. With no yaw torque F1 + F3 = F2 + F4 = U1 / 2, and the roll
        // torque 0.2 N m puts F4 = U1 / 4 + 1 N: the most thrust that keeps it is
        // 4 (3.625 - 1) = 10.5 N.
        let af = AirframeInfo::paper();
        let a = Allocation::of(&af).unwrap();
        let out = a.saturate([14.5, 0.2, 0.0, 0.0]);
        assert!((out[1] - 0.2).abs() < 1e-12, "{out:?}");
        assert!((out[0] - 10.5).abs() < 1e-9, "{out:?}");
        assert!(feasible(&a, out));
        // The box clamp keeps the thrust and the mixer would then drop the torque.
        assert_eq!(af.limits.saturate([14.5, 0.2, 0.0, 0.0]), [14.5, 0.2, 0.0, 0.0]);
    }

    #[test]
    fn too_much_torque_is_scaled_in_its_direction_and_yaw_goes_first() {
        let af = AirframeInfo::paper();
        let a = Allocation::of(&af).unwrap();
        // Roll + pitch at the box limit with a hover thrust: feasible as a pair? 0.35 N m each
        // needs F4 - F2 = F1 - F3 = 3.5 N; with the hover thrust 7.26 N it fits. A large yaw
        // torque on top does not, and is scaled down alone.
        let out = a.saturate([af.weight_n(), 0.35, 0.35, 1.0]);
        assert!(feasible(&a, out), "{out:?}");
        assert_eq!(&out[..3], &[af.weight_n(), 0.35, 0.35]);
        assert!(out[3] > 0.0 && out[3] < 1.0, "{out:?}");
        // A low thrust is not raised to make room for the torque: F2 = U1 / 4 - U2 / (2 L)
        // >= 0 at U1 = 0.5 N keeps U2 <= 0.025 N m, and pitch is scaled alike (direction kept).
        let out = a.saturate([0.5, 0.35, -0.175, 0.0]);
        assert!(feasible(&a, out), "{out:?}");
        assert_eq!(out[0], 0.5);
        assert!((out[1] - 0.025).abs() < 1e-9, "{out:?}");
        assert!((out[1] / out[2] + 2.0).abs() < 1e-9, "{out:?}");
    }

    #[test]
    fn a_torque_beyond_the_rotors_is_scaled_in_its_direction() {
        // With the box opened, roll 0.8 N m at the hover thrust (which does not give way: it
        // is the weight) puts F4 = m g / 4 + 4 c N: the largest share is
        // c = (3.625 - m g / 4) / 4, pitch scaled alike.
        let mut af = AirframeInfo::paper();
        af.limits.u2_max_nm = 1.0;
        af.limits.u3_max_nm = 1.0;
        let a = Allocation::of(&af).unwrap();
        let out = a.saturate([af.weight_n(), 0.8, -0.2, 0.0]);
        assert!(feasible(&a, out), "{out:?}");
        let c = (3.625 - af.weight_n() / 4.0) / 4.0;
        assert!((out[1] - 0.8 * c).abs() < 1e-9, "{out:?}");
        assert_eq!(out[0], af.weight_n());
        assert!((out[1] / out[2] + 4.0).abs() < 1e-9, "{out:?}");
    }

    #[test]
    fn no_rotors_means_no_allocation() {
        let mut af = AirframeInfo::paper();
        af.rotors.clear();
        assert!(Allocation::of(&af).is_none());
        // Coaxial rotors at the centre: no roll or pitch authority.
        let mut af = AirframeInfo::paper();
        for r in &mut af.rotors {
            r.position_m = [0.0; 3];
        }
        assert!(Allocation::of(&af).is_none());
    }

    #[test]
    fn residual_rotor_speed_follows_the_layout() {
        // The '+' frame: the allocation's speeds are those of the inversion of eq. (2).
        let af = AirframeInfo::paper();
        let a = Allocation::of(&af).unwrap();
        let u = [8.0, 0.05, -0.03, 0.002];
        let plus = crate::paper::model::residual_rotor_speed(u, &af);
        assert!(
            (a.residual_rotor_speed_rad_s(u) - plus).abs() < 1e-9 * plus.abs().max(1.0),
            "{plus}"
        );
        // An X frame under a pure roll torque: the two rotors that speed up spin opposite ways
        // (front-right ccw, back-right cw), so Omega_m stays 0, where the '+' formula reads
        // the same wrench as a yaw-free pitch-and-roll mix on rotors 1..4 and gives a residue.
        let x = crate::testing::x_quad();
        let ax = Allocation::of(&x).unwrap();
        let roll = [x.weight_n(), 0.5, 0.0, 0.0];
        assert!(
            ax.residual_rotor_speed_rad_s(roll).abs() < 1e-9,
            "{}",
            ax.residual_rotor_speed_rad_s(roll)
        );
        assert!(crate::paper::model::residual_rotor_speed(roll, &x).abs() > 1.0);
        // A pure yaw torque speeds up the clockwise pair: Omega_m > 0, as on the '+' frame.
        assert!(ax.residual_rotor_speed_rad_s([x.weight_n(), 0.0, 0.0, 0.05]) > 0.0);
    }
}
