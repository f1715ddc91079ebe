//! The simulation loop: sensors -> controller -> plant, one control step at a time, with a row
//! of the log per step. Time is counted in integer steps (t = k / rate), never accumulated.

use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

use quadsim_controllers::{AirframeInfo, Command, ControlInput, Controller, Measurement, Reference};
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::log::{CsvLog, Recording};
use crate::metrics::{Metrics, MetricsAccumulator};
use crate::plant::{Applied, Contact, PaperPlant, Plant, PlantInput, RigidPlant, VehicleState};
use crate::scenario::{FaultValues, PlantKind, Scenario};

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

/// Options of one run.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions<'a> {
    /// Write the log here as the run goes.
    pub csv: Option<&'a Path>,
    /// Progress display.
    pub progress: Progress,
    /// Keep every row in memory (`RunReport::recording`), for plots and tests. Metrics are
    /// computed on the fly either way.
    pub record: bool,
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

/// Names of the fixed log columns (the controller's telemetry follows them).
pub fn base_columns(rotors: usize) -> Vec<String> {
    let mut c: Vec<String> = [
        "t[s]",
        "x[m]",
        "y[m]",
        "z[m]",
        "qw",
        "qx",
        "qy",
        "qz",
        "roll[rad]",
        "pitch[rad]",
        "yaw[rad]",
        "vx[m/s]",
        "vy[m/s]",
        "vz[m/s]",
        "p[rad/s]",
        "q[rad/s]",
        "r[rad/s]",
        "roll_rate[rad/s]",
        "pitch_rate[rad/s]",
        "yaw_rate[rad/s]",
        "meas_vz[m/s]",
        "meas_p[rad/s]",
        "meas_q[rad/s]",
        "meas_r[rad/s]",
        "ref_x[m]",
        "ref_y[m]",
        "ref_z[m]",
        "ref_roll[rad]",
        "ref_pitch[rad]",
        "ref_yaw[rad]",
        "cmd_U1[N]",
        "cmd_U2[N m]",
        "cmd_U3[N m]",
        "cmd_U4[N m]",
        "U1[N]",
        "U2[N m]",
        "U3[N m]",
        "U4[N m]",
        "fault_f_s_zdot[m/s]",
        "fault_f_s_p[rad/s]",
        "fault_f_s_q[rad/s]",
        "fault_f_s_r[rad/s]",
        "fault_u_a_z[m/s^2]",
        "fault_u_a_roll[N m]",
        "fault_u_a_pitch[N m]",
        "fault_u_a_yaw[N m]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    c.extend((1..=rotors).map(|i| format!("w{i}[rad/s]")));
    c
}

/// The sensors of the paper scenarios: perfect, plus additive faults on the rate outputs.
fn measure(state: &VehicleState, faults: &FaultValues, gyro_is_euler_rate: bool) -> Measurement {
    let mut m = Measurement {
        position_m: state.position_m,
        velocity_m_s: state.velocity_m_s,
        euler_rad: state.euler_rad,
        gyro_rad_s: if gyro_is_euler_rate {
            state.euler_rate_rad_s
        } else {
            state.body_rate_rad_s
        },
    };
    m.velocity_m_s[2] += faults.sensor[0];
    for j in 0..3 {
        m.gyro_rad_s[j] += faults.sensor[1 + j];
    }
    m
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
            info: scenario.vehicle.clone(),
            physics_hz: scenario.rates.control_hz,
        }),
        PlantKind::Rigid => {
            let path = scenario.airframe.clone().unwrap_or_default();
            let af = crate::airframe::load(&path)?;
            let physics_hz = scenario.rates.physics_hz;
            let mut plant = RigidPlant::new(
                &af,
                &scenario.plant.rigid,
                &scenario.initial,
                scenario.vehicle.gravity_m_s2,
                1.0 / physics_hz,
            )
            .map_err(|e| SimError::Plant {
                path: path.clone(),
                reason: e.to_string(),
            })?;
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

/// Runs `scenario` with `controller` on the scenario's plant (see [`run_on`]).
pub fn run(scenario: &Scenario, controller: &mut dyn Controller, opts: RunOptions<'_>) -> Result<RunReport, SimError> {
    run_on(scenario, build_plant(scenario)?, controller, opts)
}

/// The values of one log row that change only at control instants.
struct ControlSample {
    meas: Measurement,
    reference: Reference,
    attitude: [f64; 3],
    command: [f64; 4],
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
    let telemetry = controller.telemetry_names();
    let mut columns = base_columns(rotors);
    let n_base = columns.len();
    columns.extend(telemetry.iter().cloned());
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
    let gyro_is_euler_rate = scenario.plant.kind == PlantKind::Paper;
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
    let mut references = scenario.reference.schedule();
    let mut state = plant.state();
    let mut held = Command::Wrench([0.0; 4]);
    let mut sample = ControlSample {
        meas: Measurement::default(),
        reference: Reference::default(),
        attitude: [0.0; 3],
        command: [0.0; 4],
    };
    let (mut status, mut reason) = (Status::Completed, None);
    let start = Instant::now();
    let (mut n, mut k) = (0u64, 0u64);
    let mut contacts = Vec::new();
    // Sum of the applied wrench over the ticks since the last control step.
    let (mut applied_sum, mut applied_ticks) = ([0.0f64; 4], 0u32);
    while n < ticks {
        let t = n as f64 / physics_hz;
        let faults = scenario.faults.at(t);
        let control_now = n as f64 * control_hz >= k as f64 * physics_hz;
        if control_now {
            let meas = measure(&state, &faults, gyro_is_euler_rate);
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
            match controller.update(&input) {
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
            };
            k += 1;
        }
        let input = PlantInput {
            command: &held,
            actuator_fault: faults.actuator,
            disturbance_rad_s2: scenario.disturbance.at(t),
        };
        plant.step(&input, dt_physics);
        for mut c in plant.new_contacts() {
            c.time_s = t + dt_physics;
            contacts.push(c);
        }
        for (s, a) in applied_sum.iter_mut().zip(plant.applied().wrench) {
            *s += a;
        }
        applied_ticks += 1;
        if control_now || scenario.log.every_tick {
            fill_row(&mut row, t, &state, &sample, &faults, plant.applied());
            controller.write_telemetry(&mut row[n_base..]);
            metrics.push(&row);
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

/// Writes the fixed columns of one log row (see [`base_columns`]).
fn fill_row(row: &mut [f64], t: f64, state: &VehicleState, c: &ControlSample, faults: &FaultValues, applied: &Applied) {
    let head = [
        t,
        state.position_m[0],
        state.position_m[1],
        state.position_m[2],
        state.quaternion[0],
        state.quaternion[1],
        state.quaternion[2],
        state.quaternion[3],
        state.euler_rad[0],
        state.euler_rad[1],
        state.euler_rad[2],
        state.velocity_m_s[0],
        state.velocity_m_s[1],
        state.velocity_m_s[2],
        state.body_rate_rad_s[0],
        state.body_rate_rad_s[1],
        state.body_rate_rad_s[2],
        state.euler_rate_rad_s[0],
        state.euler_rate_rad_s[1],
        state.euler_rate_rad_s[2],
        c.meas.velocity_m_s[2],
        c.meas.gyro_rad_s[0],
        c.meas.gyro_rad_s[1],
        c.meas.gyro_rad_s[2],
        c.reference.position_m[0],
        c.reference.position_m[1],
        c.reference.position_m[2],
        c.attitude[0],
        c.attitude[1],
        c.reference.yaw_rad,
    ];
    row[..head.len()].copy_from_slice(&head);
    let mut i = head.len();
    for v in c
        .command
        .iter()
        .chain(&applied.wrench)
        .chain(&faults.sensor)
        .chain(&faults.actuator)
    {
        row[i] = *v;
        i += 1;
    }
    row[i..i + applied.rotor_speeds_rad_s.len()].copy_from_slice(&applied.rotor_speeds_rad_s);
}
