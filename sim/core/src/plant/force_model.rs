//! The force model of a URDF airframe, shared by the rigid plant (integrated by rapier) and the
//! fast plant (integrated without it), so that the two cannot drift apart.
//!
//! Per physics tick: command -> mixer (wrench to rotor speeds, or rotor speeds directly) ->
//! first-order motor lag -> per-rotor thrust at its arm, reaction (drag) torque, the reaction to
//! the rotor's angular acceleration, the rotors' gyroscopic torque, quadratic body drag on the
//! air-relative velocity, the paper's additive actuator faults as a body wrench and the
//! angular-acceleration disturbance as `I d`. The result is one body-frame wrench about the
//! centre of mass; gravity is the integrator's. Nothing here allocates after construction.

use nalgebra::Vector3;
use quadsim_controllers::{AirframeInfo, Command, InputLimits};

use super::mixer::{Mixer, MixerError, RotorSpec};
use super::{Applied, PlantInput};
use crate::airframe::{Airframe, Rotor, Shape};
use crate::scenario::RigidPlantConfig;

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
}

/// The wrench on the body about its centre of mass, body frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BodyWrench {
    /// Force, N.
    pub force_n: [f64; 3],
    /// Torque about the centre of mass, N m.
    pub torque_nm: [f64; 3],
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
    /// 0.5 rho Cd A per body axis, kg/m.
    drag_k: [f64; 3],
    info: AirframeInfo,
    /// Speeds held by stuck rotors (captured at the onset), rad/s.
    stuck_hold: Vec<Option<f64>>,
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { 0.0 } else { s / n as f64 }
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
    /// Builds the model of `af` with the drag of `cfg` (its collision options are not read);
    /// `gravity_m_s2` goes into the controller's [`AirframeInfo`].
    pub fn new(af: &Airframe, cfg: &RigidPlantConfig, gravity_m_s2: f64) -> Result<Self, ForceModelError> {
        let specs: Vec<RotorSpec> = af
            .rotors
            .iter()
            .map(|r| RotorSpec::from_airframe(r, af.com_m))
            .collect();
        let mixer = Mixer::new(&specs)?;
        let extent = body_half_extents_m(af).map_err(ForceModelError::Shape)?;
        // Frontal areas of the collision bounding box (full sides 2 x half extents).
        let area = cfg.drag_area_m2.unwrap_or([
            4.0 * extent[1] * extent[2],
            4.0 * extent[0] * extent[2],
            4.0 * extent[0] * extent[1],
        ]);
        let drag_k = area.map(|a| 0.5 * cfg.air_density_kg_m3 * cfg.drag_coefficient * a);
        let i = af.inertia_kg_m2;
        let torque = mixer.torque_limits_nm();
        let arms: Vec<[f64; 3]> = specs.iter().map(|s| s.position_m).collect();
        let info = AirframeInfo {
            mass_kg: af.mass_kg,
            inertia_kg_m2: [i[0][0], i[1][1], i[2][2]],
            arm_length_m: mean(arms.iter().map(|r| r[0].hypot(r[1]))),
            thrust_coeff_n_s2: mean(af.rotors.iter().map(|r| r.thrust_coeff_n_s2)),
            drag_coeff_nm_s2: mean(af.rotors.iter().map(|r| r.torque_coeff_nm_s2)),
            rotor_inertia_kg_m2: mean(af.rotors.iter().map(|r| r.inertia_kg_m2)),
            gravity_m_s2,
            limits: InputLimits {
                u1_min_n: 0.0,
                u1_max_n: mixer.max_thrust_n(),
                u2_max_nm: torque[0],
                u3_max_nm: torque[1],
                u4_max_nm: torque[2],
            },
            rotors: af
                .rotors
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
        let n = af.rotors.len();
        Ok(Self {
            rotors: af.rotors.clone(),
            arms_m: arms,
            com_m: af.com_m,
            mixer,
            allocation: None,
            commanded: vec![0.0; n],
            speeds: vec![0.0; n],
            mass_kg: af.mass_kg,
            inertia_kg_m2: i,
            drag_k,
            info,
            stuck_hold: vec![None; n],
        })
    }

    /// The constants a model-based controller gets for this airframe: mass, the diagonal of
    /// the inertia, mean rotor coefficients and arm length, and input limits from the mixer.
    pub fn info(&self) -> &AirframeInfo {
        &self.info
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
    /// `input.rotors`) and returns the wrench of the tick about the centre of mass, body frame.
    /// `omega_body` is the body rate (rad/s), `v_air_body` the air-relative velocity of the
    /// centre of mass in the body frame (m/s), both at the start of the tick.
    pub fn body_wrench(
        &mut self,
        input: &PlantInput<'_>,
        omega_body: [f64; 3],
        v_air_body: [f64; 3],
        dt_s: f64,
    ) -> BodyWrench {
        let mut force_body = [0.0; 3];
        let mut torque_body = [0.0; 3];
        let mut momentum = [0.0; 3];
        for (k, r) in self.rotors.iter().enumerate() {
            let cond = input.rotors.get(k).copied().unwrap_or_default();
            let target = match cond.stuck {
                Some(Some(w)) => w,
                Some(None) => *self.stuck_hold[k].get_or_insert(self.speeds[k]),
                None => {
                    self.stuck_hold[k] = None;
                    self.commanded[k]
                }
            };
            // First-order motor lag, exact for a held command over the tick.
            let tau = cond.time_constant_s.unwrap_or(r.time_constant_s);
            let alpha = if tau > 0.0 { 1.0 - (-dt_s / tau).exp() } else { 1.0 };
            let w_old = self.speeds[k];
            let w = (w_old + alpha * (target - w_old)).clamp(r.min_speed_rad_s, r.max_speed_rad_s);
            self.speeds[k] = w;
            let thrust = cond.effectiveness * r.thrust_coeff_n_s2 * w * w;
            let f = r.axis.map(|a| thrust * a);
            let arm = self.arms_m[k];
            let t = Vector3::from(arm).cross(&Vector3::from(f));
            let drag = cond.effectiveness * r.spin.reaction_sign() * r.torque_coeff_nm_s2 * w * w;
            // Reaction to the rotor's angular acceleration, and its angular momentum.
            let spin = r.spin.rotation_sign();
            let accel_reaction = -r.inertia_kg_m2 * spin * (w - w_old) / dt_s;
            for j in 0..3 {
                force_body[j] += f[j];
                torque_body[j] += t[j] + (drag + accel_reaction) * r.axis[j];
                momentum[j] += r.inertia_kg_m2 * spin * w * r.axis[j];
            }
        }
        let gyro = Vector3::from(momentum).cross(&Vector3::from(omega_body));
        let fault = input.actuator_fault;
        let disturbance = self.body_inertia_times(input.disturbance_rad_s2);
        for j in 0..3 {
            torque_body[j] += gyro[j] + fault[1 + j] + disturbance[j] + input.push.torque_body_nm[j];
            // Quadratic body drag from the air-relative velocity.
            force_body[j] -= self.drag_k[j] * v_air_body[j].abs() * v_air_body[j];
        }
        force_body[2] += self.mass_kg * fault[0];
        BodyWrench {
            force_n: force_body,
            torque_nm: torque_body,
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
