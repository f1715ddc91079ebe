//! The main job (`quadsim` with no arguments): the flagship scenario `obstacle_gusts` flown by
//! the proposed and the baseline controller, with logs, plots, a metrics table and (feature
//! `render`) a side-by-side video.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{Error, SimError};
use crate::plots::{self, Series};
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

/// Position error (m) below which a flight counts as recovered after a fault: the largest
/// error of the 5 s before the fault plus this margin.
pub const RECOVERY_MARGIN_M: f64 = 0.1;

/// Length of the span after the fault in which its peak deviation is sought, s.
pub const PEAK_SPAN_S: f64 = 5.0;

/// How a flight came through the fault it is meant to reject: the first actuator fault of the
/// scenario (else the first rotor fault, else the first sensor fault).
#[derive(Debug, Clone, PartialEq)]
pub struct Recovery {
    /// Onset of the fault, s.
    pub fault_s: f64,
    /// Largest position error |p - p_ref| in the 5 s before it, m.
    pub before_m: f64,
    /// Largest position error in the [`PEAK_SPAN_S`] after it, m.
    pub deviation_m: f64,
    /// Time from the fault until the error, past that peak, is back at or below
    /// `before_m + RECOVERY_MARGIN_M`, s (None: not within the flight).
    pub recovery_s: Option<f64>,
    /// `recovered`, `not recovered`, `crashed at t = ... s`, or `error`.
    pub outcome: String,
}

/// The [`Recovery`] of a flight from its recording (None without faults or recording).
pub fn recovery(sc: &Scenario, r: &RunReport) -> Option<Recovery> {
    let f = &sc.faults;
    let first = |v: &mut dyn Iterator<Item = f64>| v.fold(f64::INFINITY, f64::min);
    let fault_s = [
        first(&mut f.actuator.iter().map(|x| x.start_s)),
        first(&mut f.rotor.iter().map(|x| x.start_s)),
        first(&mut f.sensor.iter().map(|x| x.start_s)),
    ]
    .into_iter()
    .find(|t| t.is_finite())?;
    let col = |n: &str| r.recording.column(n);
    let (t, x, y, z) = (col("t")?, col("x")?, col("y")?, col("z")?);
    let (rx, ry, rz) = (col("ref_x")?, col("ref_y")?, col("ref_z")?);
    let err: Vec<f64> = (0..t.len())
        .map(|k| ((x[k] - rx[k]).powi(2) + (y[k] - ry[k]).powi(2) + (z[k] - rz[k]).powi(2)).sqrt())
        .collect();
    let t = &t;
    let in_span = |lo: f64, hi: f64| (0..t.len()).filter(move |&k| t[k] >= lo && t[k] < hi);
    let before_m = in_span(fault_s - 5.0, fault_s).map(|k| err[k]).fold(0.0, f64::max);
    let peak = in_span(fault_s, fault_s + PEAK_SPAN_S).max_by(|&a, &b| err[a].total_cmp(&err[b]));
    let deviation_m = peak.map_or(0.0, |k| err[k]);
    let tol = before_m + RECOVERY_MARGIN_M;
    let recovery_s = peak
        .and_then(|p| (p..t.len()).find(|&k| err[k] <= tol))
        .map(|k| t[k] - fault_s);
    let outcome = match r.status {
        Status::Crashed => format!("crashed at t = {:.2} s", r.simulated_s),
        Status::Diverged => format!("diverged at t = {:.2} s", r.simulated_s),
        Status::Interrupted => "interrupted".to_string(),
        Status::Error | Status::Running => "error".to_string(),
        Status::Completed if recovery_s.is_some() => "recovered".to_string(),
        Status::Completed => "not recovered".to_string(),
    };
    Some(Recovery {
        fault_s,
        before_m,
        deviation_m,
        recovery_s,
        outcome,
    })
}

fn recovery_table(flights: &[Flight]) -> String {
    let mut t = String::new();
    let rows: Vec<(String, Recovery)> = flights
        .iter()
        .filter_map(|f| recovery(&f.scenario, &f.report).map(|r| (f.report.controller.clone(), r)))
        .collect();
    let Some((_, first)) = rows.first() else {
        return t;
    };
    let _ = writeln!(
        t,
        "\n## Fault recovery\n\nFault at t = {:.2} s (the first actuator fault). Position error |p - p_ref|: its largest value in the 5 s before the fault, its peak in the {PEAK_SPAN_S} s after, and the time until it is back at or below the value before plus {RECOVERY_MARGIN_M} m.\n\n| controller | error before (m) | peak error after (m) | recovery time (s) | outcome |\n|---|---|---|---|---|",
        first.fault_s
    );
    for (c, r) in &rows {
        let rec = r.recovery_s.map_or("-".to_string(), |v| format!("{v:.2}"));
        let _ = writeln!(
            t,
            "| {c} | {:.3} | {:.3} | {rec} | {} |",
            r.before_m, r.deviation_m, r.outcome
        );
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
