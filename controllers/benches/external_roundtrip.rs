//! Round trips per second through the external-controller protocol with the Python reference
//! client `assets/controllers/hover.py` (a hover controller on the paper airframe at 400 Hz).
//!
//! `cargo bench -p quadsim-controllers --bench external_roundtrip [-- STEPS [CLIENT]]`
//! (default 200000 steps, three runs, the median reported). For the comparison with two plain
//! Python processes run `python3 controllers/benches/python_pair.py` on the same machine state.

use std::path::Path;
use std::time::Instant;

use quadsim_controllers::external::{ExternalConfig, ExternalController, protocol};
use quadsim_controllers::{AirframeInfo, Command, ControlInput, Controller, Measurement, Reference};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let steps: u64 = args.first().and_then(|s| s.parse().ok()).unwrap_or(200_000);
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let client = args
        .get(1)
        .cloned()
        .unwrap_or_else(|| root.join("assets/controllers/hover.py").display().to_string());
    let af = AirframeInfo::paper();
    let dt = 1.0 / 400.0;
    let cfg = ExternalConfig {
        command: vec!["python3".into(), client.clone()],
        ..Default::default()
    };
    let reference = Reference {
        position_m: [0.0, 0.0, 1.0],
        yaw_rad: 0.0,
        ..Default::default()
    };
    let mut rates = Vec::new();
    for run in 0..3 {
        let mut c = ExternalController::new(&cfg, &af, dt).expect("the client starts");
        let mut m = Measurement {
            position_m: [0.0, 0.0, 1.0],
            accel_m_s2: [0.0, 0.0, af.gravity_m_s2],
            ..Default::default()
        };
        let mut thrust = 0.0;
        let start = Instant::now();
        for k in 0..steps {
            let t = k as f64 * dt;
            m.position_m[2] = 1.0 + 0.01 * (t * 3.0).sin();
            m.velocity_m_s[2] = 0.03 * (t * 3.0).cos();
            let input = ControlInput {
                time_s: t,
                step: k,
                dt_s: dt,
                measurement: &m,
                reference: &reference,
                airframe: &af,
                applied_wrench: None,
                cameras: &[],
            };
            match c.update(&input).expect("answer") {
                Command::Wrench(u) => thrust += u[0],
                Command::RotorSpeeds(w) => thrust += w[0],
            }
        }
        let secs = start.elapsed().as_secs_f64();
        let rate = steps as f64 / secs;
        eprintln!(
            "run {run}: {steps} steps in {secs:.3} s = {rate:.0} steps/s ({:.2} us per round trip; mean U1 {:.3} N)",
            1e6 / rate,
            thrust / steps as f64
        );
        rates.push(rate);
    }
    rates.sort_by(f64::total_cmp);
    // The simulator's share without I/O: encoding one step and parsing one answer.
    let mut out = Vec::new();
    let mut values = Vec::new();
    let m = Measurement::default();
    let answer = b"[7.259399999999999, 0.0012345678901234, -0.00098765432109876, 1.5e-7, 0.01, -0.02]\n";
    let n = 1_000_000u64;
    let start = Instant::now();
    for k in 0..n {
        let input = ControlInput {
            time_s: k as f64 * dt,
            step: k,
            dt_s: dt,
            measurement: &m,
            reference: &reference,
            airframe: &af,
            applied_wrench: Some([7.2594, 0.001, -0.001, 0.0]),
            cameras: &[],
        };
        protocol::write_step(&mut out, &input, protocol::VERSION);
        protocol::parse_answer(answer, 6, &|i| format!("v{i}"), &mut values).expect("parses");
    }
    let ns = start.elapsed().as_secs_f64() * 1e9 / n as f64;
    println!(
        "external_roundtrip: encode + parse without I/O: {ns:.0} ns per step ({} bytes per step line)",
        out.len()
    );
    println!(
        "external_roundtrip: {client}: median {:.0} control steps/s over 3 runs of {steps}",
        rates[1]
    );
}
