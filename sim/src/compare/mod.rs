//! `quadsim compare`: one scenario (same seed, wind, faults) flown by several controllers in
//! parallel, ranked in a table (markdown and JSON) with overlay figures.
//!
//! Each controller's run goes to `<out>/<label>/` as a normal run folder; `<out>` gets
//! `compare.md`, `compare.json`, `tracking.png` and `inputs.png`. A controller is a registered
//! name or an external program with its label ([`ControllerSpec`]); a plain `external` is
//! labelled by its child's `ready.name`. [`compare_runs`] ranks run folders flown before.

pub mod fleet;
mod runs;
mod score;
pub mod spec;

use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub use runs::{MAX_RUNS, compare_runs};
pub use score::{RecoveryBand, Scores, score};
pub use spec::ControllerSpec;

use crate::error::Error;
use crate::metrics::AxisErrors;
use crate::plots::{self, Series};
use crate::runner::Status;
use crate::scenario::{self, Override};
use crate::session::{self, Job, Session};

/// What to compare.
pub struct CompareOptions<'a> {
    /// Scenario file or built-in name.
    pub scenario: &'a str,
    /// Overrides applied to every run.
    pub overrides: &'a [Override],
    /// The controllers, 1 to [`MAX_CONTROLLERS`].
    pub controllers: &'a [ControllerSpec],
    /// Output folder.
    pub out: &'a Path,
    /// Recovery band above the pre-fault error, m (None: the scenario's
    /// `metrics.recovery_band_m`).
    pub band_m: Option<f64>,
}

/// The most controllers one comparison flies.
pub const MAX_CONTROLLERS: usize = 6;

/// One controller's row of the comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Entry {
    /// Rank by position RMSE among the runs that completed (1 = best); runs that did not
    /// complete rank after them, in the order given.
    pub rank: usize,
    /// Controller label: its name, the label given with an external program, or the child's
    /// `ready.name`.
    pub controller: String,
    /// How the run ended.
    pub status: Status,
    /// Why, when it did not complete.
    pub reason: Option<String>,
    /// Per-axis RMSE over the window (m, rad).
    pub rmse: AxisErrors,
    /// Deviation, recovery, effort and saturation.
    pub scores: Scores,
    /// Number of contacts with other bodies.
    pub collisions: usize,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// The run's folder.
    pub dir: PathBuf,
}

/// The comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// Scenario name.
    pub scenario: String,
    /// Metric window, s.
    pub window_s: [f64; 2],
    /// How recovery was measured ([`crate::recovery`]).
    pub recovery: RecoveryBand,
    /// One row per controller, best first.
    pub entries: Vec<Entry>,
}

/// The runs of a comparison, for rendering them side by side.
pub struct Flown {
    /// The comparison table.
    pub comparison: Comparison,
    /// Each run, in the order of `comparison.entries`.
    pub runs: Vec<session::Done>,
}

fn check(session: &Session<'_>, opts: &CompareOptions<'_>, path: &Path) -> Result<(), Error> {
    let bad = |key: &str, reason: String| {
        Error::from(crate::ScenarioError::Key {
            path: path.to_path_buf(),
            key: key.into(),
            reason,
        })
    };
    let n = opts.controllers.len();
    if n == 0 || n > MAX_CONTROLLERS {
        return Err(bad(
            "--controllers",
            format!("give 1 to {MAX_CONTROLLERS} controllers, got {n}"),
        ));
    }
    for (i, c) in opts.controllers.iter().enumerate() {
        session
            .check_controllers(std::slice::from_ref(&c.kind), 1)
            .map_err(|r| bad("--controllers", r))?;
        if c.label.is_some() && opts.controllers[..i].iter().any(|o| o.label == c.label) {
            return Err(bad(
                "--controllers",
                format!("`{}` is listed twice", c.label.as_deref().unwrap_or_default()),
            ));
        }
    }
    if let Some(b) = opts.band_m.filter(|b| !(b.is_finite() && *b > 0.0)) {
        return Err(bad(
            "--band-m",
            format!("the recovery band must be a positive length in m, got {b}"),
        ));
    }
    Ok(())
}

/// Flies every controller (one thread each) through `session` and writes the comparison into
/// `opts.out`.
pub fn compare(session: &Session<'_>, opts: &CompareOptions<'_>) -> Result<Flown, Error> {
    let (base, path) = scenario::load(opts.scenario, opts.overrides)?;
    check(session, opts, &path)?;
    // Load (and so validate) every controller's scenario before flying any; a plain `external`
    // takes its child's name as its label.
    let mut labels = Vec::new();
    let mut scenarios = opts
        .controllers
        .iter()
        .map(|c| {
            let mut o = opts.overrides.to_vec();
            o.extend(c.overrides()?);
            let sc = scenario::load(opts.scenario, &o)?.0;
            let (_, ctrl) = session.build(&sc)?;
            labels.push(c.label.clone().unwrap_or_else(|| ctrl.name().to_string()));
            Ok((String::new(), o, sc))
        })
        .collect::<Result<Vec<_>, Error>>()?;
    spec::distinct(&mut labels);
    for (s, l) in scenarios.iter_mut().zip(labels) {
        s.0 = l;
    }
    let runs = crate::session::in_threads(&scenarios, opts.out, |(c, o, sc)| {
        let dir = opts.out.join(c);
        let job = Job {
            scenario: sc,
            source: opts.scenario,
            overrides: o,
            dir: &dir,
            record: true,
        };
        session
            .with_progress(crate::progress::Progress::Quiet)
            .run_job(&job, &mut [])
    })?;
    let window_s = runs
        .first()
        .map_or(base.metrics.window_s, |r| r.report.metrics.window_s);
    let band = RecoveryBand {
        band_m: opts.band_m.unwrap_or(base.metrics.recovery_band_m),
        pre_fault_s: base.metrics.pre_fault_s,
    };
    let entries: Vec<Entry> = runs
        .iter()
        .zip(&scenarios)
        .map(|(d, (label, _, _))| {
            Entry::of(
                Flight {
                    controller: label,
                    status: d.report.status,
                    reason: d.report.reason.as_deref(),
                    rmse: d.report.metrics.rmse,
                    recording: &d.report.recording,
                    faults: &d.scene.faults,
                    plant: &d.report.plant,
                    collisions: d.report.contacts.len(),
                    simulated_s: d.report.simulated_s,
                    dir: d.dir.path(),
                },
                window_s,
                band,
            )
        })
        .collect();
    let (comparison, sorted_runs) = ranked(base.name.clone(), window_s, band, entries, runs);
    let figures = (plots::Marks::of(&base), plots::scenario_title(&base));
    let labels: Vec<&str> = comparison.entries.iter().map(|e| e.controller.as_str()).collect();
    let recordings: Vec<&crate::log::Recording> = sorted_runs.iter().map(|d| &d.report.recording).collect();
    write(&comparison, &labels, &recordings, opts.out, &figures)?;
    Ok(Flown {
        comparison,
        runs: sorted_runs,
    })
}

/// What one run of a comparison contributes to its row.
struct Flight<'a> {
    controller: &'a str,
    status: Status,
    reason: Option<&'a str>,
    rmse: AxisErrors,
    recording: &'a crate::log::Recording,
    faults: &'a [crate::scene::FaultMark],
    plant: &'a str,
    collisions: usize,
    simulated_s: f64,
    dir: &'a Path,
}

impl Entry {
    /// The row of `f`, scored over `window_s` with `band` (rank 0 until ranked).
    fn of(f: Flight<'_>, window_s: [f64; 2], band: RecoveryBand) -> Self {
        let onsets: Vec<(String, f64)> = f.faults.iter().map(|m| (m.label.clone(), m.onset_s)).collect();
        let mut scores = score(f.recording, window_s, &onsets, band);
        // The rigid plant reports the wrench of the rotors' actual (lagging) speeds, which
        // differs from any command while the motors move: not a saturation.
        if f.plant != "paper" {
            scores.saturated_fraction = None;
        }
        Entry {
            rank: 0,
            controller: f.controller.to_string(),
            status: f.status,
            reason: f.reason.map(str::to_string),
            rmse: f.rmse,
            scores,
            collisions: f.collisions,
            simulated_s: f.simulated_s,
            dir: f.dir.to_path_buf(),
        }
    }
}

/// The comparison of `entries` ranked best first, and `runs` (one per entry) in the same order.
fn ranked<T>(
    scenario: String,
    window_s: [f64; 2],
    band: RecoveryBand,
    entries: Vec<Entry>,
    runs: Vec<T>,
) -> (Comparison, Vec<T>) {
    let key = |e: &Entry| {
        let ok = e.status == Status::Completed && e.scores.position_rmse_m.is_finite();
        (!ok, if ok { e.scores.position_rmse_m } else { 0.0 })
    };
    let mut order: Vec<usize> = (0..entries.len()).collect();
    order.sort_by(|&a, &b| {
        key(&entries[a])
            .partial_cmp(&key(&entries[b]))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let mut runs: Vec<Option<T>> = runs.into_iter().map(Some).collect();
    let mut sorted_runs = Vec::new();
    let mut sorted = Vec::new();
    for (rank, i) in order.into_iter().enumerate() {
        let mut e = entries[i].clone();
        e.rank = rank + 1;
        sorted.push(e);
        sorted_runs.extend(runs[i].take());
    }
    let comparison = Comparison {
        scenario,
        window_s,
        recovery: band,
        entries: sorted,
    };
    (comparison, sorted_runs)
}

fn fmt_opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "n/a".to_string(), |x| format!("{x:.digits$}"))
}

/// The comparison as a markdown table.
pub fn markdown(c: &Comparison) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "# {}: controllers compared\n\nSame scenario, seed, wind and faults for every controller. RMSE and deviations over \
         [{}, {}] s (error = reference - true state; m, rad). Recovery: time after a fault onset until the position error \
         is back within {} m of its pre-fault level (its largest value over the {} s before the onset) and stays there \
         until the next fault or the end.\n",
        c.scenario, c.window_s[0], c.window_s[1], c.recovery.band_m, c.recovery.pre_fault_s
    );
    let _ = writeln!(
        t,
        "| rank | controller | outcome | position RMSE [m] | max deviation [m] | x | y | z | roll | pitch | yaw | torque RMS [N m] | saturated | collisions |"
    );
    let _ = writeln!(t, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for e in &c.entries {
        let r = e.rmse;
        let s = &e.scores;
        let _ = writeln!(
            t,
            "| {} | {} | {} | {:.3e} | {:.3e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {:.2e} | {} | {} |",
            e.rank,
            e.controller,
            e.status.as_str(),
            s.position_rmse_m,
            s.max_deviation_m,
            r.x,
            r.y,
            r.z,
            r.roll,
            r.pitch,
            r.yaw,
            s.torque_rms_nm,
            s.saturated_fraction
                .map_or_else(|| "n/a".to_string(), |f| format!("{:.1} %", 100.0 * f)),
            e.collisions
        );
    }
    let faults: Vec<&crate::recovery::FaultRecovery> = c
        .entries
        .first()
        .map_or(Vec::new(), |e| e.scores.recoveries.iter().collect());
    if !faults.is_empty() {
        let _ = writeln!(
            t,
            "\n## Fault recovery\n\n| controller | fault | onset [s] | pre-fault error [m] | peak deviation [m] | recovery [s] |\n|---|---|---|---|---|---|"
        );
        for e in &c.entries {
            for r in &e.scores.recoveries {
                let _ = writeln!(
                    t,
                    "| {} | {} | {:.2} | {:.3} | {:.3} | {} |",
                    e.controller,
                    r.fault,
                    r.onset_s,
                    r.pre_fault_m,
                    r.peak_deviation_m,
                    r.recovery_s
                        .map_or_else(|| "not recovered".into(), |v| fmt_opt(Some(v), 2))
                );
            }
        }
    }
    for e in c.entries.iter().filter(|e| e.reason.is_some()) {
        let _ = writeln!(
            t,
            "\n{} ({}): {}",
            e.controller,
            e.status.as_str(),
            e.reason.as_deref().unwrap_or("")
        );
    }
    t
}

/// Writes `compare.md`, `compare.json` and the overlay figures of the `recordings` (labelled
/// `labels`, in the order of the entries), with `figures`: the marks and the title (scenario,
/// airframe, seed) of the figures.
fn write(
    c: &Comparison,
    labels: &[&str],
    recordings: &[&crate::log::Recording],
    out: &Path,
    (marks, title): &(plots::Marks, String),
) -> Result<(), Error> {
    crate::output::write_atomic(&out.join("compare.md"), markdown(c).as_bytes())?;
    crate::summary::write_json(&out.join("compare.json"), c)?;
    let series: Vec<Series<'_>> = labels
        .iter()
        .zip(recordings)
        .filter(|(_, r)| !r.is_empty())
        .map(|(label, recording)| Series { label, recording })
        .collect();
    if !series.is_empty() {
        plots::tracking_with(
            &out.join("tracking.png"),
            &format!("Controllers compared, {title}"),
            &series,
            marks,
        )?;
        plots::inputs_with(
            &out.join("inputs.png"),
            &format!("Applied inputs, {title}"),
            &series,
            marks,
        )?;
    }
    Ok(())
}
