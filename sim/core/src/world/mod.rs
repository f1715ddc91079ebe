//! The world of a scenario: obstacles (`[[world.obstacles]]`), crash criteria and bounds, and
//! the triangle meshes of mesh obstacles ([`load_mesh`]).
//!
//! This module only describes the world; turning it into physics is the plant's job. Mesh paths
//! in a scenario are relative to the scenario's folder: call [`WorldConfig::resolve_paths`] when
//! the file is loaded, then [`validate`].
//!
//! ```toml
//! [world]
//! bounds_min_m = [-50, -50, -1]
//! bounds_max_m = [50, 50, 30]
//!
//! [world.crash]
//! max_impact_speed_m_s = 2.5
//!
//! [[world.obstacles]]
//! name = "pillar"
//! shape = { kind = "cylinder", radius_m = 0.3, length_m = 4 }
//! position_m = [5, 0, 2]
//!
//! [[world.obstacles]]
//! shape = { kind = "mesh", path = "../meshes/pyramid.obj", scale = [2, 2, 2] }
//! position_m = [0, 5, 0]
//! dynamic = true
//! ```

pub mod downwash;
mod mesh;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

pub use downwash::{DownwashConfig, DownwashModel};
pub use mesh::{MeshError, TriMesh, load_mesh, load_mesh_scaled};

use crate::check::{self, Checked, Invalid};
use crate::limits;

/// `[world]`: the obstacles and world options of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct WorldConfig {
    /// The obstacles (`[[world.obstacles]]`); none by default.
    pub obstacles: Vec<Obstacle>,
    /// Crash criteria.
    pub crash: CrashConfig,
    /// Lower corner of the world's bounds (axis-aligned box, m); leaving the box is a crash.
    /// Default [-1000, -1000, -10].
    pub bounds_min_m: [f64; 3],
    /// Upper corner of the world's bounds, m. Default [1000, 1000, 1000].
    pub bounds_max_m: [f64; 3],
    /// The wakes of the vehicles acting on each other (`[world.downwash]`); off by default.
    #[serde(skip_serializing_if = "DownwashConfig::is_off_default")]
    pub downwash: DownwashConfig,
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            obstacles: Vec::new(),
            crash: CrashConfig::default(),
            bounds_min_m: [-1000.0, -1000.0, -10.0],
            bounds_max_m: [1000.0, 1000.0, 1000.0],
            downwash: DownwashConfig::default(),
        }
    }
}

impl WorldConfig {
    /// Makes every relative mesh path absolute by joining it to `base_dir` (the scenario's
    /// folder). Absolute paths are left alone; nothing is read from disk. Call once at load
    /// time (a second call with an absolute `base_dir` changes nothing).
    pub fn resolve_paths(&mut self, base_dir: &Path) {
        for o in &mut self.obstacles {
            if let ObstacleShape::Mesh { path, .. } = &mut o.shape
                && path.is_relative()
            {
                *path = base_dir.join(&*path);
            }
        }
    }
}

/// `[world.crash]`: when a flight counts as a crash.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct CrashConfig {
    /// A contact begun at a speed above this is a crash, m/s (the vehicle's own speed just
    /// before the contact, against the ground, an obstacle or another vehicle). Default 3.
    pub max_impact_speed_m_s: f64,
    /// A tilt (angle between body z and world z) above this is a crash, deg. Default 90.
    pub max_tilt_deg: f64,
    /// Whether crashes are detected at all. Default true.
    pub enabled: bool,
}

impl Default for CrashConfig {
    fn default() -> Self {
        Self {
            max_impact_speed_m_s: 3.0,
            max_tilt_deg: 90.0,
            enabled: true,
        }
    }
}

fn default_density() -> f64 {
    500.0
}
fn default_friction() -> f64 {
    0.7
}
fn default_restitution() -> f64 {
    0.2
}
fn default_scale() -> [f64; 3] {
    [1.0; 3]
}

/// One `[[world.obstacles]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Name used in logs and crash reports (default: `obstacle<index>`, see
    /// [`Obstacle::display_name`]).
    #[serde(default)]
    pub name: Option<String>,
    /// Geometry, in the obstacle's frame.
    pub shape: ObstacleShape,
    /// Position of the obstacle's frame in the world, m.
    pub position_m: [f64; 3],
    /// Orientation of the obstacle's frame: roll, pitch, yaw (Z-Y-X, as URDF), rad. Default 0.
    #[serde(default)]
    pub rpy_rad: [f64; 3],
    /// A dynamic obstacle is a free rigid body (it can be knocked over); default fixed.
    #[serde(default)]
    pub dynamic: bool,
    /// Density of a dynamic obstacle, kg/m^3. Default 500.
    #[serde(default = "default_density")]
    pub density_kg_m3: f64,
    /// Coulomb friction coefficient, dimensionless. Default 0.7.
    #[serde(default = "default_friction")]
    pub friction: f64,
    /// Restitution coefficient, dimensionless (0: no bounce, 1: elastic). Default 0.2.
    #[serde(default = "default_restitution")]
    pub restitution: f64,
    /// Display colour, linear RGB in [0, 1]; the renderer picks one if absent.
    #[serde(default)]
    pub color_rgb: Option<[f64; 3]>,
}

impl Obstacle {
    /// The obstacle's name, or `obstacle<index>` (its index in `world.obstacles`) if unnamed.
    pub fn display_name(&self, index: usize) -> String {
        match &self.name {
            Some(n) => n.clone(),
            None => format!("obstacle{index}"),
        }
    }
}

/// The geometry of an obstacle, centred on the obstacle's frame (except meshes, which keep
/// their file's origin). TOML: `shape = { kind = "box", size_m = [1, 1, 1] }`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleShape {
    /// A box with full edge lengths along local x, y, z, m.
    Box {
        /// Full edge lengths, m.
        size_m: [f64; 3],
    },
    /// A cylinder along local z.
    Cylinder {
        /// Radius, m.
        radius_m: f64,
        /// Length along local z, m.
        length_m: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius, m.
        radius_m: f64,
    },
    /// A triangle mesh from an `.obj` or `.stl` file, in metres after scaling.
    Mesh {
        /// The file (relative to the scenario's folder until [`WorldConfig::resolve_paths`]).
        path: PathBuf,
        /// Per-axis scale applied to the file's coordinates, dimensionless. Default [1, 1, 1].
        #[serde(default = "default_scale")]
        scale: [f64; 3],
    },
}

impl ObstacleShape {
    /// Loads the mesh of a `Mesh` shape, scaled; `None` for the primitive shapes.
    pub fn load_mesh(&self) -> Option<Result<TriMesh, MeshError>> {
        match self {
            ObstacleShape::Mesh { path, scale } => Some(load_mesh_scaled(path, *scale)),
            _ => None,
        }
    }
}

fn size(key: String, v: f64) -> Checked {
    check::positive_at_most(key, v, limits::MAX_SIZE_M, "m")
}

fn coordinates(key: &str, v: &[f64; 3]) -> Checked {
    check::each(key, v, |k, x| {
        check::magnitude_at_most(k, x, limits::MAX_COORDINATE_M, "m")
    })
}

/// Checks what serde cannot: sizes, scales and densities positive, with the bounds of
/// [`crate::limits`]; friction and restitution not negative (restitution at most 1); colours in
/// [0, 1]; positions and angles finite; crash limits positive (infinity allowed: the criterion
/// is off); bounds finite with min < max on every axis; mesh files are regular files that load
/// (relative paths are taken from the current directory, so call
/// [`WorldConfig::resolve_paths`] first); `[world.downwash]` by [`downwash::validate`]. Keys
/// are prefixed `world.`, e.g. `world.obstacles[3].shape.size_m[0]`.
pub fn validate(cfg: &WorldConfig) -> Checked {
    downwash::validate(&cfg.downwash)?;
    let c = &cfg.crash;
    check::positive_or_off("world.crash.max_impact_speed_m_s", c.max_impact_speed_m_s)?;
    check::positive_or_off("world.crash.max_tilt_deg", c.max_tilt_deg)?;
    coordinates("world.bounds_min_m", &cfg.bounds_min_m)?;
    coordinates("world.bounds_max_m", &cfg.bounds_max_m)?;
    for k in 0..3 {
        let (lo, hi) = (cfg.bounds_min_m[k], cfg.bounds_max_m[k]);
        if lo >= hi {
            return Err(Invalid::new(
                format!("world.bounds_max_m[{k}]"),
                format!("must be greater than world.bounds_min_m[{k}] = {lo}, got {hi}"),
            ));
        }
    }
    for (i, o) in cfg.obstacles.iter().enumerate() {
        let key = |field: &str| format!("world.obstacles[{i}].{field}");
        if let Some(n) = &o.name
            && n.trim().is_empty()
        {
            return Err(Invalid::new(key("name"), "must not be empty"));
        }
        match &o.shape {
            ObstacleShape::Box { size_m } => check::each(&key("shape.size_m"), size_m, size)?,
            ObstacleShape::Cylinder { radius_m, length_m } => {
                size(key("shape.radius_m"), *radius_m)?;
                size(key("shape.length_m"), *length_m)?;
            }
            ObstacleShape::Sphere { radius_m } => size(key("shape.radius_m"), *radius_m)?,
            ObstacleShape::Mesh { path, scale } => {
                check::each(&key("shape.scale"), scale, |k, x| {
                    check::positive_at_most(k, x, limits::MAX_MESH_SCALE, "")
                })?;
                load_mesh_scaled(path, *scale).map_err(|e| Invalid::new(key("shape.path"), e.to_string()))?;
            }
        }
        coordinates(&key("position_m"), &o.position_m)?;
        check::finite3(&key("rpy_rad"), &o.rpy_rad)?;
        check::positive_at_most(
            key("density_kg_m3"),
            o.density_kg_m3,
            limits::MAX_SOLID_DENSITY_KG_M3,
            "kg/m^3",
        )?;
        check::non_negative_at_most(key("friction"), o.friction, limits::MAX_FRICTION, "")?;
        check::non_negative_at_most(key("restitution"), o.restitution, limits::MAX_RESTITUTION, "")?;
        if let Some(rgb) = &o.color_rgb {
            check::each(&key("color_rgb"), rgb, |k, x| check::in_range(k, x, 0.0, 1.0))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meshes_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/meshes")
    }

    const ALL_SHAPES: &str = r#"
bounds_min_m = [-20, -20, -1]
bounds_max_m = [20, 20, 15]

[crash]
max_impact_speed_m_s = 2.0
enabled = false

[[obstacles]]
name = "crate"
shape = { kind = "box", size_m = [1, 2, 0.5] }
position_m = [3, 0, 0.25]
rpy_rad = [0, 0, 0.5]
dynamic = true
density_kg_m3 = 200
color_rgb = [0.6, 0.4, 0.2]

[[obstacles]]
shape = { kind = "cylinder", radius_m = 0.2, length_m = 3 }
position_m = [0, 4, 1.5]
friction = 0.3

[[obstacles]]
position_m = [-3, 0, 1]
restitution = 0.9
[obstacles.shape]
kind = "sphere"
radius_m = 0.5

[[obstacles]]
shape = { kind = "mesh", path = "pyramid.obj", scale = [2, 2, 3] }
position_m = [0, -4, 0]

[[obstacles]]
shape = { kind = "mesh", path = "wedge.stl" }
position_m = [6, 6, 0]
"#;

    #[test]
    fn every_shape_deserializes() {
        let cfg: WorldConfig = toml::from_str(ALL_SHAPES).unwrap();
        assert_eq!(cfg.obstacles.len(), 5);
        assert_eq!(cfg.bounds_min_m, [-20.0, -20.0, -1.0]);
        assert_eq!(
            cfg.crash,
            CrashConfig {
                max_impact_speed_m_s: 2.0,
                max_tilt_deg: 90.0,
                enabled: false
            }
        );
        let o = &cfg.obstacles;
        assert_eq!(
            o[0],
            Obstacle {
                name: Some("crate".into()),
                shape: ObstacleShape::Box {
                    size_m: [1.0, 2.0, 0.5]
                },
                position_m: [3.0, 0.0, 0.25],
                rpy_rad: [0.0, 0.0, 0.5],
                dynamic: true,
                density_kg_m3: 200.0,
                friction: 0.7,
                restitution: 0.2,
                color_rgb: Some([0.6, 0.4, 0.2]),
            }
        );
        assert_eq!(
            o[1].shape,
            ObstacleShape::Cylinder {
                radius_m: 0.2,
                length_m: 3.0
            }
        );
        assert_eq!((o[1].friction, o[1].dynamic, o[1].rpy_rad), (0.3, false, [0.0; 3]));
        assert_eq!(o[2].shape, ObstacleShape::Sphere { radius_m: 0.5 });
        assert_eq!((o[2].restitution, o[2].density_kg_m3), (0.9, 500.0));
        assert_eq!(
            o[3].shape,
            ObstacleShape::Mesh {
                path: "pyramid.obj".into(),
                scale: [2.0, 2.0, 3.0]
            }
        );
        assert_eq!(
            o[4].shape,
            ObstacleShape::Mesh {
                path: "wedge.stl".into(),
                scale: [1.0; 3]
            }
        );
        assert_eq!(o[0].display_name(0), "crate");
        assert_eq!(o[3].display_name(3), "obstacle3");

        // Relative mesh paths resolve against the scenario's folder; then it validates.
        let mut cfg = cfg;
        cfg.resolve_paths(&meshes_dir());
        let ObstacleShape::Mesh { path, .. } = &cfg.obstacles[3].shape else {
            unreachable!()
        };
        assert_eq!(*path, meshes_dir().join("pyramid.obj"));
        validate(&cfg).unwrap();
        let again = cfg.clone();
        cfg.resolve_paths(Path::new("/elsewhere"));
        assert_eq!(cfg, again, "absolute paths are left alone");
        let m = cfg.obstacles[3].shape.load_mesh().unwrap().unwrap();
        assert_eq!(m.aabb().unwrap().1[2], 3.0);
        assert!(cfg.obstacles[0].shape.load_mesh().is_none());

        // Serialization round-trips.
        let text = toml::to_string(&cfg).unwrap();
        assert_eq!(toml::from_str::<WorldConfig>(&text).unwrap(), cfg);
    }

    #[test]
    fn module_doc_example_parses() {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Wrapper {
            world: WorldConfig,
        }
        let source = include_str!("mod.rs");
        let example: String = source
            .lines()
            .skip_while(|l| *l != "//! ```toml")
            .skip(1)
            .take_while(|l| *l != "//! ```")
            .map(|l| format!("{}\n", l.trim_start_matches("//!").trim_start()))
            .collect();
        let w: Wrapper = toml::from_str(&example).unwrap();
        assert_eq!(w.world.obstacles.len(), 2);
        assert_eq!(w.world.crash.max_impact_speed_m_s, 2.5);
        assert_eq!(w.world.obstacles[1].display_name(1), "obstacle1");
    }

    #[test]
    fn defaults() {
        let cfg: WorldConfig = toml::from_str("").unwrap();
        assert_eq!(cfg, WorldConfig::default());
        assert!(cfg.obstacles.is_empty());
        assert_eq!(cfg.bounds_min_m, [-1000.0, -1000.0, -10.0]);
        assert_eq!(cfg.bounds_max_m, [1000.0, 1000.0, 1000.0]);
        assert_eq!(
            (
                cfg.crash.max_impact_speed_m_s,
                cfg.crash.max_tilt_deg,
                cfg.crash.enabled
            ),
            (3.0, 90.0, true)
        );
        validate(&cfg).unwrap();
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let cases = [
            "gravity = 9.81",
            "[crash]\nmax_speed = 1",
            "[[obstacles]]\nshape = { kind = \"sphere\", radius_m = 1 }\nposition_m = [0, 0, 0]\nmass_kg = 3",
            "[[obstacles]]\nshape = { kind = \"sphere\", radius_m = 1, size_m = [1, 1, 1] }\nposition_m = [0, 0, 0]",
            "[[obstacles]]\nshape = { kind = \"cone\", radius_m = 1 }\nposition_m = [0, 0, 0]",
            "[[obstacles]]\nshape = { kind = \"sphere\", radius_m = 1 }",
            "[[obstacles]]\nshape = { radius_m = 1 }\nposition_m = [0, 0, 0]",
        ];
        for text in cases {
            let r = toml::from_str::<WorldConfig>(text);
            assert!(r.is_err(), "{text:?} accepted: {r:?}");
        }
        let e = toml::from_str::<WorldConfig>("gravity = 9.81").unwrap_err();
        assert!(e.to_string().contains("gravity"), "{e}");
    }

    fn one(shape: ObstacleShape) -> WorldConfig {
        WorldConfig {
            obstacles: vec![Obstacle {
                name: None,
                shape,
                position_m: [0.0; 3],
                rpy_rad: [0.0; 3],
                dynamic: false,
                density_kg_m3: default_density(),
                friction: default_friction(),
                restitution: default_restitution(),
                color_rgb: None,
            }],
            ..WorldConfig::default()
        }
    }

    fn key_of(cfg: &WorldConfig) -> String {
        validate(cfg).unwrap_err().key
    }

    #[test]
    fn validate_rejects_bad_sizes() {
        for size in [
            [0.0, 1.0, 1.0],
            [1.0, -1.0, 1.0],
            [1.0, 1.0, f64::NAN],
            [1.0, f64::INFINITY, 1.0],
        ] {
            let cfg = one(ObstacleShape::Box { size_m: size });
            let e = validate(&cfg).unwrap_err();
            assert!(e.key.starts_with("world.obstacles[0].shape.size_m["), "{size:?}: {e}");
            assert!(e.reason.contains("positive") || e.reason.contains("finite"), "{e}");
        }
        let cfg = one(ObstacleShape::Sphere { radius_m: 0.0 });
        assert_eq!(key_of(&cfg), "world.obstacles[0].shape.radius_m");
        let cfg = one(ObstacleShape::Cylinder {
            radius_m: 1.0,
            length_m: -2.0,
        });
        assert_eq!(key_of(&cfg), "world.obstacles[0].shape.length_m");

        let good = one(ObstacleShape::Sphere { radius_m: 1.0 });
        validate(&good).unwrap();
        let mut cfg = good.clone();
        cfg.obstacles[0].density_kg_m3 = 0.0;
        assert_eq!(key_of(&cfg), "world.obstacles[0].density_kg_m3");
        let mut cfg = good.clone();
        cfg.obstacles[0].friction = -0.1;
        assert_eq!(key_of(&cfg), "world.obstacles[0].friction");
        let mut cfg = good.clone();
        cfg.obstacles[0].restitution = -0.1;
        assert_eq!(key_of(&cfg), "world.obstacles[0].restitution");
        let mut cfg = good.clone();
        cfg.obstacles[0].position_m[1] = f64::NAN;
        assert_eq!(key_of(&cfg), "world.obstacles[0].position_m[1]");
        let mut cfg = good.clone();
        cfg.obstacles[0].color_rgb = Some([0.0, 1.5, 0.0]);
        assert_eq!(key_of(&cfg), "world.obstacles[0].color_rgb[1]");
        let mut cfg = good.clone();
        cfg.crash.max_impact_speed_m_s = 0.0;
        assert_eq!(key_of(&cfg), "world.crash.max_impact_speed_m_s");
        let mut cfg = good.clone();
        cfg.crash.max_tilt_deg = -5.0;
        assert_eq!(key_of(&cfg), "world.crash.max_tilt_deg");
        cfg.crash.max_tilt_deg = f64::NAN;
        assert_eq!(key_of(&cfg), "world.crash.max_tilt_deg");
        let mut cfg = good;
        cfg.crash.max_impact_speed_m_s = f64::INFINITY;
        validate(&cfg).unwrap();
    }

    #[test]
    fn validate_rejects_missing_and_bad_meshes() {
        let missing = meshes_dir().join("no_such_mesh.obj");
        let cfg = one(ObstacleShape::Mesh {
            path: missing.clone(),
            scale: [1.0; 3],
        });
        let e = validate(&cfg).unwrap_err();
        assert_eq!(e.key, "world.obstacles[0].shape.path");
        assert!(e.reason.contains(&missing.display().to_string()), "{e}");
        assert!(e.reason.contains("not found"), "{e}");

        let cfg = one(ObstacleShape::Mesh {
            path: meshes_dir().join("pyramid.obj"),
            scale: [1.0, 0.0, 1.0],
        });
        assert_eq!(key_of(&cfg), "world.obstacles[0].shape.scale[1]");

        // Relative paths resolve against the folder given to resolve_paths.
        let mut cfg = one(ObstacleShape::Mesh {
            path: "wedge.stl".into(),
            scale: [1.0; 3],
        });
        cfg.resolve_paths(&meshes_dir());
        validate(&cfg).unwrap();
    }

    #[test]
    fn validate_rejects_bad_bounds() {
        let mut cfg = WorldConfig::default();
        cfg.bounds_min_m[2] = 5.0;
        cfg.bounds_max_m[2] = 5.0;
        let e = validate(&cfg).unwrap_err();
        assert_eq!(e.key, "world.bounds_max_m[2]");
        assert!(e.reason.contains("world.bounds_min_m[2]"), "{e}");
        let mut cfg = WorldConfig::default();
        cfg.bounds_min_m[0] = 10.0;
        cfg.bounds_max_m[0] = -10.0;
        assert_eq!(key_of(&cfg), "world.bounds_max_m[0]");
        let mut cfg = WorldConfig::default();
        cfg.bounds_min_m[1] = f64::NEG_INFINITY;
        assert_eq!(key_of(&cfg), "world.bounds_min_m[1]");
    }
}
