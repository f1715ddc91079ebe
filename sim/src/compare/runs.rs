//! `quadsim compare --runs DIR...`: ranks run folders flown before (by `quadsim run`, an earlier
//! comparison, another machine) as if they had been flown together: same table, JSON and
//! figures. Each folder needs `summary.json`, `scene.json` and `log.csv` (or `log.mcap`); the runs must be of one
//! scenario (same name and metric window).

use serde::Deserialize;
use std::path::{Path, PathBuf};

use super::{Comparison, Entry, Flight, RecoveryBand, ranked, spec, write};
use crate::error::Error;
use crate::log::Recording;
use crate::metrics::AxisErrors;
use crate::plots;
use crate::runner::Status;
use crate::scene::SceneDescription;
use crate::{ScenarioError, SimError};

/// The parts of `summary.json` a comparison reads.
#[derive(Deserialize)]
struct SummaryFile {
    status: Status,
    reason: Option<String>,
    scenario: String,
    controller: String,
    plant: String,
    simulated_s: f64,
    metrics: Option<MetricsPart>,
    #[serde(default)]
    collisions: Vec<serde::de::IgnoredAny>,
    provenance: Option<ProvenancePart>,
}

#[derive(Deserialize)]
struct MetricsPart {
    window_s: [f64; 2],
    rmse: AxisErrors,
}

#[derive(Deserialize)]
struct ProvenancePart {
    resolved_scenario: String,
}

/// One run folder, read.
struct RunFolder {
    dir: PathBuf,
    summary: SummaryFile,
    metrics: MetricsPart,
    scene: SceneDescription,
    recording: Recording,
}

fn run_file_error(path: &Path, what: &'static str, message: String) -> Error {
    Error::Sim(SimError::RunFile {
        path: path.to_path_buf(),
        what,
        message,
    })
}

fn read(dir: &Path) -> Result<RunFolder, Error> {
    let path = dir.join("summary.json");
    let text = crate::files::read_text(&path, crate::limits::MAX_SUMMARY_BYTES)
        .map_err(|e| run_file_error(&path, "run summary", format!("cannot read: {e}")))?;
    let summary: SummaryFile = serde_json::from_str(&text)
        .map_err(|e| run_file_error(&path, "run summary", format!("not a quadsim summary: {e}")))?;
    let metrics = match (&summary.metrics, summary.status) {
        (_, Status::Running) => {
            return Err(run_file_error(
                &path,
                "run summary",
                "the run has not finished (status `running`): nothing to rank".into(),
            ));
        }
        (None, _) => {
            return Err(run_file_error(&path, "run summary", "has no `metrics`".into()));
        }
        (Some(m), _) => MetricsPart {
            window_s: m.window_s,
            rmse: m.rmse,
        },
    };
    let scene = SceneDescription::read(&dir.join("scene.json"))?;
    let (mut recording, cut, file) = crate::run_log::read_run_log(dir)?;
    if cut {
        // A cut last line is an error here (read strictly, it names the line).
        recording = crate::log::read_csv(&file)?;
    }
    Ok(RunFolder {
        dir: dir.to_path_buf(),
        summary,
        metrics,
        scene,
        recording,
    })
}

/// The recovery band of the first run's resolved scenario (its `metrics.recovery_band_m` and
/// `metrics.pre_fault_s`), `band_m` when given; the defaults when the summary has no scenario.
fn band_of(run: &RunFolder, band_m: Option<f64>) -> RecoveryBand {
    let defaults = crate::scenario::MetricsConfig::default();
    let scenario: Option<toml::Table> = run
        .summary
        .provenance
        .as_ref()
        .and_then(|p| toml::from_str(&p.resolved_scenario).ok());
    let key = |name: &str, default: f64| {
        scenario
            .as_ref()
            .and_then(|t| t.get("metrics")?.get(name)?.as_float())
            .unwrap_or(default)
    };
    RecoveryBand {
        band_m: band_m.unwrap_or_else(|| key("recovery_band_m", defaults.recovery_band_m)),
        pre_fault_s: key("pre_fault_s", defaults.pre_fault_s),
    }
}

/// Ranks the run folders `dirs` (1 to [`MAX_RUNS`]) and
/// writes `compare.md`, `compare.json`, `tracking.png` and `inputs.png` into `out`. Rows are
/// labelled by each run's controller (repeats get `-2`, `-3`).
pub fn compare_runs(dirs: &[PathBuf], out: &Path, band_m: Option<f64>) -> Result<Comparison, Error> {
    let bad = |key: &str, reason: String| {
        Error::from(ScenarioError::Key {
            path: PathBuf::from("--runs"),
            key: key.into(),
            reason,
        })
    };
    if dirs.is_empty() || dirs.len() > MAX_RUNS {
        return Err(bad(
            "--runs",
            format!("give 1 to {MAX_RUNS} run folders, got {}", dirs.len()),
        ));
    }
    if let Some(b) = band_m.filter(|b| !(b.is_finite() && *b > 0.0)) {
        return Err(bad(
            "--band-m",
            format!("the recovery band must be a positive length in m, got {b}"),
        ));
    }
    let runs = dirs.iter().map(|d| read(d)).collect::<Result<Vec<_>, Error>>()?;
    let first = &runs[0];
    for r in &runs[1..] {
        if r.summary.scenario != first.summary.scenario || r.metrics.window_s != first.metrics.window_s {
            return Err(bad(
                "--runs",
                format!(
                    "{} flew `{}` over [{}, {}] s, {} flew `{}` over [{}, {}] s: only runs of one scenario \
                     and metric window are ranked together",
                    first.dir.display(),
                    first.summary.scenario,
                    first.metrics.window_s[0],
                    first.metrics.window_s[1],
                    r.dir.display(),
                    r.summary.scenario,
                    r.metrics.window_s[0],
                    r.metrics.window_s[1]
                ),
            ));
        }
    }
    let band = band_of(first, band_m);
    let window_s = first.metrics.window_s;
    let mut labels: Vec<String> = runs.iter().map(|r| r.summary.controller.clone()).collect();
    spec::distinct(&mut labels);
    let entries: Vec<Entry> = runs
        .iter()
        .zip(&labels)
        .map(|(r, label)| {
            Entry::of(
                Flight {
                    controller: label,
                    status: r.summary.status,
                    reason: r.summary.reason.as_deref(),
                    rmse: r.metrics.rmse,
                    recording: &r.recording,
                    faults: &r.scene.faults,
                    plant: &r.summary.plant,
                    collisions: r.summary.collisions.len(),
                    simulated_s: r.summary.simulated_s,
                    dir: &r.dir,
                },
                window_s,
                band,
            )
        })
        .collect();
    let scenario = first.summary.scenario.clone();
    let (comparison, sorted) = ranked(scenario.clone(), window_s, band, entries, runs.iter().collect());
    let mut onsets: Vec<plots::Onset> = Vec::new();
    for f in first.scene.faults.iter().filter(|f| f.onset_s.is_finite()) {
        match onsets.iter_mut().find(|o| o.t_s == f.onset_s) {
            Some(o) => o.label = format!("{}, {}", o.label, f.label),
            None => onsets.push(plots::Onset {
                t_s: f.onset_s,
                label: f.label.clone(),
            }),
        }
    }
    onsets.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
    let duration = first.summary.simulated_s;
    let short = window_s[1] - window_s[0] <= 0.8 * duration && window_s[1] > window_s[0];
    let marks = plots::Marks {
        onsets,
        zoom_s: short.then_some(window_s),
    };
    let title = format!("{scenario}, {} runs", sorted.len());
    let labels: Vec<&str> = comparison.entries.iter().map(|e| e.controller.as_str()).collect();
    let recordings: Vec<&Recording> = sorted.iter().map(|r| &r.recording).collect();
    std::fs::create_dir_all(out).map_err(|source| {
        Error::Sim(SimError::Output {
            path: out.to_path_buf(),
            source,
        })
    })?;
    write(&comparison, &labels, &recordings, out, &(marks, title))?;
    Ok(comparison)
}

/// The most run folders one `compare --runs` ranks.
pub const MAX_RUNS: usize = 64;
