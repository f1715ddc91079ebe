//! The environments' machinery in Rust: tasks, actions, one world's episodes, and the batch
//! of worlds that the Python Gymnasium classes (`python/quadsim/envs.py`) wrap, and the fleet
//! episodes under the PettingZoo `ParallelEnv` (`python/quadsim/multiagent.py`).
//!
//! | module | what |
//! |---|---|
//! | [`task`] | tasks (hover, waypoints, fault recovery): episode draws, observation, reward, ends |
//! | [`action`] | normalised actions onto commands, scaled by the airframe |
//! | [`episode`] | one world's episodes, free of the interpreter |
//! | [`batch`] | `Worlds`: N worlds stepped on threads with the GIL released, autoreset |
//! | [`fleet`] | `FleetEpisodes`: every vehicle of one world as an agent (the PettingZoo env) |

pub mod action;
pub mod batch;
pub mod episode;
pub mod fleet;
pub mod task;
