//! Tests of the sensor models. Statistical tolerances are stated next to each check.

use super::*;

const DT: f64 = 0.0025; // 400 Hz

fn truth_at(k: u64) -> Truth {
    let t = k as f64 * DT;
    Truth {
        position_m: [t, -2.0 * t, 10.0 + 0.5 * t],
        velocity_m_s: [1.0, -2.0, 0.5],
        euler_rad: [0.1 * t.sin(), -0.2 * t.cos(), 3.0],
        body_rate_rad_s: [0.1 * t.cos(), 0.2 * t.sin(), -0.0],
        specific_force_m_s2: [0.0, -0.0, -9.81],
    }
}

/// Control instants as the runner computes them: an integer count over the rate.
fn time(k: u64) -> f64 {
    k as f64 / 400.0
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// Appends `a[i] - b[i]` to `err[i]`.
fn push_diff(err: &mut [Vec<f64>; 3], a: [f64; 3], b: [f64; 3]) {
    for ((e, a), b) in err.iter_mut().zip(a).zip(b) {
        e.push(a - b);
    }
}

fn bits(r: &Reading) -> Vec<u64> {
    [r.position_m, r.velocity_m_s, r.euler_rad, r.gyro_rad_s, r.accel_m_s2]
        .iter()
        .flatten()
        .map(|x| x.to_bits())
        .collect()
}

fn truth_bits(t: &Truth) -> Vec<u64> {
    [
        t.position_m,
        t.velocity_m_s,
        t.euler_rad,
        t.body_rate_rad_s,
        t.specific_force_m_s2,
    ]
    .iter()
    .flatten()
    .map(|x| x.to_bits())
    .collect()
}

#[test]
fn perfect_config_returns_truth_bit_for_bit_and_has_no_rng() {
    let mut s = Sensors::new(&SensorsConfig::default(), 42, DT);
    // No random stream exists at all: nothing can be drawn.
    assert!(s.gyro.noise_rng.is_none() && s.gyro.walk_rng.is_none());
    assert!(s.accel.noise_rng.is_none() && s.accel.walk_rng.is_none());
    assert!(s.attitude.rng.is_none() && s.position.rng.is_none() && s.velocity.rng.is_none());
    for k in 0..2000 {
        let mut truth = truth_at(k);
        truth.euler_rad[0] = f64::MIN_POSITIVE / 3.0; // subnormal
        let r = s.read(time(k), &truth);
        assert_eq!(bits(&r), truth_bits(&truth), "step {k}");
    }
    assert_eq!(s.biases(), ([0.0; 3], [0.0; 3]));
}

#[test]
fn gyro_noise_density_gives_n_over_sqrt_dt() {
    // N = 0.01 rad/s/sqrt(Hz) at dt = 0.0025 s: sigma = 0.01 / 0.05 = 0.2 rad/s.
    let mut cfg = SensorsConfig::default();
    cfg.gyro.noise_density = 0.01;
    let mut s = Sensors::new(&cfg, 7, DT);
    let n = 40_000u64;
    let mut err: [Vec<f64>; 3] = Default::default();
    for k in 0..n {
        let truth = truth_at(k);
        let r = s.read(time(k), &truth);
        push_diff(&mut err, r.gyro_rad_s, truth.body_rate_rad_s);
        // The other channels are untouched.
        assert_eq!(r.position_m, truth.position_m);
        assert_eq!(r.accel_m_s2, truth.specific_force_m_s2);
    }
    for (i, e) in err.iter().enumerate() {
        let (mean, std) = mean_std(e);
        eprintln!("gyro axis {i}: mean {mean:.3e}, std {std:.5} (expected 0.2)");
        // The relative standard error of a std estimate from n normal samples is
        // ~1/sqrt(2n) = 0.35 % at n = 40,000, so 3 % is a > 8 sigma margin that still catches
        // any wrong scaling (e.g. N sqrt(dt), N / dt, or a missing sqrt: off by >= 10x).
        assert!((std / 0.2 - 1.0).abs() < 0.03, "axis {i}: std {std}");
        // The mean's standard error is 0.2 / 200 = 1e-3: 5e-3 is 5 sigma.
        assert!(mean.abs() < 5e-3, "axis {i}: mean {mean}");
    }
}

#[test]
fn constant_bias_appears_as_the_mean() {
    let bias = [0.1, -0.2, 0.05];
    let mut cfg = SensorsConfig::default();
    cfg.accel.noise_density = 0.01; // 0.2 m/s^2 per sample
    cfg.accel.bias = bias;
    let mut s = Sensors::new(&cfg, 3, DT);
    let n = 40_000u64;
    let mut err: [Vec<f64>; 3] = Default::default();
    for k in 0..n {
        let truth = truth_at(k);
        let r = s.read(time(k), &truth);
        push_diff(&mut err, r.accel_m_s2, truth.specific_force_m_s2);
        assert_eq!(s.biases().1, bias, "a constant bias does not move");
    }
    for (i, (e, b)) in err.iter().zip(bias).enumerate() {
        let (mean, std) = mean_std(e);
        eprintln!("accel axis {i}: mean {mean:.5} (bias {b}), std {std:.5}");
        // Standard error of the mean 0.2 / sqrt(40,000) = 1e-3: 5e-3 is 5 sigma, and well
        // below the smallest bias (0.05).
        assert!((mean - b).abs() < 5e-3, "axis {i}: mean {mean}");
    }

    // Without noise the bias is added exactly.
    let mut cfg = SensorsConfig::default();
    cfg.gyro.bias = bias;
    let mut s = Sensors::new(&cfg, 3, DT);
    let r = s.read(0.0, &Truth::default());
    assert_eq!(r.gyro_rad_s, bias);
}

#[test]
fn bias_random_walk_variance_grows_as_k2_t() {
    // K = 1e-3 rad/s^2/sqrt(Hz): after t seconds Var(b - b0) = K^2 t (1e-4 rad^2/s^2 at 100 s).
    let k_walk = 1e-3;
    let b0 = [0.5, -0.5, 0.0];
    let mut cfg = SensorsConfig::default();
    cfg.gyro.bias_random_walk = k_walk;
    cfg.gyro.bias = b0;
    let seeds = 400;
    let (mut d25, mut d100) = (Vec::new(), Vec::new());
    for seed in 0..seeds {
        let mut s = Sensors::new(&cfg, seed, DT);
        let truth = Truth::default();
        let mut last = Reading::default();
        // Reading k has walked k steps: t = k dt. Reading 40,000 is at t = 100 s.
        for k in 0..=40_000u64 {
            last = s.read(time(k), &truth);
            if k == 10_000 {
                d25.extend(s.biases().0.iter().zip(b0).map(|(b, b0)| b - b0));
            }
        }
        let (gyro_bias, accel_bias) = s.biases();
        assert_eq!(last.gyro_rad_s, gyro_bias, "the reading carries the logged bias");
        assert_eq!(accel_bias, [0.0; 3]);
        d100.extend(gyro_bias.iter().zip(b0).map(|(b, b0)| b - b0));
    }
    // 1200 independent paths (400 seeds x 3 axes). The relative standard error of a variance
    // estimate is sqrt(2 / n) = 4.1 %, so 15 % is ~3.7 sigma; a wrong scaling of the step
    // (K dt, K / sqrt(dt), or a missing sqrt) is off by orders of magnitude, and a walk
    // stepping once per sample at another rate (e.g. 2x) by 100 %.
    for (t, d) in [(25.0, &d25), (100.0, &d100)] {
        let n = d.len() as f64;
        let var = d.iter().map(|x| x * x).sum::<f64>() / n; // the mean is known to be 0
        let expected = k_walk * k_walk * t;
        eprintln!(
            "bias walk at t = {t} s: var {var:.4e}, expected K^2 t = {expected:.4e} (ratio {:.3})",
            var / expected
        );
        assert!((var / expected - 1.0).abs() < 0.15, "t = {t}: var {var}");
    }
}

#[test]
fn position_at_10_hz_holds_between_samples_with_the_configured_std() {
    let std = [1.0, 2.0, 0.5];
    let cfg = SensorsConfig {
        position: NoiseConfig {
            std,
            rate_hz: Some(10.0),
        },
        ..SensorsConfig::default()
    };
    // Two ways of computing t: the runner's k / rate, and accumulating t += dt (which drifts
    // below the grid point at 5030 of the 10,000 sample instants, by up to 1e-8 s at 1000 s;
    // the 1e-3 dt tolerance absorbs that).
    for accumulated in [false, true] {
        let mut s = Sensors::new(&cfg, 11, DT);
        let steps = 400_000u64; // 1000 s: 10,000 samples
        let mut prev: Option<[f64; 3]> = None;
        let mut changes = 0u64;
        let mut err: [Vec<f64>; 3] = Default::default();
        let mut t_acc = 0.0;
        for k in 0..steps {
            let t = if accumulated { t_acc } else { time(k) };
            t_acc += DT;
            let truth = truth_at(k);
            let r = s.read(t, &truth);
            let changed = prev != Some(r.position_m);
            // A new sample exactly at every 40th step (0.1 s at 400 Hz), held in between.
            assert_eq!(changed, k % 40 == 0, "accumulated {accumulated}, step {k}");
            if changed {
                changes += 1;
                push_diff(&mut err, r.position_m, truth.position_m);
            }
            prev = Some(r.position_m);
            assert_eq!(r.velocity_m_s, truth.velocity_m_s);
        }
        assert_eq!(changes, steps / 40);
        for i in 0..3 {
            let (mean, sd) = mean_std(&err[i]);
            if !accumulated {
                eprintln!(
                    "position axis {i}: {} samples, std {sd:.4} (expected {}), mean {mean:.4}",
                    err[i].len(),
                    std[i]
                );
            }
            // 10,000 samples: relative std error 1/sqrt(20,000) = 0.71 %, 3 % is > 4 sigma.
            assert!((sd / std[i] - 1.0).abs() < 0.03, "axis {i}: std {sd}");
            // Mean standard error std / 100: 5 sigma.
            assert!(mean.abs() < 0.05 * std[i], "axis {i}: mean {mean}");
        }
    }
}

#[test]
fn hold_without_noise_and_odd_rates() {
    // Zero noise with a rate: a pure zero-order hold of the truth on the grid j / 3 s.
    let mut cfg = SensorsConfig::default();
    cfg.velocity.rate_hz = Some(3.0);
    let mut s = Sensors::new(&cfg, 0, DT);
    assert!(s.velocity.rng.is_none());
    let mut sample_steps = Vec::new();
    let mut prev = None;
    for k in 0..1201u64 {
        let truth = Truth {
            velocity_m_s: [k as f64, 0.0, 0.0],
            ..Truth::default()
        };
        let r = s.read(time(k), &truth);
        if prev != Some(r.velocity_m_s[0]) {
            sample_steps.push(k);
            assert_eq!(r.velocity_m_s, truth.velocity_m_s);
        }
        prev = Some(r.velocity_m_s[0]);
    }
    // First steps at or after j / 3 s: ceil(400 j / 3) = 0, 134, 267, 400, 534, ...
    assert_eq!(sample_steps, [0, 134, 267, 400, 534, 667, 800, 934, 1067, 1200]);

    // A rate above the control rate samples at every step.
    let mut cfg = SensorsConfig::default();
    cfg.attitude.rate_hz = Some(1000.0);
    let mut s = Sensors::new(&cfg, 0, DT);
    for k in 0..100u64 {
        let truth = truth_at(k);
        assert_eq!(s.read(time(k), &truth).euler_rad, truth.euler_rad);
    }
}

#[test]
fn deterministic_per_seed_and_streams_independent() {
    let mut cfg = SensorsConfig::default();
    cfg.gyro.noise_density = 0.01;
    cfg.gyro.bias_random_walk = 1e-3;
    cfg.accel.noise_density = 0.02;
    cfg.attitude.std = [0.01; 3];
    cfg.position = NoiseConfig {
        std: [0.5; 3],
        rate_hz: Some(10.0),
    };
    cfg.velocity.std = [0.1; 3];
    let run = |cfg: &SensorsConfig, seed: u64| -> Vec<Reading> {
        let mut s = Sensors::new(cfg, seed, DT);
        (0..500).map(|k| s.read(time(k), &truth_at(k))).collect()
    };
    let a = run(&cfg, 5);
    assert_eq!(a, run(&cfg, 5), "same seed, same readings");
    let b = run(&cfg, 6);
    assert!(
        a.iter()
            .zip(&b)
            .all(|(x, y)| x.gyro_rad_s != y.gyro_rad_s && x.euler_rad != y.euler_rad),
        "another seed, other noise"
    );

    // Disabling everything but the gyro leaves the gyro's noise unchanged, and the other
    // channels at the truth.
    let only_gyro = SensorsConfig {
        gyro: cfg.gyro.clone(),
        ..SensorsConfig::default()
    };
    let g = run(&only_gyro, 5);
    for (k, (x, y)) in a.iter().zip(&g).enumerate() {
        assert_eq!(x.gyro_rad_s, y.gyro_rad_s, "step {k}");
        assert_eq!(y.position_m, truth_at(k as u64).position_m);
    }
    // Turning the gyro's bias walk off does not change its white noise either.
    let mut no_walk = only_gyro.clone();
    no_walk.gyro.bias_random_walk = 0.0;
    let mut s1 = Sensors::new(&only_gyro, 5, DT);
    let mut s2 = Sensors::new(&no_walk, 5, DT);
    for k in 0..500 {
        let t = truth_at(k);
        let (r1, r2) = (s1.read(time(k), &t), s2.read(time(k), &t));
        let b = s1.biases().0;
        // r1 = truth + bias + noise, r2 = truth + noise: the same noise.
        for ((g1, g2), b) in r1.gyro_rad_s.iter().zip(r2.gyro_rad_s).zip(b) {
            assert!((g1 - b - g2).abs() < 1e-12, "step {k}");
        }
    }
    // Same settings on every channel: five different noise sequences (no shared stream).
    let imu = ImuConfig {
        noise_density: 0.05, // sigma = 1 at dt = 0.0025
        ..ImuConfig::default()
    };
    let white = NoiseConfig {
        std: [1.0; 3],
        rate_hz: None,
    };
    let same = SensorsConfig {
        gyro: imu.clone(),
        accel: imu,
        attitude: white.clone(),
        position: white.clone(),
        velocity: white,
        camera: Vec::new(),
    };
    let r = Sensors::new(&same, 5, DT).read(0.0, &Truth::default());
    let noises = [r.gyro_rad_s, r.accel_m_s2, r.euler_rad, r.position_m, r.velocity_m_s];
    for (i, a) in noises.iter().enumerate() {
        for b in &noises[i + 1..] {
            assert!(a.iter().zip(b).all(|(x, y)| x != y), "{noises:?}");
        }
    }
    // The stream seeds are distinct across streams and seeds.
    let mut seen = std::collections::HashSet::new();
    for seed in 0..100 {
        for id in 1..=7 {
            assert!(seen.insert(stream_seed(seed, id)));
        }
    }
}

#[test]
fn validation_names_the_key() {
    assert_eq!(validate(&SensorsConfig::default()), Ok(()));
    let key = |cfg: SensorsConfig| validate(&cfg).unwrap_err().key;

    let mut c = SensorsConfig::default();
    c.gyro.noise_density = -0.01;
    assert_eq!(key(c), "sensors.gyro.noise_density");
    let mut c = SensorsConfig::default();
    c.accel.bias_random_walk = -1.0;
    assert_eq!(key(c), "sensors.accel.bias_random_walk");
    let mut c = SensorsConfig::default();
    c.accel.noise_density = f64::NAN;
    assert_eq!(key(c), "sensors.accel.noise_density");
    let mut c = SensorsConfig::default();
    c.gyro.bias = [0.0, f64::INFINITY, 0.0];
    assert_eq!(key(c), "sensors.gyro.bias[1]");
    let mut c = SensorsConfig::default();
    c.position.std = [0.1, -0.1, 0.1];
    let e = validate(&c).unwrap_err();
    assert_eq!(e.key, "sensors.position.std[1]");
    assert!(e.reason.contains("negative"), "{e}");
    let mut c = SensorsConfig::default();
    c.attitude.std[2] = -1e-9;
    assert_eq!(key(c), "sensors.attitude.std[2]");
    for bad in [0.0, -10.0, f64::NAN, f64::INFINITY, 1e20] {
        let mut c = SensorsConfig::default();
        c.velocity.rate_hz = Some(bad);
        assert_eq!(key(c), "sensors.velocity.rate_hz", "rate {bad}");
    }
    let mut c = SensorsConfig::default();
    c.position.rate_hz = Some(10.0);
    c.gyro.bias = [-0.1; 3]; // negative biases are fine
    assert_eq!(validate(&c), Ok(()));
    // A sample rate above the reading rate would only spin the sampling loop (1e20 Hz hung it).
    assert_eq!(validate_at(&c, 400.0), Ok(()));
    c.position.rate_hz = Some(401.0);
    let e = validate_at(&c, 400.0).unwrap_err();
    assert_eq!(e.key, "sensors.position.rate_hz");
    assert!(e.reason.contains("at most 400 Hz"), "{e}");
}

#[test]
fn toml_section_parses_with_defaults_and_rejects_unknown_keys() {
    let cfg: SensorsConfig =
        toml::from_str("[gyro]\nnoise_density = 0.01\n[position]\nstd = [0.5, 0.5, 1.0]\nrate_hz = 10.0\n").unwrap();
    assert_eq!(cfg.gyro.noise_density, 0.01);
    assert_eq!(cfg.gyro.bias, [0.0; 3]);
    assert_eq!(cfg.position.rate_hz, Some(10.0));
    assert_eq!(cfg.velocity, NoiseConfig::default());
    assert!(toml::from_str::<SensorsConfig>("[gyro]\nnoise = 0.01\n").is_err());
    assert!(toml::from_str::<SensorsConfig>("[magnetometer]\n").is_err());
    assert_eq!(toml::from_str::<SensorsConfig>("").unwrap(), SensorsConfig::default());
}

#[test]
fn cameras_default_to_none_and_are_not_written_when_there_are_none() {
    let text = toml::to_string(&SensorsConfig::default()).unwrap();
    assert!(!text.contains("camera"), "{text}");
    let cfg: SensorsConfig =
        toml::from_str("[[camera]]\nname = \"f\"\nwidth = 64\nheight = 48\nfov_deg = 60.0\nrate_hz = 10.0\n").unwrap();
    let c = &cfg.camera[0];
    assert_eq!((c.near_m, c.far_m, c.video), (0.05, 100.0, true));
    assert_eq!((c.xyz_m, c.rpy_deg), ([0.0; 3], [0.0; 3]));
    assert_eq!(c.outputs, camera::CameraOutput::ALL);
    assert!(validate_at(&cfg, 400.0).is_ok());
    assert_eq!(validate_at(&cfg, 5.0).unwrap_err().key, "sensors.camera[0].rate_hz");
    let mut many = cfg.clone();
    for i in 1..=camera::MAX_CAMERAS {
        let mut c = cfg.camera[0].clone();
        c.name = format!("f{i}");
        many.camera.push(c);
    }
    assert_eq!(validate_at(&many, 400.0).unwrap_err().key, "sensors.camera");
    let mut bad = cfg;
    bad.camera[0].video = true;
    bad.camera[0].outputs = vec![camera::CameraOutput::Depth];
    assert_eq!(validate_at(&bad, 400.0).unwrap_err().key, "sensors.camera[0].video");
}
