//! Several vehicles in one rigid-body world, on one clock.
//!
//! Each vehicle is a [`Simulation`] of its view (the one-vehicle scenario it flies, see
//! [`Scenario::vehicle_views`]) on a [`FleetMember`] of one shared [`RigidWorld`]. Per control
//! interval every live vehicle takes its controller's command; per physics tick each applies
//! its wrench, the world steps once, then each reads its state, contacts and row. A vehicle
//! that ends (crash, divergence, error) stops logging; a crashed one's motors are cut and it
//! falls (it can still hit the others), a diverged one leaves the world. The run ends when
//! every vehicle has.

use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

use quadsim_controllers::{AirframeInfo, Command, ControlInput, Controller};

use super::{AirframeCache, RowSink, RunOptions, RunReport, Simulation, Status, panic_message};
use crate::error::SimError;
use crate::log::{CsvLog, Recording};
use crate::plant::downwash::{Disk, Downwash, VehicleParams, VehicleWake, Wrench};
use crate::plant::force_model::RotorDiskBody;
use crate::plant::{FleetMember, RigidWorld, VehicleSpec};
use crate::scenario::Scenario;

/// A fleet's world, built, with what each vehicle's controller is told.
pub struct BuiltFleet {
    /// The world of every vehicle.
    pub world: RigidWorld,
    /// Airframe constants of each vehicle's controller, in the views' order.
    pub infos: Vec<AirframeInfo>,
    /// Physics ticks per second.
    pub physics_hz: f64,
    /// The wakes between vehicles (`[world.downwash]` enabled), with each vehicle's model
    /// parameters.
    pub downwash: Option<(Downwash, Vec<VehicleParams>)>,
}

impl std::fmt::Debug for BuiltFleet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BuiltFleet")
            .field("vehicles", &self.infos.len())
            .field("physics_hz", &self.physics_hz)
            .finish()
    }
}

/// Builds the world of a scenario's `views` (one per `[[vehicles]]` entry): every airframe
/// loaded (from `cache`), each vehicle's force model finished as a one-vehicle plant's is, and
/// no two vehicles starting with their collision boxes (unrotated) overlapping.
pub fn build_fleet(sc: &Scenario, views: &[Scenario], cache: &mut AirframeCache) -> Result<BuiltFleet, SimError> {
    let mut flown = Vec::with_capacity(views.len());
    for (i, view) in views.iter().enumerate() {
        let (path, nominal) = super::load_airframe(view, cache).map_err(|e| in_vehicle(i, e))?;
        flown.push((path, view.mismatch.flown(nominal).into_owned()));
    }
    let mut boxes = Vec::with_capacity(views.len());
    for (i, (path, af)) in flown.iter().enumerate() {
        let half = crate::plant::force_model::body_half_extents_m(af).map_err(|reason| {
            in_vehicle(
                i,
                SimError::Plant {
                    path: path.clone(),
                    source: crate::plant::RigidPlantError::Shape(reason),
                },
            )
        })?;
        boxes.push(half);
    }
    for (i, a) in views.iter().enumerate() {
        for (j, b) in views.iter().enumerate().take(i) {
            let (pa, pb) = (a.initial.position_m, b.initial.position_m);
            let overlap = (0..3).all(|k| (pa[k] - pb[k]).abs() < boxes[i][k] + boxes[j][k]);
            if overlap {
                return Err(SimError::Scenario(crate::ScenarioError::Key {
                    path: sc.source.clone(),
                    key: format!("vehicles[{i}].initial.position_m"),
                    reason: format!(
                        "{pa:?} m puts its collision box into that of vehicle {:?} at {pb:?} m (half extents {:?} and {:?} m)",
                        sc.vehicles[j].name, boxes[i], boxes[j]
                    ),
                }));
            }
        }
    }
    let specs: Vec<VehicleSpec<'_>> = views
        .iter()
        .zip(&sc.vehicles)
        .zip(&flown)
        .map(|((view, v), (_, af))| VehicleSpec {
            name: &v.name,
            airframe: af,
            plant: &view.plant.rigid,
            initial: &view.initial,
        })
        .collect();
    let physics_hz = sc.rates.rigid_physics_hz();
    let mut world = RigidWorld::new(
        &specs,
        &sc.plant.rigid,
        &sc.world,
        sc.vehicle.gravity_m_s2,
        1.0 / physics_hz,
    )
    .map_err(|e| super::plant_error(sc, &flown[0].0, e))?;
    let mut infos = Vec::with_capacity(views.len());
    for (i, view) in views.iter().enumerate() {
        let (path, nominal) = super::load_airframe(view, cache).map_err(|e| in_vehicle(i, e))?;
        let info = super::finish_rotor_plant(view, nominal, world.force_model_mut(i))
            .map_err(|e| in_vehicle(i, super::plant_error(view, &path, e.into())))?;
        infos.push(info);
    }
    let downwash = if sc.world.downwash.enabled {
        let params: Vec<VehicleParams> = flown
            .iter()
            .enumerate()
            .map(|(i, (_, af))| VehicleParams::of(af, world.force_model(i)))
            .collect();
        let model = Downwash::new(&sc.world.downwash, sc.plant.rigid.air_density_kg_m3, &params).map_err(|e| {
            SimError::Scenario(crate::ScenarioError::Key {
                path: sc.source.clone(),
                key: "world.downwash".into(),
                reason: name_vehicles(&e.to_string(), sc),
            })
        })?;
        Some((model, params))
    } else {
        None
    };
    Ok(BuiltFleet {
        world,
        infos,
        physics_hz,
        downwash,
    })
}

/// `vehicle 2` in a message as `vehicle 2 ("tail")`.
fn name_vehicles(message: &str, sc: &Scenario) -> String {
    let mut m = message.to_string();
    for (i, v) in sc.vehicles.iter().enumerate().rev() {
        m = m.replace(&format!("vehicle {i} "), &format!("vehicle {i} ({:?}) ", v.name));
    }
    m
}

/// A view's scenario error, keyed under `vehicles[i]` (its sections are the vehicle's).
fn in_vehicle(i: usize, e: SimError) -> SimError {
    match e {
        SimError::Scenario(crate::ScenarioError::Key { path, key, reason }) => {
            SimError::Scenario(crate::ScenarioError::Key {
                path,
                key: format!("vehicles[{i}].{key}"),
                reason,
            })
        }
        other => other,
    }
}

/// Every vehicle of a world, stepped together.
pub struct Fleet<'s> {
    world: Arc<Mutex<RigidWorld>>,
    sims: Vec<Simulation<'s>>,
    /// Motors cut (or body removed) once the vehicle ended.
    retired: Vec<bool>,
    /// Took a command for the current interval.
    flying: Vec<bool>,
    /// Began the current tick (a buffer).
    began: Vec<bool>,
    downwash: Option<Wakes>,
}

/// The downwash model and its buffers.
struct Wakes {
    model: Downwash,
    params: Vec<VehicleParams>,
    body: Vec<RotorDiskBody>,
    disks: Vec<Vec<Disk>>,
    poses: Vec<([f64; 3], [f64; 4], [f64; 3])>,
    out: Vec<Wrench>,
}

impl Wakes {
    /// Each live vehicle's downwash force and torque from the world as it stands, into its
    /// run's pushes (a vehicle that ended makes no wake).
    fn apply(&mut self, world: &RigidWorld, sims: &mut [Simulation<'_>], retired: &[bool]) {
        let n = sims.len();
        self.poses.clear();
        for (i, retired) in retired.iter().enumerate().take(n) {
            world.force_model(i).rotor_disks_body(&mut self.body);
            if *retired {
                for d in &mut self.body {
                    d.thrust_n = 0.0;
                }
            }
            let (origin, q, com) = world.pose(i);
            crate::plant::downwash::disks_world(&self.body, origin, q, &mut self.disks[i]);
            self.poses.push((origin, q, com));
        }
        let wakes: Vec<VehicleWake<'_>> = (0..n)
            .map(|i| VehicleWake {
                com_m: self.poses[i].2,
                up: crate::plant::downwash::up_world(self.poses[i].1),
                disks: &self.disks[i],
                gym: self.params[i].gym(),
            })
            .collect();
        self.model.wrenches(&wakes, &mut self.out);
        for (i, sim) in sims.iter_mut().enumerate() {
            let [w, x, y, z] = self.poses[i].1;
            let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
            let torque_body = q.inverse() * nalgebra::Vector3::from(self.out[i].torque_nm);
            sim.set_extra_push(Some(crate::push::PushNow {
                force_world_n: self.out[i].force_n,
                torque_body_nm: torque_body.into(),
            }));
        }
    }
}

impl std::fmt::Debug for Fleet<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fleet")
            .field("vehicles", &self.sims.len())
            .finish_non_exhaustive()
    }
}

impl<'s> Fleet<'s> {
    /// The fleet of `views` on `built`, vehicle `i` logging the telemetry `telemetry[i]`.
    pub fn new(views: &'s [Scenario], built: BuiltFleet, telemetry: Vec<Vec<String>>) -> Result<Self, SimError> {
        let BuiltFleet {
            world,
            infos,
            physics_hz,
            downwash,
        } = built;
        let n = infos.len();
        let downwash = downwash.map(|(model, params)| Wakes {
            model,
            params,
            body: Vec::new(),
            disks: vec![Vec::new(); n],
            poses: Vec::with_capacity(n),
            out: Vec::with_capacity(n),
        });
        let world = Arc::new(Mutex::new(world));
        let mut sims = Vec::with_capacity(views.len());
        for ((i, view), (info, names)) in views.iter().enumerate().zip(infos.into_iter().zip(telemetry)) {
            let member = FleetMember::new(Arc::clone(&world), i);
            let plant = super::BuiltPlant {
                plant: Box::new(member),
                info,
                physics_hz,
            };
            sims.push(Simulation::new(view, plant, names)?);
        }
        let n = sims.len();
        Ok(Self {
            world,
            sims,
            retired: vec![false; n],
            flying: vec![false; n],
            began: vec![false; n],
            downwash,
        })
    }

    /// Number of vehicles.
    pub fn len(&self) -> usize {
        self.sims.len()
    }

    /// True without vehicles.
    pub fn is_empty(&self) -> bool {
        self.sims.is_empty()
    }

    /// Vehicle `i`'s run.
    pub fn vehicle(&self, i: usize) -> &Simulation<'s> {
        &self.sims[i]
    }

    /// True once every vehicle's run has ended.
    pub fn is_finished(&self) -> bool {
        self.sims.iter().all(Simulation::is_finished)
    }

    /// Renders `cameras` on vehicle `i` at every control instant and shows their frames to
    /// its controller (see [`Simulation::attach_cameras`]).
    pub fn attach_cameras(&mut self, i: usize, cameras: Box<dyn super::CameraSource + 's>) {
        self.sims[i].attach_cameras(cameras);
    }

    /// What vehicle `i`'s controller sees now (`None` once its run has ended).
    pub fn observe(&mut self, i: usize) -> Option<ControlInput<'_>> {
        if self.sims[i].has_cameras() {
            self.show_peers(i);
        }
        self.sims[i].observe()
    }

    /// Tells vehicle `i`'s cameras where the other vehicles still in the world are (every
    /// vehicle is at the same instant between two `advance`s; one that diverged or failed has
    /// left the world).
    fn show_peers(&mut self, i: usize) {
        let mut peers = std::mem::take(self.sims[i].peers_mut());
        peers.clear();
        for (j, sim) in self.sims.iter().enumerate() {
            let gone = matches!(sim.ended_reason(), Some((Status::Diverged | Status::Error, _)));
            if j != i && !gone {
                let s = sim.state();
                peers.push(super::PeerPose {
                    vehicle: u16::try_from(j).unwrap_or(u16::MAX),
                    position_m: s.position_m,
                    quaternion: s.quaternion,
                });
            }
        }
        *self.sims[i].peers_mut() = peers;
    }

    /// Ends vehicle `i`'s run now (see [`Simulation::end`]).
    pub fn end(&mut self, i: usize, status: Status, reason: impl Into<String>) {
        self.sims[i].end(status, reason);
    }

    /// Gives vehicle `i` its controller's answer to [`Fleet::observe`] for the coming control
    /// interval (see [`Simulation::apply`]); the interval flies in [`Fleet::advance`].
    pub fn submit(
        &mut self,
        i: usize,
        command: Command,
        attitude: Option<[f64; 3]>,
        telemetry: &[f64],
        sinks: &mut [&mut dyn RowSink],
    ) -> Result<(), SimError> {
        self.flying[i] = self.sims[i].accept(command, attitude, telemetry, sinks)?;
        Ok(())
    }

    fn lock(&self) -> MutexGuard<'_, RigidWorld> {
        self.world.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Flies one control interval: the ticks of every vehicle that took a command, the world
    /// stepped once per tick. `sinks[i]` takes vehicle `i`'s rows.
    pub fn advance(&mut self, sinks: &mut [Vec<&mut dyn RowSink>]) -> Result<(), SimError> {
        let ticks = self.sims.first().map_or(0, Simulation::ticks_per_control);
        for j in 0..ticks {
            self.retire_ended();
            if let Some(wakes) = &mut self.downwash {
                let world = self.world.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
                wakes.apply(&world, &mut self.sims, &self.retired);
            }
            for (i, sim) in self.sims.iter_mut().enumerate() {
                self.began[i] = self.flying[i] && sim.ended_reason().is_none() && sim.tick_begin();
            }
            if !self.began.iter().any(|b| *b) {
                break;
            }
            let world = &self.world;
            let stepped = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                world.lock().unwrap_or_else(std::sync::PoisonError::into_inner).step();
            }));
            if let Err(p) = stepped {
                let reason = format!("the rigid world failed: {}", panic_message(&p));
                for sim in &mut self.sims {
                    sim.end(Status::Error, reason.clone());
                }
                break;
            }
            for (i, sim) in self.sims.iter_mut().enumerate() {
                if self.began[i] {
                    sim.tick_end(j, &mut sinks[i])?;
                }
            }
        }
        self.retire_ended();
        for (i, sim) in self.sims.iter_mut().enumerate() {
            if std::mem::take(&mut self.flying[i]) {
                sim.interval_done(&mut sinks[i]);
            }
        }
        Ok(())
    }

    /// Cuts the motors of every vehicle that ended (takes a diverged one out of the world).
    fn retire_ended(&mut self) {
        for i in 0..self.sims.len() {
            if self.retired[i] {
                continue;
            }
            let Some(status) = self.sims[i].ended_reason().map(|(s, _)| s) else {
                continue;
            };
            self.retired[i] = true;
            let mut w = self.lock();
            if status == Status::Diverged || status == Status::Error {
                w.remove(i);
            } else {
                w.cut_motors(i);
            }
        }
    }

    /// Ends every run as it stands and flushes the sinks (`sinks[i]`: vehicle `i`'s).
    pub fn finish(mut self, sinks: &mut [Vec<&mut dyn RowSink>]) -> Result<Vec<super::Outcome>, SimError> {
        let mut out = Vec::with_capacity(self.sims.len());
        for (sim, s) in self.sims.iter_mut().zip(sinks.iter_mut()) {
            out.push(sim.close(s)?);
        }
        Ok(out)
    }
}

/// Runs a fleet: vehicle `i` flies `views[i]` with `controllers[i]`, its log to `csv[i]` (and
/// recorded with `opts.record`), the world of `built`. One report per vehicle, in order; a
/// vehicle whose controller fails ends with status `error` while the others fly on.
pub fn run_fleet(
    views: &[Scenario],
    built: BuiltFleet,
    controllers: &mut [Box<dyn Controller>],
    csv: &[Option<std::path::PathBuf>],
    opts: RunOptions<'_>,
) -> Result<Vec<RunReport>, SimError> {
    run_fleet_with(views, built, controllers, csv, opts, &mut [], Vec::new())
}

/// The onboard cameras of each vehicle of a fleet (entry `i`: vehicle `i`'s; missing entries
/// have none).
pub type FleetCameras<'s> = Vec<Option<Box<dyn super::CameraSource + 's>>>;

/// [`run_fleet`], with more sinks per vehicle (`extra[i]` receives vehicle `i`'s rows, as its
/// CSV log does; missing entries have none), e.g. one file of every vehicle's rows, and
/// their onboard `cameras`.
pub fn run_fleet_with<'s>(
    views: &'s [Scenario],
    built: BuiltFleet,
    controllers: &mut [Box<dyn Controller>],
    csv: &[Option<std::path::PathBuf>],
    opts: RunOptions<'_>,
    extra: &mut [Vec<&mut dyn RowSink>],
    cameras: FleetCameras<'s>,
) -> Result<Vec<RunReport>, SimError> {
    let names = controllers.iter().map(|c| c.telemetry_names()).collect();
    let mut fleet = Fleet::new(views, built, names)?;
    let n = fleet.len();
    for (i, c) in cameras.into_iter().enumerate().take(n) {
        if let Some(c) = c {
            fleet.attach_cameras(i, c);
        }
    }
    let mut csvs = Vec::with_capacity(n);
    for i in 0..n {
        csvs.push(match csv.get(i).and_then(Option::as_ref) {
            Some(p) => Some(CsvLog::create(p, fleet.vehicle(i).columns())?),
            None => None,
        });
    }
    let mut recordings: Vec<Recording> = (0..n)
        .map(|i| Recording::new(fleet.vehicle(i).columns().to_vec()))
        .collect();
    let mut extra = extra.iter_mut();
    let mut sinks: Vec<Vec<&mut dyn RowSink>> = csvs
        .iter_mut()
        .zip(recordings.iter_mut())
        .map(|(c, r)| {
            let mut v: Vec<&mut dyn RowSink> = Vec::new();
            if let Some(c) = c.as_mut() {
                v.push(c);
            }
            if opts.record {
                v.push(r);
            }
            if let Some(more) = extra.next() {
                for s in more.iter_mut() {
                    v.push(&mut **s);
                }
            }
            v
        })
        .collect();
    let start = Instant::now();
    let mut telemetry: Vec<Vec<f64>> = (0..n).map(|i| vec![0.0; fleet.vehicle(i).telemetry_len()]).collect();
    while !fleet.is_finished() {
        let interrupted = opts
            .cancel
            .is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed));
        for i in 0..n {
            if interrupted {
                let t = fleet.vehicle(i).time_s();
                fleet.end(i, Status::Interrupted, format!("interrupted at t = {t:.3} s"));
            }
            let controller = &mut controllers[i];
            let Some(input) = fleet.observe(i) else { continue };
            let tel = &mut telemetry[i];
            let step = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let cmd = controller.update(&input)?;
                controller.write_telemetry(tel);
                Ok::<_, quadsim_controllers::ControllerError>((cmd, controller.attitude_reference()))
            }));
            match step {
                Ok(Ok((cmd, attitude))) => fleet.submit(i, cmd, attitude, &telemetry[i], &mut sinks[i])?,
                Ok(Err(e)) => fleet.end(i, Status::Error, e.to_string()),
                Err(p) => fleet.end(
                    i,
                    Status::Error,
                    format!("controller `{}` panicked: {}", controller.name(), panic_message(&p)),
                ),
            }
        }
        fleet.advance(&mut sinks)?;
    }
    let outcomes = fleet.finish(&mut sinks)?;
    drop(sinks);
    let wall_s = start.elapsed().as_secs_f64();
    Ok(outcomes
        .into_iter()
        .zip(recordings)
        .zip(views.iter().zip(controllers.iter()))
        .map(|((o, recording), (view, c))| RunReport {
            status: o.status,
            reason: o.reason,
            scenario: view.name.clone(),
            controller: c.name().to_string(),
            plant: o.plant,
            simulated_s: o.simulated_s,
            wall_s,
            steps: o.steps,
            recording,
            metrics: o.metrics,
            contacts: o.contacts,
        })
        .collect())
}
