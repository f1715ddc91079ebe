//! The [`Session`] every product flies its runs through (the controllers, the cancel flag, the
//! progress display), and one run into its output folder, the same way for `quadsim run`,
//! compare, the main job and `repro`: prepare the folder ([`crate::output::RunDir`]), write the
//! resolved scenario and a `running` summary, fly, then write the final summary and the scene.
//!
//! `cli::main_with(registry)` builds the one session of a process, so a downstream registry
//! reaches every product.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

use quadsim_controllers::Controller;
use quadsim_controllers::registry::Registry;

use crate::error::{Error, SimError};
use crate::output::RunDir;
use crate::progress::{Progress, Ticker};
use crate::runner::{self, BuiltPlant, RowSink, RunOptions, RunReport, Status};
use crate::scenario::{LogFormat, Override, Scenario};
use crate::scene::SceneDescription;
use crate::summary::{FileStamp, Provenance, Summary};

/// The files [`Session::run_job`] writes into a run folder (the log ones unless `log.mode =
/// "summary"`).
pub const RUN_FOLDER_FILES: [&str; 5] = [
    "scenario.toml",
    "log.csv",
    "log.columns.json",
    "summary.json",
    "scene.json",
];

/// What every run of a process is flown with.
#[derive(Debug, Clone, Copy)]
pub struct Session<'a> {
    /// The controllers a scenario's `controller.kind` can name.
    pub registry: &'a Registry,
    /// Stop runs early (status `interrupted`) once set, e.g. by a signal handler.
    pub cancel: Option<&'a AtomicBool>,
    /// The number of the signal that set `cancel` (0: not a signal), named in the reason of an
    /// interrupted run's summary.
    pub cancel_signal: Option<&'a AtomicI32>,
    /// Progress display of each run.
    pub progress: Progress,
    /// The live view the runs are served to (`quadsim run --live`).
    pub live: Option<&'a crate::run_log::LiveView>,
}

impl<'a> Session<'a> {
    /// A quiet session with the controllers of `registry` and no cancel flag.
    pub fn new(registry: &'a Registry) -> Self {
        Self {
            registry,
            cancel: None,
            cancel_signal: None,
            progress: Progress::Quiet,
            live: None,
        }
    }

    /// The same session, serving its runs to `live`.
    pub fn with_live(self, live: Option<&'a crate::run_log::LiveView>) -> Self {
        Self { live, ..self }
    }

    /// The same session, stopped by `cancel`.
    pub fn with_cancel(self, cancel: Option<&'a AtomicBool>) -> Self {
        Self { cancel, ..self }
    }

    /// The same session, with the signal number behind `cancel` (see [`Session::cancel_signal`]).
    pub fn with_cancel_signal(self, cancel_signal: Option<&'a AtomicI32>) -> Self {
        Self { cancel_signal, ..self }
    }

    /// The same session, showing progress as `progress` says.
    pub fn with_progress(self, progress: Progress) -> Self {
        Self { progress, ..self }
    }

    /// The plant a scenario asks for and its controller, built for the airframe the plant
    /// reports.
    pub fn build(&self, sc: &Scenario) -> Result<(BuiltPlant, Box<dyn Controller>), SimError> {
        let built = runner::build_plant(sc)?;
        let ctrl = runner::build_controller_for(sc, &built.info, self.registry)?;
        Ok((built, ctrl))
    }

    /// Checks a list of controllers to fly side by side: 1 to `max` distinct names, each in the
    /// registry; the reason otherwise.
    pub fn check_controllers(&self, names: &[String], max: usize) -> Result<(), String> {
        if names.is_empty() || names.len() > max {
            return Err(format!("give 1 to {max} controllers, got {}", names.len()));
        }
        for (i, c) in names.iter().enumerate() {
            self.registry.get(c).map_err(|e| e.to_string())?;
            if names[..i].contains(c) {
                return Err(format!("`{c}` is listed twice"));
            }
        }
        Ok(())
    }

    /// Flies `sc` with `ctrl` on `built` and its onboard `cameras`: the core's
    /// [`runner::run_on_with`] with `opts` (its `cancel` replaced by this session's cancel
    /// flag) and this session's progress display.
    pub fn run_on(
        &self,
        sc: &Scenario,
        (built, ctrl): (BuiltPlant, &mut dyn Controller),
        opts: RunOptions<'_>,
        sinks: &mut [&mut dyn RowSink],
        cameras: Option<crate::run_log::CameraSink>,
    ) -> Result<RunReport, SimError> {
        let cameras = cameras.map(|c| c as Box<dyn runner::CameraSource + '_>);
        let opts = RunOptions {
            cancel: self.cancel,
            ..opts
        };
        if self.progress == Progress::Quiet {
            return runner::run_on_with(sc, built, ctrl, opts, sinks, cameras);
        }
        let label = format!("{} / {}", sc.name, ctrl.name());
        let mut ticker = Ticker::new(&label, sc.control_steps());
        let mut all: Vec<&mut dyn RowSink> = Vec::with_capacity(sinks.len() + 1);
        all.push(&mut ticker);
        for s in sinks.iter_mut() {
            all.push(&mut **s);
        }
        let report = runner::run_on_with(sc, built, ctrl, opts, &mut all, cameras);
        drop(all);
        ticker.done();
        report
    }

    /// Builds the plant and the controller (for the airframe the plant reports), then prepares
    /// the folder: `scenario.toml`, `summary.json` with status `running`, `scene.json`. Bad
    /// input fails here, before the folder is touched.
    pub fn prepare<'j>(&self, job: &'j Job<'j>) -> Result<Prepared<'j>, Error>
    where
        'a: 'j,
    {
        prepare(*self, job)
    }

    /// [`Session::prepare`] then [`Prepared::run`].
    pub fn run_job(&self, job: &Job<'_>, sinks: &mut [&mut dyn RowSink]) -> Result<Done, Error> {
        prepare(*self, job)?.run(sinks)
    }
}

/// What to run and where.
pub struct Job<'a> {
    /// The scenario (loaded, with its overrides applied).
    pub scenario: &'a Scenario,
    /// The scenario file or built-in name as the user gave it.
    pub source: &'a str,
    /// The overrides that were applied.
    pub overrides: &'a [Override],
    /// The output folder.
    pub dir: &'a Path,
    /// Keep the rows in memory (for plots).
    pub record: bool,
}

/// A finished job.
#[derive(Debug)]
pub struct Done {
    /// The run.
    pub report: RunReport,
    /// Its static scene (also in `scene.json`).
    pub scene: SceneDescription,
    /// The folder.
    pub dir: RunDir,
    /// Its provenance (also in `summary.json`).
    pub provenance: Provenance,
}

/// The scenario as TOML with every key after defaults and overrides, and its file paths made
/// absolute, so that `quadsim run` of it reproduces the run bit for bit.
pub fn resolved_toml(sc: &Scenario) -> Result<String, Error> {
    let mut sc = sc.clone();
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    sc.airframe = sc.airframe.as_deref().map(abs);
    for v in &mut sc.vehicles {
        v.airframe = v.airframe.as_deref().map(abs);
    }
    for o in &mut sc.world.obstacles {
        if let crate::world::ObstacleShape::Mesh { path, .. } = &mut o.shape {
            *path = abs(path);
        }
    }
    let body = toml::to_string(&sc).map_err(|e| SimError::Output {
        path: PathBuf::from("scenario.toml"),
        source: std::io::Error::other(e),
    })?;
    Ok(format!(
        "# The resolved scenario of a quadsim {} run (every key after defaults and overrides).\n\
         # `quadsim run` of this file repeats the run bit for bit.\n{body}",
        env!("CARGO_PKG_VERSION")
    ))
}

/// A job whose folder, resolved scenario and `running` summary are written, ready to fly.
pub struct Prepared<'a> {
    session: Session<'a>,
    job: &'a Job<'a>,
    built: BuiltPlant,
    ctrl: Box<dyn quadsim_controllers::Controller>,
    /// The run's static scene (also in `scene.json`), e.g. for a live renderer.
    pub scene: SceneDescription,
    dir: RunDir,
    provenance: Provenance,
    /// The onboard cameras (`[[sensors.camera]]`), their renderers open.
    cameras: Option<crate::run_log::CameraSink>,
}

fn prepare<'a>(session: Session<'a>, job: &'a Job<'a>) -> Result<Prepared<'a>, Error> {
    let sc = job.scenario;
    crate::run_log::check_formats(sc)?;
    let (built, ctrl) = session.build(sc)?;
    let plant_name = built.plant.name().to_string();
    let scene = SceneDescription::of(sc, ctrl.name(), &plant_name)?;
    let resolved = resolved_toml(sc)?;
    let cameras = crate::run_log::open_cameras(sc, (&scene, &[]), (0, "vehicle"), job.dir)?;
    let dir = RunDir::prepare(job.dir)?;
    crate::output::write_atomic(&dir.file("scenario.toml"), resolved.as_bytes())?;
    let provenance = Provenance {
        quadsim_version: env!("CARGO_PKG_VERSION"),
        scenario_source: job.source.to_string(),
        overrides: job.overrides.iter().map(|o| o.arg.clone()).collect(),
        airframe: sc.airframe.as_deref().map(FileStamp::of),
        resolved_scenario: "scenario.toml".into(),
    };
    Summary::running(&sc.name, ctrl.name(), &plant_name, sc.seed)
        .with_provenance(&provenance)
        .write(&dir.file("summary.json"))?;
    scene.write(&dir.file("scene.json"))?;
    Ok(Prepared {
        session,
        job,
        built,
        ctrl,
        scene,
        dir,
        provenance,
        cameras,
    })
}

impl Prepared<'_> {
    /// Flies the run, writing `log.csv` as it goes (unless `log.mode = "summary"`) and the
    /// final `summary.json`; `sinks` also receive the log. A completed run removes the earlier
    /// run kept in `previous/`.
    pub fn run(self, sinks: &mut [&mut dyn RowSink]) -> Result<Done, Error> {
        let Prepared {
            session,
            job,
            built,
            mut ctrl,
            scene,
            dir,
            provenance,
            mut cameras,
        } = self;
        let sc = job.scenario;
        let csv = dir.file("log.csv");
        let logging = sc.log.mode != crate::scenario::LogMode::Summary;
        let csv = (logging && sc.log.format.has(LogFormat::Csv)).then_some(csv.as_path());
        let me = crate::run_log::LogVehicle {
            name: None,
            scene: &scene,
            dir: dir.path(),
        };
        let extra = crate::run_log::ExtraLogs::open(sc, &dir, &scene, &[me], session.live)?;
        extra.attach_cameras(0, cameras.as_mut());
        let mut report = extra.around(sinks, 0, |all| {
            let opts = RunOptions {
                csv,
                record: job.record,
                cancel: None,
            };
            session.run_on(sc, (built, ctrl.as_mut()), opts, all, cameras)
        })?;
        if report.status == Status::Interrupted
            && let Some(name) = session
                .cancel_signal
                .and_then(|s| signal_name(s.load(Ordering::SeqCst)))
        {
            report.reason = Some(match report.reason.take() {
                Some(r) => format!("{r}, by {name}"),
                None => format!("by {name}"),
            });
        }
        Summary::of(&report, sc.seed)
            .with_provenance(&provenance)
            .write(&dir.file("summary.json"))?;
        if report.status == Status::Completed {
            dir.completed()?;
        }
        Ok(Done {
            report,
            scene,
            dir,
            provenance,
        })
    }
}

/// Runs `f` on every job, one thread each, and returns the results in job order (the first
/// error wins; a panicking job is an error naming `out`).
pub fn in_threads<J: Sync, T: Send>(
    jobs: &[J],
    out: &Path,
    f: impl Fn(&J) -> Result<T, Error> + Sync,
) -> Result<Vec<T>, Error> {
    let f = &f;
    std::thread::scope(|s| {
        let handles: Vec<_> = jobs.iter().map(|j| s.spawn(move || f(j))).collect();
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(Error::Sim(SimError::Output {
                        path: out.to_path_buf(),
                        source: std::io::Error::other("a simulation thread panicked"),
                    }))
                })
            })
            .collect()
    })
}

/// The name of a stop signal by its number (SIGINT, SIGTERM, SIGHUP, SIGQUIT).
pub fn signal_name(sig: i32) -> Option<&'static str> {
    match sig {
        1 => Some("SIGHUP"),
        2 => Some("SIGINT"),
        3 => Some("SIGQUIT"),
        15 => Some("SIGTERM"),
        _ => None,
    }
}
