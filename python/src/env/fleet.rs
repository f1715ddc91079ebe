//! `quadsim._quadsim.FleetEpisodes`: the episodes of a task flown by every vehicle of one
//! world (a scenario with `[[vehicles]]`), what the PettingZoo `ParallelEnv`
//! (`python/quadsim/multiagent.py`) wraps.
//!
//! Each vehicle is an agent with the single-vehicle environment's task and action map; its
//! observation is the single environment's ([`OBS_LEN`] values), then per other vehicle (in the
//! scenario's order, skipping itself) that vehicle's true position and velocity relative to
//! this one's true state (m, m/s; [`PEER_LEN`] values), zero once that vehicle has ended.

use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use quadsim::runner::{AirframeCache, BuiltFleet, Fleet, RowSink, Status, build_fleet};
use quadsim::scenario::{Override, Scenario};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::action::{ActionKind, ActionMap};
use super::episode::StepResult;
use super::task::{OBS_LEN, Task, TaskKind};
use crate::error::guard;
use crate::scenario_source::Source;

/// Values per other vehicle in an observation: relative position (3), relative velocity (3).
pub const PEER_LEN: usize = 6;

self_cell::self_cell!(
    /// The vehicles' views and the fleet flying them.
    struct FleetCell {
        owner: Vec<Scenario>,
        #[covariant]
        dependent: Fleet,
    }
);

/// The sections of a task's episode overrides that belong to one vehicle (`vehicles[i].…`).
const PER_VEHICLE_KEYS: [&str; 3] = ["initial", "seed", "faults"];

/// One fleet episode after another, free of the interpreter.
pub struct FleetEpisode {
    source: Source,
    base: Vec<Override>,
    /// The task (its `setpoint_m` is replaced per vehicle).
    task: Task,
    kind: ActionKind,
    /// Vehicle names, in the scenario's order.
    names: Vec<String>,
    /// Each vehicle's setpoint at t = 0 (what its start offset is drawn around).
    setpoints: Vec<[f64; 3]>,
    /// Action length of each vehicle.
    act_lens: Vec<usize>,
    /// Rotors of each vehicle (a drawn rotor fault hits one of them).
    rotors: Vec<usize>,
    collision_penalty: f64,
    cell: FleetCell,
    airframes: AirframeCache,
    maps: Vec<ActionMap>,
    rng: ChaCha8Rng,
    /// Observations, vehicle after vehicle, `obs_len` each.
    obs: Vec<f32>,
    /// Each vehicle's contacts at the last step.
    contacts: Vec<usize>,
    /// Vehicles whose run has not ended.
    live: Vec<bool>,
    results: Vec<StepResult>,
}

impl std::fmt::Debug for FleetEpisode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FleetEpisode")
            .field("task", &self.task)
            .field("vehicles", &self.names)
            .finish_non_exhaustive()
    }
}

fn load(source: &Source, overrides: &[Override]) -> Result<Scenario, String> {
    quadsim::scenario::load_str(&source.text, &source.path, overrides).map_err(|e| e.to_string())
}

/// The views of `sc` and their world, built.
fn build(sc: &Scenario, airframes: &mut AirframeCache) -> Result<(Vec<Scenario>, BuiltFleet), String> {
    let views = sc
        .vehicle_views()
        .map_err(|e| format!("{}: key `{}`: {}", sc.source.display(), e.key, e.reason))?;
    if views.is_empty() {
        return Err(format!(
            "{}: the scenario has no [[vehicles]]: a multi-agent environment needs a scenario with vehicles (e.g. `formation_figure_eight`)",
            sc.source.display()
        ));
    }
    let built = build_fleet(sc, &views, airframes).map_err(|e| e.to_string())?;
    Ok((views, built))
}

/// The fleet of `views` on `built`; with `cameras` (the vehicles' names), each vehicle's
/// onboard cameras rendered for its observations (they see the other vehicles).
fn fleet_cell(views: Vec<Scenario>, built: BuiltFleet, cameras: Option<&[String]>) -> Result<FleetCell, String> {
    let n = views.len();
    FleetCell::try_new(views, |v| {
        let mut fleet = Fleet::new(v, built, vec![Vec::new(); n])?;
        if let Some(names) = cameras {
            for (i, rig) in quadsim::run_log::open_fleet_camera_frames(v, names)?
                .into_iter()
                .enumerate()
            {
                if let Some(rig) = rig {
                    fleet.attach_cameras(i, rig);
                }
            }
        }
        Ok::<_, quadsim::SimError>(fleet)
    })
    .map_err(|e| e.to_string())
}

impl FleetEpisode {
    /// The episodes of `task` for every vehicle of `source` (with `base` overrides), actions
    /// of `kind`, seeded with `seed`.
    pub fn new(
        source: Source,
        base: Vec<Override>,
        task: Task,
        kind: ActionKind,
        collision_penalty: f64,
        seed: u64,
    ) -> Result<Self, String> {
        if task.kind == TaskKind::Waypoints {
            return Err("the multi-agent environment's tasks are hover and fault_recovery".into());
        }
        let mut airframes = AirframeCache::new();
        // The scenario as given: its vehicles, their airframes and setpoints.
        let sc = load(&source, &base)?;
        let (views, built) = build(&sc, &mut airframes)?;
        let names: Vec<String> = sc.vehicles.iter().map(|v| v.name.clone()).collect();
        let mut probe = fleet_cell(views, built, None)?;
        let (setpoints, rotors) = probe.with_dependent_mut(|_, fleet| {
            let mut setpoints = Vec::with_capacity(fleet.len());
            let mut rotors = Vec::with_capacity(fleet.len());
            for i in 0..fleet.len() {
                rotors.push(fleet.vehicle(i).airframe().rotor_count());
                let here = fleet.vehicle(i).state().position_m;
                let p = fleet.observe(i).map_or(here, |input| input.reference.position_m);
                setpoints.push(p);
            }
            (setpoints, rotors)
        });
        let act_lens = rotors.iter().map(|r| kind.len(*r)).collect();
        let n = names.len();
        let obs_len = OBS_LEN + PEER_LEN * (n - 1);
        let mut e = Self {
            source,
            base,
            task,
            kind,
            names,
            setpoints,
            act_lens,
            rotors,
            collision_penalty,
            cell: probe,
            airframes,
            maps: Vec::new(),
            rng: ChaCha8Rng::seed_from_u64(seed),
            obs: vec![0.0; n * obs_len],
            contacts: vec![0; n],
            live: vec![true; n],
            results: vec![StepResult::default(); n],
        };
        e.reset(None)?;
        Ok(e)
    }

    /// The overrides of one episode: each vehicle's draw of the task under `vehicles[i]`, the
    /// shared ones (plant, duration) once.
    fn draw(&mut self) -> Vec<Override> {
        let mut all = self.base.clone();
        for (i, (p, rotors)) in self.setpoints.iter().zip(&self.rotors).enumerate() {
            let mut t = self.task.clone();
            t.setpoint_m = *p;
            t.rotors = *rotors;
            for o in t.episode(&mut self.rng) {
                if PER_VEHICLE_KEYS.contains(&o.key[0].as_str()) {
                    let mut key = vec![format!("vehicles[{i}]")];
                    key.extend(o.key.iter().cloned());
                    all.push(Override {
                        arg: format!("vehicles[{i}].{}", o.arg),
                        key,
                        value: o.value,
                    });
                } else if i == 0 {
                    all.push(o);
                }
            }
        }
        all
    }

    /// A new episode; `seed` restarts the random numbers.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<(), String> {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        let overrides = self.draw();
        let sc = load(&self.source, &overrides)?;
        let (views, built) = build(&sc, &mut self.airframes)?;
        if views.len() != self.names.len() {
            return Err(format!("{} vehicles, expected {}", views.len(), self.names.len()));
        }
        let dt = 1.0 / sc.rates.control_hz;
        self.maps = built
            .infos
            .iter()
            .map(|info| ActionMap::new(self.kind, info, dt))
            .collect();
        self.cell = fleet_cell(views, built, Some(&self.names))?;
        let n = self.names.len();
        self.contacts = vec![0; n];
        self.live = vec![true; n];
        self.results = vec![StepResult::default(); n];
        self.refresh_obs(&vec![true; n]);
        Ok(())
    }

    /// Vehicle names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Vehicle `i`'s onboard cameras (`[[vehicles.sensors.camera]]`).
    pub fn camera_configs(&self, i: usize) -> &[quadsim::sensors::camera::CameraConfig] {
        &self.cell.borrow_owner()[i].sensors.camera
    }

    /// Vehicle `i`'s latest camera frames, of its observation now.
    pub fn camera_frames(&self, i: usize) -> &[quadsim::controllers::CameraFrame] {
        self.cell.borrow_dependent().vehicle(i).camera_frames()
    }

    /// Length of one vehicle's observation.
    pub fn obs_len(&self) -> usize {
        OBS_LEN + PEER_LEN * (self.names.len() - 1)
    }

    /// Each vehicle's action length.
    pub fn act_lens(&self) -> &[usize] {
        &self.act_lens
    }

    /// Observations, vehicle after vehicle.
    pub fn obs(&self) -> &[f32] {
        &self.obs
    }

    /// Results of the last step.
    pub fn results(&self) -> &[StepResult] {
        &self.results
    }

    /// Vehicles still flying.
    pub fn live(&self) -> &[bool] {
        &self.live
    }

    /// Vehicle `i`'s episode: (status, reason, time_s, contacts).
    pub fn status(&self, i: usize) -> (&'static str, Option<String>, f64, usize) {
        let sim = self.cell.borrow_dependent().vehicle(i);
        let (status, reason) = match sim.ended_reason() {
            Some((s, r)) => (s.as_str(), Some(r.to_string())),
            None if sim.is_finished() => (Status::Completed.as_str(), None),
            None => ("running", None),
        };
        (status, reason, sim.time_s(), sim.contacts().len())
    }

    /// Observations of the vehicles of `mask` (the others' rows keep their last values).
    fn refresh_obs(&mut self, mask: &[bool]) {
        let obs_len = self.obs_len();
        let obs = &mut self.obs;
        self.cell.with_dependent_mut(|_, fleet| {
            let n = fleet.len();
            let states: Vec<Option<([f64; 3], [f64; 3])>> = (0..n)
                .map(|j| {
                    let s = fleet.vehicle(j);
                    (!s.is_finished()).then(|| (s.state().position_m, s.state().velocity_m_s))
                })
                .collect();
            for i in 0..n {
                if !mask[i] {
                    continue;
                }
                let row = &mut obs[i * obs_len..(i + 1) * obs_len];
                if let Some(input) = fleet.observe(i) {
                    Task::observe(&input, &mut row[..OBS_LEN]);
                }
                let me = states[i];
                let mut k = OBS_LEN;
                for (j, other) in states.iter().enumerate() {
                    if j == i {
                        continue;
                    }
                    let out = &mut row[k..k + PEER_LEN];
                    match (me, other) {
                        (Some((p, v)), Some((po, vo))) => {
                            for a in 0..3 {
                                out[a] = (po[a] - p[a]) as f32;
                                out[3 + a] = (vo[a] - v[a]) as f32;
                            }
                        }
                        _ => out.fill(0.0),
                    }
                    k += PEER_LEN;
                }
            }
        });
    }

    /// One control interval of every live vehicle, vehicle `i` with its slice of `actions`
    /// (every vehicle's action one after the other, ended vehicles' ignored).
    pub fn step(&mut self, actions: &[f32]) -> Result<(), String> {
        let n = self.names.len();
        let maps = &self.maps;
        let act_lens = &self.act_lens;
        let live = &self.live;
        self.cell.with_dependent_mut(|_, fleet| {
            let mut off = 0;
            for i in 0..n {
                let a = &actions[off..off + act_lens[i]];
                off += act_lens[i];
                if !live[i] {
                    continue;
                }
                let Some(command) = fleet.observe(i).map(|input| maps[i].command(a, &input)) else {
                    continue;
                };
                fleet
                    .submit(i, command, None, &[], &mut [])
                    .map_err(|e| e.to_string())?;
            }
            let mut sinks: Vec<Vec<&mut dyn RowSink>> = (0..n).map(|_| Vec::new()).collect();
            fleet.advance(&mut sinks).map_err(|e| e.to_string())
        })?;
        let task = &self.task;
        let penalty = self.collision_penalty;
        let contacts = &mut self.contacts;
        let results = &mut self.results;
        let live = &mut self.live;
        self.cell.with_dependent_mut(|_, fleet| {
            for i in 0..n {
                let mut r = StepResult::default();
                if !live[i] {
                    results[i] = r;
                    continue;
                }
                let c = fleet.vehicle(i).contacts().len();
                if c > contacts[i] {
                    r.reward -= penalty;
                }
                contacts[i] = c;
                let state = *fleet.vehicle(i).state();
                if let Some(input) = fleet.observe(i) {
                    r.reward += task.reward(&state, &input);
                    if Task::distance_m(&state, &input) > task.box_m {
                        let reason = format!("left the task's box ({} m from the setpoint)", task.box_m);
                        fleet.end(i, Status::Interrupted, reason);
                    }
                }
                let sim = fleet.vehicle(i);
                if let Some((status, _)) = sim.ended_reason() {
                    r.terminated = status != Status::Completed;
                    r.truncated = !r.terminated;
                } else if sim.is_finished() {
                    r.truncated = true;
                }
                if r.terminated || r.truncated {
                    live[i] = false;
                }
                results[i] = r;
            }
        });
        // The observation of this step for every vehicle that flew it, the ones that just ended
        // included.
        let flew: Vec<bool> = self
            .live
            .iter()
            .zip(&self.results)
            .map(|(l, r)| *l || r.terminated || r.truncated)
            .collect();
        self.refresh_obs(&flew);
        Ok(())
    }
}

/// The fleet episodes as a Python object: what `quadsim.QuadsimParallelEnv` steps.
#[pyclass(module = "quadsim._quadsim", unsendable)]
pub struct FleetEpisodes {
    episode: FleetEpisode,
}

impl FleetEpisodes {
    /// An error unless `i` is an agent's index.
    fn agent(&self, i: usize) -> PyResult<()> {
        let n = self.episode.names().len();
        if i >= n {
            return Err(PyValueError::new_err(format!("agent {i} of {n}")));
        }
        Ok(())
    }
}

#[pymethods]
impl FleetEpisodes {
    /// The episodes of `task` (`hover`: hold each vehicle's own reference, a formation
    /// follower's its leader's moved; `fault_recovery`: the same through a drawn fault per
    /// vehicle) on `scenario` (a file or a built-in name; or `toml=` text) with `[[vehicles]]`,
    /// `overrides`, actions of kind `action`.
    #[new]
    #[pyo3(signature = (task, scenario = None, *, toml = None, overrides = None, action = "rotor_speeds", seed = 0,
        offset_m = 0.1, tilt_rad = 0.05, box_m = 2.0, episode_s = None, onset_s = (1.0, 3.0), collision_penalty = 1.0))]
    #[allow(clippy::too_many_arguments)]
    fn py_new(
        task: &str,
        scenario: Option<&str>,
        toml: Option<String>,
        overrides: Option<&Bound<'_, PyAny>>,
        action: &str,
        seed: u64,
        offset_m: f64,
        tilt_rad: f64,
        box_m: f64,
        episode_s: Option<f64>,
        onset_s: (f64, f64),
        collision_penalty: f64,
    ) -> PyResult<Self> {
        guard(|| {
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
            positive("collision_penalty", collision_penalty, true)?;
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
            let source = match (toml, scenario) {
                (Some(text), _) => Source::text(text),
                (None, Some(name)) => Source::named(name)?,
                (None, None) => Source::named("formation_figure_eight")?,
            };
            let base = crate::scenario_source::overrides(overrides)?;
            let t = Task {
                kind,
                offset_m,
                tilt_rad,
                box_m,
                episode_s,
                onset_s,
                // Both per vehicle (its reference at t = 0, its airframe's rotors).
                setpoint_m: [0.0; 3],
                rotors: 0,
            };
            let episode = FleetEpisode::new(source, base, t, action_kind, collision_penalty, seed)
                .map_err(PyValueError::new_err)?;
            Ok(Self { episode })
        })
    }

    /// The vehicle (agent) names, in the scenario's order.
    #[getter]
    fn names(&self) -> Vec<String> {
        self.episode.names().to_vec()
    }

    /// Length of one agent's observation.
    #[getter]
    fn obs_len(&self) -> usize {
        self.episode.obs_len()
    }

    /// Each agent's action length.
    #[getter]
    fn act_lens(&self) -> Vec<usize> {
        self.episode.act_lens().to_vec()
    }

    /// Which agents still fly.
    #[getter]
    fn live(&self) -> Vec<bool> {
        self.episode.live().to_vec()
    }

    /// A new episode (`seed` restarts the random numbers); returns the observations, one row
    /// per agent, flat (float32).
    #[pyo3(signature = (seed = None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        guard(|| {
            let e = &mut self.episode;
            py.detach(|| e.reset(seed)).map_err(PyValueError::new_err)?;
            Ok(PyArray1::from_slice(py, self.episode.obs()))
        })
    }

    /// The observations now, flat (float32).
    fn observations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, self.episode.obs())
    }

    /// One control interval with `actions` (every agent's action one after the other, float32,
    /// each in [-1, 1], clipped; an ended agent's values are ignored). Returns (observations
    /// flat, rewards, terminated, truncated), per agent.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        guard(|| {
            let a: Vec<f32> = actions.as_array().iter().copied().collect();
            let want: usize = self.episode.act_lens().iter().sum();
            if a.len() != want {
                return Err(PyValueError::new_err(format!(
                    "actions: expected {want} values (the agents' actions one after the other), got {}",
                    a.len()
                )));
            }
            if let Some(k) = a.iter().position(|x| !x.is_finite()) {
                let mut off = 0;
                for (name, len) in self.episode.names().iter().zip(self.episode.act_lens()) {
                    if k < off + len {
                        return Err(PyValueError::new_err(format!(
                            "actions[{name:?}][{}] is {}: actions must be finite",
                            k - off,
                            a[k]
                        )));
                    }
                    off += len;
                }
            }
            if !self.episode.live().iter().any(|l| *l) {
                return Err(PyRuntimeError::new_err("every agent has ended: reset the environment"));
            }
            let e = &mut self.episode;
            py.detach(|| e.step(&a)).map_err(PyRuntimeError::new_err)?;
            let r = self.episode.results();
            Ok((
                PyArray1::from_slice(py, self.episode.obs()),
                PyArray1::from_vec(py, r.iter().map(|r| r.reward).collect()),
                PyArray1::from_vec(py, r.iter().map(|r| r.terminated).collect()),
                PyArray1::from_vec(py, r.iter().map(|r| r.truncated).collect()),
            ))
        })
    }

    /// Agent `i`'s onboard cameras: (name, width, height, outputs), outputs among `"rgb"`,
    /// `"depth_m"` and `"segmentation"`; empty without cameras.
    fn cameras(&self, i: usize) -> PyResult<Vec<crate::cameras::CameraSpec>> {
        self.agent(i)?;
        Ok(crate::cameras::specs(self.episode.camera_configs(i)))
    }

    /// Agent `i`'s latest camera frames, of its observation now: `{name: {output: array}}`
    /// (`rgb` uint8 (H, W, 3), `depth_m` float32 (H, W), `segmentation` uint16 (H, W)).
    fn camera_observations<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        guard(|| {
            self.agent(i)?;
            let frames = [self.episode.camera_frames(i)];
            crate::cameras::observations(py, self.episode.camera_configs(i), &frames, false)
        })
    }

    /// Agent `i`'s episode: (status, reason, time_s, contacts).
    fn episode_status(&self, i: usize) -> PyResult<(String, Option<String>, f64, usize)> {
        self.agent(i)?;
        let (s, r, t, c) = self.episode.status(i);
        Ok((s.to_string(), r, t, c))
    }
}
