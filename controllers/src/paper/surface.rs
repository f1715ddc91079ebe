//! The integral terminal sliding surface of eq. (27).

use serde::{Deserialize, Serialize};

/// Sliding surface (27): `s = e_dot + k1 e + k2 int(|e|^(q/p) sgn e)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct SurfaceConfig {
    /// k1 per channel, 1/s.
    pub k1: [f64; 4],
    /// k2 per channel.
    pub k2: [f64; 4],
    /// Numerator q of the terminal exponent (odd, q < p).
    pub q: u32,
    /// Denominator p of the terminal exponent (odd).
    pub p: u32,
}

impl Default for SurfaceConfig {
    fn default() -> Self {
        Self {
            k1: [25.0; 4],
            k2: [0.1; 4],
            q: 3,
            p: 15,
        }
    }
}

/// `|x|^a sgn(x)` (the paper's `x^[a]`).
#[inline]
pub fn sig_pow(x: f64, a: f64) -> f64 {
    if x == 0.0 { 0.0 } else { x.abs().powf(a).copysign(x) }
}

/// `(|x|^a sgn(x), |x|^b sgn(x))` with one logarithm (the double reaching law of (32)).
#[inline]
pub fn sig_pow_pair(x: f64, a: f64, b: f64) -> (f64, f64) {
    if x == 0.0 {
        return (0.0, 0.0);
    }
    let l = x.abs().ln();
    ((a * l).exp().copysign(x), (b * l).exp().copysign(x))
}

/// Value of the surface at one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SurfaceValue {
    /// s_i per channel.
    pub s: [f64; 4],
    /// e_i^[q/p] per channel (the integrand, also a term of (32)).
    pub e_pow: [f64; 4],
}

/// `s_i = e_dot_i + k1_i e_i + k2_i int_0^t e_i^[q/p] dt` for the four channels. The integral
/// is advanced with forward Euler by [`TerminalSurface::integrate`] after the control is formed.
#[derive(Debug, Clone)]
pub struct TerminalSurface {
    k1: [f64; 4],
    k2: [f64; 4],
    exponent: f64,
    integral: [f64; 4],
}

impl TerminalSurface {
    /// A surface with zero integral.
    pub fn new(cfg: &SurfaceConfig) -> Self {
        Self {
            k1: cfg.k1,
            k2: cfg.k2,
            exponent: f64::from(cfg.q) / f64::from(cfg.p),
            integral: [0.0; 4],
        }
    }

    /// k1 per channel.
    pub fn k1(&self) -> [f64; 4] {
        self.k1
    }

    /// k2 per channel.
    pub fn k2(&self) -> [f64; 4] {
        self.k2
    }

    /// Evaluates s for tracking errors `e` and their derivatives `e_dot`.
    pub fn evaluate(&self, e: [f64; 4], e_dot: [f64; 4]) -> SurfaceValue {
        let mut v = SurfaceValue::default();
        for i in 0..4 {
            v.e_pow[i] = sig_pow(e[i], self.exponent);
            v.s[i] = e_dot[i] + self.k1[i] * e[i] + self.k2[i] * self.integral[i];
        }
        v
    }

    /// Advances the integral by `dt_s` with the integrand of the last evaluation.
    pub fn integrate(&mut self, value: &SurfaceValue, dt_s: f64) {
        for i in 0..4 {
            self.integral[i] += dt_s * value.e_pow[i];
        }
    }

    /// Zeroes the integral.
    pub fn reset(&mut self) {
        self.integral = [0.0; 4];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sig_pow_is_odd_and_matches_powf() {
        assert_eq!(sig_pow(0.0, 0.2), 0.0);
        assert!((sig_pow(0.5, 0.2) - 0.5f64.powf(0.2)).abs() < 1e-15);
        assert_eq!(sig_pow(-0.5, 0.2), -sig_pow(0.5, 0.2));
        let (a, b) = sig_pow_pair(-0.3, 1.2, 0.6);
        assert!((a + 0.3f64.powf(1.2)).abs() < 1e-15 && (b + 0.3f64.powf(0.6)).abs() < 1e-15);
        assert_eq!(sig_pow_pair(0.0, 1.2, 0.6), (0.0, 0.0));
    }

    #[test]
    fn integral_accumulates_the_terminal_power_of_the_error() {
        let mut s = TerminalSurface::new(&SurfaceConfig::default());
        let e = [0.032, 0.0, 0.0, 0.0]; // 0.032^(1/5) = 0.5027...
        for _ in 0..400 {
            let v = s.evaluate(e, [0.0; 4]);
            s.integrate(&v, 0.0025);
        }
        let v = s.evaluate(e, [0.0; 4]);
        let expect = 25.0 * 0.032 + 0.1 * 1.0 * 0.032f64.powf(0.2);
        assert!((v.s[0] - expect).abs() < 1e-12, "{} vs {expect}", v.s[0]);
    }
}
