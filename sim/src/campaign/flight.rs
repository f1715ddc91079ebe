//! The one call into the simulator per campaign run: scenario from the base text and the run's
//! overrides, controller, then `runner::run_on` with no log, no recording and no progress (the
//! campaign keeps the metrics only); a scenario with `[[vehicles]]` flies its whole fleet
//! (`runner::run_fleet`) and keeps its worst vehicle ([`results::record_fleet`]). When a kept metric needs the time series (recovery after
//! each fault, control effort: see [`results::Measured`]), a sink keeps the few columns they
//! read ([`Rows`]) until the run is measured. Kept in one place: the run loop and the controller
//! registry are being reworked, and only this file needs to follow.

use std::time::Instant;

use crate::error::SimError;
use crate::log::{Recording, base_name};
use crate::runner::RowSink;

use quadsim_controllers::registry::Registry;
use quadsim_controllers::{AirframeInfo, Controller};

use super::expand::{Plan, RunSpec};
use super::results::{self, RunResult};
use crate::error::Error;
use crate::runner::{self, RunOptions};
use crate::scenario::{self, Scenario};

/// Builds the controller of a run (the scenario's `controller.kind`) for the airframe its plant
/// reports.
pub type ControllerFactory<'a> = dyn Fn(&Scenario, &AirframeInfo) -> Result<Box<dyn Controller>, Error> + Sync + 'a;

/// The controllers of `registry`, by `controller.kind`, as a [`ControllerFactory`] (what
/// `quadsim campaign` flies with: the registry of the session).
pub fn from_registry(
    registry: &Registry,
) -> impl Fn(&Scenario, &AirframeInfo) -> Result<Box<dyn Controller>, Error> + Sync + '_ {
    move |sc, info| Ok(runner::build_controller_for(sc, info, registry)?)
}

/// Builds what `sc` flies and its controllers (every vehicle's, for a scenario with
/// `[[vehicles]]`): the check a campaign makes of its base scenario, controllers and axis values
/// before anything flies.
pub fn check_builds(sc: &Scenario, registry: &Registry) -> Result<(), SimError> {
    if sc.vehicles.is_empty() {
        let built = runner::build_plant(sc)?;
        runner::build_controller_for(sc, &built.info, registry)?;
        return Ok(());
    }
    let views = sc.vehicle_views().map_err(|crate::check::Invalid { key, reason }| {
        SimError::Scenario(crate::ScenarioError::Key {
            path: sc.source.clone(),
            key,
            reason,
        })
    })?;
    let built = runner::build_fleet(sc, &views, &mut runner::AirframeCache::new())?;
    for (view, info) in views.iter().zip(&built.infos) {
        runner::build_controller_for(view, info, registry)?;
    }
    Ok(())
}

/// What a campaign run flew: one vehicle (its scenario, report and kept rows), or a fleet (each
/// vehicle's view and report, its recording kept when a metric needs rows).
enum Flown {
    One(Box<(Scenario, runner::RunReport, Recording)>),
    Fleet(Vec<Scenario>, Vec<runner::RunReport>),
}

/// Flies the fleet of `sc`: each vehicle's controller from `factory`, no log.
fn fly_fleet(
    sc: &Scenario,
    factory: &ControllerFactory<'_>,
    record: bool,
    cancel: Option<&std::sync::atomic::AtomicBool>,
) -> Result<Flown, String> {
    let views = sc.vehicle_views().map_err(|e| e.to_string())?;
    let built = runner::build_fleet(sc, &views, &mut runner::AirframeCache::new()).map_err(|e| e.to_string())?;
    let mut controllers = Vec::with_capacity(views.len());
    for (view, info) in views.iter().zip(&built.infos) {
        controllers.push(factory(view, info).map_err(|e| e.to_string())?);
    }
    let opts = RunOptions {
        csv: None,
        record,
        cancel,
    };
    let reports = runner::run_fleet(&views, built, &mut controllers, &[], opts).map_err(|e| e.to_string())?;
    Ok(Flown::Fleet(views, reports))
}

/// Flies run `spec` and returns its result. Never fails: a scenario or controller that cannot be
/// built, a run that ends in `error` and a panic anywhere in the run are all recorded.
/// `cancel` ends the run early (status `interrupted`).
pub fn fly(
    plan: &Plan,
    spec: &RunSpec,
    factory: &ControllerFactory<'_>,
    cancel: Option<&std::sync::atomic::AtomicBool>,
) -> RunResult {
    let start = Instant::now();
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| -> Result<_, String> {
        let base = &plan.campaign.base;
        let sc = scenario::load_str(&base.text, &base.path, &plan.overrides(spec)).map_err(|e| e.to_string())?;
        let needs_rows = plan.campaign.metrics.iter().any(|m| results::needs_rows(m));
        if !sc.vehicles.is_empty() {
            return fly_fleet(&sc, factory, needs_rows, cancel);
        }
        let built = runner::build_plant(&sc).map_err(|e| e.to_string())?;
        let mut ctrl = factory(&sc, &built.info).map_err(|e| e.to_string())?;
        let opts = RunOptions {
            csv: None,
            record: false,
            cancel,
        };
        let mut rows = Rows::default();
        let report = if needs_rows {
            runner::run_on(&sc, built, ctrl.as_mut(), opts, &mut [&mut rows])
        } else {
            runner::run_on(&sc, built, ctrl.as_mut(), opts, &mut [])
        }
        .map_err(|e| e.to_string())?;
        Ok(Flown::One(Box::new((sc, report, rows.recording))))
    }));
    let outcome = outcome.unwrap_or_else(|p| Err(format!("panicked: {}", runner::panic_message(&p))));
    let wall_s = start.elapsed().as_secs_f64();
    match &outcome {
        Ok(Flown::One(one)) => {
            let (sc, report, rows) = &**one;
            results::record(plan, spec, Ok(&results::Measured::new(sc, report, rows)), wall_s)
        }
        Ok(Flown::Fleet(views, reports)) => {
            let measured: Vec<results::Measured<'_>> = views
                .iter()
                .zip(reports)
                .map(|(view, r)| results::Measured::new(view, r, &r.recording))
                .collect();
            results::record_fleet(plan, spec, &measured, wall_s)
        }
        Err(why) => results::record(plan, spec, Err(why.clone()), wall_s),
    }
}

/// The columns recovery and control effort read (position, reference, applied wrench, time).
pub const MEASURED_COLUMNS: [&str; 11] = ["t", "x", "y", "z", "ref_x", "ref_y", "ref_z", "U1", "U2", "U3", "U4"];

/// A sink that keeps [`MEASURED_COLUMNS`] of each row (a tenth of a full recording).
#[derive(Debug, Default)]
pub struct Rows {
    picks: Vec<usize>,
    row: Vec<f64>,
    /// The kept columns.
    pub recording: Recording,
}

impl RowSink for Rows {
    fn columns(&mut self, columns: &[String]) -> Result<(), SimError> {
        let found: Vec<(usize, &str)> = MEASURED_COLUMNS
            .iter()
            .filter_map(|want| columns.iter().position(|c| base_name(c) == *want).map(|i| (i, *want)))
            .collect();
        self.picks = found.iter().map(|(i, _)| *i).collect();
        self.recording = Recording::new(found.iter().map(|(_, n)| n.to_string()).collect());
        Ok(())
    }

    fn row(&mut self, row: &[f64]) -> Result<(), SimError> {
        self.row.clear();
        self.row.extend(self.picks.iter().map(|&i| row[i]));
        self.recording.push(&self.row);
        Ok(())
    }
}
