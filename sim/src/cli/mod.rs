//! The `quadsim` command line, as a library so that a downstream binary with its own
//! controllers is `fn main() -> ExitCode { crate::cli::main_with(registry) }`.
//!
//! Exit codes: 0 success; 1 a run failed (status `error`) or output could not be written; 2 bad
//! input (scenario, override, airframe, controller configuration, command line); 3 the vehicle
//! crashed or the state diverged (log and summary complete); 128 + the signal's number when
//! interrupted, 130 by SIGINT, 143 by SIGTERM (log readable, summary says `interrupted` and its
//! reason names the signal).

#[cfg(feature = "live")]
mod live;

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

use clap::{Parser, Subcommand};
use quadsim_controllers::registry::Registry;

use crate::progress::Progress;
use crate::replay::VideoArgs;
use crate::repro::{self, ReproOptions};
use crate::runner::{self, Status};
use crate::scenario::{self, Override};
use crate::session::{self, Job, Session};
use crate::{Error, SimError, plots};

/// Set by SIGINT or SIGTERM; runs end with status `interrupted` at their next control step.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// The number of the signal that set [`INTERRUPTED`] (0: none yet).
static SIGNAL: AtomicI32 = AtomicI32::new(0);

/// Installs the SIGINT/SIGTERM handlers once: the first signal stops the runs (exit code
/// 128 + its number once they have ended), a second one exits at once with that code.
fn install_signal_handler() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            // SAFETY: the handler only touches atomics and calls `_exit`, both async-signal-safe.
            let _ = unsafe {
                signal_hook::low_level::register(sig, move || {
                    if INTERRUPTED.swap(true, Ordering::SeqCst) {
                        signal_hook::low_level::exit(128 + sig);
                    }
                    SIGNAL.store(sig, Ordering::SeqCst);
                })
            };
        }
    });
}

/// 128 + the number of the signal that interrupted the process (130, SIGINT's, if unknown).
fn interrupted_exit_code() -> i32 {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => 130,
        sig => 128 + sig,
    }
}

#[derive(Parser)]
#[command(
    name = "quadsim",
    version,
    about = "Fault-tolerant quadrotor control simulator",
    long_about = "Fault-tolerant quadrotor control simulator. Without a subcommand it runs the main job: the \
                  flagship scenario flown by the proposed and the baseline controller, with logs, plots, a metrics \
                  table and a side-by-side video in renders/main.",
    args_conflicts_with_subcommands = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    main: MainJobArgs,
}

/// Options of the main job (`quadsim` without a subcommand).
#[derive(clap::Args)]
struct MainJobArgs {
    /// Output folder of the main job.
    #[arg(long, default_value = "renders/main")]
    out: PathBuf,
    /// Override a key of the flagship scenario (e.g. `duration=10` for a short try).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Comma-separated controllers to fly side by side (1 to 4 registered names).
    #[arg(long, value_delimiter = ',', default_value = "proposed,baseline")]
    controllers: Vec<String>,
    #[command(flatten)]
    video: VideoArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Run one scenario (a file, or a built-in name such as `paper_sensor_fault`).
    Run {
        /// Scenario file or built-in name.
        scenario: String,
        /// Output folder (default: renders/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a scenario key, e.g. `--set controller.kind=baseline`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Skip the PNG figures.
        #[arg(long)]
        no_plots: bool,
        /// Render a video of the run (renders/<name>/video.mp4) after it.
        #[arg(long)]
        render: bool,
        #[command(flatten)]
        video: VideoArgs,
        #[cfg(feature = "live")]
        #[command(flatten)]
        live: live::LiveArgs,
    },
    /// Serve a finished run's log.mcap over the Foxglove WebSocket protocol, as `run --live`
    /// does while a run flies (a fleet's folder serves every vehicle).
    #[cfg(feature = "live")]
    Watch {
        /// The run's folder (with log.mcap).
        run_dir: PathBuf,
        #[command(flatten)]
        serve: live::ServeArgs,
    },
    /// Render a finished run (its scene.json and log.csv) as a video, without simulating.
    Render {
        /// The run's folder.
        run_dir: PathBuf,
        /// A second run's folder, shown side by side on the same clock.
        #[arg(long)]
        beside: Option<PathBuf>,
        #[command(flatten)]
        output: crate::replay::RenderOutArgs,
        #[command(flatten)]
        video: VideoArgs,
        /// Time the video against a bare wgpu loop drawing the same scenes on the same adapter
        /// (before and after it) and print both frame rates, their CPU times and the ratio.
        #[arg(long)]
        bench: bool,
    },
    /// Validate a scenario without running it.
    Check {
        /// Scenario file or built-in name.
        scenario: String,
        /// Override a scenario key.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Print the resolved scenario (every key after defaults and overrides) as TOML.
        #[arg(long)]
        print: bool,
    },
    /// Reproduce the paper's simulations (Tables 3, 4 and Figs. 4 to 12).
    Repro {
        /// Output folder.
        #[arg(long, default_value = "renders/repro")]
        out: PathBuf,
        /// Only this scenario (fault_free, sensor_fault, actuator_sensor_fault); repeatable.
        #[arg(long)]
        scenario: Vec<String>,
        /// Override a key of every scenario.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Skip the PNG figures.
        #[arg(long)]
        no_plots: bool,
        /// `rigid`: also fly every scenario in the rigid-body world (paper airframe URDF) and
        /// show both plants side by side.
        #[arg(long, value_enum, default_value = "paper")]
        plant: ReproPlant,
        /// Airframe URDF of the rigid-body runs (faults and disturbance scaled to it; implies
        /// `--plant rigid`).
        #[arg(long)]
        airframe: Option<PathBuf>,
        /// Render each scenario's proposed and baseline runs side by side (video_<scenario>.mp4).
        #[arg(long)]
        render: bool,
        #[command(flatten)]
        video: VideoArgs,
    },
    /// Observer gains L0, K1, K2 and Gamma for an airframe, with their stability certificate.
    Gains {
        /// Airframe URDF.
        airframe: PathBuf,
        /// Control rate, Hz.
        #[arg(long, default_value_t = 400.0)]
        control_hz: f64,
        /// Also write the report to this file.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Fly one scenario with several controllers (same seed, wind and faults) and rank them, or
    /// rank run folders flown before (`--runs DIR DIR ...`).
    Compare {
        /// Scenario file or built-in name.
        #[arg(required_unless_present = "runs")]
        scenario: Option<String>,
        /// Comma-separated controllers (1 to 6): registered names (`proposed,baseline,pid`) or
        /// external programs with a label, `external:LABEL=COMMAND` (COMMAND split at spaces; a
        /// first word ending in `.py` runs under python3), e.g.
        /// `geometric,external:se3=controllers/examples/se3.py`.
        #[arg(long, value_delimiter = ',', required_unless_present = "runs")]
        controllers: Vec<String>,
        /// Rank these run folders (each with summary.json, scene.json, log.csv) instead of
        /// flying: the runs of one scenario, from `quadsim run` or an earlier comparison.
        #[arg(long, num_args = 1.., value_name = "DIR", conflicts_with_all = ["scenario", "controllers", "set"])]
        runs: Vec<PathBuf>,
        /// Output folder (default: renders/compare_<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a scenario key for every run.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Recovery band: the position error must come back within this much of its pre-fault
        /// level after a fault, m (default: the scenario's `metrics.recovery_band_m`, 0.1)
        #[arg(long, value_name = "M", alias = "tolerance-m", allow_negative_numbers = true)]
        band_m: Option<f64>,
        /// Render every run side by side on one clock (video.mp4 in the output folder).
        #[arg(long)]
        render: bool,
        #[command(flatten)]
        video: VideoArgs,
    },
    /// Monte Carlo campaign: `campaign FILE` flies it, `campaign merge DIR...` merges shards.
    Campaign(crate::campaign::cli::CampaignCommand),
    /// Fault-tolerance benchmark: `bench SUITE` scores controllers on a suite's stress axes
    /// (assets/bench/ftc-v1.toml), `bench merge DIR...` merges shards.
    Bench(crate::bench::cli::BenchCommand),
    /// List the registered controllers.
    Controllers,
    /// List the built-in scenarios with their descriptions.
    Scenarios,
    /// Print the JSON Schema of scenario files (docs/scenario.schema.json), or with
    /// `--markdown` the key reference (docs/scenario-reference.md).
    Schema {
        /// Print the Markdown key reference instead of the schema.
        #[arg(long)]
        markdown: bool,
    },
}

/// Runs the prepared job while a second thread renders it from the rows the run sends (the
/// simulation never waits for the rasterizer). The video options were checked before.
#[cfg(feature = "render")]
fn run_and_render(
    prepared: session::Prepared<'_>,
    vopts: &crate::replay::VideoOptions,
    mp4: &std::path::Path,
) -> Result<session::Done, Failure> {
    let scene = prepared.scene.clone();
    let (tx, rx) = std::sync::mpsc::channel();
    let (done, video) = std::thread::scope(|s| {
        let renderer = s.spawn(|| crate::replay::render_live(&scene, rx, vopts, mp4));
        let done = {
            let mut sink = crate::replay::LiveSink(tx);
            prepared.run(&mut [&mut sink])
        };
        let video = renderer.join().unwrap_or_else(|_| {
            Err(Error::Render {
                path: mp4.to_path_buf(),
                source: "the render thread panicked".into(),
            })
        });
        (done, video)
    });
    let done = done?;
    let r = video?;
    outln!(
        "video: {} ({} frames of {}x{} at {} frames/s, rendered alongside the run in {:.1} s on {})",
        mp4.display(),
        r.frames,
        vopts.width,
        vopts.height,
        vopts.fps,
        r.wall_s,
        r.adapter
    );
    Ok(done)
}

/// Renders runs (folders with scene.json and log.csv) side by side into `mp4`.
#[cfg(feature = "render")]
fn render_dirs(dirs: &[PathBuf], v: &VideoArgs, mp4: &std::path::Path) -> Result<(), Failure> {
    render_or_bench_dirs(dirs, v, mp4, false)
}

/// [`render_dirs`], or with `bench` the video timed against a bare wgpu loop
/// ([`crate::replay::bench_video`]).
#[cfg(feature = "render")]
fn render_or_bench_dirs(dirs: &[PathBuf], v: &VideoArgs, mp4: &std::path::Path, bench: bool) -> Result<(), Failure> {
    let mut loaded = Vec::new();
    for d in dirs {
        let scene = crate::scene::SceneDescription::read(&d.join("scene.json"))?;
        if !scene.vehicles.is_empty() {
            if dirs.len() > 1 || bench {
                return Err(Failure::Input(anyhow::anyhow!(
                    "{}: a fleet run (several vehicles) is rendered on its own: not beside other runs, nor as a benchmark",
                    d.display()
                )));
            }
            return render_fleet_dir(d, scene, v, mp4);
        }
        let (log, cut, csv) = crate::run_log::read_run_log(d)?;
        let summary = crate::files::read_text(&d.join("summary.json"), crate::limits::MAX_SUMMARY_BYTES)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
        let status = summary
            .as_ref()
            .and_then(|v| v["status"].as_str())
            .unwrap_or("unknown")
            .to_string();
        if let Some(w) = truncation_warning(&csv, &log, cut, summary.as_ref()) {
            eprintln!("warning: {w}");
        }
        loaded.push((scene, log, status));
    }
    let base = loaded.first().map(|(s, _, _)| s.video.clone()).unwrap_or_default();
    let opts = v.options(&base, mp4).map_err(|e| Failure::Input(e.into()))?;
    let views: Vec<crate::replay::RunView<'_>> = loaded
        .iter()
        .map(|(scene, log, status)| crate::replay::RunView {
            scene,
            log,
            status: status.clone(),
        })
        .collect();
    if bench {
        return print_bench(&crate::replay::bench_video(&views, &opts, mp4)?, &opts);
    }
    eprintln!("rendering {} ...", mp4.display());
    let r = crate::replay::render_video(&views, &opts, mp4)?;
    outln!(
        "video: {} ({} frames of {}x{} at {} frames/s, {:.1} s on {})",
        mp4.display(),
        r.frames,
        opts.width,
        opts.height,
        opts.fps,
        r.wall_s,
        r.adapter
    );
    if let Some(g) = &opts.gif {
        outln!("gif: {}", g.display());
    }
    Ok(())
}

/// Renders the fleet run in `dir` (its top-level `scene.json` is `world`) into `mp4`: every
/// vehicle in one view.
#[cfg(feature = "render")]
fn render_fleet_dir(
    dir: &std::path::Path,
    world: crate::scene::SceneDescription,
    v: &VideoArgs,
    mp4: &std::path::Path,
) -> Result<(), Failure> {
    let run = crate::replay::FleetRun::read(dir, world)?;
    for w in run.vehicles.iter().flat_map(|v| &v.warnings) {
        eprintln!("warning: {w}");
    }
    let opts = v.options(&run.world.video, mp4).map_err(|e| Failure::Input(e.into()))?;
    eprintln!("rendering {} ...", mp4.display());
    let r = crate::replay::render_fleet(&run, &opts, mp4)?;
    outln!(
        "video: {} ({} frames of {}x{} at {} frames/s, {} vehicles, {:.1} s on {})",
        mp4.display(),
        r.frames,
        opts.width,
        opts.height,
        opts.fps,
        run.vehicles.len(),
        r.wall_s,
        r.adapter
    );
    if let Some(g) = &opts.gif {
        outln!("gif: {}", g.display());
    }
    Ok(())
}

/// What to tell the user about a log that ends before its run did: a partial last line was
/// dropped (`cut`), or the last row is well before the time `summary.json` says was flown.
#[cfg(feature = "render")]
fn truncation_warning(
    csv: &std::path::Path,
    log: &crate::log::Recording,
    cut: bool,
    summary: Option<&serde_json::Value>,
) -> Option<String> {
    let t = log.column("t")?;
    let last = *t.last()?;
    // One row period (the last two rows), so that the last row a step before the end is whole.
    let period = if t.len() >= 2 { last - t[t.len() - 2] } else { 0.0 };
    let flown = summary.and_then(|v| v["simulated_s"].as_f64());
    let short = flown.filter(|f| *f > last + 1.5 * period + 1e-9);
    if !cut && short.is_none() {
        return None;
    }
    let partial = if cut {
        "its last line is incomplete (left out); "
    } else {
        ""
    };
    let why = match short {
        Some(f) => format!("{partial}it ends at t = {last} s, but summary.json says the run flew {f} s"),
        None => format!("{partial}it ends at t = {last} s"),
    };
    Some(format!(
        "{}: the log is truncated: {why}; the video shows the logged {last} s",
        csv.display()
    ))
}

#[cfg(not(feature = "render"))]
fn no_render() -> Failure {
    Failure::Input(anyhow::anyhow!(
        "this quadsim was built without the `render` feature (cargo build --features render)"
    ))
}

/// Prints what `quadsim render --bench` measured.
#[cfg(feature = "render")]
fn print_bench(b: &crate::replay::VideoBench, opts: &crate::replay::VideoOptions) -> Result<(), Failure> {
    let cpu = |p: &crate::replay::Phase| match p.cpu_s {
        Some(c) => format!(", CPU {c:.1} s = {:.1} ms/frame", 1e3 * c / b.frames.max(1) as f64),
        None => String::new(),
    };
    outln!(
        "bench: {} frames of {} pane(s) of {}x{} on {}, load average {}",
        b.frames,
        b.panes,
        b.pane.0,
        b.pane.1,
        b.adapter,
        std::fs::read_to_string("/proc/loadavg").map_or_else(|_| "unknown".into(), |l| l.trim().to_string())
    );
    for (name, p) in [("bare loop (before)", &b.bare[0]), ("bare loop (after) ", &b.bare[1])] {
        outln!(
            "  {name}: {:6.1} frames/s ({:.1} s{})",
            p.fps(b.frames),
            p.wall_s,
            cpu(p)
        );
    }
    outln!(
        "  video {}x{}{}: {:6.1} frames/s ({:.1} s{})",
        opts.width,
        opts.height,
        if opts.gif.is_some() { " + GIF" } else { "" },
        b.video.fps(b.frames),
        b.video.wall_s,
        cpu(&b.video)
    );
    outln!("  ratio video / bare loop: {:.2}x", b.ratio());
    Ok(())
}

#[cfg(not(feature = "render"))]
fn render_dirs(_: &[PathBuf], _: &VideoArgs, _: &std::path::Path) -> Result<(), Failure> {
    Err(no_render())
}

#[cfg(not(feature = "render"))]
fn render_or_bench_dirs(_: &[PathBuf], _: &VideoArgs, _: &std::path::Path, _: bool) -> Result<(), Failure> {
    Err(no_render())
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ReproPlant {
    Paper,
    Rigid,
}

fn overrides(set: &[String]) -> Result<Vec<Override>, Error> {
    set.iter().map(|s| s.parse::<Override>().map_err(Error::from)).collect()
}

/// Failure of a command: an input error (exit 2), a crashed vehicle or diverged state (exit 3:
/// the run itself went as it should, its log and summary are complete), an interrupted run
/// (exit 130) or anything else (exit 1).
enum Failure {
    Input(anyhow::Error),
    Run(anyhow::Error),
    Crashed(String),
    Interrupted(String),
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        if e.is_input_error() {
            Failure::Input(e.into())
        } else {
            Failure::Run(e.into())
        }
    }
}

impl From<SimError> for Failure {
    fn from(e: SimError) -> Self {
        Error::from(e).into()
    }
}

/// The output folder of a run: `--out`, or `renders/<scenario name>` (the name must then be a
/// plain folder name).
fn run_folder(sc: &scenario::Scenario, out: Option<PathBuf>) -> Result<PathBuf, Failure> {
    match out {
        Some(o) => Ok(o),
        None => {
            crate::output::check_name(&sc.name).map_err(|reason| {
                Failure::Input(
                    SimError::from(crate::ScenarioError::Key {
                        path: sc.source.clone(),
                        key: "name".into(),
                        reason: format!("{reason} (it names the output folder renders/<name>; or give --out)"),
                    })
                    .into(),
                )
            })?;
            Ok(PathBuf::from("renders").join(&sc.name))
        }
    }
}

/// The exit status a finished run maps to.
fn run_outcome(report: &runner::RunReport) -> Result<(), Failure> {
    let reason = report.reason.clone().unwrap_or_default();
    match report.status {
        Status::Completed => Ok(()),
        Status::Crashed | Status::Diverged => Err(Failure::Crashed(format!("{}: {reason}", report.status.as_str()))),
        Status::Interrupted => Err(Failure::Interrupted(reason)),
        Status::Error | Status::Running => Err(Failure::Run(anyhow::anyhow!(
            "run {}: {reason}",
            report.status.as_str()
        ))),
    }
}

fn run_scenario(
    session: &Session<'_>,
    name: &str,
    out: Option<PathBuf>,
    set: &[String],
    no_plots: bool,
    render: Option<&VideoArgs>,
) -> Result<(), Failure> {
    let overrides = overrides(set)?;
    let (sc, _) = scenario::load(name, &overrides).map_err(SimError::from)?;
    // What the airframe file says that is not flown (an `arm` that disagrees with the rotors).
    if let Some(urdf) = flown_urdf(&sc) {
        airframe_warnings(urdf);
    }
    let out = run_folder(&sc, out)?;
    let job = Job {
        scenario: &sc,
        source: name,
        overrides: &overrides,
        dir: &out,
        record: !no_plots,
    };
    install_signal_handler();
    if !sc.vehicles.is_empty() {
        return run_fleet_scenario(session, &job, no_plots, render);
    }
    let done = match render {
        None => session.run_job(&job, &mut [])?,
        Some(v) => render_with_run(session, &job, v, &out)?,
    };
    let report = &done.report;
    if !no_plots && !report.recording.is_empty() {
        let series = [plots::Series {
            label: &report.controller,
            recording: &report.recording,
        }];
        let title = plots::scenario_title(&sc);
        let marks = plots::Marks::of(&sc);
        // The two figures side by side, one per core.
        let (tracking, inputs) = (done.dir.file("tracking.png"), done.dir.file("inputs.png"));
        std::thread::scope(|s| {
            let t = s.spawn(|| plots::tracking_with(&tracking, &title, &series, &marks).map(|_| ()));
            let i = plots::inputs_with(&inputs, &title, &series, &marks).map(|_| ());
            let t = t.join().unwrap_or_else(|_| {
                Err(crate::error::Error::Plot {
                    path: tracking.clone(),
                    reason: "the plotting thread panicked".into(),
                })
            });
            i.and(t)
        })?;
    }
    let m = &report.metrics;
    outln!(
        "{}: {} after {:.2} s simulated in {:.3} s ({:.0}x real time)",
        sc.name,
        report.status.as_str(),
        report.simulated_s,
        report.wall_s,
        report.simulated_s / report.wall_s.max(1e-12)
    );
    if report.status == Status::Completed {
        outln!(
            "RMSE over [{}, {}] s: x {:.3e} m, y {:.3e} m, z {:.3e} m, roll {:.3e} rad, pitch {:.3e} rad, yaw {:.3e} rad",
            m.window_s[0],
            m.window_s[1],
            m.rmse.x,
            m.rmse.y,
            m.rmse.z,
            m.rmse.roll,
            m.rmse.pitch,
            m.rmse.yaw
        );
    }
    if sc.log.mode != scenario::LogMode::Summary {
        outln!("log: {}", done.dir.file("log.csv").display());
    }
    outln!("summary: {}", done.dir.file("summary.json").display());
    run_outcome(report)
}

/// `quadsim run` of a scenario with `[[vehicles]]`: one folder per vehicle, a line per vehicle.
fn run_fleet_scenario(
    session: &Session<'_>,
    job: &Job<'_>,
    no_plots: bool,
    render: Option<&VideoArgs>,
) -> Result<(), Failure> {
    let sc = job.scenario;
    if let Ok(views) = sc.vehicle_views() {
        fleet_airframe_warnings(&views);
    }
    let done = crate::fleet_run::run_fleet_job(session, job)?;
    if !no_plots && done.reports.iter().all(|r| !r.recording.is_empty()) {
        let series: Vec<plots::Series<'_>> = done
            .reports
            .iter()
            .zip(&sc.vehicles)
            .map(|(r, v)| plots::Series {
                label: &v.name,
                recording: &r.recording,
            })
            .collect();
        let mut marks = plots::Marks::of(sc);
        for (view, v) in done.views.iter().zip(&sc.vehicles) {
            marks
                .onsets
                .extend(plots::Marks::of(view).onsets.into_iter().map(|mut o| {
                    o.label = format!("{}: {}", v.name, o.label);
                    o
                }));
        }
        marks.onsets.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));
        let title = plots::scenario_title(sc);
        plots::tracking_with(&done.dir.file("tracking.png"), &title, &series, &marks)?;
        plots::inputs_with(&done.dir.file("inputs.png"), &title, &series, &marks)?;
    }
    for (r, v) in done.reports.iter().zip(&sc.vehicles) {
        let m = &r.metrics;
        let how = match r.status {
            Status::Completed => format!(
                "completed, RMSE x {:.3e} y {:.3e} z {:.3e} m",
                m.rmse.x, m.rmse.y, m.rmse.z
            ),
            s => format!(
                "{} at {:.2} s: {}",
                s.as_str(),
                r.simulated_s,
                r.reason.as_deref().unwrap_or("")
            ),
        };
        outln!("{}/{} ({}): {how}", sc.name, v.name, r.controller);
    }
    let (simulated_s, wall_s) = (
        done.reports.iter().map(|r| r.simulated_s).fold(0.0, f64::max),
        done.reports.first().map_or(0.0, |r| r.wall_s),
    );
    outln!(
        "{}: {} vehicles, {} after {simulated_s:.2} s simulated in {wall_s:.3} s ({:.0}x real time)",
        sc.name,
        done.reports.len(),
        done.status.as_str(),
        simulated_s / wall_s.max(1e-12)
    );
    outln!("vehicles: {}", done.dir.file("vehicles").display());
    outln!("summary: {}", done.dir.file("summary.json").display());
    if let Some(v) = render {
        render_fleet(&done, v)?;
    }
    let worst = done.reports.iter().find(|r| r.status == done.status);
    match worst {
        Some(r) => run_outcome(r),
        None => Ok(()),
    }
}

/// The video of a fleet run, from its folder (`video.mp4` in it).
#[cfg(feature = "render")]
fn render_fleet(done: &crate::fleet_run::FleetDone, v: &VideoArgs) -> Result<(), Failure> {
    let world = crate::scene::SceneDescription::read(&done.dir.file("scene.json"))?;
    render_fleet_dir(done.dir.path(), world, v, &done.dir.file("video.mp4"))
}

#[cfg(not(feature = "render"))]
fn render_fleet(_: &crate::fleet_run::FleetDone, _: &VideoArgs) -> Result<(), Failure> {
    Err(no_render())
}

#[cfg(feature = "render")]
fn render_with_run(
    session: &Session<'_>,
    job: &Job<'_>,
    v: &VideoArgs,
    out: &std::path::Path,
) -> Result<session::Done, Failure> {
    let mp4 = out.join("video.mp4");
    let vopts = v
        .options(&job.scenario.video, &mp4)
        .map_err(|e| Failure::Input(e.into()))?;
    let prepared = session.prepare(job)?;
    run_and_render(prepared, &vopts, &mp4)
}

#[cfg(not(feature = "render"))]
fn render_with_run(_: &Session<'_>, _: &Job<'_>, _: &VideoArgs, _: &std::path::Path) -> Result<session::Done, Failure> {
    Err(no_render())
}

/// Renders the paper plant's proposed and baseline runs of each scenario side by side.
#[cfg(feature = "render")]
fn render_repro(res: &repro::ReproOutput, out: &std::path::Path, v: &VideoArgs) -> Result<(), Failure> {
    let mut keys: Vec<&str> = res.runs.iter().map(|r| r.scenario.as_str()).collect();
    keys.dedup();
    for key in keys {
        let runs: Vec<&repro::ReproRun> = res
            .runs
            .iter()
            .filter(|r| r.scenario == key && r.plant == "paper")
            .collect();
        let scenes = runs
            .iter()
            .map(|r| crate::scene::SceneDescription::of(&r.config, &r.controller, &r.plant))
            .collect::<Result<Vec<_>, _>>()?;
        let views: Vec<crate::replay::RunView<'_>> = runs
            .iter()
            .zip(&scenes)
            .map(|(r, scene)| crate::replay::RunView {
                scene,
                log: &r.report.recording,
                status: format!("{:?}", r.report.status).to_lowercase(),
            })
            .collect();
        let mp4 = out.join(format!("video_{key}.mp4"));
        let base = scenes.first().map(|s| s.video.clone()).unwrap_or_default();
        let opts = v.options(&base, &mp4).map_err(|e| Failure::Input(e.into()))?;
        eprintln!("rendering {} ...", mp4.display());
        let rep = crate::replay::render_video(&views, &opts, &mp4)?;
        outln!("video: {} ({} frames, {:.1} s)", mp4.display(), rep.frames, rep.wall_s);
    }
    Ok(())
}

#[cfg(not(feature = "render"))]
fn render_repro(_: &repro::ReproOutput, _: &std::path::Path, _: &VideoArgs) -> Result<(), Failure> {
    Err(no_render())
}

fn run_repro(session: &Session<'_>, opts: ReproOptions, render: Option<&VideoArgs>) -> Result<(), Failure> {
    eprintln!("quadsim repro: running the paper's scenarios with the proposed and the baseline controller ...");
    let res = repro::repro(session, &opts)?;
    outln!("{}", res.tables);
    for r in &res.runs {
        outln!(
            "{:<22} {:<9} {:<6} {:?}, {:.0}x real time",
            r.scenario,
            r.controller,
            r.plant,
            r.report.status,
            r.report.simulated_s / r.report.wall_s.max(1e-12)
        );
    }
    outln!("wrote {} files to {}", res.files.len(), opts.out.display());
    if let Some(v) = render {
        render_repro(&res, &opts.out, v)?;
    }
    let failed: Vec<String> = res
        .runs
        .iter()
        .filter(|r| r.report.status != Status::Completed)
        .map(|r| {
            format!(
                "{}/{}: {}",
                r.scenario,
                r.controller,
                r.report.reason.clone().unwrap_or_default()
            )
        })
        .collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Failure::Run(anyhow::anyhow!(
            "runs did not complete: {}",
            failed.join("; ")
        )))
    }
}

/// The main job: the flagship scenario with both controllers, plots, table and video.
fn main_job(session: &Session<'_>, args: &MainJobArgs) -> Result<(), Failure> {
    eprintln!(
        "quadsim: flying {} with {} ...",
        crate::flagship::SCENARIO,
        controller_list(&args.controllers)
    );
    install_signal_handler();
    let res = crate::flagship::fly_all(session, &args.out, &overrides(&args.set)?, &args.controllers)?;
    if INTERRUPTED.load(Ordering::Relaxed) {
        return Err(Failure::Interrupted("interrupted".into()));
    }
    outln!("{}", res.table);
    for f in &res.files {
        outln!("wrote {}", f.display());
    }
    let dirs: Vec<PathBuf> = res.flights.iter().map(|f| f.dir.clone()).collect();
    let video = VideoArgs {
        gif: true,
        ..args.video.clone()
    };
    if cfg!(feature = "render") {
        render_dirs(&dirs, &video, &args.out.join("obstacle_gusts.mp4"))
    } else {
        eprintln!("no video: this quadsim was built without the `render` feature");
        Ok(())
    }
}

fn run_compare(
    session: &Session<'_>,
    name: &str,
    controllers: &[String],
    out: Option<PathBuf>,
    set: &[String],
    band_m: Option<f64>,
    render: Option<&VideoArgs>,
) -> Result<(), Failure> {
    let overrides = overrides(set)?;
    let (sc, path) = scenario::load(name, &overrides).map_err(SimError::from)?;
    let controllers = controllers
        .iter()
        .map(|c| crate::compare::ControllerSpec::parse(c))
        .collect::<Result<Vec<_>, String>>()
        .map_err(|reason| {
            SimError::from(crate::ScenarioError::Key {
                path,
                key: "--controllers".into(),
                reason,
            })
        })?;
    let controllers = &controllers[..];
    let out = match out {
        Some(o) => o,
        None => run_folder(&sc, None)?.with_file_name(format!("compare_{}", sc.name)),
    };
    install_signal_handler();
    if !sc.vehicles.is_empty() {
        if render.is_some() {
            return Err(Failure::Input(anyhow::anyhow!(
                "{name}: --render of a comparison of several vehicles is not built; render each run folder with `quadsim render`"
            )));
        }
        let c = crate::compare::fleet::compare_fleet(
            session,
            &crate::compare::CompareOptions {
                scenario: name,
                overrides: &overrides,
                controllers,
                out: &out,
                band_m,
            },
        )?;
        outln!("{}", crate::compare::fleet::markdown(&c));
        outln!("wrote {}/compare.md, compare.json", out.display());
        if INTERRUPTED.load(Ordering::Relaxed) {
            return Err(Failure::Interrupted("interrupted".into()));
        }
        return Ok(());
    }
    let flown = crate::compare::compare(
        session,
        &crate::compare::CompareOptions {
            scenario: name,
            overrides: &overrides,
            controllers,
            out: &out,
            band_m,
        },
    )?;
    outln!("{}", crate::compare::markdown(&flown.comparison));
    outln!(
        "wrote {}/compare.md, compare.json, tracking.png, inputs.png",
        out.display()
    );
    if let Some(v) = render {
        let dirs: Vec<PathBuf> = flown.runs.iter().map(|d| d.dir.path().to_path_buf()).collect();
        render_dirs(&dirs, v, &out.join("video.mp4"))?;
    }
    if INTERRUPTED.load(Ordering::Relaxed) {
        return Err(Failure::Interrupted("interrupted".into()));
    }
    Ok(())
}

/// `quadsim compare --runs DIR...`: ranks run folders flown before, and renders them side by
/// side with `render`.
fn compare_runs(
    dirs: &[PathBuf],
    out: Option<PathBuf>,
    band_m: Option<f64>,
    render: Option<&VideoArgs>,
) -> Result<(), Failure> {
    let out = out.unwrap_or_else(|| PathBuf::from("renders/compare_runs"));
    let comparison = crate::compare::compare_runs(dirs, &out, band_m)?;
    outln!("{}", crate::compare::markdown(&comparison));
    outln!(
        "wrote {}/compare.md, compare.json, tracking.png, inputs.png",
        out.display()
    );
    if let Some(v) = render {
        let dirs: Vec<PathBuf> = comparison.entries.iter().map(|e| e.dir.clone()).collect();
        render_dirs(&dirs, v, &out.join("video.mp4"))?;
    }
    Ok(())
}

fn check(session: &Session<'_>, name: &str, set: &[String], print: bool) -> Result<(), Failure> {
    let (sc, path) = scenario::load(name, &overrides(set)?).map_err(SimError::from)?;
    if !sc.vehicles.is_empty() {
        return check_fleet(session, &sc, &path, print);
    }
    let (built, ctrl) = session.build(&sc)?;
    if print {
        out!("{}", session::resolved_toml(&sc)?);
    }
    eprintln!(
        "{}: ok ({}, {} s, {} plant, controller {})",
        path.display(),
        sc.name,
        sc.duration,
        built.plant.name(),
        ctrl.name()
    );
    // What the airframe file says that is not flown (each listed once).
    if let Some(urdf) = flown_urdf(&sc) {
        airframe_warnings(urdf);
        aero_summary(urdf, &sc);
    }
    for w in crate::envelope::warnings(&sc, &built.info) {
        eprintln!("{}: warning: {w}", path.display());
    }
    Ok(())
}

/// `quadsim check` of a scenario with `[[vehicles]]`: the world and every vehicle's controller
/// built as `run` builds them, then a line, the airframe notes and the envelope warnings per
/// vehicle.
fn check_fleet(
    session: &Session<'_>,
    sc: &scenario::Scenario,
    path: &std::path::Path,
    print: bool,
) -> Result<(), Failure> {
    let views = sc.vehicle_views().map_err(|crate::check::Invalid { key, reason }| {
        SimError::from(crate::ScenarioError::Key {
            path: sc.source.clone(),
            key,
            reason,
        })
    })?;
    let built = runner::build_fleet(sc, &views, &mut runner::AirframeCache::new())?;
    let mut controllers = Vec::with_capacity(views.len());
    for (view, info) in views.iter().zip(&built.infos) {
        controllers.push(runner::build_controller_for(view, info, session.registry)?);
    }
    if print {
        out!("{}", session::resolved_toml(sc)?);
    }
    eprintln!(
        "{}: ok ({}, {} s, {} vehicles in one rigid world{})",
        path.display(),
        sc.name,
        sc.duration,
        views.len(),
        if sc.world.downwash.enabled { ", downwash on" } else { "" }
    );
    fleet_airframe_warnings(&views);
    for ((view, v), (c, info)) in views.iter().zip(&sc.vehicles).zip(controllers.iter().zip(&built.infos)) {
        eprintln!(
            "{}: vehicle {:?}: controller {}, airframe {}",
            path.display(),
            v.name,
            c.name(),
            view.airframe
                .as_deref()
                .map_or_else(|| "none".into(), |a| a.display().to_string())
        );
        for w in crate::envelope::warnings(view, info) {
            eprintln!("{}: vehicle {:?}: warning: {w}", path.display(), v.name);
        }
    }
    Ok(())
}

/// The notes of every airframe file a fleet's vehicles fly, each file once.
fn fleet_airframe_warnings(views: &[scenario::Scenario]) {
    let mut seen: Vec<&std::path::Path> = Vec::new();
    for urdf in views.iter().filter_map(flown_urdf) {
        if !seen.contains(&urdf) {
            seen.push(urdf);
            airframe_warnings(urdf);
        }
    }
}

/// The airframe file a rigid or fast plant flies (the paper plant's `airframe` only draws).
fn flown_urdf(sc: &scenario::Scenario) -> Option<&std::path::Path> {
    sc.airframe
        .as_deref()
        .filter(|_| matches!(sc.plant.kind, scenario::PlantKind::Rigid | scenario::PlantKind::Fast))
}

/// Prints the notes of the airframe file `urdf` ([`crate::airframe::Airframe::notes`]) as
/// warnings naming it (nothing when it does not load: the caller reports that).
fn airframe_warnings(urdf: &std::path::Path) {
    if let Ok(af) = crate::airframe::load(urdf) {
        for n in &af.notes {
            eprintln!("{}: warning: {n}", urdf.display());
        }
    }
}

/// Prints the aerodynamic terms and motor constants the plant flies, with where each came
/// from (the scenario, the airframe file, or a default), for `quadsim check`.
fn aero_summary(urdf: &std::path::Path, sc: &scenario::Scenario) {
    let Ok(af) = crate::airframe::load(urdf) else {
        return;
    };
    let Ok(model) = crate::plant::force_model::ForceModel::new(&af, &sc.plant.rigid, sc.vehicle.gravity_m_s2) else {
        return;
    };
    for line in &model.aero().provenance {
        eprintln!("{}: aero: {line}", urdf.display());
    }
    let m = &sc.plant.rigid.motor;
    let from = |set: bool| if set { "scenario" } else { "airframe file" };
    if let Some(r) = model.info().rotors.first() {
        eprintln!(
            "{}: motor: time constant {} s up ({}), lag {}; rotor inertia {} kg m^2 ({}), {}",
            urdf.display(),
            r.time_constant_s,
            from(m.time_constant_up_s.is_some() || !m.lag),
            if m.lag { "on" } else { "off" },
            r.inertia_kg_m2,
            from(m.rotor_inertia_kg_m2.is_some() || !m.rotor_inertia),
            if m.rotor_inertia { "on" } else { "off" },
        );
    }
}

/// "the proposed and the baseline controller" for the default pair, else the names.
fn controller_list(controllers: &[String]) -> String {
    if controllers == crate::flagship::CONTROLLERS {
        "the proposed and the baseline controller".to_string()
    } else {
        format!("the controllers {}", controllers.join(", "))
    }
}

fn dispatch(cli: Cli, registry: &Registry) -> Result<(), Failure> {
    // The one session of the process: every product flies through it, so a downstream
    // registry reaches all of them.
    let session = &Session::new(registry)
        .with_cancel(Some(&INTERRUPTED))
        .with_cancel_signal(Some(&SIGNAL));
    match cli.command {
        None => main_job(session, &cli.main),
        Some(Command::Run {
            scenario,
            out,
            set,
            no_plots,
            render,
            video,
            #[cfg(feature = "live")]
            live,
        }) => {
            let progress = if video.quiet { Progress::Quiet } else { Progress::Auto };
            #[cfg(feature = "live")]
            let view = live.start()?;
            #[cfg(not(feature = "live"))]
            let view: Option<crate::run_log::LiveView> = None;
            let result = run_scenario(
                &session.with_progress(progress).with_live(view.as_ref()),
                &scenario,
                out,
                &set,
                no_plots,
                render.then_some(&video),
            );
            #[cfg(feature = "live")]
            if let Some(v) = view {
                live::finish(v);
            }
            result
        }
        #[cfg(feature = "live")]
        Some(Command::Watch { run_dir, serve }) => Ok(live::watch(&run_dir, &serve, &INTERRUPTED)?),
        Some(Command::Render {
            run_dir,
            beside,
            output,
            video,
            bench,
        }) => {
            let mp4 = output
                .target(&run_dir, beside.as_deref())
                .map_err(|e| Failure::Input(e.into()))?;
            let mut dirs = vec![run_dir.clone()];
            dirs.extend(beside);
            render_or_bench_dirs(&dirs, &video, &mp4, bench)
        }
        Some(Command::Check { scenario, set, print }) => check(session, &scenario, &set, print),
        Some(Command::Repro {
            out,
            scenario,
            set,
            no_plots,
            plant,
            airframe,
            render,
            video,
        }) => run_repro(
            session,
            ReproOptions {
                airframe,
                out,
                scenarios: scenario,
                plots: !no_plots,
                overrides: overrides(&set)?,
                rigid: plant == ReproPlant::Rigid,
            },
            render.then_some(&video),
        ),
        Some(Command::Gains {
            airframe,
            control_hz,
            out,
        }) => {
            out!("{}", crate::gains::gains_report(&airframe, control_hz, out.as_deref())?);
            airframe_warnings(&airframe);
            Ok(())
        }
        Some(Command::Compare {
            scenario,
            controllers,
            runs,
            out,
            set,
            band_m,
            render,
            video,
        }) => match scenario {
            Some(scenario) if runs.is_empty() => run_compare(
                session,
                &scenario,
                &controllers,
                out,
                &set,
                band_m,
                render.then_some(&video),
            ),
            _ => compare_runs(&runs, out, band_m, render.then_some(&video)),
        },
        Some(Command::Campaign(c)) => {
            if c.command.is_none() && !c.run.dry_run {
                install_signal_handler();
            }
            crate::campaign::cli::dispatch(session, &c).map_err(campaign_failure)
        }
        Some(Command::Bench(c)) => {
            if c.command.is_none() && !c.run.dry_run {
                install_signal_handler();
            }
            crate::bench::cli::dispatch(session, &c).map_err(campaign_failure)
        }
        Some(Command::Schema { markdown }) => {
            if markdown {
                out!("{}", scenario::reference::reference_text());
            } else {
                out!("{}", scenario::schema_text());
            }
            Ok(())
        }
        Some(Command::Controllers) => {
            for e in registry.entries() {
                outln!("{:<10} {}", e.name, e.description);
            }
            Ok(())
        }
        Some(Command::Scenarios) => {
            for (name, file, text) in scenario::BUILTIN {
                let description = crate::builtin::description(text).map_err(|e| {
                    Failure::Run(anyhow::anyhow!(
                        "built-in scenario {name} (assets/scenarios/{file}): {e}"
                    ))
                })?;
                outln!("{name:<28} assets/scenarios/{file}\n    {description}");
            }
            Ok(())
        }
    }
}

/// The failure of a campaign or a bench: interrupted, the user's input (exit 2), or the run.
fn campaign_failure(e: crate::campaign::CampaignError) -> Failure {
    if let crate::campaign::CampaignError::Interrupted(why) = &e {
        Failure::Interrupted(why.clone())
    } else if e.is_input_error() {
        Failure::Input(e.into())
    } else {
        Failure::Run(e.into())
    }
}

/// Parses the command line and runs it with the controllers of `registry`; returns the exit
/// code (see the module documentation).
pub fn main_with(registry: Registry) -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli, &registry).map_err(|f| match f {
        Failure::Input(e) => (2, e),
        Failure::Run(e) => (1, e.context("quadsim failed")),
        Failure::Crashed(reason) => (3, anyhow::anyhow!("the run ended early: {reason}")),
        Failure::Interrupted(reason) => (interrupted_exit_code(), anyhow::anyhow!("{reason}")),
    }) {
        Ok(()) => ExitCode::SUCCESS,
        Err((code, e)) => {
            // The chain of causes, without repeating what a message already says.
            let mut text = String::new();
            for cause in e.chain().map(|c| c.to_string()) {
                if !text.ends_with(&cause) {
                    if !text.is_empty() {
                        text.push_str(": ");
                    }
                    text.push_str(&cause);
                }
            }
            eprintln!("error: {text}");
            ExitCode::from(u8::try_from(code).unwrap_or(1))
        }
    }
}
