//! Scaling the paper's faults and disturbance to another airframe (`repro --plant rigid
//! --airframe FILE.urdf`).
//!
//! The rule (README, "The paper's scenarios on other airframes"): every fault and the
//! disturbance keep the same fraction of the quantity that bounds them on the vehicle, with
//! the paper's airframe in the rigid-body world (`urdf/paper_quad.urdf`, limits from its
//! mixer) as the reference:
//!
//! | what | unit | scaled by |
//! |---|---|---|
//! | thrust-channel actuator fault | m/s^2 | g / g_ref (the same fraction of g) |
//! | roll, pitch, yaw actuator faults | N m | T / T_ref of that axis (the same fraction of the hover torque authority) |
//! | disturbance d | rad/s^2 | (T / I) / (T / I)_ref per axis (the same fraction of the hover angular-acceleration authority) |
//! | gyro (sensor) faults | rad/s | 1 (a property of the sensor, not of the airframe) |
//!
//! T is the hover torque authority ([`quadsim_controllers::design::hover_torque_authority`]):
//! the largest torque about the axis while the rotor thrusts still add up to m g. (The
//! mixer's limits are reached only away from hover thrust, and overstate what an X layout can
//! do against a torque fault while it holds its altitude.)
//!
//! `stuck` and `scale` shapes are not amounts and stay as they are. On the reference airframe
//! every factor is 1.

use quadsim_controllers::AirframeInfo;

use crate::faults::InputChannel;
use crate::scenario::Scenario;
use crate::signal::Signal;

/// The factors of the rule for `af` against the reference `reference`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultScale {
    /// Actuator faults per input channel (thrust, roll, pitch, yaw).
    pub actuator: [f64; 4],
    /// Disturbance per axis (roll, pitch, yaw).
    pub disturbance: [f64; 3],
}

impl FaultScale {
    /// The factors that carry the reference airframe's faults over to `af`.
    pub fn between(reference: &AirframeInfo, af: &AirframeInfo) -> Self {
        let torque = quadsim_controllers::design::hover_torque_authority;
        let (t, tr) = (torque(af), torque(reference));
        Self {
            actuator: [
                af.gravity_m_s2 / reference.gravity_m_s2,
                t[0] / tr[0],
                t[1] / tr[1],
                t[2] / tr[2],
            ],
            disturbance: std::array::from_fn(|k| (t[k] / af.inertia_kg_m2[k]) / (tr[k] / reference.inertia_kg_m2[k])),
        }
    }

    /// Scales the scenario's actuator faults and disturbance in place.
    pub fn apply(&self, sc: &mut Scenario) {
        for f in &mut sc.faults.actuator {
            let k = match f.channel {
                InputChannel::Thrust => 0,
                InputChannel::Roll => 1,
                InputChannel::Pitch => 2,
                InputChannel::Yaw => 3,
            };
            scale_signal(&mut f.signal, self.actuator[k]);
        }
        for (d, s) in sc.disturbance.angular_accel_rad_s2.iter_mut().zip(self.disturbance) {
            *d *= s;
        }
    }
}

/// Multiplies the amounts of an additive shape by `k`.
pub fn scale_signal(s: &mut Signal, k: f64) {
    match s {
        Signal::Step { value } | Signal::Ramp { value, .. } => *value *= k,
        Signal::Sine { offset, amplitude, .. } => {
            *offset *= k;
            *amplitude *= k;
        }
        Signal::Drift { rate_per_s } => *rate_per_s *= k,
        Signal::Stuck { .. } | Signal::Scale { .. } | Signal::Dropout { .. } | Signal::Delay { .. } => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_airframe_is_unscaled_and_torque_faults_follow_the_authority() {
        let paper = AirframeInfo::paper();
        let same = FaultScale::between(&paper, &paper);
        assert_eq!(same.actuator, [1.0; 4]);
        assert_eq!(same.disturbance, [1.0; 3]);
        // Half the arm: half the hover torque; a twentieth of the inertia.
        let mut small = paper.clone();
        small.arm_length_m = 0.05;
        small.inertia_kg_m2[1] = 0.0002;
        let small = small.with_plus_rotors();
        let s = FaultScale::between(&paper, &small);
        assert!((s.actuator[2] - 0.5).abs() < 1e-12, "{s:?}");
        assert!((s.disturbance[1] - 10.0).abs() < 1e-9, "{s:?}");
        let mut sine = Signal::Sine {
            offset: 2.5,
            amplitude: 0.135,
            frequency_hz: 0.125,
            phase_rad: 0.0,
        };
        scale_signal(&mut sine, 2.0);
        assert_eq!(
            sine,
            Signal::Sine {
                offset: 5.0,
                amplitude: 0.27,
                frequency_hz: 0.125,
                phase_rad: 0.0
            }
        );
    }
}
