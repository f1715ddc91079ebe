//! The paper's fault-tolerant stack ("Integral terminal sliding mode fault tolerant control of
//! quadcopter UAV systems"): the model, the fault observer, the sliding surface, the RBF
//! approximator, the two ITSMC controllers (`proposed`, `baseline`), the cascade position loop,
//! and the airframe-aware gains (`design`, `synthesis`). Each module holds its own settings;
//! the equation table is in the [crate documentation](crate).

pub mod baseline;
pub mod design;
pub mod envelope;
mod itsmc;
pub mod model;
pub mod observer;
pub mod position;
pub mod proposed;
pub mod rbf;
pub mod rotor_dynamics;
pub mod surface;
pub mod synthesis;

pub use itsmc::ItsmcConfig;
