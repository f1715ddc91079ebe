//! What `quadsim check` says about a scenario outside the envelope of the paper's controllers
//! ([`quadsim_controllers::envelope`]): an additive actuator fault larger than the controller
//! compensates, an initial roll or pitch rate the airframe's torque cannot stop in time.

use quadsim_controllers::AirframeInfo;
use quadsim_controllers::envelope::Envelope;
use quadsim_controllers::registry::{BuildContext, itsmc_config};

use crate::faults::InputChannel;
use crate::runner;
use crate::scenario::Scenario;

/// The warnings for `sc` flown on `info` (the airframe as its plant reports it): none unless
/// its controller is `proposed` or `baseline`, or when their configuration does not build (the
/// build reports that).
pub fn warnings(sc: &Scenario, info: &AirframeInfo) -> Vec<String> {
    let kind = sc.controller.kind.as_str();
    if kind != "proposed" && kind != "baseline" {
        return Vec::new();
    }
    let Ok(params) = runner::controller_params(sc) else {
        return Vec::new();
    };
    let base_dir = sc.source.parent().unwrap_or(std::path::Path::new("."));
    let ctx = BuildContext {
        airframe: info,
        control_dt_s: 1.0 / sc.rates.control_hz,
        base_dir,
    };
    let Ok(cfg) = itsmc_config(&params, kind, &ctx) else {
        return Vec::new();
    };
    let env = Envelope::of(&cfg, info);
    let mut out = Vec::new();
    for (i, f) in sc.faults.actuator.iter().enumerate() {
        let channel = match f.channel {
            InputChannel::Thrust => 0,
            InputChannel::Roll => 1,
            InputChannel::Pitch => 2,
            InputChannel::Yaw => 3,
        };
        if let Some(w) = env.fault_warning(channel, peak(&f.signal, f.start_s, f.end_s, sc.duration)) {
            out.push(format!("faults.actuator[{i}]: {w}"));
        }
    }
    for axis in 0..2 {
        if let Some(w) = env.rate_warning(axis, sc.initial.euler_rate_rad_s[axis]) {
            out.push(format!("initial.euler_rate_rad_s[{axis}]: {w}"));
        }
    }
    out
}

/// The largest magnitude an additive fault signal reaches during the run.
fn peak(signal: &crate::signal::Signal, start_s: f64, end_s: Option<f64>, duration_s: f64) -> f64 {
    use crate::signal::Signal;
    let end = end_s.unwrap_or(duration_s).min(duration_s);
    match *signal {
        Signal::Step { value } | Signal::Ramp { value, .. } => value.abs(),
        Signal::Sine { offset, amplitude, .. } => offset.abs() + amplitude.abs(),
        Signal::Drift { rate_per_s } => (rate_per_s * (end - start_s).max(0.0)).abs(),
        Signal::Stuck { .. } | Signal::Scale { .. } | Signal::Dropout { .. } | Signal::Delay { .. } => 0.0,
    }
}
