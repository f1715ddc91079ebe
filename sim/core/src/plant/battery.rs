//! The battery pack of the rigid and fast plants (`[plant.rigid.battery]`, `docs/battery.md`):
//! its state of charge and terminal voltage, stepped once per physics tick from the shaft
//! power of the rotors.
//!
//! Per tick, with `n` cells, `k` of them lost (`[[faults.battery]]`), state of charge `s`:
//!
//! - open-circuit voltage `E = (n - k) (v_empty + s (v_full - v_empty))`: linear in the state
//!   of charge, a simplification of a LiPo's discharge curve;
//! - electrical power `P_e = P / efficiency` for the shaft power `P = sum_i eff_i km_i w_i^3`
//!   (each rotor's drag torque times its speed);
//! - current `I` from `V = E - I R` and `V I = P_e`: the smaller root of
//!   `R I^2 - E I + P_e = 0`, `I = (E - sqrt(E^2 - 4 R P_e)) / (2 R)` (`I = P_e / E` when
//!   `R = 0`). When `E^2 < 4 R P_e` the pack cannot deliver `P_e` (its most is `E^2 / 4R`, at
//!   `V = E / 2`): the current is clamped at `I = E / (2 R)`;
//! - state of charge `s <- s - I dt / C`, `C` the capacity in coulombs;
//! - every rotor's maximum speed scales with the terminal voltage,
//!   `w_max(V) = w_max V / (n v_nominal)` (a DC motor's no-load speed is proportional to its
//!   voltage), read by the next tick;
//! - the ESC cuts the motors for the rest of the run once `V < n v_cutoff` or `s <= 0`.
//!
//! Nothing here is random, and a step allocates nothing.

use crate::scenario::BatteryConfig;

/// Coulombs per mAh.
const COULOMB_PER_MAH: f64 = 3.6;

/// What the battery reports for the log.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct BatteryTelemetry {
    /// Terminal voltage, V.
    pub voltage_v: f64,
    /// Current drawn, A.
    pub current_a: f64,
    /// State of charge, dimensionless (1 full, 0 empty).
    pub soc: f64,
    /// The ESC has cut the motors (low voltage or no charge left).
    pub cut: bool,
}

/// A battery pack: its constants and its state.
#[derive(Debug, Clone)]
pub struct Battery {
    cells: f64,
    capacity_c: f64,
    resistance_ohm: f64,
    cell_full_v: f64,
    cell_empty_v: f64,
    /// Pack voltage below which the ESC cuts, V.
    cutoff_v: f64,
    /// Pack voltage at which the rotors reach their nominal maximum speed, V.
    nominal_v: f64,
    efficiency: f64,
    state: BatteryTelemetry,
}

impl Battery {
    /// The pack of `cfg` at its initial state of charge, unloaded; `None` when the battery is
    /// not enabled. `cfg` is assumed validated (`scenario::validate`); out-of-range values give
    /// meaningless voltages, never a panic.
    pub fn new(cfg: &BatteryConfig) -> Option<Self> {
        if !cfg.enabled {
            return None;
        }
        let cells = f64::from(cfg.cells);
        let mut b = Self {
            cells,
            capacity_c: cfg.capacity_mah * COULOMB_PER_MAH,
            resistance_ohm: cfg.internal_resistance_ohm,
            cell_full_v: cfg.cell_full_v,
            cell_empty_v: cfg.cell_empty_v,
            cutoff_v: cells * cfg.cutoff_cell_v,
            nominal_v: cells * cfg.nominal_cell_v,
            efficiency: cfg.efficiency,
            state: BatteryTelemetry {
                soc: cfg.initial_soc,
                ..Default::default()
            },
        };
        b.state.voltage_v = b.open_circuit_v(0);
        b.check_cut();
        Some(b)
    }

    /// Open-circuit voltage with `cells_lost` cells lost, V.
    pub fn open_circuit_v(&self, cells_lost: u32) -> f64 {
        let s = self.state.soc.clamp(0.0, 1.0);
        let live = (self.cells - f64::from(cells_lost)).max(0.0);
        live * (self.cell_empty_v + s * (self.cell_full_v - self.cell_empty_v))
    }

    /// The factor on every rotor's maximum speed at the present terminal voltage,
    /// `V / (n v_nominal)`, dimensionless.
    pub fn speed_scale(&self) -> f64 {
        self.state.voltage_v / self.nominal_v
    }

    /// The ESC has cut the motors (for the rest of the run).
    pub fn is_cut(&self) -> bool {
        self.state.cut
    }

    /// Voltage, current, state of charge and cut-off now.
    pub fn telemetry(&self) -> BatteryTelemetry {
        self.state
    }

    /// The current (A) that delivers `power_w` (W) from the open-circuit voltage `e_v` (V)
    /// through the internal resistance: the smaller root of `R I^2 - E I + P = 0`, clamped at
    /// `E / 2R` where the pack cannot deliver `power_w`.
    pub fn current_a(&self, e_v: f64, power_w: f64) -> f64 {
        let r = self.resistance_ohm;
        if power_w <= 0.0 || e_v <= 0.0 {
            return 0.0;
        }
        if r <= 0.0 {
            return power_w / e_v;
        }
        let disc = e_v * e_v - 4.0 * r * power_w;
        if disc <= 0.0 {
            return e_v / (2.0 * r);
        }
        // 2P / (E + sqrt(disc)) is the smaller root without the cancellation of E - sqrt(disc).
        2.0 * power_w / (e_v + disc.sqrt())
    }

    /// Advances by `dt_s` (s) while the rotors take `shaft_power_w` (W) with `cells_lost` cells
    /// lost: current, terminal voltage, state of charge, and the cut-off.
    pub fn step(&mut self, shaft_power_w: f64, cells_lost: u32, dt_s: f64) {
        let e = self.open_circuit_v(cells_lost);
        let demand_w = if self.state.cut {
            0.0
        } else {
            shaft_power_w / self.efficiency
        };
        let i = self.current_a(e, demand_w);
        self.state.current_a = i;
        self.state.voltage_v = e - i * self.resistance_ohm;
        self.state.soc -= i * dt_s / self.capacity_c;
        self.check_cut();
    }

    /// Latches the cut-off when the terminal voltage is below the ESC's threshold or the
    /// charge is gone.
    fn check_cut(&mut self) {
        let v = self.state.voltage_v;
        // A NaN voltage (never from validated keys) cuts too.
        if v.is_nan() || v < self.cutoff_v || self.state.soc <= 0.0 {
            self.state.cut = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pack(r: f64) -> Battery {
        let cfg = BatteryConfig {
            enabled: true,
            internal_resistance_ohm: r,
            ..Default::default()
        };
        Battery::new(&cfg).expect("enabled")
    }

    #[test]
    fn disabled_is_none_and_a_full_pack_starts_at_its_nominal_voltage() {
        assert!(Battery::new(&BatteryConfig::default()).is_none());
        let b = pack(0.02);
        assert_eq!(b.telemetry().voltage_v, 4.0 * 4.2);
        assert_eq!(b.speed_scale(), 1.0);
        assert!(!b.is_cut());
    }

    #[test]
    fn the_current_solves_the_terminal_power_and_clamps_beyond_the_peak() {
        let b = pack(0.05);
        let (e, p) = (16.0, 500.0);
        let i = b.current_a(e, p);
        let v = e - i * 0.05;
        assert!((v * i - p).abs() < 1e-9 * p, "V I = {}", v * i);
        assert!(v > e / 2.0, "the high-voltage branch");
        // The most the pack gives is E^2 / 4R = 1280 W, at I = E / 2R = 160 A.
        assert_eq!(b.current_a(e, 2000.0), 160.0);
        assert_eq!(pack(0.0).current_a(e, p), p / e);
        assert_eq!(b.current_a(e, 0.0), 0.0);
    }

    #[test]
    fn charge_is_drawn_and_a_cell_loss_drops_the_voltage_by_a_cell() {
        let mut b = pack(0.0);
        // 1500 mAh = 5400 C; 10 A for 54 s takes 10 %.
        let p = 10.0 * b.open_circuit_v(0) * 0.7;
        for _ in 0..5400 {
            b.step(p, 0, 0.01);
        }
        let s = b.telemetry().soc;
        assert!((s - 0.9).abs() < 2e-3, "soc {s}");
        b.step(0.0, 1, 0.01);
        let per_cell = 3.3 + s * 0.9;
        assert!((b.telemetry().voltage_v - 3.0 * per_cell).abs() < 1e-12);
        // A step down to 1 cell is below 4 x 3.0 V: the ESC cuts, for good.
        b.step(0.0, 3, 0.01);
        assert!(b.is_cut());
        b.step(0.0, 0, 0.01);
        assert!(b.is_cut() && b.telemetry().current_a == 0.0);
    }
}
