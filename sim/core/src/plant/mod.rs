//! Plants: what the controller flies. The paper's equation (1); the rigid-body world (a URDF
//! airframe in rapier, with ground and obstacles); and the fast plant, the same airframe and
//! force model ([`force_model`]) integrated without rapier and without contacts.

pub mod aero;
#[cfg(test)]
mod aero_tests;
pub mod battery;
#[cfg(test)]
mod battery_tests;
pub mod downwash;
#[cfg(test)]
mod downwash_tests;
mod fast;
#[cfg(test)]
mod fast_tests;
pub mod force_model;
pub mod mixer;
pub(crate) mod paper;
mod rigid;

pub use fast::{FastPlant, FastPlantError};
pub use paper::PaperPlant;
pub use rigid::{FleetMember, RigidPlant, RigidPlantError, RigidWorld, VehicleSpec};

/// The true state of the vehicle (world frame Z-up; Z-Y-X Euler angles).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct VehicleState {
    /// Position, m.
    pub position_m: [f64; 3],
    /// Velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Roll, pitch, yaw, rad.
    pub euler_rad: [f64; 3],
    /// Euler-angle rates, rad/s.
    pub euler_rate_rad_s: [f64; 3],
    /// Body angular rates p, q, r, rad/s.
    pub body_rate_rad_s: [f64; 3],
    /// Attitude quaternion (w, x, y, z), body to world.
    pub quaternion: [f64; 4],
    /// Specific force (acceleration minus gravity) in the body frame over the last step, m/s^2:
    /// what an ideal accelerometer reads.
    pub specific_force_m_s2: [f64; 3],
}

/// What acts on the plant during one step (held constant over it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantInput<'a> {
    /// The controller's command (a wrench [U1 (N), U2, U3, U4 (N m)] before the plant's own
    /// saturation, or rotor speeds), held over the step.
    pub command: &'a quadsim_controllers::Command,
    /// Additive actuator faults on (tau_z m/s^2, U2, U3, U4 N m), applied after saturation.
    pub actuator_fault: [f64; 4],
    /// Angular-acceleration disturbance (roll, pitch, yaw), rad/s^2.
    pub disturbance_rad_s2: [f64; 3],
    /// Wind velocity at the vehicle, world frame, m/s (rigid and fast plants: drag acts on the
    /// air-relative velocity).
    pub wind_m_s: [f64; 3],
    /// Rotor faults, one per rotor (empty: all healthy). Rigid and fast plants only.
    pub rotors: &'a [crate::faults::RotorCondition],
    /// External pushes acting now (`[[pushes]]`), resolved into a world force and a body
    /// torque.
    pub push: crate::push::PushNow,
    /// Battery cells lost now (`[[faults.battery]]`; 0: none). Rigid and fast plants with a
    /// battery only.
    pub battery_cells_lost: u32,
}

/// What the plant actually applied in the last step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Applied {
    /// Saturated wrench, without faults.
    pub wrench: [f64; 4],
    /// Rotor speeds, rad/s.
    pub rotor_speeds_rad_s: Vec<f64>,
}

/// The vehicle touched another body.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Contact {
    /// When the contact began, s (stamped by the runner).
    pub time_s: f64,
    /// What was hit (`ground`, or an obstacle's name).
    pub other: String,
    /// The vehicle's speed just before the contact began, m/s.
    pub impact_speed_m_s: f64,
}

/// The pose of a dynamic obstacle (a free rigid body of the world), world frame Z-up.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ObstaclePose {
    /// Position of the obstacle's frame (where `position_m` placed it at the start), m.
    pub position_m: [f64; 3],
    /// Attitude quaternion (w, x, y, z), obstacle frame to world.
    pub quaternion: [f64; 4],
    /// Velocity of the obstacle's centre of mass, m/s (times its mass: its momentum).
    pub velocity_m_s: [f64; 3],
}

/// A vehicle model stepped by the runner. `Send`, so that worlds can be stepped on threads.
pub trait Plant: Send {
    /// Short name (`paper`, `rigid`, `fast`).
    fn name(&self) -> &str;
    /// Current true state.
    fn state(&self) -> VehicleState;
    /// Number of rotors (columns `w1..wN` of the log).
    fn rotor_count(&self) -> usize;
    /// Carries the point masses `carried` (mass kg, offset in the base link frame m) on top of
    /// the airframe, replacing what it carried before (empty: nothing); see
    /// [`crate::payload`].
    fn carry(&mut self, carried: &[(f64, [f64; 3])]);
    /// Advances by `dt_s` under `input`.
    fn step(&mut self, input: &PlantInput<'_>, dt_s: f64);
    /// What was applied in the last step.
    fn applied(&self) -> &Applied;
    /// Reads the state after a step taken by someone else: a vehicle of a shared world
    /// ([`FleetMember`]) whose world the fleet stepped. Nothing for a plant that steps itself.
    fn sync(&mut self) {}
    /// Contacts that began during the last step (time left at 0 for the runner to stamp).
    fn new_contacts(&mut self) -> Vec<Contact> {
        Vec::new()
    }
    /// The current poses of the world's dynamic obstacles, in the scenario's order of
    /// `world.obstacles` (fixed ones skipped); empty for a plant without a world.
    fn obstacle_poses(&self) -> &[ObstaclePose] {
        &[]
    }
    /// The battery's voltage, current and state of charge after the last step (`None`: no
    /// battery model, the default).
    fn battery(&self) -> Option<battery::BatteryTelemetry> {
        None
    }
}
