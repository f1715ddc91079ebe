//! Fault schedules: what breaks, when, and how. The controller never sees these; the log has
//! the true faults beside the controller's estimates.
//!
//! - sensor faults on any measured channel (gyroscope, accelerometer, attitude, position,
//!   velocity): additive shapes, `stuck` or `scale` (see [`Signal`]);
//! - the paper's additive faults on the virtual inputs u = (tau_z, U2, U3, U4), after
//!   saturation;
//! - rotor faults (rigid plant): loss of effectiveness, stuck at a speed, complete failure, a
//!   motor time-constant change;
//! - battery faults (rigid and fast plants with a battery): cells lost, a step down in voltage;
//! - onboard-camera faults (`[[faults.camera]]` on a `[[sensors.camera]]`): blackout, a frozen
//!   frame, noise, a smudge on the lens, applied to the rendered images
//!   ([`crate::sensors::camera_fault`]); they change the recorded images only, nothing flown.

use serde::{Deserialize, Serialize};

use crate::check::{self, Checked, Invalid};
use crate::signal::{Signal, Window};

/// Number of measured channels (see [`SensorChannel`]).
pub const CHANNELS: usize = 15;

/// A measured channel. Order of the measurement vector: position x, y, z (m), velocity x, y, z
/// (m/s), roll, pitch, yaw (rad), gyro p, q, r (rad/s), accelerometer x, y, z (m/s^2, body).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SensorChannel {
    /// Position x, m.
    PositionX,
    /// Position y, m.
    PositionY,
    /// Position z, m.
    PositionZ,
    /// Velocity x, m/s.
    VelocityX,
    /// Velocity y, m/s.
    VelocityY,
    /// Vertical velocity z_dot, m/s (the paper's fourth rate output).
    #[serde(alias = "velocity_z")]
    ZDot,
    /// Roll angle, rad.
    Roll,
    /// Pitch angle, rad.
    Pitch,
    /// Yaw angle, rad.
    Yaw,
    /// Roll-rate gyro p, rad/s.
    GyroP,
    /// Pitch-rate gyro q, rad/s.
    GyroQ,
    /// Yaw-rate gyro r, rad/s.
    GyroR,
    /// Accelerometer x, m/s^2.
    AccelX,
    /// Accelerometer y, m/s^2.
    AccelY,
    /// Accelerometer z, m/s^2.
    AccelZ,
}

impl SensorChannel {
    /// Index in the measurement vector.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// A virtual input of the paper (additive actuator faults act there, after saturation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum InputChannel {
    /// tau_z, m/s^2 (the thrust U1 changes by m times the fault).
    Thrust,
    /// U2, N m.
    Roll,
    /// U3, N m.
    Pitch,
    /// U4, N m.
    Yaw,
}

impl InputChannel {
    /// Index in u = (tau_z, U2, U3, U4).
    pub fn index(self) -> usize {
        self as usize
    }
}

/// A fault on a measured channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SensorFault {
    /// The faulty channel.
    pub channel: SensorChannel,
    /// Onset, s: the fault is absent up to and including it.
    pub start_s: f64,
    /// End, s (none: to the end of the run).
    #[serde(default)]
    pub end_s: Option<f64>,
    /// Its shape.
    pub signal: Signal,
}

/// An additive actuator fault on a virtual input (the paper's).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ActuatorFault {
    /// The faulty input.
    pub channel: InputChannel,
    /// Onset, s.
    pub start_s: f64,
    /// End, s (none: to the end of the run).
    #[serde(default)]
    pub end_s: Option<f64>,
    /// Its shape (additive shapes only).
    pub signal: Signal,
}

/// What happens to a faulty rotor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RotorEffect {
    /// Thrust and drag torque scaled by `1 - fraction` (0 <= fraction <= 1; 0 is the no-fault
    /// point of a study).
    LossOfEffectiveness {
        /// Lost fraction of thrust and drag torque, dimensionless, in [0, 1].
        fraction: f64,
    },
    /// The motor holds a speed: `speed_rad_s`, or its speed at the onset.
    Stuck {
        /// Held speed, rad/s.
        #[serde(default)]
        speed_rad_s: Option<f64>,
    },
    /// Complete failure (a lost propeller): no thrust, no torque, speed command 0.
    Failure,
    /// The motor's first-order time constant changes (a weak or overheating motor).
    TimeConstant {
        /// New time constant, s.
        time_constant_s: f64,
    },
}

impl RotorEffect {
    /// True when the effect changes nothing (a loss of 0 %): see [`crate::signal::Signal::is_null`].
    pub fn is_null(&self) -> bool {
        matches!(*self, RotorEffect::LossOfEffectiveness { fraction } if fraction == 0.0)
    }
}

/// A fault of one rotor (rigid plant).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RotorFault {
    /// Rotor number, 1-based, as in the log's `w1..wN` (the airframe's rotor order).
    pub rotor: usize,
    /// Onset, s.
    pub start_s: f64,
    /// End, s (none: to the end of the run).
    #[serde(default)]
    pub end_s: Option<f64>,
    /// What happens.
    pub effect: RotorEffect,
}

fn default_strength() -> f64 {
    1.0
}

/// What happens to the images of a faulty camera (see [`crate::sensors::camera_fault`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CameraEffect {
    /// No image: colour all 0, depth infinite (no return), segmentation 0 (sky).
    Blackout,
    /// The last frame delivered before the onset, repeated (colour, depth and segmentation).
    Frozen,
    /// Additive Gaussian noise: on every colour channel (rounded, clamped to 0..255) and on
    /// every finite depth (clamped at 0); segmentation unchanged.
    Noise {
        /// Standard deviation on colour, levels of 0..255 (at most 255). Default 0.
        #[serde(default)]
        sigma_rgb: f64,
        /// Standard deviation on depth, m. Default 0.
        #[serde(default)]
        sigma_depth_m: f64,
    },
    /// A smudge on the lens: inside a disc, colour blended towards grey-brown by `strength`
    /// with a smooth falloff to the rim; depth and segmentation unchanged.
    Smudge {
        /// Centre of the disc (u column, v row; pixel centres at integers), px. Default the
        /// image centre.
        #[serde(default)]
        center_px: Option<[f64; 2]>,
        /// Radius of the disc, px (at most the image's larger side).
        radius_px: f64,
        /// Blend at the centre, dimensionless: 0 (none) to 1 (opaque). Default 1.
        #[serde(default = "default_strength")]
        strength: f64,
    },
}

impl CameraEffect {
    /// The code of the effect in `camera_<name>.json` (`fault` of each frame): 1 blackout,
    /// 2 frozen, 3 noise, 4 smudge (0 is no fault).
    pub fn code(&self) -> u8 {
        match self {
            CameraEffect::Blackout => 1,
            CameraEffect::Frozen => 2,
            CameraEffect::Noise { .. } => 3,
            CameraEffect::Smudge { .. } => 4,
        }
    }

    /// Its `kind`: "blackout", "frozen", "noise" or "smudge".
    pub fn name(&self) -> &'static str {
        match self {
            CameraEffect::Blackout => "blackout",
            CameraEffect::Frozen => "frozen",
            CameraEffect::Noise { .. } => "noise",
            CameraEffect::Smudge { .. } => "smudge",
        }
    }
}

/// `[[faults.camera]]`: a fault of one onboard camera (`sensors.camera`, by name) over a
/// window. In a fleet it goes under the vehicle that carries the camera (`vehicles[i].faults`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CameraFault {
    /// Name of the faulty camera (a `sensors.camera[].name` of the same vehicle).
    pub camera: String,
    /// Onset, s: frames up to and including it are clean.
    pub start_s: f64,
    /// End, s (none: to the end of the run).
    #[serde(default)]
    pub end_s: Option<f64>,
    /// What happens.
    pub effect: CameraEffect,
}

macro_rules! window_of {
    ($t:ty) => {
        impl $t {
            /// The active window `(start_s, end_s]`.
            pub fn window(&self) -> Window {
                Window {
                    start_s: self.start_s,
                    end_s: self.end_s,
                }
            }
        }
    };
}
window_of!(SensorFault);
window_of!(ActuatorFault);
window_of!(RotorFault);
window_of!(CameraFault);

/// `[[faults.battery]]`: cells of the pack lost (shorted) from `start_s` on: the open-circuit
/// voltage drops by `cells_lost` cells, a step in voltage. Needs `plant.rigid.battery.enabled`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BatteryFault {
    /// Onset, s: the cells are lost after it, to the end of the run.
    pub start_s: f64,
    /// Cells lost, at least 1 and fewer than `plant.rigid.battery.cells` (with every battery
    /// fault counted).
    pub cells_lost: u32,
}

impl BatteryFault {
    /// The active window `(start_s, end of run)`.
    pub fn window(&self) -> Window {
        Window {
            start_s: self.start_s,
            end_s: None,
        }
    }
}

impl FaultsConfig {
    /// Battery cells lost at `t_s`: the sum over the active battery faults.
    pub fn battery_cells_lost_at(&self, t_s: f64) -> u32 {
        self.battery
            .iter()
            .filter(|f| f.window().contains(t_s))
            .fold(0u32, |n, f| n.saturating_add(f.cells_lost))
    }
}

/// `[faults]`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct FaultsConfig {
    /// Faults on measured channels.
    pub sensor: Vec<SensorFault>,
    /// Additive faults on the virtual inputs.
    pub actuator: Vec<ActuatorFault>,
    /// Rotor faults (rigid plant).
    pub rotor: Vec<RotorFault>,
    /// Battery faults: cells lost (rigid and fast plants with `[plant.rigid.battery]`).
    pub battery: Vec<BatteryFault>,
    /// Faults of the onboard cameras (`[[sensors.camera]]`): blackout, frozen, noise, smudge.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub camera: Vec<CameraFault>,
}

/// True fault values at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaultValues {
    /// Effective error of each measured channel (faulty reading - clean reading; exactly the
    /// additive value for additive shapes).
    pub sensor: [f64; CHANNELS],
    /// Actuator faults on (tau_z m/s^2, U2, U3, U4 N m).
    pub actuator: [f64; 4],
}

impl Default for FaultValues {
    fn default() -> Self {
        Self {
            sensor: [0.0; CHANNELS],
            actuator: [0.0; 4],
        }
    }
}

/// The state of a rotor for one physics tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorCondition {
    /// Fraction of thrust and torque produced (1 healthy, 0 failed).
    pub effectiveness: f64,
    /// Held speed: `Some(None)` holds the speed at the onset, `Some(Some(w))` holds `w`.
    pub stuck: Option<Option<f64>>,
    /// Motor time constant override, s.
    pub time_constant_s: Option<f64>,
}

impl Default for RotorCondition {
    fn default() -> Self {
        Self {
            effectiveness: 1.0,
            stuck: None,
            time_constant_s: None,
        }
    }
}

impl FaultsConfig {
    /// The additive actuator faults active at `t_s`.
    pub fn actuator_at(&self, t_s: f64) -> [f64; 4] {
        let mut v = [0.0; 4];
        for f in self.actuator.iter().filter(|f| f.window().contains(t_s)) {
            v[f.channel.index()] += f.signal.value(t_s, f.start_s);
        }
        v
    }

    /// Rotor conditions at `t_s` into `out` (one per rotor; rotors out of range are ignored,
    /// validation rejects them).
    pub fn rotors_at(&self, t_s: f64, out: &mut [RotorCondition]) {
        out.iter_mut().for_each(|c| *c = RotorCondition::default());
        for f in self.rotor.iter().filter(|f| f.window().contains(t_s)) {
            let Some(c) = f.rotor.checked_sub(1).and_then(|i| out.get_mut(i)) else {
                continue;
            };
            match f.effect {
                RotorEffect::LossOfEffectiveness { fraction } => c.effectiveness *= 1.0 - fraction,
                RotorEffect::Stuck { speed_rad_s } => c.stuck = Some(speed_rad_s),
                RotorEffect::Failure => {
                    c.effectiveness = 0.0;
                    c.stuck = Some(Some(0.0));
                }
                RotorEffect::TimeConstant { time_constant_s } => c.time_constant_s = Some(time_constant_s),
            }
        }
    }

    /// Earliest onset of a sensor fault on `channel` that changes something, s.
    pub fn sensor_onset(&self, channel: SensorChannel) -> Option<f64> {
        self.sensor
            .iter()
            .filter(|f| f.channel == channel && !f.signal.is_null())
            .map(|f| f.start_s)
            .reduce(f64::min)
    }

    /// Earliest onset of an actuator fault on `channel` that changes something, s.
    pub fn actuator_onset(&self, channel: InputChannel) -> Option<f64> {
        self.actuator
            .iter()
            .filter(|f| f.channel == channel && !f.signal.is_null())
            .map(|f| f.start_s)
            .reduce(f64::min)
    }

    /// Checks windows, shapes and kinds; `rotors` is the airframe's rotor count (None on the
    /// paper plant, which has no rotor faults). See [`FaultsConfig::validate_for`].
    pub fn validate(&self, rotors: Option<usize>) -> Checked {
        self.validate_for(rotors.map_or(RotorCount::PaperPlant, RotorCount::Known))
    }

    /// Checks windows, shapes and kinds against the plant's rotors.
    pub fn validate_for(&self, rotors: RotorCount) -> Checked {
        for (i, f) in self.sensor.iter().enumerate() {
            let key = format!("faults.sensor[{i}]");
            check::window(&key, f.start_s, f.end_s)?;
            f.signal.validate().map_err(|e| e.under(&format!("{key}.signal")))?;
        }
        for (i, f) in self.actuator.iter().enumerate() {
            let key = format!("faults.actuator[{i}]");
            check::window(&key, f.start_s, f.end_s)?;
            f.signal.validate().map_err(|e| e.under(&format!("{key}.signal")))?;
            if !f.signal.is_additive() {
                return Err(Invalid::new(
                    format!("{key}.signal.shape"),
                    "virtual-input faults are additive (step, ramp, sine, drift); use faults.rotor for stuck rotors",
                ));
            }
        }
        for (i, f) in self.rotor.iter().enumerate() {
            let key = format!("faults.rotor[{i}]");
            check::window(&key, f.start_s, f.end_s)?;
            let no_rotor = |why: String| Invalid::new(format!("{key}.rotor"), format!("no rotor {}: {why}", f.rotor));
            match rotors {
                RotorCount::PaperPlant => {
                    return Err(Invalid::new(
                        key,
                        "rotor faults need the rigid plant (plant.kind = \"rigid\")",
                    ));
                }
                _ if f.rotor == 0 => return Err(no_rotor("rotors are numbered from 1".into())),
                RotorCount::Known(n) if f.rotor > n => {
                    return Err(no_rotor(format!("the airframe has rotors 1 to {n}")));
                }
                RotorCount::Unknown if f.rotor > crate::limits::MAX_ROTORS => {
                    return Err(no_rotor(format!(
                        "an airframe has at most {} rotors",
                        crate::limits::MAX_ROTORS
                    )));
                }
                _ => {}
            }
            let effect = format!("{key}.effect");
            match f.effect {
                RotorEffect::LossOfEffectiveness { fraction } if !(0.0..=1.0).contains(&fraction) => {
                    return Err(Invalid::new(
                        format!("{effect}.fraction"),
                        format!("must be in [0, 1], got {fraction}"),
                    ));
                }
                RotorEffect::Stuck { speed_rad_s: Some(w) } => check::non_negative(format!("{effect}.speed_rad_s"), w)?,
                RotorEffect::TimeConstant { time_constant_s } => {
                    check::positive(format!("{effect}.time_constant_s"), time_constant_s)?
                }
                _ => {}
            }
        }
        for (i, f) in self.camera.iter().enumerate() {
            let key = format!("faults.camera[{i}]");
            check::window(&key, f.start_s, f.end_s)?;
            let effect = format!("{key}.effect");
            match f.effect {
                CameraEffect::Noise {
                    sigma_rgb,
                    sigma_depth_m,
                } => {
                    check::non_negative_at_most(format!("{effect}.sigma_rgb"), sigma_rgb, 255.0, "levels")?;
                    check::non_negative_at_most(
                        format!("{effect}.sigma_depth_m"),
                        sigma_depth_m,
                        crate::sensors::camera::MAX_FAR_M,
                        "m",
                    )?;
                }
                CameraEffect::Smudge {
                    center_px,
                    radius_px,
                    strength,
                } => {
                    if let Some(c) = center_px {
                        check::each(&format!("{effect}.center_px"), &c, check::finite)?;
                    }
                    check::positive(format!("{effect}.radius_px"), radius_px)?;
                    check::non_negative_at_most(format!("{effect}.strength"), strength, 1.0, "(opaque)")?;
                }
                CameraEffect::Blackout | CameraEffect::Frozen => {}
            }
        }
        Ok(())
    }
}

/// How many rotors the plant has, for checking rotor faults.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RotorCount {
    /// The paper plant: no rotors to fail.
    PaperPlant,
    /// The rigid plant before its airframe is loaded (checked again with [`RotorCount::Known`]).
    Unknown,
    /// The airframe's rotor count.
    Known(usize),
}

/// Applies the sensor faults of a schedule to readings, keeping what each needs between
/// readings: the frozen value of a stuck channel, the last delivered reading and the draws of a
/// dropout, the past readings of a delay.
#[derive(Debug, Clone)]
pub struct SensorFaults<'a> {
    faults: &'a [SensorFault],
    memory: Vec<Memory>,
}

/// One fault's state between readings.
#[derive(Debug, Clone, Default)]
struct Memory {
    /// A stuck channel's frozen value.
    held: Option<f64>,
    /// A dropout's last delivered reading.
    last: Option<f64>,
    /// A dropout's draws.
    rng: Option<rand_chacha::ChaCha8Rng>,
    /// A delay's past readings, oldest first (at most `steps + 1`).
    history: std::collections::VecDeque<f64>,
}

/// The random stream of the dropout of sensor fault `i` (after the sensors' own streams).
const DROPOUT_STREAM_BASE: u64 = 0x0D50_0000;

impl<'a> SensorFaults<'a> {
    /// A fresh state for these faults; dropouts draw from streams seeded by `seed`.
    pub fn new(faults: &'a [SensorFault], seed: u64) -> Self {
        let memory = faults
            .iter()
            .enumerate()
            .map(|(i, f)| Memory {
                rng: matches!(f.signal, Signal::Dropout { .. })
                    .then(|| crate::sensors::stream_rng(seed, DROPOUT_STREAM_BASE + i as u64)),
                ..Memory::default()
            })
            .collect();
        Self { faults, memory }
    }

    /// Applies the faults active at `t_s` to `reading` (in place, in file order) and returns
    /// the effective error per channel. Called once per control step.
    pub fn apply(&mut self, t_s: f64, reading: &mut [f64; CHANNELS]) -> [f64; CHANNELS] {
        use rand::Rng;
        let mut error = [0.0; CHANNELS];
        for (f, m) in self.faults.iter().zip(self.memory.iter_mut()) {
            let c = f.channel.index();
            let before = reading[c];
            if let Signal::Delay { steps } = f.signal {
                // The history runs through the whole flight: a delay that starts at its onset
                // reads the readings before it.
                m.history.push_back(before);
                while m.history.len() > steps as usize + 1 {
                    m.history.pop_front();
                }
            }
            if !f.window().contains(t_s) {
                m.held = None;
                m.last = Some(before);
                continue;
            }
            if f.signal.is_additive() {
                let v = f.signal.value(t_s, f.start_s);
                reading[c] += v;
                error[c] += v;
                continue;
            }
            reading[c] = match f.signal {
                Signal::Dropout { probability } => {
                    let lost = m.rng.as_mut().is_some_and(|r| r.random::<f64>() < probability);
                    match m.last {
                        Some(last) if lost => last,
                        _ => before,
                    }
                }
                Signal::Delay { .. } => m.history.front().copied().unwrap_or(before),
                _ => f.signal.apply(before, t_s, f.start_s, &mut m.held),
            };
            m.last = Some(reading[c]);
            error[c] += reading[c] - before;
        }
        error
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sensor(channel: SensorChannel, start_s: f64, signal: Signal) -> SensorFault {
        SensorFault {
            channel,
            start_s,
            end_s: None,
            signal,
        }
    }

    /// Feeds the roll channel the reading k at control step k (t = k / 100 s) through `signal`
    /// from t = 1 s; returns what it delivered.
    fn delivered(signal: Signal, seed: u64, steps: usize) -> Vec<f64> {
        let faults = [sensor(SensorChannel::Roll, 1.0, signal)];
        let mut state = SensorFaults::new(&faults, seed);
        (0..steps)
            .map(|k| {
                let mut r = [0.0; CHANNELS];
                r[6] = k as f64;
                state.apply(k as f64 / 100.0, &mut r);
                r[6]
            })
            .collect()
    }

    #[test]
    fn a_total_dropout_holds_the_last_reading_before_the_onset() {
        let d = delivered(Signal::Dropout { probability: 1.0 }, 0, 300);
        // The window is (1 s, ...]: step 100 is the last reading delivered.
        assert!(d[..=100].iter().enumerate().all(|(k, &v)| v == k as f64));
        assert!(d[101..].iter().all(|&v| v == 100.0), "{:?}", &d[95..110]);
    }

    #[test]
    fn a_partial_dropout_loses_its_fraction_of_readings_and_repeats_with_the_seed() {
        let n = 20_100;
        let d = delivered(Signal::Dropout { probability: 0.3 }, 4, n);
        let lost = d.windows(2).skip(100).filter(|w| w[1] == w[0]).count() as f64;
        // Binomial: 20,000 draws of 0.3 have a standard deviation of 0.0032 in the fraction.
        let fraction = lost / (n - 101) as f64;
        assert!((fraction - 0.3).abs() < 0.015, "lost {fraction}");
        // A reading once lost is the last one delivered, never a new value out of order.
        assert!(d.windows(2).all(|w| w[1] >= w[0]));
        assert_eq!(d, delivered(Signal::Dropout { probability: 0.3 }, 4, n));
        assert_ne!(d, delivered(Signal::Dropout { probability: 0.3 }, 5, n));
        assert_eq!(
            delivered(Signal::Dropout { probability: 0.0 }, 4, 300),
            delivered(Signal::Step { value: 0.0 }, 0, 300)
        );
    }

    #[test]
    fn a_delay_reads_the_value_of_steps_before_through_the_onset() {
        let d = delivered(Signal::Delay { steps: 7 }, 0, 300);
        for (k, &v) in d.iter().enumerate() {
            let expected = if k > 100 { (k - 7) as f64 } else { k as f64 };
            assert_eq!(v, expected, "step {k}");
        }
    }

    #[test]
    fn stuck_and_scale_transform_the_reading_and_report_the_error() {
        let faults = [
            sensor(SensorChannel::Roll, 1.0, Signal::Stuck { value: None }),
            sensor(SensorChannel::AccelZ, 1.0, Signal::Scale { factor: 0.5 }),
        ];
        let mut state = SensorFaults::new(&faults, 0);
        let mut r = [0.0; CHANNELS];
        r[6] = 0.1;
        r[14] = 9.81;
        state.apply(1.5, &mut r);
        assert_eq!(r[6], 0.1);
        let mut r2 = [0.0; CHANNELS];
        r2[6] = 0.3;
        r2[14] = 9.81;
        let e = state.apply(2.0, &mut r2);
        assert_eq!(r2[6], 0.1, "stuck at the onset value");
        assert!((e[6] + 0.2).abs() < 1e-15);
        assert_eq!(r2[14], 4.905);
        assert_eq!(e[14], -4.905);
    }

    #[test]
    fn rotor_conditions_and_validation() {
        let cfg = FaultsConfig {
            rotor: vec![
                RotorFault {
                    rotor: 2,
                    start_s: 1.0,
                    end_s: None,
                    effect: RotorEffect::LossOfEffectiveness { fraction: 0.3 },
                },
                RotorFault {
                    rotor: 4,
                    start_s: 1.0,
                    end_s: Some(2.0),
                    effect: RotorEffect::Failure,
                },
            ],
            ..Default::default()
        };
        let mut c = [RotorCondition::default(); 4];
        cfg.rotors_at(1.5, &mut c);
        assert!((c[1].effectiveness - 0.7).abs() < 1e-15);
        assert_eq!(c[3].effectiveness, 0.0);
        assert_eq!(c[3].stuck, Some(Some(0.0)));
        cfg.rotors_at(2.5, &mut c);
        assert_eq!(c[3], RotorCondition::default());
        assert!(cfg.validate(Some(4)).is_ok());
        let e = cfg.validate(Some(3)).unwrap_err();
        assert_eq!(e.key, "faults.rotor[1].rotor");
        assert!(e.reason.contains("1 to 3"), "{e}");
        assert!(cfg.validate(None).is_err());
        // Before the airframe is loaded: rotor 0 and absurd numbers are still errors, with
        // no made-up rotor count in the message.
        assert!(cfg.validate_for(RotorCount::Unknown).is_ok());
        let mut zero = cfg.clone();
        zero.rotor[0].rotor = 0;
        let e = zero.validate_for(RotorCount::Unknown).unwrap_err();
        assert_eq!(e.key, "faults.rotor[0].rotor");
        assert!(e.reason.contains("numbered from 1"), "{e}");
        assert!(!e.reason.contains("18446744073709551615"), "{e}");
        zero.rotor[0].rotor = 1000;
        let e = zero.validate_for(RotorCount::Unknown).unwrap_err();
        assert!(e.reason.contains("at most 64 rotors"), "{e}");
    }
}
