//! The simulator's errors as Python exceptions, and the guard that keeps a Rust panic from
//! crossing into Python.
//!
//! | Rust | Python |
//! |---|---|
//! | a scenario, override, airframe or controller configuration that is wrong | `ValueError` (the message names the file and the key) |
//! | a file that cannot be read or written | `OSError` |
//! | anything else (a failed controller, an I/O sink) | `RuntimeError` |
//! | a panic | `RuntimeError` ("internal error: ..."), never PyO3's `PanicException` |

use pyo3::PyErr;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use quadsim::{ScenarioError, SimError};

/// A [`SimError`] as the Python exception a user expects.
pub fn sim_error(e: SimError) -> PyErr {
    let message = e.to_string();
    match e {
        SimError::Scenario(s) => scenario_error_message(&s, message),
        SimError::Output { .. } => PyOSError::new_err(message),
        e if e.is_input_error() => PyValueError::new_err(message),
        _ => PyRuntimeError::new_err(message),
    }
}

/// A [`ScenarioError`] as `ValueError` (`OSError` when its file cannot be read).
pub fn scenario_error(e: ScenarioError) -> PyErr {
    let message = e.to_string();
    scenario_error_message(&e, message)
}

fn scenario_error_message(e: &ScenarioError, message: String) -> PyErr {
    match e {
        ScenarioError::Io { .. } => PyOSError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}

/// Runs `f`, turning a panic into `RuntimeError` so that it never reaches Python as PyO3's
/// `PanicException` (a `BaseException` that `except Exception` does not catch).
pub fn guard<T>(f: impl FnOnce() -> pyo3::PyResult<T>) -> pyo3::PyResult<T> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => Err(PyRuntimeError::new_err(format!(
            "internal error (a bug in quadsim, please report it): {}",
            quadsim::runner::panic_message(&p)
        ))),
    }
}
