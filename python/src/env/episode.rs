//! One environment world: a task's episodes flown one after the other, free of the
//! interpreter (so that the batched worlds step on threads).

use quadsim::runner::{AirframeCache, Status};
use quadsim::scenario::{Override, PlantKind};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::action::ActionMap;
use super::task::{OBS_LEN, Task, TaskKind};
use crate::cameras::CameraCache;
use crate::scenario_source::Source;
use crate::world::World;

/// The result of one step of one world.
#[derive(Debug, Clone, Copy, Default)]
pub struct StepResult {
    /// Reward of the step.
    pub reward: f64,
    /// The episode ended for a reason of the task (crash, collision, left the box, diverged,
    /// controller error).
    pub terminated: bool,
    /// The episode's time was up.
    pub truncated: bool,
}

/// A world of an environment.
pub struct EnvWorld {
    source: Source,
    base: Vec<Override>,
    task: Task,
    kind: super::action::ActionKind,
    world: World,
    /// The airframe file, read at the first episode and reused by the next.
    airframes: AirframeCache,
    /// The onboard cameras' renderers, opened at the first episode and reused by the next.
    cameras: CameraCache,
    map: ActionMap,
    rng: ChaCha8Rng,
    obs: [f32; OBS_LEN],
    /// The episode ended at the last step; the next step resets (autoreset).
    pub needs_reset: bool,
}

impl std::fmt::Debug for EnvWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EnvWorld")
            .field("task", &self.task)
            .finish_non_exhaustive()
    }
}

impl EnvWorld {
    /// A world of `task` on `source` with `base` overrides, seeded with `seed`.
    pub fn new(
        source: Source,
        base: Vec<Override>,
        task: Task,
        kind: super::action::ActionKind,
        seed: u64,
    ) -> Result<Self, String> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut airframes = AirframeCache::new();
        let mut cameras = CameraCache::default();
        let world = Self::draw(&source, &base, &task, &mut rng, (&mut airframes, &mut cameras))?;
        let map = ActionMap::new(kind, world.sim().airframe(), 1.0 / world.scenario().rates.control_hz);
        let mut w = Self {
            source,
            base,
            task,
            kind,
            world,
            airframes,
            cameras,
            map,
            rng,
            obs: [0.0; OBS_LEN],
            needs_reset: false,
        };
        w.refresh_obs();
        Ok(w)
    }

    fn draw(
        source: &Source,
        base: &[Override],
        task: &Task,
        rng: &mut ChaCha8Rng,
        caches: (&mut AirframeCache, &mut CameraCache),
    ) -> Result<World, String> {
        let mut all = base.to_vec();
        all.extend(task.episode(rng));
        let sc = quadsim::scenario::load_str(&source.text, &source.path, &all).map_err(|e| e.to_string())?;
        if task.kind == TaskKind::Waypoints && sc.plant.kind != PlantKind::Rigid {
            return Err(format!(
                "{}: the waypoints task needs the rigid plant (plant.kind = \"rigid\"): its collisions end the episode",
                source.path.display()
            ));
        }
        World::new_cached(sc, Vec::new(), false, caches).map_err(|e| e.to_string())
    }

    /// A new episode; `seed` restarts the world's random numbers.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<(), String> {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        let caches = (&mut self.airframes, &mut self.cameras);
        self.world = Self::draw(&self.source, &self.base, &self.task, &mut self.rng, caches)?;
        self.map = ActionMap::new(
            self.kind,
            self.world.sim().airframe(),
            1.0 / self.world.scenario().rates.control_hz,
        );
        self.needs_reset = false;
        self.refresh_obs();
        Ok(())
    }

    /// The current observation.
    pub fn obs(&self) -> &[f32; OBS_LEN] {
        &self.obs
    }

    /// The latest frame of each onboard camera (`[[sensors.camera]]`; empty without), of the
    /// current observation.
    pub fn camera_frames(&self) -> &[quadsim::controllers::CameraFrame] {
        self.world.sim().camera_frames()
    }

    /// The onboard cameras of the scenario.
    pub fn camera_configs(&self) -> &[quadsim::sensors::camera::CameraConfig] {
        &self.world.scenario().sensors.camera
    }

    /// Rotors of the airframe.
    pub fn rotor_count(&self) -> usize {
        self.world.sim().airframe().rotor_count()
    }

    /// How the last episode ended (`running` while it runs).
    pub fn status(&self) -> &'static str {
        self.world.outcome().map_or("running", |o| o.status.as_str())
    }

    /// Why the last episode ended early.
    pub fn reason(&self) -> Option<String> {
        self.world.outcome().and_then(|o| o.reason.clone())
    }

    /// Simulated time of the episode, s.
    pub fn time_s(&self) -> f64 {
        self.world.sim().time_s()
    }

    fn refresh_obs(&mut self) {
        let obs = &mut self.obs;
        self.world.with_input(|i| {
            if let Some(i) = i {
                Task::observe(i, obs);
            }
        });
    }

    /// One control step with `action` (of the action kind's length).
    pub fn step(&mut self, action: &[f32]) -> Result<StepResult, String> {
        let map = &self.map;
        self.world
            .step_with(&mut [], |input, _| {
                Ok::<_, std::convert::Infallible>((map.command(action, input), None))
            })
            .map_err(|e| e.to_string())?
            .unwrap_or_else(|e| match e {});
        let mut result = StepResult::default();
        if !self.world.is_done() && !self.world.sim().contacts().is_empty() {
            let c = &self.world.sim().contacts()[0];
            let reason = format!("collision with {} at t = {:.3} s", c.other, c.time_s);
            self.world.end(Status::Crashed, reason).map_err(|e| e.to_string())?;
        }
        let task = &self.task;
        let obs = &mut self.obs;
        let mut out_of_box = false;
        if !self.world.is_done() {
            self.world.with_input_and_state(|input, state| {
                if let Some(i) = input {
                    Task::observe(i, obs);
                    result.reward = task.reward(state, i);
                    out_of_box = Task::distance_m(state, i) > task.box_m;
                }
            });
        }
        if out_of_box {
            let reason = format!("left the task's box ({} m from the setpoint)", task.box_m);
            self.world.end(Status::Interrupted, reason).map_err(|e| e.to_string())?;
            result.terminated = true;
        } else if let Some(o) = self.world.outcome() {
            match o.status {
                Status::Completed => result.truncated = true,
                _ => result.terminated = true,
            }
        }
        self.needs_reset = result.terminated || result.truncated;
        Ok(result)
    }
}
