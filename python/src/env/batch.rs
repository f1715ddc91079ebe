//! `quadsim._quadsim.Worlds`: N environment worlds stepped together on threads with the GIL
//! released, with autoreset; what the Gymnasium environments (one world) and vector
//! environments (N) are made of.

use numpy::{PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use super::action::ActionKind;
use super::episode::{EnvWorld, StepResult};
use super::task::{OBS_LEN, Task, TaskKind};
use crate::error::guard;
use crate::scenario_source::Source;

/// Largest number of worlds in one batch.
pub const MAX_WORLDS: usize = 65_536;
/// Most worker threads of one batch: more than any machine this runs on has cores.
pub const MAX_THREADS: usize = 256;

/// N worlds of one task.
#[pyclass(module = "quadsim._quadsim", unsendable)]
pub struct Worlds {
    worlds: Vec<EnvWorld>,
    act_len: usize,
    autoreset: bool,
    threads: usize,
    /// The worker threads (`None` for one thread: the caller's).
    pool: Option<rayon::ThreadPool>,
    /// Results of the last step, per world.
    results: Vec<StepResult>,
}

/// Steps every world of `chunk` with its row of `actions`.
fn step_chunk(
    chunk: &mut [EnvWorld],
    actions: &[f32],
    act_len: usize,
    results: &mut [StepResult],
    autoreset: bool,
) -> Result<(), String> {
    for ((w, a), r) in chunk.iter_mut().zip(actions.chunks_exact(act_len)).zip(results) {
        if autoreset && w.needs_reset {
            w.reset(None)?;
            *r = StepResult::default();
        } else {
            *r = w.step(a)?;
        }
    }
    Ok(())
}

#[pymethods]
impl Worlds {
    /// `n` worlds of `task` (`hover`, `waypoints`, `fault_recovery`) on `scenario` with
    /// `overrides`, actions of kind `action`; world i is seeded with `seed + i`.
    #[new]
    #[pyo3(signature = (task, scenario, n = 1, *, overrides = None, action = "rotor_speeds", seed = 0,
        offset_m = 0.5, tilt_rad = 0.1, box_m = 2.0, episode_s = None, onset_s = (1.0, 3.0), autoreset = true, threads = None))]
    #[allow(clippy::too_many_arguments)]
    fn py_new(
        task: &str,
        scenario: &str,
        n: usize,
        overrides: Option<&Bound<'_, PyAny>>,
        action: &str,
        seed: u64,
        offset_m: f64,
        tilt_rad: f64,
        box_m: f64,
        episode_s: Option<f64>,
        onset_s: (f64, f64),
        autoreset: bool,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        guard(|| {
            if n == 0 || n > MAX_WORLDS {
                return Err(PyValueError::new_err(format!(
                    "n = {n}: expected 1 to {MAX_WORLDS} worlds"
                )));
            }
            let positive = |name: &str, v: f64, zero_ok: bool| {
                if !v.is_finite() || v < 0.0 || (!zero_ok && v == 0.0) {
                    Err(PyValueError::new_err(format!(
                        "{name} = {v}: must be a finite {} number",
                        if zero_ok { "non-negative" } else { "positive" }
                    )))
                } else {
                    Ok(())
                }
            };
            positive("offset_m", offset_m, true)?;
            positive("tilt_rad", tilt_rad, true)?;
            positive("box_m", box_m, false)?;
            if let Some(d) = episode_s {
                positive("episode_s", d, false)?;
            }
            if !(onset_s.0.is_finite() && onset_s.1.is_finite() && 0.0 <= onset_s.0 && onset_s.0 <= onset_s.1) {
                return Err(PyValueError::new_err(format!(
                    "onset_s = {onset_s:?}: expected 0 <= first <= second"
                )));
            }
            let kind = TaskKind::parse(task).map_err(PyValueError::new_err)?;
            let action_kind = ActionKind::parse(action).map_err(PyValueError::new_err)?;
            let source = Source::named(scenario)?;
            let base = crate::scenario_source::overrides(overrides)?;
            // The scenario as given: its setpoint and airframe.
            let sc = source.load(&base)?;
            let probe = crate::world::World::new(sc.clone(), Vec::new(), false).map_err(crate::error::sim_error)?;
            let rotors = probe.sim().airframe().rotor_count();
            let t = Task {
                kind,
                offset_m,
                tilt_rad,
                box_m,
                episode_s,
                onset_s,
                setpoint_m: sc.reference.initial.position_m,
                rotors,
            };
            let mut worlds = Vec::with_capacity(n);
            for i in 0..n {
                let w = EnvWorld::new(
                    source.clone(),
                    base.clone(),
                    t.clone(),
                    action_kind,
                    seed.wrapping_add(i as u64),
                )
                .map_err(PyValueError::new_err)?;
                worlds.push(w);
            }
            if let Some(t) = threads
                && !(1..=MAX_THREADS).contains(&t)
            {
                return Err(PyValueError::new_err(format!(
                    "threads = {t}: expected 1 to {MAX_THREADS} (or None: one per core)"
                )));
            }
            let threads = threads
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |p| p.get()))
                .clamp(1, n.min(MAX_THREADS));
            let pool = if threads > 1 {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .thread_name(|i| format!("quadsim-worlds-{i}"))
                    .build()
                    .map_err(|e| PyRuntimeError::new_err(format!("cannot start {threads} threads: {e}")))?;
                Some(pool)
            } else {
                None
            };
            Ok(Self {
                worlds,
                act_len: action_kind.len(rotors),
                autoreset,
                threads,
                pool,
                results: vec![StepResult::default(); n],
            })
        })
    }

    /// Number of worlds.
    fn __len__(&self) -> usize {
        self.worlds.len()
    }

    /// Length of an observation vector.
    #[getter]
    fn obs_len(&self) -> usize {
        OBS_LEN
    }

    /// Length of an action vector.
    #[getter]
    fn act_len(&self) -> usize {
        self.act_len
    }

    /// Starts new episodes in every world (world i reseeded with `seed + i` when `seed` is
    /// given) and returns the observations, shape (n, obs_len), float32.
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        guard(|| {
            for (i, w) in self.worlds.iter_mut().enumerate() {
                w.reset(seed.map(|s| s.wrapping_add(i as u64)))
                    .map_err(PyValueError::new_err)?;
            }
            Ok(self.observations(py))
        })
    }

    /// Starts a new episode in world `i` only.
    #[pyo3(signature = (i, seed = None))]
    fn reset_one(&mut self, i: usize, seed: Option<u64>) -> PyResult<()> {
        guard(|| {
            let n = self.worlds.len();
            let w = self
                .worlds
                .get_mut(i)
                .ok_or_else(|| PyValueError::new_err(format!("world {i} of {n}")))?;
            w.reset(seed).map_err(PyValueError::new_err)
        })
    }

    /// The observations now, shape (n, obs_len), float32.
    fn observations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        let flat: Vec<f32> = self.worlds.iter().flat_map(|w| w.obs().iter().copied()).collect();
        let a = PyArray1::from_vec(py, flat);
        // A (n * obs_len) vector always reshapes to (n, obs_len).
        numpy::PyArrayMethods::reshape(&a, [self.worlds.len(), OBS_LEN])
            .expect("(n * obs_len) reshapes to (n, obs_len)")
    }

    /// One control step of every world with `actions` (shape (n, act_len), float32, each in
    /// [-1, 1]; clipped). A world whose episode ended at the previous step starts a new one
    /// instead (autoreset; its reward is 0 and its flags false). Returns (observations,
    /// rewards, terminated, truncated).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        guard(|| {
            let shape = actions.as_array().shape().to_vec();
            if shape != [self.worlds.len(), self.act_len] {
                return Err(PyValueError::new_err(format!(
                    "actions: expected shape ({}, {}), got {shape:?}",
                    self.worlds.len(),
                    self.act_len
                )));
            }
            let a: Vec<f32> = actions.as_array().iter().copied().collect();
            if let Some(k) = a.iter().position(|x| !x.is_finite()) {
                return Err(PyValueError::new_err(format!(
                    "actions[{}, {}] is {}: actions must be finite",
                    k / self.act_len,
                    k % self.act_len,
                    a[k]
                )));
            }
            let (act_len, autoreset, threads) = (self.act_len, self.autoreset, self.threads);
            let worlds = &mut self.worlds;
            let results = &mut self.results;
            let pool = self.pool.as_ref();
            let outcome: Result<(), String> = py.detach(|| {
                let Some(pool) = pool else {
                    return step_chunk(worlds, &a, act_len, results, autoreset);
                };
                // One chunk per thread, the same split whatever the load: each world's result
                // depends on its own state only, so the thread count never changes a result.
                let per = worlds.len().div_ceil(threads);
                pool.install(|| {
                    worlds
                        .par_chunks_mut(per)
                        .zip(a.par_chunks(per * act_len))
                        .zip(results.par_chunks_mut(per))
                        .try_for_each(|((w, a), r)| step_chunk(w, a, act_len, r, autoreset))
                })
            });
            outcome.map_err(PyRuntimeError::new_err)?;
            let rewards: Vec<f64> = self.results.iter().map(|r| r.reward).collect();
            let term: Vec<bool> = self.results.iter().map(|r| r.terminated).collect();
            let trunc: Vec<bool> = self.results.iter().map(|r| r.truncated).collect();
            Ok((
                self.observations(py),
                PyArray1::from_vec(py, rewards),
                PyArray1::from_vec(py, term),
                PyArray1::from_vec(py, trunc),
            ))
        })
    }

    /// The onboard cameras (`[[sensors.camera]]`) of the scenario, in order: (name, width,
    /// height, outputs), outputs among `"rgb"`, `"depth_m"` and `"segmentation"`. Empty
    /// without cameras.
    #[getter]
    fn cameras(&self) -> Vec<crate::cameras::CameraSpec> {
        self.worlds
            .first()
            .map_or_else(Vec::new, |w| crate::cameras::specs(w.camera_configs()))
    }

    /// Every world's latest camera frames, of the observations now: `{name: {output: array}}`
    /// with `rgb` uint8 (n, H, W, 3), `depth_m` float32 (n, H, W) (+inf where nothing is
    /// seen) and `segmentation` uint16 (n, H, W), for the outputs each camera records.
    fn camera_observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        guard(|| {
            let Some(first) = self.worlds.first() else {
                return Ok(PyDict::new(py));
            };
            let frames: Vec<_> = self.worlds.iter().map(|w| w.camera_frames()).collect();
            crate::cameras::observations(py, first.camera_configs(), &frames, true)
        })
    }

    /// How world `i`'s episode stands: (status, reason, time_s).
    fn episode_status(&self, i: usize) -> PyResult<(String, Option<String>, f64)> {
        let w = self
            .worlds
            .get(i)
            .ok_or_else(|| PyValueError::new_err(format!("world {i} of {}", self.worlds.len())))?;
        Ok((w.status().to_string(), w.reason(), w.time_s()))
    }
}
