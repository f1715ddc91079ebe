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

use crate::check::Invalid;
use crate::controller::Controller;
use crate::error::ControllerError;
use crate::types::AirframeInfo;

mod builtin;

pub use builtin::{BUILTIN, itsmc_config};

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
    Invalid::new(key, reason).into()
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
    use crate::pid::{CascadePid, check_airframe};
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
        let build_pid = BUILTIN.iter().find(|e| e.name == "pid").expect("built in").build;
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
        let c: crate::paper::proposed::ProposedConfig = p.section("proposed", &Default::default()).unwrap();
        assert_eq!(c.h2, [5.0; 4]);
        assert_eq!(c.h1, crate::paper::proposed::ProposedConfig::default().h1);
        // Integers are accepted for floats, as TOML writes them.
        let p = Params::from_json(json!({ "pid": { "max_tilt_deg": 20 } })).unwrap();
        let c: crate::pid::PidConfig = p.section("pid", &Default::default()).unwrap();
        assert_eq!(c.max_tilt_deg, 20.0);
    }

    #[test]
    fn a_registered_entry_is_built_by_name() {
        fn hold(_: &Params, c: &BuildContext<'_>) -> Result<Box<dyn Controller>, ControllerError> {
            let af = c.airframe.clone();
            let cfg = crate::pid::PidConfig {
                max_tilt_deg: 10.0,
                ..Default::default()
            };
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
