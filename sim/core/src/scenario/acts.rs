//! Keys must act: rates that give whole control steps, and no key that the chosen plant
//! ignores (a `--set airframe=...` on the paper plant used to run the paper airframe silently).

use quadsim_controllers::AirframeInfo;

use super::{PlantKind, RigidPlantConfig, Scenario};

use crate::check::{Checked as Check, Invalid};

fn fail(key: &str, reason: impl Into<String>) -> Check {
    Err(Invalid::new(key, reason))
}

/// The largest physics-to-control ratio accepted (ticks per control step).
const MAX_TICKS_PER_CONTROL: f64 = 1000.0;

/// Checks the rates and that every key set acts on the chosen plant.
pub(super) fn check(s: &Scenario) -> Check {
    let r = &s.rates;
    if !(r.control_hz.is_finite() && r.control_hz > 0.0) {
        return fail(
            "rates.control_hz",
            format!("must be a positive number, got {}", r.control_hz),
        );
    }
    match s.plant.kind {
        PlantKind::Paper => paper_only(s),
        PlantKind::Rigid | PlantKind::Fast => {
            let p = r.rigid_physics_hz();
            if !(p.is_finite() && p > 0.0) {
                return fail("rates.physics_hz", format!("must be a positive number, got {p}"));
            }
            let ratio = p / r.control_hz;
            let m = ratio.round();
            if m < 1.0 || (ratio - m).abs() > 1e-9 * ratio {
                let lo = (ratio.floor().max(1.0)) * r.control_hz;
                let hi = ratio.ceil().max(1.0) * r.control_hz;
                return fail(
                    "rates.physics_hz",
                    format!(
                        "{p} Hz is not an integer multiple of rates.control_hz = {} Hz, so control steps \
                         would last different numbers of physics ticks; use {lo} Hz or {hi} Hz (or change \
                         the control rate)",
                        r.control_hz
                    ),
                );
            }
            if m > MAX_TICKS_PER_CONTROL {
                return fail(
                    "rates.physics_hz",
                    format!("{m} physics ticks per control step is more than {MAX_TICKS_PER_CONTROL}"),
                );
            }
            if s.plant.kind == PlantKind::Fast {
                fast_only(s)?;
            }
            rigid_only(s)
        }
    }
}

/// Keys of the rigid-body world that the paper plant does not read.
fn paper_only(s: &Scenario) -> Check {
    let why = "the paper plant (plant.kind = \"paper\") does not use it; set plant.kind = \"rigid\"";
    if s.rates.physics_hz.is_some() {
        return fail(
            "rates.physics_hz",
            "the paper plant integrates eq. (1) at the control rate; remove the key or set plant.kind = \"rigid\"",
        );
    }
    if s.airframe.is_some() {
        return fail(
            "airframe",
            format!("{why} (the paper plant flies the [vehicle] constants)"),
        );
    }
    let no_battery = "the paper plant (plant.kind = \"paper\") has no battery; set plant.kind = \"rigid\" or \"fast\"";
    if s.plant.rigid.battery != super::BatteryConfig::default() {
        return fail("plant.rigid.battery", no_battery);
    }
    if !s.faults.battery.is_empty() {
        return fail("faults.battery", no_battery);
    }
    if s.plant.rigid != RigidPlantConfig::default() {
        return fail("plant.rigid", why);
    }
    if !s.wind.layers.is_empty() {
        return fail("wind", format!("{why} (eq. (1) has no aerodynamic drag)"));
    }
    if !s.faults.rotor.is_empty() {
        return fail("faults.rotor", format!("{why} (eq. (1) has no individual rotors)"));
    }
    Ok(())
}

/// Keys of the rigid-body world's ground that the fast plant (no world) does not read.
fn fast_only(s: &Scenario) -> Check {
    let d = RigidPlantConfig::default();
    let why = "the fast plant (plant.kind = \"fast\") has no ground; set plant.kind = \"rigid\"";
    if s.plant.rigid.ground_friction != d.ground_friction {
        return fail("plant.rigid.ground_friction", why);
    }
    if s.plant.rigid.ground_restitution != d.ground_restitution {
        return fail("plant.rigid.ground_restitution", why);
    }
    Ok(())
}

/// Keys of the paper plant that the rigid and the fast plant do not read.
fn rigid_only(s: &Scenario) -> Check {
    let paper = AirframeInfo::default();
    let v = &s.vehicle;
    let same = v.mass_kg == paper.mass_kg
        && v.inertia_kg_m2 == paper.inertia_kg_m2
        && v.arm_length_m == paper.arm_length_m
        && v.thrust_coeff_n_s2 == paper.thrust_coeff_n_s2
        && v.drag_coeff_nm_s2 == paper.drag_coeff_nm_s2
        && v.rotor_inertia_kg_m2 == paper.rotor_inertia_kg_m2
        && v.limits == paper.limits;
    if !same {
        return fail(
            "vehicle",
            "the rigid plant takes mass, inertia, rotors and limits from the airframe URDF (`airframe`); \
             only vehicle.gravity_m_s2 applies to it",
        );
    }
    Ok(())
}
