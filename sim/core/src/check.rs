//! The validation vocabulary: [`Invalid`] `{ key, reason }` and the range checks every
//! validator uses. One definition serves the simulator, the controllers crate and plugin
//! authors: this module is `quadsim_controllers::check`, re-exported. The documented upper
//! bounds of physical magnitudes and counts are in [`crate::limits`].

pub use quadsim_controllers::check::*;
