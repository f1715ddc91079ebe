//! The main job (`quadsim` with no arguments): the flagship scenario `obstacle_gusts` flown by
//! the proposed and the baseline controller, with logs, plots, a metrics table and (feature
//! `render`) a side-by-side video.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::SimError;
use crate::plots::{self, Series};
use crate::runner::{self, Progress, RunOptions, RunReport};
use crate::scenario::{self, Override, Scenario};
use crate::scene::SceneDescription;
use crate::summary::Summary;

/// The flagship's built-in scenario.
pub const SCENARIO: &str = "obstacle_gusts";

/// The controllers compared.
pub const CONTROLLERS: [&str; 2] = ["proposed", "baseline"];

/// One controller's flight.
pub struct Flight {
    /// The scenario as flown.
    pub scenario: Scenario,
    /// The run.
    pub report: RunReport,
    /// Its static scene.
    pub scene: SceneDescription,
    /// Its folder (log.csv, summary.json, scene.json).
    pub dir: PathBuf,
}

/// What the main job wrote.
pub struct FlagshipOutput {
    /// Both flights.
    pub flights: Vec<Flight>,
    /// The metrics table (Markdown; also in `metrics.md`).
    pub table: String,
    /// Every file written.
    pub files: Vec<PathBuf>,
}

fn fly(controller: &str, out: &Path, overrides: &[Override]) -> Result<Flight, SimError> {
    let mut o = overrides.to_vec();
    o.push(format!("controller.kind={controller}").parse()?);
    let (sc, path) = scenario::load(SCENARIO, &o)?;
    let mut ctrl = runner::build_controller(&sc, &path)?;
    let dir = out.join(controller);
    let report = runner::run(
        &sc,
        ctrl.as_mut(),
        RunOptions {
            csv: Some(&dir.join("log.csv")),
            progress: Progress::Quiet,
            record: true,
            cancel: None,
        },
    )?;
    Summary::of(&report, sc.seed).write(&dir.join("summary.json"))?;
    let scene = SceneDescription::of(&sc, controller, &report.plant)?;
    scene.write(&dir.join("scene.json"))?;
    Ok(Flight {
        scenario: sc,
        report,
        scene,
        dir,
    })
}

fn table(flights: &[Flight]) -> String {
    let mut t = String::new();
    let window = flights.first().map_or([0.0, 0.0], |f| f.report.metrics.window_s);
    let _ = writeln!(
        t,
        "# {SCENARIO}: proposed vs baseline\n\nRMSE over [{}, {}] s (error = reference - true state; m, rad).\n\n| controller | status | x | y | z | roll | pitch | yaw | collisions | real-time factor |\n|---|---|---|---|---|---|---|---|---|---|",
        window[0], window[1]
    );
    for f in flights {
        let r = &f.report;
        let e = r.metrics.rmse;
        let _ = writeln!(
            t,
            "| {} | {:?} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {} | {:.0}x |",
            r.controller,
            r.status,
            e.x,
            e.y,
            e.z,
            e.roll,
            e.pitch,
            e.yaw,
            r.contacts.len(),
            r.simulated_s / r.wall_s.max(1e-12)
        );
    }
    for f in flights {
        if let Some(reason) = &f.report.reason {
            let _ = writeln!(t, "\n{}: {reason}", f.report.controller);
        }
    }
    t
}

/// Flies both controllers (in parallel threads) and writes everything into `out` except the
/// video.
pub fn fly_both(out: &Path, overrides: &[Override]) -> Result<FlagshipOutput, SimError> {
    let flights = runner::in_threads(&CONTROLLERS, out, |c| fly(c, out, overrides))?;
    let mut files: Vec<PathBuf> = flights
        .iter()
        .flat_map(|f| ["log.csv", "summary.json", "scene.json"].map(|n| f.dir.join(n)))
        .collect();
    let series: Vec<Series<'_>> = flights
        .iter()
        .map(|f| Series {
            label: &f.report.controller,
            recording: &f.report.recording,
        })
        .collect();
    let tracking = out.join("tracking.png");
    plots::tracking(&tracking, "obstacle gusts: tracking", &series)?;
    let inputs = out.join("inputs.png");
    plots::inputs(&inputs, "obstacle gusts: applied inputs", &series)?;
    let table = table(&flights);
    let md = out.join("metrics.md");
    std::fs::write(&md, &table).map_err(|source| SimError::Output {
        path: md.clone(),
        source,
    })?;
    files.extend([tracking, inputs, md]);
    Ok(FlagshipOutput { flights, table, files })
}
