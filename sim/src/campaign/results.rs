//! What a campaign keeps of each run: the metric catalog, the per-run result record
//! (`runs/r<id>.json`) and the campaign description (`campaign.json`) that merge reads.

use serde::{Deserialize, Serialize};

use super::expand::{Plan, RunSpec};
use crate::compare::{RecoveryBand, Scores};
use crate::log::Recording;
use crate::recovery::FaultRecovery;
use crate::runner::{RunReport, Status};
use crate::scenario::Scenario;

/// What a campaign measures a run on: its report, and what its recording gave before it was
/// dropped (the recovery after each fault onset, the control effort).
#[derive(Debug)]
pub struct Measured<'a> {
    /// The run's report (its recording may be empty).
    pub report: &'a RunReport,
    /// Recovery after each fault onset ([`crate::recovery`]).
    pub recoveries: Vec<FaultRecovery>,
    /// Deviation and effort over the metric window ([`crate::compare::score`]).
    pub scores: Scores,
}

impl<'a> Measured<'a> {
    /// Measures a run of `sc` from its report and `rows`, the run's time series (the columns
    /// of [`super::flight::MEASURED_COLUMNS`]; empty when no kept metric needs them).
    pub fn new(sc: &Scenario, report: &'a RunReport, rows: &Recording) -> Self {
        let onsets: Vec<(String, f64)> = crate::plots::fault_onsets(&sc.faults)
            .into_iter()
            .map(|o| (o.label, o.t_s))
            .collect();
        let band = RecoveryBand {
            band_m: sc.metrics.recovery_band_m,
            pre_fault_s: sc.metrics.pre_fault_s,
        };
        let scores = crate::compare::score(rows, report.metrics.window_s, &onsets, band);
        // No rows (`log.mode = "summary"`, or a run that logged none): nothing to time a
        // recovery on, so the recovery metrics are null rather than "recovered at once".
        let recoveries = if rows.is_empty() {
            Vec::new()
        } else {
            scores.recoveries.clone()
        };
        Self {
            report,
            recoveries,
            scores,
        }
    }

    /// The first fault onset, s.
    fn first_onset_s(&self) -> Option<f64> {
        self.recoveries.first().map(|r| r.onset_s)
    }
}

/// A metric column.
#[derive(Debug, Clone, Copy)]
pub struct Metric {
    /// Column name (with its unit).
    pub name: &'static str,
    /// What it is.
    pub doc: &'static str,
    get: fn(&Measured<'_>) -> Option<f64>,
}

impl Metric {
    /// Its value in a run (None: not defined for that run, e.g. a fault estimate of a
    /// controller that estimates none).
    pub fn of(&self, m: &Measured<'_>) -> Option<f64> {
        (self.get)(m)
    }
}

fn norm3(a: f64, b: f64, c: f64) -> f64 {
    (a * a + b * b + c * c).sqrt()
}

/// Every metric a campaign can keep, in column order.
pub const METRICS: &[Metric] = &[
    Metric {
        name: "rmse_position_m",
        doc: "norm of the x, y, z tracking RMSE over the metric window, m",
        get: |m| {
            Some(norm3(
                m.report.metrics.rmse.x,
                m.report.metrics.rmse.y,
                m.report.metrics.rmse.z,
            ))
        },
    },
    Metric {
        name: "rmse_x_m",
        doc: "x tracking RMSE over the metric window, m",
        get: |m| Some(m.report.metrics.rmse.x),
    },
    Metric {
        name: "rmse_y_m",
        doc: "y tracking RMSE, m",
        get: |m| Some(m.report.metrics.rmse.y),
    },
    Metric {
        name: "rmse_z_m",
        doc: "z tracking RMSE, m",
        get: |m| Some(m.report.metrics.rmse.z),
    },
    Metric {
        name: "rmse_roll_rad",
        doc: "roll tracking RMSE, rad",
        get: |m| Some(m.report.metrics.rmse.roll),
    },
    Metric {
        name: "rmse_pitch_rad",
        doc: "pitch tracking RMSE, rad",
        get: |m| Some(m.report.metrics.rmse.pitch),
    },
    Metric {
        name: "rmse_yaw_rad",
        doc: "yaw tracking RMSE, rad",
        get: |m| Some(m.report.metrics.rmse.yaw),
    },
    Metric {
        name: "rmse_full_position_m",
        doc: "norm of the x, y, z tracking RMSE over the whole run, m",
        get: |m| {
            Some(norm3(
                m.report.metrics.rmse_full.x,
                m.report.metrics.rmse_full.y,
                m.report.metrics.rmse_full.z,
            ))
        },
    },
    Metric {
        name: "fe_gyro_p_rad_s",
        doc: "RMSE of the roll-rate gyro fault estimate, rad/s",
        get: |m| m.report.metrics.fault_estimation_rmse.f_s_roll_rate,
    },
    Metric {
        name: "fe_gyro_q_rad_s",
        doc: "RMSE of the pitch-rate gyro fault estimate, rad/s",
        get: |m| m.report.metrics.fault_estimation_rmse.f_s_pitch_rate,
    },
    Metric {
        name: "fe_gyro_r_rad_s",
        doc: "RMSE of the yaw-rate gyro fault estimate, rad/s",
        get: |m| m.report.metrics.fault_estimation_rmse.f_s_yaw_rate,
    },
    Metric {
        name: "fe_u_z_m_s2",
        doc: "RMSE of the thrust-channel actuator fault estimate, m/s^2",
        get: |m| m.report.metrics.fault_estimation_rmse.u_a_z,
    },
    Metric {
        name: "fe_u_roll_n_m",
        doc: "RMSE of the roll-torque actuator fault estimate, N m",
        get: |m| m.report.metrics.fault_estimation_rmse.u_a_roll,
    },
    Metric {
        name: "fe_u_pitch_n_m",
        doc: "RMSE of the pitch-torque actuator fault estimate, N m",
        get: |m| m.report.metrics.fault_estimation_rmse.u_a_pitch,
    },
    Metric {
        name: "fe_u_yaw_n_m",
        doc: "RMSE of the yaw-torque actuator fault estimate, N m",
        get: |m| m.report.metrics.fault_estimation_rmse.u_a_yaw,
    },
    Metric {
        name: "recovery_s",
        doc: "the longest recovery time after a fault onset (README, recovery), s; null without faults or when not recovered from one",
        get: |m| {
            if m.recoveries.iter().any(|r| r.recovery_s.is_none()) {
                return None;
            }
            m.recoveries.iter().filter_map(|r| r.recovery_s).reduce(f64::max)
        },
    },
    Metric {
        name: "recovered",
        doc: "1 when the position error came back within the band after every fault onset, else 0; null without faults",
        get: |m| {
            (!m.recoveries.is_empty()).then(|| f64::from(u8::from(m.recoveries.iter().all(|r| r.recovery_s.is_some()))))
        },
    },
    Metric {
        name: "peak_deviation_m",
        doc: "the largest position error after the first fault onset, m; null without faults",
        get: |m| m.recoveries.iter().map(|r| r.peak_deviation_m).reduce(f64::max),
    },
    Metric {
        name: "time_to_crash_s",
        doc: "time from the first fault onset (the start, without faults) to a crash, s; null when it did not crash",
        get: |m| (m.report.status == Status::Crashed).then(|| m.report.simulated_s - m.first_onset_s().unwrap_or(0.0)),
    },
    Metric {
        name: "effort_torque_rms_n_m",
        doc: "RMS of the applied torque norm |(U2, U3, U4)| over the metric window, N m (control effort)",
        // Null when the window has no rows (a crash before it, or no recording).
        get: |m| Some(m.scores.torque_rms_nm).filter(|v| v.is_finite()),
    },
    Metric {
        name: "effort_thrust_std_n",
        doc: "standard deviation of the applied thrust U1 over the metric window, N (control effort)",
        get: |m| Some(m.scores.thrust_std_n).filter(|v| v.is_finite()),
    },
    Metric {
        name: "contacts",
        doc: "contacts of the vehicle with the ground or obstacles",
        get: |m| Some(m.report.contacts.len() as f64),
    },
    Metric {
        name: "max_impact_m_s",
        doc: "highest impact speed of a contact, m/s (0 without contacts)",
        get: |m| Some(m.report.contacts.iter().map(|c| c.impact_speed_m_s).fold(0.0, f64::max)),
    },
    Metric {
        name: "flown_s",
        doc: "simulated time until the run ended, s",
        get: |m| Some(m.report.simulated_s),
    },
];

/// The metrics computed from the run's time series (recovery, peak deviation, crash time,
/// effort); the others come from the run's report alone.
const FROM_ROWS: [&str; 6] = [
    "recovery_s",
    "recovered",
    "peak_deviation_m",
    "time_to_crash_s",
    "effort_torque_rms_n_m",
    "effort_thrust_std_n",
];

/// True when metric `name` needs the run's time series.
pub fn needs_rows(name: &str) -> bool {
    FROM_ROWS.contains(&name)
}

/// The catalog entry named `name`.
pub fn metric(name: &str) -> Option<&'static Metric> {
    METRICS.iter().find(|m| m.name == name)
}

/// How a run ended, as the table spells it.
pub fn status_name(s: Status) -> &'static str {
    s.as_str()
}

/// One run's result (`runs/r<id>.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// Fingerprint of the campaign (hex).
    pub campaign: String,
    /// Run id.
    pub run: u64,
    /// Case id.
    pub case: u64,
    /// Controller.
    pub controller: String,
    /// Scenario seed.
    pub seed: u64,
    /// Axis values as TOML literals, in axis order (exactly what `--set` takes).
    pub values: Vec<String>,
    /// `completed`, `crashed` or `error`.
    pub status: String,
    /// Why, when it did not complete.
    pub reason: Option<String>,
    /// Metric values in `CampaignInfo::metrics` order (null: not defined for this run).
    pub metrics: Vec<Option<f64>>,
    /// Wall-clock time of the run, s (not part of the results table: it differs between
    /// machines).
    pub wall_s: f64,
}

/// File name of run `id`'s result.
pub fn file_name(id: u64) -> String {
    format!("r{id:08}.json")
}

/// The result of a run, from what the simulator reported (`Err`: the run could not start or
/// panicked, with the reason). A non-finite metric turns a completed run into an `error`; a run
/// that ended early (a crash before the metric window, say) keeps its status, the metric null.
pub fn record(plan: &Plan, spec: &RunSpec, outcome: Result<&Measured<'_>, String>, wall_s: f64) -> RunResult {
    let c = &plan.campaign;
    let (status, reason, metrics) = match outcome {
        Ok(m) => (
            status_name(m.report.status).to_string(),
            m.report.reason.clone(),
            c.metrics
                .iter()
                .map(|name| metric(name).and_then(|x| x.of(m)))
                .collect::<Vec<_>>(),
        ),
        Err(why) => ("error".to_string(), Some(why), vec![None; c.metrics.len()]),
    };
    finish(plan, spec, status, reason, metrics, wall_s)
}

/// The metrics where more is better (a fleet run keeps its vehicles' least of them).
const MORE_IS_BETTER: [&str; 3] = ["recovered", "flown_s", "time_to_crash_s"];

/// The result of a run of several vehicles (`[[vehicles]]`), from each vehicle's measure: its
/// status the fleet's (completed only when every vehicle completed, else the worst vehicle's),
/// and every metric its worst vehicle's (the largest error, effort, contacts, impact or
/// recovery time; the smallest `recovered`, `flown_s` and `time_to_crash_s`), over the vehicles
/// where the metric is defined.
pub fn record_fleet(plan: &Plan, spec: &RunSpec, vehicles: &[Measured<'_>], wall_s: f64) -> RunResult {
    let c = &plan.campaign;
    let status = crate::fleet_run::worst_status(vehicles.iter().map(|m| m.report.status));
    let reasons: Vec<String> = vehicles
        .iter()
        .filter(|m| m.report.status != Status::Completed)
        .map(|m| {
            format!(
                "{}: {}: {}",
                m.report.scenario,
                m.report.status.as_str(),
                m.report.reason.as_deref().unwrap_or("")
            )
        })
        .collect();
    let metrics = c
        .metrics
        .iter()
        .map(|name| {
            let m = metric(name)?;
            let values = vehicles.iter().filter_map(|v| m.of(v));
            if MORE_IS_BETTER.contains(&name.as_str()) {
                values.reduce(f64::min)
            } else {
                values.reduce(f64::max)
            }
        })
        .collect();
    let reason = (!reasons.is_empty()).then(|| reasons.join("; "));
    finish(plan, spec, status_name(status).to_string(), reason, metrics, wall_s)
}

/// The result record: a non-finite metric turns a completed run into an `error`.
fn finish(
    plan: &Plan,
    spec: &RunSpec,
    mut status: String,
    mut reason: Option<String>,
    metrics: Vec<Option<f64>>,
    wall_s: f64,
) -> RunResult {
    let c = &plan.campaign;
    if let Some((name, v)) = c
        .metrics
        .iter()
        .zip(&metrics)
        .find_map(|(n, v)| v.filter(|v| !v.is_finite()).map(|v| (n, v)))
        && status == status_name(Status::Completed)
    {
        status = "error".to_string();
        reason = Some(format!(
            "metric {name} is {v}{}",
            reason.map(|r| format!(" (run: {r})")).unwrap_or_default()
        ));
    }
    RunResult {
        campaign: format!("{:016x}", c.fingerprint),
        run: spec.id,
        case: spec.case,
        controller: c.controllers[spec.controller].clone(),
        seed: spec.seed,
        values: spec.values.iter().map(|v| v.to_string()).collect(),
        status,
        reason,
        metrics: metrics.into_iter().map(|v| v.filter(|v| v.is_finite())).collect(),
        wall_s,
    }
}

/// One axis as merge and the report see it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxisInfo {
    /// Dotted scenario key (the column name).
    pub key: String,
    /// `grid`, `choice`, `uniform`, `log_uniform` or `normal`.
    pub kind: String,
    /// Numbers (a float column), else TOML literals (a string column).
    pub numeric: bool,
    /// Integers only (an integer column).
    pub integer: bool,
    /// The range of a uniform or log-uniform draw (clamped), for the report's bins.
    #[serde(default)]
    pub range: Option<[f64; 2]>,
    /// Log-uniform: the report bins it on a log scale.
    #[serde(default)]
    pub log: bool,
}

/// `campaign.json`: what was expanded, for merge and the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignInfo {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// Fingerprint (hex).
    pub fingerprint: String,
    /// Campaign file as given.
    pub file: String,
    /// Base scenario as it is named on a `quadsim run` command line.
    pub base: String,
    /// Fixed overrides.
    pub set: Vec<String>,
    /// Campaign seed.
    pub seed: u64,
    /// Runs of the whole campaign.
    pub runs: u64,
    /// Controllers.
    pub controllers: Vec<String>,
    /// Axes.
    pub axes: Vec<AxisInfo>,
    /// Metric columns.
    pub metrics: Vec<String>,
}

impl CampaignInfo {
    /// The description of a plan.
    pub fn of(plan: &Plan) -> Self {
        let c = &plan.campaign;
        Self {
            name: c.name.clone(),
            description: c.description.clone(),
            fingerprint: format!("{:016x}", c.fingerprint),
            file: c.path.display().to_string(),
            base: c.base.arg.clone(),
            set: c.set.iter().map(|o| o.arg.clone()).collect(),
            seed: c.seed,
            runs: plan.len(),
            controllers: c.controllers.clone(),
            axes: c
                .axes
                .iter()
                .map(|a| AxisInfo {
                    key: a.key.clone(),
                    kind: match a.kind {
                        super::spec::AxisKind::Grid(_) => "grid",
                        super::spec::AxisKind::Choice(_) => "choice",
                        super::spec::AxisKind::Uniform(..) => "uniform",
                        super::spec::AxisKind::LogUniform(..) => "log_uniform",
                        super::spec::AxisKind::Normal(..) => "normal",
                    }
                    .to_string(),
                    numeric: a.is_numeric(),
                    integer: a.is_integer(),
                    range: match a.kind {
                        super::spec::AxisKind::Uniform(lo, hi) | super::spec::AxisKind::LogUniform(lo, hi) => {
                            Some(a.clamp.map_or([lo, hi], |[c0, c1]| [lo.max(c0), hi.min(c1)]))
                        }
                        _ => None,
                    },
                    log: matches!(a.kind, super::spec::AxisKind::LogUniform(..)),
                })
                .collect(),
            metrics: c.metrics.clone(),
        }
    }
}
