//! What the physics tests of the scenario sections share: a scenario of a section on one
//! plant, and an open-loop flight at the hover wrench the controller believes in.

use quadsim_controllers::{AirframeInfo, Command};

use super::{Simulation, build_plant};
use crate::plant::VehicleState;
use crate::scenario::{Scenario, load_str};

/// The project's x_quad airframe file.
pub fn urdf() -> String {
    format!("{}/../../urdf/x_quad.urdf", env!("CARGO_MANIFEST_DIR"))
}

/// A scenario of `duration_s` on `plant` (`paper`; or `fast`, `rigid` flying x_quad from its
/// hover speed, without body drag), starting 5 m up, with `body` appended (TOML).
pub fn scenario(plant: &str, duration_s: f64, body: &str) -> Scenario {
    let (airframe, rigid) = if plant == "paper" {
        (String::new(), "")
    } else {
        (
            format!("airframe = \"{}\"\n", urdf()),
            "[plant.rigid]\nstart_at_hover_speed = true\ndrag_coefficient = 0.0\n",
        )
    };
    let text = format!(
        "duration = {duration_s}\n{airframe}[plant]\nkind = \"{plant}\"\n{rigid}[initial]\nposition_m = [0.0, 0.0, 5.0]\n\
         [controller]\nkind = \"pid\"\n{body}\n"
    );
    load_str(&text, "open_loop.toml".as_ref(), &[]).expect("scenario")
}

/// How an open-loop flight ended.
pub struct Flown {
    /// The true state at the end.
    pub state: VehicleState,
    /// What the controller was told of the airframe.
    pub info: AirframeInfo,
    /// The physics step, s.
    pub dt_s: f64,
}

/// Flies `sc` open loop at the wrench the controller believes is hover (its mass times
/// gravity).
pub fn hover(sc: &Scenario) -> Flown {
    let built = build_plant(sc).expect("plant");
    let info = built.info.clone();
    let dt_s = 1.0 / built.physics_hz;
    let wrench = [info.mass_kg * info.gravity_m_s2, 0.0, 0.0, 0.0];
    let mut sim = Simulation::new(sc, built, Vec::new()).expect("simulation");
    while sim.observe().is_some() {
        sim.apply(Command::Wrench(wrench), None, &[], &mut []).expect("apply");
    }
    Flown {
        state: *sim.state(),
        info,
        dt_s,
    }
}

/// Physics ticks `n dt` of a 1 s flight inside [start_s, end_s).
pub fn ticks_within(start_s: f64, end_s: f64, dt_s: f64) -> f64 {
    let per_s = (1.0 / dt_s).round() as usize;
    (0..per_s)
        .filter(|&n| (start_s..end_s).contains(&(n as f64 / per_s as f64)))
        .count() as f64
}
