//! The native half of the `quadsim` Python package (`quadsim._quadsim`), built with PyO3 and
//! maturin as an abi3 wheel; the Python half (`python/quadsim/`) adds the Gymnasium
//! environments on top.
//!
//! | module | what |
//! |---|---|
//! | [`simulation`] | `quadsim.Simulation`: one world stepped from Python |
//! | [`controller`] | `quadsim.Controller` (a registered controller) and Python callables as controllers |
//! | [`mod@env`] | the Gymnasium environments' tasks, actions and batched worlds; the PettingZoo env's fleet episodes |
//! | [`observation`] | the observation dicts (the controller's view, the privileged truth) |
//! | [`airframe`] | the airframe constants as a dict |
//! | [`cameras`] | the onboard cameras of a world, kept across its episodes |
//! | [`scenario_source`] | scenarios from files, built-in names or TOML text; overrides from Python |
//! | [`world`] | an owned run (scenario + simulation), free of the interpreter |
//! | [`wrench`] | `quadsim.held_wrench`: the force model's wrench at given rotor speeds and airspeed |
//! | [`error`] | errors as `ValueError` / `OSError` / `RuntimeError`; panics kept out of Python |

use pyo3::prelude::*;

pub mod airframe;
pub mod cameras;
pub mod controller;
pub mod env;
pub mod error;
pub mod observation;
pub mod scenario_source;
pub mod simulation;
pub mod world;
pub mod wrench;

/// The names of the built-in scenarios.
#[pyfunction]
fn scenarios() -> Vec<String> {
    quadsim::builtin::BUILTIN
        .iter()
        .map(|(n, _, _)| n.to_string())
        .collect()
}

/// The names of the registered controllers.
#[pyfunction]
fn controllers() -> Vec<String> {
    quadsim::controllers::registry::Registry::default()
        .entries()
        .iter()
        .map(|e| e.name.to_string())
        .collect()
}

/// Panics inside the guard every entry point uses: a test that a Rust panic reaches Python as
/// `RuntimeError`, never as PyO3's `PanicException`.
#[pyfunction]
fn _panic_for_test() -> PyResult<()> {
    error::guard(|| panic!("a deliberate panic (the test of the panic guard)"))
}

#[pymodule]
fn _quadsim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<simulation::Simulation>()?;
    m.add_class::<controller::Controller>()?;
    m.add_class::<env::batch::Worlds>()?;
    m.add_class::<env::fleet::FleetEpisodes>()?;
    m.add_function(wrap_pyfunction!(scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(controllers, m)?)?;
    m.add_function(wrap_pyfunction!(wrench::held_wrench, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    Ok(())
}
