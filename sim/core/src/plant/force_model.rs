//! The force model of a URDF airframe, shared by the rigid plant (integrated by rapier) and the
//! fast plant (integrated without it), so that the two cannot drift apart.
//!
//! Per physics tick: command -> mixer (wrench to rotor speeds, or rotor speeds directly) ->
//! first-order motor lag (its time constant distinct for spin-up and spin-down) -> per-rotor
//! thrust at its arm with ground effect, reaction (drag) torque, the aerodynamics of
//! [`super::aero`] (rotor drag, induced inflow, translational lift, flapping, body drag on the
//! air-relative velocity), the reaction to the rotor's angular acceleration, the rotors'
//! gyroscopic torque, the paper's additive actuator faults as a body wrench and the
//! angular-acceleration disturbance as `I d`. The result is one body-frame wrench about the
//! centre of mass; gravity is the integrator's. With `[plant.rigid.battery]` the rotors' shaft
//! power drains a battery ([`super::battery`]) whose terminal voltage limits the speed commands
//! (the mixer keeps the nominal limits) and whose cut-off stops the motors. Nothing here
//! allocates after construction.

use nalgebra::Vector3;
use quadsim_controllers::{AirframeInfo, Command, InputLimits};

use super::aero::{Aero, AeroError};
use super::battery::{Battery, BatteryTelemetry};
use super::mixer::{Mixer, MixerError, RotorSpec};
use super::{Applied, PlantInput};
use crate::airframe::{Airframe, Rotor, Shape};
use crate::scenario::{MotorConfig, RigidPlantConfig};

/// The force model could not be built from the airframe.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ForceModelError {
    /// The rotors cannot be mixed (see the mixer's message).
    #[error("rotor layout: {0}")]
    Mixer(#[from] MixerError),
    /// A collision shape (whose bounding box gives the default drag areas) is unusable.
    #[error("collision shape: {0}")]
    Shape(String),
    /// The aerodynamics cannot be resolved.
    #[error(transparent)]
    Aero(#[from] AeroError),
}

/// The vehicle's motion through the air at the start of a tick, as the force model reads it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AirState {
    /// Body rates, rad/s.
    pub omega_body_rad_s: [f64; 3],
    /// Velocity of the centre of mass relative to the air, body frame, m/s.
    pub v_air_body_m_s: [f64; 3],
    /// The world's up direction (+Z) in the body frame (unit).
    pub up_body: [f64; 3],
    /// Height of the centre of mass above z = 0, m (ground effect).
    pub com_height_m: f64,
}

/// The wrench on the body about its centre of mass, body frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodyWrench {
    /// Force, N.
    pub force_n: [f64; 3],
    /// Torque about the centre of mass, N m.
    pub torque_nm: [f64; 3],
}

/// One rotor disk in the body (base link) frame, for the downwash between vehicles
/// ([`super::downwash`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RotorDiskBody {
    /// Hub position relative to the base link origin, body frame, m.
    pub hub_m: [f64; 3],
    /// Unit thrust axis, body frame (up at hover).
    pub axis: [f64; 3],
    /// The thrust along `axis` the last [`ForceModel::body_wrench`] applied, N: `kf w^2` with the
    /// rotor fault's effectiveness, ground effect and translational lift (not the rotor drag and
    /// induced-inflow forces); 0 before the first tick.
    pub thrust_n: f64,
    /// Propeller radius, m (the aero's resolved radius; 0 when unknown).
    pub radius_m: f64,
}

/// Rotors, mixer, motor states and drag of one airframe.
#[derive(Debug, Clone)]
pub struct ForceModel {
    rotors: Vec<Rotor>,
    /// Rotor positions relative to the centre of mass, body frame, m.
    arms_m: Vec<[f64; 3]>,
    /// Centre of mass relative to the base link origin, body frame, m.
    com_m: [f64; 3],
    mixer: Mixer,
    /// The flight stack's allocation of a wrench command onto rotor speeds when it believes
    /// another airframe than the one flown (`[mismatch]`); `None`: the flown airframe's mixer.
    allocation: Option<Mixer>,
    /// Commanded rotor speeds, rad/s.
    commanded: Vec<f64>,
    /// Actual rotor speeds, rad/s.
    speeds: Vec<f64>,
    mass_kg: f64,
    /// Inertia about the centre of mass, body frame, kg m^2.
    inertia_kg_m2: [[f64; 3]; 3],
    aero: Aero,
    info: AirframeInfo,
    /// Speeds held by stuck rotors (captured at the onset), rad/s.
    stuck_hold: Vec<Option<f64>>,
    /// The battery (`None`: an ideal supply).
    battery: Option<Battery>,
    /// Each rotor's thrust along its axis in the last [`ForceModel::body_wrench`], N.
    thrusts_n: Vec<f64>,
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { 0.0 } else { s / n as f64 }
}

/// `r` with the motor options of `[plant.rigid.motor]` applied.
fn with_motor(r: &Rotor, m: &MotorConfig) -> Rotor {
    let mut r = r.clone();
    if let Some(up) = m.time_constant_up_s {
        r.time_constant_s = up;
        if m.time_constant_down_s.is_none() {
            r.time_constant_down_s = up;
        }
    }
    if let Some(down) = m.time_constant_down_s {
        r.time_constant_down_s = down;
    }
    if !m.lag {
        r.time_constant_s = 0.0;
        r.time_constant_down_s = 0.0;
    }
    if let Some(i) = m.rotor_inertia_kg_m2 {
        r.inertia_kg_m2 = i;
    }
    if !m.rotor_inertia {
        r.inertia_kg_m2 = 0.0;
    }
    r
}

/// `v` scaled to unit length (unchanged when zero).
fn normalised(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n > 0.0 { v.map(|x| x / n) } else { v }
}

/// The radius of the sphere that stands in for a mesh collision, or for a link without
/// collision geometry (`planar`: distance in the rotor plane only), m: at least 2 cm.
pub fn enclosing_radius_m(af: &Airframe, planar: bool) -> f64 {
    af.rotors
        .iter()
        .map(|r| {
            let p = r.position_m;
            if planar {
                p[0].hypot(p[1])
            } else {
                p.iter().map(|x| x * x).sum::<f64>().sqrt()
            }
        })
        .fold(0.02, f64::max)
}

/// Half extents of a collision shape's own axis-aligned box (before its placement), m. Meshes
/// are approximated by the sphere enclosing the rotors, flattened to a quarter of its radius.
pub fn shape_half_extents_m(shape: &Shape, af: &Airframe) -> [f64; 3] {
    match shape {
        Shape::Box { size_m } => size_m.map(|s| s / 2.0),
        Shape::Cylinder { radius_m, length_m } => [*radius_m, *radius_m, length_m / 2.0],
        Shape::Capsule { radius_m, length_m } => [*radius_m, *radius_m, length_m / 2.0 + radius_m],
        Shape::Sphere { radius_m } => [*radius_m; 3],
        Shape::Mesh { .. } => {
            let r = enclosing_radius_m(af, false);
            [r, r, r / 4.0]
        }
    }
}

/// Half extents of one collision shape's box grown by its offset, m, or why it is unusable.
pub fn placed_half_extents_m(shape: &Shape, offset_m: [f64; 3], af: &Airframe) -> Result<[f64; 3], String> {
    let half = shape_half_extents_m(shape, af);
    let dims_ok = half.iter().all(|h| h.is_finite() && *h > 0.0);
    if !dims_ok {
        return Err(format!("non-positive size {half:?}"));
    }
    let off = offset_m.map(f64::abs);
    Ok(std::array::from_fn(|k| half[k] + off[k]))
}

/// Half extents of the airframe's collision bounding box in the body frame, m (the small
/// sphere enclosing the rotors when the URDF has no collision geometry).
pub fn body_half_extents_m(af: &Airframe) -> Result<[f64; 3], String> {
    if af.collision.is_empty() {
        let r = enclosing_radius_m(af, true);
        return Ok([r, r, r / 4.0]);
    }
    let mut extent = [0.0f64; 3];
    for c in &af.collision {
        let half = placed_half_extents_m(&c.shape, c.pose.xyz_m, af)?;
        for k in 0..3 {
            extent[k] = extent[k].max(half[k]);
        }
    }
    Ok(extent)
}

impl ForceModel {
    /// Builds the model of `af` with the aerodynamics and motors of `cfg` (its collision
    /// options are not read); `gravity_m_s2` goes into the controller's [`AirframeInfo`], which
    /// describes the rotors as flown (`[plant.rigid.motor]` applied).
    pub fn new(af: &Airframe, cfg: &RigidPlantConfig, gravity_m_s2: f64) -> Result<Self, ForceModelError> {
        let rotors: Vec<Rotor> = af.rotors.iter().map(|r| with_motor(r, &cfg.motor)).collect();
        let specs: Vec<RotorSpec> = rotors.iter().map(|r| RotorSpec::from_airframe(r, af.com_m)).collect();
        let mixer = Mixer::new(&specs)?;
        let extent = body_half_extents_m(af).map_err(ForceModelError::Shape)?;
        let aero = Aero::resolve(af, cfg, extent)?;
        let i = af.inertia_kg_m2;
        let torque = mixer.torque_limits_nm();
        let arms: Vec<[f64; 3]> = specs.iter().map(|s| s.position_m).collect();
        let info = AirframeInfo {
            mass_kg: af.mass_kg,
            inertia_kg_m2: [i[0][0], i[1][1], i[2][2]],
            arm_length_m: mean(arms.iter().map(|r| r[0].hypot(r[1]))),
            thrust_coeff_n_s2: mean(rotors.iter().map(|r| r.thrust_coeff_n_s2)),
            drag_coeff_nm_s2: mean(rotors.iter().map(|r| r.torque_coeff_nm_s2)),
            rotor_inertia_kg_m2: mean(rotors.iter().map(|r| r.inertia_kg_m2)),
            gravity_m_s2,
            limits: InputLimits {
                u1_min_n: 0.0,
                u1_max_n: mixer.max_thrust_n(),
                u2_max_nm: torque[0],
                u3_max_nm: torque[1],
                u4_max_nm: torque[2],
            },
            rotors: rotors
                .iter()
                .zip(&specs)
                .map(|(r, s)| quadsim_controllers::RotorInfo {
                    position_m: s.position_m,
                    axis: normalised(s.axis),
                    spin_sign: s.spin_sign,
                    thrust_coeff_n_s2: r.thrust_coeff_n_s2,
                    torque_coeff_nm_s2: r.torque_coeff_nm_s2,
                    min_speed_rad_s: r.min_speed_rad_s,
                    max_speed_rad_s: r.max_speed_rad_s,
                    time_constant_s: r.time_constant_s,
                    inertia_kg_m2: r.inertia_kg_m2,
                })
                .collect(),
            actuation: quadsim_controllers::types::Actuation::Rotors,
        };
        let n = rotors.len();
        Ok(Self {
            rotors,
            arms_m: arms,
            com_m: af.com_m,
            mixer,
            allocation: None,
            commanded: vec![0.0; n],
            speeds: vec![0.0; n],
            mass_kg: af.mass_kg,
            inertia_kg_m2: i,
            aero,
            info,
            stuck_hold: vec![None; n],
            battery: Battery::new(&cfg.battery),
            thrusts_n: vec![0.0; n],
        })
    }

    /// The constants a model-based controller gets for this airframe: mass, the diagonal of
    /// the inertia, mean rotor coefficients and arm length, and input limits from the mixer.
    pub fn info(&self) -> &AirframeInfo {
        &self.info
    }

    /// The aerodynamics flown, with where each term came from.
    pub fn aero(&self) -> &Aero {
        &self.aero
    }

    /// The battery's voltage, current and state of charge now (`None` without a battery).
    pub fn battery(&self) -> Option<BatteryTelemetry> {
        self.battery.as_ref().map(Battery::telemetry)
    }

    /// Writes one [`RotorDiskBody`] per rotor, in the airframe's order, into `out` (cleared
    /// first; no allocation once `out` has the capacity): hub, axis, the thrust of the last
    /// [`ForceModel::body_wrench`] and the radius.
    pub fn rotor_disks_body(&self, out: &mut Vec<RotorDiskBody>) {
        out.clear();
        out.extend(self.rotors.iter().enumerate().map(|(k, r)| RotorDiskBody {
            hub_m: r.position_m,
            axis: normalised(r.axis),
            thrust_n: self.thrusts_n[k],
            radius_m: self.aero.radii_m.get(k).copied().unwrap_or(0.0),
        }));
    }

    /// The rotors' radius, m: the mean of the aero's resolved radii
    /// (`plant.rigid.aero.rotor_radius_m`, else each rotor's `radius` in the airframe file), or
    /// `None` when a rotor's radius is unknown.
    pub fn rotor_radius_m(&self) -> Option<f64> {
        let radii = &self.aero.radii_m;
        if radii.is_empty() || !radii.iter().all(|r| *r > 0.0) {
            return None;
        }
        Some(radii.iter().sum::<f64>() / radii.len() as f64)
    }

    /// The mixer of this airframe.
    pub fn mixer(&self) -> &Mixer {
        &self.mixer
    }

    /// Number of rotors.
    pub fn rotor_count(&self) -> usize {
        self.rotors.len()
    }

    /// Mass, kg.
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// Inertia about the centre of mass, body frame, kg m^2.
    pub fn inertia_kg_m2(&self) -> &[[f64; 3]; 3] {
        &self.inertia_kg_m2
    }

    /// Centre of mass relative to the base link origin, body frame, m.
    pub fn com_m(&self) -> [f64; 3] {
        self.com_m
    }

    /// Flies the body of `props` (the airframe with payloads, [`crate::payload`]): its mass,
    /// inertia, and centre of mass, about which the rotors' arms are then taken. The mixer is
    /// left as it was: the flight stack does not know the payload.
    pub fn carry(&mut self, props: &crate::payload::MassProps) {
        for (arm, r) in self.arms_m.iter_mut().zip(&self.rotors) {
            *arm = std::array::from_fn(|j| r.position_m[j] - props.com_m[j]);
        }
        self.com_m = props.com_m;
        self.mass_kg = props.mass_kg;
        self.inertia_kg_m2 = props.inertia_kg_m2;
    }

    /// Sets the rotor speeds (rad/s, clamped to each rotor's range) and holds them as the
    /// command, e.g. to start in hover.
    pub fn set_rotor_speeds(&mut self, speeds: &[f64]) {
        for (w, (s, r)) in self.speeds.iter_mut().zip(speeds.iter().zip(&self.rotors)) {
            *w = s.clamp(r.min_speed_rad_s, r.max_speed_rad_s);
        }
        self.commanded.copy_from_slice(&self.speeds);
    }

    /// Starts every rotor at the speed the mixer gives for a thrust equal to the weight
    /// (`[plant.rigid] start_at_hover_speed`), with gravity `gravity_m_s2` (m/s^2).
    pub fn start_at_hover_speed(&mut self, gravity_m_s2: f64) {
        let mut w = vec![0.0; self.rotors.len()];
        self.mixer.mix([self.mass_kg * gravity_m_s2, 0.0, 0.0, 0.0], &mut w);
        self.set_rotor_speeds(&w);
    }

    /// Mixes wrench commands with the rotor layout and coefficients of `believed` (the
    /// nominal airframe of a `[mismatch]`) instead of the flown airframe's: the rotors then
    /// produce what the flown coefficients make of those speeds, as on a vehicle whose flight
    /// stack has the wrong model. `believed` must have the same rotor count.
    pub fn allocate_as(&mut self, believed: &Airframe) -> Result<(), ForceModelError> {
        let specs: Vec<RotorSpec> = believed
            .rotors
            .iter()
            .map(|r| RotorSpec::from_airframe(r, believed.com_m))
            .collect();
        self.allocation = Some(Mixer::new(&specs)?);
        Ok(())
    }

    /// Takes the controller's command: a wrench through the mixer (the allocation of
    /// [`ForceModel::allocate_as`] when set), or rotor speeds clamped to each rotor's range.
    pub fn command(&mut self, command: &Command) {
        match command {
            Command::Wrench(u) => {
                self.allocation
                    .as_ref()
                    .unwrap_or(&self.mixer)
                    .mix(*u, &mut self.commanded);
            }
            Command::RotorSpeeds(w) => {
                for (c, (s, r)) in self.commanded.iter_mut().zip(w.iter().zip(&self.rotors)) {
                    *c = s.clamp(r.min_speed_rad_s, r.max_speed_rad_s);
                }
            }
        }
    }

    /// Advances the motors by `dt_s` (s) towards the command (or the stuck speeds of
    /// `input.rotors`) and returns the wrench of the tick about the centre of mass, body frame,
    /// for the vehicle's motion `air` at the start of the tick. With a battery, each target
    /// speed is at most the rotor's maximum scaled by the terminal voltage at the start of the
    /// tick (after the cut-off: 0, to which the rotors spin down with their lag), and the
    /// battery is then stepped with the tick's shaft power.
    pub fn body_wrench(&mut self, input: &PlantInput<'_>, air: &AirState, dt_s: f64) -> BodyWrench {
        let mut out = BodyWrench::default();
        let mut momentum = Vector3::zeros();
        let supply = self.battery.as_ref().map(|b| (b.is_cut(), b.speed_scale()));
        let mut shaft_power_w = 0.0;
        for k in 0..self.rotors.len() {
            let cond = input.rotors.get(k).copied().unwrap_or_default();
            let r = &self.rotors[k];
            let target = match cond.stuck {
                Some(Some(w)) => w,
                Some(None) => *self.stuck_hold[k].get_or_insert(self.speeds[k]),
                None => {
                    self.stuck_hold[k] = None;
                    self.commanded[k]
                }
            };
            let (target, lowest) = match supply {
                None => (target, r.min_speed_rad_s),
                Some((true, _)) => (0.0, 0.0),
                Some((false, scale)) => {
                    let most = (r.max_speed_rad_s * scale).max(r.min_speed_rad_s);
                    (target.min(most), r.min_speed_rad_s)
                }
            };
            // First-order motor lag, exact for a held command over the tick; its time constant
            // is the spin-up one when the target is above the speed, else the spin-down one.
            let w_old = self.speeds[k];
            let own = if target > w_old {
                r.time_constant_s
            } else {
                r.time_constant_down_s
            };
            let tau = cond.time_constant_s.unwrap_or(own);
            let alpha = if tau > 0.0 { 1.0 - (-dt_s / tau).exp() } else { 1.0 };
            let w = (w_old + alpha * (target - w_old)).clamp(lowest, r.max_speed_rad_s);
            self.speeds[k] = w;
            shaft_power_w += cond.effectiveness * r.torque_coeff_nm_s2 * w * w * w;
            let thrust = self.add_rotor(k, w, cond.effectiveness, air, &mut out);
            self.thrusts_n[k] = thrust;
            // Reaction to the rotor's angular acceleration, and its angular momentum.
            let r = &self.rotors[k];
            let spin = r.spin.rotation_sign();
            let accel_reaction = -r.inertia_kg_m2 * spin * (w - w_old) / dt_s;
            let axis = Vector3::from(r.axis);
            out.torque_nm = (Vector3::from(out.torque_nm) + axis * accel_reaction).into();
            momentum += axis * (r.inertia_kg_m2 * spin * w);
        }
        if let Some(b) = &mut self.battery {
            b.step(shaft_power_w, input.battery_cells_lost, dt_s);
        }
        let gyro = momentum.cross(&Vector3::from(air.omega_body_rad_s));
        let fault = input.actuator_fault;
        let disturbance = self.body_inertia_times(input.disturbance_rad_s2);
        for j in 0..3 {
            out.torque_nm[j] += gyro[j] + fault[1 + j] + disturbance[j] + input.push.torque_body_nm[j];
        }
        self.add_body_drag(air, &mut out);
        out.force_n[2] += self.mass_kg * fault[0];
        out
    }

    /// The wrench of rotors held at `speeds_rad_s` (one per rotor, rad/s) for the motion `air`:
    /// thrust with ground effect, reaction torques, the aerodynamics and the rotors' gyroscopic
    /// torque; no motor lag, faults or pushes. What `benches/rotorpy/check.py` compares with
    /// RotorPy's `compute_body_wrench`.
    ///
    /// # Panics
    /// If `speeds_rad_s.len() != self.rotor_count()`.
    pub fn held_wrench(&self, speeds_rad_s: &[f64], air: &AirState) -> BodyWrench {
        assert_eq!(
            speeds_rad_s.len(),
            self.rotors.len(),
            "held_wrench: one speed per rotor"
        );
        let mut out = BodyWrench::default();
        let mut momentum = Vector3::zeros();
        for (k, &w) in speeds_rad_s.iter().enumerate() {
            self.add_rotor(k, w, 1.0, air, &mut out);
            let r = &self.rotors[k];
            momentum += Vector3::from(r.axis) * (r.inertia_kg_m2 * r.spin.rotation_sign() * w);
        }
        let gyro = momentum.cross(&Vector3::from(air.omega_body_rad_s));
        out.torque_nm = (Vector3::from(out.torque_nm) + gyro).into();
        self.add_body_drag(air, &mut out);
        out
    }

    /// Adds rotor `k`'s force and torque at speed `w` (rad/s) and effectiveness `eff` to `out`:
    /// thrust (with ground effect and translational lift), reaction torque, rotor drag, induced
    /// inflow and flapping (`super::aero`). Returns the thrust along the rotor's axis, N.
    fn add_rotor(&self, k: usize, w: f64, eff: f64, air: &AirState, out: &mut BodyWrench) -> f64 {
        let r = &self.rotors[k];
        let arm = Vector3::from(self.arms_m[k]);
        let axis = Vector3::from(r.axis);
        let ra = &self.aero.rotor;
        let mut ground = 1.0;
        if self.aero.ground_plane && self.aero.ground != super::aero::GroundModel::None {
            // Upright rotors only: a rotor blowing sideways or up sees no ground below it.
            let up = Vector3::from(air.up_body);
            if axis.dot(&up) > 0.0 {
                let height = air.com_height_m + arm.dot(&up);
                ground = self.aero.ground.thrust_ratio(self.aero.radii_m[k], height);
            }
        }
        let mut thrust = eff * r.thrust_coeff_n_s2 * w * w * ground;
        let mut f = Vector3::zeros();
        let mut flap = Vector3::zeros();
        if !ra.is_zero() {
            let v = Vector3::from(air.v_air_body_m_s) + Vector3::from(air.omega_body_rad_s).cross(&arm);
            let v_ax = v.dot(&axis);
            let v_p = v - axis * v_ax;
            thrust += eff * ra.translational_lift_kg_m * v_p.norm_squared();
            f -= (v_p * ra.rotor_drag_kg_rad + axis * (ra.induced_inflow_kg_rad * v_ax)) * (eff * w);
            flap = -v.cross(&axis) * (eff * ra.flapping_kg_m_rad * w);
        }
        f += axis * thrust;
        let drag = eff * r.spin.reaction_sign() * r.torque_coeff_nm_s2 * w * w;
        let t = arm.cross(&f) + axis * drag + flap;
        for j in 0..3 {
            out.force_n[j] += f[j];
            out.torque_nm[j] += t[j];
        }
        thrust
    }

    /// Adds the body drag at the centre of mass: `-c_j |v_j| v_j` per body axis for the box,
    /// RotorPy's `-|v| c_j v_j` for coefficients.
    fn add_body_drag(&self, air: &AirState, out: &mut BodyWrench) {
        let v = air.v_air_body_m_s;
        let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        for ((f, c), v) in out.force_n.iter_mut().zip(self.aero.body_drag_n_s2_m2).zip(v) {
            let scale = if self.aero.box_drag { v.abs() } else { speed };
            *f -= c * scale * v;
        }
    }

    /// Writes what the rotors applied in the last tick: the wrench of their speeds and the
    /// speeds themselves (no allocation: `applied` has one speed per rotor).
    pub fn record(&self, applied: &mut Applied) {
        applied.wrench = self.mixer.wrench(&self.speeds);
        applied.rotor_speeds_rad_s.copy_from_slice(&self.speeds);
    }

    /// What was applied before the first tick: no wrench, one zero speed per rotor.
    pub fn initial_applied(&self) -> Applied {
        Applied {
            wrench: [0.0; 4],
            rotor_speeds_rad_s: vec![0.0; self.rotors.len()],
        }
    }

    /// `I v` with the body inertia, kg m^2 times the unit of `v`.
    fn body_inertia_times(&self, v: [f64; 3]) -> [f64; 3] {
        let i = &self.inertia_kg_m2;
        std::array::from_fn(|r| i[r][0] * v[0] + i[r][1] * v[1] + i[r][2] * v[2])
    }
}
