//! Scenarios compiled into the binary, so that `quadsim repro` works from any folder, and the
//! [`Resolver`] that hands them to the core's loader.

use std::borrow::Cow;
use std::path::{Path, PathBuf};

use quadsim_core::ScenarioError;
use quadsim_core::scenario::{Override, Resolver, Scenario, load_with};

/// (name, file name, TOML text) of the built-in scenarios.
pub const BUILTIN: &[(&str, &str, &str)] = &[
    (
        "paper_fault_free",
        "paper_fault_free.toml",
        include_str!("../../assets/scenarios/paper_fault_free.toml"),
    ),
    (
        "paper_sensor_fault",
        "paper_sensor_fault.toml",
        include_str!("../../assets/scenarios/paper_sensor_fault.toml"),
    ),
    (
        "paper_actuator_sensor_fault",
        "paper_actuator_sensor_fault.toml",
        include_str!("../../assets/scenarios/paper_actuator_sensor_fault.toml"),
    ),
    ("hover", "hover.toml", include_str!("../../assets/scenarios/hover.toml")),
    (
        "step_response",
        "step_response.toml",
        include_str!("../../assets/scenarios/step_response.toml"),
    ),
    (
        "obstacle_gusts",
        "obstacle_gusts.toml",
        include_str!("../../assets/scenarios/obstacle_gusts.toml"),
    ),
    (
        "gust_rejection",
        "gust_rejection.toml",
        include_str!("../../assets/scenarios/gust_rejection.toml"),
    ),
    (
        "collision",
        "collision.toml",
        include_str!("../../assets/scenarios/collision.toml"),
    ),
    (
        "rotor_failure",
        "rotor_failure.toml",
        include_str!("../../assets/scenarios/rotor_failure.toml"),
    ),
    (
        "figure_eight",
        "figure_eight.toml",
        include_str!("../../assets/scenarios/figure_eight.toml"),
    ),
    (
        "circle",
        "circle.toml",
        include_str!("../../assets/scenarios/circle.toml"),
    ),
    (
        "rotor_loss_flight",
        "rotor_loss_flight.toml",
        include_str!("../../assets/scenarios/rotor_loss_flight.toml"),
    ),
    (
        "upset_recovery",
        "upset_recovery.toml",
        include_str!("../../assets/scenarios/upset_recovery.toml"),
    ),
    (
        "waypoints",
        "waypoints.toml",
        include_str!("../../assets/scenarios/waypoints.toml"),
    ),
    (
        "camera_obstacles",
        "camera_obstacles.toml",
        include_str!("../../assets/scenarios/camera_obstacles.toml"),
    ),
    (
        "camera_faults",
        "camera_faults.toml",
        include_str!("../../assets/scenarios/camera_faults.toml"),
    ),
    (
        "aero_terms_flight",
        "aero_terms_flight.toml",
        include_str!("../../assets/scenarios/aero_terms_flight.toml"),
    ),
    (
        "battery_cell_loss",
        "battery_cell_loss.toml",
        include_str!("../../assets/scenarios/battery_cell_loss.toml"),
    ),
    (
        "formation_figure_eight",
        "formation_figure_eight.toml",
        include_str!("../../assets/scenarios/formation_figure_eight.toml"),
    ),
    (
        "vehicle_collision",
        "vehicle_collision.toml",
        include_str!("../../assets/scenarios/vehicle_collision.toml"),
    ),
    (
        "crossing_downwash",
        "crossing_downwash.toml",
        include_str!("../../assets/scenarios/crossing_downwash.toml"),
    ),
    (
        "fleet_cameras",
        "fleet_cameras.toml",
        include_str!("../../assets/scenarios/fleet_cameras.toml"),
    ),
];

/// The `description` of a built-in scenario's TOML text (empty when it has none).
pub fn description(text: &str) -> Result<String, toml::de::Error> {
    let table: toml::Table = toml::from_str(text)?;
    Ok(table
        .get("description")
        .and_then(toml::Value::as_str)
        .unwrap_or_default()
        .to_string())
}

/// The TOML text and file name of a built-in scenario, by name (`paper_sensor_fault`) or file
/// name (`paper_sensor_fault.toml`).
pub fn builtin(name: &str) -> Option<(&'static str, &'static str)> {
    BUILTIN
        .iter()
        .find(|(n, f, _)| *n == name || *f == name)
        .map(|(_, f, text)| (*f, *text))
}

/// The built-in scenarios of this crate as a [`Resolver`]. Relative paths in them (their
/// airframe) resolve against `assets/scenarios/` of the source tree this crate was built from.
#[derive(Debug, Clone, Copy, Default)]
pub struct Builtins;

impl Resolver for Builtins {
    fn resolve(&self, name: &str) -> Option<(Cow<'static, str>, PathBuf)> {
        let (file, text) = builtin(name)?;
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("assets/scenarios")
            .join(file);
        Some((Cow::Borrowed(text), path))
    }

    fn names(&self) -> Vec<String> {
        BUILTIN.iter().map(|(n, _, _)| n.to_string()).collect()
    }
}

/// Loads a scenario from a file, or from the built-in scenarios when `name` is not a file
/// (`paper_sensor_fault`): [`load_with`] and [`Builtins`].
pub fn load(name: &str, overrides: &[Override]) -> Result<(Scenario, PathBuf), ScenarioError> {
    load_with(name, overrides, &Builtins)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_parses_and_has_a_description() {
        for (name, _, text) in BUILTIN {
            let d = description(text).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(!d.trim().is_empty(), "{name} has no description");
        }
    }

    #[test]
    fn every_scenario_file_shipped_is_a_builtin() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios");
        for entry in std::fs::read_dir(&dir).unwrap() {
            let file = entry.unwrap().file_name().into_string().unwrap();
            if file.ends_with(".toml") {
                assert!(builtin(&file).is_some(), "{file} is shipped but not a built-in");
            }
        }
    }
}
