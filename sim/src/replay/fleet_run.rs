//! A multi-vehicle ("fleet") run folder read back ([`FleetRun`]): the shared world's
//! `scene.json`, whose `vehicles` list names each vehicle's one-vehicle run folder
//! (`log.csv`, `scene.json`, `summary.json`).

use std::path::{Path, PathBuf};

use crate::error::{Error, SimError};
use crate::log::Recording;
use crate::scene::SceneDescription;

/// One vehicle of a [`FleetRun`].
#[derive(Debug, Clone)]
pub struct FleetVehicle {
    /// Its name.
    pub name: String,
    /// Its run folder.
    pub dir: PathBuf,
    /// Its scene (visuals, rotors, fault marks).
    pub scene: SceneDescription,
    /// Its log.
    pub log: Recording,
    /// How its run ended (`summary.json`'s `status`; `unknown` without one).
    pub status: String,
    /// Warnings about its log (a last line cut short and left out).
    pub warnings: Vec<String>,
}

/// A fleet run folder, read.
#[derive(Debug, Clone)]
pub struct FleetRun {
    /// The shared world (obstacles, ground, video options) and the vehicle list.
    pub world: SceneDescription,
    /// The vehicles, in the list's order.
    pub vehicles: Vec<FleetVehicle>,
}

impl FleetRun {
    /// Reads the fleet run in `dir` whose top-level `scene.json` is `world` (it lists the vehicles):
    /// each listed vehicle's `scene.json`, `log.csv` and `summary.json`. A missing folder or
    /// file, a bad scene or a log without rows is an error naming the file.
    pub fn read(dir: &Path, world: SceneDescription) -> Result<Self, Error> {
        let top = dir.join("scene.json");
        if world.vehicles.is_empty() {
            return Err(SimError::RunFile {
                path: top,
                what: "scene description",
                message: "lists no vehicles: not a fleet run".into(),
            }
            .into());
        }
        let mut vehicles = Vec::new();
        for v in &world.vehicles {
            let vdir = dir.join(&v.dir);
            if !vdir.is_dir() {
                return Err(SimError::RunFile {
                    path: top,
                    what: "scene description",
                    message: format!("vehicle `{}`: no run folder {}", v.name, vdir.display()),
                }
                .into());
            }
            let scene = SceneDescription::read(&vdir.join("scene.json"))?;
            let (log, cut, csv) = crate::run_log::read_run_log(&vdir)?;
            if log.is_empty() {
                return Err(SimError::RunFile {
                    path: csv,
                    what: "run log",
                    message: "no rows".into(),
                }
                .into());
            }
            let warnings = cut
                .then(|| format!("{}: its last line is incomplete (left out)", csv.display()))
                .into_iter()
                .collect();
            let status = crate::files::read_text(&vdir.join("summary.json"), crate::limits::MAX_SUMMARY_BYTES)
                .ok()
                .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
                .and_then(|v| v["status"].as_str().map(String::from))
                .unwrap_or_else(|| "unknown".into());
            vehicles.push(FleetVehicle {
                name: v.name.clone(),
                dir: vdir,
                scene,
                log,
                status,
                warnings,
            });
        }
        Ok(Self { world, vehicles })
    }
}
