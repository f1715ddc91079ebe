//! URDF airframes of the rigid-body plant (`plant::RigidPlant` flies them in rapier), and the
//! vehicle drawn in videos. Sizes, masses, rotor counts and rotor axes are checked against
//! [`crate::limits`] when the file is read.
//!
//! | file | what |
//! |---|---|
//! | `model.rs` | [`Airframe`], [`Rotor`], [`Spin`], [`Shape`], [`Collision`], [`Visual`], [`Pose`] |
//! | `urdf.rs` | [`load`], [`load_str`]: base link, inertial, geometry, checks |
//! | `rotors.rs` | rotor data: `<quadsim_rotor>` and gym-pybullet-drones `<properties>` |
//! | `error.rs` | [`AirframeError`] |
//!
//! Frames, rotor order, units and the spin convention are described in `urdf/README.md`.

mod error;
mod model;
mod rotors;
mod urdf;

#[cfg(test)]
mod tests;

pub use error::AirframeError;
pub use model::{Airframe, AirframeAero, Collision, GroundEffectSpec, Pose, Rotor, Shape, Spin, Visual};
pub use rotors::{DEFAULT_ROTOR_INERTIA_FRACTION_OF_IZZ, DEFAULT_TIME_CONSTANT_S, PER_RPM2_TO_PER_RAD_S2};
pub use urdf::{load, load_str};
