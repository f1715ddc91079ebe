//! Sensor models: what the controller measures instead of the true state.
//!
//! `[sensors]` of a scenario configures five channels, each with three axes:
//!
//! | channel | model | config |
//! |---|---|---|
//! | gyro (body rates) | truth + bias + white noise, bias random walk | [`ImuConfig`] |
//! | accel (body specific force) | truth + bias + white noise, bias random walk | [`ImuConfig`] |
//! | attitude (Euler angles) | truth + white noise, sample-and-hold | [`NoiseConfig`] |
//! | position (world) | truth + white noise, sample-and-hold | [`NoiseConfig`] |
//! | velocity (world) | truth + white noise, sample-and-hold | [`NoiseConfig`] |
//!
//! and `[[sensors.camera]]` onboard cameras ([`camera::CameraConfig`]), which the controller
//! does not receive: they are recorded from the logged pose.
//!
//! The default is a perfect sensor suite: zero noise, zero bias, sampled at every control step.
//! Then [`Sensors::read`] returns the truth bit-for-bit and draws no random numbers.
//!
//! # Discretization
//!
//! [`Sensors::read`] is called once per control step of period `dt` (the `dt_s` of
//! [`Sensors::new`]).
//!
//! - White noise of (continuous) density `N` sampled at `dt` has standard deviation
//!   `N / sqrt(dt)` per sample (a gyro with N = 0.01 rad/s/sqrt(Hz) at 400 Hz: 0.2 rad/s).
//! - The bias random walk of density `K` steps once per reading:
//!   `b_{k+1} = b_k + K sqrt(dt) n_k`, `n_k ~ N(0, 1)`, starting from the configured constant
//!   bias, so that after `k` readings (t = k dt) the bias has drifted with variance `K^2 t`.
//!   Reading `k` (counted from 0) reports `b_k`; [`Sensors::biases`] returns the bias of the
//!   latest reading.
//! - A channel with `rate_hz = Some(r)` samples on the integer grid `t_j = j / r` (j = 0, 1, ...;
//!   computed from the sample count, never accumulated): a reading at `t >= t_j` (within a
//!   tolerance of `1e-3 dt` for rounding of `t`) takes a fresh noisy sample of the truth and
//!   moves on to the first grid point after `t`; any other reading returns the held sample.
//!   The first reading always samples. At 10 Hz and 400 Hz control the value changes exactly
//!   every 40 steps. A rate above the control rate samples at every step.
//!
//! Noise is additive on every channel; Euler angles are not wrapped.
//!
//! # Random streams
//!
//! Every random process (the white noise of each channel and the bias walk of each IMU channel)
//! has its own `ChaCha8Rng` seeded from a value mixed from the run seed and a fixed stream id
//! (see `stream_seed`), and a stream draws only when its process is enabled (three normals
//! per draw, one per axis). Enabling or changing one sensor therefore never changes another's
//! noise, and a run is reproducible from its seed.

pub mod camera;
pub mod camera_fault;
#[cfg(test)]
mod tests;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::check::{self, Checked, Invalid};
use crate::limits;

/// `[sensors]` of a scenario. Default: every sensor perfect (zero noise, zero bias, sampled at
/// every control step).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SensorsConfig {
    /// `[sensors.gyro]`: body rates, rad/s.
    pub gyro: ImuConfig,
    /// `[sensors.accel]`: body-frame specific force, m/s^2.
    pub accel: ImuConfig,
    /// `[sensors.attitude]`: roll, pitch, yaw, rad.
    pub attitude: NoiseConfig,
    /// `[sensors.position]`: world position, m (e.g. GPS-like at `rate_hz = 10`).
    pub position: NoiseConfig,
    /// `[sensors.velocity]`: world velocity, m/s.
    pub velocity: NoiseConfig,
    /// `[[sensors.camera]]`: onboard cameras (at most 8), recorded from the logged pose
    /// (see [`camera`]). Default none.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub camera: Vec<camera::CameraConfig>,
}

/// An IMU channel (3 axes): white noise of the given density, a constant bias, and a bias
/// random walk. Sampled at every control step.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ImuConfig {
    /// White-noise density N (gyro: rad/s/sqrt(Hz), accel: m/s^2/sqrt(Hz)); the per-sample
    /// standard deviation is `N / sqrt(dt)`.
    pub noise_density: f64,
    /// Initial (constant, when `bias_random_walk = 0`) bias per axis (gyro: rad/s, accel:
    /// m/s^2).
    pub bias: [f64; 3],
    /// Bias random-walk density K (gyro: rad/s^2/sqrt(Hz), accel: m/s^3/sqrt(Hz)); each step
    /// adds `K sqrt(dt)` times a standard normal to the bias of each axis.
    pub bias_random_walk: f64,
}

/// Additive white noise with its own sample rate (the measurement is held between samples).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseConfig {
    /// Standard deviation per axis, in the units of the channel.
    pub std: [f64; 3],
    /// Sample rate, Hz (`None`: every control step). Between samples the last one is held.
    pub rate_hz: Option<f64>,
}

/// True values the sensors see at one control step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Truth {
    /// World position, m.
    pub position_m: [f64; 3],
    /// World velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Roll, pitch, yaw, rad.
    pub euler_rad: [f64; 3],
    /// Body angular rates p, q, r, rad/s (gyro truth).
    pub body_rate_rad_s: [f64; 3],
    /// Specific force in the body frame, m/s^2 (accelerometer truth).
    pub specific_force_m_s2: [f64; 3],
}

/// What the sensors report (before any fault).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Reading {
    /// Measured world position, m.
    pub position_m: [f64; 3],
    /// Measured world velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Measured roll, pitch, yaw, rad.
    pub euler_rad: [f64; 3],
    /// Measured body rates, rad/s.
    pub gyro_rad_s: [f64; 3],
    /// Measured body specific force, m/s^2.
    pub accel_m_s2: [f64; 3],
}

/// Fixed ids of the random streams (part of the reproducibility contract: do not renumber).
pub(crate) mod stream {
    pub const GYRO_NOISE: u64 = 1;
    pub const GYRO_BIAS_WALK: u64 = 2;
    pub const ACCEL_NOISE: u64 = 3;
    pub const ACCEL_BIAS_WALK: u64 = 4;
    pub const ATTITUDE: u64 = 5;
    pub const POSITION: u64 = 6;
    pub const VELOCITY: u64 = 7;
    /// The command delay's jitter (`crate::latency`).
    pub const LATENCY_JITTER: u64 = 8;
}

/// SplitMix64 finalizer: a bijective 64-bit mixer.
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of stream `id` of a run with seed `seed`:
/// `splitmix64(splitmix64(seed) ^ splitmix64(id ^ 0x5E45_0125))`.
fn stream_seed(seed: u64, id: u64) -> u64 {
    splitmix64(splitmix64(seed) ^ splitmix64(id ^ 0x5E45_0125))
}

pub(crate) fn stream_rng(seed: u64, id: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(stream_seed(seed, id))
}

fn normal3(rng: &mut ChaCha8Rng) -> [f64; 3] {
    [
        rng.sample(StandardNormal),
        rng.sample(StandardNormal),
        rng.sample(StandardNormal),
    ]
}

/// One IMU channel: truth + bias + white noise, the bias walking.
#[derive(Debug, Clone)]
struct Imu {
    /// Per-sample white-noise std, `N / sqrt(dt)`.
    sigma: f64,
    /// Per-step bias increment std, `K sqrt(dt)`.
    walk_sigma: f64,
    /// Bias of the latest reading (the configured bias before the first).
    bias: [f64; 3],
    /// Readings taken so far.
    reads: u64,
    /// White-noise stream (`None`: no white noise).
    noise_rng: Option<ChaCha8Rng>,
    /// Bias-walk stream (`None`: constant bias).
    walk_rng: Option<ChaCha8Rng>,
    /// Any effect at all (else the truth is returned as is).
    active: bool,
}

impl Imu {
    fn new(cfg: &ImuConfig, seed: u64, dt_s: f64, noise_id: u64, walk_id: u64) -> Self {
        let sigma = cfg.noise_density / dt_s.sqrt();
        let walk_sigma = cfg.bias_random_walk * dt_s.sqrt();
        let noise_rng = (sigma > 0.0).then(|| stream_rng(seed, noise_id));
        let walk_rng = (walk_sigma > 0.0).then(|| stream_rng(seed, walk_id));
        let active = noise_rng.is_some() || walk_rng.is_some() || cfg.bias != [0.0; 3];
        Self {
            sigma,
            walk_sigma,
            bias: cfg.bias,
            reads: 0,
            noise_rng,
            walk_rng,
            active,
        }
    }

    fn measure(&mut self, truth: [f64; 3]) -> [f64; 3] {
        if let Some(rng) = &mut self.walk_rng
            && self.reads > 0
        {
            let n = normal3(rng);
            for (b, n) in self.bias.iter_mut().zip(n) {
                *b += self.walk_sigma * n;
            }
        }
        self.reads += 1;
        if !self.active {
            return truth;
        }
        let mut out = truth;
        for (o, b) in out.iter_mut().zip(self.bias) {
            *o += b;
        }
        if let Some(rng) = &mut self.noise_rng {
            let n = normal3(rng);
            for (o, n) in out.iter_mut().zip(n) {
                *o += self.sigma * n;
            }
        }
        out
    }
}

/// One sample-and-hold channel with additive white noise.
#[derive(Debug, Clone)]
struct Held {
    std: [f64; 3],
    /// Sample rate, Hz (`None`: every reading).
    rate_hz: Option<f64>,
    /// Index j of the next sample instant `j / rate_hz`.
    next_sample: u64,
    /// The held sample (`None` before the first reading).
    held: Option<[f64; 3]>,
    /// Tolerance on the comparison of t with a sample instant, s.
    tol_s: f64,
    /// Noise stream (`None`: no noise).
    rng: Option<ChaCha8Rng>,
}

impl Held {
    fn new(cfg: &NoiseConfig, seed: u64, dt_s: f64, id: u64) -> Self {
        let rng = cfg.std.iter().any(|&s| s > 0.0).then(|| stream_rng(seed, id));
        Self {
            std: cfg.std,
            rate_hz: cfg.rate_hz,
            next_sample: 0,
            held: None,
            tol_s: 1e-3 * dt_s,
            rng,
        }
    }

    fn sample(&mut self, truth: [f64; 3]) -> [f64; 3] {
        match &mut self.rng {
            None => truth,
            Some(rng) => {
                let n = normal3(rng);
                let mut out = truth;
                for ((o, s), n) in out.iter_mut().zip(self.std).zip(n) {
                    *o += s * n;
                }
                out
            }
        }
    }

    fn measure(&mut self, t_s: f64, truth: [f64; 3]) -> [f64; 3] {
        let Some(rate) = self.rate_hz else {
            return self.sample(truth);
        };
        let tol_s = self.tol_s;
        let due = |j: u64| t_s >= j as f64 / rate - tol_s;
        if let Some(held) = self.held
            && !due(self.next_sample)
        {
            return held;
        }
        let value = self.sample(truth);
        self.held = Some(value);
        // The first grid point after t (several are skipped when the rate exceeds the reading
        // rate, or at a first reading after t = 0).
        let mut j = self.next_sample + 1;
        let guess = ((t_s + self.tol_s) * rate).floor();
        if guess.is_finite() && guess >= j as f64 {
            j = guess as u64;
        }
        while due(j) {
            j += 1;
        }
        self.next_sample = j;
        value
    }
}

/// The sensor suite of one run. See the [module docs](self) for the models.
#[derive(Debug, Clone)]
pub struct Sensors {
    gyro: Imu,
    accel: Imu,
    attitude: Held,
    position: Held,
    velocity: Held,
}

impl Sensors {
    /// `dt_s`: the control period at which `read` is called. `seed`: the run seed (each sensor
    /// derives its own stream from it).
    ///
    /// # Panics
    ///
    /// If `dt_s` is not positive and finite. `cfg` should have passed [`validate`].
    pub fn new(cfg: &SensorsConfig, seed: u64, dt_s: f64) -> Self {
        assert!(
            dt_s > 0.0 && dt_s.is_finite(),
            "the control period must be positive, got {dt_s}"
        );
        Self {
            gyro: Imu::new(&cfg.gyro, seed, dt_s, stream::GYRO_NOISE, stream::GYRO_BIAS_WALK),
            accel: Imu::new(&cfg.accel, seed, dt_s, stream::ACCEL_NOISE, stream::ACCEL_BIAS_WALK),
            attitude: Held::new(&cfg.attitude, seed, dt_s, stream::ATTITUDE),
            position: Held::new(&cfg.position, seed, dt_s, stream::POSITION),
            velocity: Held::new(&cfg.velocity, seed, dt_s, stream::VELOCITY),
        }
    }

    /// One reading at time t_s (called once per control step with increasing t).
    pub fn read(&mut self, t_s: f64, truth: &Truth) -> Reading {
        Reading {
            position_m: self.position.measure(t_s, truth.position_m),
            velocity_m_s: self.velocity.measure(t_s, truth.velocity_m_s),
            euler_rad: self.attitude.measure(t_s, truth.euler_rad),
            gyro_rad_s: self.gyro.measure(truth.body_rate_rad_s),
            accel_m_s2: self.accel.measure(truth.specific_force_m_s2),
        }
    }

    /// The current gyro and accel biases (true values, for the log): those of the latest
    /// reading, or the configured biases before the first.
    pub fn biases(&self) -> ([f64; 3], [f64; 3]) {
        (self.gyro.bias, self.accel.bias)
    }
}

fn imu(key: &str, c: &ImuConfig) -> Checked {
    check::non_negative(format!("{key}.noise_density"), c.noise_density)?;
    check::finite3(&format!("{key}.bias"), &c.bias)?;
    check::non_negative(format!("{key}.bias_random_walk"), c.bias_random_walk)
}

fn held(key: &str, c: &NoiseConfig, read_hz: f64) -> Checked {
    check::non_negative3(&format!("{key}.std"), &c.std)?;
    if let Some(r) = c.rate_hz {
        let k = format!("{key}.rate_hz");
        check::positive(&k, r)?;
        if r > read_hz {
            return Err(Invalid::new(
                k,
                format!(
                    "must be at most {read_hz} Hz, the rate at which the sensors are read (rates.control_hz), \
                     got {r}"
                ),
            ));
        }
    }
    Ok(())
}

/// Range checks of `[sensors]`: densities, walks and standard deviations finite and not
/// negative, biases finite, sample rates positive and at most [`limits::MAX_RATE_HZ`]. Keys are
/// dotted, e.g. `sensors.gyro.noise_density`, `sensors.position.std[1]`.
pub fn validate(cfg: &SensorsConfig) -> Checked {
    validate_at(cfg, limits::MAX_RATE_HZ)
}

/// [`validate`], with sample rates at most `read_hz`, the rate of [`Sensors::read`] (the
/// control rate): a faster sample-and-hold is the same as none.
pub fn validate_at(cfg: &SensorsConfig, read_hz: f64) -> Checked {
    let read_hz = read_hz.min(limits::MAX_RATE_HZ);
    imu("sensors.gyro", &cfg.gyro)?;
    imu("sensors.accel", &cfg.accel)?;
    held("sensors.attitude", &cfg.attitude, read_hz)?;
    held("sensors.position", &cfg.position, read_hz)?;
    held("sensors.velocity", &cfg.velocity, read_hz)?;
    camera::validate(&cfg.camera, read_hz)
}
