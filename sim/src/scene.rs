//! `scene.json`: the static part of a run's scene (airframe visuals, rotors, obstacles, fault
//! marks), written beside `log.csv` so that a finished run can be rendered again without
//! simulating (`quadsim render RUN_DIR`).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::airframe::{Airframe, Shape};
use crate::error::{Error, SimError};
use crate::faults::RotorEffect;
use crate::scenario::Scenario;
use crate::world::Obstacle;

/// A visual primitive of the airframe (the obstacles' shape type: box, cylinder along local z,
/// sphere, OBJ/STL mesh), in the body frame.
pub use crate::world::ObstacleShape as VisualShape;

/// One visual of the airframe.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VisualItem {
    /// Shape.
    pub shape: VisualShape,
    /// Position in the body frame, m.
    pub xyz_m: [f64; 3],
    /// Roll, pitch, yaw in the body frame, rad.
    pub rpy_rad: [f64; 3],
    /// Colour.
    pub rgba: [f32; 4],
}

/// A rotor as drawn: a disc at its hub.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorVisual {
    /// Hub position in the body frame, m.
    pub position_m: [f64; 3],
    /// Disc radius, m.
    pub radius_m: f64,
    /// +1 counter-clockwise seen from above, -1 clockwise.
    pub spin: f64,
}

/// A fault to show in the overlay from its onset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultMark {
    /// Short text, e.g. `rotor 1: loss of effectiveness 15 %`.
    pub label: String,
    /// Onset, s.
    pub onset_s: f64,
    /// End, s.
    pub end_s: Option<f64>,
}

/// One vehicle of a multi-vehicle ("fleet") run: its name and its one-vehicle run folder.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneVehicle {
    /// The vehicle's name (its label in a video).
    pub name: String,
    /// Its run folder (`log.csv`, `scene.json`, `summary.json`), relative to the fleet's folder,
    /// e.g. `vehicles/lead`.
    pub dir: String,
}

/// Another vehicle of a fleet, as the onboard cameras of one vehicle are told of it (they see
/// its airframe's visuals).
#[derive(Debug, Clone, Copy)]
pub struct Peer<'a> {
    /// Its index in the fleet.
    pub vehicle: u16,
    /// Its scene (its airframe's visuals are drawn).
    pub scene: &'a SceneDescription,
    /// Its name (its label's name).
    pub name: &'a str,
}

/// The content of `scene.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDescription {
    /// Scenario name.
    pub scenario: String,
    /// Controller name.
    pub controller: String,
    /// Plant name.
    pub plant: String,
    /// File name of the airframe URDF the plant flies (none: the paper plant, which has no
    /// URDF; older `scene.json` files lack it).
    #[serde(default)]
    pub airframe: Option<String>,
    /// Airframe visuals (meshes that cannot be loaded are replaced by a box).
    pub visuals: Vec<VisualItem>,
    /// Rotors.
    pub rotors: Vec<RotorVisual>,
    /// Obstacles (dynamic ones at their initial pose).
    pub obstacles: Vec<Obstacle>,
    /// Faults for the overlay.
    pub faults: Vec<FaultMark>,
    /// Whether the ground plane exists.
    pub ground: bool,
    /// The scenario's video options.
    #[serde(default)]
    pub video: crate::scenario::VideoConfig,
    /// The vehicles of a fleet run, each with its own run folder (empty, and not written, for
    /// a one-vehicle run: the scene's own visuals and rotors are the vehicle). A fleet's
    /// top-level `scene.json` describes the shared world: obstacles, ground, video.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub vehicles: Vec<SceneVehicle>,
}

impl SceneDescription {
    /// The airframe's span, m: twice the largest horizontal distance of a rotor tip (or, without
    /// rotors, of a visual's bounding sphere) from the body origin; the camera and the markers
    /// of a video scale with it. [`crate::replay`]'s fallback span when neither exists.
    pub fn span_m(&self) -> f64 {
        let rotors = self
            .rotors
            .iter()
            .map(|r| r.position_m[0].hypot(r.position_m[1]) + r.radius_m.abs());
        let visuals = self.visuals.iter().map(|v| {
            let half = match &v.shape {
                VisualShape::Box { size_m } => 0.5 * size_m[0].hypot(size_m[1]),
                VisualShape::Cylinder { radius_m, .. } => *radius_m,
                VisualShape::Sphere { radius_m } => *radius_m,
                VisualShape::Mesh { .. } => 0.0,
            };
            v.xyz_m[0].hypot(v.xyz_m[1]) + half.abs()
        });
        let reach = if self.rotors.is_empty() {
            visuals.fold(0.0, f64::max)
        } else {
            rotors.fold(0.0, f64::max)
        };
        if reach.is_finite() && reach > 1e-3 {
            2.0 * reach
        } else {
            FALLBACK_SPAN_M
        }
    }
}

/// Span assumed when a scene has neither rotors nor sized visuals, m.
pub const FALLBACK_SPAN_M: f64 = 0.45;

fn visuals_of(af: &Airframe) -> Vec<VisualItem> {
    let mut out: Vec<VisualItem> = af
        .visuals
        .iter()
        .map(|v| {
            let rgba = v.rgba.map_or([0.25, 0.25, 0.3, 1.0], |c| c.map(|x| x as f32));
            let shape = match &v.shape {
                Shape::Box { size_m } => VisualShape::Box { size_m: *size_m },
                Shape::Cylinder { radius_m, length_m } => VisualShape::Cylinder {
                    radius_m: *radius_m,
                    length_m: *length_m,
                },
                Shape::Capsule { radius_m, length_m } => VisualShape::Cylinder {
                    radius_m: *radius_m,
                    length_m: length_m + 2.0 * radius_m,
                },
                Shape::Sphere { radius_m } => VisualShape::Sphere { radius_m: *radius_m },
                Shape::Mesh { path, scale } => {
                    if crate::world::load_mesh(path).is_ok() {
                        VisualShape::Mesh {
                            path: path.clone(),
                            scale: *scale,
                        }
                    } else {
                        // COLLADA and other formats: a box the size of the rotor layout.
                        let r = af
                            .rotors
                            .iter()
                            .map(|r| r.position_m[0].hypot(r.position_m[1]))
                            .fold(0.02, f64::max);
                        VisualShape::Box {
                            size_m: [0.6 * r, 0.6 * r, 0.25 * r],
                        }
                    }
                }
            };
            VisualItem {
                shape,
                xyz_m: v.pose.xyz_m,
                rpy_rad: v.pose.rpy_rad,
                rgba,
            }
        })
        .collect();
    // Arms from the centre to each rotor, so every airframe reads as a multirotor.
    for r in &af.rotors {
        let [x, y, z] = r.position_m;
        let len = x.hypot(y);
        out.push(VisualItem {
            shape: VisualShape::Box {
                size_m: [len, 0.08 * len.max(0.05), 0.04 * len.max(0.05)],
            },
            xyz_m: [x / 2.0, y / 2.0, z],
            rpy_rad: [0.0, 0.0, y.atan2(x)],
            rgba: [0.15, 0.15, 0.18, 1.0],
        });
    }
    out
}

/// The snake_case name serde gives a value (e.g. `gyro_p`).
fn serde_name<T: Serialize>(v: &T) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|v| v.as_str().map(String::from))
        .unwrap_or_default()
}

fn fault_marks(sc: &Scenario) -> Vec<FaultMark> {
    let mut marks = Vec::new();
    // Faults that change nothing (the no-fault point of a study) have no onset to mark.
    for f in sc.faults.sensor.iter().filter(|f| !f.signal.is_null()) {
        marks.push(FaultMark {
            label: format!("{} sensor fault", serde_name(&f.channel)),
            onset_s: f.start_s,
            end_s: f.end_s,
        });
    }
    for f in sc.faults.actuator.iter().filter(|f| !f.signal.is_null()) {
        marks.push(FaultMark {
            label: format!("{} input fault", serde_name(&f.channel)),
            onset_s: f.start_s,
            end_s: f.end_s,
        });
    }
    for f in sc.faults.rotor.iter().filter(|f| !f.effect.is_null()) {
        let what = match f.effect {
            RotorEffect::LossOfEffectiveness { fraction } => format!("loses {:.0} %", 100.0 * fraction),
            RotorEffect::Stuck { .. } => "stuck".to_string(),
            RotorEffect::Failure => "failure".to_string(),
            RotorEffect::TimeConstant { time_constant_s } => format!("time constant {time_constant_s} s"),
        };
        marks.push(FaultMark {
            label: format!("rotor {} {what}", f.rotor),
            onset_s: f.start_s,
            end_s: f.end_s,
        });
    }
    for f in &sc.faults.battery {
        let cells = if f.cells_lost == 1 { "cell" } else { "cells" };
        marks.push(FaultMark {
            label: format!("battery loses {} {cells}", f.cells_lost),
            onset_s: f.start_s,
            end_s: None,
        });
    }
    for f in &sc.faults.camera {
        marks.push(FaultMark {
            label: format!("camera {} {}", f.camera, f.effect.name()),
            onset_s: f.start_s,
            end_s: f.end_s,
        });
    }
    marks.sort_by(|a, b| a.onset_s.total_cmp(&b.onset_s));
    marks
}

impl SceneDescription {
    /// The scene of a run of `sc` with `controller`. The paper plant has no URDF: its vehicle
    /// is drawn as the paper airframe (`urdf/paper_quad.urdf`).
    pub fn of(sc: &Scenario, controller: &str, plant: &str) -> Result<Self, Error> {
        let path = sc
            .airframe
            .clone()
            .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/paper_quad.urdf"));
        let af = crate::airframe::load(&path)?;
        let reach = af
            .rotors
            .iter()
            .map(|r| r.position_m[0].hypot(r.position_m[1]))
            .fold(0.0, f64::max);
        Ok(Self {
            scenario: sc.name.clone(),
            controller: controller.to_string(),
            plant: plant.to_string(),
            airframe: sc
                .airframe
                .as_deref()
                .and_then(Path::file_name)
                .map(|n| n.to_string_lossy().into_owned()),
            visuals: visuals_of(&af),
            rotors: af
                .rotors
                .iter()
                .map(|r| RotorVisual {
                    position_m: r.position_m,
                    radius_m: 0.45 * reach,
                    spin: r.spin.rotation_sign(),
                })
                .collect(),
            obstacles: sc.world.obstacles.clone(),
            faults: fault_marks(sc),
            // The fast plant has no ground (it can fall through z = 0).
            ground: sc.plant.kind == crate::scenario::PlantKind::Rigid && sc.plant.rigid.ground,
            video: sc.video.clone(),
            vehicles: Vec::new(),
        })
    }

    /// Writes `scene.json`.
    pub fn write(&self, path: &Path) -> Result<(), Error> {
        crate::summary::write_json(path, self)
    }

    /// Reads `scene.json`: a regular file of at most [`crate::limits::MAX_SCENE_BYTES`], with
    /// obstacles that pass the scenario's checks (sizes, mesh files).
    pub fn read(path: &Path) -> Result<Self, Error> {
        let bad = |message: String| SimError::RunFile {
            path: path.to_path_buf(),
            what: "scene description",
            message,
        };
        let text = crate::files::read_text(path, crate::limits::MAX_SCENE_BYTES)
            .map_err(|e| bad(format!("cannot read: {e}")))?;
        let scene: Self = serde_json::from_str(&text).map_err(|e| bad(format!("not valid: {e}")))?;
        let world = crate::world::WorldConfig {
            obstacles: scene.obstacles.clone(),
            ..Default::default()
        };
        crate::world::validate(&world)
            .map_err(|e| bad(format!("`{}`: {}", e.key.replacen("world.", "", 1), e.reason)))?;
        for (i, r) in scene.rotors.iter().enumerate() {
            crate::check::finite3(&format!("rotors[{i}].position_m"), &r.position_m)
                .and_then(|()| {
                    crate::check::non_negative_at_most(
                        format!("rotors[{i}].radius_m"),
                        r.radius_m,
                        crate::limits::MAX_SIZE_M,
                        "m",
                    )
                })
                .map_err(|e| bad(e.to_string()))?;
        }
        for (i, v) in scene.vehicles.iter().enumerate() {
            let inside = !v.dir.is_empty()
                && Path::new(&v.dir)
                    .components()
                    .all(|c| matches!(c, std::path::Component::Normal(_)));
            if v.name.trim().is_empty() {
                return Err(bad(format!("`vehicles[{i}].name` is empty")).into());
            }
            if !inside {
                return Err(bad(format!(
                    "`vehicles[{i}].dir` must be a relative path inside the run folder, got `{}`",
                    v.dir
                ))
                .into());
            }
            if scene.vehicles[..i].iter().any(|o| o.name == v.name) {
                return Err(bad(format!("`vehicles[{i}].name`: `{}` appears twice", v.name)).into());
            }
        }
        Ok(scene)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> SceneDescription {
        SceneDescription {
            scenario: "s".into(),
            controller: "pid".into(),
            plant: "rigid".into(),
            airframe: None,
            visuals: Vec::new(),
            rotors: Vec::new(),
            obstacles: Vec::new(),
            faults: Vec::new(),
            ground: true,
            video: Default::default(),
            vehicles: Vec::new(),
        }
    }

    #[test]
    fn a_one_vehicle_scene_is_written_without_a_vehicle_list_and_a_fleet_one_round_trips() {
        let one = serde_json::to_string(&scene()).unwrap();
        assert!(!one.contains("vehicles"), "{one}");
        let fleet = SceneDescription {
            vehicles: vec![SceneVehicle {
                name: "lead".into(),
                dir: "vehicles/lead".into(),
            }],
            ..scene()
        };
        let text = serde_json::to_string(&fleet).unwrap();
        assert!(
            text.contains(r#""vehicles":[{"name":"lead","dir":"vehicles/lead"}]"#),
            "{text}"
        );
        assert_eq!(serde_json::from_str::<SceneDescription>(&text).unwrap(), fleet);
        assert_eq!(serde_json::from_str::<SceneDescription>(&one).unwrap(), scene());
    }
}
