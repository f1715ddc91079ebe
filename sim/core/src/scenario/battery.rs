//! `[plant.rigid.battery]` and `[[faults.battery]]`: the battery pack of the rigid and fast
//! plants (the model is [`crate::plant::battery`]; `docs/battery.md`), and the checks of its
//! keys.

use serde::{Deserialize, Serialize};

use super::{PlantKind, Scenario};
use crate::check::{Checked, Invalid, non_negative_at_most, positive_at_most};
use crate::limits as lim;

/// `[plant.rigid.battery]`: a LiPo-like pack feeding the motors (off by default). The
/// open-circuit voltage is linear in the state of charge between `cell_empty_v` and
/// `cell_full_v` (a simplification: a real discharge curve is flat in the middle and falls
/// steeply at both ends); the terminal voltage sags by the current times the internal
/// resistance, and it limits every rotor's maximum speed in proportion. The ESC cuts the
/// motors for good when the terminal voltage per cell falls below `cutoff_cell_v`, or the
/// charge runs out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct BatteryConfig {
    /// Model the battery (false: an ideal supply; every other key is then unused).
    pub enabled: bool,
    /// Cells in series, the pack's `S` count (a 4S pack: 4).
    pub cells: u32,
    /// Capacity, mAh (1 mAh = 3.6 C).
    pub capacity_mah: f64,
    /// Internal resistance of the whole pack, ohm (a guess by default: 5 mohm per cell of a
    /// 4S pack of about 1500 mAh).
    pub internal_resistance_ohm: f64,
    /// Open-circuit voltage of a full cell (state of charge 1), V.
    pub cell_full_v: f64,
    /// Open-circuit voltage of an empty cell (state of charge 0), V.
    pub cell_empty_v: f64,
    /// The ESC's low-voltage cut-off per cell, V: it stops the motors when the terminal
    /// voltage falls below `cells x cutoff_cell_v` (the ESC counts the cells when powered up,
    /// so a cell lost in flight does not lower the threshold).
    pub cutoff_cell_v: f64,
    /// State of charge at the start, dimensionless (1 full, 0 empty).
    pub initial_soc: f64,
    /// The cell voltage at which the airframe's `max_speed` of each rotor is given, V (the
    /// default, a full cell, keeps today's maximum speed at no load).
    pub nominal_cell_v: f64,
    /// Motor and ESC efficiency, electrical to shaft power, dimensionless in (0, 1] (0.7 is a
    /// guess for small brushless motors).
    pub efficiency: f64,
}

impl Default for BatteryConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            cells: 4,
            capacity_mah: 1500.0,
            internal_resistance_ohm: 0.02,
            cell_full_v: 4.2,
            cell_empty_v: 3.3,
            cutoff_cell_v: 3.0,
            initial_soc: 1.0,
            nominal_cell_v: 4.2,
            efficiency: 0.7,
        }
    }
}

const KEY: &str = "plant.rigid.battery";

/// The ranges of `[plant.rigid.battery]` (checked whether enabled or not, so that a typo is
/// found before the switch is flipped).
fn config(b: &BatteryConfig) -> Checked {
    if !(1..=lim::MAX_BATTERY_CELLS).contains(&b.cells) {
        return Err(Invalid::new(
            format!("{KEY}.cells"),
            format!("must be from 1 to {}, got {}", lim::MAX_BATTERY_CELLS, b.cells),
        ));
    }
    positive_at_most(
        format!("{KEY}.capacity_mah"),
        b.capacity_mah,
        lim::MAX_BATTERY_CAPACITY_MAH,
        "mAh",
    )?;
    non_negative_at_most(
        format!("{KEY}.internal_resistance_ohm"),
        b.internal_resistance_ohm,
        lim::MAX_BATTERY_RESISTANCE_OHM,
        "ohm",
    )?;
    for (key, v) in [
        ("cell_full_v", b.cell_full_v),
        ("cell_empty_v", b.cell_empty_v),
        ("cutoff_cell_v", b.cutoff_cell_v),
        ("nominal_cell_v", b.nominal_cell_v),
    ] {
        positive_at_most(format!("{KEY}.{key}"), v, lim::MAX_CELL_V, "V")?;
    }
    if b.cell_empty_v >= b.cell_full_v {
        return Err(Invalid::new(
            format!("{KEY}.cell_empty_v"),
            format!(
                "must be below cell_full_v = {} V, got {} V",
                b.cell_full_v, b.cell_empty_v
            ),
        ));
    }
    if b.cutoff_cell_v >= b.cell_full_v {
        return Err(Invalid::new(
            format!("{KEY}.cutoff_cell_v"),
            format!(
                "must be below cell_full_v = {} V (the motors would be cut at once), got {} V",
                b.cell_full_v, b.cutoff_cell_v
            ),
        ));
    }
    positive_at_most(format!("{KEY}.initial_soc"), b.initial_soc, 1.0, "")?;
    positive_at_most(format!("{KEY}.efficiency"), b.efficiency, 1.0, "")
}

/// `[[faults.battery]]` against the pack: windows, cell counts, and a battery to fault.
fn faults(s: &Scenario) -> Checked {
    let b = &s.plant.rigid.battery;
    let mut lost = 0u64;
    for (i, f) in s.faults.battery.iter().enumerate() {
        let key = format!("faults.battery[{i}]");
        if !b.enabled {
            return Err(Invalid::new(
                key,
                "a battery fault needs the battery model: set plant.rigid.battery.enabled = true",
            ));
        }
        crate::check::window(&key, f.start_s, None)?;
        lost += u64::from(f.cells_lost);
        if f.cells_lost == 0 || lost >= u64::from(b.cells) {
            return Err(Invalid::new(
                format!("{key}.cells_lost"),
                format!(
                    "must be at least 1 and, with the battery faults before it, fewer than \
                     plant.rigid.battery.cells = {} (a pack keeps at least one cell), got {} ({lost} in all)",
                    b.cells, f.cells_lost
                ),
            ));
        }
    }
    Ok(())
}

/// Checks `[plant.rigid.battery]` and `[[faults.battery]]` on the rigid and fast plants (the
/// paper plant refuses both: `acts`).
pub(super) fn check(s: &Scenario) -> Checked {
    if s.plant.kind == PlantKind::Paper {
        return Ok(());
    }
    config(&s.plant.rigid.battery)?;
    faults(s)
}
