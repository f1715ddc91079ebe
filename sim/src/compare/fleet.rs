//! `quadsim compare` of a scenario with `[[vehicles]]`: the same world flown once per
//! controller, the controller set at the top level (every vehicle that names no controller of
//! its own flies it), ranked by how many vehicles completed, then by their mean position RMSE.
//!
//! Each controller's fleet run goes to `<out>/<label>/` (a fleet run folder); `<out>` gets
//! `compare.md` and `compare.json` with one row per controller and its vehicles' outcomes.

use std::fmt::Write as _;
use std::path::PathBuf;

use serde::Serialize;

use super::CompareOptions;
use crate::error::Error;
use crate::runner::Status;
use crate::scenario::{self, Scenario};
use crate::session::{Job, Session};

/// One vehicle's outcome under one controller.
#[derive(Debug, Clone, Serialize)]
pub struct FleetVehicleRow {
    /// The vehicle's name.
    pub name: String,
    /// The controller it flew (its own, when it names one).
    pub controller: String,
    /// How its run ended.
    pub status: Status,
    /// Position RMSE over the metric window, m (`sqrt(x^2 + y^2 + z^2)` of the axis RMSEs).
    pub rmse_position_m: f64,
    /// Its contacts.
    pub collisions: usize,
    /// When its run ended, s.
    pub simulated_s: f64,
}

/// One controller's row.
#[derive(Debug, Clone, Serialize)]
pub struct FleetEntry {
    /// Rank (1 = best): more vehicles completed first, then the lower mean RMSE of those.
    pub rank: usize,
    /// The controller's label.
    pub controller: String,
    /// The fleet's status (completed when every vehicle completed, else the worst).
    pub status: Status,
    /// Vehicles that completed, of all.
    pub completed: usize,
    /// Mean position RMSE of the vehicles that completed, m (NaN when none did).
    pub mean_rmse_position_m: f64,
    /// The worst position RMSE among them, m.
    pub worst_rmse_position_m: f64,
    /// Contacts of all vehicles.
    pub collisions: usize,
    /// Each vehicle.
    pub vehicles: Vec<FleetVehicleRow>,
    /// The fleet run's folder.
    pub dir: PathBuf,
}

/// The comparison of a fleet scenario.
#[derive(Debug, Clone, Serialize)]
pub struct FleetComparison {
    /// Scenario name.
    pub scenario: String,
    /// Metric window, s.
    pub window_s: [f64; 2],
    /// One row per controller, best first.
    pub entries: Vec<FleetEntry>,
}

/// Flies the fleet of `opts.scenario` once per controller and writes the comparison.
pub fn compare_fleet(session: &Session<'_>, opts: &CompareOptions<'_>) -> Result<FleetComparison, Error> {
    let (base, path) = scenario::load(opts.scenario, opts.overrides)?;
    super::check(session, opts, &path)?;
    if base.vehicles.iter().all(|v| v.controller.is_some()) {
        return Err(Error::from(crate::ScenarioError::Key {
            path,
            key: "vehicles".into(),
            reason: "every vehicle names its own controller: there is no controller to compare (the \
                     compared controller flies the vehicles that name none)"
                .into(),
        }));
    }
    let mut labels = Vec::new();
    let mut flights: Vec<(String, Vec<scenario::Override>, Scenario)> = Vec::new();
    for c in opts.controllers {
        let mut o = opts.overrides.to_vec();
        o.extend(c.overrides()?);
        let sc = scenario::load(opts.scenario, &o)?.0;
        labels.push(c.label.clone().unwrap_or_else(|| c.kind.clone()));
        flights.push((String::new(), o, sc));
    }
    super::spec::distinct(&mut labels);
    for (f, l) in flights.iter_mut().zip(labels) {
        f.0 = l;
    }
    let done = crate::session::in_threads(&flights, opts.out, |(label, o, sc)| {
        let dir = opts.out.join(label);
        let job = Job {
            scenario: sc,
            source: opts.scenario,
            overrides: o,
            dir: &dir,
            record: false,
        };
        crate::fleet_run::run_fleet_job(&session.with_progress(crate::progress::Progress::Quiet), &job)
    })?;
    let mut entries: Vec<FleetEntry> = done
        .iter()
        .zip(&flights)
        .map(|(d, (label, _, sc))| entry(label, d, sc))
        .collect();
    let key = |e: &FleetEntry| {
        let rmse = if e.mean_rmse_position_m.is_finite() {
            e.mean_rmse_position_m
        } else {
            f64::INFINITY
        };
        (std::cmp::Reverse(e.completed), rmse)
    };
    entries.sort_by(|a, b| key(a).partial_cmp(&key(b)).unwrap_or(std::cmp::Ordering::Equal));
    for (i, e) in entries.iter_mut().enumerate() {
        e.rank = i + 1;
    }
    let comparison = FleetComparison {
        scenario: base.name.clone(),
        window_s: base.metrics.window_s,
        entries,
    };
    crate::output::write_atomic(&opts.out.join("compare.md"), markdown(&comparison).as_bytes())?;
    crate::summary::write_json(&opts.out.join("compare.json"), &comparison)?;
    Ok(comparison)
}

fn entry(label: &str, d: &crate::fleet_run::FleetDone, sc: &Scenario) -> FleetEntry {
    let vehicles: Vec<FleetVehicleRow> = d
        .reports
        .iter()
        .zip(&sc.vehicles)
        .map(|(r, v)| {
            let e = &r.metrics.rmse;
            FleetVehicleRow {
                name: v.name.clone(),
                controller: r.controller.clone(),
                status: r.status,
                rmse_position_m: (e.x * e.x + e.y * e.y + e.z * e.z).sqrt(),
                collisions: r.contacts.len(),
                simulated_s: r.simulated_s,
            }
        })
        .collect();
    let ok: Vec<f64> = vehicles
        .iter()
        .filter(|v| v.status == Status::Completed)
        .map(|v| v.rmse_position_m)
        .collect();
    FleetEntry {
        rank: 0,
        controller: label.to_string(),
        status: d.status,
        completed: ok.len(),
        mean_rmse_position_m: if ok.is_empty() {
            f64::NAN
        } else {
            ok.iter().sum::<f64>() / ok.len() as f64
        },
        worst_rmse_position_m: ok.iter().copied().fold(f64::NAN, f64::max),
        collisions: vehicles.iter().map(|v| v.collisions).sum(),
        vehicles,
        dir: d.dir.path().to_path_buf(),
    }
}

/// The comparison as a Markdown table: a row per controller, then each vehicle's outcome.
pub fn markdown(c: &FleetComparison) -> String {
    let mut s = format!(
        "# {}: {} vehicles, RMSE over [{}, {}] s\n\n\
         | rank | controller | completed | mean position RMSE (m) | worst (m) | collisions | status |\n\
         |---|---|---|---|---|---|---|\n",
        c.scenario,
        c.entries.first().map_or(0, |e| e.vehicles.len()),
        c.window_s[0],
        c.window_s[1]
    );
    for e in &c.entries {
        let _ = writeln!(
            s,
            "| {} | {} | {}/{} | {:.4} | {:.4} | {} | {} |",
            e.rank,
            e.controller,
            e.completed,
            e.vehicles.len(),
            e.mean_rmse_position_m,
            e.worst_rmse_position_m,
            e.collisions,
            e.status.as_str()
        );
    }
    s.push_str("\n| controller | vehicle | flew | status | position RMSE (m) | collisions | ended (s) |\n|---|---|---|---|---|---|---|\n");
    for e in &c.entries {
        for v in &e.vehicles {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {:.4} | {} | {:.2} |",
                e.controller,
                v.name,
                v.controller,
                v.status.as_str(),
                v.rmse_position_m,
                v.collisions,
                v.simulated_s
            );
        }
    }
    s
}
