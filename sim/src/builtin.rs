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
];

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
