//! The fast plant: the rigid plant's force model ([`super::force_model`]) on one free rigid
//! body integrated without rapier: no world, no ground, no obstacles, no contacts. It exists
//! for throughput (thousands of vehicles stepped per second), so a step allocates nothing.
//!
//! The integrator repeats what rapier 0.36 (f64) does for a lone free body with its default
//! `IntegrationParameters`, so that the two plants agree when nothing touches:
//!
//! - the wrench is computed once per tick at the state of its start; the world force
//!   (plus gravity `m g`) and the world torque are held over the tick;
//! - the tick is split into [`SUBSTEPS`] substeps of `h = dt / SUBSTEPS`
//!   (`num_solver_iterations = 4`); the velocity increments `F h / m` and `I_w^-1 tau h` are
//!   computed once, with the world inverse inertia at the start of the tick;
//! - per substep (symplectic Euler): add the increments; apply rapier's explicit,
//!   momentum-norm-preserving gyroscopic correction `L' = L - (w x L) h`, `L' |L|/|L'|` (body
//!   frame, at the substep's rotation); cap the speeds (400 m/s, and pi/4 rad per tick); then
//!   move the centre of mass by `v h` and rotate by the linearised `q <- normalise((1, w h/2) q)`;
//! - no damping (rapier's default damping is zero), and the centre of mass is what moves: the
//!   base link origin follows from it and the attitude.
//!
//! There is no ground: the vehicle falls through z = 0 (the divergence checks still apply).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use quadsim_controllers::frames;

use super::force_model::{AirState, ForceModel, ForceModelError};
use super::{Applied, Plant, PlantInput, VehicleState};
use crate::airframe::Airframe;
use crate::scenario::{InitialState, RigidPlantConfig};

/// Substeps per physics tick: rapier's default `num_solver_iterations`.
pub const SUBSTEPS: usize = 4;
/// rapier's cap on the linear speed of a body, m/s (`normalized_max_linear_velocity` with a
/// length unit of 1 m).
pub const MAX_LINEAR_SPEED_M_S: f64 = 400.0;
/// rapier's cap on the rotation of a body per tick, rad (the angular speed cap is this over
/// the tick).
pub const MAX_ROTATION_PER_TICK_RAD: f64 = std::f64::consts::FRAC_PI_4;

/// The fast plant could not be built from the airframe.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FastPlantError {
    /// The force model cannot be built (rotor layout or collision shape).
    #[error(transparent)]
    Model(#[from] ForceModelError),
    /// The inertia matrix of the airframe is not invertible.
    #[error("the inertia matrix {0:?} (kg m^2) is not invertible")]
    Inertia([[f64; 3]; 3]),
    /// The mass is not a positive finite number.
    #[error("the mass {0} kg is not a positive finite number")]
    Mass(f64),
    /// The physics step is not a positive finite number.
    #[error("the physics step {0} s is not a positive finite number")]
    Step(f64),
}

/// One airframe as a free rigid body, without contacts.
#[derive(Debug)]
pub struct FastPlant {
    model: ForceModel,
    applied: Applied,
    /// Centre of mass, world frame, m.
    com_w: Vector3<f64>,
    /// Attitude, body to world.
    q: UnitQuaternion<f64>,
    /// Velocity of the centre of mass, world frame, m/s.
    v: Vector3<f64>,
    /// Angular velocity, world frame, rad/s.
    omega: Vector3<f64>,
    /// Centre of mass relative to the base link origin, body frame, m.
    com_b: Vector3<f64>,
    /// Gravity, world frame, m/s^2.
    gravity: Vector3<f64>,
    inv_mass: f64,
    /// `1 / inv_mass`: the mass the way rapier multiplies gravity by it, kg.
    effective_mass: f64,
    /// Body-frame inertia about the centre of mass and its inverse.
    inertia: Matrix3<f64>,
    inv_inertia: Matrix3<f64>,
    /// The airframe's own mass properties (payloads add to them).
    airframe: crate::payload::MassProps,
    specific_force_m_s2: [f64; 3],
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

impl FastPlant {
    /// Builds the vehicle at its initial state (no lift to a ground: there is none), with the
    /// force options of `cfg` (drag; its collision options are not read), gravity
    /// `gravity_m_s2` (m/s^2, along -Z) and physics step `physics_dt_s` (s).
    pub fn new(
        af: &Airframe,
        cfg: &RigidPlantConfig,
        init: &InitialState,
        gravity_m_s2: f64,
        physics_dt_s: f64,
    ) -> Result<Self, FastPlantError> {
        if !(physics_dt_s.is_finite() && physics_dt_s > 0.0) {
            return Err(FastPlantError::Step(physics_dt_s));
        }
        if !(af.mass_kg.is_finite() && af.mass_kg > 0.0) {
            return Err(FastPlantError::Mass(af.mass_kg));
        }
        let model = ForceModel::new(af, cfg, gravity_m_s2)?;
        let i = af.inertia_kg_m2;
        let inertia = Matrix3::from_fn(|r, c| i[r][c]);
        let inv_inertia = inertia
            .try_inverse()
            .filter(|m| m.iter().all(|x| x.is_finite()))
            .ok_or(FastPlantError::Inertia(i))?;
        let q = frames::quat_from_euler_zyx(init.euler_rad);
        let body_rates = frames::euler_rates_to_body(init.euler_rad, init.euler_rate_rad_s);
        let com_b = v3(af.com_m);
        let inv_mass = 1.0 / af.mass_kg;
        Ok(Self {
            applied: model.initial_applied(),
            model,
            com_w: v3(init.position_m) + q * com_b,
            q,
            // rapier's `linvel` is the velocity of the centre of mass.
            v: v3(init.velocity_m_s),
            omega: q * body_rates,
            com_b,
            gravity: Vector3::new(0.0, 0.0, -gravity_m_s2),
            inv_mass,
            effective_mass: 1.0 / inv_mass,
            inertia,
            inv_inertia,
            airframe: crate::payload::MassProps {
                mass_kg: af.mass_kg,
                com_m: af.com_m,
                inertia_kg_m2: af.inertia_kg_m2,
            },
            specific_force_m_s2: [0.0, 0.0, gravity_m_s2],
        })
    }

    /// The rotors, motors, drag and mixer ([`ForceModel`], shared by the fast and rigid
    /// plants): the controller's constants (`info`), hover start, rotor speeds, allocation.
    pub fn force_model(&self) -> &ForceModel {
        &self.model
    }

    /// [`Self::force_model`], to change (start at hover speed, set rotor speeds, allocate).
    pub fn force_model_mut(&mut self) -> &mut ForceModel {
        &mut self.model
    }

    /// rapier's gyroscopic correction of the world angular velocity over `h_s` (s) at attitude
    /// `q`: explicit `L - (w x L) h` in the body frame, rescaled to keep `|L|`.
    fn gyroscopic_corrected(&self, omega: Vector3<f64>, h_s: f64) -> Vector3<f64> {
        let w = self.q.inverse_transform_vector(&omega);
        let momentum = self.inertia * w;
        let total = momentum - w.cross(&momentum) * h_s;
        let total_sq = total.norm_squared();
        if total_sq != 0.0 {
            let capped = total * (momentum.norm_squared() / total_sq).sqrt();
            self.q * (self.inv_inertia * capped)
        } else {
            omega
        }
    }
}

impl Plant for FastPlant {
    fn carry(&mut self, carried: &[(f64, [f64; 3])]) {
        let props = self.airframe.with(carried);
        // The base link stays where it is; the centre of mass moves in it (its velocity is
        // kept, as rapier keeps a body's linvel when its mass properties change).
        let origin = self.com_w - self.q * self.com_b;
        self.com_b = v3(props.com_m);
        self.com_w = origin + self.q * self.com_b;
        self.inv_mass = 1.0 / props.mass_kg;
        self.effective_mass = 1.0 / self.inv_mass;
        let i = props.inertia_kg_m2;
        self.inertia = Matrix3::from_fn(|r, c| i[r][c]);
        // The sum of a positive definite inertia and point masses' is positive definite.
        self.inv_inertia = self.inertia.try_inverse().unwrap_or(self.inv_inertia);
        self.model.carry(&props);
    }

    fn name(&self) -> &str {
        "fast"
    }

    fn state(&self) -> VehicleState {
        let origin = self.com_w - self.q * self.com_b;
        let omega_body = self.q.inverse_transform_vector(&self.omega);
        let euler = frames::euler_zyx_from_quat(&self.q);
        let velocity = self.v + self.omega.cross(&(origin - self.com_w));
        VehicleState {
            position_m: origin.into(),
            velocity_m_s: velocity.into(),
            euler_rad: euler,
            euler_rate_rad_s: frames::body_to_euler_rates(euler, &omega_body),
            body_rate_rad_s: omega_body.into(),
            quaternion: frames::quat_to_wxyz(&self.q),
            specific_force_m_s2: self.specific_force_m_s2,
        }
    }

    fn rotor_count(&self) -> usize {
        self.model.rotor_count()
    }

    fn step(&mut self, input: &PlantInput<'_>, dt_s: f64) {
        self.model.command(input.command);
        let q0 = self.q;
        let omega_body = q0.inverse_transform_vector(&self.omega);
        let v_before = self.v;
        let v_air_body = q0.inverse_transform_vector(&(self.v - v3(input.wind_m_s)));
        let air = AirState {
            omega_body_rad_s: omega_body.into(),
            v_air_body_m_s: v_air_body.into(),
            up_body: q0.inverse_transform_vector(&Vector3::z()).into(),
            com_height_m: self.com_w.z,
        };
        let wrench = self.model.body_wrench(input, &air, dt_s);
        let h = dt_s / SUBSTEPS as f64;
        // Held over the tick: the world force with gravity, and the angular increment with the
        // world inverse inertia at the start (`I_w^-1 (q0 tau_b) = q0 (I^-1 tau_b)`).
        let force_w = q0 * v3(wrench.force_n) + self.gravity * self.effective_mass + v3(input.push.force_world_n);
        let dv = force_w * self.inv_mass * h;
        let domega = q0 * (self.inv_inertia * v3(wrench.torque_nm)) * h;
        let max_angular = MAX_ROTATION_PER_TICK_RAD / dt_s;
        for _ in 0..SUBSTEPS {
            self.v += dv;
            self.omega = self.gyroscopic_corrected(self.omega + domega, h);
            let speed = self.v.norm();
            if speed > MAX_LINEAR_SPEED_M_S {
                self.v *= MAX_LINEAR_SPEED_M_S / speed;
            }
            let rate = self.omega.norm();
            if rate > max_angular {
                self.omega *= max_angular / rate;
            }
            let half = self.omega * (h * 0.5);
            let turned = Quaternion::new(1.0, half.x, half.y, half.z) * self.q.into_inner();
            self.q = UnitQuaternion::new_normalize(turned);
            self.com_w += self.v * h;
        }
        let accel = (self.v - v_before) / dt_s - self.gravity;
        self.specific_force_m_s2 = self.q.inverse_transform_vector(&accel).into();
        self.model.record(&mut self.applied);
    }

    fn applied(&self) -> &Applied {
        &self.applied
    }

    fn battery(&self) -> Option<super::battery::BatteryTelemetry> {
        self.model.battery()
    }
}
