//! The rigid-body plant: a URDF airframe flying as one rapier (f64) rigid body, driven by
//! per-rotor thrust and drag torque with first-order motor dynamics.
//!
//! Per physics tick: the wrench of the shared force model ([`super::force_model`]: mixer, motor
//! lag, rotor thrusts at their positions, reaction torques, rotor gyroscopic torques, body drag
//! from the air-relative velocity, the paper's additive actuator faults as a body wrench, the
//! angular-acceleration disturbance as `I d`) -> one rapier step. Gravity is -Z (world Z up).
//! rapier stays inside this module; the rest of the simulator sees arrays.

mod convert;
mod obstacles;
mod shapes;

use rapier3d_f64::prelude::*;

use super::force_model::{AirState, ForceModel, ForceModelError};
use super::{Applied, Contact, ObstaclePose, Plant, PlantInput, VehicleState};
use crate::airframe::Airframe;
use crate::scenario::{InitialState, RigidPlantConfig};
use crate::world::WorldConfig;
use convert::{arr3, na_vec3, rotation_zyx, unit_quat, vec3};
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
    /// The aerodynamics cannot be resolved.
    #[error(transparent)]
    Aero(#[from] crate::plant::aero::AeroError),
    /// An obstacle of the scenario is unusable (`key` is its dotted scenario key).
    #[error("`{key}`: {reason}")]
    Obstacle {
        /// Dotted key in the scenario, e.g. `world.obstacles[2].shape`.
        key: String,
        /// Why.
        reason: String,
    },
}

impl From<ForceModelError> for RigidPlantError {
    fn from(e: ForceModelError) -> Self {
        match e {
            ForceModelError::Mixer(m) => Self::Mixer(m),
            ForceModelError::Shape(s) => Self::Shape(s),
            ForceModelError::Aero(a) => Self::Aero(a),
        }
    }
}

/// One quadrotor in a rapier world.
pub struct RigidPlant {
    /// The airframe's own mass properties (payloads add to them).
    airframe: crate::payload::MassProps,
    world: PhysicsWorld,
    body: RigidBodyHandle,
    /// Rotors, motors and drag (shared with the fast plant).
    model: ForceModel,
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
    specific_force_m_s2: [f64; 3],
}

impl std::fmt::Debug for RigidPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RigidPlant")
            .field("rotors", &self.model.rotor_count())
            .field("com_m", &self.model.com_m())
            .finish_non_exhaustive()
    }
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
        let model = ForceModel::new(af, cfg, gravity_m_s2)?;
        let mut world = PhysicsWorld {
            gravity: Vector::new(0.0, 0.0, -gravity_m_s2),
            ..Default::default()
        };
        world.integration_parameters.dt = physics_dt_s;

        let airframe = crate::payload::MassProps {
            mass_kg: af.mass_kg,
            com_m: af.com_m,
            inertia_kg_m2: af.inertia_kg_m2,
        };
        let mprops = rapier_mass_properties(&airframe);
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
        let mut lowest_m = f64::INFINITY;
        let mut own_colliders = Vec::new();
        for (collider, _half) in colliders {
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
        let plant = Self {
            airframe,
            world,
            body,
            applied: model.initial_applied(),
            model,
            own_colliders,
            names,
            touching: Vec::new(),
            contacts: Vec::new(),
            dynamic_obstacles: inserted.dynamic,
            obstacle_poses,
            first_step: true,
            specific_force_m_s2: [0.0, 0.0, gravity_m_s2],
        };
        Ok(plant)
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
}

/// rapier's form of a body's mass, centre of mass and full inertia tensor.
fn rapier_mass_properties(p: &crate::payload::MassProps) -> MassProperties {
    let i = p.inertia_kg_m2;
    let inertia = Matrix::from_cols(
        Vector::new(i[0][0], i[1][0], i[2][0]),
        Vector::new(i[0][1], i[1][1], i[2][1]),
        Vector::new(i[0][2], i[1][2], i[2][2]),
    );
    MassProperties::with_inertia_matrix(vec3(p.com_m), p.mass_kg, inertia)
}

impl Plant for RigidPlant {
    fn carry(&mut self, carried: &[(f64, [f64; 3])]) {
        let props = self.airframe.with(carried);
        let mprops = rapier_mass_properties(&props);
        let rb = &mut self.world.bodies[self.body];
        rb.set_additional_mass_properties(mprops, false);
        rb.recompute_mass_properties_from_colliders(&self.world.colliders);
        self.model.carry(&props);
    }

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
        self.model.rotor_count()
    }

    fn step(&mut self, input: &PlantInput<'_>, dt_s: f64) {
        self.model.command(input.command);
        let rb = &self.world.bodies[self.body];
        let q = *rb.rotation();
        let origin = rb.translation();
        let omega_body = arr3(q.inverse() * rb.angvel());
        let v_before = rb.linvel();
        let v_body = arr3(q.inverse() * (v_before - vec3(input.wind_m_s)));
        let com_world = origin + q * vec3(self.model.com_m());
        let air = AirState {
            omega_body_rad_s: omega_body,
            v_air_body_m_s: v_body,
            up_body: arr3(q.inverse() * vec3([0.0, 0.0, 1.0])),
            com_height_m: com_world.z,
        };
        let wrench = self.model.body_wrench(input, &air, dt_s);
        let (force_body, torque_body) = (wrench.force_n, wrench.torque_nm);

        let rb = &mut self.world.bodies[self.body];
        rb.reset_forces(false);
        rb.reset_torques(false);
        rb.add_force_at_point(q * vec3(force_body), com_world, false);
        rb.add_torque(q * vec3(torque_body), false);
        rb.add_force(vec3(input.push.force_world_n), false);
        self.world.step();
        self.detect_contacts(v_before.length());
        obstacles::poses(&self.world, &self.dynamic_obstacles, &mut self.obstacle_poses);
        let rb = &self.world.bodies[self.body];
        let accel = (rb.linvel() - v_before) / dt_s - self.world.gravity;
        self.specific_force_m_s2 = arr3(rb.rotation().inverse() * accel);

        self.model.record(&mut self.applied);
    }

    fn applied(&self) -> &Applied {
        &self.applied
    }

    fn battery(&self) -> Option<super::battery::BatteryTelemetry> {
        self.model.battery()
    }

    fn new_contacts(&mut self) -> Vec<Contact> {
        std::mem::take(&mut self.contacts)
    }

    fn obstacle_poses(&self) -> &[ObstaclePose] {
        &self.obstacle_poses
    }
}
