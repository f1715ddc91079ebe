//! Plain data exchanged between the simulator and a controller.
//!
//! Frames: world frame Z-up (x, y, z in metres), body frame x forward, y left, z up. Attitude is
//! given as Z-Y-X Euler angles (yaw psi, then pitch theta, then roll phi), radians.

use serde::{Deserialize, Serialize};

/// What the sensors report at a control step (possibly faulty; the controller never sees the
/// true faults).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Measurement {
    /// World-frame position, m.
    pub position_m: [f64; 3],
    /// World-frame velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Roll, pitch, yaw (Z-Y-X Euler angles), rad.
    pub euler_rad: [f64; 3],
    /// Gyroscope: body angular rates p, q, r, rad/s. On the paper plant, whose equation (1) is
    /// written in Euler-angle rates, these are the Euler rates (the paper identifies the two).
    pub gyro_rad_s: [f64; 3],
    /// Accelerometer: specific force (acceleration minus gravity) in the body frame, m/s^2
    /// (about (0, 0, 9.81) in hover).
    pub accel_m_s2: [f64; 3],
}

/// The setpoint of the outer loop: position and heading, with the time derivatives a
/// trajectory knows (feed-forward).
///
/// The derivatives are zero for a constant setpoint: steps report zero (the step itself is not
/// differentiated), linear waypoints the segment's constant velocity, and the trajectories of
/// `reference.trajectory` their analytic (or polynomial) derivatives. Build one with
/// `Reference { position_m, yaw_rad, ..Default::default() }`. In a scenario file
/// (`reference.initial`) only `position_m` and `yaw_rad` are read; the derivatives are not part
/// of the file format.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Desired world-frame position, m.
    pub position_m: [f64; 3],
    /// Desired yaw, rad.
    pub yaw_rad: f64,
    /// Desired world-frame velocity, m/s (feed-forward; zero for a constant setpoint).
    #[serde(skip)]
    pub velocity_m_s: [f64; 3],
    /// Desired world-frame acceleration, m/s^2 (feed-forward).
    #[serde(skip)]
    pub acceleration_m_s2: [f64; 3],
    /// Desired world-frame jerk, m/s^3 (feed-forward).
    #[serde(skip)]
    pub jerk_m_s3: [f64; 3],
    /// Desired yaw rate, rad/s (feed-forward).
    #[serde(skip)]
    pub yaw_rate_rad_s: f64,
}

/// Limits of the virtual inputs U1..U4 (the paper's input saturation).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct InputLimits {
    /// Minimum total thrust U1, N.
    pub u1_min_n: f64,
    /// Maximum total thrust U1, N.
    pub u1_max_n: f64,
    /// Symmetric limit of the roll torque U2, N m.
    pub u2_max_nm: f64,
    /// Symmetric limit of the pitch torque U3, N m.
    pub u3_max_nm: f64,
    /// Symmetric limit of the yaw torque U4, N m.
    pub u4_max_nm: f64,
}

impl InputLimits {
    /// Clamps a wrench [U1 (N), U2, U3, U4 (N m)] into the limits.
    pub fn saturate(&self, u: [f64; 4]) -> [f64; 4] {
        [
            u[0].clamp(self.u1_min_n, self.u1_max_n),
            u[1].clamp(-self.u2_max_nm, self.u2_max_nm),
            u[2].clamp(-self.u3_max_nm, self.u3_max_nm),
            u[3].clamp(-self.u4_max_nm, self.u4_max_nm),
        ]
    }

    /// True when the wrench lies within the limits (inclusive).
    pub fn contains(&self, u: [f64; 4]) -> bool {
        self.saturate(u) == u
    }
}

/// Constants of the airframe that a model-based controller may use.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct AirframeInfo {
    /// Total mass, kg.
    pub mass_kg: f64,
    /// Principal moments of inertia about the body x, y, z axes (I1, I2, I3), kg m^2.
    pub inertia_kg_m2: [f64; 3],
    /// Distance from the centre of mass to each rotor (the paper's L), m.
    pub arm_length_m: f64,
    /// Rotor thrust coefficient b: F = b Omega^2, N s^2.
    pub thrust_coeff_n_s2: f64,
    /// Rotor drag-torque coefficient c: tau = c Omega^2, N m s^2.
    pub drag_coeff_nm_s2: f64,
    /// Rotor inertia I_Omega, kg m^2.
    pub rotor_inertia_kg_m2: f64,
    /// Gravitational acceleration, m/s^2.
    pub gravity_m_s2: f64,
    /// Input saturation.
    pub limits: InputLimits,
    /// The rotors, in the order of [`Command::RotorSpeeds`]. Not part of a scenario's
    /// `[vehicle]` table: the paper plant fills the '+' layout of eq. (2)
    /// ([`AirframeInfo::with_plus_rotors`]), the rigid plant the URDF's rotors.
    #[serde(skip)]
    pub rotors: Vec<RotorInfo>,
    /// How a wrench command reaches the vehicle (filled by the plant, like `rotors`).
    #[serde(skip)]
    pub actuation: Actuation,
}

/// How a [`Command::Wrench`] reaches the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Actuation {
    /// The wrench acts as commanded after the box clamp of [`AirframeInfo::limits`] (the paper
    /// plant, eq. (1)).
    #[default]
    Box,
    /// The wrench is mixed onto [`AirframeInfo::rotors`], each within its speeds (the rigid
    /// plant): not every wrench inside the box can be made.
    Rotors,
}

/// One rotor as a controller sees it (body frame, positions relative to the centre of mass).
///
/// Thrust `thrust_coeff_n_s2 w^2` along `axis`; reaction (drag) torque
/// `spin_sign torque_coeff_nm_s2 w^2` along `axis`, with `w` in rad/s.
#[derive(Debug, Clone, PartialEq)]
pub struct RotorInfo {
    /// Hub position relative to the centre of mass, body frame, m.
    pub position_m: [f64; 3],
    /// Unit thrust axis, body frame.
    pub axis: [f64; 3],
    /// Sign of the reaction torque along the axis: -1 for a counter-clockwise propeller (seen
    /// from above), +1 for a clockwise one.
    pub spin_sign: f64,
    /// Thrust coefficient, N per (rad/s)^2.
    pub thrust_coeff_n_s2: f64,
    /// Drag-torque coefficient, N m per (rad/s)^2.
    pub torque_coeff_nm_s2: f64,
    /// Minimum rotor speed, rad/s.
    pub min_speed_rad_s: f64,
    /// Maximum rotor speed, rad/s.
    pub max_speed_rad_s: f64,
    /// First-order motor time constant, s (0: ideal motor, as on the paper plant).
    pub time_constant_s: f64,
    /// Rotor (motor + propeller) inertia about its axis, kg m^2.
    pub inertia_kg_m2: f64,
}

impl RotorInfo {
    /// The wrench [thrust along body z (N), torque about x, y, z (N m)] per unit `w^2` of this
    /// rotor: its column of the allocation matrix.
    pub fn allocation_column(&self) -> [f64; 4] {
        let f = self.axis.map(|a| a * self.thrust_coeff_n_s2);
        let p = self.position_m;
        let moment = [
            p[1] * f[2] - p[2] * f[1],
            p[2] * f[0] - p[0] * f[2],
            p[0] * f[1] - p[1] * f[0],
        ];
        let drag = self.axis.map(|a| a * self.spin_sign * self.torque_coeff_nm_s2);
        [f[2], moment[0] + drag[0], moment[1] + drag[1], moment[2] + drag[2]]
    }

    /// Thrust at the maximum speed, N.
    pub fn max_thrust_n(&self) -> f64 {
        self.thrust_coeff_n_s2 * self.max_speed_rad_s * self.max_speed_rad_s
    }
}

impl AirframeInfo {
    /// The paper's Table 2 with the corrections of `paper-notes.md`: b = 2.9842e-5 N s^2,
    /// c = 3.2320e-7 N m s^2, I_Omega = 6e-5 kg m^2, 0 <= U1 <= 14.5 N, |U2|, |U3| <= 0.35 N m,
    /// |U4| <= 78.6 N m.
    pub fn paper() -> Self {
        Self {
            mass_kg: 0.74,
            inertia_kg_m2: [0.004, 0.004, 0.0084],
            arm_length_m: 0.1,
            thrust_coeff_n_s2: 2.9842e-5,
            drag_coeff_nm_s2: 3.2320e-7,
            rotor_inertia_kg_m2: 6e-5,
            gravity_m_s2: 9.81,
            limits: InputLimits {
                u1_min_n: 0.0,
                u1_max_n: 14.5,
                u2_max_nm: 0.35,
                u3_max_nm: 0.35,
                u4_max_nm: 78.6,
            },
            rotors: Vec::new(),
            actuation: Actuation::Box,
        }
        .with_plus_rotors()
    }

    /// The same constants with [`AirframeInfo::rotors`] set to the paper's '+' layout of
    /// eq. (2): rotor 1 at -x, 2 at -y, 3 at +x, 4 at +y at `arm_length_m`, thrust along +z,
    /// rotors 1 and 3 counter-clockwise, 2 and 4 clockwise, so that U2 = (F4 - F2) L,
    /// U3 = (F1 - F3) L and U4 = (c/b)(-F1 + F2 - F3 + F4). The maximum speed is the one at
    /// which the four rotors give `limits.u1_max_n`; motors are ideal (time constant 0).
    pub fn with_plus_rotors(mut self) -> Self {
        let l = self.arm_length_m;
        let b = self.thrust_coeff_n_s2;
        let max_speed = (self.limits.u1_max_n.max(0.0) / (4.0 * b)).sqrt();
        self.rotors = [([-l, 0.0], -1.0), ([0.0, -l], 1.0), ([l, 0.0], -1.0), ([0.0, l], 1.0)]
            .into_iter()
            .map(|([x, y], spin_sign)| RotorInfo {
                position_m: [x, y, 0.0],
                axis: [0.0, 0.0, 1.0],
                spin_sign,
                thrust_coeff_n_s2: b,
                torque_coeff_nm_s2: self.drag_coeff_nm_s2,
                min_speed_rad_s: 0.0,
                max_speed_rad_s: max_speed,
                time_constant_s: 0.0,
                inertia_kg_m2: self.rotor_inertia_kg_m2,
            })
            .collect();
        self
    }

    /// Number of rotors.
    pub fn rotor_count(&self) -> usize {
        self.rotors.len()
    }

    /// The largest motor time constant of the rotors, s (0 for ideal motors or no rotors).
    pub fn motor_time_constant_s(&self) -> f64 {
        self.rotors.iter().map(|r| r.time_constant_s).fold(0.0, f64::max)
    }

    /// Weight m g, N.
    pub fn weight_n(&self) -> f64 {
        self.mass_kg * self.gravity_m_s2
    }
}

impl Default for AirframeInfo {
    fn default() -> Self {
        Self::paper()
    }
}

/// Everything a controller sees at one control step.
#[derive(Debug, Clone, Copy)]
pub struct ControlInput<'a> {
    /// Simulation time, s.
    pub time_s: f64,
    /// Control step index (0, 1, 2, ...).
    pub step: u64,
    /// Control period, s.
    pub dt_s: f64,
    /// Sensor readings.
    pub measurement: &'a Measurement,
    /// Position and yaw setpoint.
    pub reference: &'a Reference,
    /// Airframe constants.
    pub airframe: &'a AirframeInfo,
    /// The wrench [U1 (N), U2, U3, U4 (N m)] the plant applied over the last control interval
    /// (the mean over its physics ticks, without faults), as a flight controller reads it
    /// from rotor-speed telemetry. None at the first step.
    pub applied_wrench: Option<[f64; 4]>,
    /// The latest frame of each onboard camera (`[[sensors.camera]]`, in scenario order; empty
    /// without cameras). See [`crate::camera`].
    pub cameras: &'a [crate::camera::CameraFrame],
}

/// What a controller asks of the vehicle.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Body wrench [U1 thrust (N), U2 roll, U3 pitch, U4 yaw torque (N m)].
    Wrench([f64; 4]),
    /// Per-rotor angular speeds, rad/s, in the airframe's rotor order.
    RotorSpeeds(Vec<f64>),
}

impl Command {
    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            Command::Wrench(u) => u.iter().all(|v| v.is_finite()),
            Command::RotorSpeeds(w) => w.iter().all(|v| v.is_finite()),
        }
    }
}
