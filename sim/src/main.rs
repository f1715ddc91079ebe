//! The `quadsim` command line. Exit codes: 0 success, 1 a run failed (status `error`) or output
//! could not be written, 2 bad input (scenario, override, airframe, controller configuration,
//! command line), 3 the vehicle crashed (status `crashed`; log and summary complete).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use quadsim::repro::{self, ReproOptions};
use quadsim::runner::{self, Progress, RunOptions, Status};
use quadsim::scenario::{self, Override};
use quadsim::summary::Summary;
use quadsim::{SimError, controllers, plots};

#[derive(Parser)]
#[command(name = "quadsim", version, about = "Fault-tolerant quadrotor control simulator")]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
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
    },
    /// Render a finished run (its scene.json and log.csv) as a video, without simulating.
    Render {
        /// The run's folder.
        run_dir: PathBuf,
        /// A second run's folder, shown side by side on the same clock.
        #[arg(long)]
        beside: Option<PathBuf>,
        #[command(flatten)]
        video: VideoArgs,
    },
    /// Validate a scenario without running it.
    Check {
        /// Scenario file or built-in name.
        scenario: String,
        /// Override a scenario key.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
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
        /// Airframe URDF of the rigid-body runs (faults and disturbance scaled to it; implies `--plant rigid`).
        #[arg(long)]
        airframe: Option<PathBuf>,
        /// Render each scenario's proposed and baseline runs side by side (video_<scenario>.mp4).
        #[arg(long)]
        render: bool,
        #[command(flatten)]
        video: VideoArgs,
    },
    /// List the registered controllers.
    Controllers,
    /// List the built-in scenarios.
    Scenarios,
}

/// Video options shared by `run --render`, `render` and the main job.
#[derive(clap::Args, Clone)]
struct VideoArgs {
    /// Camera: chase, fixed or top-down (default: the scenario's `video.camera`, chase).
    #[arg(long)]
    camera: Option<String>,
    /// Frame width, px (default: the scenario's `video.width`, 1280).
    #[arg(long)]
    width: Option<u32>,
    /// Frame height, px (default: the scenario's `video.height`, 720).
    #[arg(long)]
    height: Option<u32>,
    /// Frames per second (default: the scenario's `video.fps`, 30).
    #[arg(long)]
    fps: Option<u32>,
    /// Allow a hardware GPU adapter (default: a software adapter only).
    #[arg(long)]
    gpu: bool,
    /// Draw without shadows (faster on a software adapter).
    #[arg(long)]
    no_shadows: bool,
    /// MSAA samples per pixel: 1 (default) or 4 (smoother edges, about 1.6 times slower).
    #[arg(long, default_value_t = 1)]
    msaa: u32,
    /// Also write every frame as PNG (into frames/ beside the video).
    #[arg(long)]
    png_frames: bool,
    /// Also write a short GIF beside the video.
    #[arg(long)]
    gif: bool,
}

#[cfg(feature = "render")]
fn video_options(
    v: &VideoArgs,
    base: &scenario::VideoConfig,
    mp4: &std::path::Path,
) -> Result<quadsim::replay::VideoOptions, Failure> {
    use quadsim::replay::CameraMode;
    let camera = match &v.camera {
        Some(c) => c
            .parse()
            .map_err(|e: String| Failure::Input(anyhow::anyhow!("--camera: {e}")))?,
        None => match base.camera {
            scenario::CameraKind::Chase => CameraMode::Chase,
            scenario::CameraKind::Fixed => CameraMode::Fixed { eye_m: base.eye_m },
            scenario::CameraKind::TopDown => CameraMode::TopDown { height_m: 12.0 },
        },
    };
    let (width, height, fps) = (
        v.width.unwrap_or(base.width),
        v.height.unwrap_or(base.height),
        v.fps.unwrap_or(base.fps),
    );
    if width < 2 || height < 2 || width % 2 == 1 || height % 2 == 1 || fps == 0 {
        return Err(Failure::Input(anyhow::anyhow!(
            "--width and --height must be even and at least 2, --fps positive"
        )));
    }
    let dir = mp4.parent().unwrap_or(std::path::Path::new("."));
    Ok(quadsim::replay::VideoOptions {
        width,
        height,
        fps,
        camera,
        allow_gpu: v.gpu,
        shadows: !v.no_shadows,
        msaa: v.msaa,
        png_frames: v.png_frames.then(|| dir.join("frames")),
        gif: v.gif.then(|| mp4.with_extension("gif")),
    })
}

/// Runs the scenario while a second thread renders it from the rows the run sends (the
/// simulation never waits for the rasterizer).
#[cfg(feature = "render")]
fn run_and_render(
    sc: &scenario::Scenario,
    ctrl: &mut dyn controllers::Controller,
    opts: RunOptions<'_>,
    scene: &quadsim::scene::SceneDescription,
    v: &VideoArgs,
    mp4: &std::path::Path,
) -> Result<runner::RunReport, Failure> {
    let vopts = video_options(v, &sc.video, mp4)?;
    let (tx, rx) = std::sync::mpsc::channel();
    let (report, video) = std::thread::scope(|s| {
        let renderer = s.spawn(|| quadsim::replay::render_live(scene, rx, &vopts, mp4));
        let report = {
            let sink = quadsim::replay::LiveSink(tx);
            runner::run(
                sc,
                ctrl,
                RunOptions {
                    sink: Some(&sink),
                    ..opts
                },
            )
        };
        let video = renderer.join().unwrap_or_else(|_| {
            Err(SimError::Render {
                path: mp4.to_path_buf(),
                reason: "the render thread panicked".into(),
            })
        });
        (report, video)
    });
    let report = report?;
    let r = video?;
    println!(
        "video: {} ({} frames of {}x{} at {} frames/s, rendered alongside the run in {:.1} s on {})",
        mp4.display(),
        r.frames,
        vopts.width,
        vopts.height,
        vopts.fps,
        r.wall_s,
        r.adapter
    );
    Ok(report)
}

#[cfg(not(feature = "render"))]
fn run_and_render(
    _: &scenario::Scenario,
    _: &mut dyn controllers::Controller,
    _: RunOptions<'_>,
    _: &quadsim::scene::SceneDescription,
    _: &VideoArgs,
    _: &std::path::Path,
) -> Result<runner::RunReport, Failure> {
    Err(no_render())
}

/// Renders runs (folders with scene.json and log.csv) side by side into `mp4`.
#[cfg(feature = "render")]
fn render_dirs(dirs: &[PathBuf], v: &VideoArgs, mp4: &std::path::Path) -> Result<(), Failure> {
    let mut loaded = Vec::new();
    for d in dirs {
        let scene = quadsim::scene::SceneDescription::read(&d.join("scene.json"))?;
        let log = quadsim::log::read_csv(&d.join("log.csv"))?;
        let status = std::fs::read_to_string(d.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .map_or_else(
                || "unknown".to_string(),
                |v| v["status"].as_str().unwrap_or("unknown").to_string(),
            );
        loaded.push((scene, log, status));
    }
    let base = loaded.first().map(|(s, _, _)| s.video.clone()).unwrap_or_default();
    let opts = video_options(v, &base, mp4)?;
    let views: Vec<quadsim::replay::RunView<'_>> = loaded
        .iter()
        .map(|(scene, log, status)| quadsim::replay::RunView {
            scene,
            log,
            status: status.clone(),
        })
        .collect();
    eprintln!("rendering {} ...", mp4.display());
    let r = quadsim::replay::render_video(&views, &opts, mp4)?;
    println!(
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
        println!("gif: {}", g.display());
    }
    Ok(())
}

#[cfg(not(feature = "render"))]
fn no_render() -> Failure {
    Failure::Input(anyhow::anyhow!(
        "this quadsim was built without the `render` feature (cargo build --features render)"
    ))
}

#[cfg(not(feature = "render"))]
fn render_dirs(_: &[PathBuf], _: &VideoArgs, _: &std::path::Path) -> Result<(), Failure> {
    Err(no_render())
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ReproPlant {
    Paper,
    Rigid,
}

fn overrides(set: &[String]) -> Result<Vec<Override>, SimError> {
    set.iter()
        .map(|s| s.parse::<Override>().map_err(SimError::from))
        .collect()
}

/// Failure of a command: an input error (exit 2), a crashed vehicle (exit 3: the run itself
/// went as it should, its log and summary are complete) or anything else (exit 1).
enum Failure {
    Input(anyhow::Error),
    Run(anyhow::Error),
    Crashed(String),
}

impl From<SimError> for Failure {
    fn from(e: SimError) -> Self {
        if e.is_input_error() {
            Failure::Input(e.into())
        } else {
            Failure::Run(e.into())
        }
    }
}

fn run_scenario(
    name: &str,
    out: Option<PathBuf>,
    set: &[String],
    no_plots: bool,
    render: Option<&VideoArgs>,
) -> Result<(), Failure> {
    let (sc, path) = scenario::load(name, &overrides(set)?).map_err(SimError::from)?;
    let info = runner::build_plant(&sc)?.info;
    let mut ctrl = quadsim::gains::build_derived(&sc, &info, &path)?;
    let out = out.unwrap_or_else(|| PathBuf::from("renders").join(&sc.name));
    let csv = out.join("log.csv");
    let plant = match sc.plant.kind {
        scenario::PlantKind::Paper => "paper",
        scenario::PlantKind::Rigid => "rigid",
    };
    let scene = quadsim::scene::SceneDescription::of(&sc, ctrl.name(), plant)?;
    let opts = RunOptions {
        csv: Some(&csv),
        progress: Progress::Auto,
        record: !no_plots,
        sink: None,
    };
    let report = match render {
        None => runner::run(&sc, ctrl.as_mut(), opts)?,
        Some(v) => run_and_render(&sc, ctrl.as_mut(), opts, &scene, v, &out.join("video.mp4"))?,
    };
    let summary_path = out.join("summary.json");
    Summary::of(&report, sc.seed).write(&summary_path)?;
    scene.write(&out.join("scene.json"))?;
    if !no_plots && !report.recording.is_empty() {
        let series = [plots::Series {
            label: &report.controller,
            recording: &report.recording,
        }];
        plots::tracking(&out.join("tracking.png"), &sc.name, &series)?;
        plots::inputs(&out.join("inputs.png"), &sc.name, &series)?;
    }
    let m = &report.metrics;
    println!(
        "{}: {:?} after {:.2} s simulated in {:.3} s ({:.0}x real time)",
        sc.name,
        report.status,
        report.simulated_s,
        report.wall_s,
        report.simulated_s / report.wall_s.max(1e-12)
    );
    println!(
        "RMSE over [{}, {}] s: x {:.3e} m, y {:.3e} m, z {:.3e} m, roll {:.3e} rad, pitch {:.3e} rad, yaw {:.3e} rad",
        m.window_s[0], m.window_s[1], m.rmse.x, m.rmse.y, m.rmse.z, m.rmse.roll, m.rmse.pitch, m.rmse.yaw
    );
    println!("log: {}\nsummary: {}", csv.display(), summary_path.display());
    match report.status {
        Status::Completed => Ok(()),
        Status::Crashed => Err(Failure::Crashed(report.reason.unwrap_or_default())),
        Status::Error => Err(Failure::Run(anyhow::anyhow!(
            "run {:?}: {}",
            report.status,
            report.reason.unwrap_or_default()
        ))),
    }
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
            .map(|r| quadsim::scene::SceneDescription::of(&r.config, &r.controller, &r.plant))
            .collect::<Result<Vec<_>, _>>()?;
        let views: Vec<quadsim::replay::RunView<'_>> = runs
            .iter()
            .zip(&scenes)
            .map(|(r, scene)| quadsim::replay::RunView {
                scene,
                log: &r.report.recording,
                status: format!("{:?}", r.report.status).to_lowercase(),
            })
            .collect();
        let mp4 = out.join(format!("video_{key}.mp4"));
        let base = scenes.first().map(|s| s.video.clone()).unwrap_or_default();
        let opts = video_options(v, &base, &mp4)?;
        eprintln!("rendering {} ...", mp4.display());
        let rep = quadsim::replay::render_video(&views, &opts, &mp4)?;
        println!("video: {} ({} frames, {:.1} s)", mp4.display(), rep.frames, rep.wall_s);
    }
    Ok(())
}

#[cfg(not(feature = "render"))]
fn render_repro(_: &repro::ReproOutput, _: &std::path::Path, _: &VideoArgs) -> Result<(), Failure> {
    Err(no_render())
}

fn run_repro(
    out: PathBuf,
    scenarios: Vec<String>,
    set: &[String],
    no_plots: bool,
    rigid: bool,
    airframe: Option<PathBuf>,
    render: Option<&VideoArgs>,
) -> Result<(), Failure> {
    let opts = ReproOptions {
        out,
        scenarios,
        plots: !no_plots,
        overrides: overrides(set)?,
        rigid,
        airframe,
    };
    eprintln!("quadsim repro: running the paper's scenarios with the proposed and the baseline controller ...");
    let res = repro::repro(&opts)?;
    println!("{}", res.tables);
    for r in &res.runs {
        println!(
            "{:<22} {:<9} {:<6} {:?}, {:.0}x real time",
            r.scenario,
            r.controller,
            r.plant,
            r.report.status,
            r.report.simulated_s / r.report.wall_s.max(1e-12)
        );
    }
    println!("wrote {} files to {}", res.files.len(), opts.out.display());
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
fn main_job() -> Result<(), Failure> {
    let out = PathBuf::from("renders/main");
    eprintln!(
        "quadsim: flying {} with the proposed and the baseline controller ...",
        quadsim::flagship::SCENARIO
    );
    let res = quadsim::flagship::fly_both(&out, &[])?;
    println!("{}", res.table);
    for f in &res.files {
        println!("wrote {}", f.display());
    }
    let dirs: Vec<PathBuf> = res.flights.iter().map(|f| f.dir.clone()).collect();
    let video = VideoArgs {
        camera: None,
        width: None,
        height: None,
        fps: None,
        gpu: false,
        no_shadows: false,
        msaa: 1,
        png_frames: false,
        gif: true,
    };
    render_dirs(&dirs, &video, &out.join("obstacle_gusts.mp4"))
}

fn dispatch(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        None => main_job(),
        Some(Command::Run {
            scenario,
            out,
            set,
            no_plots,
            render,
            video,
        }) => run_scenario(&scenario, out, &set, no_plots, render.then_some(&video)),
        Some(Command::Render { run_dir, beside, video }) => {
            let mut dirs = vec![run_dir.clone()];
            dirs.extend(beside);
            render_dirs(&dirs, &video, &run_dir.join("video.mp4"))
        }
        Some(Command::Check { scenario, set }) => {
            let (sc, path) = scenario::load(&scenario, &overrides(&set)?).map_err(SimError::from)?;
            let info = runner::build_plant(&sc)?.info;
            quadsim::gains::build_derived(&sc, &info, &path)?;
            println!(
                "{}: ok ({}, {} s, controller {})",
                path.display(),
                sc.name,
                sc.duration,
                sc.controller.kind
            );
            Ok(())
        }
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
            out,
            scenario,
            &set,
            no_plots,
            plant == ReproPlant::Rigid,
            airframe,
            render.then_some(&video),
        ),
        Some(Command::Controllers) => {
            for e in controllers::registry::BUILTIN {
                println!("{:<10} {}", e.name, e.description);
            }
            Ok(())
        }
        Some(Command::Scenarios) => {
            for (name, file, _) in scenario::BUILTIN {
                println!("{name:<30} assets/scenarios/{file}");
            }
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli).map_err(|f| match f {
        Failure::Input(e) => (2, e),
        Failure::Run(e) => (1, e.context("quadsim failed")),
        Failure::Crashed(reason) => (3, anyhow::anyhow!("the vehicle crashed: {reason}")),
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
            ExitCode::from(code)
        }
    }
}
