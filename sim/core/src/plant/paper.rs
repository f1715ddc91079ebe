//! The paper's plant: equation (1), RK4 with zero-order-hold inputs.

use quadsim_controllers::frames;
use quadsim_controllers::model::rotor_speeds_plus;
use quadsim_controllers::{AirframeInfo, Command};

use super::{Applied, Plant, PlantInput, VehicleState};
use crate::scenario::InitialState;

/// State order: x, y, z, phi, theta, psi, x_dot, y_dot, z_dot, phi_dot, theta_dot, psi_dot.
type State = [f64; 12];

/// Equation (1) of the paper, with the input saturation of its Simulations section and the
/// additive actuator faults after saturation (the thrust fault changes U1 by m u_a1 in every
/// translational row, as a physical thrust fault would). No ground (paper-notes).
///
/// The model is written in Euler-angle rates; the gyro of this plant reads those rates (the
/// paper identifies them with p, q, r).
#[derive(Debug, Clone)]
pub struct PaperPlant {
    af: AirframeInfo,
    /// The vehicle without payloads.
    nominal: AirframeInfo,
    x: State,
    applied: Applied,
    /// Specific force of the last step (body z: the faulty thrust over the mass), m/s^2.
    specific_force_m_s2: [f64; 3],
}

/// Inputs held over one RK4 step.
struct Held {
    u: [f64; 4],
    omega_m: f64,
    d: [f64; 3],
    /// Acceleration of the pushes' force, world frame, m/s^2.
    push_m_s2: [f64; 3],
}

impl PaperPlant {
    /// A plant at the initial state.
    pub fn new(af: &AirframeInfo, init: &InitialState) -> Self {
        let mut x = [0.0; 12];
        x[0..3].copy_from_slice(&init.position_m);
        x[3..6].copy_from_slice(&init.euler_rad);
        x[6..9].copy_from_slice(&init.velocity_m_s);
        x[9..12].copy_from_slice(&init.euler_rate_rad_s);
        Self {
            af: af.clone(),
            nominal: af.clone(),
            x,
            applied: Applied {
                wrench: [af.weight_n(), 0.0, 0.0, 0.0],
                rotor_speeds_rad_s: vec![0.0; 4],
            },
            specific_force_m_s2: [0.0, 0.0, af.gravity_m_s2],
        }
    }

    /// Eq. (1) as printed. Its translational rows are `U1 / m` times the body z axis
    /// ([`frames::body_z_from_euler_zyx`]); they stay written out so that the products keep the
    /// order of the first implementation and the plant's results stay bit for bit the same.
    fn derivative(&self, x: &State, h: &Held) -> State {
        let af = &self.af;
        let [i1, i2, i3] = af.inertia_kg_m2;
        let ir = af.rotor_inertia_kg_m2;
        let (sphi, cphi) = x[3].sin_cos();
        let (sth, cth) = x[4].sin_cos();
        let (spsi, cpsi) = x[5].sin_cos();
        let [dphi, dth, dpsi] = [x[9], x[10], x[11]];
        let u1m = h.u[0] / af.mass_kg;
        [
            x[6],
            x[7],
            x[8],
            dphi,
            dth,
            dpsi,
            u1m * (cphi * sth * cpsi + sphi * spsi) + h.push_m_s2[0],
            u1m * (cphi * sth * spsi - sphi * cpsi) + h.push_m_s2[1],
            -af.gravity_m_s2 + u1m * cphi * cth + h.push_m_s2[2],
            (i2 - i3) / i1 * dth * dpsi + dth * ir / i1 * h.omega_m + h.u[1] / i1 + h.d[0],
            (i3 - i1) / i2 * dphi * dpsi - dphi * ir / i2 * h.omega_m + h.u[2] / i2 + h.d[1],
            (i1 - i2) / i3 * dphi * dth + h.u[3] / i3 + h.d[2],
        ]
    }
}

/// Eq. (2): the wrench of rotor speeds (rad/s) on the '+' airframe (missing rotors count as 0).
fn wrench_plus(w: &[f64], af: &AirframeInfo) -> [f64; 4] {
    let w2: [f64; 4] = std::array::from_fn(|i| w.get(i).map_or(0.0, |x| x * x));
    let f = w2.map(|x| af.thrust_coeff_n_s2 * x);
    let tau = w2.map(|x| af.drag_coeff_nm_s2 * x);
    let l = af.arm_length_m;
    [
        f.iter().sum(),
        (f[3] - f[1]) * l,
        (f[0] - f[2]) * l,
        -tau[0] + tau[1] - tau[2] + tau[3],
    ]
}

fn axpy(x: &State, k: &State, a: f64) -> State {
    std::array::from_fn(|i| x[i] + a * k[i])
}

impl Plant for PaperPlant {
    fn carry(&mut self, carried: &[(f64, [f64; 3])]) {
        // Eq. (1) has no centre of mass: the payloads add their mass, and their inertia about
        // the airframe's centre (the origin) to the diagonal.
        let extra: f64 = carried.iter().map(|(m, _)| m).sum();
        self.af.mass_kg = self.nominal.mass_kg + extra;
        for j in 0..3 {
            let arm2: f64 = carried
                .iter()
                .map(|(m, r)| m * ((0..3).filter(|&k| k != j).map(|k| r[k] * r[k]).sum::<f64>()))
                .sum();
            self.af.inertia_kg_m2[j] = self.nominal.inertia_kg_m2[j] + arm2;
        }
    }

    fn name(&self) -> &str {
        "paper"
    }

    fn state(&self) -> VehicleState {
        let x = &self.x;
        let euler = [x[3], x[4], x[5]];
        let rate = [x[9], x[10], x[11]];
        VehicleState {
            position_m: [x[0], x[1], x[2]],
            velocity_m_s: [x[6], x[7], x[8]],
            euler_rad: euler,
            euler_rate_rad_s: rate,
            body_rate_rad_s: frames::euler_rates_to_body(euler, rate).into(),
            quaternion: frames::quat_to_wxyz(&frames::quat_from_euler_zyx(euler)),
            specific_force_m_s2: self.specific_force_m_s2,
        }
    }

    fn rotor_count(&self) -> usize {
        4
    }

    fn step(&mut self, input: &PlantInput<'_>, dt_s: f64) {
        let wrench = match input.command {
            Command::Wrench(u) => *u,
            Command::RotorSpeeds(w) => wrench_plus(w, &self.af),
        };
        let sat = self.af.limits.saturate(wrench);
        let w = rotor_speeds_plus(sat, &self.af);
        let f = input.actuator_fault;
        let held = Held {
            u: [
                sat[0] + self.af.mass_kg * f[0],
                sat[1] + f[1],
                sat[2] + f[2],
                sat[3] + f[3],
            ],
            omega_m: -w[0] + w[1] - w[2] + w[3],
            // The pushes' torque as angular acceleration about each axis (the paper's model
            // takes Euler-angle accelerations as body ones: small angles).
            d: std::array::from_fn(|j| {
                input.disturbance_rad_s2[j] + input.push.torque_body_nm[j] / self.af.inertia_kg_m2[j]
            }),
            push_m_s2: input.push.force_world_n.map(|f| f / self.af.mass_kg),
        };
        let x = self.x;
        let k1 = self.derivative(&x, &held);
        let k2 = self.derivative(&axpy(&x, &k1, 0.5 * dt_s), &held);
        let k3 = self.derivative(&axpy(&x, &k2, 0.5 * dt_s), &held);
        let k4 = self.derivative(&axpy(&x, &k3, dt_s), &held);
        self.x = std::array::from_fn(|i| x[i] + dt_s / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        self.applied.wrench = sat;
        // Thrust along body z, and the pushes' force (world frame) seen in the body frame.
        self.specific_force_m_s2 = [0.0, 0.0, held.u[0] / self.af.mass_kg];
        if held.push_m_s2 != [0.0; 3] {
            let push_b = quadsim_controllers::frames::rotation_from_euler_zyx([self.x[3], self.x[4], self.x[5]])
                .inverse_transform_vector(&nalgebra::Vector3::from(held.push_m_s2));
            for (s, p) in self.specific_force_m_s2.iter_mut().zip(push_b.iter()) {
                *s += p;
            }
        }
        self.applied.rotor_speeds_rad_s.copy_from_slice(&w);
    }

    fn applied(&self) -> &Applied {
        &self.applied
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_fall_follows_g_t_squared_over_two() {
        let af = AirframeInfo::paper();
        let mut p = PaperPlant::new(&af, &InitialState::default());
        let input = PlantInput {
            command: &Command::Wrench([0.0; 4]),
            actuator_fault: [0.0; 4],
            disturbance_rad_s2: [0.0; 3],
            wind_m_s: [0.0; 3],
            rotors: &[],
            push: Default::default(),
            battery_cells_lost: 0,
        };
        for _ in 0..400 {
            p.step(&input, 0.0025);
        }
        let z = p.state().position_m[2];
        assert!((z + 0.5 * 9.81).abs() < 1e-9, "{z}");
    }

    #[test]
    fn hover_thrust_holds_altitude() {
        let af = AirframeInfo::paper();
        let mut p = PaperPlant::new(&af, &InitialState::default());
        let w = (af.weight_n() / 4.0 / af.thrust_coeff_n_s2).sqrt();
        // Rotor speeds through eq. (2) give the same hover as the wrench.
        let input = PlantInput {
            command: &Command::RotorSpeeds(vec![w; 4]),
            actuator_fault: [0.0; 4],
            disturbance_rad_s2: [0.0; 3],
            wind_m_s: [0.0; 3],
            rotors: &[],
            push: Default::default(),
            battery_cells_lost: 0,
        };
        for _ in 0..4000 {
            p.step(&input, 0.0025);
        }
        assert!(p.state().position_m[2].abs() < 1e-9);
    }
}
