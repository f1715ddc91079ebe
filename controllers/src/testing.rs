//! Test-only plant and airframes shared by the controllers' tests.
//!
//! [`RigidBody`] is a 6-DOF rigid body: world-frame position and velocity (Z-up), attitude as a
//! body-to-world rotation, body rates; Euler's equations with diagonal inertia, thrust along body
//! z, gravity along -z, semi-implicit Euler. The commanded wrench reaches the body through a
//! first-order lag with the airframe's motor time constant (none when it is 0); a
//! [`Command::RotorSpeeds`] command is turned into a wrench with the rotors' allocation columns.

use nalgebra::{Rotation3, Vector3};

use crate::controller::Controller;
use crate::frames;
use crate::types::{AirframeInfo, Command, ControlInput, InputLimits, Measurement, Reference, RotorInfo};

/// Control period of the tests, s (400 Hz).
pub const CONTROL_DT: f64 = 1.0 / 400.0;
/// Plant substeps per control step (0.5 ms).
pub const SUBSTEPS: usize = 5;

/// A Crazyflie-like airframe on the paper's '+' layout with hand-picked limits (the `pid` tests'
/// airframe).
pub fn crazyflie() -> AirframeInfo {
    AirframeInfo {
        mass_kg: 0.027,
        inertia_kg_m2: [1.4e-5, 1.4e-5, 2.17e-5],
        arm_length_m: 0.046,
        thrust_coeff_n_s2: 3.16e-10,
        drag_coeff_nm_s2: 7.94e-12,
        rotor_inertia_kg_m2: 0.0,
        gravity_m_s2: 9.81,
        limits: InputLimits {
            u1_min_n: 0.0,
            u1_max_n: 0.6,
            u2_max_nm: 0.0022,
            u3_max_nm: 0.0022,
            u4_max_nm: 2e-4,
        },
        rotors: Vec::new(),
        actuation: Default::default(),
    }
    .with_plus_rotors()
}

/// A 1 kg quad on the '+' layout with hand-picked limits (the `pid` tests' airframe).
pub fn kilo_quad() -> AirframeInfo {
    AirframeInfo {
        mass_kg: 1.0,
        inertia_kg_m2: [0.01, 0.01, 0.018],
        arm_length_m: 0.2,
        thrust_coeff_n_s2: 1e-5,
        drag_coeff_nm_s2: 1e-7,
        rotor_inertia_kg_m2: 0.0,
        gravity_m_s2: 9.81,
        limits: InputLimits {
            u1_min_n: 0.0,
            u1_max_n: 25.0,
            u2_max_nm: 1.5,
            u3_max_nm: 1.5,
            u4_max_nm: 0.2,
        },
        rotors: Vec::new(),
        actuation: Default::default(),
    }
    .with_plus_rotors()
}

/// An X quad: four rotors at (+-d, +-d, 0), front-right and back-left counter-clockwise; limits
/// from the rotors: U1 up to four rotors at full speed, each torque up to what half the
/// differential thrust (or drag) range gives.
fn x_quad_from(
    mass_kg: f64,
    inertia_kg_m2: [f64; 3],
    d: f64,
    kf: f64,
    km: f64,
    max_speed: f64,
    tau_s: f64,
) -> AirframeInfo {
    let f_max = kf * max_speed * max_speed;
    let rotors: Vec<RotorInfo> = [([d, -d], -1.0), ([d, d], 1.0), ([-d, d], -1.0), ([-d, -d], 1.0)]
        .into_iter()
        .map(|([x, y], spin_sign)| RotorInfo {
            position_m: [x, y, 0.0],
            axis: [0.0, 0.0, 1.0],
            spin_sign,
            thrust_coeff_n_s2: kf,
            torque_coeff_nm_s2: km,
            min_speed_rad_s: 0.0,
            max_speed_rad_s: max_speed,
            time_constant_s: tau_s,
            inertia_kg_m2: 0.0,
        })
        .collect();
    AirframeInfo {
        mass_kg,
        inertia_kg_m2,
        arm_length_m: d * std::f64::consts::SQRT_2,
        thrust_coeff_n_s2: kf,
        drag_coeff_nm_s2: km,
        rotor_inertia_kg_m2: 0.0,
        gravity_m_s2: 9.81,
        limits: InputLimits {
            u1_min_n: 0.0,
            u1_max_n: 4.0 * f_max,
            u2_max_nm: 4.0 * d * f_max / 2.0,
            u3_max_nm: 4.0 * d * f_max / 2.0,
            u4_max_nm: 4.0 * km / kf * f_max / 2.0,
        },
        rotors,
        actuation: Default::default(),
    }
}

/// `cf2x.urdf` (shared anchors): 27 g, rotors at (+-0.028, +-0.028) m, kf = 3.16e-10,
/// km = 7.94e-12, thrust/weight 2.25, motor time constant 0.02 s (not in the file: a typical
/// brushed-motor figure).
pub fn cf2x() -> AirframeInfo {
    let (m, kf): (f64, f64) = (0.027, 3.16e-10);
    let max_speed = (2.25 * m * 9.81 / 4.0 / kf).sqrt();
    x_quad_from(m, [1.4e-5, 1.4e-5, 2.17e-5], 0.028, kf, 7.94e-12, max_speed, 0.02)
}

/// `urdf/x_quad.urdf`: 1 kg, rotors at (+-0.1768, +-0.1768) m, kf = 8.5e-6, km = 1.36e-7,
/// 900 rad/s, motor time constant 0.03 s.
pub fn x_quad() -> AirframeInfo {
    x_quad_from(1.0, [0.0082, 0.0082, 0.0149], 0.1767767, 8.5e-6, 1.36e-7, 900.0, 0.03)
}

/// The X airframes of the shared anchors and the project's `urdf/`, by name.
pub fn x_airframes() -> [(&'static str, AirframeInfo); 2] {
    [("cf2x", cf2x()), ("x_quad", x_quad())]
}

/// The lemniscate x = sin(w t), y = sin(2 w t) / 2 at 1 m altitude, w = 2 pi / 8 s, zero yaw,
/// with its velocity, acceleration and jerk.
pub fn figure_eight(t: f64) -> Reference {
    let w = std::f64::consts::TAU / 8.0;
    let (s1, c1, s2, c2) = ((w * t).sin(), (w * t).cos(), (2.0 * w * t).sin(), (2.0 * w * t).cos());
    Reference {
        position_m: [s1, 0.5 * s2, 1.0],
        yaw_rad: 0.0,
        velocity_m_s: [w * c1, w * c2, 0.0],
        acceleration_m_s2: [-w * w * s1, -2.0 * w * w * s2, 0.0],
        jerk_m_s3: [-w.powi(3) * c1, -4.0 * w.powi(3) * c2, 0.0],
        yaw_rate_rad_s: 0.0,
    }
}

/// Hover setpoint at `p` with zero yaw.
pub fn hover_at(p: [f64; 3]) -> Reference {
    Reference {
        position_m: p,
        yaw_rad: 0.0,
        ..Default::default()
    }
}

/// The wrench [U1, U2, U3, U4] of rotor speeds `w` (rad/s) on `af`.
pub fn wrench_of_speeds(af: &AirframeInfo, w: &[f64]) -> [f64; 4] {
    assert_eq!(w.len(), af.rotor_count(), "rotor count");
    let mut u = [0.0; 4];
    for (r, &wi) in af.rotors.iter().zip(w) {
        let col = r.allocation_column();
        for k in 0..4 {
            u[k] += col[k] * wi * wi;
        }
    }
    u
}

/// Test-only 6-DOF rigid body (see the module documentation).
#[derive(Debug, Clone)]
pub struct RigidBody {
    /// World position, m.
    pub p: Vector3<f64>,
    /// World velocity, m/s.
    pub v: Vector3<f64>,
    /// Body-to-world rotation.
    pub r: Rotation3<f64>,
    /// Body rates, rad/s.
    pub w: Vector3<f64>,
    /// The wrench acting now (after the motor lag).
    pub applied: Option<[f64; 4]>,
}

impl RigidBody {
    /// At rest at `position` with Z-Y-X Euler angles `euler` (roll, pitch, yaw).
    pub fn at_rest(position: [f64; 3], euler: [f64; 3]) -> Self {
        Self {
            p: Vector3::from(position),
            v: Vector3::zeros(),
            r: frames::rotation_from_euler_zyx(euler),
            w: Vector3::zeros(),
            applied: None,
        }
    }

    /// Advances by `h` seconds under the commanded wrench `u_cmd`.
    pub fn step(&mut self, u_cmd: [f64; 4], af: &AirframeInfo, h: f64) {
        let tau = af.motor_time_constant_s();
        let u = match self.applied {
            Some(prev) if tau > 0.0 => std::array::from_fn(|k| prev[k] + (u_cmd[k] - prev[k]) * (h / tau).min(1.0)),
            // The first command finds the motors spun up to it (as in a trimmed start).
            _ => u_cmd,
        };
        self.applied = Some(u);
        let j = Vector3::from(af.inertia_kg_m2);
        let torque = Vector3::new(u[1], u[2], u[3]);
        let w_dot = (torque - self.w.cross(&j.component_mul(&self.w))).component_div(&j);
        self.w += h * w_dot;
        self.r *= Rotation3::new(self.w * h);
        self.r.renormalize();
        let acc = self.r * Vector3::z() * (u[0] / af.mass_kg) - Vector3::z() * af.gravity_m_s2;
        self.v += h * acc;
        self.p += h * self.v;
    }

    /// Perfect sensors.
    pub fn measure(&self) -> Measurement {
        Measurement {
            position_m: self.p.into(),
            velocity_m_s: self.v.into(),
            euler_rad: frames::euler_zyx_from_rotation(&self.r),
            gyro_rad_s: self.w.into(),
            accel_m_s2: [0.0; 3],
        }
    }

    /// Angle between body z and world z, rad.
    pub fn tilt(&self) -> f64 {
        frames::tilt_of_axis(&(self.r * Vector3::z()))
    }
}

/// One control step of a test flight.
#[derive(Debug, Clone)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// The body at the start of the step.
    pub body: RigidBody,
    /// The wrench commanded (rotor speeds converted), N and N m.
    pub u: [f64; 4],
}

/// Flies `c` on `af` from `start` for `duration_s`, the reference at time t being `reference(t)`;
/// the body has the constants of `plant`. Panics when the controller fails or returns a wrench
/// outside the airframe's limits or a non-finite command.
pub fn fly_with(
    c: &mut dyn Controller,
    af: &AirframeInfo,
    plant: &AirframeInfo,
    start: RigidBody,
    reference: impl Fn(f64) -> Reference,
    duration_s: f64,
) -> Vec<Sample> {
    let mut body = start;
    let steps = (duration_s / CONTROL_DT).round() as u64;
    let mut out = Vec::with_capacity(steps as usize);
    for k in 0..steps {
        let t = k as f64 * CONTROL_DT;
        let m = body.measure();
        let r = reference(t);
        let input = ControlInput {
            time_s: t,
            step: k,
            dt_s: CONTROL_DT,
            measurement: &m,
            reference: &r,
            airframe: af,
            applied_wrench: body.applied,
            cameras: &[],
        };
        let command = c.update(&input).unwrap_or_else(|e| panic!("t = {t}: {e}"));
        assert!(command.is_finite(), "t = {t}: {command:?}");
        let u = match &command {
            Command::Wrench(u) => {
                assert!(af.limits.contains(*u), "t = {t}: {u:?} outside {:?}", af.limits);
                *u
            }
            Command::RotorSpeeds(w) => wrench_of_speeds(plant, w),
        };
        out.push(Sample {
            t,
            body: body.clone(),
            u,
        });
        for _ in 0..SUBSTEPS {
            body.step(u, plant, CONTROL_DT / SUBSTEPS as f64);
        }
    }
    out
}

/// [`fly_with`] towards a fixed reference, the body matching the airframe.
pub fn fly(
    c: &mut dyn Controller,
    af: &AirframeInfo,
    start: RigidBody,
    reference: Reference,
    duration_s: f64,
) -> Vec<Sample> {
    fly_with(c, af, af, start, |_| reference, duration_s)
}

/// The samples from `t0` on.
pub fn after(run: &[Sample], t0: f64) -> impl Iterator<Item = &Sample> {
    run.iter().filter(move |s| s.t >= t0)
}

/// The largest `f` from `t0` on (0 for none).
pub fn max_after(run: &[Sample], t0: f64, f: impl Fn(&Sample) -> f64) -> f64 {
    after(run, t0).map(f).fold(0.0, f64::max)
}
