//! Wind and sensor models in closed loop.

use crate::common::{scenario, simulate, temp_dir};

fn window(r: &quadsim::runner::RunReport, col: &str, t0: f64) -> Vec<f64> {
    let t = r.recording.column("t").unwrap();
    let c = r.recording.column(col).unwrap();
    t.iter().zip(c).filter(|(t, _)| **t >= t0).map(|(_, v)| v).collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn std(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn constant_wind_tilts_the_hover_to_the_angle_its_drag_predicts() {
    // x_quad.urdf: 1 kg; collision box 0.5 x 0.5 x 0.06 m centred 0.01 m up, so the drag areas
    // (bounding box about the base link) are A_x = 0.5 * 0.08 = 0.04 m^2, A_z = 0.25 m^2, with
    // Cd = 1, rho = 1.225. A 5 m/s wind along +x; the vehicle holds its position by pitching
    // into the wind (theta < 0). Balance of thrust T along body z and the body-axis drag of the
    // air-relative velocity (-5, 0, 0) m/s:
    //   v_b = (-5 cos th, 0, -5 sin th), F_b = (-k_x |v_bx| v_bx, 0, -k_z |v_bz| v_bz),
    //   T sin th + (cos th F_bx + sin th F_bz) = 0,  T cos th + (-sin th F_bx + cos th F_bz) = m g.
    let sc = scenario(
        "hover",
        &[
            "duration=20.0",
            // An integral in the position loop so that it holds its position against the wind.
            "controller.pid.position.ki_in=[1.0, 1.0]",
            "wind.layers=[{ kind = \"constant\", velocity_m_s = [5.0, 0.0, 0.0] }]",
        ],
    );
    let r = simulate(&sc, None);
    let (m, g, rho) = (1.0, 9.81, 1.225);
    let (kx, kz) = (0.5 * rho * 0.04, 0.5 * rho * 0.25);
    let residual = |th: f64| {
        let (s, c) = th.sin_cos();
        let (vbx, vbz) = (-5.0 * c, -5.0 * s);
        let (fbx, fbz) = (-kx * vbx.abs() * vbx, -kz * vbz.abs() * vbz);
        let (fwx, fwz) = (c * fbx + s * fbz, -s * fbx + c * fbz);
        let thrust = -fwx / s;
        thrust * c + fwz - m * g
    };
    let (mut lo, mut hi) = (-1.0f64, -1e-6f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if residual(lo).signum() == residual(mid).signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let predicted = 0.5 * (lo + hi);
    let pitch = mean(&window(&r, "pitch", 15.0));
    assert!(predicted < -0.005, "predicted tilt {predicted}");
    assert!(
        (pitch - predicted).abs() < 0.02 * predicted.abs(),
        "pitch {pitch} rad vs predicted {predicted} rad"
    );
    // And it holds its position against the wind.
    let x = window(&r, "x", 15.0);
    assert!(x.iter().all(|x| x.abs() < 0.02), "blown away: {:?}", x.last());
    assert_eq!(mean(&window(&r, "wind_x", 15.0)), 5.0);
}

#[test]
fn dryden_turbulence_in_a_run_has_the_configured_intensity() {
    // sigma = (1.0, 0.8, 0.5) m/s, L = (10, 10, 5) m, V = 20 m/s: over 600 s about
    // T V / L = 1200 (2400 for w) independent samples, so the sample sigma scatters by about
    // 1 / sqrt(2 * 1200) = 2 %; 8 % is four of those.
    let sc = scenario(
        "hover",
        &[
            "duration=600.0",
            "seed=7",
            "wind.layers=[{ kind = \"dryden\", intensity_m_s = [1.0, 0.8, 0.5], scale_length_m = [10.0, 10.0, 5.0], airspeed_m_s = 20.0 }]",
        ],
    );
    let r = simulate(&sc, None);
    for (col, sigma) in [("wind_x", 1.0), ("wind_y", 0.8), ("wind_z", 0.5)] {
        let s = std(&window(&r, col, 0.0));
        assert!((s - sigma).abs() < 0.08 * sigma, "{col}: sigma {s} vs {sigma}");
    }
    // The vehicle still hovers in it.
    let z = window(&r, "z", 10.0);
    assert!(z.iter().all(|z| (z - 1.0).abs() < 0.3), "lost altitude in turbulence");
}

#[test]
fn gyro_noise_has_the_configured_standard_deviation_and_is_seeded() {
    // Noise density 0.005 rad/s/sqrt(Hz) read at 400 Hz: sigma = 0.005 / sqrt(0.0025) = 0.1
    // rad/s. 3200 samples per axis: standard error 1.3 %; 5 % tolerance.
    let set = ["duration=10.0", "sensors.gyro.noise_density=0.005"];
    let dir = temp_dir("gyro-noise");
    let r = simulate(&scenario("hover", &set), Some(&dir.join("a.csv")));
    for axis in ["p", "q", "r"] {
        let (meas, truth) = (window(&r, &format!("meas_{axis}"), 2.0), window(&r, axis, 2.0));
        let err: Vec<f64> = meas.iter().zip(&truth).map(|(m, t)| m - t).collect();
        let s = std(&err);
        assert!((s - 0.1).abs() < 0.005, "{axis}: noise sigma {s}");
        assert!(mean(&err).abs() < 0.01, "{axis}: noise mean {}", mean(&err));
    }
    simulate(&scenario("hover", &set), Some(&dir.join("b.csv")));
    let mut other = set.to_vec();
    other.push("seed=1");
    simulate(&scenario("hover", &other), Some(&dir.join("c.csv")));
    let read = |f: &str| std::fs::read(dir.join(f)).unwrap();
    assert!(read("a.csv") == read("b.csv"), "same seed, different logs");
    assert!(read("a.csv") != read("c.csv"), "different seeds, same noise");
}
