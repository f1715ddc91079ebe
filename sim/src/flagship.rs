//! The main job (`quadsim` with no arguments): the flagship scenario `obstacle_gusts` flown by
//! the proposed and the baseline controller, with logs, plots, a metrics table and (feature
//! `render`) a side-by-side video.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{Error, SimError};
use crate::plots::{self, Series};
use crate::recovery::FaultRecovery;
use crate::runner::{RunReport, Status};
use crate::scenario::{self, Override, Scenario};
use crate::scene::SceneDescription;
use crate::session::{Job, Session};

/// The flagship's built-in scenario.
pub const SCENARIO: &str = "obstacle_gusts";

/// The controllers compared by default (`--controllers` of the main job changes them).
pub const CONTROLLERS: [&str; 2] = ["proposed", "baseline"];

/// The most controllers the main job flies side by side.
pub const MAX_CONTROLLERS: usize = 4;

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

/// The flagship scenario for `controller`, with `overrides`.
fn load(controller: &str, overrides: &[Override]) -> Result<(Scenario, Vec<Override>), Error> {
    let mut o = overrides.to_vec();
    o.push(format!("controller.kind={controller}").parse()?);
    let (sc, _) = scenario::load(SCENARIO, &o)?;
    Ok((sc, o))
}

fn fly(session: &Session<'_>, controller: &str, out: &Path, overrides: &[Override]) -> Result<Flight, Error> {
    let (sc, o) = load(controller, overrides)?;
    let dir = out.join(controller);
    let job = Job {
        scenario: &sc,
        source: SCENARIO,
        overrides: &o,
        dir: &dir,
        record: true,
    };
    let done = session.run_job(&job, &mut [])?;
    Ok(Flight {
        report: done.report,
        scene: done.scene,
        dir,
        scenario: sc,
    })
}

/// How a flight came through its faults ([`crate::recovery`]'s definition, with the scenario's
/// band), and how it ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Recovery {
    /// Recovery after each fault onset, in time order.
    pub faults: Vec<FaultRecovery>,
    /// `completed`, `crashed at t = ... s`, `diverged at t = ... s`, `interrupted` or `error`.
    pub outcome: String,
}

impl Recovery {
    /// The recovery after the fault with the latest onset (the one the flight ends with).
    pub fn last(&self) -> Option<&FaultRecovery> {
        self.faults.last()
    }
}

/// The [`Recovery`] of a flight from its recording (None without fault onsets).
pub fn recovery(sc: &Scenario, r: &RunReport) -> Option<Recovery> {
    let faults = crate::recovery::of_run(sc, &r.recording);
    if faults.is_empty() {
        return None;
    }
    let outcome = match r.status {
        Status::Crashed => format!("crashed at t = {:.2} s", r.simulated_s),
        Status::Diverged => format!("diverged at t = {:.2} s", r.simulated_s),
        Status::Interrupted => "interrupted".to_string(),
        Status::Error | Status::Running => "error".to_string(),
        Status::Completed => "completed".to_string(),
    };
    Some(Recovery { faults, outcome })
}

fn recovery_table(flights: &[Flight]) -> String {
    let mut t = String::new();
    let rows: Vec<(String, Recovery)> = flights
        .iter()
        .filter_map(|f| recovery(&f.scenario, &f.report).map(|r| (f.report.controller.clone(), r)))
        .collect();
    let Some(sc) = flights.first().map(|f| &f.scenario) else {
        return t;
    };
    if rows.is_empty() {
        return t;
    }
    let m = &sc.metrics;
    let _ = writeln!(
        t,
        "\n## Fault recovery\n\nPosition error |p - p_ref| after each fault onset: its largest value over the {} s before the onset (pre-fault), its peak until the next fault (or the end), and the time until it is back within {} m of the pre-fault value for good (`-`: not recovered before the next fault, the end or the crash; `metrics.recovery_band_m`, `metrics.pre_fault_s`).\n\n| controller | fault | onset (s) | pre-fault error (m) | peak error (m) | recovery time (s) | flight |\n|---|---|---|---|---|---|---|",
        m.pre_fault_s, m.recovery_band_m
    );
    for (c, r) in &rows {
        for f in &r.faults {
            let rec = f.recovery_s.map_or("-".to_string(), |v| format!("{v:.2}"));
            let _ = writeln!(
                t,
                "| {c} | {} | {:.2} | {:.3} | {:.3} | {rec} | {} |",
                f.fault, f.onset_s, f.pre_fault_m, f.peak_deviation_m, r.outcome
            );
        }
    }
    t
}

fn table(flights: &[Flight]) -> String {
    let mut t = String::new();
    let window = flights.first().map_or([0.0, 0.0], |f| f.report.metrics.window_s);
    let names: Vec<&str> = flights.iter().map(|f| f.report.controller.as_str()).collect();
    let _ = writeln!(
        t,
        "# {SCENARIO}: {}\n\nRMSE over [{}, {}] s (error = reference - true state; m, rad).\n\n| controller | status | x | y | z | roll | pitch | yaw | collisions | real-time factor |\n|---|---|---|---|---|---|---|---|---|---|",
        names.join(" vs "),
        window[0],
        window[1]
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
    t.push_str(&recovery_table(flights));
    t
}

/// Flies the default [`CONTROLLERS`] through `session` (see [`fly_all`]).
pub fn fly_both(session: &Session<'_>, out: &Path, overrides: &[Override]) -> Result<FlagshipOutput, Error> {
    fly_all(session, out, overrides, &CONTROLLERS.map(String::from))
}

/// Flies `controllers` (1 to [`MAX_CONTROLLERS`] registry names, in parallel threads) through
/// `session` and writes everything into `out` except the video. Each flight's folder is a run
/// folder as `quadsim run` leaves it (resolved `scenario.toml`, `summary.json` with provenance,
/// `log.csv`, `scene.json`). Every controller's scenario is loaded and built before any flies.
pub fn fly_all(
    session: &Session<'_>,
    out: &Path,
    overrides: &[Override],
    controllers: &[String],
) -> Result<FlagshipOutput, Error> {
    session
        .check_controllers(controllers, MAX_CONTROLLERS)
        .map_err(|reason| Error::Option {
            option: format!("--controllers {}", controllers.join(",")),
            reason,
        })?;
    for c in controllers {
        let (sc, _) = load(c, overrides)?;
        session.build(&sc)?;
    }
    let flights = crate::session::in_threads(controllers, out, |c| fly(session, c, out, overrides))?;
    let mut files: Vec<PathBuf> = flights
        .iter()
        .flat_map(|f| ["scenario.toml", "log.csv", "summary.json", "scene.json"].map(|n| f.dir.join(n)))
        .collect();
    let series: Vec<Series<'_>> = flights
        .iter()
        .map(|f| Series {
            label: &f.report.controller,
            recording: &f.report.recording,
        })
        .collect();
    let marks = flights
        .first()
        .map(|f| plots::Marks::of(&f.scenario))
        .unwrap_or_default();
    let title = flights
        .first()
        .map_or_else(String::new, |f| plots::scenario_title(&f.scenario));
    let tracking = out.join("tracking.png");
    plots::tracking_with(&tracking, &format!("Tracking, {title}"), &series, &marks)?;
    let inputs = out.join("inputs.png");
    plots::inputs_with(&inputs, &format!("Applied inputs, {title}"), &series, &marks)?;
    let table = table(&flights);
    let md = out.join("metrics.md");
    std::fs::write(&md, &table).map_err(|source| SimError::Output {
        path: md.clone(),
        source,
    })?;
    files.extend([tracking, inputs, md]);
    Ok(FlagshipOutput { flights, table, files })
}
