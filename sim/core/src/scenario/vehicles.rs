//! `[[vehicles]]`: several vehicles in one world.
//!
//! Each entry names a vehicle and may replace any of the per-vehicle sections of the scenario
//! (`airframe`, `initial`, `controller`, `reference`, `sensors`, `faults`, `latency`,
//! `payloads`, `pushes`, `mismatch`, `disturbance`) whole; a section it leaves out is the
//! top-level one. The world, wind, rates, plant options, metrics, log and video are shared.
//! A scenario without `[[vehicles]]` flies one vehicle exactly as before.
//!
//! ```toml
//! [[vehicles]]
//! name = "lead"
//! initial = { position_m = [0, 0, 1.5] }
//! reference.trajectory = { kind = "figure_eight", centre_m = [0, 0, 1.5], half_size_m = [1.5, 0.75], period_s = 10 }
//!
//! [[vehicles]]
//! name = "wing"
//! formation = { leader = "lead", offset_m = [-0.5, 0.5, 0] }   # the leader's reference, moved
//! faults.rotor = [{ rotor = 1, start_s = 14, effect = { kind = "failure" } }]
//! ```
//!
//! [`Scenario::vehicle_views`] resolves every entry into a complete one-vehicle scenario (its
//! "view"): what the vehicle would fly alone. Sensors, controllers, logs and metrics run on
//! the views unchanged; a view's sensor noise and command jitter are drawn from the vehicle's
//! `seed` (default: the scenario's seed plus the vehicle's index, so vehicle 0 keeps the
//! scenario's streams) while the wind, one field over the world, keeps the scenario's seed.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::{ControllerSection, DisturbanceConfig, FaultsConfig, InitialState, PlantKind, ReferenceConfig, Scenario};
use crate::check::{self, Checked, Invalid};
use crate::limits;

/// The sections a `[[vehicles]]` entry may give for itself (the top-level ones' keys).
pub(crate) const PER_VEHICLE: [&str; 11] = [
    "airframe",
    "initial",
    "controller",
    "reference",
    "sensors",
    "faults",
    "latency",
    "payloads",
    "pushes",
    "mismatch",
    "disturbance",
];

/// The most vehicles one world holds.
pub const MAX_VEHICLES: usize = 64;

/// One `[[vehicles]]` entry: a name and the sections it flies instead of the top-level ones.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VehicleConfig {
    /// The vehicle's name: its run folder (`vehicles/<name>/`), its label in videos, what
    /// contacts with it are called. Letters, digits, `_` and `-`; distinct.
    pub name: String,
    /// Seed of the vehicle's sensor noise and command jitter (default: the scenario's seed
    /// plus the vehicle's index).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Airframe URDF (relative to the scenario file; default: the scenario's `airframe`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub airframe: Option<PathBuf>,
    /// Initial state (default: a formation follower starts at its leader's initial position
    /// plus its offset; any other vehicle at the scenario's `[initial]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<InitialState>,
    /// Controller and its parameters (default: the scenario's `[controller]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller: Option<ControllerSection>,
    /// Position and yaw reference (default: the scenario's `[reference]`; not with
    /// `formation`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference: Option<ReferenceConfig>,
    /// Fly the leader's reference moved by an offset (not with `reference`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub formation: Option<Formation>,
    /// Sensor models (default: the scenario's `[sensors]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensors: Option<crate::sensors::SensorsConfig>,
    /// Faults of this vehicle (default: none; the top-level `[faults]` must be empty in a
    /// scenario with vehicles: a fault hits one vehicle).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub faults: Option<FaultsConfig>,
    /// Control latency (default: the scenario's `[latency]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latency: Option<crate::latency::LatencyConfig>,
    /// Payloads (default: the scenario's `[[payloads]]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payloads: Option<Vec<crate::payload::Payload>>,
    /// External pushes (default: the scenario's `[[pushes]]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pushes: Option<Vec<crate::push::Push>>,
    /// Parameter mismatch (default: the scenario's `[mismatch]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mismatch: Option<crate::mismatch::MismatchConfig>,
    /// Angular-acceleration disturbance (default: the scenario's `[disturbance]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disturbance: Option<DisturbanceConfig>,
}

/// `formation`: fly another vehicle's reference, moved.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Formation {
    /// The leader's name (a vehicle that is not itself a follower).
    pub leader: String,
    /// Offset from the leader's reference position, world frame, m.
    pub offset_m: [f64; 3],
}

/// A vehicle name is usable as a folder and a label.
fn check_name(key: &str, name: &str) -> Checked {
    if name.is_empty() || name.len() > 64 {
        return Err(Invalid::new(key, "must be 1 to 64 characters long"));
    }
    if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        return Err(Invalid::new(
            key,
            format!("{name:?} may hold only letters, digits, `_` and `-`"),
        ));
    }
    if matches!(name, "ground" | "body") {
        return Err(Invalid::new(key, format!("{name:?} is reserved")));
    }
    Ok(())
}

/// Checks the `[[vehicles]]` entries that do not need a view: names, counts, formations, the
/// plant kind and the top-level faults.
pub(super) fn check(s: &Scenario) -> Checked {
    if s.vehicles.is_empty() {
        return Ok(());
    }
    if s.vehicles.len() > MAX_VEHICLES {
        return Err(Invalid::new(
            "vehicles",
            format!("{} vehicles; at most {MAX_VEHICLES}", s.vehicles.len()),
        ));
    }
    if s.plant.kind != PlantKind::Rigid {
        return Err(Invalid::new(
            "plant.kind",
            "several vehicles fly in the rigid-body world only (plant.kind = \"rigid\")",
        ));
    }
    if s.faults != FaultsConfig::default() {
        return Err(Invalid::new(
            "faults",
            "with [[vehicles]], faults go under the vehicle they hit (vehicles[i].faults)",
        ));
    }
    let obstacle_names: Vec<String> = s
        .world
        .obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| o.display_name(i))
        .collect();
    for (i, v) in s.vehicles.iter().enumerate() {
        let key = |field: &str| format!("vehicles[{i}].{field}");
        check_name(&key("name"), &v.name)?;
        if s.vehicles[..i].iter().any(|o| o.name == v.name) {
            return Err(Invalid::new(key("name"), format!("{:?} is given twice", v.name)));
        }
        if obstacle_names.contains(&v.name) {
            return Err(Invalid::new(key("name"), format!("{:?} is an obstacle's name", v.name)));
        }
        if let Some(f) = &v.formation {
            if v.reference.is_some() {
                return Err(Invalid::new(
                    key("formation"),
                    "give `formation` or `reference`, not both",
                ));
            }
            check::each(&key("formation.offset_m"), &f.offset_m, |k, x| {
                check::magnitude_at_most(k, x, limits::MAX_COORDINATE_M, "m")
            })?;
            let Some(leader) = s.vehicles.iter().find(|o| o.name == f.leader) else {
                return Err(Invalid::new(
                    key("formation.leader"),
                    format!("no vehicle is called {:?}", f.leader),
                ));
            };
            if leader.name == v.name {
                return Err(Invalid::new(key("formation.leader"), "a vehicle cannot lead itself"));
            }
            if leader.formation.is_some() {
                return Err(Invalid::new(
                    key("formation.leader"),
                    format!("{:?} follows another vehicle; a leader cannot be a follower", f.leader),
                ));
            }
        }
    }
    Ok(())
}

impl Scenario {
    /// Each `[[vehicles]]` entry as the complete one-vehicle scenario it flies (see the module
    /// docs); empty for a scenario without vehicles. Each view is validated; an error names the
    /// key under `vehicles[i]` when the vehicle gave that section.
    pub fn vehicle_views(&self) -> Result<Vec<Scenario>, Invalid> {
        let mut views = Vec::with_capacity(self.vehicles.len());
        for (i, v) in self.vehicles.iter().enumerate() {
            let view = self.view_of(i, v);
            super::validate::validate(&view).map_err(|e| rekey(i, v, e))?;
            views.push(view);
        }
        Ok(views)
    }

    fn view_of(&self, i: usize, v: &VehicleConfig) -> Scenario {
        let mut view = self.clone();
        view.vehicles = Vec::new();
        view.name = format!("{}.{}", self.name, v.name);
        view.seed = v.seed.unwrap_or_else(|| self.seed.wrapping_add(i as u64));
        view.wind.seed = Some(self.wind.seed.unwrap_or(self.seed));
        if let Some(a) = &v.airframe {
            view.airframe = Some(a.clone());
        }
        if let Some(c) = &v.controller {
            view.controller = c.clone();
        }
        if let Some(x) = &v.sensors {
            view.sensors = x.clone();
        }
        view.faults = v.faults.clone().unwrap_or_default();
        if let Some(x) = &v.latency {
            view.latency = *x;
        }
        if let Some(x) = &v.payloads {
            view.payloads = x.clone();
        }
        if let Some(x) = &v.pushes {
            view.pushes = x.clone();
        }
        if let Some(x) = &v.mismatch {
            view.mismatch = *x;
        }
        if let Some(x) = &v.disturbance {
            view.disturbance = x.clone();
        }
        let leader = v
            .formation
            .as_ref()
            .and_then(|f| self.vehicles.iter().find(|o| o.name == f.leader).map(|l| (f, l)));
        match leader {
            Some((f, l)) => {
                view.reference = l.reference.clone().unwrap_or_else(|| self.reference.clone());
                view.reference.offset_m = Some(f.offset_m);
                view.initial = v.initial.clone().unwrap_or_else(|| {
                    let mut init = l.initial.clone().unwrap_or_else(|| self.initial.clone());
                    for (p, o) in init.position_m.iter_mut().zip(f.offset_m) {
                        *p += o;
                    }
                    init
                });
            }
            None => {
                if let Some(r) = &v.reference {
                    view.reference = r.clone();
                }
                if let Some(x) = &v.initial {
                    view.initial = x.clone();
                }
            }
        }
        view
    }
}

/// A view's error, keyed under `vehicles[i]` when that vehicle gave the section it names.
fn rekey(i: usize, v: &VehicleConfig, e: Invalid) -> Invalid {
    let section = e.key.split(['.', '[']).next().unwrap_or_default();
    let given = match section {
        "airframe" => v.airframe.is_some(),
        "initial" => v.initial.is_some() || v.formation.is_some(),
        "controller" => v.controller.is_some(),
        "reference" => v.reference.is_some() || v.formation.is_some(),
        "sensors" => v.sensors.is_some(),
        "faults" => true,
        "latency" => v.latency.is_some(),
        "payloads" => v.payloads.is_some(),
        "pushes" => v.pushes.is_some(),
        "mismatch" => v.mismatch.is_some(),
        "disturbance" => v.disturbance.is_some(),
        _ => false,
    };
    if given {
        Invalid::new(format!("vehicles[{i}].{}", e.key), e.reason)
    } else {
        Invalid::new(e.key, format!("{} (for vehicle {:?})", e.reason, v.name))
    }
}
