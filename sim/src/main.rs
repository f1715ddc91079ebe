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
    },
    /// List the registered controllers.
    Controllers,
    /// List the built-in scenarios.
    Scenarios,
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

fn run_scenario(name: &str, out: Option<PathBuf>, set: &[String], no_plots: bool) -> Result<(), Failure> {
    let (sc, path) = scenario::load(name, &overrides(set)?).map_err(SimError::from)?;
    let mut ctrl = runner::build_controller(&sc, &path)?;
    let out = out.unwrap_or_else(|| PathBuf::from("renders").join(&sc.name));
    let csv = out.join("log.csv");
    let report = runner::run(
        &sc,
        ctrl.as_mut(),
        RunOptions {
            csv: Some(&csv),
            progress: Progress::Auto,
            record: !no_plots,
        },
    )?;
    let summary_path = out.join("summary.json");
    Summary::of(&report, sc.seed).write(&summary_path)?;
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

fn run_repro(out: PathBuf, scenarios: Vec<String>, set: &[String], no_plots: bool, rigid: bool) -> Result<(), Failure> {
    let opts = ReproOptions {
        out,
        scenarios,
        plots: !no_plots,
        overrides: overrides(set)?,
        rigid,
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

fn dispatch(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        None => run_repro(PathBuf::from("renders/repro"), Vec::new(), &[], false, false),
        Some(Command::Run {
            scenario,
            out,
            set,
            no_plots,
        }) => run_scenario(&scenario, out, &set, no_plots),
        Some(Command::Check { scenario, set }) => {
            let (sc, path) = scenario::load(&scenario, &overrides(&set)?).map_err(SimError::from)?;
            runner::build_controller(&sc, &path)?;
            runner::build_plant(&sc)?;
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
        }) => run_repro(out, scenario, &set, no_plots, plant == ReproPlant::Rigid),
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
            eprintln!("error: {e:#}");
            ExitCode::from(code)
        }
    }
}
