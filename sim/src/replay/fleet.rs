//! A fleet run's scene at a given time ([`FleetBuilder`]): the shared world (obstacles) and
//! every vehicle ([`super::vehicle::VehicleTrack`]) in one view, each labelled with its name,
//! the label red and naming the fault from each of the vehicle's fault onsets; the overlay's
//! fault list names the vehicle. A vehicle whose log has ended stays at its last pose.

use super::camera::CameraConfig;
use super::fleet_camera::FleetCamera;
use super::fleet_run::FleetRun;
use super::frame::{SKY_RGB, wind_line};
use super::meshes::Meshes;
use super::vehicle::VehicleTrack;
use crate::error::Error;
use crate::render::{Label, Object, Renderer, Scene};
use crate::scene::FaultMark;

/// A vehicle's label colour before its first fault.
pub const LABEL_RGBA: [f32; 4] = [1.0, 1.0, 1.0, 1.0];
/// A vehicle's label colour from its first fault's onset.
pub const FAULT_LABEL_RGBA: [f32; 4] = [1.0, 0.2, 0.15, 1.0];

/// The fault of `faults` whose onset is the latest before `t_s`, if any.
pub fn latest_fault(faults: &[FaultMark], t_s: f64) -> Option<&FaultMark> {
    faults
        .iter()
        .filter(|f| t_s > f.onset_s)
        .max_by(|a, b| a.onset_s.total_cmp(&b.onset_s))
}

/// The label of vehicle `name` at `t_s`: its name, or from a fault's onset `name: fault` in
/// red.
pub fn vehicle_label(name: &str, faults: &[FaultMark], t_s: f64, position_m: [f64; 3]) -> Label {
    match latest_fault(faults, t_s) {
        Some(f) => Label {
            position_m,
            text: format!("{name}: {}", f.label),
            rgba: FAULT_LABEL_RGBA,
        },
        None => Label {
            position_m,
            text: name.to_string(),
            rgba: LABEL_RGBA,
        },
    }
}

/// Builds the scene of a fleet run at successive times (times must not decrease).
pub struct FleetBuilder<'a> {
    run: &'a FleetRun,
    statics: Vec<Object>,
    /// The logged poses of the dynamic obstacles in each vehicle's log (an obstacle is drawn
    /// where the first log that has its pose puts it).
    obstacles: Vec<super::ObstacleTrack>,
    tracks: Vec<VehicleTrack<'a>>,
    camera: FleetCamera,
}

impl<'a> FleetBuilder<'a> {
    /// Uploads the world's and every vehicle's meshes to `renderer`; `camera` places the view
    /// ([`FleetCamera`]).
    pub fn new(renderer: &mut Renderer, run: &'a FleetRun, camera: CameraConfig) -> Result<Self, Error> {
        let mut meshes = Meshes::new(renderer);
        let mut tracks = Vec::new();
        for v in &run.vehicles {
            tracks.push(VehicleTrack::new(
                renderer,
                &mut meshes,
                &v.scene,
                &v.log,
                v.dir.join("log.csv"),
            )?);
        }
        let obstacles = run
            .vehicles
            .iter()
            .map(|v| super::ObstacleTrack::new(&run.world.obstacles, &v.log))
            .collect();
        let (w, h) = renderer.size();
        Ok(Self {
            run,
            statics: meshes.statics(&run.world.obstacles, renderer)?,
            obstacles,
            tracks,
            camera: FleetCamera::new(camera, f64::from(w) / f64::from(h.max(1))),
        })
    }

    /// The frames of a video at `fps`: up to the end of the longest log.
    pub fn frame_count(&self, fps: u32) -> u64 {
        let end = self
            .run
            .vehicles
            .iter()
            .filter_map(|v| v.log.column("t").and_then(|t| t.last().copied()))
            .fold(0.0, f64::max);
        (end * f64::from(fps)).floor() as u64 + 1
    }

    /// The scene at time `t_s`.
    pub fn scene_at(&mut self, t_s: f64) -> Scene {
        let run = self.run;
        let rows: Vec<Option<&'a [f64]>> = self
            .tracks
            .iter_mut()
            .zip(&run.vehicles)
            .map(|(track, v)| track.seek(&v.log, t_s))
            .collect();
        let mut objects = self.statics.clone();
        for (i, o) in objects.iter_mut().enumerate() {
            // The first vehicle's log that has the obstacle's pose.
            let logged = self.obstacles.iter().zip(&rows).find(|(track, _)| track.is_logged(i));
            if let Some((track, Some(row))) = logged {
                (o.position_m, o.rotation_wxyz) = track.pose(i, row, (o.position_m, o.rotation_wxyz));
            }
        }
        let mut lines = Vec::new();
        let mut labels = Vec::new();
        let (mut faults, mut ended, mut wind) = (Vec::new(), Vec::new(), None);
        let (mut positions, mut yaws, mut spans) = (Vec::new(), Vec::new(), Vec::new());
        for ((track, v), row) in self.tracks.iter_mut().zip(&run.vehicles).zip(rows) {
            let Some(row) = row else {
                continue; // the reader refuses logs without rows
            };
            let pose = track.draw(&v.log, row, t_s, &mut objects, &mut lines);
            wind = wind.or(pose.wind_m_s);
            labels.push(vehicle_label(&v.name, &v.scene.faults, t_s, pose.p_m));
            for f in &v.scene.faults {
                if t_s > f.onset_s && f.end_s.is_none_or(|e| t_s <= e) {
                    faults.push(format!("{:.1} s: {}: {}", f.onset_s, v.name, f.label));
                }
            }
            if track.at_end(&v.log) {
                ended.push(format!("{}: {}", v.name, v.status));
            }
            positions.push(pose.p_m);
            yaws.push(pose.yaw_rad);
            spans.push(track.span_m());
        }
        let mut overlay = vec![
            format!("t = {t_s:6.2} s   {} vehicles", self.run.vehicles.len()),
            self.run.world.scenario.clone(),
        ];
        overlay.extend(wind.map(wind_line));
        overlay.extend(faults);
        overlay.extend(ended);
        Scene {
            camera: self.camera.camera(t_s, &positions, &yaws, &spans),
            objects,
            lines,
            overlay,
            labels,
            sky_rgb: SKY_RGB,
        }
    }
}
