//! Controllers by name.

use crate::baseline::BaselineItsmc;
use crate::config::ControllerConfig;
use crate::controller::Controller;
use crate::error::ControllerError;
use crate::pid::{CascadePid, check_airframe};
use crate::proposed::ProposedFtc;
use crate::types::AirframeInfo;

/// Builds a controller from its configuration and the airframe it will fly.
pub type Builder = fn(&ControllerConfig, &AirframeInfo) -> Result<Box<dyn Controller>, ControllerError>;

/// One registered controller.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    /// Registry name (`controller.kind` in a scenario).
    pub name: &'static str,
    /// One line for `quadsim controllers` and error messages.
    pub description: &'static str,
    /// Constructor.
    pub build: Builder,
}

/// The built-in controllers.
pub const BUILTIN: &[Entry] = &[
    Entry {
        name: "proposed",
        description: "the paper's observer-based ITSMC fault-tolerant controller, eq. (32)",
        build: |cfg, _| Ok(Box::new(ProposedFtc::new(cfg))),
    },
    Entry {
        name: "baseline",
        description: "ITSMC without fault estimation (the paper's compared method)",
        build: |cfg, _| Ok(Box::new(BaselineItsmc::new(cfg))),
    },
    Entry {
        name: "pid",
        description: "cascade PID (position, attitude, body rate) with gains scaled by the airframe's mass and inertia",
        build: |cfg, af| {
            check_airframe(af)?;
            Ok(Box::new(CascadePid::new(cfg)))
        },
    },
];

/// A set of named controllers; [`Registry::default`] holds the built-ins, and
/// [`Registry::register`] adds one, so alternative controllers can be flown side by side.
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
    /// Adds (or replaces) a controller.
    pub fn register(&mut self, entry: Entry) {
        self.entries.retain(|e| e.name != entry.name);
        self.entries.push(entry);
    }

    /// Registered entries.
    pub fn entries(&self) -> &[Entry] {
        &self.entries
    }

    /// Validates `cfg` and builds the controller it names in `cfg.kind`.
    pub fn build(&self, cfg: &ControllerConfig, af: &AirframeInfo) -> Result<Box<dyn Controller>, ControllerError> {
        let entry = self
            .entries
            .iter()
            .find(|e| e.name == cfg.kind)
            .ok_or_else(|| ControllerError::Unknown {
                name: cfg.kind.clone(),
                known: self.entries.iter().map(|e| e.name).collect::<Vec<_>>().join(", "),
            })?;
        cfg.validate()?;
        (entry.build)(cfg, af)
    }
}

/// Builds a built-in controller (see [`Registry::build`]).
pub fn build(cfg: &ControllerConfig, af: &AirframeInfo) -> Result<Box<dyn Controller>, ControllerError> {
    Registry::default().build(cfg, af)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_controller_is_an_error_listing_the_known_ones() {
        let cfg = ControllerConfig {
            kind: "lqr".into(),
            ..Default::default()
        };
        let err = build(&cfg, &AirframeInfo::paper()).err().expect("must fail");
        let msg = err.to_string();
        assert!(
            msg.contains("lqr") && msg.contains("proposed") && msg.contains("baseline"),
            "{msg}"
        );
    }

    #[test]
    fn even_exponent_is_rejected() {
        let mut cfg = ControllerConfig::default();
        cfg.surface.q = 4;
        let err = build(&cfg, &AirframeInfo::paper()).err().expect("must fail");
        assert!(err.to_string().contains("surface.q"), "{err}");
    }
}
