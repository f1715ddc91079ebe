//! The rigid-body plant: a URDF airframe flying as one rapier (f64) rigid body, driven by
//! per-rotor thrust and drag torque with first-order motor dynamics.
//!
//! Per physics tick: command -> mixer (wrench to rotor speeds, or rotor speeds directly) ->
//! motor lag -> rotor thrusts at their positions, reaction torques, rotor gyroscopic torques,
//! body drag from the air-relative velocity, the paper's additive actuator faults as a body
//! wrench, the angular-acceleration disturbance as `I d` -> one rapier step. Gravity is -Z
//! (world Z up). rapier stays inside this module; the rest of the simulator sees arrays.

mod convert;
mod obstacles;
mod shapes;

use quadsim_controllers::{AirframeInfo, Command, InputLimits};
use rapier3d_f64::prelude::*;

use super::mixer::{Mixer, RotorSpec};
use super::{Applied, Contact, ObstaclePose, Plant, PlantInput, VehicleState};
use crate::airframe::{Airframe, Rotor};
use crate::scenario::{InitialState, RigidPlantConfig};
use crate::world::WorldConfig;
use convert::{arr3, na_vec3, rotation_zyx, unit_quat, vec3};
use nalgebra::Vector3;
use quadsim_controllers::frames;

/// The plant could not be built from the airframe.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RigidPlantError {
    /// The rotors cannot be mixed (see the mixer's message).
    #[error("rotor layout: {0}")]
    Mixer(#[from] super::mixer::MixerError),
    /// A collision shape is unusable.
    #[error("collision shape: {0}")]
    Shape(String),
    /// An obstacle of the scenario is unusable (`key` is its dotted scenario key).
    #[error("`{key}`: {reason}")]
    Obstacle {
        /// Dotted key in the scenario, e.g. `world.obstacles[2].shape`.
        key: String,
        /// Why.
        reason: String,
    },
}

/// One quadrotor in a rapier world.
pub struct RigidPlant {
    world: PhysicsWorld,
    body: RigidBodyHandle,
    rotors: Vec<Rotor>,
    /// Rotor positions relative to the centre of mass, body frame, m.
    arms_m: Vec<[f64; 3]>,
    com_m: [f64; 3],
    mixer: Mixer,
    commanded: Vec<f64>,
    speeds: Vec<f64>,
    mass_kg: f64,
    inertia_kg_m2: [[f64; 3]; 3],
    /// 0.5 rho Cd A per body axis, kg/m.
    drag_k: [f64; 3],
    info: AirframeInfo,
    applied: Applied,
    /// The vehicle's colliders, and the names of the others.
    own_colliders: Vec<ColliderHandle>,
    names: Vec<(ColliderHandle, String)>,
    touching: Vec<ColliderHandle>,
    contacts: Vec<Contact>,
    /// The dynamic obstacles' bodies and their poses after the last step.
    dynamic_obstacles: Vec<RigidBodyHandle>,
    obstacle_poses: Vec<ObstaclePose>,
    /// No step taken yet: contacts found in the first step were there from the start (a
    /// vehicle resting on the ground touches it, it does not collide with it).
    first_step: bool,
    /// Speeds held by stuck rotors (captured at the onset).
    stuck_hold: Vec<Option<f64>>,
    specific_force_m_s2: [f64; 3],
}

impl std::fmt::Debug for RigidPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RigidPlant")
            .field("rotors", &self.rotors.len())
            .field("com_m", &self.com_m)
            .finish_non_exhaustive()
    }
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { 0.0 } else { s / n as f64 }
}

impl RigidPlant {
    /// Builds the world: the vehicle at its initial state, the ground plane z = 0 when
    /// `cfg.ground`, and the obstacles.
    pub fn new(
        af: &Airframe,
        cfg: &RigidPlantConfig,
        obstacles: &WorldConfig,
        init: &InitialState,
        gravity_m_s2: f64,
        physics_dt_s: f64,
    ) -> Result<Self, RigidPlantError> {
        let specs: Vec<RotorSpec> = af
            .rotors
            .iter()
            .map(|r| RotorSpec::from_airframe(r, af.com_m))
            .collect();
        let mixer = Mixer::new(&specs)?;
        let mut world = PhysicsWorld {
            gravity: Vector::new(0.0, 0.0, -gravity_m_s2),
            ..Default::default()
        };
        world.integration_parameters.dt = physics_dt_s;

        let i = af.inertia_kg_m2;
        let inertia = Matrix::from_cols(
            Vector::new(i[0][0], i[1][0], i[2][0]),
            Vector::new(i[0][1], i[1][1], i[2][1]),
            Vector::new(i[0][2], i[1][2], i[2][2]),
        );
        let mprops = MassProperties::with_inertia_matrix(vec3(af.com_m), af.mass_kg, inertia);
        let rotation = rotation_zyx(init.euler_rad);
        let body_rates = frames::euler_rates_to_body(init.euler_rad, init.euler_rate_rad_s);
        let rb = RigidBodyBuilder::dynamic()
            .pose(Pose::from_parts(vec3(init.position_m), rotation))
            .linvel(vec3(init.velocity_m_s))
            .angvel(rotation * vec3(body_rates.into()))
            .additional_mass_properties(mprops)
            .can_sleep(false)
            .ccd_enabled(true)
            .build();
        let body = world.bodies.insert(rb);
        let colliders = shapes::colliders(af).map_err(RigidPlantError::Shape)?;
        let mut extent = [0.0f64; 3];
        let mut lowest_m = f64::INFINITY;
        let mut own_colliders = Vec::new();
        for (collider, half) in colliders {
            for k in 0..3 {
                extent[k] = extent[k].max(half[k]);
            }
            let h = world.colliders.insert_with_parent(collider, body, &mut world.bodies);
            lowest_m = lowest_m.min(world.colliders[h].compute_aabb().mins.z);
            own_colliders.push(h);
        }
        let mut names = Vec::new();
        if cfg.ground {
            // A vehicle placed below the ground is lifted to rest on it.
            if lowest_m < 0.0 {
                let rb = &mut world.bodies[body];
                let lifted = rb.translation() + Vector::new(0.0, 0.0, -lowest_m);
                rb.set_translation(lifted, false);
            }
            let ground = ColliderBuilder::cuboid(1000.0, 1000.0, 0.5)
                .translation(Vector::new(0.0, 0.0, -0.5))
                .friction(cfg.ground_friction)
                .restitution(cfg.ground_restitution)
                .build();
            names.push((world.colliders.insert(ground), "ground".to_string()));
        }
        // rapier updates a body's mass properties (its centre of mass among them) when it steps;
        // until then the body's centre is its colliders'. The forces of the first tick are
        // applied at the centre of mass, so it must be right before the first step (and after the lift above).
        let colliders = &world.colliders;
        world.bodies[body].recompute_mass_properties_from_colliders(colliders);
        let inserted = obstacles::insert(&mut world, &obstacles.obstacles)?;
        names.extend(inserted.names);
        let mut obstacle_poses = Vec::new();
        obstacles::poses(&world, &inserted.dynamic, &mut obstacle_poses);
        // Frontal areas of the collision bounding box (full sides 2 x half extents).
        let area = cfg.drag_area_m2.unwrap_or([
            4.0 * extent[1] * extent[2],
            4.0 * extent[0] * extent[2],
            4.0 * extent[0] * extent[1],
        ]);
        let drag_k = area.map(|a| 0.5 * cfg.air_density_kg_m3 * cfg.drag_coefficient * a);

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
        let plant = Self {
            world,
            body,
            rotors: af.rotors.clone(),
            arms_m: arms,
            com_m: af.com_m,
            mixer,
            commanded: vec![0.0; n],
            speeds: vec![0.0; n],
            mass_kg: af.mass_kg,
            inertia_kg_m2: i,
            drag_k,
            info,
            applied: Applied {
                wrench: [0.0; 4],
                rotor_speeds_rad_s: vec![0.0; n],
            },
            own_colliders,
            names,
            touching: Vec::new(),
            contacts: Vec::new(),
            dynamic_obstacles: inserted.dynamic,
            obstacle_poses,
            first_step: true,
            stuck_hold: vec![None; n],
            specific_force_m_s2: [0.0, 0.0, gravity_m_s2],
        };
        Ok(plant)
    }

    /// The constants a model-based controller gets for this airframe: mass, the diagonal of
    /// the inertia, mean rotor coefficients and arm length, and input limits from the mixer.
    pub fn controller_info(&self) -> &AirframeInfo {
        &self.info
    }

    /// Sets the rotor speeds (rad/s) directly, e.g. to start in hover.
    pub fn set_rotor_speeds(&mut self, speeds: &[f64]) {
        for (w, (s, r)) in self.speeds.iter_mut().zip(speeds.iter().zip(&self.rotors)) {
            *w = s.clamp(r.min_speed_rad_s, r.max_speed_rad_s);
        }
        self.commanded.copy_from_slice(&self.speeds);
    }

    /// The mixer of this airframe.
    pub fn mixer(&self) -> &Mixer {
        &self.mixer
    }

    /// Records the colliders that began touching the vehicle in the last step.
    fn detect_contacts(&mut self, speed_before_m_s: f64) {
        let mut now = Vec::new();
        for own in &self.own_colliders {
            for pair in self.world.narrow_phase.contact_pairs_with(*own) {
                if !pair.has_any_active_contact() {
                    continue;
                }
                let other = if pair.collider1 == *own {
                    pair.collider2
                } else {
                    pair.collider1
                };
                if !self.own_colliders.contains(&other) && !now.contains(&other) {
                    now.push(other);
                }
            }
        }
        for other in &now {
            if !self.first_step && !self.touching.contains(other) {
                let name = self
                    .names
                    .iter()
                    .find(|(h, _)| h == other)
                    .map_or("body", |(_, n)| n.as_str());
                self.contacts.push(Contact {
                    time_s: 0.0,
                    other: name.to_string(),
                    impact_speed_m_s: speed_before_m_s,
                });
            }
        }
        self.touching = now;
        self.first_step = false;
    }

    fn body_inertia_times(&self, v: [f64; 3]) -> [f64; 3] {
        let i = &self.inertia_kg_m2;
        std::array::from_fn(|r| i[r][0] * v[0] + i[r][1] * v[1] + i[r][2] * v[2])
    }
}

impl Plant for RigidPlant {
    fn name(&self) -> &str {
        "rigid"
    }

    fn state(&self) -> VehicleState {
        let rb = &self.world.bodies[self.body];
        let q = *rb.rotation();
        let origin = rb.translation();
        let omega_body = na_vec3(q.inverse() * rb.angvel());
        let attitude = unit_quat(&q);
        let euler = frames::euler_zyx_from_quat(&attitude);
        VehicleState {
            position_m: arr3(origin),
            velocity_m_s: arr3(rb.velocity_at_point(origin)),
            euler_rad: euler,
            euler_rate_rad_s: frames::body_to_euler_rates(euler, &omega_body),
            body_rate_rad_s: omega_body.into(),
            quaternion: frames::quat_to_wxyz(&attitude),
            specific_force_m_s2: self.specific_force_m_s2,
        }
    }

    fn rotor_count(&self) -> usize {
        self.rotors.len()
    }

    fn step(&mut self, input: &PlantInput<'_>, dt_s: f64) {
        match input.command {
            Command::Wrench(u) => {
                self.mixer.mix(*u, &mut self.commanded);
            }
            Command::RotorSpeeds(w) => {
                for (c, (s, r)) in self.commanded.iter_mut().zip(w.iter().zip(&self.rotors)) {
                    *c = s.clamp(r.min_speed_rad_s, r.max_speed_rad_s);
                }
            }
        }
        let rb = &self.world.bodies[self.body];
        let q = *rb.rotation();
        let origin = rb.translation();
        let omega_body = arr3(q.inverse() * rb.angvel());
        let v_before = rb.linvel();
        let v_body = arr3(q.inverse() * (v_before - vec3(input.wind_m_s)));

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
            torque_body[j] += gyro[j] + fault[1 + j] + disturbance[j];
            // Quadratic body drag from the air-relative velocity.
            force_body[j] -= self.drag_k[j] * v_body[j].abs() * v_body[j];
        }
        force_body[2] += self.mass_kg * fault[0];

        let com_world = origin + q * vec3(self.com_m);
        let rb = &mut self.world.bodies[self.body];
        rb.reset_forces(false);
        rb.reset_torques(false);
        rb.add_force_at_point(q * vec3(force_body), com_world, false);
        rb.add_torque(q * vec3(torque_body), false);
        self.world.step();
        self.detect_contacts(v_before.length());
        obstacles::poses(&self.world, &self.dynamic_obstacles, &mut self.obstacle_poses);
        let rb = &self.world.bodies[self.body];
        let accel = (rb.linvel() - v_before) / dt_s - self.world.gravity;
        self.specific_force_m_s2 = arr3(rb.rotation().inverse() * accel);

        self.applied.wrench = self.mixer.wrench(&self.speeds);
        self.applied.rotor_speeds_rad_s.copy_from_slice(&self.speeds);
    }

    fn applied(&self) -> &Applied {
        &self.applied
    }

    fn new_contacts(&mut self) -> Vec<Contact> {
        std::mem::take(&mut self.contacts)
    }

    fn obstacle_poses(&self) -> &[ObstaclePose] {
        &self.obstacle_poses
    }
}

/// `v` scaled to unit length (unchanged when zero).
fn normalised(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if n > 0.0 { v.map(|x| x / n) } else { v }
}
