//! Controllers from Python: a registered (Rust) controller as `quadsim.Controller`, and a
//! Python callable adapted to fly inside the runner's loop.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quadsim::controllers::{Command, ControlInput};

use crate::simulation::floats;

/// A registered controller (`proposed`, `baseline`, `pid`, `geometric`, `px4`, ...) built for
/// one airframe; get one from `Simulation.controller(kind)` and fly it with
/// `Simulation.run(controller)`.
#[pyclass(module = "quadsim._quadsim", unsendable)]
pub struct Controller {
    inner: Box<dyn quadsim::controllers::Controller>,
}

impl Controller {
    /// Wraps a built controller.
    pub fn new(inner: Box<dyn quadsim::controllers::Controller>) -> Self {
        Self { inner }
    }

    /// One update: the command, the attitude reference, the telemetry written into `out`; a
    /// failure or a panic as its message.
    pub fn decide(&mut self, input: &ControlInput<'_>, out: &mut [f64]) -> Result<(Command, Option<[f64; 3]>), String> {
        let c = &mut self.inner;
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let cmd = c.update(input)?;
            c.write_telemetry(out);
            Ok::<_, quadsim::controllers::ControllerError>((cmd, c.attitude_reference()))
        })) {
            Ok(Ok(r)) => Ok(r),
            Ok(Err(e)) => Err(e.to_string()),
            Err(p) => Err(format!(
                "controller `{}` panicked: {}",
                c.name(),
                quadsim::runner::panic_message(&p)
            )),
        }
    }
}

#[pymethods]
impl Controller {
    /// The registry name.
    #[getter]
    pub fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// Names (with units) of the signals it logs beside the simulator's columns.
    #[getter]
    pub fn telemetry_names(&self) -> Vec<String> {
        self.inner.telemetry_names()
    }

    /// Clears its internal state (integrators, observers) for a new episode.
    fn reset(&mut self) {
        self.inner.reset();
    }

    fn __repr__(&self) -> String {
        format!("Controller({:?})", self.inner.name())
    }
}

/// A Python controller: a callable, or an object with `update(view)`; optional attributes
/// `name` and `telemetry_names`.
pub struct PyControllerAdapter<'py> {
    update: Bound<'py, PyAny>,
    /// Its name in the summary.
    pub name: String,
    /// The telemetry it logs.
    pub telemetry_names: Vec<String>,
}

impl<'py> PyControllerAdapter<'py> {
    /// Reads the controller's optional attributes.
    pub fn new(obj: &Bound<'py, PyAny>) -> PyResult<Self> {
        let update = if obj.hasattr("update")? {
            obj.getattr("update")?
        } else if obj.is_callable() {
            obj.clone()
        } else {
            return Err(PyValueError::new_err(format!(
                "run(): {obj} is neither a quadsim.Controller, a callable nor an object with update(view)"
            )));
        };
        let name = match obj.getattr("name") {
            Ok(n) if !n.is_callable() => n.extract::<String>().unwrap_or_else(|_| "python".into()),
            _ => "python".into(),
        };
        let telemetry_names = match obj.getattr("telemetry_names") {
            Ok(n) if !n.is_none() => n
                .extract::<Vec<String>>()
                .map_err(|_| PyValueError::new_err("the controller's telemetry_names must be a list of strings"))?,
            _ => Vec::new(),
        };
        Ok(Self {
            update,
            name,
            telemetry_names,
        })
    }

    /// Calls the controller on the view of `input` and reads its answer.
    pub fn decide(
        &mut self,
        py: Python<'py>,
        input: &ControlInput<'_>,
        out: &mut [f64],
        rotors: usize,
    ) -> PyResult<(Command, Option<[f64; 3]>)> {
        let view = crate::observation::controller_view(py, input)?;
        let answer = self.update.call1((view,))?;
        let bad = |why: String| PyValueError::new_err(format!("controller `{}` returned {why}", self.name));
        let Ok(d) = answer.cast::<PyDict>() else {
            let w = floats(&answer, "the controller's wrench")?;
            return Ok((wrench(&w).map_err(bad)?, None));
        };
        let cmd = match (d.get_item("wrench")?, d.get_item("rotor_speeds")?) {
            (Some(w), None) => wrench(&floats(&w, "wrench")?).map_err(bad)?,
            (None, Some(r)) => {
                let v = floats(&r, "rotor_speeds")?;
                if v.len() != rotors {
                    return Err(bad(format!(
                        "{} rotor speeds; the airframe has {rotors} rotors",
                        v.len()
                    )));
                }
                Command::RotorSpeeds(v)
            }
            _ => return Err(bad("a dict without exactly one of `wrench` and `rotor_speeds`".into())),
        };
        let attitude = match d.get_item("attitude")? {
            Some(a) if !a.is_none() => {
                let a = floats(&a, "attitude")?;
                Some(
                    <[f64; 3]>::try_from(a.as_slice())
                        .map_err(|_| bad(format!("an attitude of {} numbers", a.len())))?,
                )
            }
            _ => None,
        };
        if let Some(t) = d.get_item("telemetry")? {
            let t = floats(&t, "telemetry")?;
            if t.len() != out.len() {
                return Err(bad(format!(
                    "{} telemetry values for {} telemetry_names",
                    t.len(),
                    out.len()
                )));
            }
            out.copy_from_slice(&t);
        }
        Ok((cmd, attitude))
    }
}

fn wrench(v: &[f64]) -> Result<Command, String> {
    let w =
        <[f64; 4]>::try_from(v).map_err(|_| format!("a wrench of {} numbers (4: U1 N, U2, U3, U4 N m)", v.len()))?;
    Ok(Command::Wrench(w))
}
