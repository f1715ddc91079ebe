//! Scenario files: what to fly, for how long, against which faults, with which controller.
//!
//! A scenario is TOML (unknown keys rejected). Every section has defaults; the paper scenarios
//! in `assets/scenarios/` spell out what they rely on. See `load` for reading a file with
//! `--set` overrides and `validate` for the range checks.

mod acts;
mod battery;
pub mod bounds;
mod load;
mod log_format;
pub mod reference;
mod schema;
#[cfg(test)]
mod schema_tests;
mod shape;
mod validate;
mod vehicles;
mod video;

use quadsim_controllers::{AirframeInfo, Reference};
use serde::{Deserialize, Serialize};

pub use crate::faults::{
    ActuatorFault, BatteryFault, FaultValues, FaultsConfig, InputChannel, RotorEffect, RotorFault, SensorChannel,
    SensorFault,
};

pub use battery::BatteryConfig;

pub use load::{NoBuiltins, Override, Resolver, load_str, load_with};
pub use log_format::{LogFormat, LogFormats, McapConfig, McapPrecision};
pub use schema::{schema, schema_text};
pub use validate::{MAX_VIDEO_SIZE_PX, MIN_VIDEO_SIZE_PX, validate, video_fps, video_size};
pub use vehicles::{Formation, MAX_VEHICLES, VehicleConfig};
pub use video::{CameraKind, DEFAULT_FIXED_EYE_M, DEFAULT_FOV_DEG, VideoConfig};

/// A complete scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The file the scenario was read from (set by [`load_str`] and [`load_with`]; names it in errors).
    #[serde(skip)]
    pub source: std::path::PathBuf,
    /// Short name (default: the file stem); used for output folders.
    #[serde(default)]
    pub name: String,
    /// One line on what the scenario shows.
    #[serde(default)]
    pub description: String,
    /// Simulated time, s.
    pub duration: f64,
    /// Seed of every random process of the run.
    #[serde(default)]
    pub seed: u64,
    /// Airframe URDF of the rigid plant (relative to the scenario file, or absolute; resolved to
    /// a usable path when the scenario is loaded).
    #[serde(default)]
    pub airframe: Option<std::path::PathBuf>,
    /// Which plant to fly.
    #[serde(default)]
    pub plant: PlantConfig,
    /// Airframe constants of the paper plant (and the controller's model there; on the rigid
    /// plant the controller's constants come from the URDF).
    #[serde(default)]
    pub vehicle: AirframeInfo,
    /// Control and physics rates.
    #[serde(default)]
    pub rates: Rates,
    /// Initial state of the vehicle.
    #[serde(default)]
    pub initial: InitialState,
    /// Position and yaw references.
    #[serde(default)]
    pub reference: ReferenceConfig,
    /// Unmodelled angular-acceleration disturbance d of eq. (1).
    #[serde(default)]
    pub disturbance: DisturbanceConfig,
    /// Scheduled faults.
    #[serde(default)]
    pub faults: FaultsConfig,
    /// Wind layers (rigid plant).
    #[serde(default)]
    pub wind: crate::wind::WindConfig,
    /// Sensor models (default: perfect).
    #[serde(default)]
    pub sensors: crate::sensors::SensorsConfig,
    /// Control latency: delay lines on the command and the measurement (default: none).
    #[serde(default)]
    pub latency: crate::latency::LatencyConfig,
    /// Payloads carried over windows: point masses the controller is not told of (rigid, fast
    /// and paper plants; default: none).
    #[serde(default)]
    pub payloads: Vec<crate::payload::Payload>,
    /// External pushes on the vehicle: forces and torques over windows (default: none).
    #[serde(default)]
    pub pushes: Vec<crate::push::Push>,
    /// Parameter mismatch: the plant flies a scaled airframe, the controller is built for the
    /// nominal one (default: none).
    #[serde(default)]
    pub mismatch: crate::mismatch::MismatchConfig,
    /// Obstacles, world bounds and crash criteria (rigid plant).
    #[serde(default)]
    pub world: crate::world::WorldConfig,
    /// Controller choice and its parameters (parsed by the registry entry `kind` names).
    #[serde(default)]
    pub controller: ControllerSection,
    /// Metric windows.
    #[serde(default)]
    pub metrics: MetricsConfig,
    /// Output options.
    #[serde(default)]
    pub log: LogConfig,
    /// Video options (`quadsim run --render`, `quadsim render`); the command line overrides them.
    #[serde(default)]
    pub video: VideoConfig,
    /// Several vehicles in one world (`[[vehicles]]`; none: the one vehicle the sections above
    /// describe). See [`VehicleConfig`] and [`Scenario::vehicle_views`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub vehicles: Vec<VehicleConfig>,
}

impl Scenario {
    /// Control steps of a whole run: `duration * rates.control_hz`, rounded.
    pub fn control_steps(&self) -> u64 {
        (self.duration * self.rates.control_hz).round() as u64
    }
}

/// `[controller]`: `kind` names a registry entry; every other key of the table belongs to that
/// entry, which parses and validates it when the controller is built (unknown keys are errors
/// naming the dotted key).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerSection {
    /// Registry name of the controller (`quadsim controllers` lists them).
    #[serde(default = "default_controller_kind")]
    pub kind: String,
    /// The entry's parameters, e.g. `[controller.proposed]`, `[controller.pid]`.
    #[serde(flatten)]
    pub params: toml::Table,
}

fn default_controller_kind() -> String {
    "proposed".to_string()
}

impl Default for ControllerSection {
    fn default() -> Self {
        Self {
            kind: default_controller_kind(),
            params: toml::Table::new(),
        }
    }
}

/// The plant kinds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PlantKind {
    /// The paper's equation (1), integrated with RK4 at the control step.
    #[default]
    Paper,
    /// A URDF airframe flying as a rapier rigid body, per-rotor forces (`airframe` key), with
    /// the ground and the obstacles of `[world]`.
    Rigid,
    /// The rigid plant's airframe and force model (`airframe` key, the force options of
    /// `[plant.rigid]`, at `rates.physics_hz`) integrated without rapier, for throughput: no
    /// world, so no ground (the vehicle falls through z = 0; the divergence checks still apply)
    /// and no contacts (`world.obstacles` is refused, crashes are not judged). Agrees with the
    /// rigid plant when nothing touches.
    Fast,
}

/// `[plant]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PlantConfig {
    /// Plant kind.
    pub kind: PlantKind,
    /// Options of the rigid plant (the fast plant reads the force options: drag, `aero`,
    /// `motor`, `battery` and `start_at_hover_speed`).
    pub rigid: RigidPlantConfig,
}

/// `[plant.rigid]`: the rigid-body world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct RigidPlantConfig {
    /// A ground plane at z = 0 (rigid plant; the fast plant has none).
    pub ground: bool,
    /// Coulomb friction coefficient of the ground, dimensionless (rigid plant).
    pub ground_friction: f64,
    /// Restitution coefficient of the ground, dimensionless (0: no bounce, 1: elastic; rigid
    /// plant).
    pub ground_restitution: f64,
    /// Body drag coefficient Cd, dimensionless (quadratic drag `0.5 rho Cd A |v| v` per body axis).
    pub drag_coefficient: f64,
    /// Air density, kg/m^3.
    pub air_density_kg_m3: f64,
    /// Frontal areas along body x, y, z, m^2 (default: from the collision bounding box).
    pub drag_area_m2: Option<[f64; 3]>,
    /// Start with every rotor at the speed that carries the weight (instead of at rest).
    pub start_at_hover_speed: bool,
    /// `[plant.rigid.aero]`: rotor aerodynamics, body drag model and ground effect.
    pub aero: AeroConfig,
    /// `[plant.rigid.motor]`: motor lag and rotor inertia.
    pub motor: MotorConfig,
    /// `[plant.rigid.battery]`: a battery pack whose voltage limits the rotor speeds, with a
    /// low-voltage cut-off (default: off, an ideal supply; `docs/battery.md`).
    pub battery: BatteryConfig,
}

/// The body drag model (`plant.rigid.aero.body_drag`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BodyDragModel {
    /// The airframe's own coefficients when its file gives any aerodynamics (`<quadsim_aero>`,
    /// gym-pybullet-drones' `drag_coeff_*`), else the collision box.
    #[default]
    Auto,
    /// `0.5 rho Cd A |v| v` per body axis with the collision box's frontal areas
    /// (`drag_coefficient`, `air_density_kg_m3`, `drag_area_m2`): quadsim's older model, a guess.
    Box,
    /// RotorPy's parasitic drag `-|v| diag(c) v` with `body_drag_n_s2_m2` or the file's
    /// `body_drag` (0 when neither gives it).
    Coefficients,
    /// No body drag.
    None,
}

/// The ground-effect model (`plant.rigid.aero.ground_effect`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum GroundEffectModel {
    /// The airframe file's model (gym-pybullet-drones files: `empirical` with their
    /// `gnd_eff_coeff`), none when it names none.
    #[default]
    Auto,
    /// No ground effect.
    None,
    /// Cheeseman and Bennett (1955): `T / T_inf = 1 / (1 - (R / 4 h)^2)`, held below h = R / 2.
    CheesemanBennett,
    /// gym-pybullet-drones' fit: `T / T_inf = 1 + c (R / 4 h)^2`, h held at its clip height.
    Empirical,
}

/// `[plant.rigid.aero]`: every key overrides the airframe file's value (`docs/aerodynamics.md`
/// lists each term's source and size). Left out, a term is the file's, else off.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct AeroConfig {
    /// Body drag model.
    pub body_drag: BodyDragModel,
    /// Body drag coefficients along body x, y, z, N/(m/s)^2 (`body_drag = "coefficients"`, or
    /// `"auto"`).
    pub body_drag_n_s2_m2: Option<[f64; 3]>,
    /// Rotor drag (H-force) coefficient k_d, N per (rad/s)(m/s) = kg/rad.
    pub rotor_drag_kg_rad: Option<f64>,
    /// Induced-inflow coefficient k_z, kg/rad.
    pub induced_inflow_kg_rad: Option<f64>,
    /// Translational-lift coefficient k_h, N/(m/s)^2 = kg/m.
    pub translational_lift_kg_m: Option<f64>,
    /// Blade-flapping moment coefficient k_flap, N m per (rad/s)(m/s) = kg m/rad.
    pub flapping_kg_m_rad: Option<f64>,
    /// Ground-effect model.
    pub ground_effect: GroundEffectModel,
    /// The empirical model's coefficient, dimensionless (default: the file's `gnd_eff_coeff`).
    pub ground_effect_coeff: Option<f64>,
    /// Propeller radius of every rotor, m (default: the file's `radius` / `prop_radius`).
    pub rotor_radius_m: Option<f64>,
}

/// `[plant.rigid.motor]`: the motors' first-order lag and the rotors' inertia.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct MotorConfig {
    /// Model the motor lag (false: each rotor reaches its command within the tick).
    pub lag: bool,
    /// Spin-up time constant of every rotor, s (default: the airframe file's `time_constant`).
    pub time_constant_up_s: Option<f64>,
    /// Spin-down time constant of every rotor, s (default: the file's `time_constant_down`,
    /// else its spin-up one).
    pub time_constant_down_s: Option<f64>,
    /// Model the rotors' inertia: the reaction to their angular acceleration and their
    /// gyroscopic torque (false: massless rotors).
    pub rotor_inertia: bool,
    /// Inertia of every rotor about its axis, kg m^2 (default: the file's `inertia`).
    pub rotor_inertia_kg_m2: Option<f64>,
}

impl Default for MotorConfig {
    fn default() -> Self {
        Self {
            lag: true,
            time_constant_up_s: None,
            time_constant_down_s: None,
            rotor_inertia: true,
            rotor_inertia_kg_m2: None,
        }
    }
}

impl Default for RigidPlantConfig {
    fn default() -> Self {
        Self {
            ground: true,
            ground_friction: 0.8,
            ground_restitution: 0.1,
            drag_coefficient: 1.0,
            air_density_kg_m3: 1.225,
            drag_area_m2: None,
            start_at_hover_speed: false,
            aero: AeroConfig::default(),
            motor: MotorConfig::default(),
            battery: BatteryConfig::default(),
        }
    }
}

/// `[rates]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct Rates {
    /// Control rate, Hz (the paper: Ts = 0.0025 s, 400 Hz). The paper plant integrates at this
    /// rate too.
    pub control_hz: f64,
    /// Physics rate of the rigid and the fast plant, Hz: an integer multiple of `control_hz`, so that every
    /// control step lasts the same whole number of physics ticks. Default: the smallest multiple
    /// of `control_hz` that is at least [`Rates::MIN_DEFAULT_PHYSICS_HZ`] (800 Hz at 400 Hz).
    /// The paper plant integrates at the control rate: setting it there is an error.
    pub physics_hz: Option<f64>,
}

impl Rates {
    /// The default physics rate is the smallest multiple of the control rate at or above this, Hz.
    pub const MIN_DEFAULT_PHYSICS_HZ: f64 = 800.0;

    /// The physics rate of the rigid and the fast plant, Hz (see [`Rates::physics_hz`]).
    pub fn rigid_physics_hz(&self) -> f64 {
        self.physics_hz.unwrap_or_else(|| {
            let m = (Self::MIN_DEFAULT_PHYSICS_HZ / self.control_hz).ceil().max(1.0);
            m * self.control_hz
        })
    }
}

impl Default for Rates {
    fn default() -> Self {
        Self {
            control_hz: 400.0,
            physics_hz: None,
        }
    }
}

/// `[initial]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct InitialState {
    /// World position, m.
    pub position_m: [f64; 3],
    /// World velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Roll, pitch, yaw, rad.
    pub euler_rad: [f64; 3],
    /// Euler-angle rates, rad/s.
    pub euler_rate_rad_s: [f64; 3],
}

/// A reference axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// x, m.
    X,
    /// y, m.
    Y,
    /// z, m.
    Z,
    /// yaw, rad.
    Yaw,
}

/// A step of one reference axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReferenceStep {
    /// When the step happens, s (the new value holds from this time on).
    pub time_s: f64,
    /// Which axis.
    pub axis: Axis,
    /// New value, m (rad for yaw).
    pub value: f64,
}

/// A waypoint: the reference reaches this position and yaw at `time_s`, moving linearly from
/// the previous waypoint (or the initial reference at t = 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// When the waypoint becomes the reference, s.
    pub time_s: f64,
    /// Position, m.
    pub position_m: [f64; 3],
    /// Yaw, rad.
    #[serde(default)]
    pub yaw_rad: f64,
}

/// `[reference]`.
///
/// Either a constant setpoint with `steps` and linear `waypoints`, or a smooth `trajectory`
/// with feed-forward (module [`crate::trajectory`]); a trajectory together with `steps` or
/// `waypoints` is rejected at load.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ReferenceConfig {
    /// Reference before the first step (not used with a `trajectory`).
    pub initial: Reference,
    /// Steps of single axes, in any order.
    pub steps: Vec<ReferenceStep>,
    /// Waypoints (every axis at once), in any order, joined linearly in time; `steps` override
    /// their axis from their time on.
    pub waypoints: Vec<Waypoint>,
    /// A smooth trajectory (`circle`, `figure_eight`, `min_snap`) giving position, velocity,
    /// acceleration, jerk, yaw and yaw rate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<crate::trajectory::TrajectoryConfig>,
    /// A world-frame offset added to every reference position, m (a formation follower flies
    /// its leader's reference moved by it); none by default.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub offset_m: Option<[f64; 3]>,
}

impl ReferenceConfig {
    /// Checks the trajectory and that it is not combined with steps or waypoints.
    pub fn validate_trajectory(&self) -> Result<(), crate::check::Invalid> {
        self.trajectory_follower().map(|_| ())
    }

    /// The trajectory built (the min-snap problem solved once), after checking it is not
    /// combined with steps or waypoints; `None` without one.
    fn trajectory_follower(&self) -> Result<Option<crate::trajectory::Follower>, crate::check::Invalid> {
        let Some(t) = &self.trajectory else {
            return Ok(None);
        };
        for (key, n) in [
            ("reference.steps", self.steps.len()),
            ("reference.waypoints", self.waypoints.len()),
        ] {
            if n > 0 {
                return Err(crate::check::Invalid::new(
                    key,
                    "cannot be combined with reference.trajectory (the trajectory defines the whole \
                     reference and its derivatives); remove one of them",
                ));
            }
        }
        t.build("reference.trajectory").map(Some)
    }

    /// The schedule, or the error of an invalid trajectory (dotted key and reason).
    pub fn try_schedule(&self) -> Result<ReferenceSchedule, crate::check::Invalid> {
        let trajectory = self.trajectory_follower()?;
        let mut steps = self.steps.clone();
        steps.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        let mut waypoints = self.waypoints.clone();
        waypoints.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        Ok(ReferenceSchedule {
            initial: self.initial,
            current: self.initial,
            steps,
            next: 0,
            waypoints,
            segment: 0,
            trajectory,
            offset_m: self.offset_m,
        })
    }

    /// The steps in time order (stable for equal times: file order wins last).
    ///
    /// # Panics
    /// On a trajectory that [`ReferenceConfig::validate_trajectory`] rejects; a loaded scenario
    /// has passed it (use [`ReferenceConfig::try_schedule`] for unchecked ones).
    pub fn schedule(&self) -> ReferenceSchedule {
        match self.try_schedule() {
            Ok(s) => s,
            Err(e) => panic!("invalid {} (the scenario was not validated): {}", e.key, e.reason),
        }
    }
}

/// A reference schedule read forward in time (no allocation per step). Waypoints are reached
/// at their times, moving linearly in between (from the initial reference at t = 0 to the
/// first waypoint) and reporting the segment's constant velocity and yaw rate; steps then set
/// their axis from their time on, with zero derivatives on that axis. A trajectory gives the
/// whole reference with its analytic derivatives.
#[derive(Debug, Clone)]
pub struct ReferenceSchedule {
    initial: Reference,
    current: Reference,
    steps: Vec<ReferenceStep>,
    next: usize,
    waypoints: Vec<Waypoint>,
    segment: usize,
    trajectory: Option<crate::trajectory::Follower>,
    offset_m: Option<[f64; 3]>,
}

/// Sets one axis of `r` to a step's value, with zero derivatives.
fn apply_step(r: &mut Reference, s: &ReferenceStep) {
    let k = match s.axis {
        Axis::X => 0,
        Axis::Y => 1,
        Axis::Z => 2,
        Axis::Yaw => {
            r.yaw_rad = s.value;
            r.yaw_rate_rad_s = 0.0;
            return;
        }
    };
    r.position_m[k] = s.value;
    r.velocity_m_s[k] = 0.0;
    r.acceleration_m_s2[k] = 0.0;
    r.jerk_m_s3[k] = 0.0;
}

impl ReferenceSchedule {
    /// The waypoint trajectory at `t_s` (None without waypoints).
    fn waypoint_reference(&mut self, t_s: f64) -> Option<Reference> {
        let last = self.waypoints.last()?;
        if t_s >= last.time_s {
            return Some(Reference {
                position_m: last.position_m,
                yaw_rad: last.yaw_rad,
                ..Default::default()
            });
        }
        while self.waypoints[self.segment].time_s <= t_s {
            self.segment += 1;
        }
        let b = &self.waypoints[self.segment];
        let (t0, p0, y0) = match self.segment.checked_sub(1).map(|i| &self.waypoints[i]) {
            Some(a) => (a.time_s, a.position_m, a.yaw_rad),
            None => (0.0, self.initial.position_m, self.initial.yaw_rad),
        };
        let span = b.time_s - t0;
        let (f, rate) = if span > 0.0 {
            (((t_s - t0) / span).clamp(0.0, 1.0), 1.0 / span)
        } else {
            (1.0, 0.0)
        };
        Some(Reference {
            position_m: std::array::from_fn(|k| p0[k] + f * (b.position_m[k] - p0[k])),
            yaw_rad: y0 + f * (b.yaw_rad - y0),
            velocity_m_s: std::array::from_fn(|k| rate * (b.position_m[k] - p0[k])),
            yaw_rate_rad_s: rate * (b.yaw_rad - y0),
            ..Default::default()
        })
    }

    /// The reference at `t_s`; times must not decrease between calls.
    pub fn advance(&mut self, t_s: f64) -> Reference {
        let mut r = self.unmoved(t_s);
        // Only with an offset: adding a zero would turn a -0.0 into 0.0 in the log.
        if let Some(o) = self.offset_m {
            for (p, o) in r.position_m.iter_mut().zip(o) {
                *p += o;
            }
        }
        r
    }

    /// [`Self::advance`] before the offset.
    fn unmoved(&mut self, t_s: f64) -> Reference {
        if let Some(t) = &mut self.trajectory {
            return t.advance(t_s);
        }
        while let Some(s) = self.steps.get(self.next).filter(|s| s.time_s <= t_s) {
            apply_step(&mut self.current, s);
            self.next += 1;
        }
        let Some(mut r) = self.waypoint_reference(t_s) else {
            return self.current;
        };
        for s in &self.steps[..self.next] {
            apply_step(&mut r, s);
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn waypoints_are_reached_at_their_times_linearly() {
        let cfg = ReferenceConfig {
            initial: Reference {
                position_m: [0.0, 0.0, 1.0],
                yaw_rad: 0.0,
                ..Default::default()
            },
            steps: vec![ReferenceStep {
                time_s: 5.0,
                axis: Axis::Z,
                value: 2.0,
            }],
            waypoints: vec![
                Waypoint {
                    time_s: 2.0,
                    position_m: [2.0, 0.0, 1.0],
                    yaw_rad: 0.0,
                },
                Waypoint {
                    time_s: 4.0,
                    position_m: [2.0, 4.0, 1.0],
                    yaw_rad: 1.0,
                },
            ],
            trajectory: None,
            offset_m: None,
        };
        let mut s = cfg.schedule();
        assert_eq!(s.advance(1.0).position_m, [1.0, 0.0, 1.0]);
        assert_eq!(s.advance(2.0).position_m, [2.0, 0.0, 1.0]);
        let r = s.advance(3.0);
        assert_eq!(r.position_m, [2.0, 2.0, 1.0]);
        assert_eq!(r.yaw_rad, 0.5);
        assert_eq!(r.velocity_m_s, [0.0, 2.0, 0.0]);
        assert_eq!(r.yaw_rate_rad_s, 0.5);
        assert_eq!(s.advance(4.5).position_m, [2.0, 4.0, 1.0]);
        // The step on z overrides the waypoints' z from 5 s on.
        let r = s.advance(6.0);
        assert_eq!(r.position_m, [2.0, 4.0, 2.0]);
        assert_eq!(r.velocity_m_s, [0.0; 3]);
    }

    #[test]
    fn steps_report_zero_derivatives_and_override_a_waypoint_axis_velocity() {
        let cfg = ReferenceConfig {
            steps: vec![ReferenceStep {
                time_s: 1.0,
                axis: Axis::X,
                value: 5.0,
            }],
            waypoints: vec![Waypoint {
                time_s: 4.0,
                position_m: [4.0, 8.0, 0.0],
                yaw_rad: 0.0,
            }],
            ..Default::default()
        };
        let mut s = cfg.schedule();
        assert_eq!(s.advance(0.5).velocity_m_s, [1.0, 2.0, 0.0]);
        let r = s.advance(2.0);
        assert_eq!(r.position_m, [5.0, 4.0, 0.0]);
        assert_eq!(r.velocity_m_s, [0.0, 2.0, 0.0]);
    }

    /// The resolved scenario (written next to a run's log) reads back to the same trajectory.
    #[test]
    fn a_trajectory_survives_the_resolved_scenario_round_trip() {
        let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/scenarios/figure_eight.toml");
        let (sc, _) = load_with(file, &[], &NoBuiltins).expect("the shipped file loads");
        assert!(sc.reference.trajectory.is_some());
        let text = toml::to_string(&sc).expect("serializes");
        let back: Scenario = toml::from_str(&text).expect("reads back");
        assert_eq!(back.reference, sc.reference);
    }

    #[test]
    fn a_trajectory_with_steps_or_waypoints_is_rejected() {
        let text = "duration = 5.0\n[reference]\nsteps = [{ time_s = 1.0, axis = \"x\", value = 1.0 }]\n\
                    [reference.trajectory]\nkind = \"circle\"\ncentre_m = [0.0, 0.0, 1.0]\nradius_m = 1.0\nperiod_s = 4.0\n";
        let e = load_str(text, std::path::Path::new("t.toml"), &[]).expect_err("rejected");
        let msg = e.to_string();
        assert!(msg.contains("reference.steps") && msg.contains("t.toml"), "{msg}");
        let text = "duration = 5.0\n[reference.trajectory]\nkind = \"figure_eight\"\ncentre_m = [0.0, 0.0, 1.0]\n\
                    half_size_m = [1.0, 0.0]\nperiod_s = 4.0\n";
        let msg = load_str(text, std::path::Path::new("t.toml"), &[])
            .expect_err("rejected")
            .to_string();
        assert!(msg.contains("reference.trajectory.half_size_m[1]"), "{msg}");
    }
}

/// `[disturbance]`: d_phi, d_theta, d_psi of eq. (1), constant over a window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DisturbanceConfig {
    /// Angular accelerations (roll, pitch, yaw), rad/s^2.
    pub angular_accel_rad_s2: [f64; 3],
    /// Onset, s (active for t >= start).
    pub start_s: f64,
}

impl Default for DisturbanceConfig {
    fn default() -> Self {
        Self {
            angular_accel_rad_s2: [0.0; 3],
            start_s: 0.0,
        }
    }
}

impl DisturbanceConfig {
    /// The disturbance at `t_s`, rad/s^2.
    pub fn at(&self, t_s: f64) -> [f64; 3] {
        if t_s >= self.start_s {
            self.angular_accel_rad_s2
        } else {
            [0.0; 3]
        }
    }
}

/// `[metrics]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsConfig {
    /// Window of the tracking RMSE, s (paper-notes: [40, 100]).
    pub window_s: [f64; 2],
    /// Recovery after a fault (the main job's `metrics.md`, `compare`, campaigns): the
    /// position error must come back within this band above its pre-fault level, and stay
    /// there, m.
    pub recovery_band_m: f64,
    /// The pre-fault level of the position error: its largest value over this time before the
    /// fault's onset, s.
    pub pre_fault_s: f64,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        Self {
            window_s: [40.0, 100.0],
            recovery_band_m: 0.1,
            pre_fault_s: 5.0,
        }
    }
}

/// `[log]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct LogConfig {
    /// What the run keeps as a time series: every control step (`full`), one row every
    /// `every_s` (`decimated`), or none (`summary`: only `summary.json` and the metrics, which are
    /// always computed over every control step).
    pub mode: LogMode,
    /// Interval between logged rows in `decimated` mode, s (rounded to whole control steps).
    pub every_s: f64,
    /// With `full`: log every physics tick instead of every control step (same on the paper
    /// plant).
    pub every_tick: bool,
    /// The files the rows go to: `"csv"` (`log.csv`, the default), `"mcap"` (`log.mcap`, for
    /// Foxglove and PlotJuggler), or a list of both.
    #[serde(skip_serializing_if = "LogFormats::is_default")]
    pub format: LogFormats,
    /// How `log.mcap` is written.
    #[serde(skip_serializing_if = "McapConfig::is_default")]
    pub mcap: McapConfig,
}

impl Default for LogConfig {
    fn default() -> Self {
        Self {
            mode: LogMode::Full,
            every_s: 0.1,
            every_tick: false,
            format: LogFormats::default(),
            mcap: McapConfig::default(),
        }
    }
}

/// `log.mode`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum LogMode {
    /// A row per control step (or per physics tick with `every_tick`).
    #[default]
    Full,
    /// A row every `log.every_s`.
    Decimated,
    /// No time series.
    Summary,
}
