//! Wind: scheduled layers (constant wind, "1 - cosine" gusts, Dryden turbulence) summed into one
//! wind velocity, world frame (Z up), m/s.
//!
//! A scenario's `[wind]` section lists `[[wind.layers]]`, each with a `kind`:
//!
//! ```toml
//! [[wind.layers]]
//! kind = "constant"
//! velocity_m_s = [3.0, 0.0, 0.0]
//!
//! [[wind.layers]]
//! kind = "gust"
//! start_s = 10.0
//! duration_s = 2.0
//! peak_m_s = [0.0, 4.0, 0.0]
//!
//! [[wind.layers]]
//! kind = "dryden"
//! wind_at_6m_m_s = 7.7   # "light" (15 kt) in MIL-F-8785C
//! altitude_m = 10.0
//! airspeed_m_s = 3.0     # hover: the mean wind carries the turbulence past the vehicle
//! ```
//!
//! [`Wind`] evaluates the layers once per physics tick; [`validate`] checks the ranges serde
//! cannot. The Dryden filters and the low-altitude parameters are in [`dryden`].

pub mod dryden;

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use serde::{Deserialize, Serialize};

use dryden::DrydenFilters;

use crate::check::{self, Checked};
use crate::limits;

/// `[wind]` of a scenario: `[[wind.layers]]` entries.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct WindConfig {
    /// The layers; the wind is their sum. None: calm.
    pub layers: Vec<WindLayer>,
    /// Seed of the turbulence (default: the scenario's `seed`). A scenario with `[[vehicles]]`
    /// gives every vehicle's view the scenario's seed here: one wind over the world.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
}

/// One wind layer. Velocities are world frame (Z up), m/s; times are simulation time, s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WindLayer {
    /// Constant wind on `start_s <= t < end_s`.
    Constant {
        /// Wind velocity, m/s.
        velocity_m_s: [f64; 3],
        /// Onset, s (default 0: from the start of the run).
        #[serde(default)]
        start_s: f64,
        /// End, s (none: to the end of the run).
        #[serde(default)]
        end_s: Option<f64>,
    },
    /// Discrete "1 - cosine" gust: `v(t) = peak/2 (1 - cos(2 pi (t - start)/duration))` for
    /// `start <= t <= start + duration`, else 0. It peaks at `start + duration/2`.
    Gust {
        /// Onset, s.
        start_s: f64,
        /// Length of the gust, s (> 0).
        duration_s: f64,
        /// Peak velocity, m/s.
        peak_m_s: [f64; 3],
    },
    /// Dryden turbulence (MIL-HDBK-1797 / MIL-F-8785C, low-altitude form), active on
    /// `start_s <= t < end_s`, with zero mean (add a `constant` layer for the mean wind).
    ///
    /// The longitudinal (u), lateral (v) and vertical (w) components are applied along world x, y
    /// and z (the standard aligns u with the mean wind; here the axes are fixed).
    ///
    /// Unless given, the intensities and scale lengths come from the low-altitude model with W20 =
    /// `wind_at_6m_m_s` and h = `altitude_m` (see [`dryden::low_altitude_intensity`] and
    /// [`dryden::low_altitude_scale_length`]): `sigma_w = 0.1 W20`, `sigma_u = sigma_v = sigma_w /
    /// (0.177 + 0.000823 h_ft)^0.4`, `L_w = h`, `L_u = L_v = h / (0.177 + 0.000823 h_ft)^1.2`;
    /// h is clamped to at least 3 m (the model's ~10 ft minimum) and must be at most 304.8 m
    /// (1000 ft).
    Dryden {
        /// (sigma_u, sigma_v, sigma_w), m/s (default: the low-altitude model).
        #[serde(default)]
        intensity_m_s: Option<[f64; 3]>,
        /// (L_u, L_v, L_w), m (default: the low-altitude model).
        #[serde(default)]
        scale_length_m: Option<[f64; 3]>,
        /// W20, the mean wind speed at 20 ft (6 m), m/s; needed when `intensity_m_s` is not given.
        #[serde(default)]
        wind_at_6m_m_s: f64,
        /// h, the altitude, m; needed when `intensity_m_s` or `scale_length_m` is not given.
        #[serde(default)]
        altitude_m: f64,
        /// V, the mean speed of the air relative to the vehicle, m/s (> 0). The turbulence is a
        /// frozen spatial field swept past the vehicle at V (Taylor's hypothesis), so it sets the
        /// time constants L / V: the vehicle's airspeed in forward flight, the mean wind speed
        /// when hovering.
        airspeed_m_s: f64,
        /// Onset, s (default 0).
        #[serde(default)]
        start_s: f64,
        /// End, s (none: to the end of the run).
        #[serde(default)]
        end_s: Option<f64>,
    },
}

/// The Dryden parameters a layer flies with (given or from the low-altitude model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrydenParameters {
    /// (sigma_u, sigma_v, sigma_w), m/s.
    pub intensity_m_s: [f64; 3],
    /// (L_u, L_v, L_w), m.
    pub scale_length_m: [f64; 3],
    /// V, m/s.
    pub airspeed_m_s: f64,
}

impl WindLayer {
    /// The resolved Dryden parameters of a `dryden` layer (none for the other kinds).
    pub fn dryden_parameters(&self) -> Option<DrydenParameters> {
        match *self {
            WindLayer::Dryden {
                intensity_m_s,
                scale_length_m,
                wind_at_6m_m_s,
                altitude_m,
                airspeed_m_s,
                ..
            } => Some(DrydenParameters {
                intensity_m_s: intensity_m_s
                    .unwrap_or_else(|| dryden::low_altitude_intensity(wind_at_6m_m_s, altitude_m)),
                scale_length_m: scale_length_m.unwrap_or_else(|| dryden::low_altitude_scale_length(altitude_m)),
                airspeed_m_s,
            }),
            _ => None,
        }
    }
}

/// The ChaCha stream of the Dryden layer at index i is `STREAM_BASE + i` (so the wind's noise is
/// independent of other random processes seeded with the same scenario seed on stream 0).
const STREAM_BASE: u64 = u64::from_be_bytes(*b"WIND\0\0\0\0");

#[derive(Debug, Clone)]
enum LayerState {
    Constant {
        velocity: [f64; 3],
        start: f64,
        end: Option<f64>,
    },
    Gust {
        start: f64,
        duration: f64,
        peak: [f64; 3],
    },
    Dryden {
        filters: Box<DrydenFilters>,
        rng: Box<ChaCha8Rng>,
        start: f64,
        end: Option<f64>,
    },
}

fn in_window(t: f64, start: f64, end: Option<f64>) -> bool {
    t >= start && end.is_none_or(|e| t < e)
}

/// The "1 - cosine" gust profile at time `t_s` (zero outside `[start_s, start_s + duration_s]`).
pub fn gust_velocity(t_s: f64, start_s: f64, duration_s: f64, peak_m_s: [f64; 3]) -> [f64; 3] {
    if t_s < start_s || t_s > start_s + duration_s {
        return [0.0; 3];
    }
    let f = 0.5 * (1.0 - (std::f64::consts::TAU * (t_s - start_s) / duration_s).cos());
    peak_m_s.map(|p| p * f)
}

/// The wind of a run: the layers of a [`WindConfig`] with the turbulence state.
#[derive(Debug, Clone)]
pub struct Wind {
    layers: Vec<LayerState>,
}

impl Wind {
    /// `dt_s`: the step at which [`step`](Self::step) will be called (the physics tick).
    ///
    /// Each Dryden layer draws from its own `ChaCha8Rng::seed_from_u64(seed)` stream, numbered
    /// from the layer's index in `cfg.layers`, so adding or removing other layers does not change
    /// its sequence. The turbulence states start stationary.
    ///
    /// # Panics
    ///
    /// If `dt_s` is not positive and finite, or if `cfg` fails [`validate`].
    pub fn new(cfg: &WindConfig, seed: u64, dt_s: f64) -> Self {
        assert!(
            dt_s > 0.0 && dt_s.is_finite(),
            "wind: dt_s must be positive, got {dt_s}"
        );
        if let Err(e) = validate(cfg) {
            panic!("wind: invalid configuration: {e}");
        }
        let layers = cfg
            .layers
            .iter()
            .enumerate()
            .map(|(i, layer)| match *layer {
                WindLayer::Constant {
                    velocity_m_s,
                    start_s,
                    end_s,
                } => LayerState::Constant {
                    velocity: velocity_m_s,
                    start: start_s,
                    end: end_s,
                },
                WindLayer::Gust {
                    start_s,
                    duration_s,
                    peak_m_s,
                } => LayerState::Gust {
                    start: start_s,
                    duration: duration_s,
                    peak: peak_m_s,
                },
                WindLayer::Dryden { start_s, end_s, .. } => {
                    let p = layer.dryden_parameters().expect("a dryden layer");
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    rng.set_stream(STREAM_BASE.wrapping_add(i as u64));
                    let filters = DrydenFilters::new(p.intensity_m_s, p.scale_length_m, p.airspeed_m_s, dt_s, &mut rng);
                    LayerState::Dryden {
                        filters: Box::new(filters),
                        rng: Box::new(rng),
                        start: start_s,
                        end: end_s,
                    }
                }
            })
            .collect();
        Self { layers }
    }

    /// Advances the turbulence by one step and returns the wind velocity at time t_s, world frame,
    /// m/s (sum of the active layers). Called once per tick with increasing t.
    ///
    /// The turbulence advances one `dt_s` per call whether or not its layer is active at `t_s`,
    /// so its sequence depends only on the number of calls.
    pub fn step(&mut self, t_s: f64) -> [f64; 3] {
        let mut v = [0.0; 3];
        let mut add = |d: [f64; 3]| {
            for (a, b) in v.iter_mut().zip(d) {
                *a += b;
            }
        };
        for layer in &mut self.layers {
            match layer {
                LayerState::Constant { velocity, start, end } => {
                    if in_window(t_s, *start, *end) {
                        add(*velocity);
                    }
                }
                LayerState::Gust { start, duration, peak } => add(gust_velocity(t_s, *start, *duration, *peak)),
                LayerState::Dryden {
                    filters,
                    rng,
                    start,
                    end,
                } => {
                    let d = filters.step(rng.as_mut());
                    if in_window(t_s, *start, *end) {
                        add(d);
                    }
                }
            }
        }
        v
    }

    /// True when there is no layer (so callers can skip work).
    pub fn is_calm(&self) -> bool {
        self.layers.is_empty()
    }
}

/// Checks signs, orderings and the speed bound [`limits::MAX_WIND_SPEED_M_S`]; keys are
/// relative to the scenario, e.g. `wind.layers[1].duration_s`.
pub fn validate(cfg: &WindConfig) -> Checked {
    const MAX: f64 = limits::MAX_WIND_SPEED_M_S;
    for (i, layer) in cfg.layers.iter().enumerate() {
        let key = format!("wind.layers[{i}]");
        let k = |field: &str| format!("{key}.{field}");
        match layer {
            WindLayer::Constant {
                velocity_m_s,
                start_s,
                end_s,
            } => {
                check::norm_at_most(&k("velocity_m_s"), velocity_m_s, MAX, "m/s")?;
                check::window(&key, *start_s, *end_s)?;
            }
            WindLayer::Gust {
                start_s,
                duration_s,
                peak_m_s,
            } => {
                check::non_negative(k("start_s"), *start_s)?;
                check::positive(k("duration_s"), *duration_s)?;
                check::norm_at_most(&k("peak_m_s"), peak_m_s, MAX, "m/s")?;
            }
            WindLayer::Dryden {
                intensity_m_s,
                scale_length_m,
                wind_at_6m_m_s,
                altitude_m,
                airspeed_m_s,
                start_s,
                end_s,
            } => {
                match intensity_m_s {
                    Some(s) => check::each(&k("intensity_m_s"), s, |kk, x| {
                        check::non_negative_at_most(kk, x, MAX, "m/s")
                    })?,
                    None => check::positive_at_most(k("wind_at_6m_m_s"), *wind_at_6m_m_s, MAX, "m/s")
                        .map_err(|e| e.note("needed when intensity_m_s is not given"))?,
                }
                if let Some(l) = scale_length_m {
                    check::each(&k("scale_length_m"), l, check::positive)?;
                }
                if intensity_m_s.is_none() || scale_length_m.is_none() {
                    check::positive_at_most(k("altitude_m"), *altitude_m, dryden::MAX_ALTITUDE_M, "m").map_err(
                        |e| {
                            e.note(
                                "1000 ft, the low-altitude model: needed when intensity_m_s or scale_length_m is \
                                 not given",
                            )
                        },
                    )?;
                } else {
                    check::finite(k("altitude_m"), *altitude_m)?;
                }
                check::magnitude_at_most(k("wind_at_6m_m_s"), *wind_at_6m_m_s, MAX, "m/s")?;
                check::positive_at_most(k("airspeed_m_s"), *airspeed_m_s, MAX, "m/s")?;
                check::window(&key, *start_s, *end_s)?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
