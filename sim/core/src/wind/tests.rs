use super::*;

fn constant(v: [f64; 3], start_s: f64, end_s: Option<f64>) -> WindLayer {
    WindLayer::Constant {
        velocity_m_s: v,
        start_s,
        end_s,
    }
}

fn dryden(sigma: [f64; 3], scale: [f64; 3], v: f64) -> WindLayer {
    WindLayer::Dryden {
        intensity_m_s: Some(sigma),
        scale_length_m: Some(scale),
        wind_at_6m_m_s: 0.0,
        altitude_m: 0.0,
        airspeed_m_s: v,
        start_s: 0.0,
        end_s: None,
    }
}

/// The fields of a `dryden` layer, for struct-update syntax in the tests.
#[derive(Clone)]
struct Dry {
    intensity_m_s: Option<[f64; 3]>,
    scale_length_m: Option<[f64; 3]>,
    wind_at_6m_m_s: f64,
    altitude_m: f64,
    airspeed_m_s: f64,
    start_s: f64,
    end_s: Option<f64>,
}

impl Dry {
    /// The layer of `dryden([1, 1, 1], [10, 10, 10], 5)`.
    fn base() -> Self {
        Self {
            intensity_m_s: Some([1.0; 3]),
            scale_length_m: Some([10.0; 3]),
            wind_at_6m_m_s: 0.0,
            altitude_m: 0.0,
            airspeed_m_s: 5.0,
            start_s: 0.0,
            end_s: None,
        }
    }

    fn layer(self) -> WindLayer {
        WindLayer::Dryden {
            intensity_m_s: self.intensity_m_s,
            scale_length_m: self.scale_length_m,
            wind_at_6m_m_s: self.wind_at_6m_m_s,
            altitude_m: self.altitude_m,
            airspeed_m_s: self.airspeed_m_s,
            start_s: self.start_s,
            end_s: self.end_s,
        }
    }
}

fn cfg(layers: Vec<WindLayer>) -> WindConfig {
    WindConfig { layers, seed: None }
}

fn run(cfg: &WindConfig, seed: u64, dt: f64, n: usize) -> Vec<[f64; 3]> {
    let mut w = Wind::new(cfg, seed, dt);
    (0..n).map(|k| w.step(k as f64 * dt)).collect()
}

#[test]
fn gust_peaks_at_mid_duration_and_is_zero_outside() {
    let peak = [1.0, -2.0, 3.5];
    let c = cfg(vec![WindLayer::Gust {
        start_s: 2.0,
        duration_s: 4.0,
        peak_m_s: peak,
    }]);
    let at = |t: f64| Wind::new(&c, 0, 0.01).step(t);
    assert_eq!(at(4.0), peak, "exactly the peak at start + duration/2");
    for t in [0.0, 1.0, 1.999_999, 6.000_001, 7.0, 1e6] {
        assert_eq!(at(t), [0.0; 3], "t = {t}");
    }
    // The ends of the support are zeros of 1 - cos.
    for t in [2.0, 6.0] {
        assert!(at(t).iter().all(|v| v.abs() < 1e-15), "t = {t}: {:?}", at(t));
    }
    // A quarter of the way in: half the peak; and the profile is symmetric about the peak.
    let q = at(3.0);
    for i in 0..3 {
        assert!((q[i] - 0.5 * peak[i]).abs() < 1e-12);
        assert!((at(3.3)[i] - at(4.7)[i]).abs() < 1e-12);
        assert!(at(3.9)[i].abs() < peak[i].abs());
    }
    // Stepped through at a physics tick, the largest sample is the peak (t = 4.0 is on the grid).
    let mut w = Wind::new(&c, 0, 0.0025);
    let max = (0..4000).map(|k| w.step(k as f64 * 0.0025)[2]).fold(f64::MIN, f64::max);
    assert!((max - 3.5).abs() < 1e-12, "max {max}");
}

#[test]
fn constant_layer_windows() {
    let v = [1.0, 2.0, -0.5];
    let c = cfg(vec![constant(v, 1.0, Some(3.0))]);
    let at = |t: f64| Wind::new(&c, 0, 0.01).step(t);
    assert_eq!(at(0.999), [0.0; 3]);
    assert_eq!(at(1.0), v, "active from start_s");
    assert_eq!(at(2.999), v);
    assert_eq!(at(3.0), [0.0; 3], "inactive from end_s");
    assert_eq!(at(10.0), [0.0; 3]);
    // Defaults: from t = 0, forever.
    let c = cfg(vec![constant(v, 0.0, None)]);
    let mut w = Wind::new(&c, 0, 0.01);
    assert_eq!(w.step(0.0), v);
    assert_eq!(w.step(1e7), v);
}

#[test]
fn layers_add_up() {
    let c = cfg(vec![
        constant([3.0, 0.0, 0.0], 0.0, None),
        constant([0.0, 1.0, 0.0], 5.0, Some(8.0)),
        WindLayer::Gust {
            start_s: 6.0,
            duration_s: 2.0,
            peak_m_s: [0.0, 0.0, -2.0],
        },
        WindLayer::Gust {
            start_s: 6.5,
            duration_s: 1.0,
            peak_m_s: [1.0, 1.0, 0.0],
        },
    ]);
    let mut w = Wind::new(&c, 0, 0.5);
    let got: Vec<[f64; 3]> = [0.0, 5.0, 6.0, 6.5, 7.0, 8.0].iter().map(|&t| w.step(t)).collect();
    let want = [
        [3.0, 0.0, 0.0],
        [3.0, 1.0, 0.0],
        [3.0, 1.0, 0.0],
        [3.0, 1.0, -1.0],
        [4.0, 2.0, -2.0],
        [3.0, 0.0, 0.0],
    ];
    for (g, w) in got.iter().zip(want) {
        for i in 0..3 {
            assert!((g[i] - w[i]).abs() < 1e-12, "got {g:?}, want {w:?}");
        }
    }
    // Turbulence adds to the deterministic layers: the sum minus the turbulence alone is the rest.
    let d = dryden([1.0, 1.0, 1.0], [10.0, 10.0, 10.0], 5.0);
    let alone = run(&cfg(vec![d.clone()]), 7, 0.01, 100);
    let with = run(&cfg(vec![d, constant([3.0, -1.0, 0.5], 0.0, None)]), 7, 0.01, 100);
    for (a, b) in alone.iter().zip(&with) {
        for i in 0..3 {
            assert!((b[i] - a[i] - [3.0, -1.0, 0.5][i]).abs() < 1e-12);
        }
    }
}

/// Sample mean and standard deviation per axis, and the autocorrelation at `lag` samples.
fn stats(xs: &[[f64; 3]], lag: usize) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let n = xs.len() as f64;
    let mut mean = [0.0; 3];
    for x in xs {
        for i in 0..3 {
            mean[i] += x[i] / n;
        }
    }
    let mut var = [0.0; 3];
    let mut cov = [0.0; 3];
    for (k, x) in xs.iter().enumerate() {
        for i in 0..3 {
            var[i] += (x[i] - mean[i]).powi(2) / n;
            if k + lag < xs.len() {
                cov[i] += (x[i] - mean[i]) * (xs[k + lag][i] - mean[i]) / (n - lag as f64);
            }
        }
    }
    (mean, var.map(f64::sqrt), [0, 1, 2].map(|i| cov[i] / var[i]))
}

/// 2000 s of turbulence with time constants L/V = 1 s (u, v) and 0.5 s (w).
///
/// Tolerance: the sample variance of a process with autocorrelation rho has a relative standard
/// deviation of about sqrt(2 int rho^2 dtau / T_run); int rho^2 = L/V for the first-order
/// (u) filter and 5/8 L/V for the second-order ones (rho = (1 - tau/2T) e^{-tau/T}), i.e. about
/// T_run V / L = 2000 independent samples for u. The sample sigma then scatters by half that:
/// 1.6 % (u), 1.25 % (v), 0.9 % (w); 5 % is more than 3 of those. A variance error of the
/// discretization (e.g. Euler's, or a missing sqrt(1 - a^2)) or a wrong gain shows up beyond it.
///
/// The autocorrelation at lag T = L/V is e^{-1} = 0.368 for u and e^{-1}/2 = 0.184 for v and w
/// (Dryden: rho_v(tau) = (1 - tau/(2T)) e^{-tau/T}); its estimate scatters by about 0.02.
#[test]
fn dryden_reproduces_sigma_and_correlation_time_at_any_dt() {
    let sigma = [1.5, 1.0, 0.5];
    let c = cfg(vec![dryden(sigma, [20.0, 20.0, 10.0], 20.0)]);
    for dt in [0.001, 0.05, 0.25] {
        let n = (2000.0 / dt) as usize;
        let xs = run(&c, 42, dt, n);
        let (mean, sd, _) = stats(&xs, 1);
        println!("dt = {dt}: mean {mean:?}, sigma {sd:?} (configured {sigma:?})");
        for i in 0..3 {
            assert!(
                (sd[i] / sigma[i] - 1.0).abs() < 0.05,
                "dt = {dt}, axis {i}: sigma {} vs {}",
                sd[i],
                sigma[i]
            );
            // The mean of 2000 s scatters by sigma sqrt(2 T / T_run) ~ 0.03 sigma.
            assert!(mean[i].abs() < 0.15 * sigma[i], "dt = {dt}, axis {i}: mean {}", mean[i]);
        }
        // Autocorrelation at one time constant (1 s for u, v, 0.5 s for w).
        let lag_uv = (1.0 / dt).round() as usize;
        let lag_w = (0.5 / dt).round() as usize;
        let (_, _, r_uv) = stats(&xs, lag_uv);
        let (_, _, r_w) = stats(&xs, lag_w);
        let (ru, rv, rw) = (r_uv[0], r_uv[1], r_w[2]);
        println!("dt = {dt}: rho_u(T) {ru:.3} (0.368), rho_v(T) {rv:.3} (0.184), rho_w(T) {rw:.3} (0.184)");
        let e1 = (-1.0f64).exp();
        assert!((ru - e1).abs() < 0.06, "rho_u {ru}");
        assert!((rv - 0.5 * e1).abs() < 0.06, "rho_v {rv}");
        assert!((rw - 0.5 * e1).abs() < 0.06, "rho_w {rw}");
    }
}

#[test]
fn dryden_is_stationary_from_the_first_sample() {
    // Many independent layers (different seeds) at t = 0: the spread is sigma already.
    let sigma = [2.0, 1.0, 0.5];
    let c = cfg(vec![dryden(sigma, [100.0, 100.0, 50.0], 1.0)]);
    let first: Vec<[f64; 3]> = (0..4000).map(|s| Wind::new(&c, s, 0.01).step(0.0)).collect();
    let (_, sd, _) = stats(&first, 1);
    // 4000 independent samples: the sample sigma scatters by 1.1 %.
    for i in 0..3 {
        assert!(
            (sd[i] / sigma[i] - 1.0).abs() < 0.05,
            "axis {i}: {} vs {}",
            sd[i],
            sigma[i]
        );
    }
}

#[test]
fn low_altitude_defaults_at_10_m_and_w20_10() {
    // By hand: h = 10 m = 32.8084 ft; 0.177 + 0.000823 * 32.8084 = 0.2040013;
    // 0.2040013^0.4 = 0.5294844, 0.2040013^1.2 = 0.1484429.
    // sigma_w = 0.1 * 10 = 1.0 m/s; sigma_u = sigma_v = 1.0 / 0.5294844 = 1.888630 m/s;
    // L_w = h = 10 m; L_u = L_v = 10 / 0.1484429 = 67.36595 m (= 32.8084 ft / 0.1484429 =
    // 221.017 ft).
    let layer = WindLayer::Dryden {
        intensity_m_s: None,
        scale_length_m: None,
        wind_at_6m_m_s: 10.0,
        altitude_m: 10.0,
        airspeed_m_s: 5.0,
        start_s: 0.0,
        end_s: None,
    };
    let p = layer.dryden_parameters().unwrap();
    let close = |a: f64, b: f64, tol: f64| (a - b).abs() < tol;
    assert!(close(p.intensity_m_s[0], 1.888630, 1e-5), "{p:?}");
    assert!(close(p.intensity_m_s[1], 1.888630, 1e-5), "{p:?}");
    assert!(close(p.intensity_m_s[2], 1.0, 1e-12), "{p:?}");
    assert!(close(p.scale_length_m[0], 67.36595, 1e-4), "{p:?}");
    assert!(close(p.scale_length_m[1], 67.36595, 1e-4), "{p:?}");
    assert!(close(p.scale_length_m[2], 10.0, 1e-12), "{p:?}");
    assert_eq!(p.airspeed_m_s, 5.0);
    // Given values take precedence, each on its own.
    let WindLayer::Dryden {
        wind_at_6m_m_s,
        altitude_m,
        airspeed_m_s,
        ..
    } = layer
    else {
        unreachable!()
    };
    let given = WindLayer::Dryden {
        intensity_m_s: Some([0.1, 0.2, 0.3]),
        scale_length_m: None,
        wind_at_6m_m_s,
        altitude_m,
        airspeed_m_s,
        start_s: 0.0,
        end_s: None,
    };
    let q = given.dryden_parameters().unwrap();
    assert_eq!(q.intensity_m_s, [0.1, 0.2, 0.3]);
    assert_eq!(q.scale_length_m, p.scale_length_m);
    // Below ~10 ft the model is clamped to 3 m.
    assert_eq!(
        dryden::low_altitude_scale_length(0.5),
        dryden::low_altitude_scale_length(3.0)
    );
    assert_eq!(
        dryden::low_altitude_intensity(10.0, 1.0),
        dryden::low_altitude_intensity(10.0, 3.0)
    );
    // At 1000 ft the factor is 1: sigma_u = sigma_w and L_u = h.
    let s = dryden::low_altitude_intensity(10.0, dryden::MAX_ALTITUDE_M);
    let l = dryden::low_altitude_scale_length(dryden::MAX_ALTITUDE_M);
    assert!(
        close(s[0], 1.0, 1e-12) && close(l[0], dryden::MAX_ALTITUDE_M, 1e-9),
        "{s:?} {l:?}"
    );
}

#[test]
fn same_seed_same_sequence_different_seed_different() {
    let c = cfg(vec![
        constant([1.0, 0.0, 0.0], 0.0, None),
        dryden([1.0, 0.7, 0.4], [30.0, 30.0, 10.0], 8.0),
    ]);
    let bits = |xs: Vec<[f64; 3]>| xs.iter().flat_map(|x| x.map(f64::to_bits)).collect::<Vec<u64>>();
    let a = bits(run(&c, 1234, 0.0025, 5000));
    let b = bits(run(&c, 1234, 0.0025, 5000));
    assert_eq!(a, b, "same seed: bit-identical");
    let d = bits(run(&c, 1235, 0.0025, 5000));
    let same = a.iter().zip(&d).filter(|(x, y)| x == y).count();
    // Only the x component could coincide by chance; all turbulent samples differ.
    assert!(same < 10, "different seeds: {same} equal values out of {}", a.len());
}

#[test]
fn each_dryden_layer_has_its_own_stream() {
    let d = dryden([1.0, 1.0, 1.0], [10.0, 10.0, 10.0], 5.0);
    let alone = run(&cfg(vec![d.clone()]), 9, 0.01, 2000);
    // Appending a layer (here a Dryden layer that starts after the run) leaves the first unchanged.
    let later = Dry {
        start_s: 1e9,
        ..Dry::base()
    }
    .layer();
    let appended = run(&cfg(vec![d.clone(), later]), 9, 0.01, 2000);
    assert_eq!(alone, appended);
    // Two identical layers are not one layer doubled: the second draws from another stream.
    let two = run(&cfg(vec![d.clone(), d.clone()]), 9, 0.01, 2000);
    let doubled = two
        .iter()
        .zip(&alone)
        .filter(|(t, a)| t.iter().zip(a.iter()).all(|(x, y)| *x == 2.0 * y));
    assert_eq!(doubled.count(), 0);
    // The stream follows the index: the same layer at index 1 gives another sequence.
    let shifted = run(&cfg(vec![constant([0.0; 3], 0.0, None), d]), 9, 0.01, 2000);
    assert_ne!(alone, shifted);
}

#[test]
fn dryden_window_and_calm() {
    assert!(Wind::new(&WindConfig::default(), 0, 0.01).is_calm());
    assert_eq!(Wind::new(&WindConfig::default(), 0, 0.01).step(1.0), [0.0; 3]);
    let mut d = dryden([1.0, 1.0, 1.0], [10.0, 10.0, 10.0], 5.0);
    if let WindLayer::Dryden { start_s, end_s, .. } = &mut d {
        *start_s = 1.0;
        *end_s = Some(2.0);
    }
    let c = cfg(vec![d]);
    let mut w = Wind::new(&c, 3, 0.01);
    assert!(!w.is_calm());
    for k in 0..300 {
        let t = k as f64 * 0.01;
        let v = w.step(t);
        let active = (1.0..2.0).contains(&t);
        assert_eq!(v.iter().any(|x| *x != 0.0), active, "t = {t}: {v:?}");
    }
}

#[test]
fn parses_from_toml_and_rejects_unknown_keys() {
    #[derive(Deserialize)]
    struct S {
        wind: WindConfig,
    }
    let text = r#"
        [[wind.layers]]
        kind = "constant"
        velocity_m_s = [3.0, 0.0, 0.0]

        [[wind.layers]]
        kind = "gust"
        start_s = 10.0
        duration_s = 2.0
        peak_m_s = [0.0, 4.0, 0.0]

        [[wind.layers]]
        kind = "dryden"
        wind_at_6m_m_s = 7.7
        altitude_m = 10.0
        airspeed_m_s = 3.0
        end_s = 30.0
    "#;
    let s: S = toml::from_str(text).unwrap();
    assert_eq!(s.wind.layers.len(), 3);
    assert_eq!(s.wind.layers[0], constant([3.0, 0.0, 0.0], 0.0, None));
    assert!(matches!(
        s.wind.layers[2],
        WindLayer::Dryden {
            intensity_m_s: None,
            end_s: Some(30.0),
            ..
        }
    ));
    validate(&s.wind).unwrap();
    // Round trip.
    let back: WindConfig = toml::from_str(&toml::to_string(&s.wind).unwrap()).unwrap();
    assert_eq!(back, s.wind);
    let bad_key =
        "[[wind.layers]]\nkind = \"gust\"\nstart_s = 1.0\nduration_s = 1.0\npeak_m_s = [1.0, 0.0, 0.0]\npeak = 2.0\n";
    assert!(toml::from_str::<S>(bad_key).is_err());
    let bad_kind = "[[wind.layers]]\nkind = \"tornado\"\n";
    assert!(toml::from_str::<S>(bad_kind).is_err());
    assert!(toml::from_str::<S>("[wind]\nlayer = []\n").is_err());
}

#[test]
fn validation_names_the_key() {
    let err = |layers: Vec<WindLayer>| {
        let e = validate(&cfg(layers)).unwrap_err();
        (e.key, e.reason)
    };
    let ok = constant([1.0, 0.0, 0.0], 0.0, None);
    let d = dryden([1.0, 1.0, 1.0], [10.0, 10.0, 10.0], 5.0);

    let (k, r) = err(vec![
        ok.clone(),
        WindLayer::Gust {
            start_s: 1.0,
            duration_s: 0.0,
            peak_m_s: [1.0; 3],
        },
    ]);
    assert_eq!(k, "wind.layers[1].duration_s");
    assert!(r.contains("must be positive"), "{r}");

    let (k, _) = err(vec![WindLayer::Gust {
        start_s: -1.0,
        duration_s: 1.0,
        peak_m_s: [1.0; 3],
    }]);
    assert_eq!(k, "wind.layers[0].start_s");

    let (k, r) = err(vec![constant([1.0, 0.0, 0.0], 5.0, Some(5.0))]);
    assert_eq!(k, "wind.layers[0].end_s");
    assert!(r.contains("after start_s"), "{r}");

    let (k, r) = err(vec![constant([1.0, f64::NAN, 0.0], 0.0, None)]);
    assert_eq!(k, "wind.layers[0].velocity_m_s[1]");
    assert!(r.contains("finite"), "{r}");

    let (k, _) = err(vec![
        ok.clone(),
        ok.clone(),
        Dry {
            intensity_m_s: Some([1.0, 1.0, -0.1]),
            ..Dry::base()
        }
        .layer(),
    ]);
    assert_eq!(k, "wind.layers[2].intensity_m_s[2]");

    let (k, _) = err(vec![
        Dry {
            scale_length_m: Some([0.0, 1.0, 1.0]),
            ..Dry::base()
        }
        .layer(),
    ]);
    assert_eq!(k, "wind.layers[0].scale_length_m[0]");

    for v in [0.0, -3.0, f64::INFINITY] {
        let (k, _) = err(vec![
            Dry {
                airspeed_m_s: v,
                ..Dry::base()
            }
            .layer(),
        ]);
        assert_eq!(k, "wind.layers[0].airspeed_m_s");
    }

    let (k, _) = err(vec![
        Dry {
            end_s: Some(-1.0),
            ..Dry::base()
        }
        .layer(),
    ]);
    assert_eq!(k, "wind.layers[0].end_s");

    // The low-altitude model needs W20 and h.
    let (k, r) = err(vec![
        Dry {
            intensity_m_s: None,
            altitude_m: 10.0,
            ..Dry::base()
        }
        .layer(),
    ]);
    assert_eq!(k, "wind.layers[0].wind_at_6m_m_s");
    assert!(r.contains("intensity_m_s"), "{r}");
    let (k, _) = err(vec![
        Dry {
            scale_length_m: None,
            ..Dry::base()
        }
        .layer(),
    ]);
    assert_eq!(k, "wind.layers[0].altitude_m");
    let (k, r) = err(vec![
        Dry {
            scale_length_m: None,
            altitude_m: 500.0,
            ..Dry::base()
        }
        .layer(),
    ]);
    assert_eq!(k, "wind.layers[0].altitude_m");
    assert!(r.contains("1000 ft"), "{r}");

    // Physical bounds: 1e80 m/s of wind is rejected, not flown.
    let (k, r) = err(vec![constant([1e80, 0.0, 0.0], 0.0, None)]);
    assert_eq!(k, "wind.layers[0].velocity_m_s");
    assert!(r.contains("at most 150 m/s"), "{r}");
    let (k, _) = err(vec![WindLayer::Gust {
        start_s: 0.0,
        duration_s: 1.0,
        peak_m_s: [0.0, 0.0, -200.0],
    }]);
    assert_eq!(k, "wind.layers[0].peak_m_s");
    let (k, _) = err(vec![
        Dry {
            intensity_m_s: Some([1.0, 1e6, 1.0]),
            ..Dry::base()
        }
        .layer(),
    ]);
    assert_eq!(k, "wind.layers[0].intensity_m_s[1]");

    validate(&cfg(vec![ok, d])).unwrap();
}

#[test]
#[should_panic(expected = "wind.layers[0].duration_s")]
fn new_rejects_an_invalid_configuration() {
    Wind::new(
        &cfg(vec![WindLayer::Gust {
            start_s: 0.0,
            duration_s: -1.0,
            peak_m_s: [0.0; 3],
        }]),
        0,
        0.01,
    );
}
