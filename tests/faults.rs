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

/// x_quad (the hover scenario's airframe) at 2 m with its rotors at hover speed, no ground,
/// for 0.6 s, with the rotor faults `faults` (a `faults.rotor=[...]` override).
fn free_hover(faults: &str) -> quadsim::scenario::Scenario {
    scenario(
        "hover",
        &[
            "initial.position_m=[0.0, 0.0, 2.0]",
            "plant.rigid.start_at_hover_speed=true",
            "plant.rigid.ground=false",
            "duration=0.6",
            faults,
        ],
    )
}

/// x_quad's constants (urdf/x_quad.urdf): km (N m s^2), Izz (kg m^2).
const X_QUAD_KM: f64 = 1.36e-7;
const X_QUAD_IZZ: f64 = 0.0149;

/// The least-squares slope of `col` over [t0, t1] (units of the column per second).
fn slope(r: &quadsim::runner::RunReport, col: &str, t0: f64, t1: f64) -> f64 {
    let (t, v) = (window(r, "t", t0, t1), window(r, col, t0, t1));
    let (mt, mv) = (mean(&t), mean(&v));
    let num: f64 = t.iter().zip(&v).map(|(t, v)| (t - mt) * (v - mv)).sum();
    let den: f64 = t.iter().map(|t| (t - mt) * (t - mt)).sum();
    num / den
}

/// Rotor speeds held at hover (no controller reaction), then rotor `rotor` of x_quad loses half
/// its effectiveness at 0.5 s: its thrust and its drag reaction halve at once, its speed does
/// not change (no spin-down torque). The yaw acceleration is then exactly the lost reaction,
/// 0.5 km w^2 / Izz, with the sign of the rotor's spin: rotor 1 spins counter-clockwise (its reaction
/// on the body is clockwise), so losing it yaws the vehicle counter-clockwise (r grows), and
/// rotor 2 (clockwise) the other way, at the same rate. A reaction torque of the wrong sign,
/// or a loss that does not reach the drag torque, fails this.
#[test]
fn a_rotor_loss_yaws_the_vehicle_by_exactly_the_reaction_torque_it_removes() {
    let w = crate::common::x_quad_hover_speed();
    let predicted = 0.5 * X_QUAD_KM * w * w / X_QUAD_IZZ;
    for (rotor, sign) in [(1, 1.0), (2, -1.0)] {
        let fault = format!(
            "faults.rotor=[{{ rotor = {rotor}, start_s = 0.5, effect = {{ kind = \"loss_of_effectiveness\", fraction = 0.5 }} }}]"
        );
        let r = crate::common::run_with(&free_hover(&fault), &mut crate::common::FixedSpeeds(vec![w; 4]));
        let before = window(&r, "r", 0.0, 0.5);
        assert!(before.iter().all(|v| v.abs() < 1e-9), "yaw rate before the loss");
        let measured = slope(&r, "r", 0.51, 0.55);
        eprintln!(
            "rotor {rotor}: yaw acceleration {measured:.5} rad/s^2, predicted {:.5}",
            sign * predicted
        );
        // 1 %: the roll and pitch rates the lost thrust starts are still small (gyroscopic and
        // Euler coupling into yaw of order 1e-4 of it in 50 ms).
        assert!(
            (measured - sign * predicted).abs() < 0.01 * predicted,
            "rotor {rotor}: yaw acceleration {measured} rad/s^2, predicted {}",
            sign * predicted
        );
    }
}

/// Commands rotor speeds `before` until `at_s`, then `after` (rad/s).
struct SpeedStep {
    before: f64,
    after: f64,
    at_s: f64,
}

impl quadsim::controllers::Controller for SpeedStep {
    fn name(&self) -> &str {
        "speed_step"
    }
    fn update(
        &mut self,
        input: &quadsim::controllers::ControlInput<'_>,
    ) -> Result<quadsim::controllers::Command, quadsim::controllers::ControllerError> {
        let w = if input.time_s < self.at_s {
            self.before
        } else {
            self.after
        };
        Ok(quadsim::controllers::Command::RotorSpeeds(vec![
            w;
            input
                .airframe
                .rotor_count()
        ]))
    }
}

/// A step of every rotor's command from hover speed to +60 rad/s at 0.3 s, on x_quad (motor
/// time constant 0.03 s), with rotor 1 faulted from 0.1 s.
fn speed_step_with(effect: &str) -> quadsim::runner::RunReport {
    let fault = format!("faults.rotor=[{{ rotor = 1, start_s = 0.1, effect = {effect} }}]");
    let w = crate::common::x_quad_hover_speed();
    crate::common::run_with(
        &free_hover(&fault),
        &mut SpeedStep {
            before: w,
            after: w + 60.0,
            at_s: 0.3,
        },
    )
}

/// A stuck motor holds the speed it had at the onset while the others follow the command; a
/// motor stuck at a given speed goes there.
#[test]
fn a_stuck_rotor_holds_its_speed_while_the_others_follow_the_command() {
    let w = crate::common::x_quad_hover_speed();
    let r = speed_step_with("{ kind = \"stuck\" }");
    assert_eq!(r.status, Status::Completed, "{:?}", r.reason);
    let (w1, w2) = (window(&r, "w1", 0.45, 0.6), window(&r, "w2", 0.45, 0.6));
    assert!(
        w1.iter().all(|v| (v - w).abs() < 1e-6 * w),
        "stuck rotor 1 moved: {:?}",
        w1.last()
    );
    // Five time constants after the step the healthy ones are within 1 % of the new command.
    assert!(
        w2.iter().all(|v| (v - (w + 60.0)).abs() < 0.6),
        "rotor 2 did not follow: {:?}",
        w2.first()
    );
    let r = speed_step_with("{ kind = \"stuck\", speed_rad_s = 300.0 }");
    let w1 = window(&r, "w1", 0.45, 0.6);
    assert!(
        w1.iter().all(|v| (v - 300.0).abs() < 1e-6 * 300.0),
        "rotor 1 not at 300 rad/s: {:?}",
        w1.last()
    );
}

/// A motor whose time constant becomes 0.15 s (five times x_quad's 0.03 s) answers the step
/// with that lag: 1 - 1/e of the step after 0.15 s, where a healthy one is at 1 - e^-5.
#[test]
fn a_slowed_motor_answers_a_step_with_its_new_time_constant() {
    let w = crate::common::x_quad_hover_speed();
    let r = speed_step_with("{ kind = \"time_constant\", time_constant_s = 0.15 }");
    assert_eq!(r.status, Status::Completed, "{:?}", r.reason);
    let at = |col: &str, t: f64| window(&r, col, t - 1e-9, t + 1e-9)[0];
    let (w1, w2) = (at("w1", 0.45) - w, at("w2", 0.45) - w);
    let (e1, e2) = (60.0 * (1.0 - (-1.0f64).exp()), 60.0 * (1.0 - (-5.0f64).exp()));
    eprintln!("0.15 s after the step: rotor 1 +{w1:.3} rad/s (predicted {e1:.3}), rotor 2 +{w2:.3} ({e2:.3})");
    // 3 %: the lag is integrated at the physics rate (800 Hz), the command held per control step.
    assert!((w1 - e1).abs() < 0.03 * e1, "slowed rotor: +{w1} rad/s, predicted {e1}");
    assert!(
        (w2 - e2).abs() < 0.03 * e2,
        "healthy rotor: +{w2} rad/s, predicted {e2}"
    );
}
