//! `quadsim repro`: the paper's three simulations with the proposed and the baseline
//! controller, from the built-in scenario files, with `rmse.json`, `tables.md` and the
//! figures equivalent to the paper's Figs. 4 to 12.
//!
//! Each run is an ordinary run folder, `<out>/<scenario key>/<controller>[_rigid]/` (`log.csv`,
//! `log.columns.json`, `summary.json` with provenance, `scenario.toml`, `scene.json`), flown
//! through the [`Session`], so `quadsim render` replays it and `quadsim run` of its
//! `scenario.toml` repeats it bit for bit. The tables, `rmse.json`, `repro.json` and the
//! figures sit at the top of `<out>`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::error::{Error, SimError};
use crate::fault_scaling::FaultScale;
use crate::metrics::Metrics;
use crate::plots::{self, Marks, Series};
use crate::repro_manifest::{Manifest, ManifestRun, ReproStatus};
use crate::runner::{self, RunReport, Status};
use crate::scenario::{self, Override, Scenario};
use crate::session::{Job, Session};
use crate::summary::{FileStamp, write_json};
use crate::tables;

/// The paper's simulations: (key in `rmse.json`, built-in scenario, first figure number).
pub const PAPER_SCENARIOS: [(&str, &str, u32); 3] = [
    ("fault_free", "paper_fault_free", 4),
    ("sensor_fault", "paper_sensor_fault", 6),
    ("actuator_sensor_fault", "paper_actuator_sensor_fault", 9),
];

/// The controllers compared, in table order.
pub const CONTROLLERS: [&str; 2] = ["proposed", "baseline"];

/// Options of `quadsim repro`.
#[derive(Debug, Clone)]
pub struct ReproOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Scenario keys to run (empty: all three).
    pub scenarios: Vec<String>,
    /// Draw the PNG figures.
    pub plots: bool,
    /// Extra `--set` overrides applied to every scenario.
    pub overrides: Vec<Override>,
    /// Also fly every scenario in the rigid-body world ([`RIGID_OVERRIDES`]).
    pub rigid: bool,
    /// The airframe of the rigid-body runs (default: the paper's, [`paper_airframe`]); its
    /// faults and disturbance are scaled to it ([`crate::fault_scaling`]). Implies `rigid`.
    pub airframe: Option<PathBuf>,
}

/// What turns a paper scenario into its rigid-body twin: the paper's airframe URDF
/// (`urdf/paper_quad.urdf`), no ground (the paper's model has none), rotors already at the
/// hover speed (the paper's U1(0) = m g). The paper's additive actuator faults act there as a
/// body wrench, its disturbance d as the torque I d.
pub const RIGID_OVERRIDES: [&str; 3] = [
    "plant.kind=rigid",
    "plant.rigid.ground=false",
    "plant.rigid.start_at_hover_speed=true",
];

/// The paper's airframe, for the rigid runs.
pub fn paper_airframe() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/paper_quad.urdf")
}

/// One run of the reproduction.
#[derive(Debug)]
pub struct ReproRun {
    /// Scenario key (`sensor_fault`).
    pub scenario: String,
    /// The scenario as run.
    pub config: Scenario,
    /// Controller name.
    pub controller: String,
    /// Plant name (`paper` or `rigid`).
    pub plant: String,
    /// The run.
    pub report: RunReport,
    /// Its run folder (`log.csv`, `summary.json`, `scenario.toml`, `scene.json`).
    pub dir: PathBuf,
}

/// What `repro` produced.
#[derive(Debug)]
pub struct ReproOutput {
    /// Every run, scenario-major.
    pub runs: Vec<ReproRun>,
    /// The Markdown tables (also in `tables.md`).
    pub tables: String,
    /// Every file written.
    pub files: Vec<PathBuf>,
}

#[derive(Serialize)]
struct RunEntry<'a> {
    status: Status,
    #[serde(flatten)]
    metrics: &'a Metrics,
}

#[derive(Serialize)]
struct RmseFile<'a> {
    window_s: [f64; 2],
    scenarios: BTreeMap<&'a str, BTreeMap<&'a str, RunEntry<'a>>>,
    /// The same layout for the rigid-body runs (`--plant rigid`).
    #[serde(skip_serializing_if = "Option::is_none")]
    rigid_plant: Option<BTreeMap<&'a str, BTreeMap<&'a str, RunEntry<'a>>>>,
    /// The tie band of the verdicts ([`tables::TIE_BAND`]).
    tie_band: f64,
    /// Per scenario and axis: ratio baseline / proposed, verdict, the paper's ratio, flag.
    comparison: Comparisons<'a>,
    /// The same for the rigid-body runs.
    #[serde(skip_serializing_if = "Option::is_none")]
    rigid_comparison: Option<Comparisons<'a>>,
}

/// `comparison` of `rmse.json`: scenario, then axis.
type Comparisons<'a> = BTreeMap<&'a str, BTreeMap<&'static str, tables::AxisComparison>>;

/// The comparison of every scenario of `table` flown by both controllers.
fn comparisons<'a>(table: &BTreeMap<&'a str, BTreeMap<&'a str, RunEntry<'a>>>) -> Comparisons<'a> {
    table
        .iter()
        .filter_map(|(key, runs)| {
            let (p, b) = (runs.get("proposed")?, runs.get("baseline")?);
            Some((*key, tables::comparison(key, &p.metrics.rmse, &b.metrics.rmse)))
        })
        .collect()
}

/// Resolves the scenario keys to run; unknown keys are an input error.
fn selected(keys: &[String]) -> Result<Vec<(&'static str, &'static str, u32)>, Error> {
    if keys.is_empty() {
        return Ok(PAPER_SCENARIOS.to_vec());
    }
    keys.iter()
        .map(|k| {
            PAPER_SCENARIOS
                .iter()
                .find(|(key, file, _)| key == k || file == k)
                .copied()
                .ok_or_else(|| {
                    Error::from(crate::ScenarioError::NotFound {
                        name: k.clone(),
                        known: PAPER_SCENARIOS.map(|p| p.0).join(", "),
                    })
                })
        })
        .collect()
}

/// The run folder of one run, relative to the output folder: `<key>/<controller>[_rigid]`.
pub fn run_folder(key: &str, controller: &str, rigid: bool) -> PathBuf {
    let suffix = if rigid { "_rigid" } else { "" };
    Path::new(key).join(format!("{controller}{suffix}"))
}

fn run_one(
    session: &Session<'_>,
    (key, builtin, controller, rigid): (&str, &str, &str, bool),
    opts: &ReproOptions,
) -> Result<ReproRun, Error> {
    let mut overrides = opts.overrides.clone();
    overrides.push(format!("controller.kind={controller}").parse()?);
    let airframe = opts.airframe.clone().unwrap_or_else(paper_airframe);
    if rigid {
        for o in RIGID_OVERRIDES {
            overrides.push(o.parse()?);
        }
        overrides.push(format!("airframe={}", airframe.display()).parse()?);
    }
    let (mut config, _) = scenario::load(builtin, &overrides)?;
    // The plant holds no fault table: faults scaled here act through `config` in the run.
    if rigid && opts.airframe.is_some() {
        let info = runner::build_plant(&config)?.info;
        let mut o = overrides.clone();
        o.push(format!("airframe={}", paper_airframe().display()).parse()?);
        let reference = runner::build_plant(&scenario::load(builtin, &o)?.0)?.info;
        FaultScale::between(&reference, &info).apply(&mut config);
    }
    let dir = opts.out.join(run_folder(key, controller, rigid));
    let job = Job {
        scenario: &config,
        source: builtin,
        overrides: &overrides,
        dir: &dir,
        record: true,
    };
    let report = session.run_job(&job, &mut [])?.report;
    Ok(ReproRun {
        scenario: key.to_string(),
        config,
        controller: controller.to_string(),
        plant: report.plant.clone(),
        report,
        dir,
    })
}

fn draw(runs: &[&ReproRun], first_fig: u32, key: &str, out: &Path) -> Result<Vec<PathBuf>, Error> {
    let Some(first) = runs.first() else {
        return Ok(Vec::new());
    };
    let series: Vec<Series<'_>> = runs
        .iter()
        .map(|r| Series {
            label: &r.controller,
            recording: &r.report.recording,
        })
        .collect();
    let title = plots::scenario_title(&first.config);
    let marks = Marks::of(&first.config);
    let mut files = Vec::new();
    let mut fig = first_fig;
    let mut next = |name: &str| {
        let p = out.join(format!("fig{fig:02}_{name}_{key}.png"));
        fig += 1;
        p
    };
    let p = next("tracking");
    plots::tracking_with(&p, &format!("Tracking, {title}"), &series, &marks)?;
    files.push(p);
    let p = next("inputs");
    plots::inputs_with(&p, &format!("Applied inputs, {title}"), &series, &marks)?;
    files.push(p);
    let proposed = runs.iter().find(|r| r.controller == "proposed");
    if let Some(r) = proposed.filter(|r| !r.config.faults.sensor.is_empty()) {
        let p = next("sensor_fault_estimation");
        plots::sensor_faults(
            &p,
            &format!("Sensor-fault estimation, {title}"),
            &r.report.recording,
            &marks,
        )?;
        files.push(p);
    }
    if let Some(r) = proposed.filter(|r| !r.config.faults.actuator.is_empty()) {
        let p = next("actuator_fault_estimation");
        plots::actuator_faults(
            &p,
            &format!("Actuator-fault estimation, {title}"),
            &r.report.recording,
            &marks,
        )?;
        files.push(p);
    }
    Ok(files)
}

/// Runs the reproduction through `session`: every selected scenario with both controllers (in
/// parallel threads, each into its run folder), then writes `rmse.json`, `tables.md`, the
/// figures and `repro.json` into `opts.out`.
pub fn repro(session: &Session<'_>, opts: &ReproOptions) -> Result<ReproOutput, Error> {
    let chosen = selected(&opts.scenarios)?;
    std::fs::create_dir_all(&opts.out).map_err(|source| SimError::Output {
        path: opts.out.clone(),
        source,
    })?;
    let rigid = opts.rigid || opts.airframe.is_some();
    let mut manifest = Manifest {
        status: ReproStatus::Running,
        quadsim_version: env!("CARGO_PKG_VERSION"),
        overrides: opts.overrides.iter().map(|o| o.arg.clone()).collect(),
        airframe: rigid.then(|| FileStamp::of(&opts.airframe.clone().unwrap_or_else(paper_airframe))),
        runs: Vec::new(),
    };
    manifest.write(&opts.out)?;
    let plants: &[bool] = if rigid { &[false, true] } else { &[false] };
    let jobs: Vec<(&str, &str, &str, bool)> = chosen
        .iter()
        .flat_map(|(k, b, _)| {
            plants
                .iter()
                .flat_map(move |r| CONTROLLERS.iter().map(move |c| (*k, *b, *c, *r)))
        })
        .collect();
    let quiet = session.with_progress(crate::progress::Progress::Quiet);
    let runs = crate::session::in_threads(&jobs, &opts.out, |job| run_one(&quiet, *job, opts))?;
    let mut files: Vec<PathBuf> = runs
        .iter()
        .flat_map(|r| crate::session::RUN_FOLDER_FILES.map(|f| r.dir.join(f)))
        .collect();

    let window_s = runs.first().map_or([40.0, 100.0], |r| r.report.metrics.window_s);
    let mut scenarios: BTreeMap<&str, BTreeMap<&str, RunEntry<'_>>> = BTreeMap::new();
    let mut rigid_plant: BTreeMap<&str, BTreeMap<&str, RunEntry<'_>>> = BTreeMap::new();
    for r in &runs {
        let table = if r.plant == "rigid" {
            &mut rigid_plant
        } else {
            &mut scenarios
        };
        table.entry(&r.scenario).or_default().insert(
            &r.controller,
            RunEntry {
                status: r.report.status,
                metrics: &r.report.metrics,
            },
        );
    }
    let rmse_path = opts.out.join("rmse.json");
    write_json(
        &rmse_path,
        &RmseFile {
            window_s,
            tie_band: tables::TIE_BAND,
            comparison: comparisons(&scenarios),
            rigid_comparison: rigid.then(|| comparisons(&rigid_plant)),
            scenarios,
            rigid_plant: rigid.then_some(rigid_plant),
        },
    )?;
    files.push(rmse_path);

    let tables = tables::render(&runs);
    let tables_path = opts.out.join("tables.md");
    crate::output::write_atomic(&tables_path, tables.as_bytes())?;
    files.push(tables_path);

    if opts.plots {
        for (key, _, fig) in &chosen {
            let these: Vec<&ReproRun> = runs
                .iter()
                .filter(|r| r.scenario == *key && r.plant == "paper")
                .collect();
            files.extend(draw(&these, *fig, key, &opts.out)?);
            let rigid: Vec<&ReproRun> = runs
                .iter()
                .filter(|r| r.scenario == *key && r.plant == "rigid")
                .collect();
            if let Some(first) = rigid.first() {
                let series: Vec<Series<'_>> = rigid
                    .iter()
                    .map(|r| Series {
                        label: &r.controller,
                        recording: &r.report.recording,
                    })
                    .collect();
                let p = opts.out.join(format!("rigid_tracking_{key}.png"));
                let title = format!("Tracking, {}", plots::scenario_title(&first.config));
                plots::tracking_with(&p, &title, &series, &Marks::of(&first.config))?;
                files.push(p);
            }
        }
    }
    let relative = |r: &ReproRun, file: &str| {
        run_folder(&r.scenario, &r.controller, r.plant == "rigid")
            .join(file)
            .to_string_lossy()
            .into_owned()
    };
    manifest.runs = runs
        .iter()
        .map(|r| ManifestRun {
            scenario: r.scenario.clone(),
            controller: r.controller.clone(),
            plant: r.plant.clone(),
            status: r.report.status,
            log: relative(r, "log.csv"),
            resolved_scenario: relative(r, "scenario.toml"),
        })
        .collect();
    manifest.status = ReproStatus::Completed;
    manifest.write(&opts.out)?;
    files.push(opts.out.join(crate::repro_manifest::FILE));
    Ok(ReproOutput { runs, tables, files })
}
