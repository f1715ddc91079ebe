//! A minimal complete Rust controller: implement `Controller`, register it, build it by name.
//! Run with `cargo run -p quadsim-controllers --example minimal_controller`.

use quadsim_controllers::registry::{BuildContext, Entry, Params, Registry};
use quadsim_controllers::{AirframeInfo, Command, ControlInput, Controller, ControllerError, Measurement, Reference};

/// Altitude hold: a critically damped PD on z in acceleration units, scaled by the mass.
struct AltitudeHold {
    /// Natural frequency of the altitude loop, rad/s.
    wn: f64,
}

impl Controller for AltitudeHold {
    fn name(&self) -> &str {
        "altitude_hold"
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControllerError> {
        let (m, r, af) = (input.measurement, input.reference, input.airframe);
        let a_z = self.wn * self.wn * (r.position_m[2] - m.position_m[2]) - 2.0 * self.wn * m.velocity_m_s[2];
        let u1 = af.mass_kg * (af.gravity_m_s2 + a_z);
        Ok(Command::Wrench(af.limits.saturate([u1, 0.0, 0.0, 0.0])))
    }
}

/// Builds the registry with the new controller, builds it by name and flies a point mass from
/// 0.9 m to the 1 m setpoint for 5 s at 400 Hz; returns the final altitude, m.
pub fn fly() -> f64 {
    let registry = Registry::default().with(Entry {
        name: "altitude_hold",
        description: "PD altitude hold (README example)",
        sections: &["altitude_hold"],
        // A builder parses its own `[controller.altitude_hold]` table over its defaults.
        build: |params, _ctx| {
            let wn: f64 = params.section("altitude_hold", &2.0)?;
            Ok(Box::new(AltitudeHold { wn }))
        },
    });
    let af = AirframeInfo::paper();
    let ctx = BuildContext {
        airframe: &af,
        control_dt_s: 1.0 / 400.0,
        base_dir: std::path::Path::new("."),
    };
    let mut controller = registry
        .build("altitude_hold", &Params::default(), &ctx)
        .expect("registered");
    let reference = Reference {
        position_m: [0.0, 0.0, 1.0],
        ..Default::default()
    };
    let (dt, mut z, mut vz) = (1.0 / 400.0, 0.9, 0.0);
    for step in 0..2000 {
        let measurement = Measurement {
            position_m: [0.0, 0.0, z],
            velocity_m_s: [0.0, 0.0, vz],
            ..Default::default()
        };
        let input = ControlInput {
            time_s: step as f64 * dt,
            step,
            dt_s: dt,
            measurement: &measurement,
            reference: &reference,
            airframe: &af,
            applied_wrench: None,
            cameras: &[],
        };
        let Command::Wrench(u) = controller.update(&input).expect("command") else {
            unreachable!("a wrench")
        };
        vz += dt * (u[0] / af.mass_kg - af.gravity_m_s2);
        z += dt * vz;
    }
    z
}

#[allow(dead_code)]
fn main() {
    println!("altitude after 5 s: {:.4} m", fly());
}
