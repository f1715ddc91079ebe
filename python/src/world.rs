//! One owned run of a scenario: the scenario and the core's `Simulation` that borrows it, kept
//! together so that Python (and a thread of the batched worlds) can hold it without lifetimes.
//! Pure Rust: nothing here touches the interpreter.

use quadsim::SimError;
use quadsim::controllers::{Command, ControlInput};
use quadsim::log::Recording;
use quadsim::plant::VehicleState;
use quadsim::runner::{AirframeCache, Outcome, RowSink, Simulation, Status, build_plant_cached};
use quadsim::scenario::{Override, Scenario};

use crate::cameras::CameraCache;

self_cell::self_cell!(
    /// A scenario and the simulation flying it.
    struct Cell {
        owner: Scenario,
        #[covariant]
        dependent: Simulation,
    }
);

/// A run in progress, its recording, and how it ended once it has.
pub struct World {
    cell: Cell,
    recording: Option<Recording>,
    telemetry_names: Vec<String>,
    outcome: Option<Outcome>,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("scenario", &self.scenario().name)
            .field("steps", &self.steps())
            .finish_non_exhaustive()
    }
}

impl World {
    /// A fresh run of `scenario` (its plant built, nothing stepped), logging the controller
    /// telemetry `telemetry_names`; `record` keeps every logged row in memory.
    pub fn new(scenario: Scenario, telemetry_names: Vec<String>, record: bool) -> Result<Self, SimError> {
        let mut caches = (AirframeCache::new(), CameraCache::default());
        Self::new_cached(scenario, telemetry_names, record, (&mut caches.0, &mut caches.1))
    }

    /// [`World::new`], the airframe read through `airframes` (once per file) and the onboard
    /// cameras' renderers reused from `cameras` when they fit.
    pub fn new_cached(
        scenario: Scenario,
        telemetry_names: Vec<String>,
        record: bool,
        (airframes, cameras): (&mut AirframeCache, &mut CameraCache),
    ) -> Result<Self, SimError> {
        let names = telemetry_names.clone();
        let cell = Cell::try_new(scenario, |sc| {
            let built = build_plant_cached(sc, airframes)?;
            let plant = built.plant.name().to_string();
            let mut sim = Simulation::new(sc, built, names)?;
            // `[[sensors.camera]]`: rendered at the control instants, frames in the observation.
            if let Some(rig) = cameras.source_for(sc, &plant)? {
                sim.attach_cameras(rig);
            }
            Ok::<_, SimError>(sim)
        })?;
        let recording = record.then(|| Recording::new(cell.borrow_dependent().columns().to_vec()));
        Ok(Self {
            cell,
            recording,
            telemetry_names,
            outcome: None,
        })
    }

    /// The scenario flown.
    pub fn scenario(&self) -> &Scenario {
        self.cell.borrow_owner()
    }

    /// The simulation, to read.
    pub fn sim(&self) -> &Simulation<'_> {
        self.cell.borrow_dependent()
    }

    /// The telemetry names this run logs.
    pub fn telemetry_names(&self) -> &[String] {
        &self.telemetry_names
    }

    /// Control steps done and in all.
    pub fn steps(&self) -> (u64, u64) {
        self.sim().steps()
    }

    /// True once the run has ended.
    pub fn is_done(&self) -> bool {
        self.outcome.is_some() || self.sim().is_finished()
    }

    /// How it ended (`None` while it runs).
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    /// The recording (`None` unless asked for).
    pub fn recording(&self) -> Option<&Recording> {
        self.recording.as_ref()
    }

    /// Calls `f` with the current observation (`None` once the run has ended).
    pub fn with_input<R>(&mut self, f: impl FnOnce(Option<&ControlInput<'_>>) -> R) -> R {
        self.cell.with_dependent_mut(|_, sim| f(sim.observe().as_ref()))
    }

    /// Calls `f` with the current observation and the true state it was measured from.
    pub fn with_input_and_state<R>(&mut self, f: impl FnOnce(Option<&ControlInput<'_>>, &VehicleState) -> R) -> R {
        self.cell.with_dependent_mut(|_, sim| {
            let state = *sim.state();
            f(sim.observe().as_ref(), &state)
        })
    }

    /// Observes, then applies what `decide` answers for that observation (a command, the
    /// attitude reference, and the telemetry written into the slice), one control step. Does
    /// nothing once the run has ended; finishes the run when this step ends it.
    pub fn step_with<E>(
        &mut self,
        telemetry: &mut [f64],
        decide: impl FnOnce(&ControlInput<'_>, &mut [f64]) -> Result<(Command, Option<[f64; 3]>), E>,
    ) -> Result<Result<(), E>, SimError> {
        if self.outcome.is_some() {
            return Ok(Ok(()));
        }
        let recording = &mut self.recording;
        let answer = self.cell.with_dependent_mut(|_, sim| {
            let Some(input) = sim.observe() else {
                return Ok::<_, SimError>(Ok(()));
            };
            match decide(&input, telemetry) {
                Ok((cmd, attitude)) => {
                    let mut sinks: Vec<&mut dyn RowSink> = Vec::with_capacity(1);
                    if let Some(r) = recording.as_mut() {
                        sinks.push(r);
                    }
                    sim.apply(cmd, attitude, telemetry, &mut sinks)?;
                    Ok(Ok(()))
                }
                Err(e) => Ok(Err(e)),
            }
        })?;
        if self.sim().is_finished() {
            self.finish()?;
        }
        Ok(answer)
    }

    /// Ends the run now with `status` and `reason` (a failed controller, an interruption).
    pub fn end(&mut self, status: Status, reason: String) -> Result<(), SimError> {
        self.cell.with_dependent_mut(|_, sim| sim.end(status, reason));
        self.finish()
    }

    /// Closes the run once it has ended (idempotent).
    fn finish(&mut self) -> Result<(), SimError> {
        if self.outcome.is_some() {
            return Ok(());
        }
        let recording = &mut self.recording;
        let outcome = self.cell.with_dependent_mut(|_, sim| {
            let mut sinks: Vec<&mut dyn RowSink> = Vec::with_capacity(1);
            if let Some(r) = recording.as_mut() {
                sinks.push(r);
            }
            sim.close(&mut sinks)
        })?;
        self.outcome = Some(outcome);
        Ok(())
    }
}

/// Parses `key=value` override strings, naming the bad one.
pub fn parse_overrides(args: &[String]) -> Result<Vec<Override>, quadsim::ScenarioError> {
    args.iter().map(|a| a.parse()).collect()
}
