//! Gaussian radial-basis-function network of eqs. (30), (31) with the adaptive law (33).

use serde::{Deserialize, Serialize};

/// Gaussian RBF network (31) with adaptation (33); paper-notes fills the missing values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct RbfConfig {
    /// Centres c_j; node j sits at r_j = (c_j, c_j) in the (e, e_dot) plane.
    pub centers: Vec<f64>,
    /// Width sigma_j^2 (same for every node).
    pub sigma_sq: f64,
    /// Adaptation gain gamma_i per channel.
    pub gamma: [f64; 4],
}

impl Default for RbfConfig {
    fn default() -> Self {
        Self {
            centers: vec![-1.0, -0.5, 0.0, 0.5, 1.0],
            sigma_sq: 7.5,
            gamma: [2.0; 4],
        }
    }
}

/// Per-channel RBF approximator `g_i ~ W_i^T X_i(mu)`, `mu = (e_i, e_dot_i)`, node j centred at
/// `(c_j, c_j)`, `X_ij = exp(-|mu - r_j|^2 / sigma^2)`, adapted by `W_dot = -gamma s X`.
#[derive(Debug, Clone)]
pub struct RbfNetwork {
    centers: Vec<f64>,
    inv_sigma_sq: f64,
    gamma: [f64; 4],
    weights: [Vec<f64>; 4],
    basis: [Vec<f64>; 4],
    /// For equally spaced centres c_j = c_0 + j h: (h, q_j = exp(-2h(2c_0 + (2j+1)h)/sigma^2)),
    /// so that X_{j+1} = X_j exp(2 h (e + e_dot) / sigma^2) q_j (two exponentials per channel
    /// instead of one per node).
    uniform: Option<(f64, Vec<f64>)>,
}

/// Spacing of the centres when they are equally spaced (relative tolerance 1e-12).
fn uniform_spacing(c: &[f64]) -> Option<f64> {
    let h = (c.len() >= 2).then(|| c[1] - c[0])?;
    let scale = c.iter().fold(1.0f64, |a, v| a.max(v.abs()));
    c.windows(2)
        .all(|w| ((w[1] - w[0]) - h).abs() <= 1e-12 * scale)
        .then_some(h)
}

impl RbfNetwork {
    /// A network with zero weights.
    pub fn new(cfg: &RbfConfig) -> Self {
        let n = cfg.centers.len();
        let uniform = uniform_spacing(&cfg.centers).map(|h| {
            let c0 = cfg.centers[0];
            let q = (0..n.saturating_sub(1))
                .map(|j| (-2.0 * h * (2.0 * c0 + (2 * j + 1) as f64 * h) / cfg.sigma_sq).exp())
                .collect();
            (h, q)
        });
        Self {
            uniform,
            centers: cfg.centers.clone(),
            inv_sigma_sq: 1.0 / cfg.sigma_sq,
            gamma: cfg.gamma,
            weights: std::array::from_fn(|_| vec![0.0; n]),
            basis: std::array::from_fn(|_| vec![0.0; n]),
        }
    }

    /// Evaluates the basis of channel `i` at (e, e_dot) and returns the output W_i^T X_i.
    pub fn evaluate(&mut self, i: usize, e: f64, e_dot: f64) -> f64 {
        let c0 = self.centers[0];
        let d2_0 = (e - c0) * (e - c0) + (e_dot - c0) * (e_dot - c0);
        let fast = self.uniform.as_ref().and_then(|(h, q)| {
            let step = 2.0 * h * (e + e_dot) * self.inv_sigma_sq;
            // Far from the centres the recurrence would underflow or overflow: use the direct form.
            (d2_0 * self.inv_sigma_sq < 600.0 && step.abs() < 600.0).then(|| (step.exp(), q))
        });
        if let Some((r, q)) = fast {
            let mut x = (-d2_0 * self.inv_sigma_sq).exp();
            for j in 0..self.centers.len() {
                if j > 0 {
                    x *= r * q[j - 1];
                }
                self.basis[i][j] = x;
            }
        } else {
            for (j, c) in self.centers.iter().enumerate() {
                let d2 = (e - c) * (e - c) + (e_dot - c) * (e_dot - c);
                self.basis[i][j] = (-d2 * self.inv_sigma_sq).exp();
            }
        }
        self.weights[i].iter().zip(&self.basis[i]).map(|(w, x)| w * x).sum()
    }

    /// Applies (33) for channel `i` over `dt_s` with the basis of the last evaluation.
    pub fn adapt(&mut self, i: usize, s: f64, dt_s: f64) {
        let k = -self.gamma[i] * s * dt_s;
        for (w, x) in self.weights[i].iter_mut().zip(&self.basis[i]) {
            *w += k * x;
        }
    }

    /// The weights of channel `i`.
    pub fn weights(&self, i: usize) -> &[f64] {
        &self.weights[i]
    }

    /// Zeroes the weights.
    pub fn reset(&mut self) {
        for w in &mut self.weights {
            w.iter_mut().for_each(|x| *x = 0.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_peaks_at_a_centre_and_adaptation_follows_minus_gamma_s_x() {
        let mut net = RbfNetwork::new(&RbfConfig::default());
        assert_eq!(net.evaluate(0, 0.5, 0.5), 0.0);
        let x_at_centre = net.basis[0][3];
        assert_eq!(x_at_centre, 1.0);
        net.adapt(0, 0.1, 0.01);
        // W_3 = -2 * 0.1 * 0.01 * 1
        assert!((net.weights(0)[3] + 0.002).abs() < 1e-15);
        // node 0 at (-1,-1): distance^2 = 4.5 -> exp(-0.6)
        assert!((net.weights(0)[0] + 0.002 * (-0.6f64).exp()).abs() < 1e-15);
    }

    /// The two-exponential recurrence equals the direct Gaussian, near and far from the centres.
    #[test]
    fn recurrence_matches_the_direct_basis() {
        let cfg = RbfConfig::default();
        let mut net = RbfNetwork::new(&cfg);
        assert!(net.uniform.is_some());
        for (e, ed) in [(0.0, 0.0), (0.3, -2.0), (-1.7, 4.0), (40.0, 45.0), (1e4, -3.0)] {
            net.evaluate(0, e, ed);
            for (j, c) in cfg.centers.iter().enumerate() {
                let direct = (-((e - c) * (e - c) + (ed - c) * (ed - c)) / cfg.sigma_sq).exp();
                let got = net.basis[0][j];
                assert!(
                    (got - direct).abs() <= 1e-13 * direct.max(1e-300),
                    "({e}, {ed}) node {j}: {got} vs {direct}"
                );
            }
        }
    }
}
