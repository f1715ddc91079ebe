//! Benchmark of the time to compute one observer gain set (issue 8): the discrete Riccati
//! synthesis of `quadsim_controllers::synthesis` and its certificate (the 16-state Lyapunov
//! solve), uncached, for the paper airframe at 200 Hz and a 27 g airframe at 400 Hz. Run with
//! `cargo bench --bench gains`. Reports the median and the fastest of the iterations.

use std::time::Instant;

use quadsim::controllers::synthesis::{self, ObserverDesign};

fn measure(label: &str, b: [f64; 4], dt_s: f64, iterations: usize) {
    let design = ObserverDesign {
        bandwidth_rad_s: 80.0,
        ..ObserverDesign::default()
    };
    let mut synth = Vec::with_capacity(iterations);
    let mut cert = Vec::with_capacity(iterations);
    for _ in 0..iterations {
        let t0 = Instant::now();
        let g = synthesis::synthesise(b, dt_s, 150.0, &design).expect("synthesis");
        let t1 = Instant::now();
        let c = synthesis::certify(&g.observer, b, dt_s);
        let t2 = Instant::now();
        assert!(c.passes(), "{}", c.report());
        synth.push((t1 - t0).as_secs_f64());
        cert.push((t2 - t1).as_secs_f64());
        std::hint::black_box(c);
    }
    for v in [&mut synth, &mut cert] {
        v.sort_by(f64::total_cmp);
    }
    println!(
        "{label}: synthesis median {:.1} us (fastest {:.1} us), certificate median {:.2} ms (fastest {:.2} ms), {iterations} iterations",
        synth[iterations / 2] * 1e6,
        synth[0] * 1e6,
        cert[iterations / 2] * 1e3,
        cert[0] * 1e3
    );
}

fn main() {
    measure("paper airframe, 200 Hz", [1.0, 250.0, 250.0, 1.0 / 0.0084], 0.005, 50);
    measure(
        "cf2x (27 g), 400 Hz",
        [1.0, 1.0 / 1.4e-5, 1.0 / 1.4e-5, 1.0 / 2.17e-5],
        0.0025,
        50,
    );
}
