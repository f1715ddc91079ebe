//! From the true state to what the controller sees: sensor models (noise, biases), then the
//! sensor faults.

use quadsim_controllers::Measurement;

use crate::faults::{CHANNELS, SensorFault, SensorFaults};
use crate::plant::VehicleState;
use crate::sensors::{Sensors, SensorsConfig, Truth};

/// The measurement chain of one run.
pub struct Measurer<'a> {
    sensors: Sensors,
    faults: SensorFaults<'a>,
    gyro_is_euler_rate: bool,
}

impl std::fmt::Debug for Measurer<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Measurer")
            .field("gyro_is_euler_rate", &self.gyro_is_euler_rate)
            .finish_non_exhaustive()
    }
}

impl<'a> Measurer<'a> {
    /// Sensors read at the control period `dt_s`, with their noise seeded by `seed`.
    /// `gyro_is_euler_rate`: the paper plant's gyro reads Euler-angle rates (its model
    /// identifies them with p, q, r); the rigid plant's reads body rates.
    pub fn new(
        sensors: &SensorsConfig,
        seed: u64,
        dt_s: f64,
        faults: &'a [SensorFault],
        gyro_is_euler_rate: bool,
    ) -> Self {
        Self {
            sensors: Sensors::new(sensors, seed, dt_s),
            faults: SensorFaults::new(faults, seed),
            gyro_is_euler_rate,
        }
    }

    /// The measurement at `t_s`, and the effective sensor-fault error per channel.
    pub fn measure(&mut self, t_s: f64, state: &VehicleState) -> (Measurement, [f64; CHANNELS]) {
        let gyro = if self.gyro_is_euler_rate {
            state.euler_rate_rad_s
        } else {
            state.body_rate_rad_s
        };
        let r = self.sensors.read(
            t_s,
            &Truth {
                position_m: state.position_m,
                velocity_m_s: state.velocity_m_s,
                euler_rad: state.euler_rad,
                body_rate_rad_s: gyro,
                specific_force_m_s2: state.specific_force_m_s2,
            },
        );
        let mut v = [0.0; CHANNELS];
        for (dst, src) in
            v.chunks_exact_mut(3)
                .zip([r.position_m, r.velocity_m_s, r.euler_rad, r.gyro_rad_s, r.accel_m_s2])
        {
            dst.copy_from_slice(&src);
        }
        let errors = self.faults.apply(t_s, &mut v);
        let three = |i: usize| [v[i], v[i + 1], v[i + 2]];
        let m = Measurement {
            position_m: three(0),
            velocity_m_s: three(3),
            euler_rad: three(6),
            gyro_rad_s: three(9),
            accel_m_s2: three(12),
        };
        (m, errors)
    }
}
