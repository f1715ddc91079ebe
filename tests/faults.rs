//! Rotor and sensor faults in the rigid-body world.

use quadsim::runner::Status;

use crate::common::{scenario, simulate};

fn urdf(name: &str) -> String {
    format!("{}/urdf/{name}.urdf", env!("CARGO_MANIFEST_DIR"))
}

fn window(r: &quadsim::runner::RunReport, col: &str, t0: f64, t1: f64) -> Vec<f64> {
    let t = r.recording.column("t").unwrap();
    let c = r.recording.column(col).unwrap();
    t.iter()
        .zip(c)
        .filter(|(t, _)| **t >= t0 && **t <= t1)
        .map(|(_, v)| v)
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn a_failed_rotor_spins_the_vehicle_against_its_reaction_torque() {
    // x_quad rotor 1 spins counter-clockwise (seen from above): its drag reaction on the body
    // is -z. When it fails, the three others leave a net +z torque: the vehicle yaws
    // counter-clockwise (positive yaw rate), whatever the controller does.
    let sc = scenario(
        "hover",
        &[
            "initial.position_m=[0.0, 0.0, 1.0]",
            "plant.rigid.start_at_hover_speed=true",
            "duration=3.0",
            "faults.rotor=[{ rotor = 1, start_s = 2.0, effect = { kind = \"failure\" } }]",
        ],
    );
    let r = simulate(&sc, None);
    let before = window(&r, "r", 1.5, 2.0);
    assert!(
        before.iter().all(|v| v.abs() < 1e-3),
        "yaw rate before the failure: {:?}",
        before.last()
    );
    let after = window(&r, "r", 2.2, 2.4);
    assert!(!after.is_empty(), "run ended early: {:?}", r.reason);
    assert!(after.iter().all(|v| *v > 0.0), "yaw rate after the failure: {after:?}");
    let health = window(&r, "health_w1", 2.1, 3.0);
    assert!(health.iter().all(|h| *h == 0.0));
    let w1 = window(&r, "w1", 2.5, 3.0);
    assert!(
        w1.iter().all(|w| *w < 10.0),
        "failed rotor still turning: {:?}",
        w1.first()
    );
}

#[test]
fn the_observer_estimates_a_rotor_loss_of_effectiveness_as_the_additive_fault_it_makes() {
    // Paper airframe in hover, proposed controller, no disturbance; rotor 1 (at -x, CCW)
    // loses 20 % of its effectiveness at 20 s. With the rotor speeds it then runs at, that is
    // an additive fault of -0.2 kf w1^2 / m on tau_z, -0.2 kf w1^2 L on U3 (pitch) and
    // +0.2 km w1^2 on U4 (its lost CCW reaction), which the observer must estimate.
    let airframe = format!("airframe={}", urdf("paper_quad"));
    let sc = scenario(
        "paper_fault_free",
        &[
            "plant.kind=rigid",
            &airframe,
            "plant.rigid.ground=false",
            "plant.rigid.start_at_hover_speed=true",
            "reference.steps=[]",
            "disturbance.angular_accel_rad_s2=[0.0, 0.0, 0.0]",
            "duration=40.0",
            "faults.rotor=[{ rotor = 1, start_s = 20.0, effect = { kind = \"loss_of_effectiveness\", fraction = 0.2 } }]",
        ],
    );
    let r = simulate(&sc, None);
    assert_eq!(r.status, Status::Completed, "{:?}", r.reason);
    let (kf, km, l, m) = (2.9842e-5, 3.2320e-7, 0.1, 0.74);
    let w1 = window(&r, "w1", 30.0, 40.0);
    let w1sq = mean(&w1.iter().map(|w| w * w).collect::<Vec<_>>());
    let expect = [
        ("u_a_hat_z", -0.2 * kf * w1sq / m),
        ("u_a_hat_pitch", -0.2 * kf * w1sq * l),
        ("u_a_hat_yaw", 0.2 * km * w1sq),
    ];
    for (col, e) in expect {
        let est = mean(&window(&r, col, 30.0, 40.0));
        // 10 %: the estimate also carries the rotors' gyroscopic and drag terms and the motor lag.
        assert!((est - e).abs() < 0.1 * e.abs(), "{col}: estimate {est} vs {e}");
        let before = mean(&window(&r, col, 15.0, 20.0));
        assert!(before.abs() < 0.05 * e.abs(), "{col} before the fault: {before}");
    }
    // And it keeps the hover.
    let z = window(&r, "z", 30.0, 40.0);
    assert!(z.iter().all(|z| z.abs() < 0.01), "altitude lost");
}

#[test]
fn a_stuck_gyro_and_a_scaled_accelerometer_reach_the_controller_not_the_truth() {
    let sc = scenario(
        "hover",
        &[
            "duration=4.0",
            "faults.sensor=[{ channel = \"gyro_q\", start_s = 3.0, signal = { shape = \"stuck\", value = 0.05 } }, { channel = \"accel_z\", start_s = 3.0, signal = { shape = \"scale\", factor = 0.5 } }]",
        ],
    );
    let r = simulate(&sc, None);
    let meas_q = window(&r, "meas_q", 3.01, 4.0);
    assert!(meas_q.iter().all(|q| *q == 0.05));
    let (true_az, meas_az) = (window(&r, "az", 3.01, 4.0), window(&r, "meas_az", 3.01, 4.0));
    for (t, m) in true_az.iter().zip(&meas_az) {
        assert!((m - 0.5 * t).abs() < 1e-12);
    }
    // Hover: the accelerometer reads about +g along body z.
    assert!(
        (mean(&true_az) - 9.81).abs() < 0.05 * 9.81,
        "specific force {}",
        mean(&true_az)
    );
    let fault_az = window(&r, "fault_az", 3.01, 4.0);
    assert!((mean(&fault_az) + 0.5 * mean(&true_az)).abs() < 1e-9);
}
