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
mod world;
#[cfg(test)]
mod world_tests;

use std::sync::{Arc, Mutex, MutexGuard};

use super::force_model::{ForceModel, ForceModelError};
use super::{Applied, Contact, ObstaclePose, Plant, PlantInput, VehicleState};
use crate::airframe::Airframe;
use crate::scenario::{InitialState, RigidPlantConfig};
use crate::world::WorldConfig;

pub use world::{RigidWorld, VehicleSpec};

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

/// One quadrotor in a rapier world: a [`RigidWorld`] of one vehicle, stepped by itself.
#[derive(Debug)]
pub struct RigidPlant {
    world: RigidWorld,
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
        let spec = VehicleSpec {
            name: "vehicle",
            airframe: af,
            plant: cfg,
            initial: init,
        };
        Ok(Self {
            world: RigidWorld::new(&[spec], cfg, obstacles, gravity_m_s2, physics_dt_s)?,
        })
    }

    /// The rotors, motors, drag and mixer ([`ForceModel`], shared by the fast and rigid
    /// plants): the controller's constants (`info`), hover start, rotor speeds, allocation.
    pub fn force_model(&self) -> &ForceModel {
        self.world.force_model(0)
    }

    /// [`Self::force_model`], to change (start at hover speed, set rotor speeds, allocate).
    pub fn force_model_mut(&mut self) -> &mut ForceModel {
        self.world.force_model_mut(0)
    }
}

impl Plant for RigidPlant {
    fn carry(&mut self, carried: &[(f64, [f64; 3])]) {
        self.world.carry(0, carried);
    }

    fn name(&self) -> &str {
        "rigid"
    }

    fn state(&self) -> VehicleState {
        self.world.state(0)
    }

    fn rotor_count(&self) -> usize {
        self.world.force_model(0).rotor_count()
    }

    fn step(&mut self, input: &PlantInput<'_>, dt_s: f64) {
        self.world.prepare(0, input, dt_s);
        self.world.step();
    }

    fn applied(&self) -> &Applied {
        self.world.applied(0)
    }

    fn battery(&self) -> Option<super::battery::BatteryTelemetry> {
        self.world.battery(0)
    }

    fn new_contacts(&mut self) -> Vec<Contact> {
        self.world.take_contacts(0)
    }

    fn obstacle_poses(&self) -> &[ObstaclePose] {
        self.world.obstacle_poses()
    }
}

/// One vehicle of a shared [`RigidWorld`], as the runner's [`Plant`]: `step` only applies its
/// wrench; the fleet steps the world once for all vehicles, then each member syncs.
pub struct FleetMember {
    world: Arc<Mutex<RigidWorld>>,
    index: usize,
    rotors: usize,
    /// Copies of what the world holds, for the trait's borrowed answers.
    applied: Applied,
    obstacle_poses: Vec<ObstaclePose>,
    state: VehicleState,
}

impl std::fmt::Debug for FleetMember {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FleetMember")
            .field("index", &self.index)
            .finish_non_exhaustive()
    }
}

impl FleetMember {
    /// Vehicle `index` of `world`.
    pub fn new(world: Arc<Mutex<RigidWorld>>, index: usize) -> Self {
        let mut m = Self {
            world,
            index,
            rotors: 0,
            applied: Applied::default(),
            obstacle_poses: Vec::new(),
            state: VehicleState::default(),
        };
        let w = m.lock();
        let (rotors, applied, poses, state) = (
            w.force_model(index).rotor_count(),
            w.applied(index).clone(),
            w.obstacle_poses().to_vec(),
            w.state(index),
        );
        drop(w);
        (m.rotors, m.applied, m.obstacle_poses, m.state) = (rotors, applied, poses, state);
        m
    }

    fn lock(&self) -> MutexGuard<'_, RigidWorld> {
        // A panic while the world was held is reported by the fleet; the world is still
        // readable.
        self.world.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

impl Plant for FleetMember {
    fn name(&self) -> &str {
        "rigid"
    }

    fn state(&self) -> VehicleState {
        self.state
    }

    fn rotor_count(&self) -> usize {
        self.rotors
    }

    fn carry(&mut self, carried: &[(f64, [f64; 3])]) {
        let i = self.index;
        self.lock().carry(i, carried);
    }

    fn step(&mut self, input: &PlantInput<'_>, dt_s: f64) {
        let mut w = self.world.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        w.prepare(self.index, input, dt_s);
        self.applied.clone_from(w.applied(self.index));
    }

    fn sync(&mut self) {
        let w = self.world.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        self.state = w.state(self.index);
        self.obstacle_poses.clear();
        self.obstacle_poses.extend_from_slice(w.obstacle_poses());
    }

    fn applied(&self) -> &Applied {
        &self.applied
    }

    fn battery(&self) -> Option<super::battery::BatteryTelemetry> {
        self.lock().battery(self.index)
    }

    fn new_contacts(&mut self) -> Vec<Contact> {
        let i = self.index;
        self.lock().take_contacts(i)
    }

    fn obstacle_poses(&self) -> &[ObstaclePose] {
        &self.obstacle_poses
    }
}
