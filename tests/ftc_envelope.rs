//! The paper's fault-tolerant stack away from its own vehicle and from hover (issue 18): on
//! every airframe of `urdf/` (the paper's '+' quad, an X quad, the Crazyflie, a racer and a
//! hexarotor), and on the public anchors when they are present, the proposed controller
//!
//! - recovers from a 45 deg roll and from an 8 rad/s roll rate at 2 m: no crash, and back
//!   within 0.3 m of the set point 4 s after the start, staying there;
//! - survives the flagship's roll-torque fault (`obstacle_gusts`: 0.3 N m on the paper
//!   airframe, 83 % of its hover roll authority) scaled to 83 % of each airframe's own hover
//!   roll authority, back within 0.3 m by 8 s after the fault's onset at 2 s, where the
//!   baseline, which does not estimate the fault, crashes or ends farther away.

use quadsim::controllers::design::hover_torque_authority;
use quadsim::runner::{RunReport, Status, build_plant};

use crate::common::{airframes, scenario, simulate};

/// The set point, m.
const HOLD_M: [f64; 3] = [0.0, 0.0, 2.0];
/// Distance from the set point that counts as recovered, m.
const BAND_M: f64 = 0.3;
/// Share of the hover roll authority that the flagship's fault takes on the paper airframe.
const FLAGSHIP_SHARE: f64 = 0.83;

/// Hover at [`HOLD_M`] in the rigid world without ground, rotors at hover speed, with
/// `controller` and the extra overrides.
fn hold(airframe: &std::path::Path, controller: &str, duration_s: f64, extra: &[String]) -> RunReport {
    let mut set = vec![
        "plant.kind=rigid".to_string(),
        "plant.rigid.ground=false".to_string(),
        "plant.rigid.start_at_hover_speed=true".to_string(),
        format!("airframe={}", airframe.display()),
        format!("duration={duration_s}"),
        "initial.position_m=[0.0, 0.0, 2.0]".to_string(),
        "reference.initial={ position_m = [0.0, 0.0, 2.0], yaw_rad = 0.0 }".to_string(),
        format!("controller.kind={controller}"),
        format!("metrics.window_s=[0.0, {duration_s}]"),
    ];
    set.extend(extra.iter().cloned());
    let refs: Vec<&str> = set.iter().map(String::as_str).collect();
    simulate(&scenario("hover", &refs), None)
}

/// Distance from the set point at each logged row, with the row's time.
fn distance(r: &RunReport) -> Vec<(f64, f64)> {
    let col = |n: &str| r.recording.column(n).unwrap_or_else(|| panic!("column {n}"));
    let (t, x, y, z) = (col("t"), col("x"), col("y"), col("z"));
    (0..t.len())
        .map(|i| {
            let d = [x[i] - HOLD_M[0], y[i] - HOLD_M[1], z[i] - HOLD_M[2]];
            (t[i], (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
        })
        .collect()
}

/// The last time the vehicle was farther than [`BAND_M`] from the set point (0 if never).
fn last_outside(r: &RunReport) -> f64 {
    distance(r)
        .into_iter()
        .filter(|&(_, d)| d > BAND_M)
        .map(|(t, _)| t)
        .fold(0.0, f64::max)
}

fn name(p: &std::path::Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

fn assert_recovers(start: &str, override_: &str) {
    for af in airframes() {
        let r = hold(&af, "proposed", 6.0, &[override_.to_string()]);
        let what = format!("{} from {start}", name(&af));
        assert_eq!(r.status, Status::Completed, "{what}: {:?}", r.reason);
        let back = last_outside(&r);
        assert!(back <= 4.0, "{what}: still {BAND_M} m away at t = {back:.2} s");
    }
}

#[test]
fn the_proposed_controller_recovers_from_a_45_degree_roll_on_every_airframe() {
    assert_recovers("45 deg", "initial.euler_rad=[0.7853981633974483, 0.0, 0.0]");
}

#[test]
fn the_proposed_controller_recovers_from_an_8_rad_s_roll_rate_on_every_airframe() {
    assert_recovers("8 rad/s", "initial.euler_rate_rad_s=[8.0, 0.0, 0.0]");
}

#[test]
fn the_flagship_roll_fault_at_83_percent_of_hover_authority_is_survived_and_the_baseline_is_not() {
    for af in airframes() {
        // The hover roll authority of the airframe as the rigid plant gives it to controllers.
        let probe = scenario("hover", &["plant.kind=rigid", &format!("airframe={}", af.display())]);
        let info = build_plant(&probe).expect("plant").info;
        let fault = FLAGSHIP_SHARE * hover_torque_authority(&info)[0];
        let set = format!(
            "faults.actuator=[{{ channel = \"roll\", start_s = 2.0, signal = {{ shape = \"step\", value = {fault} }} }}]"
        );
        let what = format!("{} with a {fault:.4} N m roll fault", name(&af));
        let proposed = hold(&af, "proposed", 10.0, std::slice::from_ref(&set));
        assert_eq!(proposed.status, Status::Completed, "{what}: {:?}", proposed.reason);
        let back = last_outside(&proposed);
        assert!(back <= 8.0, "{what}: still {BAND_M} m away at t = {back:.2} s");
        let baseline = hold(&af, "baseline", 10.0, &[set]);
        let end = |r: &RunReport| distance(r).last().map_or(f64::INFINITY, |&(_, d)| d);
        assert!(
            baseline.status != Status::Completed || end(&baseline) > end(&proposed),
            "{what}: the baseline ({:?}, {:.3} m from the set point) did as well as the proposed ({:.3} m)",
            baseline.status,
            end(&baseline),
            end(&proposed)
        );
    }
}

/// The yaw-rate gain limit had the sign of the rotor-inertia zero wrong and capped `px4`'s yaw
/// loop far below what the actuator allows: after rotor 1 lost 50 % of its thrust, cf2x spun
/// at 5.8 rad/s and the racer at 4.1 rad/s (mean |r| over 10 to 20 s). Both keep
/// thrust-to-weight above 2, so rotor 1 can still make its share at twice the hover w^2 and a
/// yaw equilibrium exists: the yaw rate now stays below 0.5 rad/s.
#[test]
fn px4_holds_its_heading_after_a_50_percent_rotor_loss_on_small_and_fast_airframes() {
    for af in ["urdf/cf2x.urdf", "urdf/racer.urdf"] {
        let path = crate::common::airframe_path(af);
        let sc = scenario(
            "assets/scenarios/rotor_loss_flight.toml",
            &[
                &format!("airframe={}", path.display()),
                "controller.kind=px4",
                "faults.rotor=[{ rotor = 1, start_s = 6.0, effect = { kind = \"loss_of_effectiveness\", fraction = 0.5 } }]",
            ],
        );
        let r = simulate(&sc, None);
        assert_eq!(r.status, Status::Completed, "{af}: {:?}", r.reason);
        let t = r.recording.column("t").expect("t");
        let yaw_rate = r.recording.column("r").expect("r");
        let late: Vec<f64> = t
            .iter()
            .zip(&yaw_rate)
            .filter(|(t, _)| **t > 10.0)
            .map(|(_, r)| r.abs())
            .collect();
        let mean = late.iter().sum::<f64>() / late.len() as f64;
        assert!(mean < 0.5, "{af}: mean |yaw rate| {mean:.2} rad/s over 10 to 20 s");
    }
}
