//! Gain synthesis of the fault observer (8), (9), (14) for any airframe, with a checked
//! certificate.
//!
//! # Which problem is solved, and why
//!
//! The paper's LMI (11) cannot hold as printed (`paper-notes.md`: the lone `G > 0` block, and
//! infeasibility for gamma = 2), so its appendix gains L0, K1 cannot be re-derived from it. What
//! the observer needs is that the joint estimation error of the augmented state (6) and of the
//! actuator fault decays, in discrete time at the control step at which (8) and (14) are
//! integrated. Per channel j (z, roll, pitch, yaw) the observer of (8) with the adaptive law
//! (14) is a linear observer of the four states `(x_j, v_j, f_bar_j, u_a_j)`:
//!
//! ```text
//! x' = v,   v' = b_j (u + u_a) + g,   f_bar' = 0,   u_a' = 0,
//! y = (x, v + T f_bar),   T = tp_scale,   b = (1, 1/I1, 1/I2, 1/I3)
//! ```
//!
//! with the gain `[L0 rows of x, v, f_bar; Gamma K1]` (4 x 2). Its error dynamics under forward
//! Euler at the step `dt` are `e+ = (I + dt A - dt L C) e`. We choose L as the steady-state
//! Kalman predictor gain of that discrete system: the discrete algebraic Riccati equation (DARE)
//! `P = Ad P Ad' - Ad P C' (C P C' + R)^-1 C P Ad' + Q` is solved with the structure-preserving
//! doubling algorithm. Its solution P is the Lyapunov matrix of Theorem 1's role: by the DARE,
//! `Acl P Acl' - P = -(Q + Ld R Ld') < 0`, so the error decays for any airframe and step.
//!
//! The weights are given in coordinates normalised by the observer bandwidth `omega` and by the
//! airframe's input gain b_j (time in 1/omega, the fault state in acceleration units `b u_a`),
//! where the problem is the same for every airframe: Q = diag(eps, eps, q_f, q_a),
//! R = diag(1, 1). The airframe enters through the similarity transform back to physical units
//! (the actuator row scales with 1/b_j = I_j), the control step through `omega dt`.
//!
//! # The certificate
//!
//! [`certify`] checks any gain set (synthesised or stored) on the assembled 16-state error
//! dynamics (12 observer states + 4 actuator-fault estimates): the continuous-time matrix is
//! Hurwitz, the forward-Euler matrix at `dt` has spectral radius below 1, and a discrete
//! Lyapunov matrix P (from `Acl' P Acl - P = -I`) is positive definite with a residual below
//! [`LYAPUNOV_TOL`].

use std::collections::HashMap;
use std::fmt::Write as _;
use std::sync::{Mutex, OnceLock};

use nalgebra::{DMatrix, SMatrix};

use crate::check::Invalid;
use crate::checks::positive_number;
use crate::error::ControllerError;
use crate::paper::observer::ObserverConfig;

type M4 = SMatrix<f64, 4, 4>;
type M2 = SMatrix<f64, 2, 2>;
type M24 = SMatrix<f64, 2, 4>;
type M42 = SMatrix<f64, 4, 2>;

/// Relative residual allowed for the DARE and the Lyapunov equation of the certificate.
pub const LYAPUNOV_TOL: f64 = 1e-8;

/// Design parameters of the observer synthesis (normalised; see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct ObserverDesign {
    /// Observer bandwidth omega, rad/s: the time unit of the normalised problem. The error
    /// poles scale with it.
    pub bandwidth_rad_s: f64,
    /// Normalised process-noise weight of the sensor-fault state (how fast a gyro fault may
    /// drift, relative to the measurement noise).
    pub q_sensor_fault: f64,
    /// Normalised process-noise weight of the actuator-fault state.
    pub q_actuator_fault: f64,
    /// Normalised weight of the position and rate states (small: the kinematics are exact).
    pub q_state: f64,
    /// Adaptation gain Gamma of (14) for every channel; K1 = (actuator rows of L) / Gamma.
    pub gamma: f64,
}

impl Default for ObserverDesign {
    fn default() -> Self {
        Self {
            bandwidth_rad_s: 20.0,
            q_sensor_fault: 1.0,
            q_actuator_fault: 1.0,
            q_state: 1e-4,
            gamma: 1.0,
        }
    }
}

impl ObserverDesign {
    fn check(&self) -> Result<(), ControllerError> {
        let fields = [
            ("design.observer.bandwidth_rad_s", self.bandwidth_rad_s),
            ("design.observer.q_sensor_fault", self.q_sensor_fault),
            ("design.observer.q_actuator_fault", self.q_actuator_fault),
            ("design.observer.q_state", self.q_state),
            ("design.observer.gamma", self.gamma),
        ];
        for (key, v) in fields {
            positive_number(key, v)?;
        }
        Ok(())
    }
}

/// Residual and iteration count of one channel's DARE.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelSolve {
    /// Doubling iterations.
    pub iterations: usize,
    /// ||DARE residual|| / ||P|| (Frobenius).
    pub residual: f64,
}

/// A synthesised observer gain set with the per-channel solver data.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthesisedGains {
    /// The gains in the observer's configuration format (kappa, delta, tp_scale as given).
    pub observer: ObserverConfig,
    /// Per channel (z, roll, pitch, yaw).
    pub channels: [ChannelSolve; 4],
}

/// Solves the filter DARE `P = A P A' - A P C' (C P C' + R)^-1 C P A' + Q` by doubling.
fn dare_filter(a: &M4, c: &M24, q: &M4, r: &M2) -> Option<(M4, usize)> {
    // Dual control form: X = F' X F - ... with F = A', B = C'.
    let r_inv = r.try_inverse()?;
    let mut ak = a.transpose();
    let mut gk = c.transpose() * r_inv * c;
    let mut hk = *q;
    for it in 1..=200 {
        let w = (M4::identity() + gk * hk).try_inverse()?;
        let a_next = ak * w * ak;
        let g_next = gk + ak * w * gk * ak.transpose();
        let h_next = hk + ak.transpose() * hk * w * ak;
        let change = (h_next - hk).norm() / h_next.norm().max(f64::MIN_POSITIVE);
        ak = a_next;
        gk = g_next;
        hk = h_next;
        if !hk.iter().all(|v| v.is_finite()) {
            return None;
        }
        if change < 1e-14 {
            return Some(((hk + hk.transpose()) * 0.5, it));
        }
    }
    None
}

fn synthesis_error(reason: String) -> ControllerError {
    Invalid::new("proposed.observer", reason).into()
}

/// Synthesises L0, K1 (= K2) and Gamma for input gains `b` = (1, 1/I1, 1/I2, 1/I3) at the
/// control step `dt_s`, with the fault-state scale `tp_scale` (see the module docs).
pub fn synthesise(
    b: [f64; 4],
    dt_s: f64,
    tp_scale: f64,
    design: &ObserverDesign,
) -> Result<SynthesisedGains, ControllerError> {
    design.check()?;
    for (j, v) in b.iter().enumerate() {
        if !(v.is_finite() && *v > 0.0) {
            return Err(synthesis_error(format!(
                "input gain b[{j}] = {v} (1 / inertia) must be positive and finite"
            )));
        }
    }
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(synthesis_error(format!("control step {dt_s} s must be positive")));
    }
    let w = design.bandwidth_rad_s;
    let h = w * dt_s;
    // Normalised continuous model: x' = v, v' = a, f' = 0, a' = 0; y = (x, v + f).
    let mut a_n = M4::zeros();
    a_n[(0, 1)] = 1.0;
    a_n[(1, 3)] = 1.0;
    let mut c_n = M24::zeros();
    c_n[(0, 0)] = 1.0;
    c_n[(1, 1)] = 1.0;
    c_n[(1, 2)] = 1.0;
    let ad = M4::identity() + a_n * h;
    let q = M4::from_diagonal(
        &[
            design.q_state,
            design.q_state,
            design.q_sensor_fault,
            design.q_actuator_fault,
        ]
        .into(),
    ) * h;
    let r = M2::identity() / h;
    let (p, iterations) = dare_filter(&ad, &c_n, &q, &r)
        .ok_or_else(|| synthesis_error("the Riccati iteration did not converge".into()))?;
    let s = c_n * p * c_n.transpose() + r;
    let s_inv = s
        .try_inverse()
        .ok_or_else(|| synthesis_error("singular innovation covariance".into()))?;
    let ld = ad * p * c_n.transpose() * s_inv;
    let resid = ad * p * ad.transpose() - ad * p * c_n.transpose() * s_inv * c_n * p * ad.transpose() + q - p;
    let residual = resid.norm() / p.norm();
    if residual > LYAPUNOV_TOL {
        return Err(synthesis_error(format!(
            "Riccati residual {residual:.3e} above {LYAPUNOV_TOL:e}"
        )));
    }
    let solve = ChannelSolve { iterations, residual };

    let mut cfg = ObserverConfig {
        l0: [[0.0; 8]; 12],
        k1: [[0.0; 8]; 4],
        k2: [[0.0; 8]; 4],
        gamma: [design.gamma; 4],
        tp_scale,
        ..ObserverConfig::default()
    };
    for (j, bj) in b.iter().enumerate() {
        // Physical = T normalised: x, v = x/w... see module docs: e = T e_n with
        // T = diag(1, w, w / tp_scale, w^2 / b), y = Ty y_n with Ty = diag(1, w).
        let t = [1.0, w, w / tp_scale, w * w / bj];
        let ty = [1.0, w];
        let l: M42 = M42::from_fn(|row, col| t[row] * ld[(row, col)] / ty[col] / dt_s);
        let rows = [j, 4 + j, 8 + j];
        for (k, row) in rows.iter().enumerate() {
            cfg.l0[*row][j] = l[(k, 0)];
            cfg.l0[*row][4 + j] = l[(k, 1)];
        }
        cfg.k1[j][j] = l[(3, 0)] / design.gamma;
        cfg.k1[j][4 + j] = l[(3, 1)] / design.gamma;
    }
    cfg.k2 = cfg.k1;
    Ok(SynthesisedGains {
        observer: cfg,
        channels: [solve; 4],
    })
}

/// Key of the gain cache: input gains, step and design, bit for bit.
type CacheKey = ([u64; 4], u64, u64, [u64; 5]);

fn cache() -> &'static Mutex<HashMap<CacheKey, SynthesisedGains>> {
    static CACHE: OnceLock<Mutex<HashMap<CacheKey, SynthesisedGains>>> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

/// [`synthesise`], computed once per (airframe input gains, step, design) in this process.
pub fn synthesise_cached(
    b: [f64; 4],
    dt_s: f64,
    tp_scale: f64,
    design: &ObserverDesign,
) -> Result<SynthesisedGains, ControllerError> {
    let key: CacheKey = (
        b.map(f64::to_bits),
        dt_s.to_bits(),
        tp_scale.to_bits(),
        [
            design.bandwidth_rad_s,
            design.q_sensor_fault,
            design.q_actuator_fault,
            design.q_state,
            design.gamma,
        ]
        .map(f64::to_bits),
    );
    if let Some(g) = cache().lock().ok().and_then(|c| c.get(&key).cloned()) {
        return Ok(g);
    }
    let g = synthesise(b, dt_s, tp_scale, design)?;
    if let Ok(mut c) = cache().lock() {
        c.insert(key, g.clone());
    }
    Ok(g)
}

/// The checks of one gain set on the assembled 16-state error dynamics.
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    /// Control step, s.
    pub dt_s: f64,
    /// Largest real part of the eigenvalues of the continuous error dynamics, 1/s.
    pub max_real_part: f64,
    /// Spectral radius of the forward-Euler error dynamics at `dt_s`.
    pub spectral_radius: f64,
    /// Smallest and largest eigenvalue of the discrete Lyapunov matrix P
    /// (`Acl' P Acl - P = -I`).
    pub p_eigen_range: [f64; 2],
    /// ||Acl' P Acl - P + I|| / ||P||.
    pub lyapunov_residual: f64,
    /// Continuous-time error poles, sorted by real part (re, im), 1/s.
    pub poles: Vec<(f64, f64)>,
}

impl Certificate {
    /// True when every check passes.
    pub fn passes(&self) -> bool {
        self.max_real_part < 0.0
            && self.spectral_radius < 1.0
            && self.p_eigen_range[0] > 0.0
            && self.lyapunov_residual <= LYAPUNOV_TOL
    }

    /// The certificate as text, one check per line with PASS or FAIL.
    pub fn report(&self) -> String {
        let mark = |ok: bool| if ok { "PASS" } else { "FAIL" };
        let mut s = String::new();
        let _ = writeln!(
            s,
            "[{}] continuous error dynamics Hurwitz: max Re(lambda) = {:.6e} 1/s < 0",
            mark(self.max_real_part < 0.0),
            self.max_real_part
        );
        let _ = writeln!(
            s,
            "[{}] forward Euler at dt = {} s stable: spectral radius = {:.9} < 1",
            mark(self.spectral_radius < 1.0),
            self.dt_s,
            self.spectral_radius
        );
        let _ = writeln!(
            s,
            "[{}] Lyapunov P = P' > 0 (Acl' P Acl - P = -I): eig(P) in [{:.6e}, {:.6e}]",
            mark(self.p_eigen_range[0] > 0.0),
            self.p_eigen_range[0],
            self.p_eigen_range[1]
        );
        let _ = writeln!(
            s,
            "[{}] Lyapunov residual {:.3e} <= {:e}",
            mark(self.lyapunov_residual <= LYAPUNOV_TOL),
            self.lyapunov_residual,
            LYAPUNOV_TOL
        );
        let poles: Vec<String> = self
            .poles
            .iter()
            .map(|(re, im)| {
                if im.abs() < 1e-9 {
                    format!("{re:.4}")
                } else {
                    format!("{re:.4}{im:+.4}i")
                }
            })
            .collect();
        let _ = writeln!(s, "error poles (1/s): {}", poles.join(", "));
        let _ = writeln!(s, "certificate: {}", if self.passes() { "PASS" } else { "FAIL" });
        s
    }
}

/// The continuous 16-state error matrix of (8), (14) (linear part; g and the inert v term of
/// (9) left out): states 0..12 the augmented state (6), 12..16 the actuator-fault estimates.
pub fn error_dynamics(cfg: &ObserverConfig, b: [f64; 4]) -> DMatrix<f64> {
    let mut c = DMatrix::<f64>::zeros(8, 12);
    for j in 0..8 {
        c[(j, j)] = 1.0;
    }
    for j in 0..4 {
        c[(4 + j, 8 + j)] = cfg.tp_scale;
    }
    let l0 = DMatrix::from_fn(12, 8, |r, k| cfg.l0[r][k]);
    let k1 = DMatrix::from_fn(4, 8, |r, k| cfg.k1[r][k] * cfg.gamma[r]);
    let mut m = DMatrix::<f64>::zeros(16, 16);
    for j in 0..4 {
        m[(j, 4 + j)] = 1.0;
        m[(4 + j, 12 + j)] = b[j];
    }
    let lc = &l0 * &c;
    let kc = &k1 * &c;
    for r in 0..12 {
        for k in 0..12 {
            m[(r, k)] -= lc[(r, k)];
        }
    }
    for r in 0..4 {
        for k in 0..12 {
            m[(12 + r, k)] -= kc[(r, k)];
        }
    }
    m
}

/// Checks a gain set for input gains `b` at the step `dt_s` (see the module docs).
pub fn certify(cfg: &ObserverConfig, b: [f64; 4], dt_s: f64) -> Certificate {
    let ac = error_dynamics(cfg, b);
    let n = ac.nrows();
    let mut poles: Vec<(f64, f64)> = ac.complex_eigenvalues().iter().map(|z| (z.re, z.im)).collect();
    poles.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let max_real_part = poles.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max);
    let ad = DMatrix::<f64>::identity(n, n) + &ac * dt_s;
    let spectral_radius = ad.complex_eigenvalues().iter().map(|z| z.norm()).fold(0.0, f64::max);
    // Discrete Lyapunov Ad' P Ad - P = -I, by Kronecker: (Ad' (x) Ad' - I) vec P = -vec I.
    let adt = ad.transpose();
    let kron = adt.kronecker(&adt) - DMatrix::<f64>::identity(n * n, n * n);
    let rhs = -DMatrix::<f64>::identity(n, n).reshape_generic(nalgebra::Dyn(n * n), nalgebra::Const::<1>);
    let (p_eigen_range, lyapunov_residual) = match kron.lu().solve(&rhs) {
        Some(v) => {
            let p = v.reshape_generic(nalgebra::Dyn(n), nalgebra::Dyn(n));
            let p = (&p + p.transpose()) * 0.5;
            let res = (&adt * &p * &ad - &p + DMatrix::<f64>::identity(n, n)).norm() / p.norm();
            let eig = p.clone().symmetric_eigenvalues();
            let lo = eig.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = eig.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            ([lo, hi], res)
        }
        None => ([f64::NAN, f64::NAN], f64::INFINITY),
    };
    Certificate {
        dt_s,
        max_real_part,
        spectral_radius,
        p_eigen_range,
        lyapunov_residual,
        poles,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::model;
    use crate::types::AirframeInfo;

    #[test]
    fn the_published_gains_pass_the_certificate_at_the_paper_step() {
        let b = model::input_gains(&AirframeInfo::paper());
        let c = certify(&ObserverConfig::default(), b, 0.0025);
        assert!(c.passes(), "{}", c.report());
    }

    #[test]
    fn synthesised_gains_pass_for_small_and_large_airframes() {
        for inertia in [[1.4e-5, 1.4e-5, 2.17e-5], [0.004, 0.004, 0.0084], [0.08, 0.08, 0.15]] {
            for dt in [0.0025, 0.002, 0.01] {
                let b = [1.0, 1.0 / inertia[0], 1.0 / inertia[1], 1.0 / inertia[2]];
                let g = synthesise(b, dt, 150.0, &ObserverDesign::default()).expect("synthesis");
                let c = certify(&g.observer, b, dt);
                assert!(c.passes(), "I = {inertia:?}, dt = {dt}: {}", c.report());
                // The normalised design puts the slowest pole near the bandwidth's scale.
                let slow = c.poles.iter().map(|p| -p.0).fold(f64::INFINITY, f64::min);
                assert!(slow > 1.0 && slow < 100.0, "slowest pole {slow}");
            }
        }
    }

    #[test]
    fn a_destabilising_gain_fails_the_certificate() {
        let b = model::input_gains(&AirframeInfo::paper());
        let mut cfg = ObserverConfig::default();
        for row in &mut cfg.k1 {
            for v in row.iter_mut() {
                *v = -*v;
            }
        }
        assert!(!certify(&cfg, b, 0.0025).passes());
        // The paper's gains on a 27 g airframe (b 285 times larger): unstable at 400 Hz.
        let cf = [1.0, 1.0 / 1.4e-5, 1.0 / 1.4e-5, 1.0 / 2.17e-5];
        assert!(!certify(&ObserverConfig::default(), cf, 0.0025).passes());
    }
}
