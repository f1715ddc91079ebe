//! Actions of the environments: normalised vectors in [-1, 1] mapped onto commands, every
//! scale taken from the airframe (its hover point, rotor speed range and input limits).

use quadsim::controllers::{AirframeInfo, Command, ControlInput};

/// What an action vector means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActionKind {
    /// One number per rotor: 0 is the hover speed, +1 the rotor's top speed, -1 its lowest.
    RotorSpeeds,
    /// [U1, U2, U3, U4]: U1 0 is the weight, +1 `u1_max`, -1 `u1_min`; torques as fractions of
    /// `u2_max` .. `u4_max`.
    Wrench,
    /// [U1, p, q, r]: collective thrust as in `Wrench`, body rates as fractions of
    /// [`MAX_BODY_RATE_RAD_S`], tracked by a proportional rate loop.
    ThrustRates,
}

/// Body rate of a full `thrust_rates` action, rad/s.
pub const MAX_BODY_RATE_RAD_S: f64 = std::f64::consts::PI;

impl ActionKind {
    /// From its name (`rotor_speeds`, `wrench`, `thrust_rates`).
    pub fn parse(name: &str) -> Result<Self, String> {
        match name {
            "rotor_speeds" => Ok(Self::RotorSpeeds),
            "wrench" => Ok(Self::Wrench),
            "thrust_rates" => Ok(Self::ThrustRates),
            other => Err(format!(
                "unknown action kind `{other}` (known: rotor_speeds, wrench, thrust_rates)"
            )),
        }
    }

    /// Length of the action vector on an airframe with `rotors` rotors.
    pub fn len(self, rotors: usize) -> usize {
        match self {
            Self::RotorSpeeds => rotors,
            Self::Wrench | Self::ThrustRates => 4,
        }
    }
}

/// The map from actions to commands for one airframe.
#[derive(Debug, Clone)]
pub struct ActionMap {
    kind: ActionKind,
    weight_n: f64,
    u1: (f64, f64),
    torque_max_nm: [f64; 3],
    hover_rad_s: Vec<f64>,
    speed_range_rad_s: Vec<(f64, f64)>,
    inertia_kg_m2: [f64; 3],
    /// Rate-loop gain, 1/s: half the motor's bandwidth 1/tau (the rate loop must be slower than
    /// the rotors that make its torque; the rate damping 2 wn of `hover.py` with wn = 1/(4 tau)),
    /// at most a tenth of the control rate.
    rate_gain_per_s: f64,
}

/// `lo + (hi - lo)` split at `mid`: -1 -> lo, 0 -> mid, +1 -> hi.
fn about(a: f64, lo: f64, mid: f64, hi: f64) -> f64 {
    let a = a.clamp(-1.0, 1.0);
    if a >= 0.0 {
        mid + a * (hi - mid)
    } else {
        mid + a * (mid - lo)
    }
}

impl ActionMap {
    /// The map of `kind` for `info`, at control period `dt_s`.
    pub fn new(kind: ActionKind, info: &AirframeInfo, dt_s: f64) -> Self {
        let weight_n = info.weight_n();
        let l = &info.limits;
        // Equal rotor speeds whose thrust along body z carries the weight.
        let lift: f64 = info
            .rotors
            .iter()
            .map(|r| r.thrust_coeff_n_s2 * r.axis[2].max(0.0))
            .sum();
        let hover = if lift > 0.0 { (weight_n / lift).sqrt() } else { 0.0 };
        let tau = info.motor_time_constant_s();
        let bandwidth = if tau > 0.0 { 0.5 / tau } else { f64::INFINITY };
        Self {
            kind,
            weight_n,
            u1: (l.u1_min_n, l.u1_max_n),
            torque_max_nm: [l.u2_max_nm, l.u3_max_nm, l.u4_max_nm],
            hover_rad_s: info
                .rotors
                .iter()
                .map(|r| hover.clamp(r.min_speed_rad_s, r.max_speed_rad_s))
                .collect(),
            speed_range_rad_s: info
                .rotors
                .iter()
                .map(|r| (r.min_speed_rad_s, r.max_speed_rad_s))
                .collect(),
            inertia_kg_m2: info.inertia_kg_m2,
            rate_gain_per_s: bandwidth.min(0.1 / dt_s),
        }
    }

    /// The command of `action` (already of the right length) at `input`.
    pub fn command(&self, action: &[f32], input: &ControlInput<'_>) -> Command {
        let thrust = |a: f32| {
            about(
                f64::from(a),
                self.u1.0,
                self.weight_n.clamp(self.u1.0, self.u1.1),
                self.u1.1,
            )
        };
        match self.kind {
            ActionKind::RotorSpeeds => Command::RotorSpeeds(
                action
                    .iter()
                    .zip(&self.hover_rad_s)
                    .zip(&self.speed_range_rad_s)
                    .map(|((a, h), (lo, hi))| about(f64::from(*a), *lo, *h, *hi))
                    .collect(),
            ),
            ActionKind::Wrench => Command::Wrench([
                thrust(action[0]),
                f64::from(action[1]).clamp(-1.0, 1.0) * self.torque_max_nm[0],
                f64::from(action[2]).clamp(-1.0, 1.0) * self.torque_max_nm[1],
                f64::from(action[3]).clamp(-1.0, 1.0) * self.torque_max_nm[2],
            ]),
            ActionKind::ThrustRates => {
                // tau = J k (w_d - w) + w x J w, each axis within its torque limit.
                let w = input.measurement.gyro_rad_s;
                let j = self.inertia_kg_m2;
                let jw = [j[0] * w[0], j[1] * w[1], j[2] * w[2]];
                let gyro = [
                    w[1] * jw[2] - w[2] * jw[1],
                    w[2] * jw[0] - w[0] * jw[2],
                    w[0] * jw[1] - w[1] * jw[0],
                ];
                let mut u = [thrust(action[0]), 0.0, 0.0, 0.0];
                for i in 0..3 {
                    let wd = f64::from(action[i + 1]).clamp(-1.0, 1.0) * MAX_BODY_RATE_RAD_S;
                    let t = j[i] * self.rate_gain_per_s * (wd - w[i]) + gyro[i];
                    u[i + 1] = t.clamp(-self.torque_max_nm[i], self.torque_max_nm[i]);
                }
                Command::Wrench(u)
            }
        }
    }
}
