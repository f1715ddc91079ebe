//! `quadsim.Simulation`: one world stepped from Python, by commands or by a controller.

use numpy::PyReadonlyArray1;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quadsim::controllers::Command;
use quadsim::runner::{RunReport, Status};
use quadsim::scenario::{Override, Scenario};

use crate::controller::{Controller, PyControllerAdapter};
use crate::error::{guard, sim_error};
use crate::scenario_source::{Source, overrides};
use crate::world::World;

/// Control steps between two looks for Ctrl-C in a long `step` or `run`.
pub const SIGNAL_CHECK_STEPS: u64 = 256;

/// Largest log a `Simulation` keeps in memory, bytes (rows x columns x 8).
pub const MAX_RECORDING_BYTES: u64 = 4 << 30;

/// Refuses an episode whose in-memory log would pass [`MAX_RECORDING_BYTES`].
fn check_recording(world: &World) -> PyResult<()> {
    let sc = world.scenario();
    let sim = world.sim();
    let steps = sim.steps().1;
    let rows = match sc.log.mode {
        quadsim::scenario::LogMode::Full if sc.log.every_tick => {
            steps.saturating_mul((sc.rates.rigid_physics_hz() / sc.rates.control_hz).round().max(1.0) as u64)
        }
        quadsim::scenario::LogMode::Full => steps,
        quadsim::scenario::LogMode::Decimated => {
            steps / ((sc.log.every_s * sc.rates.control_hz).round().max(1.0) as u64)
        }
        quadsim::scenario::LogMode::Summary => 0,
    };
    let bytes = rows.saturating_mul(sim.columns().len() as u64).saturating_mul(8);
    if bytes > MAX_RECORDING_BYTES {
        return Err(PyValueError::new_err(format!(
            "{}: key `duration`: {rows} log rows of {} columns would take {:.1} GB in memory (at most {} GB): \
             pass record=False, or set log.mode = \"decimated\" or \"summary\", or a shorter duration",
            sc.source.display(),
            sim.columns().len(),
            bytes as f64 / 1e9,
            MAX_RECORDING_BYTES >> 30
        )));
    }
    Ok(())
}

/// A scenario flown one control step at a time from Python.
///
/// ``Simulation("hover", ["duration=5"])`` loads a scenario file or built-in name with
/// ``--set``-style overrides (a list of ``"key=value"`` strings or a dict of dotted keys);
/// ``Simulation(toml="...")`` reads TOML text. ``reset(seed, options)`` starts a new episode
/// with more overrides (faults, wind, ``initial.position_m`` ...); ``observe()`` returns the
/// controller's view and the privileged truth; ``step(wrench=...)`` or
/// ``step(rotor_speeds=...)`` applies a command for one or more control steps; ``run(controller)``
/// flies a built-in controller (``sim.controller("proposed")``) or a Python callable inside the
/// loop; ``summary()`` and ``log()`` read the result.
#[pyclass(module = "quadsim._quadsim", unsendable)]
pub struct Simulation {
    source: Source,
    base: Vec<Override>,
    record: bool,
    world: World,
    /// Name of the controller that flew the episode (`python` for bare commands).
    controller_name: String,
    registry: quadsim::controllers::registry::Registry,
    /// The onboard cameras' renderers, kept from one episode to the next.
    cameras: crate::cameras::CameraCache,
}

impl Simulation {
    fn new_world(&mut self, scenario: Scenario, telemetry: Vec<String>) -> PyResult<World> {
        // The airframe is read anew (a user may have edited it); the cameras' renderers are
        // reused when they fit.
        let mut airframes = quadsim::runner::AirframeCache::new();
        let world = World::new_cached(scenario, telemetry, self.record, (&mut airframes, &mut self.cameras))
            .map_err(sim_error)?;
        if self.record {
            check_recording(&world)?;
        }
        Ok(world)
    }

    /// The world, rebuilt (same scenario, nothing stepped yet) if it logs other telemetry.
    fn ensure_telemetry(&mut self, names: &[String]) -> PyResult<()> {
        if self.world.telemetry_names() == names {
            return Ok(());
        }
        if self.world.steps().0 > 0 {
            return Err(PyValueError::new_err(format!(
                "the controller logs telemetry {names:?}, but this episode already logs {:?}; call reset() first",
                self.world.telemetry_names()
            )));
        }
        self.world = self.new_world(self.world.scenario().clone(), names.to_vec())?;
        Ok(())
    }

    fn check_signals(&mut self, py: Python<'_>, k: u64) -> PyResult<()> {
        if k.is_multiple_of(SIGNAL_CHECK_STEPS) {
            self.interrupt_on_signal(py)?;
        }
        Ok(())
    }

    /// Ends the episode as interrupted if a signal handler raised (Ctrl-C).
    fn interrupt_on_signal(&mut self, py: Python<'_>) -> PyResult<()> {
        if let Err(e) = py.check_signals() {
            let t = self.world.sim().time_s();
            self.world
                .end(Status::Interrupted, format!("interrupted at t = {t:.3} s"))
                .map_err(sim_error)?;
            return Err(e);
        }
        Ok(())
    }

    /// Up to `steps` control steps of `one`, in chunks of [`SIGNAL_CHECK_STEPS`] run with the
    /// GIL released (other Python threads run meanwhile), the signal handlers run between
    /// chunks. A short call keeps the GIL: releasing it costs more than a few steps. Returns
    /// `done`.
    fn stepped<F>(&mut self, py: Python<'_>, steps: u64, mut one: F) -> PyResult<bool>
    where
        F: FnMut(&mut World) -> Result<(), quadsim::SimError> + Send,
    {
        let mut left = steps;
        while left > 0 && !self.world.is_done() {
            let n = left.min(SIGNAL_CHECK_STEPS);
            let world = &mut self.world;
            let mut chunk = || {
                for _ in 0..n {
                    if world.is_done() {
                        break;
                    }
                    one(world)?;
                }
                Ok(())
            };
            if n < SIGNAL_CHECK_STEPS {
                chunk()
            } else {
                py.detach(chunk)
            }
            .map_err(sim_error)?;
            left -= n;
            if n == SIGNAL_CHECK_STEPS {
                self.interrupt_on_signal(py)?;
            }
        }
        Ok(self.world.is_done())
    }

    fn report(&self) -> RunReport {
        let sc = self.world.scenario();
        let sim = self.world.sim();
        let (status, reason, simulated_s, steps, metrics, contacts, plant) = match self.world.outcome() {
            Some(o) => (
                o.status,
                o.reason.clone(),
                o.simulated_s,
                o.steps,
                o.metrics.clone(),
                o.contacts.clone(),
                o.plant.clone(),
            ),
            None => (
                Status::Running,
                None,
                sim.time_s(),
                sim.steps().0,
                Default::default(),
                Vec::new(),
                sim.plant_name().to_string(),
            ),
        };
        RunReport {
            status,
            reason,
            scenario: sc.name.clone(),
            controller: self.controller_name.clone(),
            plant,
            simulated_s,
            wall_s: 0.0,
            steps,
            recording: quadsim::log::Recording::default(),
            metrics,
            contacts,
        }
    }
}

/// Floats from a numpy array or any sequence.
pub fn floats(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(a) = obj.extract::<PyReadonlyArray1<f64>>() {
        return Ok(a.as_slice().map_or_else(|_| a.as_array().to_vec(), <[f64]>::to_vec));
    }
    obj.extract::<Vec<f64>>()
        .map_err(|_| PyValueError::new_err(format!("{what}: expected a sequence of numbers, got {obj}")))
}

/// A command from Python, checked: finite, of the right length.
fn command(
    wrench: Option<&Bound<'_, PyAny>>,
    rotor_speeds: Option<&Bound<'_, PyAny>>,
    rotors: usize,
) -> PyResult<Command> {
    let (v, what) = match (wrench, rotor_speeds) {
        (Some(w), None) => (floats(w, "wrench")?, "wrench"),
        (None, Some(r)) => (floats(r, "rotor_speeds")?, "rotor_speeds"),
        _ => {
            return Err(PyValueError::new_err(
                "step: give exactly one of wrench=[U1 N, U2, U3, U4 N m] or rotor_speeds=[rad/s per rotor]",
            ));
        }
    };
    let want = if what == "wrench" { 4 } else { rotors };
    if v.len() != want {
        return Err(PyValueError::new_err(format!(
            "{what}: expected {want} numbers, got {}",
            v.len()
        )));
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}[{i}] is {}: a command must be finite",
            v[i]
        )));
    }
    Ok(if what == "wrench" {
        Command::Wrench([v[0], v[1], v[2], v[3]])
    } else {
        Command::RotorSpeeds(v)
    })
}

#[pymethods]
impl Simulation {
    /// Loads `scenario` (a file or a built-in name; or `toml=` text) with `overrides`.
    #[new]
    #[pyo3(signature = (scenario = "hover", overrides = None, *, toml = None, record = true))]
    fn py_new(
        scenario: &str,
        overrides: Option<&Bound<'_, PyAny>>,
        toml: Option<String>,
        record: bool,
    ) -> PyResult<Self> {
        guard(|| {
            let source = match toml {
                Some(text) => Source::text(text),
                None => Source::named(scenario)?,
            };
            let base = crate::scenario_source::overrides(overrides)?;
            let sc = source.load(&base)?;
            let mut cameras = crate::cameras::CameraCache::default();
            let mut airframes = quadsim::runner::AirframeCache::new();
            let world = World::new_cached(sc, Vec::new(), record, (&mut airframes, &mut cameras)).map_err(sim_error)?;
            if record {
                check_recording(&world)?;
            }
            Ok(Self {
                source,
                base,
                record,
                world,
                controller_name: "python".into(),
                registry: quadsim::controllers::registry::Registry::default(),
                cameras,
            })
        })
    }

    /// Starts a new episode: the scenario again with its overrides, then `options` (more
    /// overrides: a dict of dotted keys or a list of `"key=value"`), and `seed` when given.
    /// Returns the first observation.
    #[pyo3(signature = (seed = None, options = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        options: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let mut all = self.base.clone();
            all.extend(overrides(options)?);
            let mut sc = self.source.load(&all)?;
            if let Some(s) = seed {
                sc.seed = s;
            }
            self.world = self.new_world(sc, Vec::new())?;
            self.controller_name = "python".into();
            self.observe(py)?
                .ok_or_else(|| PyRuntimeError::new_err("the episode ended before its first step (duration 0?)"))
        })
    }

    /// What the controller sees now (`measurement`, `reference`, `applied_wrench`, time) and,
    /// under `privileged`, the true state and faults; `None` once the episode is done.
    fn observe<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        guard(|| {
            let world = &mut self.world;
            // Measure first (this draws the sensor noise of the step), then read the truth.
            let has = world.with_input(|i| i.is_some());
            if !has {
                return Ok(None);
            }
            let view = world.with_input(|i| i.map(|i| crate::observation::controller_view(py, i)));
            let Some(d) = view.transpose()? else { return Ok(None) };
            d.set_item("privileged", crate::observation::privileged(py, world.sim())?)?;
            Ok(Some(d))
        })
    }

    /// Applies a command for `steps` control steps: `wrench` = [U1 N, U2, U3, U4 N m] (mixed
    /// onto the rotors by the plant) or `rotor_speeds` (rad/s, one per rotor). Returns `done`.
    #[pyo3(signature = (*, wrench = None, rotor_speeds = None, steps = 1))]
    fn step(
        &mut self,
        py: Python<'_>,
        wrench: Option<&Bound<'_, PyAny>>,
        rotor_speeds: Option<&Bound<'_, PyAny>>,
        steps: u64,
    ) -> PyResult<bool> {
        guard(|| {
            let cmd = command(wrench, rotor_speeds, self.world.sim().airframe().rotor_count())?;
            self.ensure_telemetry(&[])?;
            self.stepped(py, steps, |world| {
                let c = cmd.clone();
                world
                    .step_with(&mut [], |_, _| Ok::<_, std::convert::Infallible>((c, None)))
                    .map(|r| r.unwrap_or_else(|e| match e {}))
            })
        })
    }

    /// Flies `controller` for `steps` control steps (all that are left when `None`): a
    /// built-in `Controller` (`sim.controller("proposed")`), or a Python callable (or object with
    /// `update`) taking the controller's view (a dict) and returning a wrench [U1 N, U2, U3,
    /// U4 N m], or a dict with `wrench` or `rotor_speeds` and optionally `attitude` (roll,
    /// pitch, yaw tracked, rad) and `telemetry` (one number per name of its `telemetry_names`).
    /// A controller that raises ends the episode with status `error` and the exception
    /// propagates; one that returns a non-finite command ends it with status `error` (the
    /// simulator's judgement, as on the command line) and `run` returns. Returns `done`.
    #[pyo3(signature = (controller, steps = None))]
    fn run(&mut self, py: Python<'_>, controller: &Bound<'_, PyAny>, steps: Option<u64>) -> PyResult<bool> {
        guard(|| {
            let steps = steps.unwrap_or(u64::MAX);
            if let Ok(mut c) = controller.cast::<Controller>().map(|c| c.borrow_mut()) {
                let names = c.telemetry_names();
                self.ensure_telemetry(&names)?;
                self.controller_name = c.name();
                let mut telemetry = vec![0.0; names.len()];
                let c: &mut Controller = &mut c;
                return self.stepped(py, steps, |world| {
                    match world.step_with(&mut telemetry, |input, out| c.decide(input, out))? {
                        Ok(()) => Ok(()),
                        Err(reason) => world.end(Status::Error, reason),
                    }
                });
            }
            let mut adapter = PyControllerAdapter::new(controller)?;
            self.ensure_telemetry(&adapter.telemetry_names)?;
            self.controller_name = adapter.name.clone();
            let mut telemetry = vec![0.0; adapter.telemetry_names.len()];
            let rotors = self.world.sim().airframe().rotor_count();
            for k in 1..=steps {
                if self.world.is_done() {
                    break;
                }
                let r = self
                    .world
                    .step_with(&mut telemetry, |input, out| adapter.decide(py, input, out, rotors))
                    .map_err(sim_error)?;
                if let Err(e) = r {
                    let status = if e.is_instance_of::<PyKeyboardInterrupt>(py) {
                        Status::Interrupted
                    } else {
                        Status::Error
                    };
                    let reason = format!("controller `{}` raised {e}", adapter.name);
                    self.world.end(status, reason).map_err(sim_error)?;
                    return Err(e);
                }
                self.check_signals(py, k)?;
            }
            Ok(self.world.is_done())
        })
    }

    /// A registered controller built for this episode's airframe and control rate, from the
    /// scenario's `[controller]` table; `kind` replaces `controller.kind`.
    #[pyo3(signature = (kind = None))]
    fn controller(&self, kind: Option<&str>) -> PyResult<Controller> {
        guard(|| {
            let mut sc = self.world.scenario().clone();
            if let Some(k) = kind {
                sc.controller.kind = k.to_string();
            }
            let c = quadsim::runner::build_controller_for(&sc, self.world.sim().airframe(), &self.registry)
                .map_err(sim_error)?;
            Ok(Controller::new(c))
        })
    }

    /// Ends the episode now (status `interrupted`, or the given one).
    #[pyo3(signature = (reason = "stopped from Python"))]
    fn stop(&mut self, reason: &str) -> PyResult<()> {
        guard(|| {
            self.world
                .end(Status::Interrupted, reason.to_string())
                .map_err(sim_error)
        })
    }

    /// True once the episode has ended (time up, crashed, diverged, error, interrupted).
    #[getter]
    fn done(&self) -> bool {
        self.world.is_done()
    }

    /// `running`, then how the episode ended: `completed`, `crashed`, `diverged`, `error` or
    /// `interrupted`.
    #[getter]
    fn status(&self) -> &'static str {
        self.world.outcome().map_or("running", |o| o.status.as_str())
    }

    /// Why the episode did not complete (`None` while running or when it completed).
    #[getter]
    fn reason(&self) -> Option<String> {
        self.world.outcome().and_then(|o| o.reason.clone())
    }

    /// Simulated time, s.
    #[getter]
    fn time_s(&self) -> f64 {
        self.world.sim().time_s()
    }

    /// Control steps taken in this episode.
    #[getter]
    fn steps_taken(&self) -> u64 {
        self.world.steps().0
    }

    /// Control steps of a whole episode.
    #[getter]
    fn total_steps(&self) -> u64 {
        self.world.steps().1
    }

    /// The control period, s.
    #[getter]
    fn dt_s(&self) -> f64 {
        1.0 / self.world.scenario().rates.control_hz
    }

    /// The episode's seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.world.scenario().seed
    }

    /// The scenario's name.
    #[getter]
    fn scenario_name(&self) -> String {
        self.world.scenario().name.clone()
    }

    /// The log's column names, with units (`x[m]`), as in `log.csv`.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.world.sim().columns().to_vec()
    }

    /// Each log column's name, SI unit and meaning (what `log.columns.json` holds).
    fn column_info<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        self.world
            .sim()
            .columns()
            .iter()
            .map(|c| {
                let info = quadsim::log::describe(c);
                let d = PyDict::new(py);
                d.set_item("name", info.name)?;
                d.set_item("unit", info.unit)?;
                d.set_item("description", info.description)?;
                Ok(d)
            })
            .collect()
    }

    /// The airframe constants the controllers get (SI units).
    #[getter]
    fn airframe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::airframe::airframe_dict(py, self.world.sim().airframe(), self.dt_s())
    }

    /// The `hello` message an external controller would get for this episode (protocol
    /// version 1 and 2 fields), so that a protocol controller can be flown in-process.
    fn hello<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::airframe::hello(py, self.world.sim().airframe(), self.dt_s())
    }

    /// The same metrics as `summary.json` (status, reason, steps, tracking and estimation
    /// errors, collisions) as a dict.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        guard(|| {
            let report = self.report();
            let s = quadsim::summary::Summary::of(&report, self.world.scenario().seed);
            let text = serde_json::to_string(&s).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
            py.import("json")?.call_method1("loads", (text,))
        })
    }

    /// Every logged row as a dict of float64 arrays keyed by the column names of `log.csv`'s
    /// header (`x`, `meas_p`; units in `column_info()`). Needs `record=True` (the default).
    fn log<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let rec = self
                .world
                .recording()
                .ok_or_else(|| PyValueError::new_err("log(): this Simulation was made with record=False"))?;
            let d = PyDict::new(py);
            let n = rec.len();
            let cols = rec.columns();
            let mut data: Vec<Vec<f64>> = cols.iter().map(|_| Vec::with_capacity(n)).collect();
            for k in 0..n {
                for (c, v) in data.iter_mut().zip(rec.row(k)) {
                    c.push(*v);
                }
            }
            for (name, col) in cols.iter().zip(data) {
                d.set_item(quadsim::log::base_name(name), numpy::PyArray1::from_vec(py, col))?;
            }
            Ok(d)
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation(scenario={:?}, plant={:?}, t={:.3} s, status={})",
            self.world.scenario().name,
            self.world.sim().plant_name(),
            self.world.sim().time_s(),
            self.status()
        )
    }
}
