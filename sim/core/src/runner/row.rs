//! The layout of a log row: column names (with units) and the values of one row, in one place.

use quadsim_controllers::{Measurement, Reference};

use crate::faults::{CHANNELS, RotorCondition, SensorChannel};
use crate::plant::battery::BatteryTelemetry;
use crate::plant::{Applied, ObstaclePose, VehicleState};

/// Names of the measured channels in log columns (order of [`SensorChannel`]).
const CHANNEL_NAMES: [(&str, &str); CHANNELS] = [
    ("x", "m"),
    ("y", "m"),
    ("z", "m"),
    ("vx", "m/s"),
    ("vy", "m/s"),
    ("vz", "m/s"),
    ("roll", "rad"),
    ("pitch", "rad"),
    ("yaw", "rad"),
    ("p", "rad/s"),
    ("q", "rad/s"),
    ("r", "rad/s"),
    ("ax", "m/s^2"),
    ("ay", "m/s^2"),
    ("az", "m/s^2"),
];

/// The battery's columns (`[plant.rigid.battery]` enabled): terminal voltage, current, state
/// of charge.
pub const BATTERY_COLUMNS: [&str; 3] = ["battery_v[V]", "battery_i[A]", "battery_soc[1]"];

/// The downwash columns (`[world.downwash]` enabled): the force of the other vehicles' wakes on
/// this one, world frame.
pub const DOWNWASH_COLUMNS: [&str; 3] = ["dw_fx[N]", "dw_fy[N]", "dw_fz[N]"];

/// The paper's sensor-fault columns: (channel, column).
const PAPER_FAULT_COLUMNS: [(SensorChannel, &str); 4] = [
    (SensorChannel::ZDot, "fault_f_s_zdot[m/s]"),
    (SensorChannel::GyroP, "fault_f_s_p[rad/s]"),
    (SensorChannel::GyroQ, "fault_f_s_q[rad/s]"),
    (SensorChannel::GyroR, "fault_f_s_r[rad/s]"),
];

/// The values of a row that change only at control instants.
#[derive(Debug, Clone, Copy)]
pub struct ControlSample {
    /// What the controller saw.
    pub meas: Measurement,
    /// Position and yaw reference.
    pub reference: Reference,
    /// The controller's attitude reference (roll, pitch, yaw), rad.
    pub attitude: [f64; 3],
    /// Commanded wrench (NaN for a rotor-speed command).
    pub command: [f64; 4],
    /// True sensor faults at the control instant (effective error per channel).
    pub sensor_faults: [f64; CHANNELS],
}

/// Which columns a run logs.
#[derive(Debug, Clone)]
pub struct RowLayout {
    columns: Vec<String>,
    /// Faulted channels beyond the paper's four, logged as `fault_<name>`.
    extra_faults: Vec<usize>,
    rotors: usize,
    /// Log `wind_*` (the scenario has wind).
    wind: bool,
    /// Log `health_w*` (the scenario has rotor faults).
    health: bool,
    /// Dynamic obstacles logged as `obs_<name>_*` (see [`crate::log::obstacle_columns`]).
    obstacles: usize,
    /// Log [`BATTERY_COLUMNS`] (the plant has a battery).
    battery: bool,
    /// Log [`DOWNWASH_COLUMNS`] (`[world.downwash]` enabled).
    downwash: bool,
}

/// What a run logs beyond the fixed columns.
#[derive(Debug, Clone, Copy, Default)]
pub struct Extras {
    /// The scenario has wind layers: log `wind_x, wind_y, wind_z`.
    pub wind: bool,
    /// The scenario has rotor faults: log `health_w1..N`.
    pub rotor_health: bool,
}

/// Everything a physics-tick row is made of.
#[derive(Debug)]
pub struct RowInput<'a> {
    /// Time, s.
    pub t: f64,
    /// True state at `t`.
    pub state: &'a VehicleState,
    /// The last control sample.
    pub sample: &'a ControlSample,
    /// What the plant applied over the tick.
    pub applied: &'a Applied,
    /// Wind at the vehicle, m/s.
    pub wind_m_s: [f64; 3],
    /// Rotor conditions (empty: healthy).
    pub rotors: &'a [RotorCondition],
    /// Additive virtual-input faults acting over the tick.
    pub actuator_fault: [f64; 4],
    /// Poses of the dynamic obstacles at `t` (as many as [`RowLayout::with_obstacles`] named).
    pub obstacles: &'a [ObstaclePose],
    /// The battery after the tick (`None`: no battery; its columns, if laid out, are NaN).
    pub battery: Option<BatteryTelemetry>,
    /// The downwash force on the vehicle over the tick, world frame, N.
    pub downwash_n: [f64; 3],
}

impl RowLayout {
    /// The layout for a plant with `rotors` rotors and faults on `faulted` channels.
    pub fn new(rotors: usize, faulted: impl IntoIterator<Item = SensorChannel>, extras: Extras) -> Self {
        let mut extra_faults: Vec<usize> = faulted
            .into_iter()
            .filter(|c| !PAPER_FAULT_COLUMNS.iter().any(|(p, _)| p == c))
            .map(SensorChannel::index)
            .collect();
        extra_faults.sort_unstable();
        extra_faults.dedup();
        let mut c: Vec<String> = vec!["t[s]".into()];
        let unit = |(n, u): (&str, &str)| format!("{n}[{u}]");
        c.extend(CHANNEL_NAMES[0..3].iter().map(|x| unit(*x)));
        c.extend(["qw", "qx", "qy", "qz"].map(String::from));
        c.extend(
            CHANNEL_NAMES[6..9]
                .iter()
                .chain(&CHANNEL_NAMES[3..6])
                .chain(&CHANNEL_NAMES[9..])
                .map(|x| unit(*x)),
        );
        c.extend(["roll_rate[rad/s]", "pitch_rate[rad/s]", "yaw_rate[rad/s]"].map(String::from));
        c.extend(CHANNEL_NAMES.iter().map(|(n, u)| format!("meas_{n}[{u}]")));
        c.extend(
            [
                "ref_x[m]",
                "ref_y[m]",
                "ref_z[m]",
                "ref_roll[rad]",
                "ref_pitch[rad]",
                "ref_yaw[rad]",
                "cmd_U1[N]",
                "cmd_U2[N m]",
                "cmd_U3[N m]",
                "cmd_U4[N m]",
                "U1[N]",
                "U2[N m]",
                "U3[N m]",
                "U4[N m]",
            ]
            .map(String::from),
        );
        if extras.wind {
            c.extend(["wind_x[m/s]", "wind_y[m/s]", "wind_z[m/s]"].map(String::from));
        }
        c.extend(PAPER_FAULT_COLUMNS.iter().map(|(_, n)| n.to_string()));
        c.extend(
            [
                "fault_u_a_z[m/s^2]",
                "fault_u_a_roll[N m]",
                "fault_u_a_pitch[N m]",
                "fault_u_a_yaw[N m]",
            ]
            .map(String::from),
        );
        c.extend(extra_faults.iter().map(|&i| {
            let (n, u) = CHANNEL_NAMES[i];
            format!("fault_{n}[{u}]")
        }));
        c.extend((1..=rotors).map(|i| format!("w{i}[rad/s]")));
        if extras.rotor_health {
            c.extend((1..=rotors).map(|i| format!("health_w{i}")));
        }
        Self {
            columns: c,
            extra_faults,
            rotors,
            wind: extras.wind,
            health: extras.rotor_health,
            obstacles: 0,
            battery: false,
            downwash: false,
        }
    }

    /// The layout with the pose columns of the dynamic obstacles `names` appended (the names of
    /// [`crate::log::obstacle_columns::dynamic_obstacle_names`]; none: the layout unchanged).
    pub fn with_obstacles(mut self, names: &[String]) -> Self {
        for n in names {
            self.columns.extend(crate::log::obstacle_columns::pose_columns(n));
        }
        self.obstacles = names.len();
        self
    }

    /// The layout with the [`BATTERY_COLUMNS`] appended when `battery` (false: unchanged).
    pub fn with_battery(mut self, battery: bool) -> Self {
        if battery && !self.battery {
            self.columns.extend(BATTERY_COLUMNS.map(String::from));
        }
        self.battery |= battery;
        self
    }

    /// The layout with the [`DOWNWASH_COLUMNS`] appended when `downwash` (false: unchanged).
    pub fn with_downwash(mut self, downwash: bool) -> Self {
        if downwash && !self.downwash {
            self.columns.extend(DOWNWASH_COLUMNS.map(String::from));
        }
        self.downwash |= downwash;
        self
    }

    /// Column names (the controller's telemetry follows them).
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// Writes the fixed columns of one row into `row[..columns().len()]`.
    pub fn fill(&self, row: &mut [f64], r: &RowInput<'_>) {
        let (s, c) = (r.state, r.sample);
        let m = &c.meas;
        let mut i = 0;
        let mut put = |vals: &[f64]| {
            row[i..i + vals.len()].copy_from_slice(vals);
            i += vals.len();
        };
        put(&[r.t]);
        put(&s.position_m);
        put(&s.quaternion);
        put(&s.euler_rad);
        put(&s.velocity_m_s);
        put(&s.body_rate_rad_s);
        put(&s.specific_force_m_s2);
        put(&s.euler_rate_rad_s);
        put(&m.position_m);
        put(&m.velocity_m_s);
        put(&m.euler_rad);
        put(&m.gyro_rad_s);
        put(&m.accel_m_s2);
        put(&c.reference.position_m);
        put(&[c.attitude[0], c.attitude[1], c.reference.yaw_rad]);
        put(&c.command);
        put(&r.applied.wrench);
        if self.wind {
            put(&r.wind_m_s);
        }
        for (ch, _) in PAPER_FAULT_COLUMNS {
            put(&[c.sensor_faults[ch.index()]]);
        }
        put(&r.actuator_fault);
        for &e in &self.extra_faults {
            put(&[c.sensor_faults[e]]);
        }
        put(&r.applied.rotor_speeds_rad_s);
        if self.health {
            for k in 0..self.rotors {
                put(&[r.rotors.get(k).map_or(1.0, |c| c.effectiveness)]);
            }
        }
        for k in 0..self.obstacles {
            let o = r.obstacles.get(k).copied().unwrap_or(ObstaclePose {
                position_m: [f64::NAN; 3],
                quaternion: [f64::NAN; 4],
                velocity_m_s: [f64::NAN; 3],
            });
            put(&o.position_m);
            put(&o.quaternion);
            put(&o.velocity_m_s);
        }
        if self.battery {
            let b = r.battery.map_or([f64::NAN; 3], |b| [b.voltage_v, b.current_a, b.soc]);
            put(&b);
        }
        if self.downwash {
            put(&r.downwash_n);
        }
        debug_assert_eq!(i, self.columns.len());
    }
}
