//! The downwash between vehicles of one world (`[world.downwash]`, `docs/downwash.md`): the
//! wake of each rotor pushes down on the rotor disks of the *other* vehicles below it. Pure:
//! the fleet calls [`Downwash::wrenches`] once per physics tick with every vehicle's rotor
//! disks (world frame) and adds each result to its vehicle as a force at the centre of mass
//! plus a torque.
//!
//! Two models ([`DownwashModel`]):
//!
//! - `momentum` (quadsim's construction from textbook pieces, not a published fit): at each
//!   upper rotor of thrust `T` and radius `R`, momentum theory gives the induced velocity
//!   `v = sqrt(T / (2 rho pi R^2))` (Leishman, *Principles of Helicopter Aerodynamics*, ch. 2).
//!   At a distance `s >= 0` below the disk along the wake axis `-a` the wake is a Gaussian jet
//!   `w(r) = w_c exp(-r^2 / (2 sigma^2))` with
//!   `sigma(s) = sqrt(2) R / (1 + s / sqrt(s^2 + R^2)) + k s` (the actuator disk's contraction,
//!   then a linear spreading at rate `k`, cf. Pope, *Turbulent Flows*, 5.1) and `w_c` from the
//!   momentum flux `rho pi sigma^2 w_c^2 = T` (so `w_c(0) = v`, and without spreading
//!   `w_c -> 2 v` far down). A lower rotor disk `j` of another vehicle gets
//!   `F_j = eta rho |a_i . a_j| (-a_i) integral_disk w_i^2 dA` from each upper rotor `i`
//!   (momentum fluxes add, velocities do not), integrated with a fixed 5 x 12 polar rule, and
//!   applied at its hub.
//! - `gym_pybullet_drones`: `BaseAviary._downwash` of gym-pybullet-drones (fit by SiQi Zhou,
//!   Dynamic Systems Lab): for a vehicle `dz > 0` above and `dxy < 10 m` beside,
//!   `alpha = c1 (R_prop / (4 dz))^2`, `beta = c2 dz + c3`,
//!   `F = alpha exp(-0.5 (dxy / beta)^2)` along the lower vehicle's body `-z` at its centre of
//!   mass (gym applies it in the link frame), with the upper airframe's `dw_coeff_1..3` and
//!   `prop_radius`. `beta` enters squared, as in gym: below `dz = -c3 / c2` (0.69 m for cf2x)
//!   it is negative and its magnitude is the width (outside the fit's domain; documented);
//!   `beta = 0` exactly gives no force (gym: NaN).
//!
//! Every force is computed from the given state and the contributions on a vehicle are summed
//! in an order that depends on their values only, so permuting the vehicles permutes the output
//! bit for bit. Nothing allocates once the buffers have grown to the fleet's size.

use quadsim_controllers::frames::quat_from_wxyz;

use super::force_model::{ForceModel, RotorDiskBody};
use crate::airframe::Airframe;
use crate::check::Invalid;
use crate::world::downwash::{DownwashConfig, DownwashModel};

/// One rotor disk, world frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Disk {
    /// Hub position, m.
    pub hub_m: [f64; 3],
    /// Unit thrust axis (up at hover); the wake leaves along `-axis`.
    pub axis: [f64; 3],
    /// Thrust along `axis`, N (no wake when not positive).
    pub thrust_n: f64,
    /// Propeller radius, m (no wake and no absorption when not positive).
    pub radius_m: f64,
}

/// gym-pybullet-drones' downwash coefficients of one airframe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GymCoefficients {
    /// `dw_coeff_1` (N), `dw_coeff_2` (dimensionless), `dw_coeff_3` (m).
    pub dw_coeff: [f64; 3],
    /// `prop_radius`, m.
    pub prop_radius_m: f64,
}

/// What [`Downwash::new`] checks of one vehicle: what each model needs from its airframe.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VehicleParams {
    /// The rotors' radius, m (momentum model): [`ForceModel::rotor_radius_m`].
    pub rotor_radius_m: Option<f64>,
    /// gym-pybullet-drones' `dw_coeff_1..3` of the airframe file.
    pub gym_dw_coeff: Option<[f64; 3]>,
    /// gym-pybullet-drones' `prop_radius`, m (the airframe's rotor radius).
    pub gym_prop_radius_m: Option<f64>,
}

impl VehicleParams {
    /// The parameters of a vehicle flying `af` with the force model `fm`.
    pub fn of(af: &Airframe, fm: &ForceModel) -> Self {
        let prop = af.rotors.first().and_then(|r| r.radius_m);
        Self {
            rotor_radius_m: fm.rotor_radius_m(),
            gym_dw_coeff: af.aero.gym_downwash,
            gym_prop_radius_m: prop.filter(|_| af.rotors.iter().all(|r| r.radius_m == prop)),
        }
    }

    /// The gym-pybullet-drones coefficients, when the airframe gives them all.
    pub fn gym(&self) -> Option<GymCoefficients> {
        Some(GymCoefficients {
            dw_coeff: self.gym_dw_coeff?,
            prop_radius_m: self.gym_prop_radius_m.filter(|r| *r > 0.0)?,
        })
    }
}

/// One vehicle's state for a tick, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleWake<'a> {
    /// Centre of mass, m.
    pub com_m: [f64; 3],
    /// The body z axis (unit; gym-pybullet-drones' force acts along its opposite).
    pub up: [f64; 3],
    /// The rotor disks.
    pub disks: &'a [Disk],
    /// gym-pybullet-drones' coefficients (model `gym_pybullet_drones`; [`VehicleParams::gym`]).
    pub gym: Option<GymCoefficients>,
}

/// A force at the centre of mass and a torque about it, world frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Wrench {
    /// Force, N.
    pub force_n: [f64; 3],
    /// Torque about the centre of mass, N m.
    pub torque_nm: [f64; 3],
}

/// The downwash cannot be flown with these vehicles.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DownwashError {
    /// A value of `[world.downwash]` is out of range.
    #[error(transparent)]
    Config(#[from] Invalid),
    /// The air density is not a positive finite number.
    #[error("world.downwash: the air density must be positive and finite, got {0} kg/m^3")]
    AirDensity(f64),
    /// The momentum model needs the rotors' radius.
    #[error(
        "world.downwash.model = \"momentum\": vehicle {vehicle} has no rotor radius (give \
         plant.rigid.aero.rotor_radius_m, or `radius` on every rotor of its airframe)"
    )]
    NoRotorRadius {
        /// Index of the vehicle.
        vehicle: usize,
    },
    /// gym-pybullet-drones' model needs a coefficient the airframe does not give.
    #[error(
        "world.downwash.model = \"gym_pybullet_drones\": the airframe of vehicle {vehicle} gives no \
         {missing} (gym-pybullet-drones <properties>)"
    )]
    NoGymCoefficient {
        /// Index of the vehicle.
        vehicle: usize,
        /// The missing attribute(s): `dw_coeff_1 dw_coeff_2 dw_coeff_3` or `prop_radius`.
        missing: &'static str,
    },
}

/// Gauss-Legendre nodes and weights on [-1, 1], 5 points.
const GL5: [(f64, f64); 5] = [
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.0, 0.568_888_888_888_888_9),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];
/// Angles of the polar rule.
const ANGLES: usize = 12;
/// Lateral cut-off of a wake, in Gaussian widths (`w^2` is `exp(-16)` of its centre there).
const CULL_SIGMAS: f64 = 4.0;
/// gym-pybullet-drones ignores vehicles farther apart horizontally, m.
const GYM_MAX_DXY_M: f64 = 10.0;

/// The downwash model of one world.
#[derive(Debug, Clone)]
pub struct Downwash {
    enabled: bool,
    model: DownwashModel,
    absorption: f64,
    spreading_rate: f64,
    rho: f64,
    /// Per-source contributions on one vehicle, summed in value order.
    scratch: Vec<Wrench>,
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = dot(v, v).sqrt();
    if n > 0.0 { v.map(|x| x / n) } else { v }
}

/// Two unit vectors spanning the plane normal to the unit `axis` (a fixed choice).
fn plane_basis(axis: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let reference = if axis[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let e1 = unit(cross(reference, axis));
    (e1, cross(axis, e1))
}

/// The jet of one rotor at one distance below its disk.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JetSection {
    /// Centreline velocity, m/s.
    pub centre_m_s: f64,
    /// Gaussian width `sigma` of the velocity profile, m.
    pub sigma_m: f64,
}

impl Downwash {
    /// The model of `cfg` in air of density `air_density_kg_m3` (kg/m^3), checked against what
    /// each vehicle gives (`vehicles[k]`: vehicle `k`): the momentum model needs every rotor
    /// radius, gym-pybullet-drones' model every airframe's `dw_coeff_1..3` and `prop_radius`.
    /// A disabled downwash needs nothing.
    pub fn new(
        cfg: &DownwashConfig,
        air_density_kg_m3: f64,
        vehicles: &[VehicleParams],
    ) -> Result<Self, DownwashError> {
        crate::world::downwash::validate(cfg)?;
        if cfg.enabled {
            if !(air_density_kg_m3 > 0.0 && air_density_kg_m3.is_finite()) {
                return Err(DownwashError::AirDensity(air_density_kg_m3));
            }
            for (vehicle, p) in vehicles.iter().enumerate() {
                match cfg.model {
                    DownwashModel::Momentum => {
                        if !p.rotor_radius_m.is_some_and(|r| r > 0.0) {
                            return Err(DownwashError::NoRotorRadius { vehicle });
                        }
                    }
                    DownwashModel::GymPybulletDrones => {
                        if p.gym_dw_coeff.is_none() {
                            let missing = "dw_coeff_1 dw_coeff_2 dw_coeff_3";
                            return Err(DownwashError::NoGymCoefficient { vehicle, missing });
                        }
                        if p.gym().is_none() {
                            let missing = "prop_radius";
                            return Err(DownwashError::NoGymCoefficient { vehicle, missing });
                        }
                    }
                }
            }
        }
        Ok(Self {
            enabled: cfg.enabled,
            model: cfg.model,
            absorption: cfg.absorption,
            spreading_rate: cfg.spreading_rate,
            rho: air_density_kg_m3,
            scratch: Vec::with_capacity(vehicles.len()),
        })
    }

    /// Induced velocity at the disk by momentum theory, `sqrt(T / (2 rho pi R^2))`, m/s (0
    /// without thrust or radius).
    pub fn induced_velocity_m_s(&self, disk: &Disk) -> f64 {
        let (t, r) = (disk.thrust_n, disk.radius_m);
        if !(t > 0.0 && r > 0.0 && self.rho > 0.0) {
            return 0.0;
        }
        (t / (2.0 * self.rho * std::f64::consts::PI * r * r)).sqrt()
    }

    /// The momentum model's jet of `disk` at `s_m` (m) below it along `-axis`; `None` above
    /// the disk (`s_m < 0`) or without thrust or radius.
    pub fn jet(&self, disk: &Disk, s_m: f64) -> Option<JetSection> {
        let v = self.induced_velocity_m_s(disk);
        if !(v > 0.0 && s_m >= 0.0) {
            return None;
        }
        let r = disk.radius_m;
        let growth = 1.0 + s_m / s_m.hypot(r);
        let sigma = std::f64::consts::SQRT_2 * r / growth + self.spreading_rate * s_m;
        // rho pi sigma^2 w_c^2 = T = 2 rho pi R^2 v^2.
        let centre = std::f64::consts::SQRT_2 * r * v / sigma;
        Some(JetSection {
            centre_m_s: centre,
            sigma_m: sigma,
        })
    }

    /// The momentum model's wake speed of `disk` at `point_m` (world, m), m/s: 0 above the disk.
    pub fn wake_velocity_m_s(&self, disk: &Disk, point_m: [f64; 3]) -> f64 {
        self.wake_velocity_squared(disk, point_m).sqrt()
    }

    /// `w^2` of `disk`'s wake at `point_m`, m^2/s^2.
    fn wake_velocity_squared(&self, disk: &Disk, point_m: [f64; 3]) -> f64 {
        let d = sub(point_m, disk.hub_m);
        let s = -dot(d, disk.axis);
        let Some(jet) = self.jet(disk, s) else { return 0.0 };
        let r2 = (dot(d, d) - s * s).max(0.0);
        jet.centre_m_s * jet.centre_m_s * (-r2 / (jet.sigma_m * jet.sigma_m)).exp()
    }

    /// The force of `upper`'s wake on the rotor disk `lower` (momentum model), N, world frame:
    /// `absorption rho |a_u . a_l|` times the 60-point integral of `w^2` over `lower`, along
    /// `-upper.axis`; zero when `lower` is wholly above `upper` or out of its wake.
    pub fn disk_force_n(&self, upper: &Disk, lower: &Disk) -> [f64; 3] {
        let zero = [0.0; 3];
        let (ri, rj) = (upper.radius_m, lower.radius_m);
        let usable = rj > 0.0 && self.induced_velocity_m_s(upper) > 0.0 && self.absorption > 0.0;
        if !usable {
            return zero;
        }
        let d = sub(lower.hub_m, upper.hub_m);
        let s = -dot(d, upper.axis);
        let lateral = (dot(d, d) - s * s).max(0.0).sqrt();
        let widest = std::f64::consts::SQRT_2 * ri + self.spreading_rate * (s + rj).max(0.0);
        let reached = s >= -rj && lateral <= rj + CULL_SIGMAS * widest;
        if !reached {
            return zero;
        }
        let (e1, e2) = plane_basis(lower.axis);
        let mut sum = 0.0;
        for (node, weight) in GL5 {
            let u = 0.5 * (node + 1.0);
            let r = rj * u.sqrt();
            for m in 0..ANGLES {
                let theta = std::f64::consts::TAU * (m as f64 + 0.5) / ANGLES as f64;
                let (sn, cs) = theta.sin_cos();
                let p = std::array::from_fn(|k| lower.hub_m[k] + r * (cs * e1[k] + sn * e2[k]));
                sum += weight * self.wake_velocity_squared(upper, p);
            }
        }
        // dA = r dr dtheta = (R^2 / 2) du dtheta; u = (node + 1) / 2.
        let area_weight = 0.5 * rj * rj * 0.5 * std::f64::consts::TAU / ANGLES as f64;
        let flux = self.rho * sum * area_weight * dot(upper.axis, lower.axis).abs();
        upper.axis.map(|a| -self.absorption * flux * a)
    }

    /// gym-pybullet-drones' force magnitude on a vehicle `dz_m` below and `dxy_m` beside one
    /// with coefficients `gym`, N (0 when `dz_m <= 0`, `dxy_m >= 10` m or `beta = 0`).
    pub fn gym_force_n(gym: &GymCoefficients, dz_m: f64, dxy_m: f64) -> f64 {
        if !(dz_m > 0.0 && dxy_m < GYM_MAX_DXY_M) {
            return 0.0;
        }
        let [c1, c2, c3] = gym.dw_coeff;
        let alpha = c1 * (gym.prop_radius_m / (4.0 * dz_m)).powi(2);
        let beta = c2 * dz_m + c3;
        if beta == 0.0 {
            return 0.0;
        }
        alpha * (-0.5 * (dxy_m / beta).powi(2)).exp()
    }

    /// The wrench of `upper`'s wake on `lower` (one source, one receiver).
    fn pair(&self, upper: &VehicleWake<'_>, lower: &VehicleWake<'_>) -> Wrench {
        let mut w = Wrench::default();
        match self.model {
            DownwashModel::Momentum => {
                for dj in lower.disks {
                    let arm = sub(dj.hub_m, lower.com_m);
                    for di in upper.disks {
                        let f = self.disk_force_n(di, dj);
                        let t = cross(arm, f);
                        for k in 0..3 {
                            w.force_n[k] += f[k];
                            w.torque_nm[k] += t[k];
                        }
                    }
                }
            }
            DownwashModel::GymPybulletDrones => {
                let Some(gym) = &upper.gym else { return w };
                let dz = upper.com_m[2] - lower.com_m[2];
                let dxy = (upper.com_m[0] - lower.com_m[0]).hypot(upper.com_m[1] - lower.com_m[1]);
                let f = Self::gym_force_n(gym, dz, dxy);
                w.force_n = lower.up.map(|u| -f * u);
            }
        }
        w
    }

    /// Writes into `out` (resized to `vehicles.len()`) the wrench on each vehicle from the
    /// wakes of all the others (never its own): force at its centre of mass and torque about
    /// it, world frame. All zero when the downwash is disabled.
    pub fn wrenches(&mut self, vehicles: &[VehicleWake<'_>], out: &mut Vec<Wrench>) {
        out.clear();
        out.resize(vehicles.len(), Wrench::default());
        if !self.enabled {
            return;
        }
        for (k, lower) in vehicles.iter().enumerate() {
            self.scratch.clear();
            for (m, upper) in vehicles.iter().enumerate() {
                if m == k {
                    continue;
                }
                let w = self.pair(upper, lower);
                if w != Wrench::default() {
                    self.scratch.push(w);
                }
            }
            // Summed in value order: the result does not depend on the vehicles' order.
            self.scratch.sort_unstable_by(|a, b| {
                a.force_n
                    .iter()
                    .chain(&a.torque_nm)
                    .zip(b.force_n.iter().chain(&b.torque_nm))
                    .map(|(x, y)| x.total_cmp(y))
                    .find(|o| o.is_ne())
                    .unwrap_or(std::cmp::Ordering::Equal)
            });
            let total = &mut out[k];
            for w in &self.scratch {
                for j in 0..3 {
                    total.force_n[j] += w.force_n[j];
                    total.torque_nm[j] += w.torque_nm[j];
                }
            }
        }
    }
}

/// `p_body` (body frame, m) in the world for a body whose origin is at `origin_m` with the
/// attitude `q_wxyz` (w, x, y, z; body to world), m.
pub fn to_world(origin_m: [f64; 3], q_wxyz: [f64; 4], p_body: [f64; 3]) -> [f64; 3] {
    let q = quat_from_wxyz(q_wxyz);
    let p = q * nalgebra::Vector3::from(p_body);
    [origin_m[0] + p.x, origin_m[1] + p.y, origin_m[2] + p.z]
}

/// The body z axis of the attitude `q_wxyz` (w, x, y, z; body to world) in the world (unit).
pub fn up_world(q_wxyz: [f64; 4]) -> [f64; 3] {
    quadsim_controllers::frames::body_z(&quat_from_wxyz(q_wxyz)).into()
}

/// The world-frame disks of a vehicle whose base link origin is at `origin_m` with the attitude
/// `q_wxyz` (w, x, y, z; body to world), from its body-frame disks
/// ([`ForceModel::rotor_disks_body`]), into `out` (cleared first).
pub fn disks_world(body: &[RotorDiskBody], origin_m: [f64; 3], q_wxyz: [f64; 4], out: &mut Vec<Disk>) {
    let q = quat_from_wxyz(q_wxyz);
    out.clear();
    out.extend(body.iter().map(|d| {
        let hub = q * nalgebra::Vector3::from(d.hub_m);
        let axis = q * nalgebra::Vector3::from(d.axis);
        Disk {
            hub_m: [origin_m[0] + hub.x, origin_m[1] + hub.y, origin_m[2] + hub.z],
            axis: axis.into(),
            thrust_n: d.thrust_n,
            radius_m: d.radius_m,
        }
    }));
}
