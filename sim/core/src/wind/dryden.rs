//! Dryden turbulence: the low-altitude parameters of MIL-F-8785C / MIL-HDBK-1797 and the
//! exactly discretized shaping filters.
//!
//! # Shaping filters
//!
//! Driven by unit white noise, the continuous filters of MIL-HDBK-1797 are
//!
//! ```text
//! H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u / V) s)
//! H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v / V) s) / (1 + (L_v / V) s)^2
//! H_w(s) = sigma_w sqrt(L_w / (pi V)) (1 + sqrt(3) (L_w / V) s) / (1 + (L_w / V) s)^2
//! ```
//!
//! with stationary output variances sigma_u^2, sigma_v^2, sigma_w^2 (the integral of
//! |H(j omega)|^2 over omega in [0, inf) is sigma^2 for each).
//!
//! # Discretization
//!
//! Both filters are sampled *exactly*: the state moves with the matrix exponential over one step
//! and the noise added per step has exactly the covariance the continuous white noise builds up
//! over that step, so the samples are those of the continuous process at t_k = k dt, and the
//! output variance is sigma^2 for any dt (no small-dt approximation). Time is normalized by the
//! filter's time constant T = L / V (h = dt / T), which makes the states dimensionless with unit
//! scale.
//!
//! - Longitudinal (first order, an Ornstein-Uhlenbeck process): `x_{k+1} = a x_k + sqrt(1 - a^2)
//!   n_k`, `a = exp(-h)`, output `sigma_u x_k`, n_k ~ N(0, 1).
//! - Lateral and vertical (second order): in normalized time, `x2' = -x2 + w`, `x1' = -x1 + x2`
//!   (w unit-intensity white noise), output `sigma ((1 - sqrt(3)) x1 + sqrt(3) x2)`, whose
//!   transfer function is proportional to `(1 + sqrt(3) s) / (1 + s)^2`. The stationary covariance
//!   is `P = [[1/4, 1/4], [1/4, 1/2]]` and the output variance `c P c^T = 1` for
//!   `c = [1 - sqrt(3), sqrt(3)]`, so the output has variance sigma^2. Per step,
//!   `Phi = exp(-h) [[1, h], [0, 1]]` and `Q = int_0^h exp(-2 tau) [[tau^2, tau], [tau, 1]] dtau`,
//!   evaluated in closed form without cancellation for small h (series of the incomplete gamma
//!   function); the noise is `chol(Q) [z1, z2]`.
//!
//! The states start from the stationary distribution, so the output is stationary from the first
//! sample (no start-up transient over a few T).

use rand::Rng;
use rand_distr::StandardNormal;

/// One foot, m.
pub const FT_M: f64 = 0.3048;

/// Lowest altitude of the low-altitude model, m (about 10 ft; lower altitudes are clamped).
pub const MIN_ALTITUDE_M: f64 = 3.0;

/// Highest altitude of the low-altitude model, m (1000 ft).
pub const MAX_ALTITUDE_M: f64 = 1000.0 * FT_M;

/// `0.177 + 0.000823 h` with h in ft (the altitude clamped to [`MIN_ALTITUDE_M`]).
fn low_altitude_factor(altitude_m: f64) -> f64 {
    let h_ft = altitude_m.max(MIN_ALTITUDE_M) / FT_M;
    0.177 + 0.000823 * h_ft
}

/// Turbulence intensities (sigma_u, sigma_v, sigma_w), m/s, of the low-altitude model.
///
/// MIL-F-8785C / MIL-HDBK-1797 (h < 1000 ft): `sigma_w = 0.1 W20`,
/// `sigma_u / sigma_w = sigma_v / sigma_w = 1 / (0.177 + 0.000823 h)^0.4`, h in ft, where W20 is
/// the wind speed at 20 ft (6 m). The ratios are dimensionless, so the sigmas come out in the unit
/// of W20 (here m/s); only h is converted to feet. The altitude is clamped to
/// [`MIN_ALTITUDE_M`].
pub fn low_altitude_intensity(wind_at_6m_m_s: f64, altitude_m: f64) -> [f64; 3] {
    let sigma_w = 0.1 * wind_at_6m_m_s;
    let sigma_uv = sigma_w / low_altitude_factor(altitude_m).powf(0.4);
    [sigma_uv, sigma_uv, sigma_w]
}

/// Turbulence scale lengths (L_u, L_v, L_w), m, of the low-altitude model.
///
/// MIL-F-8785C / MIL-HDBK-1797 (h < 1000 ft): `L_w = h`, `L_u = L_v = h / (0.177 + 0.000823
/// h)^1.2`, with h and L in ft. In metres: `L_u = h_m / (0.177 + 0.000823 h_m / 0.3048)^1.2` (the
/// factor is dimensionless once h is in ft, so L scales with h in any unit). The altitude is
/// clamped to [`MIN_ALTITUDE_M`].
pub fn low_altitude_scale_length(altitude_m: f64) -> [f64; 3] {
    let h = altitude_m.max(MIN_ALTITUDE_M);
    let l_uv = h / low_altitude_factor(altitude_m).powf(1.2);
    [l_uv, l_uv, h]
}

/// `e^{-x} sum_{k > n} x^k / k!` (the regularized lower incomplete gamma function P(n + 1, x)),
/// accurate for small x.
fn gamma_tail(n: u32, x: f64) -> f64 {
    if x < 1.0 {
        let mut term = 1.0;
        for k in 1..=n {
            term *= x / f64::from(k);
        }
        let mut sum = 0.0;
        for k in (n + 1)..(n + 60) {
            term *= x / f64::from(k);
            sum += term;
            if term < 1e-18 * sum {
                break;
            }
        }
        (-x).exp() * sum
    } else {
        let mut term = 1.0;
        let mut head = 1.0;
        for k in 1..=n {
            term *= x / f64::from(k);
            head += term;
        }
        1.0 - (-x).exp() * head
    }
}

/// `int_0^h tau^n e^{-2 tau} dtau = n! / 2^{n+1} P(n + 1, 2 h)`.
fn exp_moment(n: u32, h: f64) -> f64 {
    let fact: f64 = (1..=n).map(f64::from).product();
    fact / 2f64.powi(n as i32 + 1) * gamma_tail(n, 2.0 * h)
}

/// Per-step covariance `[Q11, Q12, Q22]` of the normalized second-order filter over a normalized
/// step h.
pub(crate) fn second_order_noise_covariance(h: f64) -> [f64; 3] {
    [exp_moment(2, h), exp_moment(1, h), exp_moment(0, h)]
}

/// Exactly sampled first-order (longitudinal) filter, normalized to unit variance.
#[derive(Debug, Clone)]
struct FirstOrder {
    a: f64,
    b: f64,
    x: f64,
}

impl FirstOrder {
    fn new(h: f64, rng: &mut impl Rng) -> Self {
        let a = (-h).exp();
        // sqrt(1 - a^2) without cancellation for small h.
        let b = (-(-2.0 * h).exp_m1()).sqrt();
        Self {
            a,
            b,
            x: rng.sample(StandardNormal),
        }
    }

    fn step(&mut self, rng: &mut impl Rng) -> f64 {
        let n: f64 = rng.sample(StandardNormal);
        self.x = self.a * self.x + self.b * n;
        self.x
    }
}

/// Exactly sampled second-order (lateral, vertical) filter, normalized to unit output variance.
#[derive(Debug, Clone)]
struct SecondOrder {
    /// exp(-h).
    e: f64,
    /// exp(-h) h.
    eh: f64,
    /// Cholesky factor of the step noise: x2 += l22 z1, x1 += l12 z1 + l11 z2.
    l22: f64,
    l12: f64,
    l11: f64,
    x1: f64,
    x2: f64,
}

const SQRT_3: f64 = 1.732_050_807_568_877_2;

impl SecondOrder {
    fn new(h: f64, rng: &mut impl Rng) -> Self {
        let [q11, q12, q22] = second_order_noise_covariance(h);
        let l22 = q22.sqrt();
        let l12 = q12 / l22;
        let l11 = (q11 - l12 * l12).max(0.0).sqrt();
        // Stationary start: P = [[1/4, 1/4], [1/4, 1/2]] = L L^T with the same pivoting.
        let z1: f64 = rng.sample(StandardNormal);
        let z2: f64 = rng.sample(StandardNormal);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        Self {
            e: (-h).exp(),
            eh: (-h).exp() * h,
            l22,
            l12,
            l11,
            x1: 0.5 * s * z1 + (0.125f64).sqrt() * z2,
            x2: s * z1,
        }
    }

    fn output(&self) -> f64 {
        (1.0 - SQRT_3) * self.x1 + SQRT_3 * self.x2
    }

    fn step(&mut self, rng: &mut impl Rng) -> f64 {
        let z1: f64 = rng.sample(StandardNormal);
        let z2: f64 = rng.sample(StandardNormal);
        let x1 = self.e * self.x1 + self.eh * self.x2 + self.l12 * z1 + self.l11 * z2;
        let x2 = self.e * self.x2 + self.l22 * z1;
        self.x1 = x1;
        self.x2 = x2;
        self.output()
    }
}

/// The three exactly sampled Dryden filters of one layer (world x, y, z).
#[derive(Debug, Clone)]
pub(crate) struct DrydenFilters {
    sigma: [f64; 3],
    u: FirstOrder,
    v: SecondOrder,
    w: SecondOrder,
}

impl DrydenFilters {
    /// Filters for intensities `sigma` (m/s), scale lengths `scale` (m, > 0), mean airspeed V
    /// (m/s, > 0) and step `dt_s`; the initial states are drawn from `rng` (stationary).
    pub(crate) fn new(sigma: [f64; 3], scale: [f64; 3], airspeed_m_s: f64, dt_s: f64, rng: &mut impl Rng) -> Self {
        let h = |l: f64| dt_s * airspeed_m_s / l;
        Self {
            sigma,
            u: FirstOrder::new(h(scale[0]), rng),
            v: SecondOrder::new(h(scale[1]), rng),
            w: SecondOrder::new(h(scale[2]), rng),
        }
    }

    /// Advances one step (always five normal draws, in the order u, v, v, w, w) and returns the
    /// turbulence velocity, m/s.
    pub(crate) fn step(&mut self, rng: &mut impl Rng) -> [f64; 3] {
        let u = self.u.step(rng);
        let v = self.v.step(rng);
        let w = self.w.step(rng);
        [self.sigma[0] * u, self.sigma[1] * v, self.sigma[2] * w]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Q by a fine midpoint rule of the defining integral.
    fn q_numeric(h: f64) -> [f64; 3] {
        let n = 200_000;
        let d = h / n as f64;
        let mut q = [0.0; 3];
        for i in 0..n {
            let t = (i as f64 + 0.5) * d;
            let e = (-2.0 * t).exp() * d;
            q[0] += t * t * e;
            q[1] += t * e;
            q[2] += e;
        }
        q
    }

    #[test]
    fn step_noise_covariance_matches_the_integral_and_keeps_the_variance_stationary() {
        for h in [1e-6, 1e-3, 0.3, 0.999, 1.0, 2.5, 40.0] {
            let q = second_order_noise_covariance(h);
            if h <= 2.5 {
                let qn = q_numeric(h);
                for i in 0..3 {
                    assert!(
                        (q[i] - qn[i]).abs() <= 1e-8 * qn[i],
                        "h = {h}, Q[{i}] = {} vs {}",
                        q[i],
                        qn[i]
                    );
                }
            }
            // Stationarity: P = Phi P Phi^T + Q with P = [[1/4, 1/4], [1/4, 1/2]].
            let (e, eh) = ((-h).exp(), (-h).exp() * h);
            let phi = [[e, eh], [0.0, e]];
            let p = [[0.25, 0.25], [0.25, 0.5]];
            let mut fpf = [[0.0; 2]; 2];
            for (i, row) in fpf.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    for k in 0..2 {
                        for l in 0..2 {
                            *v += phi[i][k] * p[k][l] * phi[j][l];
                        }
                    }
                }
            }
            assert!((fpf[0][0] + q[0] - 0.25).abs() < 1e-14, "h = {h}");
            assert!((fpf[0][1] + q[1] - 0.25).abs() < 1e-14, "h = {h}");
            assert!((fpf[1][1] + q[2] - 0.5).abs() < 1e-14, "h = {h}");
        }
        // Small-step limits: Q11 ~ h^3/3, Q12 ~ h^2/2, Q22 ~ h (relative accuracy kept).
        let h = 1e-7;
        let q = second_order_noise_covariance(h);
        assert!((q[0] / (h * h * h / 3.0) - 1.0).abs() < 1e-6);
        assert!((q[1] / (h * h / 2.0) - 1.0).abs() < 1e-6);
        assert!((q[2] / h - 1.0).abs() < 1e-6);
    }
}
