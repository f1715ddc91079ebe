//! Scenarios compiled into the binary, so that `quadsim repro` works from any folder.

/// (name, file name, TOML text) of the built-in scenarios.
pub const BUILTIN: &[(&str, &str, &str)] = &[
    (
        "paper_fault_free",
        "paper_fault_free.toml",
        include_str!("../../../assets/scenarios/paper_fault_free.toml"),
    ),
    (
        "paper_sensor_fault",
        "paper_sensor_fault.toml",
        include_str!("../../../assets/scenarios/paper_sensor_fault.toml"),
    ),
    (
        "paper_actuator_sensor_fault",
        "paper_actuator_sensor_fault.toml",
        include_str!("../../../assets/scenarios/paper_actuator_sensor_fault.toml"),
    ),
    (
        "hover",
        "hover.toml",
        include_str!("../../../assets/scenarios/hover.toml"),
    ),
    (
        "step_response",
        "step_response.toml",
        include_str!("../../../assets/scenarios/step_response.toml"),
    ),
    (
        "obstacle_gusts",
        "obstacle_gusts.toml",
        include_str!("../../../assets/scenarios/obstacle_gusts.toml"),
    ),
    (
        "gust_rejection",
        "gust_rejection.toml",
        include_str!("../../../assets/scenarios/gust_rejection.toml"),
    ),
    (
        "collision",
        "collision.toml",
        include_str!("../../../assets/scenarios/collision.toml"),
    ),
    (
        "rotor_failure",
        "rotor_failure.toml",
        include_str!("../../../assets/scenarios/rotor_failure.toml"),
    ),
    (
        "figure_eight",
        "figure_eight.toml",
        include_str!("../../../assets/scenarios/figure_eight.toml"),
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
