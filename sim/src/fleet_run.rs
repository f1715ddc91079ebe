//! One run of a scenario with `[[vehicles]]` into its output folder.
//!
//! ```text
//! <run>/scenario.toml            the scenario as flown (resolved)
//! <run>/summary.json             the fleet's status (the worst vehicle's) and one entry per vehicle
//! <run>/scene.json               the shared world, and `vehicles: [{name, dir}]`
//! <run>/vehicles/<name>/         each vehicle's folder, a complete one-vehicle run folder:
//!       scenario.toml            its view: what it flies alone (`quadsim run` of it repeats it alone)
//!       log.csv, log.columns.json, summary.json, scene.json
//!       camera_<name>.mp4, .json  its onboard cameras (`[[sensors.camera]]`), if any
//! ```
//!
//! As for one vehicle, bad input fails before the folder is touched, every summary says
//! `running` until the run ends, and only a run whose every vehicle completed removes the
//! earlier run kept in `previous/`.

use std::path::PathBuf;

use serde::Serialize;

use crate::error::{Error, SimError};
use crate::output::RunDir;
use crate::runner::{self, RowSink, RunOptions, RunReport, Status};
use crate::scenario::Scenario;
use crate::scene::SceneDescription;
use crate::session::{Job, Session, resolved_toml};
use crate::summary::{FileStamp, Provenance, Summary};

/// A finished fleet run.
#[derive(Debug)]
pub struct FleetDone {
    /// Each vehicle's view (the one-vehicle scenario it flew), in `[[vehicles]]` order.
    pub views: Vec<Scenario>,
    /// Each vehicle's run, in the same order.
    pub reports: Vec<RunReport>,
    /// The fleet's status: completed when every vehicle completed, else the worst.
    pub status: Status,
    /// The run folder.
    pub dir: RunDir,
}

/// One vehicle's line in the fleet's `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct VehicleOutcome<'a> {
    /// The vehicle's name.
    pub name: &'a str,
    /// Its folder, relative to the run folder.
    pub dir: String,
    /// How its run ended.
    pub status: Status,
    /// Why, when it did not complete.
    pub reason: Option<&'a str>,
    /// Its controller.
    pub controller: &'a str,
    /// Its seed (sensor noise, command jitter).
    pub seed: u64,
    /// When its run ended, s.
    pub simulated_s: f64,
    /// Its contacts with the ground, obstacles and the other vehicles.
    pub collisions: &'a [quadsim_core::plant::Contact],
    /// Its metrics (null while running).
    pub metrics: Option<&'a quadsim_core::metrics::Metrics>,
}

/// The fleet's `summary.json`: the one-vehicle summary's fields for the whole run, and each
/// vehicle's outcome.
#[derive(Debug, Serialize)]
struct FleetSummary<'a> {
    #[serde(flatten)]
    run: Summary<'a>,
    vehicles: Vec<VehicleOutcome<'a>>,
}

/// The worst of the vehicles' statuses (`completed` only when all completed).
pub fn fleet_status(reports: &[RunReport]) -> Status {
    worst_status(reports.iter().map(|r| r.status))
}

/// The worst of `statuses`: error > running > interrupted > diverged > crashed > completed
/// (`completed` for none).
pub fn worst_status(statuses: impl Iterator<Item = Status>) -> Status {
    let rank = |s: Status| match s {
        Status::Completed => 0,
        Status::Crashed => 1,
        Status::Diverged => 2,
        Status::Interrupted => 3,
        Status::Running => 4,
        Status::Error => 5,
    };
    statuses.max_by_key(|s| rank(*s)).unwrap_or(Status::Completed)
}

/// A vehicle's folder, relative to the run folder.
pub fn vehicle_dir(name: &str) -> String {
    format!("vehicles/{name}")
}

fn scenario_error(sc: &Scenario, e: quadsim_core::check::Invalid) -> Error {
    Error::Sim(SimError::Scenario(crate::ScenarioError::Key {
        path: sc.source.clone(),
        key: e.key,
        reason: e.reason,
    }))
}

/// Flies the fleet of `job.scenario` (which has `[[vehicles]]`) into `job.dir`.
pub fn run_fleet_job(session: &Session<'_>, job: &Job<'_>) -> Result<FleetDone, Error> {
    let sc = job.scenario;
    crate::run_log::check_formats(sc)?;
    let views = sc.vehicle_views().map_err(|e| scenario_error(sc, e))?;
    let mut cache = runner::AirframeCache::new();
    let built = runner::build_fleet(sc, &views, &mut cache)?;
    let mut controllers = Vec::with_capacity(views.len());
    for (view, info) in views.iter().zip(&built.infos) {
        controllers.push(runner::build_controller_for(view, info, session.registry)?);
    }
    let mut scenes = Vec::with_capacity(views.len());
    for (view, c) in views.iter().zip(&controllers) {
        scenes.push(SceneDescription::of(view, c.name(), "rigid")?);
    }
    let resolved = resolved_toml(sc)?;
    let resolved_views = views.iter().map(resolved_toml).collect::<Result<Vec<_>, _>>()?;
    let mut cameras = Vec::with_capacity(views.len());
    for (i, (view, v)) in views.iter().zip(&sc.vehicles).enumerate() {
        let vdir = job.dir.join(vehicle_dir(&v.name));
        let peers: Vec<crate::scene::Peer<'_>> = sc
            .vehicles
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(j, other)| crate::scene::Peer {
                vehicle: j as u16,
                scene: &scenes[j],
                name: &other.name,
            })
            .collect();
        cameras.push(crate::run_log::open_cameras(
            view,
            (&scenes[i], &peers),
            (i as u16, v.name.as_str()),
            &vdir,
        )?);
    }

    // Every input is good: now the folder.
    let dir = RunDir::prepare(job.dir)?;
    crate::output::write_atomic(&dir.file("scenario.toml"), resolved.as_bytes())?;
    let provenance = Provenance {
        quadsim_version: env!("CARGO_PKG_VERSION"),
        scenario_source: job.source.to_string(),
        overrides: job.overrides.iter().map(|o| o.arg.clone()).collect(),
        airframe: views[0].airframe.as_deref().map(FileStamp::of),
        resolved_scenario: "scenario.toml".into(),
    };
    let names: Vec<&str> = sc.vehicles.iter().map(|v| v.name.as_str()).collect();
    let controller_names: Vec<&str> = controllers.iter().map(|c| c.name()).collect();
    let joined = joined_names(&controller_names);
    let running: Vec<VehicleOutcome<'_>> = names
        .iter()
        .zip(&views)
        .zip(&controller_names)
        .map(|((n, v), c)| VehicleOutcome {
            name: n,
            dir: vehicle_dir(n),
            status: Status::Running,
            reason: None,
            controller: c,
            seed: v.seed,
            simulated_s: 0.0,
            collisions: &[],
            metrics: None,
        })
        .collect();
    crate::summary::write_json(
        &dir.file("summary.json"),
        &FleetSummary {
            run: Summary::running(&sc.name, &joined, "rigid", sc.seed).with_provenance(&provenance),
            vehicles: running,
        },
    )?;
    write_world_scene(&dir, &scenes[0], sc, &names)?;
    let mut csv: Vec<Option<PathBuf>> = Vec::with_capacity(views.len());
    for (i, view) in views.iter().enumerate() {
        let vdir = dir.file(&vehicle_dir(names[i]));
        crate::output::write_atomic(&vdir.join("scenario.toml"), resolved_views[i].as_bytes())?;
        Summary::running(&view.name, controller_names[i], "rigid", view.seed).write(&vdir.join("summary.json"))?;
        scenes[i].write(&vdir.join("scene.json"))?;
        let logging = sc.log.mode != crate::scenario::LogMode::Summary;
        csv.push((logging && sc.log.format.has(crate::scenario::LogFormat::Csv)).then(|| vdir.join("log.csv")));
    }

    let opts = RunOptions {
        csv: None,
        record: job.record,
        cancel: session.cancel,
    };
    let vdirs: Vec<PathBuf> = names.iter().map(|n| dir.file(&vehicle_dir(n))).collect();
    let log_vehicles: Vec<crate::run_log::LogVehicle<'_>> = names
        .iter()
        .zip(&scenes)
        .zip(&vdirs)
        .map(|((n, scene), d)| crate::run_log::LogVehicle {
            name: Some(n),
            scene,
            dir: d,
        })
        .collect();
    let extra_logs = crate::run_log::ExtraLogs::open(sc, &dir, &scenes[0], &log_vehicles, session.live)?;
    for (i, c) in cameras.iter_mut().enumerate() {
        extra_logs.attach_cameras(i, c.as_mut());
    }
    let mut extra_sinks: Vec<Vec<Box<dyn RowSink>>> = (0..views.len())
        .map(|i| extra_logs.sinks(i))
        .collect::<Result<_, _>>()?;
    let mut extra: Vec<Vec<&mut dyn RowSink>> = extra_sinks
        .iter_mut()
        .map(|v| v.iter_mut().map(|b| b.as_mut() as &mut dyn RowSink).collect())
        .collect();
    let cameras: runner::FleetCameras<'_> = cameras
        .into_iter()
        .map(|c| c.map(|c| c as Box<dyn runner::CameraSource>))
        .collect();
    let reports = runner::run_fleet_with(&views, built, &mut controllers, &csv, opts, &mut extra, cameras);
    drop(extra);
    drop(extra_sinks);
    let mut reports = reports?;
    extra_logs.finish()?;
    if let Some(name) = session
        .cancel_signal
        .and_then(|s| crate::session::signal_name(s.load(std::sync::atomic::Ordering::SeqCst)))
    {
        for r in reports.iter_mut().filter(|r| r.status == Status::Interrupted) {
            r.reason = Some(format!("{}, by {name}", r.reason.take().unwrap_or_default()));
        }
    }
    for (i, (r, view)) in reports.iter().zip(&views).enumerate() {
        Summary::of(r, view.seed).write(&dir.file(&vehicle_dir(names[i])).join("summary.json"))?;
    }
    let status = fleet_status(&reports);
    let reason = reports
        .iter()
        .zip(&names)
        .filter(|(r, _)| r.status != Status::Completed)
        .map(|(r, n)| format!("{n}: {}: {}", r.status.as_str(), r.reason.as_deref().unwrap_or("")))
        .collect::<Vec<_>>()
        .join("; ");
    let wall_s = reports.first().map_or(0.0, |r| r.wall_s);
    let simulated_s = reports.iter().map(|r| r.simulated_s).fold(0.0, f64::max);
    let steps = reports.iter().map(|r| r.steps).max().unwrap_or(0);
    let mut run = Summary::running(&sc.name, &joined, "rigid", sc.seed).with_provenance(&provenance);
    run.status = status;
    run.reason = (!reason.is_empty()).then_some(reason.as_str());
    run.steps = steps;
    run.simulated_s = simulated_s;
    run.wall_s = wall_s;
    run.real_time_factor = if wall_s > 0.0 {
        simulated_s / wall_s
    } else {
        f64::INFINITY
    };
    let vehicles: Vec<VehicleOutcome<'_>> = reports
        .iter()
        .zip(&names)
        .zip(&views)
        .map(|((r, n), v)| VehicleOutcome {
            name: n,
            dir: vehicle_dir(n),
            status: r.status,
            reason: r.reason.as_deref(),
            controller: &r.controller,
            seed: v.seed,
            simulated_s: r.simulated_s,
            collisions: &r.contacts,
            metrics: Some(&r.metrics),
        })
        .collect();
    crate::summary::write_json(&dir.file("summary.json"), &FleetSummary { run, vehicles })?;
    if status == Status::Completed {
        dir.completed()?;
    }
    Ok(FleetDone {
        views,
        reports,
        status,
        dir,
    })
}

/// `a`, or `a, b` for distinct controllers.
fn joined_names(names: &[&str]) -> String {
    let mut distinct: Vec<&str> = Vec::new();
    for n in names {
        if !distinct.contains(n) {
            distinct.push(n);
        }
    }
    distinct.join(",")
}

/// The run's `scene.json`: the shared world (the first vehicle's scene for the ground,
/// obstacles and video) with the list of vehicles and their folders.
fn write_world_scene(dir: &RunDir, first: &SceneDescription, sc: &Scenario, names: &[&str]) -> Result<(), Error> {
    let mut world = first.clone();
    world.scenario = sc.name.clone();
    world.vehicles = names
        .iter()
        .map(|n| crate::scene::SceneVehicle {
            name: n.to_string(),
            dir: vehicle_dir(n),
        })
        .collect();
    world.write(&dir.file("scene.json"))
}
