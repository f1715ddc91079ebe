//! The settings of the built-in controllers at their former paths
//! (`quadsim_controllers::config::PidConfig`, ...). Each type now lives beside the controller
//! it sets: [`crate::paper`] (the ITSMC sections, one per module of the stack, bundled in
//! [`ItsmcConfig`]), [`crate::pid`], [`crate::geometric`], [`crate::px4`],
//! [`crate::open_loop`] and [`crate::external`].

pub use crate::paper::ItsmcConfig;
pub use crate::paper::baseline::BaselineConfig;
pub use crate::paper::observer::ObserverConfig;
pub use crate::paper::position::{LowThrust, PositionLoopConfig, ReferenceFilterConfig};
pub use crate::paper::proposed::ProposedConfig;
pub use crate::paper::rbf::RbfConfig;
pub use crate::paper::surface::SurfaceConfig;
pub use crate::pid::{AltitudePidConfig, AttitudePConfig, PidConfig, RatePidConfig};
