//! A controller that fails or emits NaN ends the run with status `error`, and the log written so
//! far stays readable.

use quadsim::controllers::{Command, ControlInput, Controller, ControllerError};
use quadsim::runner::{RunOptions, Status, run};
use quadsim::summary::Summary;

use crate::common::{scenario, temp_dir};

/// Hovers with U1 = m g until `fail_at_s`, then misbehaves.
struct Faulty {
    fail_at_s: f64,
    nan: bool,
}

impl Controller for Faulty {
    fn name(&self) -> &str {
        "faulty"
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControllerError> {
        if input.time_s >= self.fail_at_s {
            if self.nan {
                return Ok(Command::Wrench([f64::NAN, 0.0, 0.0, 0.0]));
            }
            return Err(ControllerError::Failed {
                name: "faulty".into(),
                reason: "lost its mind".into(),
            });
        }
        Ok(Command::Wrench([input.airframe.weight_n(), 0.0, 0.0, 0.0]))
    }
}

fn run_faulty(nan: bool) -> (quadsim::runner::RunReport, String, serde_json::Value) {
    let dir = temp_dir(if nan { "nan-controller" } else { "failing-controller" });
    let sc = scenario(
        "paper_fault_free",
        &["disturbance.angular_accel_rad_s2=[0.0, 0.0, 0.0]"],
    );
    let csv = dir.join("log.csv");
    let mut c = Faulty { fail_at_s: 1.0, nan };
    let report = run(
        &sc,
        &mut c,
        RunOptions {
            csv: Some(&csv),
            record: false,
            cancel: None,
        },
    )
    .expect("the run itself returns a report");
    let summary = dir.join("summary.json");
    Summary::of(&report, sc.seed).write(&summary).unwrap();
    let json = serde_json::from_str(&std::fs::read_to_string(summary).unwrap()).unwrap();
    (report, std::fs::read_to_string(csv).unwrap(), json)
}

#[test]
fn nan_command_ends_the_run_with_a_readable_log() {
    let (report, log, summary) = run_faulty(true);
    assert_eq!(report.status, Status::Error);
    let reason = report.reason.clone().unwrap();
    assert!(reason.contains("non-finite") && reason.contains("t = 1 s"), "{reason}");
    // 400 complete rows (t = 0 .. 0.9975 s) plus the header; every row has every column.
    let (_, rows) = crate::common::parse_csv(&log, "log.csv");
    assert_eq!(rows.len(), 400);
    for r in &rows {
        assert!(r.iter().all(|v| v.parse::<f64>().is_ok_and(f64::is_finite)), "{r:?}");
    }
    assert_eq!(summary["status"], "error");
    assert!(summary["reason"].as_str().unwrap().contains("non-finite"));
    assert_eq!(summary["simulated_s"], 1.0);
}

#[test]
fn failing_controller_reports_its_reason() {
    let (report, _, summary) = run_faulty(false);
    assert_eq!(report.status, Status::Error);
    assert!(summary["reason"].as_str().unwrap().contains("lost its mind"));
}

/// Panics on its third call.
struct Panicky(u32);

impl Controller for Panicky {
    fn name(&self) -> &str {
        "panicky"
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControllerError> {
        self.0 += 1;
        assert!(self.0 < 3, "controller bug");
        Ok(Command::Wrench([input.airframe.weight_n(), 0.0, 0.0, 0.0]))
    }
}

#[test]
fn a_panicking_controller_ends_the_run_with_status_error() {
    let sc = scenario("paper_fault_free", &[]);
    let report = run(
        &sc,
        &mut Panicky(0),
        RunOptions {
            csv: None,
            record: true,
            cancel: None,
        },
    )
    .expect("a report, not a panic");
    assert_eq!(report.status, Status::Error);
    assert!(
        report.reason.as_deref().unwrap_or("").contains("controller bug"),
        "{:?}",
        report.reason
    );
    assert_eq!(report.recording.len(), 2);
}
