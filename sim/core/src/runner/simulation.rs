//! A steppable simulation: observation out, command in, one control step at a time.
//!
//! ```
//! # use quadsim_core::runner::{Simulation, build_plant};
//! # use quadsim_core::controllers::Command;
//! # fn main() -> Result<(), quadsim_core::SimError> {
//! // The paper's plant with its defaults, for half a second.
//! let sc = quadsim_core::scenario::load_str("duration = 0.5\n", "hover.toml".as_ref(), &[])?;
//! let mut sim = Simulation::new(&sc, build_plant(&sc)?, Vec::new())?;
//! let mut recording = quadsim_core::log::Recording::default();
//! while let Some(input) = sim.observe() {
//!     let hover_n = input.airframe.weight_n();
//!     sim.apply(Command::Wrench([hover_n, 0.0, 0.0, 0.0]), None, &[], &mut [&mut recording])?;
//! }
//! let outcome = sim.finish(&mut [&mut recording])?;
//! println!("{:?} after {} control steps", outcome.status, outcome.steps);
//! # Ok(()) }
//! ```
//!
//! Time is counted in integer physics ticks; a control step is exactly
//! `physics_hz / control_hz` ticks (scenario validation rejects rates that are not an integer
//! multiple), so every controller sees the `dt_s` that really elapses.

use quadsim_controllers::{AirframeInfo, CameraFrame, Command, ControlInput, Measurement, Reference};

use super::cameras::{CameraSource, CameraView, PeerPose};
use super::judge;
use super::row::{ControlSample, Extras, RowInput, RowLayout};
use super::sink::RowSink;
use super::{BuiltPlant, Measurer, Status};
use crate::error::SimError;
use crate::faults::{CHANNELS, RotorCondition};
use crate::latency::{CommandDelay, MeasurementDelay};
use crate::metrics::{Metrics, MetricsAccumulator};
use crate::plant::{Contact, ObstaclePose, Plant, PlantInput, VehicleState};
use crate::scenario::ReferenceSchedule;
use crate::scenario::{LogMode, PlantKind, Scenario};
use crate::wind::Wind;

/// How a run ended, without its log.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// How it ended.
    pub status: Status,
    /// Why, when it did not complete.
    pub reason: Option<String>,
    /// Plant name.
    pub plant: String,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Control steps taken.
    pub steps: u64,
    /// Tracking and estimation metrics (over every control step, whatever the log keeps).
    pub metrics: Metrics,
    /// Contacts of the vehicle with other bodies, in time order.
    pub contacts: Vec<Contact>,
}

/// What the controller was shown at the current control instant.
struct Pending {
    t_s: f64,
    meas: Measurement,
    reference: Reference,
    sensor_faults: [f64; CHANNELS],
    applied_wrench: Option<[f64; 4]>,
}

/// One run of a scenario, stepped by the caller.
pub struct Simulation<'s> {
    sc: &'s Scenario,
    plant: Box<dyn Plant>,
    info: AirframeInfo,
    physics_hz: f64,
    dt_physics_s: f64,
    dt_control_s: f64,
    ticks_per_control: u64,
    total_ticks: u64,
    total_steps: u64,
    log_every_steps: Option<u64>,
    layout: RowLayout,
    columns: Vec<String>,
    telemetry: Vec<f64>,
    measurer: Measurer<'s>,
    wind: Wind,
    references: ReferenceSchedule,
    rotor_conditions: Vec<RotorCondition>,
    state: VehicleState,
    /// The dynamic obstacles' poses at the time of `state`.
    obstacle_poses: Vec<ObstaclePose>,
    held: Command,
    /// Which payloads the plant carries (bit i: payload i), and a buffer for them.
    carried_key: u64,
    carried: Vec<(f64, [f64; 3])>,
    /// The command delay line (`[latency]`).
    commands: CommandDelay<Command>,
    /// The measurement delay line: each reading with the sensor faults in it.
    readings: MeasurementDelay<(Measurement, [f64; CHANNELS])>,
    sample: ControlSample,
    pending: Option<Pending>,
    /// Physics ticks done.
    n: u64,
    /// Control steps done.
    k: u64,
    applied_sum: [f64; 4],
    applied_ticks: u32,
    contacts: Vec<Contact>,
    metrics: MetricsAccumulator,
    row: Vec<f64>,
    judge_crashes: bool,
    ended: Option<(Status, String)>,
    columns_sent: bool,
    /// The current control interval's first row goes to the log.
    interval_logged: bool,
    /// What the current physics tick began with (between `tick_begin` and `tick_end`).
    tick: Option<TickStart>,
    /// A force and torque from the rest of the world (downwash), added to the pushes.
    extra_push: Option<crate::push::PushNow>,
    /// The onboard cameras, their latest frames, and the error of a failed capture (returned
    /// by the next `apply`).
    cameras: Option<Box<dyn CameraSource + 's>>,
    frames: Vec<CameraFrame>,
    camera_error: Option<SimError>,
    /// The other vehicles of a fleet, for the cameras (set by the fleet before `observe`).
    peers: Vec<PeerPose>,
}

/// What a physics tick began with, for its row.
#[derive(Debug, Clone, Copy)]
struct TickStart {
    t: f64,
    actuator_fault: [f64; 4],
    wind_m_s: [f64; 3],
}

impl std::fmt::Debug for Simulation<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("scenario", &self.sc.name)
            .field("plant", &self.plant.name())
            .field("physics_hz", &self.physics_hz)
            .field("ticks_per_control", &self.ticks_per_control)
            .finish_non_exhaustive()
    }
}

impl<'s> Simulation<'s> {
    /// A run of `sc` on `built`, logging the controller telemetry `telemetry_names` after the
    /// simulator's own columns. The scenario is validated first (as `scenario::load` does).
    pub fn new(sc: &'s Scenario, built: BuiltPlant, telemetry_names: Vec<String>) -> Result<Self, SimError> {
        // A scenario built by hand (not through `scenario::load`) gets the same checks.
        crate::scenario::validate(sc).map_err(|crate::check::Invalid { key, reason }| crate::ScenarioError::Key {
            path: sc.source.clone(),
            key,
            reason,
        })?;
        let BuiltPlant {
            plant,
            info,
            physics_hz,
        } = built;
        let control_hz = sc.rates.control_hz;
        let ratio = physics_hz / control_hz;
        let ticks_per_control = ratio.round() as u64;
        if ticks_per_control == 0 || (ratio - ticks_per_control as f64).abs() > 1e-9 * ratio {
            return Err(crate::ScenarioError::Key {
                path: sc.source.clone(),
                key: "rates.physics_hz".into(),
                reason: format!("{physics_hz} Hz is not an integer multiple of the control rate {control_hz} Hz"),
            }
            .into());
        }
        let rotors = plant.rotor_count();
        let layout = RowLayout::new(
            rotors,
            sc.faults.sensor.iter().map(|f| f.channel),
            Extras {
                wind: !sc.wind.layers.is_empty(),
                rotor_health: !sc.faults.rotor.is_empty(),
            },
        )
        .with_obstacles(&crate::log::obstacle_columns::dynamic_obstacle_names(
            if sc.plant.kind == PlantKind::Rigid {
                &sc.world.obstacles
            } else {
                &[]
            },
        ))
        .with_battery(plant.battery().is_some())
        .with_downwash(sc.world.downwash.enabled);
        let mut columns = layout.columns().to_vec();
        check_telemetry_names(&columns, &telemetry_names).map_err(|reason| SimError::Controller {
            path: sc.source.clone(),
            source: quadsim_controllers::ControllerError::InvalidConfig {
                key: "telemetry".into(),
                reason,
            },
        })?;
        let n_telemetry = telemetry_names.len();
        columns.extend(telemetry_names);
        let dt_control_s = 1.0 / control_hz;
        let dt_physics_s = 1.0 / physics_hz;
        let total_steps = sc.control_steps();
        let log_every_steps = match sc.log.mode {
            LogMode::Full => Some(1),
            LogMode::Decimated => Some(((sc.log.every_s * control_hz).round() as u64).max(1)),
            LogMode::Summary => None,
        };
        let state = plant.state();
        let obstacle_poses = plant.obstacle_poses().to_vec();
        let metrics = MetricsAccumulator::new(&columns, sc);
        Ok(Self {
            sc,
            measurer: Measurer::new(
                &sc.sensors,
                sc.seed,
                dt_control_s,
                &sc.faults.sensor,
                sc.plant.kind == PlantKind::Paper,
            ),
            wind: Wind::new(&sc.wind, sc.wind.seed.unwrap_or(sc.seed), dt_physics_s),
            references: sc.reference.schedule(),
            rotor_conditions: vec![RotorCondition::default(); if sc.faults.rotor.is_empty() { 0 } else { rotors }],
            held: Command::Wrench([0.0; 4]),
            carried_key: 0,
            carried: Vec::new(),
            commands: CommandDelay::new(&sc.latency, || {
                crate::sensors::stream_rng(sc.seed, crate::sensors::stream::LATENCY_JITTER)
            }),
            readings: MeasurementDelay::new(sc.latency.measurement_steps),
            sample: ControlSample {
                meas: Measurement::default(),
                reference: Reference::default(),
                attitude: [0.0; 3],
                command: [0.0; 4],
                sensor_faults: [0.0; CHANNELS],
            },
            pending: None,
            n: 0,
            k: 0,
            applied_sum: [0.0; 4],
            applied_ticks: 0,
            contacts: Vec::new(),
            row: vec![0.0; columns.len()],
            telemetry: vec![0.0; n_telemetry],
            // The fast plant has no ground or obstacles to crash into (divergence still applies).
            judge_crashes: sc.world.crash.enabled && sc.plant.kind == PlantKind::Rigid,
            ended: None,
            columns_sent: false,
            interval_logged: false,
            tick: None,
            extra_push: None,
            cameras: None,
            frames: Vec::new(),
            camera_error: None,
            peers: Vec::new(),
            plant,
            info,
            physics_hz,
            dt_physics_s,
            dt_control_s,
            ticks_per_control,
            total_ticks: total_steps * ticks_per_control,
            total_steps,
            log_every_steps,
            layout,
            columns,
            state,
            obstacle_poses,
            metrics,
        })
    }

    /// Renders `cameras` at every control instant from now on and shows their frames to the
    /// controller ([`ControlInput::cameras`]); they are finished with the run.
    pub fn attach_cameras(&mut self, cameras: Box<dyn CameraSource + 's>) {
        self.frames = cameras.blank_frames();
        self.cameras = Some(cameras);
    }

    /// Whether onboard cameras are attached.
    pub(crate) fn has_cameras(&self) -> bool {
        self.cameras.is_some()
    }

    /// The other vehicles the cameras see at the next `observe` (a fleet sets them).
    pub(crate) fn peers_mut(&mut self) -> &mut Vec<PeerPose> {
        &mut self.peers
    }

    /// The latest frame of each onboard camera (empty without cameras).
    pub fn camera_frames(&self) -> &[CameraFrame] {
        &self.frames
    }

    /// The log's column names (the simulator's, then the controller telemetry).
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Number of controller telemetry columns (the length [`Simulation::apply`] expects).
    pub fn telemetry_len(&self) -> usize {
        self.telemetry.len()
    }

    /// The airframe constants the controller gets.
    pub fn airframe(&self) -> &AirframeInfo {
        &self.info
    }

    /// Control steps done and in all.
    pub fn steps(&self) -> (u64, u64) {
        (self.k, self.total_steps)
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        self.n as f64 / self.physics_hz
    }

    /// The true state now.
    pub fn state(&self) -> &VehicleState {
        &self.state
    }

    /// The plant's short name (`paper`, `rigid`, `fast`).
    pub fn plant_name(&self) -> &str {
        self.plant.name()
    }

    /// The scenario this run flies.
    pub fn scenario(&self) -> &Scenario {
        self.sc
    }

    /// Contacts of the vehicle with other bodies so far, in time order.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// The true faults at the current control instant, privileged (a controller never sees
    /// them): the effective error of each measured channel (in [`crate::faults::SensorChannel`]
    /// order, zero before the first [`Simulation::observe`] of the step; the error in the
    /// reading the controller is shown, so with `latency.measurement_steps` that of the delayed
    /// reading), the additive actuator
    /// faults on (tau_z m/s^2, U2, U3, U4 N m), and each rotor's condition (empty without rotor
    /// faults).
    pub fn true_faults(&self) -> ([f64; CHANNELS], [f64; 4], &[RotorCondition]) {
        let sensor = self.pending.as_ref().map_or([0.0; CHANNELS], |p| p.sensor_faults);
        (
            sensor,
            self.sc.faults.actuator_at(self.time_s()),
            &self.rotor_conditions,
        )
    }

    /// How and why the run ended early, once it has (crash, divergence, error, stop).
    pub fn ended_reason(&self) -> Option<(Status, &str)> {
        self.ended.as_ref().map(|(s, r)| (*s, r.as_str()))
    }

    /// True once the run has ended (its time is up, or it crashed, diverged or was stopped).
    pub fn is_finished(&self) -> bool {
        self.ended.is_some() || self.n >= self.total_ticks
    }

    /// Ends the run now with `status` (e.g. [`Status::Error`] when the controller failed, or
    /// [`Status::Interrupted`]); later calls keep the first reason.
    pub fn end(&mut self, status: Status, reason: impl Into<String>) {
        if self.ended.is_none() {
            self.ended = Some((status, reason.into()));
        }
    }

    /// Measures and returns what the controller sees at this control instant, or `None` once
    /// the run has ended. Calling it again before [`Simulation::apply`] shows the same input.
    pub fn observe(&mut self) -> Option<ControlInput<'_>> {
        if self.is_finished() {
            return None;
        }
        if self.pending.is_none() {
            let t_s = self.time_s();
            let taken = self.measurer.measure(t_s, &self.state);
            let (meas, sensor_faults) = self.readings.take(taken);
            let reference = self.references.advance(t_s);
            let n = self.applied_ticks;
            let applied_wrench = (n > 0).then(|| self.applied_sum.map(|v| v / n as f64));
            (self.applied_sum, self.applied_ticks) = ([0.0; 4], 0);
            self.capture(t_s);
            self.pending = Some(Pending {
                t_s,
                meas,
                reference,
                sensor_faults,
                applied_wrench,
            });
        }
        let p = self.pending.as_ref()?;
        Some(ControlInput {
            time_s: p.t_s,
            step: self.k,
            dt_s: self.dt_control_s,
            measurement: &p.meas,
            reference: &p.reference,
            airframe: &self.info,
            applied_wrench: p.applied_wrench,
            cameras: &self.frames,
        })
    }

    /// The cameras' frames at `t_s` (from the state now); a failure ends the run and is
    /// returned by the next `apply`.
    fn capture(&mut self, t_s: f64) {
        let Some(cameras) = self.cameras.as_mut() else {
            return;
        };
        let view = CameraView {
            time_s: t_s,
            state: &self.state,
            obstacles: &self.obstacle_poses,
            peers: &self.peers,
        };
        if let Err(e) = cameras.capture(&view, &mut self.frames) {
            self.end(Status::Error, format!("the onboard cameras failed at t = {t_s} s: {e}"));
            self.camera_error.get_or_insert(e);
        }
    }

    /// Applies the controller's answer to the last [`Simulation::observe`] and advances one
    /// control interval, handing the logged rows to `sinks`. `attitude` is the roll, pitch, yaw
    /// the inner loop tracked (rad; metrics use it as the attitude reference) and `telemetry`
    /// the controller's signals, one per telemetry column. A non-finite command, or a rotor-speed
    /// command of the wrong length, ends the run with status `error`. Only sink I/O fails here.
    pub fn apply(
        &mut self,
        command: Command,
        attitude: Option<[f64; 3]>,
        telemetry: &[f64],
        sinks: &mut [&mut dyn RowSink],
    ) -> Result<(), SimError> {
        if !self.accept(command, attitude, telemetry, sinks)? {
            return Ok(());
        }
        for j in 0..self.ticks_per_control {
            if self.tick_begin() {
                self.tick_end(j, sinks)?;
            }
            if self.ended.is_some() {
                break;
            }
        }
        self.interval_done(sinks);
        Ok(())
    }

    /// The first half of [`Simulation::apply`]: takes the command for the control interval
    /// that begins now. False when no interval follows (the run has ended, or ends now on a
    /// rejected command).
    pub(crate) fn accept(
        &mut self,
        command: Command,
        attitude: Option<[f64; 3]>,
        telemetry: &[f64],
        sinks: &mut [&mut dyn RowSink],
    ) -> Result<bool, SimError> {
        if let Some(e) = self.camera_error.take() {
            return Err(e);
        }
        self.send_columns(sinks)?;
        if self.is_finished() {
            return Ok(false);
        }
        let Some(p) = self.pending.take() else {
            self.end(
                Status::Error,
                "a command was applied without an observation (call observe first)",
            );
            return Ok(false);
        };
        let t = p.t_s;
        if let Some(reason) = self.reject(&command, telemetry, t) {
            self.end(Status::Error, reason);
            return Ok(false);
        }
        self.telemetry.copy_from_slice(telemetry);
        self.sample = ControlSample {
            meas: p.meas,
            reference: p.reference,
            attitude: attitude.unwrap_or([0.0, 0.0, p.reference.yaw_rad]),
            command: match &command {
                Command::Wrench(u) => *u,
                Command::RotorSpeeds(_) => [f64::NAN; 4],
            },
            sensor_faults: p.sensor_faults,
        };
        if let Some(arrived) = self.commands.send(self.k, command) {
            self.held = arrived;
        }
        self.interval_logged = self.log_every_steps.is_some_and(|e| self.k.is_multiple_of(e));
        self.k += 1;
        Ok(true)
    }

    /// Physics ticks per control interval.
    pub(crate) fn ticks_per_control(&self) -> u64 {
        self.ticks_per_control
    }

    /// The end of a control interval: progress to the sinks.
    pub(crate) fn interval_done(&mut self, sinks: &mut [&mut dyn RowSink]) {
        for s in sinks.iter_mut() {
            s.progress(self.k, self.total_steps);
        }
    }

    /// A force (world frame, N, at the centre of mass) and torque (body frame, N m) from the
    /// rest of the world for the coming ticks (a fleet's downwash), or none.
    pub(crate) fn set_extra_push(&mut self, push: Option<crate::push::PushNow>) {
        self.extra_push = push;
    }

    /// Why a command cannot be applied, if it cannot.
    fn reject(&self, command: &Command, telemetry: &[f64], t: f64) -> Option<String> {
        if !command.is_finite() {
            return Some(format!(
                "controller returned a non-finite command at t = {t} s: {command:?}"
            ));
        }
        if let Command::RotorSpeeds(w) = command
            && w.len() != self.plant.rotor_count()
        {
            return Some(format!(
                "controller returned {} rotor speeds at t = {t} s; the airframe has {} rotors",
                w.len(),
                self.plant.rotor_count()
            ));
        }
        (telemetry.len() != self.telemetry.len()).then(|| {
            format!(
                "controller wrote {} telemetry values for {} telemetry names at t = {t} s",
                telemetry.len(),
                self.telemetry.len()
            )
        })
    }

    fn send_columns(&mut self, sinks: &mut [&mut dyn RowSink]) -> Result<(), SimError> {
        if !self.columns_sent {
            self.columns_sent = true;
            for s in sinks.iter_mut() {
                s.columns(&self.columns)?;
            }
        }
        Ok(())
    }

    /// The first half of a physics tick: faults, payloads, wind and pushes now, and the plant
    /// stepped (a fleet member only applies its wrench: the fleet steps the world). False when
    /// the plant failed (the run has ended).
    pub(crate) fn tick_begin(&mut self) -> bool {
        let sc = self.sc;
        let t = self.time_s();
        let actuator_fault = sc.faults.actuator_at(t);
        if !self.rotor_conditions.is_empty() {
            sc.faults.rotors_at(t, &mut self.rotor_conditions);
        }
        if !sc.payloads.is_empty() {
            let key = crate::payload::carried(&sc.payloads, t, &mut self.carried);
            if key != self.carried_key {
                self.carried_key = key;
                self.plant.carry(&self.carried);
            }
        }
        let wind_m_s = if self.wind.is_calm() {
            [0.0; 3]
        } else {
            self.wind.step(t)
        };
        let mut push = crate::push::at(&sc.pushes, t, self.state.quaternion);
        if let Some(extra) = &self.extra_push {
            for k in 0..3 {
                push.force_world_n[k] += extra.force_world_n[k];
                push.torque_body_nm[k] += extra.torque_body_nm[k];
            }
        }
        let input = PlantInput {
            command: &self.held,
            actuator_fault,
            disturbance_rad_s2: sc.disturbance.at(t),
            wind_m_s,
            rotors: &self.rotor_conditions,
            push,
            battery_cells_lost: sc.faults.battery_cells_lost_at(t),
        };
        let plant = &mut self.plant;
        let dt = self.dt_physics_s;
        if let Err(p) = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| plant.step(&input, dt))) {
            let reason = format!(
                "the {} plant failed at t = {t} s: {}",
                self.plant.name(),
                super::panic_message(&p)
            );
            self.end(Status::Error, reason);
            return false;
        }
        self.tick = Some(TickStart {
            t,
            actuator_fault,
            wind_m_s,
        });
        true
    }

    /// The second half of physics tick `j` of the control interval (after the plant, or the
    /// fleet's world, stepped): contacts, the row (the first tick's feeds the metrics), the
    /// new state and the end criteria.
    pub(crate) fn tick_end(&mut self, j: u64, sinks: &mut [&mut dyn RowSink]) -> Result<(), SimError> {
        let Some(TickStart {
            t,
            actuator_fault,
            wind_m_s,
        }) = self.tick.take()
        else {
            return Ok(());
        };
        let control_row = j == 0;
        let every_tick = self.sc.log.every_tick && self.log_every_steps == Some(1);
        let log = (j == 0 && self.interval_logged) || (j > 0 && every_tick);
        let sc = self.sc;
        let dt = self.dt_physics_s;
        self.plant.sync();
        for (s, a) in self.applied_sum.iter_mut().zip(self.plant.applied().wrench) {
            *s += a;
        }
        self.applied_ticks += 1;
        let crash = &sc.world.crash;
        for mut c in self.plant.new_contacts() {
            c.time_s = t + dt;
            if self.judge_crashes && c.impact_speed_m_s > crash.max_impact_speed_m_s {
                self.end(
                    Status::Crashed,
                    format!(
                        "impact with {} at {:.2} m/s (limit {} m/s) at t = {:.3} s",
                        c.other, c.impact_speed_m_s, crash.max_impact_speed_m_s, c.time_s
                    ),
                );
            }
            self.contacts.push(c);
        }
        if control_row || log {
            self.layout.fill(
                &mut self.row,
                &RowInput {
                    t,
                    state: &self.state,
                    sample: &self.sample,
                    applied: self.plant.applied(),
                    wind_m_s,
                    rotors: &self.rotor_conditions,
                    actuator_fault,
                    obstacles: &self.obstacle_poses,
                    battery: self.plant.battery(),
                    downwash_n: self.extra_push.map_or([0.0; 3], |p| p.force_world_n),
                },
            );
            let n_base = self.layout.columns().len();
            self.row[n_base..].copy_from_slice(&self.telemetry);
            if control_row {
                self.metrics.push(&self.row);
            }
            if log {
                for s in sinks.iter_mut() {
                    s.row(&self.row)?;
                }
            }
        }
        self.n += 1;
        self.state = self.plant.state();
        self.obstacle_poses.clear();
        self.obstacle_poses.extend_from_slice(self.plant.obstacle_poses());
        let t_next = self.time_s();
        if let Some(reason) = judge::divergence(&self.state, sc.plant.kind == PlantKind::Paper, t_next) {
            self.end(Status::Diverged, reason);
        } else if self.judge_crashes
            && let Some(reason) = judge::crash_reason(&self.state, &sc.world, t_next)
        {
            self.end(Status::Crashed, reason);
        }
        Ok(())
    }

    /// Ends the run (if its time is not up: as it stands) and flushes the sinks.
    pub fn finish(mut self, sinks: &mut [&mut dyn RowSink]) -> Result<Outcome, SimError> {
        self.close(sinks)
    }

    /// [`Simulation::finish`] for a caller that keeps the simulation (a binding that owns it
    /// beside its scenario): ends the run as it stands and flushes the sinks; the simulation
    /// takes no further steps.
    pub fn close(&mut self, sinks: &mut [&mut dyn RowSink]) -> Result<Outcome, SimError> {
        self.send_columns(sinks)?;
        for s in sinks.iter_mut() {
            s.finish()?;
        }
        if let Some(mut cameras) = self.cameras.take() {
            cameras.finish()?;
        }
        if let Some(e) = self.camera_error.take() {
            return Err(e);
        }
        let (status, reason) = match self.ended.clone() {
            Some((s, r)) => (s, Some(r)),
            None if self.n >= self.total_ticks => (Status::Completed, None),
            None => (
                Status::Interrupted,
                Some(format!("stopped by the caller at t = {} s", self.time_s())),
            ),
        };
        self.end(status, reason.clone().unwrap_or_default());
        Ok(Outcome {
            status,
            reason,
            plant: self.plant.name().to_string(),
            simulated_s: self.time_s(),
            steps: self.k,
            metrics: self.metrics.finish(),
            contacts: self.contacts.clone(),
        })
    }
}

/// Telemetry names become CSV header cells beside the log's own columns: each must be
/// non-empty, at most 256 bytes, free of commas, quotes and control characters (a line break
/// would start a row), and clash with no column nor another name.
///
/// Names are compared by their CSV header cell (the name before its `[unit]`).
fn check_telemetry_names(columns: &[String], names: &[String]) -> Result<(), String> {
    use crate::log::base_name;
    let mut seen = std::collections::HashSet::new();
    for n in names {
        let why = if n.is_empty() {
            Some("is empty".to_string())
        } else if n.len() > 256 {
            Some(format!("is {} bytes long (at most 256)", n.len()))
        } else if n.chars().any(|c| c == ',' || c == '"' || c.is_control()) {
            Some("holds a comma, a quote or a control character (a CSV header cell cannot)".to_string())
        } else if columns.iter().any(|c| base_name(c) == base_name(n)) {
            Some("is already a column of the log".to_string())
        } else if !seen.insert(base_name(n)) {
            Some("is given twice".to_string())
        } else {
            None
        };
        if let Some(why) = why {
            return Err(format!("the controller's telemetry name {n:?} {why}"));
        }
    }
    Ok(())
}
