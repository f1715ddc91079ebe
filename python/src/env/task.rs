//! The environments' tasks: how an episode is drawn (the scenario overrides), what the agent
//! observes, its reward, and when an episode ends.

use quadsim::controllers::ControlInput;
use quadsim::plant::VehicleState;
use quadsim::scenario::Override;
use rand::Rng;
use toml::Value;

/// Length of the observation vector.
pub const OBS_LEN: usize = 18;

/// Which task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TaskKind {
    /// Reach and hold the setpoint from a random offset.
    Hover,
    /// Follow the scenario's trajectory between obstacles; a collision ends the episode.
    Waypoints,
    /// Hold the setpoint through a rotor loss or a gyro fault of random onset and size.
    FaultRecovery,
}

impl TaskKind {
    /// From its name (`hover`, `waypoints`, `fault_recovery`).
    pub fn parse(name: &str) -> Result<Self, String> {
        match name {
            "hover" => Ok(Self::Hover),
            "waypoints" => Ok(Self::Waypoints),
            "fault_recovery" => Ok(Self::FaultRecovery),
            other => Err(format!(
                "unknown task `{other}` (known: hover, waypoints, fault_recovery)"
            )),
        }
    }
}

/// A task and its parameters.
#[derive(Debug, Clone)]
pub struct Task {
    /// Which task.
    pub kind: TaskKind,
    /// Largest start offset from the setpoint per axis, m (uniform in +- this).
    pub offset_m: f64,
    /// Largest start roll and pitch, rad (uniform in +- this).
    pub tilt_rad: f64,
    /// Distance from the setpoint that ends the episode, m.
    pub box_m: f64,
    /// Episode length, s (`None`: the scenario's duration).
    pub episode_s: Option<f64>,
    /// Fault onsets are drawn uniformly in this window, s (fault recovery).
    pub onset_s: (f64, f64),
    /// The setpoint the start offset is drawn around (the scenario's `reference.initial`).
    pub setpoint_m: [f64; 3],
    /// Rotors of the airframe (for drawing the failed one).
    pub rotors: usize,
}

fn float_array(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|x| Value::Float(*x)).collect())
}

fn set(key: &str, value: Value) -> Override {
    Override {
        arg: format!("{key}={value}"),
        key: key.split('.').map(str::to_string).collect(),
        value,
    }
}

fn table(pairs: &[(&str, Value)]) -> Value {
    Value::Table(pairs.iter().map(|(k, v)| (k.to_string(), v.clone())).collect())
}

impl Task {
    /// The overrides of one episode, drawn from `rng`, and its simulator seed.
    pub fn episode(&self, rng: &mut impl Rng) -> Vec<Override> {
        let mut out = Vec::new();
        let mut p = self.setpoint_m;
        for x in &mut p {
            *x += rng.random_range(-1.0..=1.0) * self.offset_m;
        }
        // Never below the ground: keep at least 0.3 m of altitude.
        p[2] = p[2].max(0.3);
        let tilt = [
            rng.random_range(-1.0..=1.0) * self.tilt_rad,
            rng.random_range(-1.0..=1.0) * self.tilt_rad,
            0.0,
        ];
        out.push(set("initial.position_m", float_array(&p)));
        out.push(set("initial.euler_rad", float_array(&tilt)));
        out.push(set("plant.rigid.start_at_hover_speed", Value::Boolean(true)));
        out.push(set("seed", Value::Integer(rng.random_range(0..i64::from(u32::MAX)))));
        if let Some(d) = self.episode_s {
            out.push(set("duration", Value::Float(d)));
        }
        if self.kind == TaskKind::FaultRecovery {
            let start = rng.random_range(self.onset_s.0..=self.onset_s.1);
            if rng.random_bool(0.5) {
                // Rotors are numbered from 1 in a scenario.
                let rotor = rng.random_range(1..=self.rotors.max(1)) as i64;
                let fraction = rng.random_range(0.2..=0.5);
                let effect = table(&[
                    ("kind", Value::String("loss_of_effectiveness".into())),
                    ("fraction", Value::Float(fraction)),
                ]);
                let fault = table(&[
                    ("rotor", Value::Integer(rotor)),
                    ("start_s", Value::Float(start)),
                    ("effect", effect),
                ]);
                out.push(set("faults.rotor", Value::Array(vec![fault])));
            } else {
                let channel = ["gyro_p", "gyro_q", "gyro_r"][rng.random_range(0..3)];
                let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                let value = sign * rng.random_range(0.05..=0.3);
                let signal = table(&[("shape", Value::String("step".into())), ("value", Value::Float(value))]);
                let fault = table(&[
                    ("channel", Value::String(channel.into())),
                    ("start_s", Value::Float(start)),
                    ("signal", signal),
                ]);
                out.push(set("faults.sensor", Value::Array(vec![fault])));
            }
        }
        out
    }

    /// The observation: measured position and velocity errors to the setpoint (m, m/s), the
    /// measured attitude as a rotation matrix (body to world, row-major), the gyro (rad/s).
    pub fn observe(input: &ControlInput<'_>, out: &mut [f32]) {
        let m = input.measurement;
        let r = input.reference;
        for i in 0..3 {
            out[i] = (m.position_m[i] - r.position_m[i]) as f32;
            out[3 + i] = (m.velocity_m_s[i] - r.velocity_m_s[i]) as f32;
            out[15 + i] = m.gyro_rad_s[i] as f32;
        }
        let rot = quadsim::controllers::frames::rotation_from_euler_zyx(m.euler_rad);
        for i in 0..3 {
            for j in 0..3 {
                out[6 + 3 * i + j] = rot[(i, j)] as f32;
            }
        }
    }

    /// The true distance to the setpoint, m.
    pub fn distance_m(state: &VehicleState, input: &ControlInput<'_>) -> f64 {
        let r = input.reference.position_m;
        let p = state.position_m;
        ((p[0] - r[0]).powi(2) + (p[1] - r[1]).powi(2) + (p[2] - r[2]).powi(2)).sqrt()
    }

    /// The reward of a step that ended in `state`: 1 at the setpoint, falling linearly to 0 at
    /// the box's edge, minus 0.01 per rad/s of body rate (true state).
    pub fn reward(&self, state: &VehicleState, input: &ControlInput<'_>) -> f64 {
        let d = Self::distance_m(state, input);
        let w = state.body_rate_rad_s;
        let rate = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        (1.0 - d / self.box_m).max(0.0) - 0.01 * rate
    }
}
