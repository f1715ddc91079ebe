//! Fault onsets from a scenario's fault schedule, for the vertical markers of the figures.

use serde::Serialize;

use crate::faults::FaultsConfig;
use crate::metrics::effective_window;
use crate::scenario::Scenario;

/// The zoom panel is drawn only when its window is at most this fraction of the run.
const ZOOM_MAX_FRACTION: f64 = 0.8;

/// One marked instant: the faults that start at `t_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct Onset {
    /// Onset time, s.
    pub t_s: f64,
    /// Short label: the faulty channels (`gyro_p`, `u_a pitch`, `rotor 2`), comma-separated.
    pub label: String,
}

/// What the figures mark besides their lines.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Marks {
    /// Fault onsets, in time order.
    pub onsets: Vec<Onset>,
    /// Time window of the zoom panel beside each panel, s (none: no zoom panel).
    pub zoom_s: Option<[f64; 2]>,
}

impl Marks {
    /// The marks of a scenario: its fault onsets, and a zoom on its RMSE window (the
    /// post-fault window of the paper's scenarios) when that is at most 80 % of the run.
    pub fn of(scenario: &Scenario) -> Self {
        let window = effective_window(scenario.metrics.window_s, scenario.duration);
        let short = window[1] - window[0] <= ZOOM_MAX_FRACTION * scenario.duration;
        Self {
            onsets: fault_onsets(&scenario.faults),
            zoom_s: (short && window[1] > window[0]).then_some(window),
        }
    }
}

/// The serde name of a channel (`gyro_p`), as written in scenario files.
fn name<T: Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        _ => "fault".to_string(),
    }
}

/// Every fault onset of the schedule, in time order; faults starting at the same instant
/// share one onset. Faults that change nothing (zero magnitude) have none.
pub fn fault_onsets(faults: &FaultsConfig) -> Vec<Onset> {
    let mut all: Vec<(f64, String)> = faults
        .sensor
        .iter()
        .filter(|f| !f.signal.is_null())
        .map(|f| (f.start_s, name(&f.channel)))
        .chain(
            faults
                .actuator
                .iter()
                .filter(|f| !f.signal.is_null())
                .map(|f| (f.start_s, format!("u_a {}", name(&f.channel)))),
        )
        .chain(
            faults
                .rotor
                .iter()
                .filter(|f| !f.effect.is_null())
                .map(|f| (f.start_s, format!("rotor {}", f.rotor))),
        )
        .chain(faults.battery.iter().map(|f| {
            let cells = if f.cells_lost == 1 { "cell" } else { "cells" };
            (f.start_s, format!("battery -{} {cells}", f.cells_lost))
        }))
        .filter(|(t, _)| t.is_finite())
        .collect();
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut onsets: Vec<Onset> = Vec::new();
    for (t_s, label) in all {
        match onsets.last_mut() {
            Some(last) if last.t_s == t_s => {
                if !last.label.split(", ").any(|l| l == label) {
                    last.label = format!("{}, {label}", last.label);
                }
            }
            _ => onsets.push(Onset { t_s, label }),
        }
    }
    onsets
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario;

    #[test]
    fn onsets_come_from_the_schedule() {
        let (sc, _) = scenario::load("paper_actuator_sensor_fault", &[]).unwrap();
        let onsets = fault_onsets(&sc.faults);
        let times: Vec<f64> = onsets.iter().map(|o| o.t_s).collect();
        assert_eq!(times, [40.0, 60.0, 80.0]);
        assert_eq!(onsets[0].label, "gyro_p");
        assert_eq!(onsets[1].label, "u_a pitch");
        assert_eq!(onsets[2].label, "gyro_r, u_a thrust");
        // Moving a fault moves its marker.
        let (sc, _) = scenario::load(
            "paper_actuator_sensor_fault",
            &["faults.actuator[0].start_s=55".parse().unwrap()],
        )
        .unwrap();
        let times: Vec<f64> = fault_onsets(&sc.faults).iter().map(|o| o.t_s).collect();
        assert_eq!(times, [40.0, 55.0, 80.0]);
        let (free, _) = scenario::load("paper_fault_free", &[]).unwrap();
        assert!(fault_onsets(&free.faults).is_empty());
    }

    /// A zero-magnitude fault (the no-fault point of a study) is accepted, flown, and has no
    /// onset: nothing to recover from.
    #[test]
    fn faults_of_zero_magnitude_have_no_onset() {
        let set = |s: &[&str]| -> Vec<crate::scenario::Override> { s.iter().map(|a| a.parse().unwrap()).collect() };
        let (sc, _) = scenario::load(
            "paper_actuator_sensor_fault",
            &set(&["faults.actuator[0].signal.value=0.0"]),
        )
        .unwrap();
        let times: Vec<f64> = fault_onsets(&sc.faults).iter().map(|o| o.t_s).collect();
        assert_eq!(times, [40.0, 80.0]);
        let (sc, _) = scenario::load("rotor_loss_flight", &set(&["faults.rotor[0].effect.fraction=0.0"])).unwrap();
        assert!(fault_onsets(&sc.faults).is_empty(), "{:?}", fault_onsets(&sc.faults));
        let (sc, _) = scenario::load("rotor_loss_flight", &set(&["faults.rotor[0].effect.fraction=0.2"])).unwrap();
        assert_eq!(fault_onsets(&sc.faults).len(), 1);
    }

    /// A battery cell loss is an onset like any fault (plots, recovery, the video's markers).
    #[test]
    fn a_cell_loss_is_an_onset() {
        let set = |s: &[&str]| -> Vec<crate::scenario::Override> { s.iter().map(|a| a.parse().unwrap()).collect() };
        let (sc, _) = scenario::load(
            "rotor_loss_flight",
            &set(&[
                "faults.rotor=[]",
                "plant.rigid.battery.enabled=true",
                "faults.battery=[{start_s=7.5, cells_lost=1}]",
            ]),
        )
        .unwrap();
        let onsets = fault_onsets(&sc.faults);
        assert_eq!(onsets.len(), 1, "{onsets:?}");
        assert_eq!((onsets[0].t_s, onsets[0].label.as_str()), (7.5, "battery -1 cell"));
    }

    #[test]
    fn marks_zoom_on_the_rmse_window() {
        let (sc, _) = scenario::load("paper_sensor_fault", &[]).unwrap();
        let m = Marks::of(&sc);
        assert_eq!(m.zoom_s, Some([40.0, 100.0]));
        assert_eq!(m.onsets.len(), 2);
        // A window over the whole run needs no zoom.
        let (sc, _) = scenario::load(
            "paper_sensor_fault",
            &["metrics.window_s=[0.0, 100.0]".parse().unwrap()],
        )
        .unwrap();
        assert_eq!(Marks::of(&sc).zoom_s, None);
    }
}
