//! Controllers by name: the plugin point.
//!
//! A [`Registry`] maps the `controller.kind` of a scenario to an [`Entry`], whose builder
//! parses and validates its own parameters (the rest of the scenario's `[controller]` table, as
//! [`Params`]) and builds the controller for the airframe it will fly ([`BuildContext`]). The
//! simulator, scenario checks and the command line all take a `Registry`, so a downstream crate
//! adds a controller with [`Registry::with`] and runs the whole command line with it.
//!
//! ```
//! use quadsim_controllers::registry::{BuildContext, Entry, Params, Registry};
//! use quadsim_controllers::{Command, ControlInput, Controller, ControllerError};
//!
//! /// Holds the thrust that carries the weight (and falls if anything disturbs it).
//! struct HoldThrust { thrust_n: f64 }
//!
//! impl Controller for HoldThrust {
//!     fn name(&self) -> &str { "hold_thrust" }
//!     fn update(&mut self, _: &ControlInput<'_>) -> Result<Command, ControllerError> {
//!         Ok(Command::Wrench([self.thrust_n, 0.0, 0.0, 0.0]))
//!     }
//! }
//!
//! #[derive(serde::Serialize, serde::Deserialize)]
//! #[serde(deny_unknown_fields)]
//! struct HoldParams { scale: f64 }
//!
//! fn build(p: &Params, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, ControllerError> {
//!     let hp: HoldParams = p.section("hold_thrust", &HoldParams { scale: 1.0 })?;
//!     Ok(Box::new(HoldThrust { thrust_n: hp.scale * ctx.airframe.weight_n() }))
//! }
//!
//! let registry = Registry::default().with(Entry {
//!     name: "hold_thrust",
//!     description: "constant thrust equal to the weight",
//!     sections: &["hold_thrust"],
//!     build,
//! });
//! let params = Params::from_json(serde_json::json!({ "hold_thrust": { "scale": 1.0 } })).unwrap();
//! let af = quadsim_controllers::AirframeInfo::paper();
//! let ctx = BuildContext { airframe: &af, control_dt_s: 0.0025, base_dir: std::path::Path::new(".") };
//! assert!(registry.build("hold_thrust", &params, &ctx).is_ok());
//! // An unknown key names itself:
//! let bad = Params::from_json(serde_json::json!({ "hold_thrust": { "scal": 1.0 } })).unwrap();
//! let err = registry.build("hold_thrust", &bad, &ctx).err().unwrap().to_string();
//! assert!(err.contains("hold_thrust") && err.contains("scal"), "{err}");
//! ```

use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

use crate::config::ControllerConfig;
use crate::controller::Controller;
use crate::error::ControllerError;
use crate::paper::baseline::BaselineItsmc;
use crate::paper::proposed::ProposedFtc;
use crate::pid::{CascadePid, check_airframe};
use crate::types::AirframeInfo;

/// What a builder knows about the run it builds for.
#[derive(Debug, Clone, Copy)]
pub struct BuildContext<'a> {
    /// The airframe the controller flies, as the plant reports it (on the rigid plant: from
    /// the URDF and the mixer's real authority).
    pub airframe: &'a AirframeInfo,
    /// The control period, s (the `dt_s` of every [`crate::ControlInput`]).
    pub control_dt_s: f64,
    /// Folder that relative paths in the parameters are relative to (the scenario file's).
    pub base_dir: &'a Path,
}

/// Builds a controller from its parameters for a run.
pub type Builder = fn(&Params, &BuildContext<'_>) -> Result<Box<dyn Controller>, ControllerError>;

/// One registered controller.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    /// Registry name (`controller.kind` in a scenario).
    pub name: &'static str,
    /// One line for `quadsim controllers` and error messages.
    pub description: &'static str,
    /// The sections of `[controller]` this controller reads (e.g. `["pid"]`). A scenario may
    /// hold sections of several registered controllers, so that `controller.kind` can switch
    /// between them: [`Registry::build`] hands the builder only these, and rejects keys that
    /// no registered controller reads.
    pub sections: &'static [&'static str],
    /// Constructor; it parses and validates its own parameters.
    pub build: Builder,
}

/// The parameters of a controller: the scenario's `[controller]` table without `kind`, in a
/// format-neutral form. Errors from [`Params::parse`] name the dotted key below `controller.`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Params {
    table: Map<String, Value>,
}

impl Params {
    /// Parameters from a JSON object (`null` counts as empty).
    pub fn from_json(value: Value) -> Result<Self, ControllerError> {
        match value {
            Value::Object(table) => Ok(Self { table }),
            Value::Null => Ok(Self::default()),
            other => Err(invalid("", format!("must be a table, got {other}"))),
        }
    }

    /// Parameters from any serialisable table (e.g. a `toml::Table`).
    pub fn from_serialize<T: Serialize>(table: &T) -> Result<Self, ControllerError> {
        let value = serde_json::to_value(table).map_err(|e| invalid("", e.to_string()))?;
        Self::from_json(value)
    }

    /// The raw table.
    pub fn table(&self) -> &Map<String, Value> {
        &self.table
    }

    /// Top-level keys.
    pub fn keys(&self) -> impl Iterator<Item = &str> {
        self.table.keys().map(String::as_str)
    }

    /// Parses the whole table as `T` (unknown keys are rejected if `T` denies them).
    pub fn parse<T: DeserializeOwned>(&self) -> Result<T, ControllerError> {
        from_value(Value::Object(self.table.clone()), "")
    }

    /// Parses the whole table as `T`, with every key it leaves out taken from `defaults`
    /// (tables merge key by key; arrays and values replace).
    pub fn parse_over<T: Serialize + DeserializeOwned>(&self, defaults: &T) -> Result<T, ControllerError> {
        let mut base = serde_json::to_value(defaults).map_err(|e| invalid("", e.to_string()))?;
        merge(&mut base, &Value::Object(self.table.clone()));
        from_value(base, "")
    }

    /// Parses the sub-table `key` over `defaults` (see [`Params::parse_over`]); errors name
    /// `key.<field>`. A missing sub-table gives `defaults`.
    pub fn section<T: Serialize + DeserializeOwned>(&self, key: &str, defaults: &T) -> Result<T, ControllerError> {
        let mut base = serde_json::to_value(defaults).map_err(|e| invalid(key, e.to_string()))?;
        if let Some(v) = self.table.get(key) {
            if !v.is_object() {
                return Err(invalid(key, format!("must be a table, got {v}")));
            }
            merge(&mut base, v);
        }
        from_value(base, key)
    }

    /// Rejects any top-level key not in `allowed`, saying which controller does not use it.
    pub fn only(&self, controller: &str, allowed: &[&str]) -> Result<(), ControllerError> {
        match self.table.keys().find(|k| !allowed.contains(&k.as_str())) {
            None => Ok(()),
            Some(k) => Err(invalid(
                k,
                format!(
                    "not a setting of controller `{controller}` (it reads {})",
                    if allowed.is_empty() {
                        "no settings".to_string()
                    } else {
                        allowed.iter().map(|a| format!("`{a}`")).collect::<Vec<_>>().join(", ")
                    }
                ),
            )),
        }
    }
}

fn list(sections: &[&str]) -> String {
    if sections.is_empty() {
        "no settings".to_string()
    } else {
        sections.iter().map(|a| format!("`{a}`")).collect::<Vec<_>>().join(", ")
    }
}

fn dedup(mut v: Vec<&str>) -> Vec<&str> {
    v.sort_unstable();
    v.dedup();
    v
}

fn invalid(key: &str, reason: impl Into<String>) -> ControllerError {
    ControllerError::InvalidConfig {
        key: key.to_string(),
        reason: reason.into(),
    }
}

/// Overlays `top` on `base`: objects merge recursively, everything else replaces.
fn merge(base: &mut Value, top: &Value) {
    match (base, top) {
        (Value::Object(b), Value::Object(t)) => {
            for (k, v) in t {
                match b.get_mut(k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k.clone(), v.clone());
                    }
                }
            }
        }
        (slot, v) => *slot = v.clone(),
    }
}

/// Deserialises `value`, naming the failing key as `prefix.path`.
fn from_value<T: DeserializeOwned>(value: Value, prefix: &str) -> Result<T, ControllerError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let key = match (prefix.is_empty(), path == ".") {
            (true, _) => path,
            (false, true) => prefix.to_string(),
            (false, false) => format!("{prefix}.{path}"),
        };
        invalid(&key, e.into_inner().to_string())
    })
}

/// Sections of `[controller]` that the two ITSMC controllers share (`design` holds the
/// normalised parameters the gains derive from, [`crate::paper::design::DesignParams`]).
const ITSMC_SHARED: [&str; 4] = ["design", "position", "reference", "surface"];

/// The full configuration of an ITSMC controller: the gains derived from the airframe and the
/// control step ([`ControllerConfig::for_airframe`] with `[controller.design]`), then the
/// scenario's explicit keys of its own section and the shared ones on top, key by key;
/// validated.
fn itsmc_config(p: &Params, kind: &str, ctx: &BuildContext<'_>) -> Result<ControllerConfig, ControllerError> {
    let mut allowed = ITSMC_SHARED.to_vec();
    allowed.push(kind);
    p.only(kind, &allowed)?;
    let design: crate::paper::design::DesignParams = p.section("design", &Default::default())?;
    let d = ControllerConfig::for_airframe(ctx.airframe, ctx.control_dt_s, &design)?;
    let cfg = ControllerConfig {
        kind: kind.to_string(),
        position: p.section("position", &d.position)?,
        reference: p.section("reference", &d.reference)?,
        surface: p.section("surface", &d.surface)?,
        proposed: p.section("proposed", &d.proposed)?,
        baseline: p.section("baseline", &d.baseline)?,
        pid: d.pid,
    };
    cfg.validate()?;
    Ok(cfg)
}

fn build_proposed(p: &Params, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, ControllerError> {
    Ok(Box::new(ProposedFtc::new(&itsmc_config(p, "proposed", ctx)?)))
}

fn build_baseline(p: &Params, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, ControllerError> {
    Ok(Box::new(BaselineItsmc::new(&itsmc_config(p, "baseline", ctx)?)))
}

fn build_pid(p: &Params, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, ControllerError> {
    p.only("pid", &["pid"])?;
    let cfg = ControllerConfig {
        kind: "pid".into(),
        pid: p.section("pid", &crate::config::PidConfig::default())?,
        ..ControllerConfig::default()
    };
    cfg.pid.validate()?;
    check_airframe(ctx.airframe)?;
    Ok(Box::new(CascadePid::new(&cfg)))
}

/// Builders of the controllers whose settings are the single section `[controller.<name>]`.
macro_rules! section_builder {
    ($fn_name:ident, $name:literal, $cfg:ty, $ctrl:ty) => {
        fn $fn_name(p: &Params, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, ControllerError> {
            p.only($name, &[$name])?;
            let cfg: $cfg = p.section($name, &<$cfg>::default())?;
            Ok(Box::new(<$ctrl>::new(&cfg, ctx.airframe, ctx.control_dt_s)?))
        }
    };
}

section_builder!(
    build_geometric,
    "geometric",
    crate::geometric::GeometricConfig,
    crate::geometric::GeometricSe3
);
section_builder!(build_px4, "px4", crate::px4::Px4Config, crate::px4::Px4Cascade);
section_builder!(
    build_external,
    "external",
    crate::external::ExternalConfig,
    crate::external::ExternalController
);

fn build_open_loop(p: &Params, ctx: &BuildContext<'_>) -> Result<Box<dyn Controller>, ControllerError> {
    p.only("open_loop", &["open_loop"])?;
    let mut cfg: crate::open_loop::OpenLoopConfig = p.section("open_loop", &Default::default())?;
    // The command file is relative to the scenario's folder.
    if cfg.file.is_relative() {
        cfg.file = ctx.base_dir.join(&cfg.file);
    }
    Ok(Box::new(crate::open_loop::OpenLoop::new(
        &cfg,
        ctx.airframe,
        ctx.control_dt_s,
    )?))
}

/// The built-in controllers.
pub const BUILTIN: &[Entry] = &[
    Entry {
        name: "proposed",
        description: "the paper's observer-based ITSMC fault-tolerant controller, eq. (32)",
        sections: &["design", "position", "reference", "surface", "proposed"],
        build: build_proposed,
    },
    Entry {
        name: "baseline",
        description: "ITSMC without fault estimation (the paper's compared method)",
        sections: &["design", "position", "reference", "surface", "baseline"],
        build: build_baseline,
    },
    Entry {
        name: "pid",
        description: "cascade PID (position, attitude, body rate) with gains scaled by the airframe's mass and inertia",
        sections: &["pid"],
        build: build_pid,
    },
    Entry {
        name: "geometric",
        description: "geometric tracking on SE(3) (Lee, Leok and McClamroch 2010), gains from the airframe's authority",
        sections: &["geometric"],
        build: build_geometric,
    },
    Entry {
        name: "px4",
        description: "PX4-style multicopter cascade (P position, PID velocity, quaternion P attitude, PID rates), PX4 defaults",
        sections: &["px4"],
        build: build_px4,
    },
    Entry {
        name: "open_loop",
        description: "plays rotor speeds or wrenches from a CSV file (system identification, replaying a log)",
        sections: &["open_loop"],
        build: build_open_loop,
    },
    Entry {
        name: "external",
        description: "a controller in another process (Python, MATLAB, ...) over the lock-step protocol of docs/controller-protocol.md",
        sections: &["external"],
        build: build_external,
    },
];

/// A set of named controllers; [`Registry::default`] holds the built-ins, and
/// [`Registry::with`] adds one, so alternative controllers can be flown side by side.
#[derive(Debug, Clone)]
pub struct Registry {
    entries: Vec<Entry>,
}

impl Default for Registry {
    fn default() -> Self {
        Self {
            entries: BUILTIN.to_vec(),
        }
    }
}

impl Registry {
    /// A registry with no entries.
    pub fn empty() -> Self {
        Self { entries: Vec::new() }
    }

    /// Adds (or replaces) a controller.
    pub fn register(&mut self, entry: Entry) {
        self.entries.retain(|e| e.name != entry.name);
        self.entries.push(entry);
    }

    /// Adds (or replaces) a controller, builder style.
    pub fn with(mut self, entry: Entry) -> Self {
        self.register(entry);
        self
    }

    /// Registered entries, in registration order.
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    /// The entry named `kind`.
    pub fn get(&self, kind: &str) -> Result<&Entry, ControllerError> {
        self.entries
            .iter()
            .find(|e| e.name == kind)
            .ok_or_else(|| ControllerError::Unknown {
                name: kind.to_string(),
                known: self.entries.iter().map(|e| e.name).collect::<Vec<_>>().join(", "),
            })
    }

    /// Builds the controller `kind` for a run from the sections of `params` it reads
    /// ([`Entry::sections`]); sections of other registered controllers are left aside, and a
    /// key that no registered controller reads is an error naming it.
    pub fn build(
        &self,
        kind: &str,
        params: &Params,
        ctx: &BuildContext<'_>,
    ) -> Result<Box<dyn Controller>, ControllerError> {
        let entry = self.get(kind)?;
        let mut own = Map::new();
        for (key, value) in params.table() {
            if entry.sections.contains(&key.as_str()) {
                own.insert(key.clone(), value.clone());
            } else if !self.entries.iter().any(|e| e.sections.contains(&key.as_str())) {
                let known: Vec<&str> = self.entries.iter().flat_map(|e| e.sections.iter().copied()).collect();
                return Err(invalid(
                    key,
                    format!(
                        "no registered controller reads it (`{kind}` reads {}; all sections: {})",
                        list(entry.sections),
                        dedup(known).join(", ")
                    ),
                ));
            }
        }
        (entry.build)(&Params { table: own }, ctx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn ctx(af: &AirframeInfo) -> BuildContext<'_> {
        BuildContext {
            airframe: af,
            control_dt_s: 0.0025,
            base_dir: Path::new("."),
        }
    }

    fn build(kind: &str, p: Value) -> Result<Box<dyn Controller>, ControllerError> {
        let af = AirframeInfo::paper();
        Registry::default().build(kind, &Params::from_json(p)?, &ctx(&af))
    }

    fn err(kind: &str, p: Value) -> String {
        build(kind, p).err().expect("must fail").to_string()
    }

    #[test]
    fn unknown_controller_is_an_error_listing_the_known_ones() {
        let msg = err("lqr", json!({}));
        assert!(
            msg.contains("lqr") && msg.contains("proposed") && msg.contains("baseline"),
            "{msg}"
        );
    }

    #[test]
    fn even_exponent_is_rejected() {
        let msg = err("proposed", json!({ "surface": { "q": 4 } }));
        assert!(msg.contains("surface.q"), "{msg}");
    }

    #[test]
    fn each_entry_reads_only_its_own_sections() {
        // Sections of other registered controllers are left aside, so a scenario can carry
        // the gains of several controllers and switch with `controller.kind`: the pid entry
        // never sees a bad `proposed.alpha` or the ITSMC position loop.
        assert!(
            build(
                "pid",
                json!({ "pid": { "max_tilt_deg": 20.0 }, "proposed": { "alpha": 0.5 }, "position": {} })
            )
            .is_ok()
        );
        assert!(build("proposed", json!({ "proposed": { "alpha": 0.5 } })).is_err());
        // A section no registered controller reads is an error naming it and what is read.
        let msg = err("pid", json!({ "pdi": {} }));
        assert!(msg.contains("pdi") && msg.contains("`pid` reads `pid`"), "{msg}");
        // A builder called directly still refuses what it does not read.
        let p = Params::from_json(json!({ "surface": {} })).unwrap();
        let af = AirframeInfo::paper();
        let e = build_pid(&p, &ctx(&af)).err().expect("must fail").to_string();
        assert!(e.contains("surface") && e.contains("`pid`"), "{e}");
    }

    #[test]
    fn unknown_and_mistyped_keys_name_the_dotted_path() {
        let msg = err("proposed", json!({ "proposed": { "h3": [1.0, 1.0, 1.0, 1.0] } }));
        assert!(msg.contains("proposed") && msg.contains("h3"), "{msg}");
        let msg = err("pid", json!({ "pid": { "rate": { "kp": [1.0, "x", 1.0] } } }));
        assert!(msg.contains("pid.rate.kp[1]"), "{msg}");
        let msg = err("proposed", json!({ "position": 3 }));
        assert!(msg.contains("position") && msg.contains("table"), "{msg}");
    }

    #[test]
    fn explicit_keys_override_defaults_and_the_rest_stay() {
        let p = Params::from_json(json!({ "proposed": { "h2": [5.0, 5.0, 5.0, 5.0] } })).unwrap();
        let c: crate::config::ProposedConfig = p.section("proposed", &Default::default()).unwrap();
        assert_eq!(c.h2, [5.0; 4]);
        assert_eq!(c.h1, crate::config::ProposedConfig::default().h1);
        // Integers are accepted for floats, as TOML writes them.
        let p = Params::from_json(json!({ "pid": { "max_tilt_deg": 20 } })).unwrap();
        let c: crate::config::PidConfig = p.section("pid", &Default::default()).unwrap();
        assert_eq!(c.max_tilt_deg, 20.0);
    }

    #[test]
    fn a_registered_entry_is_built_by_name() {
        fn hold(_: &Params, c: &BuildContext<'_>) -> Result<Box<dyn Controller>, ControllerError> {
            let af = c.airframe.clone();
            let mut cfg = ControllerConfig::default();
            cfg.pid.max_tilt_deg = 10.0;
            check_airframe(&af)?;
            Ok(Box::new(CascadePid::new(&cfg)))
        }
        let r = Registry::empty().with(Entry {
            name: "mine",
            description: "test",
            sections: &[],
            build: hold,
        });
        let af = AirframeInfo::paper();
        assert!(r.build("mine", &Params::default(), &ctx(&af)).is_ok());
        assert!(r.build("proposed", &Params::default(), &ctx(&af)).is_err());
    }
}
