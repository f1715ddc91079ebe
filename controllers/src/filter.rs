//! Small discrete-time filters.

/// First-order "dirty" derivative `y = s / (tau s + 1) x`, discretised with forward Euler.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirtyDerivative {
    tau_s: f64,
    state: Option<f64>,
}

impl DirtyDerivative {
    /// A filter with time constant `tau_s` (s). The first sample initialises it (output 0).
    pub fn new(tau_s: f64) -> Self {
        Self { tau_s, state: None }
    }

    /// Feeds the sample `x` taken `dt_s` after the previous one; returns the derivative estimate.
    pub fn update(&mut self, x: f64, dt_s: f64) -> f64 {
        let z = *self.state.get_or_insert(x);
        let y = (x - z) / self.tau_s;
        self.state = Some(z + dt_s * y);
        y
    }

    /// Forgets the past.
    pub fn reset(&mut self) {
        self.state = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivative_of_a_ramp_converges_to_its_slope() {
        let mut f = DirtyDerivative::new(0.05);
        let dt = 0.0025;
        let mut y = 0.0;
        for k in 0..2000 {
            y = f.update(3.0 * k as f64 * dt, dt);
        }
        assert!((y - 3.0).abs() < 1e-9, "{y}");
    }
}
