//! Running a scenario: the steppable [`Simulation`] (sensors -> controller -> plant, one
//! control step at a time, rows to [`RowSink`]s) and [`run`], the loop that drives it with a
//! [`Controller`]. Time is counted in integer physics ticks (t = n / physics_hz), never
//! accumulated; a control step is a whole number of ticks.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use quadsim_controllers::registry::{BuildContext, Params, Registry};
use quadsim_controllers::{AirframeInfo, Controller};
use serde::{Deserialize, Serialize};

mod cameras;
mod fleet;
mod judge;
#[cfg(test)]
mod latency_tests;
mod measure;
#[cfg(test)]
mod mismatch_tests;
#[cfg(test)]
mod open_loop_tests;
#[cfg(test)]
mod payload_tests;
#[cfg(test)]
mod push_tests;
mod row;
mod simulation;
mod sink;

pub use cameras::{CameraSource, CameraView, PeerPose};
pub use fleet::{BuiltFleet, Fleet, FleetCameras, build_fleet, run_fleet, run_fleet_with};
pub use judge::{MAX_BODY_RATE_RAD_S, MAX_DISTANCE_M, MAX_EULER_PITCH_RAD, MAX_SPEED_M_S, crash_reason, divergence};
pub use measure::Measurer;
pub use row::{BATTERY_COLUMNS, ControlSample, DOWNWASH_COLUMNS, Extras, RowInput, RowLayout};
pub use simulation::{Outcome, Simulation};
pub use sink::RowSink;

use crate::error::SimError;
use crate::log::{CsvLog, Recording};
use crate::metrics::Metrics;
use crate::plant::{Contact, FastPlant, PaperPlant, Plant, RigidPlant};
use crate::scenario::{PlantKind, Scenario};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Still running (what `summary.json` says until the run ends; a killed run keeps it).
    Running,
    /// Ran to the end.
    Completed,
    /// The vehicle crashed (impact, tilt or world bounds; rigid-body world).
    Crashed,
    /// The state left the bounds of [`divergence`] (any plant).
    Diverged,
    /// Stopped early by a signal (SIGINT, SIGTERM) or by the caller.
    Interrupted,
    /// The controller failed or produced an unusable command, or the plant failed.
    Error,
}

impl Status {
    /// The snake-case name used in `summary.json` and tables.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Running => "running",
            Status::Completed => "completed",
            Status::Crashed => "crashed",
            Status::Diverged => "diverged",
            Status::Interrupted => "interrupted",
            Status::Error => "error",
        }
    }
}

/// Options of one [`run`].
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions<'a> {
    /// Write the log here as the run goes (its folder must exist).
    pub csv: Option<&'a Path>,
    /// Keep every logged row in memory (`RunReport::recording`), for plots and tests. Metrics
    /// are computed on the fly either way.
    pub record: bool,
    /// Stop the run (status `interrupted`) once this flag is set, e.g. by a signal handler.
    pub cancel: Option<&'a AtomicBool>,
}

/// The outcome of one run.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// How it ended.
    pub status: Status,
    /// Why, when it did not complete.
    pub reason: Option<String>,
    /// Scenario name.
    pub scenario: String,
    /// Controller name.
    pub controller: String,
    /// Plant name.
    pub plant: String,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Wall-clock time of the loop, s.
    pub wall_s: f64,
    /// Control steps taken.
    pub steps: u64,
    /// Every logged row (empty unless `RunOptions::record`; the columns are always set).
    pub recording: Recording,
    /// Tracking and estimation metrics.
    pub metrics: Metrics,
    /// Contacts of the vehicle with other bodies, in time order.
    pub contacts: Vec<Contact>,
}

/// The controller parameters of a scenario (its `[controller]` table without `kind`).
pub fn controller_params(scenario: &Scenario) -> Result<Params, SimError> {
    Params::from_serialize(&scenario.controller.params).map_err(|source| controller_error(scenario, source))
}

/// Builds the controller a scenario names (`controller.kind`) from `registry`, for the airframe
/// `info` the plant reports ([`BuiltPlant::info`]); errors name the scenario file and the key.
pub fn build_controller_for(
    scenario: &Scenario,
    info: &AirframeInfo,
    registry: &Registry,
) -> Result<Box<dyn Controller>, SimError> {
    let base_dir = scenario.source.parent().unwrap_or(Path::new(""));
    let ctx = BuildContext {
        airframe: info,
        control_dt_s: 1.0 / scenario.rates.control_hz,
        base_dir,
    };
    registry
        .build(&scenario.controller.kind, &controller_params(scenario)?, &ctx)
        .map_err(|source| controller_error(scenario, source))
}

/// A controller build error as the scenario key it is about, where it names one.
fn controller_error(scenario: &Scenario, source: quadsim_controllers::ControllerError) -> SimError {
    use quadsim_controllers::ControllerError as E;
    let key = |key: String, reason: String| {
        SimError::Scenario(crate::ScenarioError::Key {
            path: scenario.source.clone(),
            key,
            reason,
        })
    };
    match source {
        E::Unknown { name, known } => key(
            "controller.kind".into(),
            format!("unknown controller `{name}` (registered: {known})"),
        ),
        E::InvalidConfig { key: k, reason } => key(
            if k.is_empty() {
                "controller".into()
            } else {
                format!("controller.{k}")
            },
            reason,
        ),
        source => SimError::Controller {
            path: scenario.source.clone(),
            source,
        },
    }
}

/// A plant ready to fly, with the constants its controller gets and its integration rate.
pub struct BuiltPlant {
    /// The plant.
    pub plant: Box<dyn Plant>,
    /// Airframe constants for the controller (`[vehicle]` with the '+' rotors of eq. (2) on the
    /// paper plant, from the URDF and the mixer on the rigid and the fast plant).
    pub info: AirframeInfo,
    /// Ticks per second of `Plant::step` (the control rate on the paper plant).
    pub physics_hz: f64,
}

impl std::fmt::Debug for BuiltPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BuiltPlant")
            .field("plant", &self.plant.name())
            .field("info", &self.info)
            .field("physics_hz", &self.physics_hz)
            .finish()
    }
}

/// Loads the scenario's airframe (rigid and fast plants) and checks its rotor faults against
/// its rotor count.
/// Airframes read once and reused by [`build_plant_cached`], for a stepper that rebuilds the
/// same scenario's plant at every episode (a training environment resets thousands of times:
/// parsing the URDF was most of a reset). Keyed by the scenario's `airframe` path as given; a
/// file is read once, so an edit made while the cache lives is not seen.
#[derive(Debug, Default)]
pub struct AirframeCache {
    loaded: Vec<(std::path::PathBuf, crate::airframe::Airframe)>,
}

impl AirframeCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// The airframe at `path`, read on first use.
    fn get(&mut self, path: &std::path::Path) -> Result<&crate::airframe::Airframe, SimError> {
        let i = match self.loaded.iter().position(|(p, _)| p == path) {
            Some(i) => i,
            None => {
                self.loaded.push((path.to_path_buf(), crate::airframe::load(path)?));
                self.loaded.len() - 1
            }
        };
        Ok(&self.loaded[i].1)
    }
}

fn load_airframe<'c>(
    scenario: &Scenario,
    cache: &'c mut AirframeCache,
) -> Result<(std::path::PathBuf, &'c crate::airframe::Airframe), SimError> {
    let path = scenario.airframe.clone().unwrap_or_default();
    let af = cache.get(&path)?;
    scenario
        .faults
        .validate(Some(af.rotors.len()))
        .map_err(|crate::check::Invalid { key, reason }| {
            SimError::Scenario(crate::ScenarioError::Key {
                path: scenario.source.clone(),
                key,
                reason,
            })
        })?;
    Ok((path, af))
}

/// Builds the plant a scenario asks for (loading its airframe for the rigid and fast plants).
pub fn build_plant(scenario: &Scenario) -> Result<BuiltPlant, SimError> {
    build_plant_cached(scenario, &mut AirframeCache::new())
}

/// [`build_plant`], the airframe taken from `cache` (read into it on first use).
pub fn build_plant_cached(scenario: &Scenario, cache: &mut AirframeCache) -> Result<BuiltPlant, SimError> {
    if !scenario.vehicles.is_empty() {
        // One plant would silently fly the top-level sections and ignore every vehicle.
        return Err(SimError::Scenario(crate::ScenarioError::Key {
            path: scenario.source.clone(),
            key: "vehicles".into(),
            reason: format!(
                "this scenario has {} vehicles; this command flies one vehicle (fly several with `quadsim run`, or `quadsim::fleet_run` / `runner::build_fleet` from code)",
                scenario.vehicles.len()
            ),
        }));
    }
    match scenario.plant.kind {
        PlantKind::Paper => Ok(BuiltPlant {
            plant: Box::new(PaperPlant::new(
                &scenario.mismatch.flown_vehicle(&scenario.vehicle),
                &scenario.initial,
            )),
            info: scenario.vehicle.clone().with_plus_rotors(),
            physics_hz: scenario.rates.control_hz,
        }),
        PlantKind::Fast => {
            let (path, nominal) = load_airframe(scenario, cache)?;
            let af = scenario.mismatch.flown(nominal);
            let physics_hz = scenario.rates.rigid_physics_hz();
            let mut plant = FastPlant::new(
                &af,
                &scenario.plant.rigid,
                &scenario.initial,
                scenario.vehicle.gravity_m_s2,
                1.0 / physics_hz,
            )
            .map_err(|source| SimError::FastPlant {
                path: path.clone(),
                source,
            })?;
            let info =
                finish_rotor_plant(scenario, nominal, plant.force_model_mut()).map_err(|e| SimError::FastPlant {
                    path: path.clone(),
                    source: e.into(),
                })?;
            Ok(BuiltPlant {
                plant: Box::new(plant),
                info,
                physics_hz,
            })
        }
        PlantKind::Rigid => {
            let (path, nominal) = load_airframe(scenario, cache)?;
            let af = scenario.mismatch.flown(nominal);
            let physics_hz = scenario.rates.rigid_physics_hz();
            let mut plant = RigidPlant::new(
                &af,
                &scenario.plant.rigid,
                &scenario.world,
                &scenario.initial,
                scenario.vehicle.gravity_m_s2,
                1.0 / physics_hz,
            )
            .map_err(|e| plant_error(scenario, &path, e))?;
            let info = finish_rotor_plant(scenario, nominal, plant.force_model_mut())
                .map_err(|e| plant_error(scenario, &path, e.into()))?;
            Ok(BuiltPlant {
                plant: Box::new(plant),
                info,
                physics_hz,
            })
        }
    }
}

/// What the fast and rigid plants share once built: the rotors started at the hover speed
/// when the scenario asks, a `[mismatch]`'s wrench allocation with the nominal airframe, and
/// the constants the controller is told (the nominal airframe's under a mismatch).
fn finish_rotor_plant(
    scenario: &Scenario,
    nominal: &crate::airframe::Airframe,
    model: &mut crate::plant::force_model::ForceModel,
) -> Result<quadsim_controllers::AirframeInfo, crate::plant::force_model::ForceModelError> {
    let g = scenario.vehicle.gravity_m_s2;
    if scenario.plant.rigid.start_at_hover_speed {
        model.start_at_hover_speed(g);
    }
    if scenario.mismatch.is_nominal() {
        return Ok(model.info().clone());
    }
    model.allocate_as(nominal)?;
    Ok(
        crate::plant::force_model::ForceModel::new(nominal, &scenario.plant.rigid, g)?
            .info()
            .clone(),
    )
}

/// The error of building the rigid plant, blamed on the right file: an obstacle on the scenario
/// (with its dotted key), anything else on the airframe.
fn plant_error(
    scenario: &crate::scenario::Scenario,
    airframe: &std::path::Path,
    e: crate::plant::RigidPlantError,
) -> SimError {
    match e {
        crate::plant::RigidPlantError::Obstacle { key, reason } => SimError::Scenario(crate::ScenarioError::Key {
            path: scenario.source.clone(),
            key,
            reason,
        }),
        source => SimError::Plant {
            path: airframe.to_path_buf(),
            source,
        },
    }
}

/// Runs `scenario` with `controller` on the scenario's plant (see [`run_on`]).
pub fn run(scenario: &Scenario, controller: &mut dyn Controller, opts: RunOptions<'_>) -> Result<RunReport, SimError> {
    run_on(scenario, build_plant(scenario)?, controller, opts, &mut [])
}

/// Runs `scenario` with `controller` on an already built plant, writing the log to the CSV
/// file and recording of `opts` and to `sinks`. A failing controller (an error, a panic, a
/// non-finite or malformed command) ends the run with status `error` and the log so far is
/// kept; only I/O failures are errors.
pub fn run_on(
    scenario: &Scenario,
    built: BuiltPlant,
    controller: &mut dyn Controller,
    opts: RunOptions<'_>,
    sinks: &mut [&mut dyn RowSink],
) -> Result<RunReport, SimError> {
    run_on_with(scenario, built, controller, opts, sinks, None)
}

/// [`run_on`] with the vehicle's onboard `cameras` (see [`CameraSource`]): rendered at each
/// control instant and shown to the controller.
pub fn run_on_with<'s>(
    scenario: &'s Scenario,
    built: BuiltPlant,
    controller: &mut dyn Controller,
    opts: RunOptions<'_>,
    sinks: &mut [&mut dyn RowSink],
    cameras: Option<Box<dyn CameraSource + 's>>,
) -> Result<RunReport, SimError> {
    let names = controller.telemetry_names();
    let mut sim = Simulation::new(scenario, built, names)?;
    if let Some(c) = cameras {
        sim.attach_cameras(c);
    }
    let mut csv = match opts.csv {
        Some(p) => Some(CsvLog::create(p, sim.columns())?),
        None => None,
    };
    let mut recording = Recording::new(sim.columns().to_vec());
    let mut all: Vec<&mut dyn RowSink> = Vec::with_capacity(sinks.len() + 3);
    if let Some(c) = csv.as_mut() {
        all.push(c);
    }
    if opts.record {
        all.push(&mut recording);
    }
    for s in sinks.iter_mut() {
        all.push(&mut **s);
    }
    let start = Instant::now();
    let mut telemetry = vec![0.0; sim.telemetry_len()];
    loop {
        if opts.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            sim.end(Status::Interrupted, format!("interrupted at t = {:.3} s", sim.time_s()));
        }
        let Some(input) = sim.observe() else { break };
        let step = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let cmd = controller.update(&input)?;
            controller.write_telemetry(&mut telemetry);
            Ok::<_, quadsim_controllers::ControllerError>((cmd, controller.attitude_reference()))
        }));
        match step {
            Ok(Ok((cmd, attitude))) => sim.apply(cmd, attitude, &telemetry, &mut all)?,
            Ok(Err(e)) => sim.end(Status::Error, e.to_string()),
            Err(p) => sim.end(
                Status::Error,
                format!("controller `{}` panicked: {}", controller.name(), panic_message(&p)),
            ),
        }
    }
    let outcome = sim.finish(&mut all)?;
    drop(all);
    Ok(RunReport {
        status: outcome.status,
        reason: outcome.reason,
        scenario: scenario.name.clone(),
        controller: controller.name().to_string(),
        plant: outcome.plant,
        simulated_s: outcome.simulated_s,
        wall_s: start.elapsed().as_secs_f64(),
        steps: outcome.steps,
        recording,
        metrics: outcome.metrics,
        contacts: outcome.contacts,
    })
}

/// The message of a caught panic.
pub fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string())
}
