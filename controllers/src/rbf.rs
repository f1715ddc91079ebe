//! Gaussian radial-basis-function network of eqs. (30), (31) with the adaptive law (33).

use crate::config::RbfConfig;

/// Per-channel RBF approximator `g_i ~ W_i^T X_i(mu)`, `mu = (e_i, e_dot_i)`, node j centred at
/// `(c_j, c_j)`, `X_ij = exp(-|mu - r_j|^2 / sigma^2)`, adapted by `W_dot = -gamma s X`.
#[derive(Debug, Clone)]
pub struct RbfNetwork {
    centers: Vec<f64>,
    inv_sigma_sq: f64,
    gamma: [f64; 4],
    weights: [Vec<f64>; 4],
    basis: [Vec<f64>; 4],
}

impl RbfNetwork {
    /// A network with zero weights.
    pub fn new(cfg: &RbfConfig) -> Self {
        let n = cfg.centers.len();
        Self {
            centers: cfg.centers.clone(),
            inv_sigma_sq: 1.0 / cfg.sigma_sq,
            gamma: cfg.gamma,
            weights: std::array::from_fn(|_| vec![0.0; n]),
            basis: std::array::from_fn(|_| vec![0.0; n]),
        }
    }

    /// Evaluates the basis of channel `i` at (e, e_dot) and returns the output W_i^T X_i.
    pub fn evaluate(&mut self, i: usize, e: f64, e_dot: f64) -> f64 {
        let mut y = 0.0;
        for (j, c) in self.centers.iter().enumerate() {
            let d2 = (e - c) * (e - c) + (e_dot - c) * (e_dot - c);
            let x = (-d2 * self.inv_sigma_sq).exp();
            self.basis[i][j] = x;
            y += self.weights[i][j] * x;
        }
        y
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
}
