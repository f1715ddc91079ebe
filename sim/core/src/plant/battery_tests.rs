//! The battery against its own equations (`docs/battery.md`): the hover endurance to the
//! cut-off and the fall after it, the thrust lost with cells, a disabled battery that changes
//! nothing, and the errors of bad keys.

use std::path::{Path, PathBuf};

use quadsim_controllers::Command;
use quadsim_controllers::registry::Registry;

use super::PlantInput;
use super::force_model::{AirState, ForceModel};
use crate::airframe::{self, Airframe};
use crate::log::Recording;
use crate::runner::{self, RunOptions, Simulation};
use crate::scenario::{self, BatteryConfig, RigidPlantConfig, Scenario};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn x_quad() -> Airframe {
    airframe::load(&root().join("urdf/x_quad.urdf")).expect("x_quad loads")
}

/// Loads `text` as a scenario file in the crate's folder (so `../../urdf` resolves).
fn load(text: &str) -> Result<Scenario, crate::ScenarioError> {
    scenario::load_str(text, &Path::new(env!("CARGO_MANIFEST_DIR")).join("battery.toml"), &[])
}

/// The pack's open-circuit voltage at state of charge `s`, V.
fn ocv(b: &BatteryConfig, live_cells: f64, s: f64) -> f64 {
    live_cells * (b.cell_empty_v + s * (b.cell_full_v - b.cell_empty_v))
}

/// Flies `sc` with its controller, recording every control step; returns the recording.
fn fly(sc: &Scenario) -> Recording {
    let registry = Registry::default();
    let built = runner::build_plant(sc).expect("plant");
    let mut c = runner::build_controller_for(sc, &built.info, &registry).expect("controller");
    let mut sim = Simulation::new(sc, built, c.telemetry_names()).expect("simulation");
    let mut rec = Recording::new(sim.columns().to_vec());
    let mut telemetry = vec![0.0; sim.telemetry_len()];
    while let Some(input) = sim.observe() {
        let cmd = c.update(&input).expect("controller update");
        c.write_telemetry(&mut telemetry);
        sim.apply(cmd, c.attitude_reference(), &telemetry, &mut [&mut rec])
            .expect("apply");
    }
    sim.finish(&mut [&mut rec]).expect("finish");
    rec
}

/// (a) Hovering until the cut-off takes the energy between full and the cut-off state of
/// charge over the electrical hover power, within 10 %; then the thrust is gone and the vehicle
/// falls.
#[test]
fn a_hover_lasts_the_energy_to_the_cut_off_over_the_hover_power_then_falls() {
    let af = x_quad();
    let g = 9.81;
    let battery = "[plant.rigid.battery]\nenabled = true\ncells = 4\ncapacity_mah = 100.0\n\
                   internal_resistance_ohm = 0.02\ncutoff_cell_v = 3.5\n";
    let head = "seed = 1\nairframe = \"../../urdf/x_quad.urdf\"\n[plant]\nkind = \"fast\"\n\
                [plant.rigid]\nstart_at_hover_speed = true\n[plant.rigid.aero]\nbody_drag = \"none\"\n\
                [initial]\nposition_m = [0.0, 0.0, 50.0]\n\
                [reference]\ninitial = { position_m = [0.0, 0.0, 50.0], yaw_rad = 0.0 }\n\
                [controller]\nkind = \"pid\"\n";
    let probe = load(&format!("duration = 1.0\n{head}{battery}")).expect("loads");
    let b = &probe.plant.rigid.battery;
    // The hover: four rotors at w_h carry the weight; their shaft power over the efficiency.
    let kf: f64 = af.rotors.iter().map(|r| r.thrust_coeff_n_s2).sum();
    let w_h = (af.mass_kg * g / kf).sqrt();
    let shaft_w: f64 = af.rotors.iter().map(|r| r.torque_coeff_nm_s2 * w_h.powi(3)).sum();
    let p_e = shaft_w / b.efficiency;
    // The cut: V = n v_cut at the hover power: I = P_e / V, E(s_cut) = V + I R.
    let n = f64::from(b.cells);
    let v_cut = n * b.cutoff_cell_v;
    let e_cut = v_cut + p_e / v_cut * b.internal_resistance_ohm;
    let s_cut = ((e_cut / n - b.cell_empty_v) / (b.cell_full_v - b.cell_empty_v)).max(0.0);
    let capacity_c = b.capacity_mah * 3.6;
    // C * integral of E(s) ds from s_cut to 1, closed form for the linear E.
    let (ve, dv) = (b.cell_empty_v, b.cell_full_v - b.cell_empty_v);
    let energy_j = capacity_c * n * (ve * (1.0 - s_cut) + dv * (1.0 - s_cut * s_cut) / 2.0);
    let t_estimate = energy_j / p_e;
    // The same hover integrated with the sag's I^2 R loss: t = C * integral ds / I(s).
    let cells = super::battery::Battery::new(b).expect("enabled");
    let steps = 100_000;
    let ds = (1.0 - s_cut) / steps as f64;
    let t_with_losses: f64 = (0..steps)
        .map(|k| ds * capacity_c / cells.current_a(ocv(b, n, s_cut + (k as f64 + 0.5) * ds), p_e))
        .sum();
    let duration = (1.3 * t_estimate + 3.0).round();
    let sc = load(&format!("duration = {duration:.1}\n{head}{battery}")).expect("loads");
    let rec = fly(&sc);
    let t = rec.column("t").expect("t");
    let i = rec.column("battery_i").expect("a battery current column");
    let soc = rec.column("battery_soc").expect("soc");
    let z = rec.column("z").expect("z");
    let vz = rec.column("vz").expect("vz");
    let cut = i.iter().position(|&a| a == 0.0).expect("the battery was cut");
    let t_cut = t[cut];
    eprintln!(
        "hover: w_h = {w_h:.1} rad/s, P_e = {p_e:.2} W, s_cut = {s_cut:.4}; cut at {t_cut:.3} s (soc {:.4}), \
         estimate {t_estimate:.3} s ({:+.2} %), with the I^2 R loss {t_with_losses:.3} s ({:+.2} %)",
        soc[cut],
        100.0 * (t_cut / t_estimate - 1.0),
        100.0 * (t_cut / t_with_losses - 1.0)
    );
    assert!(
        (t_cut / t_estimate - 1.0).abs() < 0.10,
        "cut at {t_cut} s, estimate {t_estimate} s"
    );
    // Integrated with the I^2 R loss the model has, the estimate is within the hover's small
    // extra power for the attitude and height corrections.
    assert!(
        (t_cut / t_with_losses - 1.0).abs() < 0.01,
        "cut at {t_cut} s, {t_with_losses} s with the loss"
    );
    // The current drawn until then was the hover's: the controller held the height.
    assert!((z[cut - 1] - 50.0).abs() < 0.05, "z = {} m at the cut", z[cut - 1]);
    assert!(
        (soc[cut] - s_cut).abs() < 0.02,
        "soc {} at the cut, s_cut {s_cut}",
        soc[cut]
    );
    // After it: no current ever again, and a free fall (no body drag here) once the rotors have
    // spun down (their spin-down lag is 0.03 s: after 1 s the thrust is e^-66 of the hover's).
    assert!(i[cut..].iter().all(|&a| a == 0.0));
    let later = cut
        + t[cut..]
            .iter()
            .position(|&x| x >= t_cut + 2.0)
            .expect("2 s after the cut");
    let w1 = rec.column("w1").expect("w1");
    assert!(w1[later] < 1e-6 * w_h, "rotor 1 at {} rad/s", w1[later]);
    let fall_m = z[cut] - z[later];
    let dt = t[later] - t[cut];
    // At most free fall, at least free fall after a full 0.1 s at hover thrust.
    assert!(
        fall_m <= 0.5 * g * dt * dt + 1e-9 && fall_m >= 0.5 * g * (dt - 0.1).powi(2),
        "fell {fall_m} m in {dt} s"
    );
    assert!(vz[later] < -g * (dt - 0.1), "vz = {} m/s", vz[later]);
}

/// The pack's terminal voltage, V, when every rotor runs at its voltage-limited maximum speed
/// with `lost` cells lost: the fixed point of `V = E - R I(E, P(V))`.
fn full_thrust_voltage(af: &Airframe, b: &BatteryConfig, lost: f64) -> (f64, f64) {
    let n = f64::from(b.cells);
    let e = ocv(b, n - lost, b.initial_soc);
    let cells = super::battery::Battery::new(b).expect("enabled");
    let mut v = e;
    let mut i = 0.0;
    for _ in 0..200 {
        let scale = v / (n * b.nominal_cell_v);
        let p: f64 = af
            .rotors
            .iter()
            .map(|r| r.torque_coeff_nm_s2 * (r.max_speed_rad_s * scale).powi(3))
            .sum();
        i = cells.current_a(e, p / b.efficiency);
        v = e - i * b.internal_resistance_ohm;
    }
    (v, i)
}

/// (b) Losing k of n cells at full thrust leaves (V'/V)^2 of the thrust, with V and V' the
/// terminal voltages predicted with the sag I R (not the open-circuit ratio (n - k) / n).
#[test]
fn a_cell_loss_at_full_thrust_scales_the_thrust_by_the_square_of_the_terminal_voltage() {
    let af = x_quad();
    for (cells, lost) in [(6u32, 1u32), (6, 2), (4, 1)] {
        let b = BatteryConfig {
            enabled: true,
            cells,
            capacity_mah: 1e6,
            internal_resistance_ohm: 0.05,
            cutoff_cell_v: 2.0,
            ..Default::default()
        };
        let cfg = RigidPlantConfig {
            battery: b.clone(),
            ..Default::default()
        };
        let mut model = ForceModel::new(&af, &cfg, 9.81).expect("model");
        let full = Command::RotorSpeeds(af.rotors.iter().map(|r| r.max_speed_rad_s).collect());
        model.command(&full);
        let dt = 1.0 / 800.0;
        let thrust_at = |model: &mut ForceModel, lost: u32| {
            let input = PlantInput {
                command: &full,
                actuator_fault: [0.0; 4],
                disturbance_rad_s2: [0.0; 3],
                wind_m_s: [0.0; 3],
                rotors: &[],
                push: Default::default(),
                battery_cells_lost: lost,
            };
            let mut f = 0.0;
            // 1 s: 33 motor time constants, the voltage's fixed point long reached.
            for _ in 0..800 {
                f = model.body_wrench(&input, &AirState::default(), dt).force_n[2];
            }
            (f, model.battery().expect("a battery"))
        };
        let (t1, b1) = thrust_at(&mut model, 0);
        let (t2, b2) = thrust_at(&mut model, lost);
        let (v1, i1) = full_thrust_voltage(&af, &b, 0.0);
        let (v2, i2) = full_thrust_voltage(&af, &b, f64::from(lost));
        // The charge drawn over the 2 s lowers E by n dv I t / C: the tolerance on V.
        let n = f64::from(cells);
        let drift_v = n * (b.cell_full_v - b.cell_empty_v) * i1 * 2.0 / (b.capacity_mah * 3.6);
        assert!((b1.voltage_v - v1).abs() <= drift_v, "V {} vs {v1}", b1.voltage_v);
        assert!((b2.voltage_v - v2).abs() <= drift_v, "V' {} vs {v2}", b2.voltage_v);
        // T = sum kf (w_max V / n v_nom)^2.
        let kf: f64 = af
            .rotors
            .iter()
            .map(|r| r.thrust_coeff_n_s2 * r.max_speed_rad_s.powi(2))
            .sum();
        let t1_pred = kf * (v1 / (n * b.nominal_cell_v)).powi(2);
        assert!(
            (t1 / t1_pred - 1.0).abs() <= 2.0 * drift_v / v1 + 1e-9,
            "T {t1} vs {t1_pred}"
        );
        let ratio = t2 / t1;
        let predicted = (v2 / v1).powi(2);
        let tol = 4.0 * drift_v / v2 + 1e-9;
        let naive = ((n - f64::from(lost)) / n).powi(2);
        // The sag makes the naive ratio wrong by about 2 (I1 R / E1 - I2 R / E2).
        let e1 = ocv(&b, n, 1.0);
        let e2 = ocv(&b, n - f64::from(lost), 1.0);
        let sag = 2.0 * (i1 * b.internal_resistance_ohm / e1 - i2 * b.internal_resistance_ohm / e2);
        eprintln!(
            "{lost} of {cells} cells: V {v1:.4} -> {v2:.4} V (I {i1:.2} -> {i2:.2} A), T {t1:.4} -> {t2:.4} N, \
             ratio {ratio:.6}, (V'/V)^2 {predicted:.6}, ((n-k)/n)^2 {naive:.6}"
        );
        assert!((ratio - predicted).abs() <= tol, "ratio {ratio} vs {predicted}");
        assert!(
            ((ratio / naive - 1.0) - sag).abs() < 0.2 * sag.abs(),
            "sag term {sag} vs {}",
            ratio / naive - 1.0
        );
        assert!(!b2.cut, "{lost} of {cells} cells is above the cut-off");
    }
}

/// (c) `enabled = false` written out logs the run byte for byte as without the table, with no
/// battery column; and a disabled battery's other keys change nothing either.
#[test]
fn a_disabled_battery_changes_nothing() {
    let base = "duration = 2.0\nseed = 7\nairframe = \"../../urdf/x_quad.urdf\"\n[plant]\nkind = \"rigid\"\n\
                [plant.rigid]\nstart_at_hover_speed = true\n[initial]\nposition_m = [0.0, 0.0, 1.0]\n\
                [reference]\ninitial = { position_m = [0.0, 0.0, 1.0], yaw_rad = 0.0 }\n\
                steps = [{ axis = \"x\", time_s = 0.5, value = 1.0 }]\n[controller]\nkind = \"geometric\"\n\
                [[faults.rotor]]\nrotor = 2\nstart_s = 1.0\neffect = { kind = \"loss_of_effectiveness\", fraction = 0.2 }\n";
    let dir = std::env::temp_dir().join(format!("quadsim-battery-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut logs = Vec::new();
    for (k, extra) in [
        "",
        "[plant.rigid.battery]\nenabled = false\n",
        "[plant.rigid.battery]\nenabled = false\ncells = 3\ncapacity_mah = 1.0\n",
    ]
    .iter()
    .enumerate()
    {
        let sc = load(&format!("{base}{extra}")).expect("loads");
        let csv = dir.join(format!("log{k}.csv"));
        let built = runner::build_plant(&sc).expect("plant");
        let mut c = runner::build_controller_for(&sc, &built.info, &Registry::default()).expect("controller");
        let report = runner::run_on(
            &sc,
            built,
            c.as_mut(),
            RunOptions {
                csv: Some(&csv),
                ..Default::default()
            },
            &mut [],
        )
        .expect("runs");
        assert_eq!(report.status, runner::Status::Completed, "{:?}", report.reason);
        assert!(!report.recording.columns().iter().any(|c| c.starts_with("battery")));
        logs.push(std::fs::read(&csv).expect("log written"));
    }
    std::fs::remove_dir_all(&dir).ok();
    assert!(logs[0].len() > 1000);
    assert!(logs[1] == logs[0] && logs[2] == logs[0], "the logs differ");
}

/// (d) Bad keys are errors that name them.
#[test]
fn bad_battery_keys_are_named() {
    let rigid = "duration = 1.0\nairframe = \"../../urdf/x_quad.urdf\"\n[plant]\nkind = \"fast\"\n";
    let cases = [
        (
            format!("{rigid}[plant.rigid.battery]\nenabled = true\ncapacity_mah = nan\n"),
            "plant.rigid.battery.capacity_mah",
        ),
        (
            format!("{rigid}[plant.rigid.battery]\ncapacity_mah = nan\n"),
            "plant.rigid.battery.capacity_mah",
        ),
        (
            format!(
                "{rigid}[plant.rigid.battery]\nenabled = true\ncells = 4\n[[faults.battery]]\nstart_s = 1.0\ncells_lost = 4\n"
            ),
            "faults.battery[0].cells_lost",
        ),
        (
            format!(
                "{rigid}[plant.rigid.battery]\nenabled = true\ncells = 4\n[[faults.battery]]\nstart_s = 1.0\ncells_lost = 2\n\
                 [[faults.battery]]\nstart_s = 2.0\ncells_lost = 2\n"
            ),
            "faults.battery[1].cells_lost",
        ),
        (
            format!(
                "{rigid}[plant.rigid.battery]\nenabled = true\n[[faults.battery]]\nstart_s = 1.0\ncells_lost = 0\n"
            ),
            "faults.battery[0].cells_lost",
        ),
        (
            format!("{rigid}[[faults.battery]]\nstart_s = 1.0\ncells_lost = 1\n"),
            "faults.battery[0]",
        ),
        (
            format!(
                "{rigid}[plant.rigid.battery]\nenabled = true\n[[faults.battery]]\nstart_s = 1.0\ncells_lost = 1\nend_s = 2.0\n"
            ),
            "end_s",
        ),
        (
            format!("{rigid}[plant.rigid.battery]\nenabled = true\ncapacity = 100.0\n"),
            "capacity",
        ),
        (
            format!("{rigid}[plant.rigid.battery]\nenabled = true\ncell_empty_v = 4.2\n"),
            "plant.rigid.battery.cell_empty_v",
        ),
        (
            format!("{rigid}[plant.rigid.battery]\nenabled = true\nefficiency = 1.5\n"),
            "plant.rigid.battery.efficiency",
        ),
        (
            "duration = 1.0\n[plant.rigid.battery]\nenabled = true\n".to_string(),
            "plant.rigid.battery",
        ),
        (
            "duration = 1.0\n[[faults.battery]]\nstart_s = 1.0\ncells_lost = 1\n".to_string(),
            "faults.battery",
        ),
    ];
    for (text, key) in cases {
        let e = load(&text).expect_err(&text).to_string();
        assert!(e.contains(key), "{key} not named in: {e}");
    }
    let ok = load(&format!(
        "{rigid}[plant.rigid.battery]\nenabled = true\n[[faults.battery]]\nstart_s = 1.0\ncells_lost = 3\n"
    ));
    assert!(ok.is_ok(), "{ok:?}");
}

/// A battery fault reaches the plant through the schedule, and the telemetry columns follow the
/// plant: the open-circuit voltage steps down by the cells lost after the onset.
#[test]
fn a_scheduled_cell_loss_steps_the_logged_voltage_down() {
    let sc = load(
        "duration = 2.0\nairframe = \"../../urdf/x_quad.urdf\"\n[plant]\nkind = \"fast\"\n\
         [plant.rigid]\nstart_at_hover_speed = true\n[initial]\nposition_m = [0.0, 0.0, 5.0]\n\
         [reference]\ninitial = { position_m = [0.0, 0.0, 5.0], yaw_rad = 0.0 }\n[controller]\nkind = \"pid\"\n\
         [plant.rigid.battery]\nenabled = true\ncells = 6\n[[faults.battery]]\nstart_s = 1.0\ncells_lost = 1\n",
    )
    .expect("loads");
    let built = runner::build_plant(&sc).expect("plant");
    assert!(built.plant.battery().is_some());
    let rec = fly(&sc);
    let t = rec.column("t").expect("t");
    let v = rec.column("battery_v").expect("v");
    let i = rec.column("battery_i").expect("i");
    let soc = rec.column("battery_soc").expect("soc");
    let b = &sc.plant.rigid.battery;
    for k in [t.len() / 4, 3 * t.len() / 4] {
        let live = if t[k] > 1.0 { 5.0 } else { 6.0 };
        // The row at t shows the battery after the tick from t (its state of charge then).
        let e = ocv(b, live, soc[k]);
        assert!(
            (v[k] - (e - i[k] * b.internal_resistance_ohm)).abs() < 1e-3,
            "t {}: V {}",
            t[k],
            v[k]
        );
    }
    // Same airframe, same command: the loss is not seen by the controller's model.
    assert_eq!(runner::build_plant(&sc).expect("plant").info, built.info);
}
