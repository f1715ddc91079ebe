//! One run into its output folder, the same way for `quadsim run`, the main job and `repro`:
//! prepare the folder ([`crate::output::RunDir`]), write the resolved scenario and a `running`
//! summary, fly, then write the final summary and the scene.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use quadsim_controllers::registry::Registry;

use crate::error::SimError;
use crate::output::RunDir;
use crate::runner::{self, Progress, RowSink, RunOptions, RunReport, Status};
use crate::scenario::{Override, Scenario};
use crate::scene::SceneDescription;
use crate::summary::{FileStamp, Provenance, Summary};

/// What to run and where.
pub struct Job<'a> {
    /// The scenario (loaded, with its overrides applied).
    pub scenario: &'a Scenario,
    /// The scenario file or built-in name as the user gave it.
    pub source: &'a str,
    /// The overrides that were applied.
    pub overrides: &'a [Override],
    /// The controllers available.
    pub registry: &'a Registry,
    /// The output folder.
    pub dir: &'a Path,
    /// Keep the rows in memory (for plots).
    pub record: bool,
    /// Progress display.
    pub progress: Progress,
    /// Stop early (status `interrupted`) when set.
    pub cancel: Option<&'a AtomicBool>,
}

/// A finished job.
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
pub fn resolved_toml(sc: &Scenario) -> Result<String, SimError> {
    let mut sc = sc.clone();
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    sc.airframe = sc.airframe.as_deref().map(abs);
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
    job: &'a Job<'a>,
    built: runner::BuiltPlant,
    ctrl: Box<dyn quadsim_controllers::Controller>,
    /// The run's static scene (also in `scene.json`), e.g. for a live renderer.
    pub scene: SceneDescription,
    dir: RunDir,
    provenance: Provenance,
}

/// Builds the plant and the controller (for the airframe the plant reports), then prepares the
/// folder: `scenario.toml`, `summary.json` with status `running`, `scene.json`. Bad input fails
/// here, before the folder is touched.
pub fn prepare<'a>(job: &'a Job<'a>) -> Result<Prepared<'a>, SimError> {
    let sc = job.scenario;
    let built = runner::build_plant(sc)?;
    let ctrl = runner::build_controller_for(sc, &built.info, job.registry)?;
    let plant_name = built.plant.name().to_string();
    let scene = SceneDescription::of(sc, ctrl.name(), &plant_name)?;
    let resolved = resolved_toml(sc)?;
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
        job,
        built,
        ctrl,
        scene,
        dir,
        provenance,
    })
}

impl Prepared<'_> {
    /// Flies the run, writing `log.csv` as it goes (unless `log.mode = "summary"`) and the
    /// final `summary.json`; `sinks` also receive the log. A completed run removes the earlier
    /// run kept in `previous/`.
    pub fn run(self, sinks: &mut [&mut dyn RowSink]) -> Result<Done, SimError> {
        let Prepared {
            job,
            built,
            mut ctrl,
            scene,
            dir,
            provenance,
        } = self;
        let sc = job.scenario;
        let csv = dir.file("log.csv");
        let opts = RunOptions {
            csv: (sc.log.mode != crate::scenario::LogMode::Summary).then_some(csv.as_path()),
            progress: job.progress,
            record: job.record,
            cancel: job.cancel,
        };
        let report = runner::run_on(sc, built, ctrl.as_mut(), opts, sinks)?;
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

/// [`prepare`] then [`Prepared::run`].
pub fn run_job(job: &Job<'_>, sinks: &mut [&mut dyn RowSink]) -> Result<Done, SimError> {
    prepare(job)?.run(sinks)
}
