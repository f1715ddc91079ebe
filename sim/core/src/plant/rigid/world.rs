//! One rapier world holding N vehicles, the ground and the obstacles.
//!
//! Per physics tick: [`RigidWorld::prepare`] each vehicle (its force model's wrench applied to
//! its body), one [`RigidWorld::step`] for the whole world, then read each vehicle's state and
//! contacts. The one-vehicle plant ([`super::RigidPlant`]) is this world with one vehicle.
//!
//! Insertion order: every vehicle (body, colliders), then the ground, then the obstacles; with
//! one vehicle that is the order the one-vehicle world always had, so its runs are unchanged.
//! rapier solves separate islands separately: vehicles far apart fly bit for bit as alone.

use rapier3d_f64::prelude::*;

use super::convert::{arr3, na_vec3, rotation_zyx, unit_quat, vec3};
use super::{RigidPlantError, obstacles, shapes};
use crate::airframe::Airframe;
use crate::plant::force_model::{AirState, ForceModel};
use crate::plant::{Applied, Contact, ObstaclePose, PlantInput, VehicleState};
use crate::scenario::{InitialState, RigidPlantConfig};
use crate::world::WorldConfig;
use quadsim_controllers::frames;

/// What one vehicle of a world is built from.
#[derive(Debug, Clone, Copy)]
pub struct VehicleSpec<'a> {
    /// Its name (what the others' contacts with it are called).
    pub name: &'a str,
    /// The airframe it flies.
    pub airframe: &'a Airframe,
    /// Its force options (`[plant.rigid]`; the ground's keys are read from the world's).
    pub plant: &'a RigidPlantConfig,
    /// Where it starts.
    pub initial: &'a InitialState,
}

/// One vehicle's body and force model.
struct VehicleBody {
    /// The airframe's own mass properties (payloads add to them).
    airframe: crate::payload::MassProps,
    body: RigidBodyHandle,
    model: ForceModel,
    applied: Applied,
    own_colliders: Vec<ColliderHandle>,
    touching: Vec<ColliderHandle>,
    contacts: Vec<Contact>,
    /// Linear velocity before the step, m/s (world).
    v_before: Vector,
    specific_force_m_s2: [f64; 3],
}

/// A rapier world of vehicles, ground and obstacles.
pub struct RigidWorld {
    world: PhysicsWorld,
    vehicles: Vec<VehicleBody>,
    /// Every collider that is not some vehicle's own, or is another's, with its name.
    names: Vec<(ColliderHandle, String)>,
    dynamic_obstacles: Vec<RigidBodyHandle>,
    obstacle_poses: Vec<ObstaclePose>,
    /// No step taken yet: contacts found in the first step were there from the start (a
    /// vehicle resting on the ground touches it, it does not collide with it).
    first_step: bool,
}

impl std::fmt::Debug for RigidWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RigidWorld")
            .field("vehicles", &self.vehicles.len())
            .field("obstacles", &self.obstacle_poses.len())
            .finish_non_exhaustive()
    }
}

impl RigidWorld {
    /// Builds the world: the vehicles at their initial states, the ground plane z = 0 when
    /// `ground.ground` (friction and restitution from it too), and the obstacles.
    pub fn new(
        vehicles: &[VehicleSpec<'_>],
        ground: &RigidPlantConfig,
        obstacles: &WorldConfig,
        gravity_m_s2: f64,
        physics_dt_s: f64,
    ) -> Result<Self, RigidPlantError> {
        let mut world = PhysicsWorld {
            gravity: Vector::new(0.0, 0.0, -gravity_m_s2),
            ..Default::default()
        };
        world.integration_parameters.dt = physics_dt_s;
        let mut bodies = Vec::with_capacity(vehicles.len());
        let mut names = Vec::new();
        let mut lowest = Vec::with_capacity(vehicles.len());
        for spec in vehicles {
            let model = ForceModel::new(spec.airframe, spec.plant, gravity_m_s2)?;
            let (vehicle, lowest_m) = insert_vehicle(&mut world, spec, model)?;
            if vehicles.len() > 1 {
                names.extend(vehicle.own_colliders.iter().map(|h| (*h, spec.name.to_string())));
            }
            bodies.push(vehicle);
            lowest.push(lowest_m);
        }
        if ground.ground {
            // A vehicle placed below the ground is lifted to rest on it.
            for (v, lowest_m) in bodies.iter().zip(&lowest) {
                if *lowest_m < 0.0 {
                    let rb = &mut world.bodies[v.body];
                    let lifted = rb.translation() + Vector::new(0.0, 0.0, -lowest_m);
                    rb.set_translation(lifted, false);
                }
            }
            let collider = ColliderBuilder::cuboid(1000.0, 1000.0, 0.5)
                .translation(Vector::new(0.0, 0.0, -0.5))
                .friction(ground.ground_friction)
                .restitution(ground.ground_restitution)
                .build();
            names.push((world.colliders.insert(collider), "ground".to_string()));
        }
        // rapier updates a body's mass properties (its centre of mass among them) when it
        // steps; until then the body's centre is its colliders'. The forces of the first tick
        // are applied at the centre of mass, so it must be right before the first step (and
        // after the lift above).
        for v in &bodies {
            let colliders = &world.colliders;
            world.bodies[v.body].recompute_mass_properties_from_colliders(colliders);
        }
        let inserted = obstacles::insert(&mut world, &obstacles.obstacles)?;
        names.extend(inserted.names);
        let mut obstacle_poses = Vec::new();
        obstacles::poses(&world, &inserted.dynamic, &mut obstacle_poses);
        Ok(Self {
            world,
            vehicles: bodies,
            names,
            dynamic_obstacles: inserted.dynamic,
            obstacle_poses,
            first_step: true,
        })
    }

    /// Number of vehicles.
    pub fn len(&self) -> usize {
        self.vehicles.len()
    }

    /// True without vehicles.
    pub fn is_empty(&self) -> bool {
        self.vehicles.is_empty()
    }

    /// Vehicle `i`'s force model (rotors, motors, drag, mixer).
    pub fn force_model(&self, i: usize) -> &ForceModel {
        &self.vehicles[i].model
    }

    /// [`Self::force_model`], to change (start at hover speed, allocate).
    pub fn force_model_mut(&mut self, i: usize) -> &mut ForceModel {
        &mut self.vehicles[i].model
    }

    /// Vehicle `i` carries the point masses `carried` on top of its airframe.
    pub fn carry(&mut self, i: usize, carried: &[(f64, [f64; 3])]) {
        let v = &mut self.vehicles[i];
        let props = v.airframe.with(carried);
        let rb = &mut self.world.bodies[v.body];
        rb.set_additional_mass_properties(rapier_mass_properties(&props), false);
        rb.recompute_mass_properties_from_colliders(&self.world.colliders);
        v.model.carry(&props);
    }

    /// Vehicle `i`'s true state (after the last step).
    pub fn state(&self, i: usize) -> VehicleState {
        let v = &self.vehicles[i];
        let rb = &self.world.bodies[v.body];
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
            specific_force_m_s2: v.specific_force_m_s2,
        }
    }

    /// Applies vehicle `i`'s wrench for the coming step: its command through the force model,
    /// at the air-relative velocity and rotation it has now.
    pub fn prepare(&mut self, i: usize, input: &PlantInput<'_>, dt_s: f64) {
        let v = &mut self.vehicles[i];
        v.model.command(input.command);
        let rb = &self.world.bodies[v.body];
        let q = *rb.rotation();
        let origin = rb.translation();
        let omega_body = arr3(q.inverse() * rb.angvel());
        v.v_before = rb.linvel();
        let v_body = arr3(q.inverse() * (v.v_before - vec3(input.wind_m_s)));
        let com_world = origin + q * vec3(v.model.com_m());
        let air = AirState {
            omega_body_rad_s: omega_body,
            v_air_body_m_s: v_body,
            up_body: arr3(q.inverse() * vec3([0.0, 0.0, 1.0])),
            com_height_m: com_world.z,
        };
        let wrench = v.model.body_wrench(input, &air, dt_s);
        let rb = &mut self.world.bodies[v.body];
        rb.reset_forces(false);
        rb.reset_torques(false);
        rb.add_force_at_point(q * vec3(wrench.force_n), com_world, false);
        rb.add_torque(q * vec3(wrench.torque_nm), false);
        rb.add_force(vec3(input.push.force_world_n), false);
        v.model.record(&mut v.applied);
    }

    /// Vehicle `i` applies nothing from now on (its motors are cut: it falls, and can still
    /// hit the others).
    pub fn cut_motors(&mut self, i: usize) {
        let rb = &mut self.world.bodies[self.vehicles[i].body];
        rb.reset_forces(false);
        rb.reset_torques(false);
    }

    /// Takes vehicle `i` out of the world (a vehicle whose state is no longer finite must not
    /// reach the shared solver).
    pub fn remove(&mut self, i: usize) {
        self.world.bodies[self.vehicles[i].body].set_enabled(false);
    }

    /// One step of the whole world; then each vehicle's contacts and specific force.
    pub fn step(&mut self) {
        self.world.step();
        let first = self.first_step;
        for i in 0..self.vehicles.len() {
            self.detect_contacts(i, first);
            let v = &mut self.vehicles[i];
            let rb = &self.world.bodies[v.body];
            let accel = (rb.linvel() - v.v_before) / self.world.integration_parameters.dt - self.world.gravity;
            v.specific_force_m_s2 = arr3(rb.rotation().inverse() * accel);
        }
        self.first_step = false;
        obstacles::poses(&self.world, &self.dynamic_obstacles, &mut self.obstacle_poses);
    }

    /// What vehicle `i` applied in the last step.
    pub fn applied(&self, i: usize) -> &Applied {
        &self.vehicles[i].applied
    }

    /// Contacts of vehicle `i` that began in the last steps, taken (time left at 0).
    pub fn take_contacts(&mut self, i: usize) -> Vec<Contact> {
        std::mem::take(&mut self.vehicles[i].contacts)
    }

    /// The dynamic obstacles' poses after the last step.
    pub fn obstacle_poses(&self) -> &[ObstaclePose] {
        &self.obstacle_poses
    }

    /// Vehicle `i`'s battery after the last step.
    pub fn battery(&self, i: usize) -> Option<crate::plant::battery::BatteryTelemetry> {
        self.vehicles[i].model.battery()
    }

    /// Records the colliders that began touching vehicle `i` in the last step.
    fn detect_contacts(&mut self, i: usize, first_step: bool) {
        let v = &mut self.vehicles[i];
        let mut now = Vec::new();
        for own in &v.own_colliders {
            for pair in self.world.narrow_phase.contact_pairs_with(*own) {
                if !pair.has_any_active_contact() {
                    continue;
                }
                let other = if pair.collider1 == *own {
                    pair.collider2
                } else {
                    pair.collider1
                };
                if !v.own_colliders.contains(&other) && !now.contains(&other) {
                    now.push(other);
                }
            }
        }
        for other in &now {
            if !first_step && !v.touching.contains(other) {
                let name = self
                    .names
                    .iter()
                    .find(|(h, _)| h == other)
                    .map_or("body", |(_, n)| n.as_str());
                v.contacts.push(Contact {
                    time_s: 0.0,
                    other: name.to_string(),
                    impact_speed_m_s: v.v_before.length(),
                });
            }
        }
        v.touching = now;
    }

    /// Vehicle `i`'s rigid body: its translation (body origin, m), rotation and centre of mass
    /// (world, m) now.
    pub fn pose(&self, i: usize) -> ([f64; 3], [f64; 4], [f64; 3]) {
        let v = &self.vehicles[i];
        let rb = &self.world.bodies[v.body];
        let q = *rb.rotation();
        let com = rb.translation() + q * vec3(v.model.com_m());
        (arr3(rb.translation()), [q.w, q.x, q.y, q.z], arr3(com))
    }
}

/// Inserts a vehicle's body and colliders; returns it and its lowest point, m.
fn insert_vehicle(
    world: &mut PhysicsWorld,
    spec: &VehicleSpec<'_>,
    model: ForceModel,
) -> Result<(VehicleBody, f64), RigidPlantError> {
    let af = spec.airframe;
    let init = spec.initial;
    let airframe = crate::payload::MassProps {
        mass_kg: af.mass_kg,
        com_m: af.com_m,
        inertia_kg_m2: af.inertia_kg_m2,
    };
    let rotation = rotation_zyx(init.euler_rad);
    let body_rates = frames::euler_rates_to_body(init.euler_rad, init.euler_rate_rad_s);
    let rb = RigidBodyBuilder::dynamic()
        .pose(Pose::from_parts(vec3(init.position_m), rotation))
        .linvel(vec3(init.velocity_m_s))
        .angvel(rotation * vec3(body_rates.into()))
        .additional_mass_properties(rapier_mass_properties(&airframe))
        .can_sleep(false)
        .ccd_enabled(true)
        .build();
    let body = world.bodies.insert(rb);
    let mut lowest_m = f64::INFINITY;
    let mut own_colliders = Vec::new();
    for (collider, _half) in shapes::colliders(af).map_err(RigidPlantError::Shape)? {
        let h = world.colliders.insert_with_parent(collider, body, &mut world.bodies);
        lowest_m = lowest_m.min(world.colliders[h].compute_aabb().mins.z);
        own_colliders.push(h);
    }
    let gravity_m_s2 = -world.gravity.z;
    Ok((
        VehicleBody {
            airframe,
            body,
            applied: model.initial_applied(),
            model,
            own_colliders,
            touching: Vec::new(),
            contacts: Vec::new(),
            v_before: Vector::ZERO,
            specific_force_m_s2: [0.0, 0.0, gravity_m_s2],
        },
        lowest_m,
    ))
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
