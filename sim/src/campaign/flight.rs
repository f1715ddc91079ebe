//! The one call into the simulator per campaign run: scenario from the base text and the run's
//! overrides, controller, then `runner::run_on` with no log and no progress; the recording is
//! kept only until the run is measured (recovery after each fault, control effort: see
//! [`results::Measured`]), then dropped (the campaign keeps the metrics only). Kept in one place: the run loop and the controller
//! registry are being reworked, and only this file needs to follow.

use std::time::Instant;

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
        let built = runner::build_plant(&sc).map_err(|e| e.to_string())?;
        let mut ctrl = factory(&sc, &built.info).map_err(|e| e.to_string())?;
        let opts = RunOptions {
            csv: None,
            record: true,
            cancel,
        };
        let report = runner::run_on(&sc, built, ctrl.as_mut(), opts, &mut []).map_err(|e| e.to_string())?;
        Ok((sc, report))
    }));
    let outcome = outcome.unwrap_or_else(|p| Err(format!("panicked: {}", runner::panic_message(&p))));
    let wall_s = start.elapsed().as_secs_f64();
    match &outcome {
        Ok((sc, report)) => results::record(plan, spec, Ok(&results::Measured::new(sc, report)), wall_s),
        Err(why) => results::record(plan, spec, Err(why.clone()), wall_s),
    }
}
