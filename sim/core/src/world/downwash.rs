//! `[world.downwash]`: the aerodynamic interaction between vehicles of one world (the wake of a
//! vehicle pushing down on the vehicles below it). Off by default; the physics is
//! [`crate::plant::downwash`], described in `docs/downwash.md`.
//!
//! ```toml
//! [world.downwash]
//! enabled = true
//! model = "momentum"
//! absorption = 1.0
//! spreading_rate = 0.08
//! ```

use serde::{Deserialize, Serialize};

use crate::check::{self, Checked};

/// Default fraction of the wake's momentum flux a lower rotor disk absorbs, dimensionless.
pub const DEFAULT_ABSORPTION: f64 = 1.0;
/// Default linear spreading rate of the wake's Gaussian width with distance below the disk,
/// dimensionless (m of width per m of distance).
pub const DEFAULT_SPREADING_RATE: f64 = 0.08;

/// Which downwash model acts between vehicles.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum DownwashModel {
    /// Momentum theory at each rotor disk, a contracting then spreading Gaussian jet below it,
    /// and the momentum flux through each lower rotor disk (quadsim's construction,
    /// `docs/downwash.md`).
    #[default]
    Momentum,
    /// gym-pybullet-drones' empirical fit (`BaseAviary._downwash`, S. Zhou, Dynamic Systems
    /// Lab), with the upper airframe's `dw_coeff_1..3` and `prop_radius`.
    GymPybulletDrones,
}

/// `[world.downwash]`: whether and how the vehicles' wakes act on each other.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct DownwashConfig {
    /// Whether the wakes of the vehicles act on the vehicles below them. Default false.
    pub enabled: bool,
    /// The model: `momentum` (default) or `gym_pybullet_drones`.
    pub model: DownwashModel,
    /// Fraction of the wake's momentum flux through a lower rotor disk that acts on it,
    /// dimensionless, in [0, 1] (1, the default: all of it, an upper bound). Momentum model only.
    pub absorption: f64,
    /// Growth of the wake's Gaussian width per metre below the disk, dimensionless, in [0, 1]
    /// (default 0.08; round turbulent jets: about 0.094 for the half-width). Momentum model only.
    pub spreading_rate: f64,
}

impl Default for DownwashConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            model: DownwashModel::Momentum,
            absorption: DEFAULT_ABSORPTION,
            spreading_rate: DEFAULT_SPREADING_RATE,
        }
    }
}

impl DownwashConfig {
    /// True for the default (off, untouched) configuration: it is then not serialised, so that
    /// a scenario that does not mention downwash serialises as before the key existed.
    pub fn is_off_default(&self) -> bool {
        *self == Self::default()
    }
}

/// Checks `absorption` and `spreading_rate`: finite, in [0, 1]. Keys are
/// `world.downwash.absorption` and `world.downwash.spreading_rate`.
pub fn validate(cfg: &DownwashConfig) -> Checked {
    check::in_range("world.downwash.absorption", cfg.absorption, 0.0, 1.0)?;
    check::in_range("world.downwash.spreading_rate", cfg.spreading_rate, 0.0, 1.0)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::WorldConfig;

    #[test]
    fn the_default_is_off_and_not_serialised() {
        let w = WorldConfig::default();
        assert!(!w.downwash.enabled);
        assert_eq!(w.downwash.model, DownwashModel::Momentum);
        assert_eq!((w.downwash.absorption, w.downwash.spreading_rate), (1.0, 0.08));
        let text = toml::to_string(&w).unwrap();
        assert!(!text.contains("downwash"), "{text}");
        let on: WorldConfig = toml::from_str("[downwash]\nenabled = true\nmodel = \"gym_pybullet_drones\"").unwrap();
        assert!(on.downwash.enabled);
        assert_eq!(on.downwash.model, DownwashModel::GymPybulletDrones);
        let text = toml::to_string(&on).unwrap();
        assert!(
            text.contains("[downwash]") && text.contains("gym_pybullet_drones"),
            "{text}"
        );
        assert_eq!(toml::from_str::<WorldConfig>(&text).unwrap(), on);
        // A non-default absorption alone is serialised too.
        let w = WorldConfig {
            downwash: DownwashConfig {
                absorption: 0.5,
                ..DownwashConfig::default()
            },
            ..WorldConfig::default()
        };
        assert!(toml::to_string(&w).unwrap().contains("absorption = 0.5"));
    }

    #[test]
    fn module_doc_example_parses() {
        let example: String = include_str!("downwash.rs")
            .lines()
            .skip_while(|l| *l != "//! ```toml")
            .skip(1)
            .take_while(|l| *l != "//! ```")
            .map(|l| format!("{}\n", l.trim_start_matches("//!").trim_start()))
            .collect();
        let w: toml::Table = toml::from_str(&example).unwrap();
        let cfg: DownwashConfig = w["world"]["downwash"].clone().try_into().unwrap();
        assert!(cfg.enabled);
        assert_eq!(
            cfg,
            DownwashConfig {
                enabled: true,
                ..DownwashConfig::default()
            }
        );
        validate(&cfg).unwrap();
    }

    #[test]
    fn bad_values_are_rejected_naming_the_key() {
        for (field, bad) in [
            ("absorption", f64::NAN),
            ("absorption", -0.1),
            ("absorption", 1.5),
            ("spreading_rate", f64::NAN),
            ("spreading_rate", -1e-9),
            ("spreading_rate", 2.0),
            ("spreading_rate", f64::INFINITY),
        ] {
            let mut c = DownwashConfig::default();
            match field {
                "absorption" => c.absorption = bad,
                _ => c.spreading_rate = bad,
            }
            let e = validate(&c).expect_err(field);
            assert_eq!(e.key, format!("world.downwash.{field}"), "{bad}");
            let w = WorldConfig {
                downwash: c,
                ..WorldConfig::default()
            };
            assert_eq!(crate::world::validate(&w).expect_err(field).key, e.key);
        }
        for ok in [0.0, 1.0] {
            let c = DownwashConfig {
                absorption: ok,
                spreading_rate: ok,
                ..DownwashConfig::default()
            };
            validate(&c).unwrap();
        }
        assert!(toml::from_str::<WorldConfig>("[downwash]\nmodel = \"vortex\"").is_err());
        assert!(toml::from_str::<WorldConfig>("[downwash]\neta = 1").is_err());
    }
}
