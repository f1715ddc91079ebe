//! The fault-tolerant stack on other airframes (issue 8): the paper's fault scenarios in the
//! rigid-body world with faults scaled to the airframe, the observer following the injected
//! faults, and random quad and hexarotor airframes hovering and stepping without NaN.

use std::path::{Path, PathBuf};

use quadsim::repro::{self, ReproOptions, ReproRun};
use quadsim::runner::{RunOptions, Status, run};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::common::{scenario, temp_dir};

fn own(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("urdf/{name}.urdf"))
}

fn paper_quad() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/paper_quad.urdf")
}

/// The rigid runs of `repro --plant rigid --airframe FILE` for the two fault scenarios.
fn rigid_runs(airframe: &Path, out: &str) -> Vec<ReproRun> {
    let res = repro::repro(
        &crate::common::session(),
        &ReproOptions {
            out: temp_dir(out),
            scenarios: vec!["sensor_fault".into(), "actuator_sensor_fault".into()],
            plots: false,
            overrides: Vec::new(),
            rigid: true,
            airframe: Some(airframe.to_path_buf()),
        },
    )
    .unwrap_or_else(|e| panic!("{}: {e}", airframe.display()));
    res.runs.into_iter().filter(|r| r.plant == "rigid").collect()
}

fn find<'a>(runs: &'a [ReproRun], scenario: &str, controller: &str) -> &'a ReproRun {
    runs.iter()
        .find(|r| r.scenario == scenario && r.controller == controller)
        .expect("run present")
}

/// The claim: the proposed controller completes and beats the baseline over
/// [40, 100] s on x, y, roll, pitch, yaw (actuator + sensor faults) and roll, yaw, x, y
/// (sensor faults); a baseline that crashes or errs loses by definition. Then the observer:
/// over the same window the RMSE of each fault estimate stays below a stated fraction of the
/// fault's size (the 0.5 rad/s roll-gyro sine: 5 %; the 0.1 rad/s yaw-gyro step: 10 %, since
/// its onset transient alone gives A sqrt(T / 2W) = 2e-3 rad/s for an estimator time constant
/// T = 50 ms over the W = 60 s window; the pitch-torque fault: 10 % of its
/// scaled size plus the bias I d of the unmodelled disturbance; the thrust fault, 2.5 m/s^2
/// from t = 80 s: 12 %, since it takes about 2 s of the 20 s it acts to converge).
fn check_airframe(airframe: &Path, out: &str) {
    let runs = rigid_runs(airframe, out);
    let name = airframe.display();
    for (scenario, axes) in [
        ("actuator_sensor_fault", &["x", "y", "roll", "pitch", "yaw"][..]),
        ("sensor_fault", &["roll", "yaw", "x", "y"][..]),
    ] {
        let p = find(&runs, scenario, "proposed");
        let b = find(&runs, scenario, "baseline");
        assert_eq!(
            p.report.status,
            Status::Completed,
            "{name} {scenario}: {:?}",
            p.report.reason
        );
        if b.report.status != Status::Completed {
            continue;
        }
        for ax in axes {
            let (rp, rb) = (axis(&p.report.metrics.rmse, ax), axis(&b.report.metrics.rmse, ax));
            assert!(rp < rb, "{name} {scenario} {ax}: proposed {rp} >= baseline {rb}");
        }
    }
    let p = find(&runs, "actuator_sensor_fault", "proposed");
    let fe = &p.report.metrics.fault_estimation_rmse;
    let get = |v: Option<f64>| v.unwrap_or_else(|| panic!("{name}: missing fault estimate"));
    assert!(get(fe.f_s_roll_rate) < 0.05 * 0.5, "{name}: {fe:?}");
    assert!(get(fe.f_s_yaw_rate) < 0.1 * 0.1, "{name}: {fe:?}");
    let pitch_fault = p
        .config
        .faults
        .actuator
        .iter()
        .find(|f| f.channel == quadsim::faults::InputChannel::Pitch)
        .map(|f| match f.signal {
            quadsim::signal::Signal::Step { value } => value,
            _ => panic!("step expected"),
        })
        .expect("pitch fault");
    let bias = p.config.disturbance.angular_accel_rad_s2[1] * p.report_inertia_y();
    assert!(
        get(fe.u_a_pitch) < 0.1 * pitch_fault + bias,
        "{name}: {fe:?}, fault {pitch_fault}"
    );
    assert!(get(fe.u_a_z) < 0.12 * 2.5, "{name}: {fe:?}");
}

fn axis(e: &quadsim::metrics::AxisErrors, name: &str) -> f64 {
    match name {
        "x" => e.x,
        "y" => e.y,
        "z" => e.z,
        "roll" => e.roll,
        "pitch" => e.pitch,
        _ => e.yaw,
    }
}

trait InertiaY {
    fn report_inertia_y(&self) -> f64;
}

impl InertiaY for ReproRun {
    /// I_yy of the run's airframe, kg m^2.
    fn report_inertia_y(&self) -> f64 {
        let path = self.config.airframe.clone().expect("rigid run has an airframe");
        quadsim::airframe::load(&path).expect("airframe").inertia_kg_m2[1][1]
    }
}

#[test]
fn paper_airframe_rigid_repro_proposed_wins() {
    check_airframe(&paper_quad(), "airframes_paper");
}

#[test]
fn cf2x_rigid_repro_proposed_wins() {
    check_airframe(&own("cf2x"), "airframes_cf2x");
}

#[test]
fn racer_rigid_repro_proposed_wins() {
    check_airframe(&own("racer"), "airframes_racer");
}

/// No NaN from any built-in controller on every airframe (own files and the anchors when present) in the flagship's world
/// (obstacles, gusts, turbulence, gyro and rotor faults), with airframe-derived gains; 3 s
/// cover the t = 0.128 s at which the proposed controller used to fail on cf2x.
#[test]
fn no_built_in_controller_fails_on_any_airframe() {
    for path in crate::common::airframes() {
        let af = path.display();
        for c in ["proposed", "baseline", "pid"] {
            let sc = scenario(
                "obstacle_gusts",
                &[
                    &format!("airframe={}", path.display()),
                    &format!("controller.kind={c}"),
                    "duration=3",
                ],
            );
            let info = quadsim::runner::build_plant(&sc).expect("plant").info;
            let mut ctrl = quadsim::runner::build_controller_for(&sc, &info, crate::common::registry())
                .expect("controller builds");
            let r = run(
                &sc,
                ctrl.as_mut(),
                RunOptions {
                    csv: None,
                    record: false,
                    cancel: None,
                },
            )
            .expect("run");
            assert_ne!(r.status, Status::Error, "{af} / {c}: {:?}", r.reason);
        }
    }
}

/// Unit-step response of the position loop `x'' = kp_in ((2.5 / 7) (x_d - x) - x')` at `t_s`
/// after the step (the paper's for kp_in = 7: poles of s^2 + 7 s + 2.5, -0.378 and -6.62 1/s;
/// `for_airframe` lowers kp_in to min(k1) / 3 where the motor lag caps k1).
fn position_loop_step(t_s: f64, kp_in: f64) -> f64 {
    let kp_out = 2.5 / 7.0;
    let d = (kp_in * kp_in - 4.0 * kp_in * kp_out).sqrt();
    let (p1, p2) = ((-kp_in + d) / 2.0, (-kp_in - d) / 2.0);
    1.0 - (p2 * (p1 * t_s).exp() - p1 * (p2 * t_s).exp()) / (p2 - p1)
}

/// A random quad ('+' or 'X') or hexarotor in quadsim's URDF convention.
fn random_urdf(rng: &mut ChaCha8Rng, dir: &Path, i: usize) -> (PathBuf, String, f64) {
    let n = if rng.random_bool(0.5) { 4 } else { 6 };
    let mass: f64 = (rng.random_range(0.02f64.ln()..5.0f64.ln())).exp();
    let arm: f64 = rng.random_range(0.04..0.5);
    let t2w: f64 = rng.random_range(1.5..5.0);
    let ixx = rng.random_range(0.15..0.6) * mass * arm * arm;
    let izz = ixx * rng.random_range(1.3..2.0);
    // Propeller tip speed bounds the rotor speed: w_max r_prop <= about 200 m/s with the
    // propeller radius a fraction of the arm (the paper's airframe: 349 rad/s at L = 0.1 m).
    let w_max: f64 = (rng.random_range(0.15..0.6) * 400.0 / arm).clamp(300.0, 4000.0);
    let kf = t2w * mass * 9.81 / n as f64 / (w_max * w_max);
    let km = kf * rng.random_range(0.005..0.03);
    let tau = rng.random_range(0.01..0.05);
    // Rotor inertia: the paper's 6e-5 kg m^2 is 0.7 % of its Izz; the loader's default 0.5 %.
    let ir = izz * rng.random_range(0.002..0.008);
    let offset = if rng.random_bool(0.5) {
        0.0
    } else {
        std::f64::consts::PI / n as f64
    };
    let mut rotors = String::new();
    for k in 0..n {
        let a = offset + 2.0 * std::f64::consts::PI * k as f64 / n as f64;
        let spin = if k % 2 == 0 { "ccw" } else { "cw" };
        rotors.push_str(&format!(
            "  <quadsim_rotor name=\"r{k}\" xyz=\"{} {} 0\" axis=\"0 0 1\" spin=\"{spin}\" thrust_coeff=\"{kf:e}\" torque_coeff=\"{km:e}\" time_constant=\"{tau}\" min_speed=\"0\" max_speed=\"{w_max}\" inertia=\"{ir:e}\"/>\n",
            arm * a.cos(),
            arm * a.sin()
        ));
    }
    let half = arm * 0.3;
    let text = format!(
        "<?xml version=\"1.0\" ?>\n<robot name=\"random{i}\">\n{rotors}  <link name=\"base_link\">\n    <inertial>\n      <origin rpy=\"0 0 0\" xyz=\"0 0 0\"/>\n      <mass value=\"{mass}\"/>\n      <inertia ixx=\"{ixx:e}\" ixy=\"0\" ixz=\"0\" iyy=\"{ixx:e}\" iyz=\"0\" izz=\"{izz:e}\"/>\n    </inertial>\n    <collision>\n      <geometry><box size=\"{half} {half} {}\"/></geometry>\n    </collision>\n  </link>\n</robot>\n",
        half * 0.3
    );
    let path = dir.join(format!("random{i}.urdf"));
    std::fs::write(&path, text).expect("write urdf");
    let what = format!("{n} rotors, m = {mass:.3} kg, arm = {arm:.3} m, T/W = {t2w:.2}, tau = {tau:.3} s");
    (path, what, tau)
}

/// Property: random quad and hexarotor airframes (mass 0.02 to 5 kg, arm 0.04 to 0.5 m,
/// thrust-to-weight 1.5 to 5) fly the paper's fault-free steps (z 1 m at 5 s, x 1 m at 10 s)
/// with the proposed controller and airframe-derived gains: no NaN, the run completes, z holds
/// 1 m within 5 cm from 3 s after its step, and x follows the step response of the paper's
/// position loop (38) itself, within 3 cm plus what the inner loops' lag explains.
#[test]
fn random_airframes_hover_and_track_a_step() {
    let dir = temp_dir("random_airframes");
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut failures = Vec::new();
    let cases = 24;
    for i in 0..cases {
        let (path, what, tau) = random_urdf(&mut rng, &dir, i);
        if let Err(e) = fly_random(&path, &what, tau, &dir, i) {
            failures.push(e);
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {cases} failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

/// One case of [`random_airframes_hover_and_track_a_step`]; the error says what failed.
fn fly_random(path: &Path, what: &str, tau: f64, dir: &Path, i: usize) -> Result<(), String> {
    // The inner loops delay x behind the position loop's model by about
    // 1/k1 + tau_motor + the 0.05 s reference-derivative filter (k1 = min(25, 0.5 / tau));
    // the model's speed stays below 0.3 m/s.
    let k1 = 25.0f64.min(0.5 / tau);
    let kp_in = 7.0f64.min(k1 / 3.0);
    let lag_s = 1.0 / k1 + tau + 0.05;
    let x_tol = 0.03 + 0.3 * lag_s;
    let mut set: Vec<String> = repro::RIGID_OVERRIDES.iter().map(|s| s.to_string()).collect();
    set.push(format!("airframe={}", path.display()));
    set.push("duration=18".into());
    let set: Vec<&str> = set.iter().map(|s| s.as_str()).collect();
    let sc = scenario("paper_fault_free", &set);
    let info = quadsim::runner::build_plant(&sc)
        .map_err(|e| format!("{what}: {e}"))?
        .info;
    let mut ctrl = quadsim::runner::build_controller_for(&sc, &info, crate::common::registry())
        .map_err(|e| format!("{what}: {e}"))?;
    let csv = dir.join(format!("random{i}.csv"));
    let r = run(
        &sc,
        ctrl.as_mut(),
        RunOptions {
            csv: Some(&csv),
            record: true,
            cancel: None,
        },
    )
    .map_err(|e| format!("{what}: {e}"))?;
    if r.status != Status::Completed {
        return Err(format!("{what}: {:?} (log {})", r.reason, csv.display()));
    }
    let t = r.recording.column("t").expect("t");
    let x = r.recording.column("x").expect("x");
    let z = r.recording.column("z").expect("z");
    for k in 0..t.len() {
        if !(x[k].is_finite() && z[k].is_finite()) {
            return Err(format!("{what}: NaN at t = {}", t[k]));
        }
        if t[k] >= 8.0 && (z[k] - 1.0).abs() >= 0.05 {
            return Err(format!("{what}: z {} at t = {}", z[k], t[k]));
        }
        if t[k] >= 10.0 {
            let model = position_loop_step(t[k] - 10.0, kp_in);
            if (x[k] - model).abs() >= x_tol {
                return Err(format!(
                    "{what}: x {} vs {model} (tolerance {x_tol}) at t = {}",
                    x[k], t[k]
                ));
            }
        }
    }
    Ok(())
}

/// The main job shows recovery: after the roll-torque fault of `obstacle_gusts` (the last
/// onset, at 21 s) the proposed controller flies on and its position error is back within the
/// band (0.1 m above its pre-fault level) within 5 s, as `metrics.md` reports, while the
/// baseline crashes.
#[test]
fn flagship_fault_is_recovered_by_the_proposed_controller_only() {
    let out = temp_dir("flagship_recovery");
    let res = quadsim::flagship::fly_both(&crate::common::session(), &out, &[]).expect("flagship");
    let get = |c: &str| {
        let f = res.flights.iter().find(|f| f.report.controller == c).expect("flight");
        quadsim::flagship::recovery(&f.scenario, &f.report).expect("faults")
    };
    let (p, b) = (get("proposed"), get("baseline"));
    assert_eq!(p.outcome, "completed", "{p:?}");
    let last = p.last().expect("a fault");
    assert!((last.onset_s - 21.0).abs() < 1e-9, "{p:?}");
    assert!(last.recovery_s.expect("recovered") < 5.0, "{p:?}");
    assert!(b.outcome.starts_with("crashed"), "{b:?}");
    assert_eq!(b.last().and_then(|f| f.recovery_s), None, "{b:?}");
    assert!(res.table.contains("Fault recovery"), "{}", res.table);
}
