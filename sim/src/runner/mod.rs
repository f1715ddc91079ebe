//! The simulation loop: sensors -> controller -> plant, one control step at a time, with a row
//! of the log per step. Time is counted in integer steps (t = k / rate), never accumulated.

use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

use quadsim_controllers::{AirframeInfo, Command, ControlInput, Controller, Measurement, Reference};
use serde::{Deserialize, Serialize};

mod measure;
mod row;

pub use measure::Measurer;
pub use row::{ControlSample, Extras, RowInput, RowLayout};

use crate::error::SimError;
use crate::faults::{CHANNELS, RotorCondition};
use crate::log::{CsvLog, Recording};
use crate::metrics::{Metrics, MetricsAccumulator};
use crate::plant::{Contact, PaperPlant, Plant, PlantInput, RigidPlant, VehicleState};
use crate::scenario::{PlantKind, Scenario};
use crate::wind::Wind;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Ran to the end.
    Completed,
    /// The vehicle crashed (reserved for the rigid-body world).
    Crashed,
    /// The controller failed or produced a non-finite command, or the state diverged.
    Error,
}

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// Nothing.
    Quiet,
    /// A bar on a terminal, plain lines every 10 % otherwise.
    Auto,
}

/// Receives the log as it is written (e.g. a renderer in another thread).
pub trait RowSink: Sync {
    /// The column names, once, before the first row.
    fn columns(&self, _columns: &[String]) {}
    /// One logged row.
    fn row(&self, row: &[f64]);
}

/// Options of one run.
#[derive(Clone, Copy)]
pub struct RunOptions<'a> {
    /// Write the log here as the run goes.
    pub csv: Option<&'a Path>,
    /// Progress display.
    pub progress: Progress,
    /// Keep every row in memory (`RunReport::recording`), for plots and tests. Metrics are
    /// computed on the fly either way.
    pub record: bool,
    /// Also hand every logged row to this sink.
    pub sink: Option<&'a dyn RowSink>,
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

/// Builds the controller a scenario names (`controller.kind`) for the airframe constants of
/// its plant; errors name the scenario file.
pub fn build_controller(scenario: &Scenario, path: &Path) -> Result<Box<dyn Controller>, SimError> {
    quadsim_controllers::registry::build(&scenario.controller, &scenario.vehicle).map_err(|source| {
        SimError::Controller {
            path: path.to_path_buf(),
            source,
        }
    })
}

/// A plant ready to fly, with the constants its controller gets and its integration rate.
pub struct BuiltPlant {
    /// The plant.
    pub plant: Box<dyn Plant>,
    /// Airframe constants for the controller (`[vehicle]` on the paper plant, from the URDF
    /// on the rigid plant).
    pub info: AirframeInfo,
    /// Ticks per second of `Plant::step` (the control rate on the paper plant).
    pub physics_hz: f64,
}

/// Builds the plant a scenario asks for (loading its airframe for the rigid plant).
pub fn build_plant(scenario: &Scenario) -> Result<BuiltPlant, SimError> {
    match scenario.plant.kind {
        PlantKind::Paper => Ok(BuiltPlant {
            plant: Box::new(PaperPlant::new(&scenario.vehicle, &scenario.initial)),
            info: scenario.vehicle.clone().with_plus_rotors(),
            physics_hz: scenario.rates.control_hz,
        }),
        PlantKind::Rigid => {
            let path = scenario.airframe.clone().unwrap_or_default();
            let af = crate::airframe::load(&path)?;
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
            let physics_hz = scenario.rates.physics_hz;
            let mut plant = RigidPlant::new(
                &af,
                &scenario.plant.rigid,
                &scenario.world,
                &scenario.initial,
                scenario.vehicle.gravity_m_s2,
                1.0 / physics_hz,
            )
            .map_err(|e| crate::error::plant_error(scenario, &path, e))?;
            if scenario.plant.rigid.start_at_hover_speed {
                let mut w = vec![0.0; af.rotors.len()];
                plant
                    .mixer()
                    .mix([af.mass_kg * scenario.vehicle.gravity_m_s2, 0.0, 0.0, 0.0], &mut w);
                plant.set_rotor_speeds(&w);
            }
            let info = plant.controller_info().clone();
            Ok(BuiltPlant {
                plant: Box::new(plant),
                info,
                physics_hz,
            })
        }
    }
}

struct Ticker {
    bar: Option<indicatif::ProgressBar>,
    lines: bool,
    total: u64,
    next_line: u64,
}

impl Ticker {
    fn new(progress: Progress, total: u64, label: &str) -> Self {
        let on = progress == Progress::Auto;
        let terminal = std::io::stderr().is_terminal();
        let bar = (on && terminal).then(|| {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% {elapsed_precise}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b.set_message(label.to_string());
            b
        });
        if on && !terminal {
            eprintln!("{label}: started ({total} steps)");
        }
        Self {
            bar,
            lines: on && !terminal,
            total,
            next_line: total / 10,
        }
    }

    fn tick(&mut self, k: u64, label: &str) {
        if let Some(b) = &self.bar {
            if k.is_multiple_of(256) {
                b.set_position(k);
            }
        } else if self.lines && k >= self.next_line && self.total > 0 {
            eprintln!("{label}: {}%", 100 * k / self.total);
            self.next_line += self.total / 10;
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// Runs `f` on every job, one thread each, and returns the results in job order (the first
/// error wins; a panicking job is an error naming `out`).
pub fn in_threads<J: Sync, T: Send>(
    jobs: &[J],
    out: &Path,
    f: impl Fn(&J) -> Result<T, SimError> + Sync,
) -> Result<Vec<T>, SimError> {
    let f = &f;
    std::thread::scope(|s| {
        let handles: Vec<_> = jobs.iter().map(|j| s.spawn(move || f(j))).collect();
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(SimError::Output {
                        path: out.to_path_buf(),
                        source: std::io::Error::other("a simulation thread panicked"),
                    })
                })
            })
            .collect()
    })
}

/// The message of a caught panic.
fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string())
}

/// Why the vehicle counts as crashed at `t_s` (tilt or world bounds), if it does.
fn crash_reason(state: &VehicleState, world: &crate::world::WorldConfig, t_s: f64) -> Option<String> {
    let [_, x, y, _] = state.quaternion;
    // Body z in world: its z component is 1 - 2 (x^2 + y^2).
    let tilt_deg = (1.0 - 2.0 * (x * x + y * y)).clamp(-1.0, 1.0).acos().to_degrees();
    if tilt_deg > world.crash.max_tilt_deg {
        return Some(format!(
            "tilted {tilt_deg:.1} deg (limit {} deg) at t = {t_s:.3} s",
            world.crash.max_tilt_deg
        ));
    }
    let p = state.position_m;
    let outside = (0..3).any(|k| p[k] < world.bounds_min_m[k] || p[k] > world.bounds_max_m[k]);
    outside.then(|| format!("left the world bounds at {p:?} m at t = {t_s:.3} s"))
}

/// Runs `scenario` with `controller` on the scenario's plant (see [`run_on`]).
pub fn run(scenario: &Scenario, controller: &mut dyn Controller, opts: RunOptions<'_>) -> Result<RunReport, SimError> {
    run_on(scenario, build_plant(scenario)?, controller, opts)
}

/// Runs `scenario` with `controller` on an already built plant. The plant steps at its physics
/// rate; the controller runs at the first physics tick at or after each control instant k /
/// control_hz and its command is held in between. A failing controller ends the run with
/// status `error` (the log so far is kept); I/O failures are errors.
pub fn run_on(
    scenario: &Scenario,
    built: BuiltPlant,
    controller: &mut dyn Controller,
    opts: RunOptions<'_>,
) -> Result<RunReport, SimError> {
    let BuiltPlant {
        mut plant,
        info,
        physics_hz,
    } = built;
    let rotors = plant.rotor_count();
    let layout = RowLayout::new(
        rotors,
        scenario.faults.sensor.iter().map(|f| f.channel),
        Extras {
            wind: !scenario.wind.layers.is_empty(),
            rotor_health: !scenario.faults.rotor.is_empty(),
        },
    );
    let n_base = layout.columns().len();
    let mut columns = layout.columns().to_vec();
    columns.extend(controller.telemetry_names());
    let mut recording = Recording::new(columns);
    let mut csv = match opts.csv {
        Some(p) => Some(CsvLog::create(p, recording.columns())?),
        None => None,
    };
    let control_hz = scenario.rates.control_hz;
    let dt_control = 1.0 / control_hz;
    let dt_physics = 1.0 / physics_hz;
    let ticks = (scenario.duration * physics_hz).round() as u64;
    let label = format!("{} / {}", scenario.name, controller.name());
    let mut ticker = Ticker::new(opts.progress, ticks, &label);
    let mut measurer = Measurer::new(
        &scenario.sensors,
        scenario.seed,
        dt_control,
        &scenario.faults.sensor,
        scenario.plant.kind == PlantKind::Paper,
    );
    let mut wind = Wind::new(&scenario.wind, scenario.seed, dt_physics);
    let mut row = vec![0.0; recording.columns().len()];
    let log_rate = if scenario.log.every_tick {
        physics_hz
    } else {
        control_hz
    };
    if opts.record {
        recording.reserve((scenario.duration * log_rate).round() as usize + 1);
    }
    let mut metrics = MetricsAccumulator::new(recording.columns(), scenario);
    if let Some(sink) = opts.sink {
        sink.columns(recording.columns());
    }
    let mut references = scenario.reference.schedule();
    let mut rotor_conditions =
        vec![RotorCondition::default(); if scenario.faults.rotor.is_empty() { 0 } else { rotors }];
    let mut state = plant.state();
    let mut held = Command::Wrench([0.0; 4]);
    let mut sample = ControlSample {
        meas: Measurement::default(),
        reference: Reference::default(),
        attitude: [0.0; 3],
        command: [0.0; 4],
        sensor_faults: [0.0; CHANNELS],
    };
    let (mut status, mut reason) = (Status::Completed, None);
    let start = Instant::now();
    let (mut n, mut k) = (0u64, 0u64);
    let mut contacts = Vec::new();
    // Sum of the applied wrench over the ticks since the last control step.
    let (mut applied_sum, mut applied_ticks) = ([0.0f64; 4], 0u32);
    while n < ticks {
        let t = n as f64 / physics_hz;
        let control_now = n as f64 * control_hz >= k as f64 * physics_hz;
        if control_now {
            let (meas, sensor_faults) = measurer.measure(t, &state);
            let reference = references.advance(t);
            let input = ControlInput {
                time_s: t,
                step: k,
                dt_s: dt_control,
                measurement: &meas,
                reference: &reference,
                airframe: &info,
                applied_wrench: (applied_ticks > 0).then(|| applied_sum.map(|v| v / applied_ticks as f64)),
            };
            (applied_sum, applied_ticks) = ([0.0; 4], 0);
            let update = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| controller.update(&input)));
            let update = update.unwrap_or_else(|p| {
                Err(quadsim_controllers::ControllerError::Failed {
                    name: controller.name().to_string(),
                    reason: format!("panicked: {}", panic_message(&p)),
                })
            });
            match update {
                Ok(cmd) if !cmd.is_finite() => {
                    (status, reason) = (
                        Status::Error,
                        Some(format!(
                            "controller returned a non-finite command at t = {t} s: {cmd:?}"
                        )),
                    );
                    break;
                }
                Ok(cmd) => held = cmd,
                Err(e) => {
                    (status, reason) = (Status::Error, Some(e.to_string()));
                    break;
                }
            }
            sample = ControlSample {
                meas,
                reference,
                attitude: controller.attitude_reference().unwrap_or([0.0, 0.0, reference.yaw_rad]),
                command: match &held {
                    Command::Wrench(u) => *u,
                    Command::RotorSpeeds(_) => [f64::NAN; 4],
                },
                sensor_faults,
            };
            k += 1;
        }
        let actuator_fault = scenario.faults.actuator_at(t);
        if !rotor_conditions.is_empty() {
            scenario.faults.rotors_at(t, &mut rotor_conditions);
        }
        let wind_m_s = if wind.is_calm() { [0.0; 3] } else { wind.step(t) };
        let input = PlantInput {
            command: &held,
            actuator_fault,
            disturbance_rad_s2: scenario.disturbance.at(t),
            wind_m_s,
            rotors: &rotor_conditions,
        };
        if let Err(p) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| plant.step(&input, dt_physics))) {
            (status, reason) = (
                Status::Error,
                Some(format!(
                    "the {} plant failed at t = {t} s: {}",
                    plant.name(),
                    panic_message(&p)
                )),
            );
            break;
        }
        for (s, a) in applied_sum.iter_mut().zip(plant.applied().wrench) {
            *s += a;
        }
        applied_ticks += 1;
        let crash = &scenario.world.crash;
        let judge = crash.enabled && scenario.plant.kind == PlantKind::Rigid;
        for mut c in plant.new_contacts() {
            c.time_s = t + dt_physics;
            if judge && c.impact_speed_m_s > crash.max_impact_speed_m_s && reason.is_none() {
                (status, reason) = (
                    Status::Crashed,
                    Some(format!(
                        "impact with {} at {:.2} m/s (limit {} m/s) at t = {:.3} s",
                        c.other, c.impact_speed_m_s, crash.max_impact_speed_m_s, c.time_s
                    )),
                );
            }
            contacts.push(c);
        }
        if control_now || scenario.log.every_tick {
            layout.fill(
                &mut row,
                &RowInput {
                    t,
                    state: &state,
                    sample: &sample,
                    applied: plant.applied(),
                    wind_m_s,
                    rotors: &rotor_conditions,
                    actuator_fault,
                },
            );
            controller.write_telemetry(&mut row[n_base..]);
            metrics.push(&row);
            if let Some(sink) = opts.sink {
                sink.row(&row);
            }
            if opts.record {
                recording.push(&row);
            }
            if let Some(c) = csv.as_mut() {
                c.write_row(&row)?;
            }
        }
        n += 1;
        ticker.tick(n, &label);
        state = plant.state();
        if !state
            .position_m
            .iter()
            .chain(&state.velocity_m_s)
            .all(|v| v.is_finite())
        {
            (status, reason) = (Status::Error, Some(format!("the state diverged at t = {t} s")));
            break;
        }
        if judge && status == Status::Completed {
            reason = crash_reason(&state, &scenario.world, n as f64 / physics_hz);
            if reason.is_some() {
                status = Status::Crashed;
            }
        }
        if status == Status::Crashed {
            break;
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    ticker.finish();
    if let Some(c) = csv {
        c.finish()?;
    }
    Ok(RunReport {
        status,
        reason,
        scenario: scenario.name.clone(),
        controller: controller.name().to_string(),
        plant: plant.name().to_string(),
        simulated_s: n as f64 / physics_hz,
        wall_s,
        steps: k,
        recording,
        metrics: metrics.finish(),
        contacts,
    })
}
