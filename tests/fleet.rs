//! Several vehicles in one world (`[[vehicles]]`): far apart they fly exactly as alone, a
//! crashed vehicle falls while the others fly on, formations follow their leader, vehicles
//! collide with each other.

use std::path::{Path, PathBuf};

use quadsim::fleet_run::{FleetDone, run_fleet_job};
use quadsim::runner::Status;
use quadsim::scenario::{Override, Scenario, load};
use quadsim::session::Job;

use crate::common::{session, temp_dir};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Loads scenario text as if it were a file of `assets/scenarios/` (so its relative airframe
/// paths resolve).
fn from_text(text: &str, set: &[&str]) -> Scenario {
    let o: Vec<Override> = set.iter().map(|s| s.parse().expect("override")).collect();
    quadsim::scenario::load_str(text, &root().join("assets/scenarios/probe.toml"), &o).expect("scenario loads")
}

fn fly(sc: &Scenario, dir: &Path) -> FleetDone {
    let job = Job {
        scenario: sc,
        source: "test",
        overrides: &[],
        dir,
        record: true,
    };
    run_fleet_job(&session(), &job).expect("fleet flies")
}

/// Two vehicles 100 m apart, with sensor noise, turbulence, a rotor fault on one and
/// different controllers and airframes.
const FAR_APART: &str = r#"
name = "far_apart"
duration = 6.0
seed = 11
airframe = "../../urdf/cf2x.urdf"
[plant]
kind = "rigid"
[plant.rigid]
start_at_hover_speed = true
[sensors.gyro]
noise_density = 0.002
[sensors.position]
std = [0.01, 0.01, 0.01]
[[wind.layers]]
kind = "constant"
velocity_m_s = [1.0, 0.5, 0.0]
[[wind.layers]]
kind = "dryden"
intensity_m_s = [0.4, 0.4, 0.2]
scale_length_m = [20.0, 20.0, 5.0]
airspeed_m_s = 5.0
[controller]
kind = "pid"
[[vehicles]]
name = "a"
initial = { position_m = [0.0, 0.0, 1.0] }
reference.initial = { position_m = [0.5, 0.0, 1.2], yaw_rad = 0.0 }
faults.rotor = [{ rotor = 2, start_s = 3.0, effect = { kind = "loss_of_effectiveness", fraction = 0.3 } }]
[[vehicles]]
name = "b"
airframe = "../../urdf/x_quad.urdf"
controller = { kind = "px4" }
initial = { position_m = [100.0, 0.0, 1.0] }
reference.initial = { position_m = [100.0, 0.5, 1.5], yaw_rad = 0.3 }
"#;

#[test]
fn vehicles_far_apart_fly_exactly_as_each_would_alone() {
    let tmp = temp_dir("fleet_far_apart");
    let sc = from_text(FAR_APART, &[]);
    let done = fly(&sc, &tmp.join("fleet"));
    assert_eq!(done.status, Status::Completed, "{:?}", done.reports[0].reason);
    for v in &sc.vehicles {
        let vdir = tmp.join("fleet/vehicles").join(&v.name);
        // The vehicle's view, as written in its folder, flown alone.
        let (alone, _) = load(vdir.join("scenario.toml").to_str().unwrap(), &[]).expect("view loads");
        assert!(alone.vehicles.is_empty());
        let job = Job {
            scenario: &alone,
            source: "alone",
            overrides: &[],
            dir: &tmp.join(&v.name),
            record: false,
        };
        session().run_job(&job, &mut []).expect("alone flies");
        let fleet_log = std::fs::read(vdir.join("log.csv")).unwrap();
        let alone_log = std::fs::read(tmp.join(&v.name).join("log.csv")).unwrap();
        assert!(fleet_log.len() > 10_000, "{} bytes", fleet_log.len());
        assert!(
            fleet_log == alone_log,
            "vehicle {}: its log in the fleet differs from its log alone",
            v.name
        );
    }
    // The two vehicles did differ from each other (noise streams are the vehicle's).
    let a = &done.reports[0].recording;
    let (pa, pb) = (
        a.column("meas_p").unwrap(),
        done.reports[1].recording.column("meas_p").unwrap(),
    );
    assert!(pa.len() > 100 && pa != pb);
}

#[test]
fn vehicle_seeds_default_to_the_scenario_seed_plus_the_index() {
    let sc = from_text(FAR_APART, &["vehicles[1].seed=5"]);
    let views = sc.vehicle_views().unwrap();
    assert_eq!(views[0].seed, 11);
    assert_eq!(views[1].seed, 5);
    let sc = from_text(FAR_APART, &[]);
    let views = sc.vehicle_views().unwrap();
    assert_eq!(views[1].seed, 12);
    // One wind over the world: every view draws the turbulence from the scenario's seed.
    assert!(views.iter().all(|v| v.wind.seed == Some(11)));
}

#[test]
fn a_crashed_vehicle_falls_while_the_others_complete_and_each_is_reported() {
    let tmp = temp_dir("fleet_crashed");
    let (sc, _) = load("formation_figure_eight", &[]).unwrap();
    let done = fly(&sc, &tmp.join("f"));
    let status: Vec<Status> = done.reports.iter().map(|r| r.status).collect();
    assert_eq!(
        status,
        [Status::Completed, Status::Completed, Status::Crashed, Status::Completed]
    );
    assert_eq!(done.status, Status::Crashed);
    // The faulty vehicle ended after its fault, the others ran to the end.
    let fault_s = 14.0;
    assert!(done.reports[2].simulated_s > fault_s && done.reports[2].simulated_s < sc.duration);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.join("f/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "crashed");
    let vehicles = summary["vehicles"].as_array().unwrap();
    assert_eq!(vehicles.len(), 4);
    assert_eq!(vehicles[2]["name"], "right");
    assert_eq!(vehicles[2]["status"], "crashed");
    assert_eq!(vehicles[0]["status"], "completed");
    for v in vehicles {
        let dir = tmp.join("f").join(v["dir"].as_str().unwrap());
        let own: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
        assert_eq!(own["status"], v["status"]);
    }
    // An earlier run's files were not destroyed by a run that did not complete: none here, and
    // the folder has no `previous/` to remove.
    assert!(!tmp.join("f/previous").exists());
}

#[test]
fn a_follower_flies_its_leaders_reference_moved_by_its_offset_exactly() {
    let tmp = temp_dir("fleet_follower");
    let (sc, _) = load("formation_figure_eight", &["duration=6".parse().unwrap()]).unwrap();
    let done = fly(&sc, &tmp.join("f"));
    let lead = &done.reports[0].recording;
    for (i, v) in sc.vehicles.iter().enumerate().skip(1) {
        let offset = v.formation.as_ref().unwrap().offset_m;
        let r = &done.reports[i].recording;
        for (k, axis) in ["ref_x", "ref_y", "ref_z"].iter().enumerate() {
            let (a, b) = (lead.column(axis).unwrap(), r.column(axis).unwrap());
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(&b) {
                assert_eq!(*y, *x + offset[k], "{} {axis}", v.name);
            }
        }
        // It starts at the leader's start moved by the offset, too.
        let x0 = r.column("x").unwrap()[0];
        assert!((x0 - (lead.column("x").unwrap()[0] + offset[0])).abs() < 1e-9);
    }
}

#[test]
fn bad_vehicle_entries_are_named() {
    let o = |s: &str| -> Vec<Override> { vec![s.parse().unwrap()] };
    let cases: [(&str, &str); 6] = [
        ("vehicles[1].name=\"a\"", "vehicles[1].name"),
        ("vehicles[1].name=\"../x\"", "vehicles[1].name"),
        (
            "vehicles[1].formation={ leader = \"nobody\", offset_m = [0, 0, 0] }",
            "vehicles[1].formation",
        ),
        ("plant.kind=\"fast\"", "plant.kind"),
        (
            "vehicles[0].faults.rotor=[{ rotor = 9, start_s = 1, effect = { kind = \"failure\" } }]",
            "vehicles[0].faults.rotor[0].rotor",
        ),
        (
            "vehicles[1].initial.position_m=[0.01, 0, 1]",
            "vehicles[1].initial.position_m",
        ),
    ];
    for (set, key) in cases {
        let loaded = quadsim::scenario::load_str(FAR_APART, &root().join("assets/scenarios/probe.toml"), &o(set));
        let err = match loaded {
            Err(e) => e.to_string(),
            Ok(sc) => {
                let tmp = temp_dir("fleet_bad_vehicle");
                let job = Job {
                    scenario: &sc,
                    source: "test",
                    overrides: &[],
                    dir: &tmp.join("r"),
                    record: false,
                };
                let e = run_fleet_job(&session(), &job).expect_err(set).to_string();
                assert!(!tmp.join("r").exists(), "{set}: the folder was touched");
                e
            }
        };
        assert!(err.contains(key), "{set}: {err}");
    }
}

#[test]
fn a_crippled_vehicle_strikes_its_neighbour_and_both_record_it() {
    let tmp = temp_dir("fleet_collision");
    let (sc, _) = load("vehicle_collision", &[]).unwrap();
    let done = fly(&sc, &tmp.join("c"));
    let (cripple, neighbour) = (&done.reports[0], &done.reports[1]);
    // One contact each, at the same instant, each naming the other.
    assert_eq!(cripple.contacts.len(), 1, "{:?}", cripple.contacts);
    assert_eq!(neighbour.contacts.len(), 1, "{:?}", neighbour.contacts);
    let (a, b) = (&cripple.contacts[0], &neighbour.contacts[0]);
    assert_eq!((a.other.as_str(), b.other.as_str()), ("neighbour", "cripple"));
    assert_eq!(a.time_s, b.time_s);
    assert!(a.time_s > 3.0, "contact before the fault: {} s", a.time_s);
    // Each is judged by its own speed: the striker crashed, the hovering neighbour did not.
    let limit = sc.world.crash.max_impact_speed_m_s;
    assert!(a.impact_speed_m_s > limit && b.impact_speed_m_s < 0.1);
    assert_eq!(cripple.status, Status::Crashed);
    assert_eq!(neighbour.status, Status::Completed);
    // The neighbour was knocked out of its place and flew back.
    let y = neighbour.recording.column("y").unwrap();
    let y0 = y[0];
    let knocked = y.iter().map(|v| (v - y0).abs()).fold(0.0, f64::max);
    assert!(knocked > 0.3, "neighbour moved {knocked} m");
    // Back within a tenth of the knock 6 s later (PID's integral settles the rest slowly:
    // 0.035 m of the 0.7 m measured).
    let off = (y.last().unwrap() - y0).abs();
    assert!(
        off < 0.1 * knocked,
        "neighbour ended {off} m off after a {knocked} m knock"
    );
    // The crashed vehicle's motors were cut: it does not fly on (its log ends at the crash).
    assert!(cripple.simulated_s < a.time_s + 0.01);
}

/// A cf2x hovering coaxially one rotor diameter (2 x 0.0231348 m) below another. The paper's
/// fault-tolerant controller holds the lower one there: its observer takes the wake's push as
/// an actuator fault (PID, without it, sags 0.6 m at once and climbs back over tens of seconds).
const STACKED: &str = r#"
name = "stacked"
duration = 8.0
airframe = "../../urdf/cf2x.urdf"
[plant]
kind = "rigid"
[plant.rigid]
start_at_hover_speed = true
[world.downwash]
enabled = true
[controller]
kind = "proposed"
[[vehicles]]
name = "upper"
initial = { position_m = [0.0, 0.0, 1.0462696] }
reference.initial = { position_m = [0.0, 0.0, 1.0462696], yaw_rad = 0.0 }
[[vehicles]]
name = "lower"
initial = { position_m = [0.0, 0.0, 1.0] }
reference.initial = { position_m = [0.0, 0.0, 1.0], yaw_rad = 0.0 }
"#;

/// The mean of `column` over the last `span_s` of a recording.
fn tail_mean(r: &quadsim::log::Recording, column: &str, span_s: f64) -> f64 {
    let (t, v) = (r.column("t").unwrap(), r.column(column).unwrap());
    let t_end = *t.last().unwrap();
    let tail: Vec<f64> = t
        .iter()
        .zip(&v)
        .filter(|(t, _)| **t > t_end - span_s)
        .map(|(_, v)| *v)
        .collect();
    tail.iter().sum::<f64>() / tail.len() as f64
}

#[test]
fn with_downwash_a_vehicle_one_rotor_diameter_below_another_needs_the_models_extra_thrust() {
    let tmp = temp_dir("fleet_downwash");
    let on = fly(&from_text(STACKED, &[]), &tmp.join("on"));
    let off = fly(&from_text(STACKED, &["world.downwash.enabled=false"]), &tmp.join("off"));
    let alone = {
        // The lower vehicle by itself.
        let sc = from_text(STACKED, &["world.downwash.enabled=false"]);
        let view = sc.vehicle_views().unwrap().remove(1);
        crate::common::simulate(&view, None)
    };
    assert!(
        on.reports
            .iter()
            .chain(&off.reports)
            .all(|r| r.status == Status::Completed)
    );
    let lower = &on.reports[1].recording;
    // It does hover one rotor diameter below the upper one (to 5 mm) while it is measured.
    let gap_m = tail_mean(&on.reports[0].recording, "z", 3.0) - tail_mean(lower, "z", 3.0);
    assert!((gap_m - 0.0462696).abs() < 0.005, "gap {gap_m} m");
    let extra_n = tail_mean(lower, "U1", 3.0) - tail_mean(&alone.recording, "U1", 3.0);
    let model_n = -tail_mean(lower, "dw_fz", 3.0);
    let weight_n = 0.027 * 9.81;
    eprintln!("extra thrust {extra_n} N, model {model_n} N, weight {weight_n} N");
    // The model's force here is a sizeable fraction of the weight (docs/downwash.md's table).
    assert!(
        model_n > 0.2 * weight_n && model_n < weight_n,
        "downwash {model_n} N on a {weight_n} N vehicle"
    );
    assert!(
        (extra_n - model_n).abs() < 0.05 * model_n,
        "the lower vehicle needs {extra_n} N more thrust; the model pushes it down with {model_n} N"
    );
    // The upper vehicle feels nothing: the wake goes down.
    assert_eq!(tail_mean(&on.reports[0].recording, "dw_fz", 8.0), 0.0);
    // Off: none, the lower vehicle flies exactly as alone.
    let off_u1 = off.reports[1].recording.column("U1").unwrap();
    assert_eq!(off_u1, alone.recording.column("U1").unwrap());
    assert!(off.reports[1].recording.column("dw_fz").is_none());
}

#[test]
fn compare_flies_the_fleet_once_per_controller_and_ranks_by_vehicles_completed_then_rmse() {
    let tmp = temp_dir("fleet_compare");
    let set: Vec<Override> = vec!["duration=16".parse().unwrap()];
    let controllers: Vec<quadsim::compare::ControllerSpec> = ["pid", "geometric"]
        .iter()
        .map(|c| quadsim::compare::ControllerSpec::parse(c).unwrap())
        .collect();
    let opts = quadsim::compare::CompareOptions {
        scenario: "formation_figure_eight",
        overrides: &set,
        controllers: &controllers,
        out: &tmp,
        band_m: None,
    };
    let c = quadsim::compare::fleet::compare_fleet(&session(), &opts).expect("compares");
    assert_eq!(c.entries.len(), 2);
    for e in &c.entries {
        // Each controller flew every vehicle (none names its own); `right` loses its rotor.
        assert_eq!(e.vehicles.len(), 4);
        assert!(e.vehicles.iter().all(|v| v.controller == e.controller));
        assert_eq!(e.completed, 3, "{}", e.controller);
        assert_eq!(e.vehicles[2].status, Status::Crashed);
        let mean = e
            .vehicles
            .iter()
            .filter(|v| v.status == Status::Completed)
            .map(|v| v.rmse_position_m)
            .sum::<f64>()
            / 3.0;
        assert!((e.mean_rmse_position_m - mean).abs() < 1e-12);
        assert!(e.dir.join("vehicles/right/log.csv").is_file());
    }
    assert!(c.entries[0].mean_rmse_position_m <= c.entries[1].mean_rmse_position_m);
    assert_eq!((c.entries[0].rank, c.entries[1].rank), (1, 2));
    let md = std::fs::read_to_string(tmp.join("compare.md")).unwrap();
    assert!(md.contains("| 1 | ") && md.contains("right"));
    // Nothing to compare when every vehicle names its own controller.
    let tmp2 = temp_dir("fleet_compare_pinned");
    let text = FAR_APART.replace(
        "[[vehicles]]\nname = \"a\"",
        "[[vehicles]]\nname = \"a\"\ncontroller = { kind = \"pid\" }",
    );
    let file = tmp2.join("pinned.toml");
    std::fs::write(
        &file,
        text.replace("../../urdf/", &format!("{}/urdf/", root().display())),
    )
    .unwrap();
    let opts = quadsim::compare::CompareOptions {
        scenario: file.to_str().unwrap(),
        overrides: &[],
        controllers: &controllers,
        out: &tmp2.join("out"),
        band_m: None,
    };
    let e = quadsim::compare::fleet::compare_fleet(&session(), &opts)
        .unwrap_err()
        .to_string();
    assert!(e.contains("vehicles") && e.contains("own controller"), "{e}");
}

#[test]
fn every_project_airframe_hovers_in_one_world_without_a_top_level_airframe() {
    let tmp = temp_dir("fleet_airframes");
    let airframes = ["aqb_quad", "cf2x", "hex", "paper_quad", "racer", "x_quad"];
    let mut text = "name = \"airframes\"\nduration = 6.0\n[plant]\nkind = \"rigid\"\n[plant.rigid]\n\
                    start_at_hover_speed = true\n[controller]\nkind = \"pid\"\n"
        .to_string();
    for (i, a) in airframes.iter().enumerate() {
        let x = 3.0 * i as f64;
        text.push_str(&format!(
            "[[vehicles]]\nname = \"{a}\"\nairframe = \"../../urdf/{a}.urdf\"\ninitial = {{ position_m = [{x}, 0.0, 1.5] }}\n\
             reference.initial = {{ position_m = [{x}, 0.0, 1.5], yaw_rad = 0.0 }}\n"
        ));
    }
    let done = fly(&from_text(&text, &[]), &tmp.join("f"));
    for (r, a) in done.reports.iter().zip(airframes) {
        // Started at hover speed at the reference: each holds it (its own gains, its own
        // airframe) to a millimetre.
        assert_eq!(r.status, Status::Completed, "{a}: {:?}", r.reason);
        let e = &r.metrics.rmse;
        assert!(e.x.hypot(e.y).hypot(e.z) < 1e-3, "{a}: {e:?}");
    }
    // A vehicle with no airframe of its own and none at the top level is named.
    let bare = text.replacen("airframe = \"../../urdf/aqb_quad.urdf\"\n", "", 1);
    let err = quadsim::scenario::load_str(&bare, &root().join("assets/scenarios/probe.toml"), &[])
        .unwrap_err()
        .to_string();
    assert!(err.contains("airframe") && err.contains("aqb_quad"), "{err}");
}
