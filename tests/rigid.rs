//! The rigid-body plant: physical claims with tolerances.

use quadsim::runner::{RunReport, Status};

use crate::common::{FixedSpeeds, run_with, scenario, simulate, temp_dir};

fn urdf(name: &str) -> String {
    format!("{}/urdf/{name}.urdf", env!("CARGO_MANIFEST_DIR"))
}

/// Mean and max |deviation| of a column over `t >= t0`.
fn settled(r: &RunReport, col: &str, t0: f64) -> Vec<f64> {
    let t = r.recording.column("t").unwrap();
    let c = r.recording.column(col).unwrap();
    t.iter().zip(c).filter(|(t, _)| **t >= t0).map(|(_, v)| v).collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn steady_hover_thrust_equals_weight() {
    let sc = scenario("hover", &[]);
    let r = simulate(&sc, None);
    assert_eq!(r.status, Status::Completed, "{:?}", r.reason);
    let weight = 1.0 * 9.81; // x_quad.urdf: 1 kg
    let u1 = settled(&r, "U1", 8.0);
    assert!(
        (mean(&u1) - weight).abs() < 0.005 * weight,
        "hover thrust {} vs {weight}",
        mean(&u1)
    );
    let z = settled(&r, "z", 8.0);
    assert!(z.iter().all(|z| (z - 1.0).abs() < 0.01), "z not held at 1 m");
}

#[test]
fn rotors_off_fall_as_g_t_squared_over_two() {
    let sc = scenario(
        "hover",
        &[
            "plant.rigid.ground=false",
            "plant.rigid.drag_coefficient=0.0",
            "initial.position_m=[0.0, 0.0, 10.0]",
            "duration=1.0",
        ],
    );
    let r = run_with(&sc, &mut FixedSpeeds(vec![0.0; 4]));
    let (t, z) = (r.recording.column("t").unwrap(), r.recording.column("z").unwrap());
    let dt = 1.0 / 800.0; // the physics step at the default 800 Hz
    for (t, z) in t.iter().zip(&z) {
        let expect = 10.0 - 0.5 * 9.81 * t * t;
        // rapier's symplectic Euler departs from the exact parabola by at most g dt t / 2.
        let tol = 0.5 * 9.81 * dt * t + 1e-9;
        assert!(
            (z - expect).abs() <= tol,
            "t = {t}: z = {z}, expected {expect} +- {tol}"
        );
    }
    let last = *z.last().unwrap();
    assert!(10.0 - last > 4.8, "fell only {} m in 1 s", 10.0 - last);
}

#[test]
fn every_airframe_hovers_under_the_pid_defaults() {
    for path in crate::common::airframes() {
        let name = path.display();
        let set = format!("airframe={name}");
        let sc = scenario("hover", &[&set]);
        let r = simulate(&sc, None);
        assert_eq!(r.status, Status::Completed, "{name}: {:?}", r.reason);
        let z = settled(&r, "z", 8.0);
        let worst = z.iter().fold(0.0f64, |a, z| a.max((z - 1.0).abs()));
        assert!(worst < 0.02, "{name}: |z - 1| up to {worst} m after 8 s");
        for angle in ["roll", "pitch"] {
            let a = settled(&r, angle, 8.0).iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(a < 0.02, "{name}: {angle} {a} rad");
        }
    }
}

#[test]
fn rigid_and_paper_plants_agree_for_small_angle_manoeuvres() {
    // The same PID and the paper's steps on both plants (paper airframe, no ground, no
    // disturbance). They differ by the motor lag (tau = 0.02 s: about v tau = 1 cm at the
    // 0.5 m/s of these steps), by body drag and by body rates vs Euler rates (second order in
    // the angles, below 5 degrees here): 3 cm and 1 degree bound the difference.
    let common = [
        "controller.kind=pid",
        "disturbance.angular_accel_rad_s2=[0.0, 0.0, 0.0]",
        "duration=40.0",
    ];
    let paper = simulate(&scenario("paper_fault_free", &common), None);
    let mut rigid_set = common.to_vec();
    let airframe = format!("airframe={}", urdf("paper_quad"));
    // Both start with the hover thrust applied (the paper plant's U1(0) = m g).
    rigid_set.extend([
        "plant.kind=rigid",
        &airframe,
        "plant.rigid.ground=false",
        "plant.rigid.start_at_hover_speed=true",
    ]);
    let rigid = simulate(&scenario("paper_fault_free", &rigid_set), None);
    assert_eq!(rigid.status, Status::Completed, "{:?}", rigid.reason);
    for (col, tol) in [
        ("x", 0.03),
        ("y", 0.03),
        ("z", 0.03),
        ("roll", 0.0175),
        ("pitch", 0.0175),
        ("yaw", 0.0175),
    ] {
        let (a, b) = (
            paper.recording.column(col).unwrap(),
            rigid.recording.column(col).unwrap(),
        );
        assert_eq!(a.len(), b.len());
        let worst = a.iter().zip(&b).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(worst < tol, "{col}: plants differ by {worst}");
        let moved = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            col.len() > 1 || moved > 0.9,
            "{col} did not move: the comparison would be empty"
        );
    }
}

#[test]
fn rigid_runs_are_deterministic() {
    let dir = temp_dir("rigid-determinism");
    let sc = scenario("step_response", &["duration=30.0"]);
    let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
    simulate(&sc, Some(&a));
    simulate(&sc, Some(&b));
    assert!(std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap());
}

#[test]
fn every_tick_logging_writes_one_row_per_physics_tick() {
    let dir = temp_dir("every-tick");
    let sc = scenario("hover", &["duration=2.0", "log.every_tick=true"]);
    let csv = dir.join("log.csv");
    simulate(&sc, Some(&csv));
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;
    assert_eq!(rows, 1600); // 2 s at the 800 Hz physics rate
    let sc = scenario("hover", &["duration=2.0"]);
    simulate(&sc, Some(&csv));
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count() - 1, 800);
}

#[test]
fn repro_on_the_rigid_plant_keeps_the_papers_winners() {
    let dir = temp_dir("repro-rigid");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args([
            "repro",
            "--plant",
            "rigid",
            "--scenario",
            "actuator_sensor_fault",
            "--no-plots",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("rmse.json")).unwrap()).unwrap();
    let run = |c: &str| &v["rigid_plant"]["actuator_sensor_fault"][c];
    for c in ["proposed", "baseline"] {
        assert_eq!(run(c)["status"], "completed", "{c}");
    }
    // Measured: 57x to 190x. Yaw is not claimed on this plant (the baseline wins there).
    for axis in ["roll", "pitch", "x", "y"] {
        let (p, b) = (
            run("proposed")["rmse"][axis].as_f64().unwrap(),
            run("baseline")["rmse"][axis].as_f64().unwrap(),
        );
        assert!(b > 3.0 * p, "rigid {axis}: baseline {b} vs proposed {p}");
    }
    let tables = std::fs::read_to_string(dir.join("tables.md")).unwrap();
    assert!(tables.contains("rigid proposed"), "{tables}");
}

#[test]
fn a_drop_onto_the_ground_is_logged_with_its_impact_speed() {
    // x_quad.urdf: collision box centred 0.01 m above the base link, 0.06 m tall, so its
    // bottom sits 0.02 m below the base link. Dropped with the base link at 1.25 m, it falls
    // h = 1.23 m: impact at sqrt(2 g h) = 4.913 m/s (no drag here).
    let sc = scenario(
        "hover",
        &[
            "plant.rigid.drag_coefficient=0.0",
            "initial.position_m=[0.0, 0.0, 1.25]",
            "duration=2.0",
        ],
    );
    let r = run_with(&sc, &mut FixedSpeeds(vec![0.0; 4]));
    let first = r.contacts.first().expect("a contact with the ground");
    assert_eq!(first.other, "ground");
    let (h, g) = (1.23f64, 9.81f64);
    let expect_v = (2.0 * g * h).sqrt();
    let expect_t = (2.0 * h / g).sqrt();
    // Contacts are seen at tick resolution: 1 ms, i.e. g dt = 0.01 m/s, plus rapier's contact
    // prediction distance; 2 % covers both.
    assert!(
        (first.impact_speed_m_s - expect_v).abs() < 0.02 * expect_v,
        "{first:?} vs {expect_v} m/s"
    );
    assert!(
        (first.time_s - expect_t).abs() < 0.02 * expect_t,
        "{first:?} vs {expect_t} s"
    );
    // It comes to rest on the ground, not through it.
    let z = settled(&r, "z", 1.8);
    assert!(z.iter().all(|z| (z - 0.02).abs() < 0.005), "rest height {:?}", z.last());
}

#[test]
fn a_vehicle_flying_into_a_thin_wall_at_10_m_s_stops_at_it() {
    // x_quad (collision box half length 0.25 m) at 10 m/s towards a 5 mm wall whose face is at
    // x = 2.9975 m: thinner than the 10 mm it flies per 1 ms tick, so only continuous collision
    // detection stops it. Hover thrust balances gravity, no drag: the impact is at 10 m/s when
    // the base link reaches x = 2.7475 m, at t = 0.27475 s.
    let sc = scenario(
        "hover",
        &[
            "plant.rigid.ground=false",
            "plant.rigid.drag_coefficient=0.0",
            "plant.rigid.start_at_hover_speed=true",
            "initial.position_m=[0.0, 0.0, 1.0]",
            "initial.velocity_m_s=[10.0, 0.0, 0.0]",
            "duration=1.0",
            "world.obstacles=[{ name = \"wall\", shape = { kind = \"box\", size_m = [0.005, 4.0, 4.0] }, position_m = [3.0, 0.0, 1.0] }]",
        ],
    );
    let w = (9.81 / 4.0 / 8.5e-6f64).sqrt();
    let r = run_with(&sc, &mut FixedSpeeds(vec![w; 4]));
    let hit = r.contacts.first().expect("the wall is hit");
    assert_eq!(hit.other, "wall");
    assert!((hit.impact_speed_m_s - 10.0).abs() < 0.05, "{hit:?}");
    assert!((hit.time_s - 0.27475).abs() < 0.002, "{hit:?}");
    // 10 m/s is above the 3 m/s crash limit: the run ends as a crash that names the wall.
    assert_eq!(r.status, Status::Crashed);
    assert!(r.reason.as_deref().unwrap_or("").contains("wall"), "{:?}", r.reason);
    let x = r.recording.column("x").unwrap();
    let reached = x.iter().fold(f64::MIN, |a, v| a.max(*v));
    assert!(reached < 2.7475 + 0.01, "went through the wall: x = {reached}");
}
