//! The baseline ITSMC (the paper's "compared method", ref. 33, as paper-notes defines it).

use serde::{Deserialize, Serialize};

use crate::allocation::OutputStage;
use crate::controller::Controller;
use crate::error::ControllerError;
use crate::frames::wrap_pi;
use crate::paper::ItsmcConfig;
use crate::paper::model;
use crate::paper::position::OuterLoop;
use crate::paper::proposed::channels;
use crate::paper::surface::{TerminalSurface, sig_pow};
use crate::types::{Command, ControlInput};

/// Baseline ITSMC (the paper's "compared method", ref. 33, as defined in paper-notes): the
/// surface (27), a single reaching law `lambda s + h2 |s|^beta sgn(s)`, a nominal equivalent
/// control on the measured signals; no RBF, no fault estimation, no compensation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct BaselineConfig {
    /// Linear reaching gain lambda per channel.
    pub lambda: [f64; 4],
    /// Gain h2 of the |s|^beta reaching term.
    pub h2: [f64; 4],
    /// Exponent 0 < beta < 1.
    pub beta: f64,
    /// Saturate the wrench against the rotors' speeds with roll/pitch torque first, then
    /// thrust, then yaw ([`crate::allocation`]); false: the paper's box clamp only. The same
    /// output stage as the proposed controller's, so that the two differ only in their laws.
    pub attitude_priority: bool,
}

impl Default for BaselineConfig {
    fn default() -> Self {
        Self {
            lambda: [1.0; 4],
            h2: [10.0; 4],
            beta: 0.6,
            attitude_priority: true,
        }
    }
}

const TELEMETRY: [&str; 4] = ["s_z[m/s]", "s_roll[rad/s]", "s_pitch[rad/s]", "s_yaw[rad/s]"];

/// Integral terminal sliding mode control with the surface (27), a single reaching law
/// `lambda s + h2 |s|^beta sgn(s)` and a nominal equivalent control whose coupling terms g(x)
/// are evaluated on the measured (possibly faulty) signals. No fault estimation.
#[derive(Debug, Clone)]
pub struct BaselineItsmc {
    cfg: BaselineConfig,
    outer: OuterLoop,
    surface: TerminalSurface,
    last_wrench: Option<[f64; 4]>,
    s: [f64; 4],
    attitude_ref: [f64; 3],
    output: OutputStage,
}

impl BaselineItsmc {
    /// Builds the controller from a validated configuration.
    pub fn new(cfg: &ItsmcConfig) -> Self {
        Self {
            cfg: cfg.baseline.clone(),
            outer: OuterLoop::new(&cfg.position, &cfg.reference),
            surface: TerminalSurface::new(&cfg.surface),
            last_wrench: None,
            s: [0.0; 4],
            attitude_ref: [0.0; 3],
            output: OutputStage::default(),
        }
    }
}

impl Controller for BaselineItsmc {
    fn name(&self) -> &str {
        "baseline"
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControllerError> {
        let af = input.airframe;
        let dt = input.dt_s;
        let meas = input.measurement;
        let last = input
            .applied_wrench
            .or(self.last_wrench)
            .unwrap_or([af.weight_n(), 0.0, 0.0, 0.0]);
        let r = self.outer.update(meas, input.reference, last[0], af, dt);
        self.attitude_ref = [r.value[1], r.value[2], r.value[3]];
        let (x1, rates) = channels(meas);
        let mut e: [f64; 4] = std::array::from_fn(|i| r.value[i] - x1[i]);
        // The yaw error the short way round (the measured yaw wraps at +-pi).
        e[3] = wrap_pi(e[3]);
        let e_dot: [f64; 4] = std::array::from_fn(|i| r.rate[i] - rates[i]);
        let sv = self.surface.evaluate(e, e_dot);
        let g = model::coupling(
            [x1[1], x1[2]],
            rates,
            last[0],
            self.output.residual_rotor_speed_rad_s(af, last),
            af,
        );
        let b = model::input_gains(af);
        let (k1, k2) = (self.surface.k1(), self.surface.k2());
        let u: [f64; 4] = std::array::from_fn(|i| {
            let s = sv.s[i];
            let reach = self.cfg.lambda[i] * s + self.cfg.h2[i] * sig_pow(s, self.cfg.beta);
            (r.accel[i] - g[i] + k1[i] * e_dot[i] + k2[i] * sv.e_pow[i] + reach) / b[i]
        });
        self.s = sv.s;
        let wrench = self
            .output
            .saturate(af, self.cfg.attitude_priority, model::wrench_from_virtual(u, af));
        self.surface.integrate(&sv, dt);
        self.last_wrench = Some(wrench);
        Ok(Command::Wrench(wrench))
    }

    fn reset(&mut self) {
        self.outer.reset();
        self.surface.reset();
        self.last_wrench = None;
        self.s = [0.0; 4];
        self.attitude_ref = [0.0; 3];
        self.output.reset();
    }

    fn telemetry_names(&self) -> Vec<String> {
        TELEMETRY.iter().map(|s| s.to_string()).collect()
    }

    fn write_telemetry(&self, out: &mut [f64]) {
        out[0..4].copy_from_slice(&self.s);
    }

    fn attitude_reference(&self) -> Option<[f64; 3]> {
        Some(self.attitude_ref)
    }
}
