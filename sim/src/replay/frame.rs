//! One run's scene at a given time: its vehicle ([`super::vehicle::VehicleTrack`]), the
//! obstacles (dynamic ones at their logged pose) and the overlay.

use super::camera::CameraConfig;
use super::meshes::Meshes;
use super::vehicle::VehicleTrack;
use crate::error::Error;
use crate::log::Recording;
use crate::render::{Object, Renderer, Scene};
use crate::scene::SceneDescription;

/// The sky's colour at the zenith.
pub(crate) const SKY_RGB: [f32; 3] = [0.45, 0.62, 0.85];

/// Builds the scene of one run at successive times (times must not decrease).
pub struct FrameBuilder<'a> {
    status: &'a str,
    camera: CameraConfig,
    statics: Vec<Object>,
    /// The logged poses of the dynamic obstacles (`statics[i]` is obstacle `i`).
    obstacles: super::ObstacleTrack,
    vehicle: VehicleTrack<'a>,
}

impl<'a> FrameBuilder<'a> {
    /// Uploads the run's meshes to `renderer` and finds the columns it reads in `log` (the
    /// log may still be growing: [`FrameBuilder::scene_at`] takes it each time). `status` is
    /// shown on the last row (empty: nothing).
    pub fn new(
        renderer: &mut Renderer,
        scene: &'a SceneDescription,
        log: &Recording,
        status: &'a str,
        camera: CameraConfig,
    ) -> Result<Self, Error> {
        let mut meshes = Meshes::new(renderer);
        let vehicle = VehicleTrack::new(renderer, &mut meshes, scene, log, "log.csv".into())?;
        Ok(Self {
            status,
            camera,
            statics: meshes.statics(&scene.obstacles, renderer)?,
            obstacles: super::ObstacleTrack::new(&scene.obstacles, log),
            vehicle,
        })
    }

    /// The scene at time `t_s` (the last row of `log` at or before it; `log` must be the one
    /// given to [`FrameBuilder::new`], possibly longer now).
    pub fn scene_at(&mut self, log: &Recording, t_s: f64) -> Scene {
        let scene = self.vehicle.scene();
        let Some(row) = self.vehicle.seek(log, t_s) else {
            // Nothing logged yet (a live run before its first row): the static scene only.
            return Scene {
                camera: crate::render::Camera::looking_at([-6.0, -8.0, 5.0], [0.0; 3]),
                objects: self.statics.clone(),
                lines: Vec::new(),
                overlay: vec![format!("{}: nothing logged", scene.scenario)],
                labels: Vec::new(),
                sky_rgb: SKY_RGB,
            };
        };
        let mut objects = self.statics.clone();
        for (i, o) in objects.iter_mut().enumerate() {
            (o.position_m, o.rotation_wxyz) = self.obstacles.pose(i, row, (o.position_m, o.rotation_wxyz));
        }
        let mut lines = Vec::new();
        let pose = self.vehicle.draw(log, row, t_s, &mut objects, &mut lines);
        let (t_now, p) = (pose.t_s, pose.p_m);
        let mut overlay = vec![
            format!("t = {:6.2} s   {}", t_now, scene.controller),
            match &scene.airframe {
                Some(a) => format!("{}, {} plant, {a}", scene.scenario, scene.plant),
                None => format!("{}, {} plant", scene.scenario, scene.plant),
            },
            format!("pos ({:.2}, {:.2}, {:.2}) m", p[0], p[1], p[2]),
        ];
        if let Some(w) = pose.wind_m_s {
            overlay.push(wind_line(w));
        }
        for f in &scene.faults {
            if t_now > f.onset_s && f.end_s.is_none_or(|e| t_now <= e) {
                overlay.push(format!("{:.1} s: {}", f.onset_s, f.label));
            }
        }
        if self.vehicle.at_end(log) && !self.status.is_empty() {
            overlay.push(format!("status: {}", self.status));
        }
        let camera = self.camera.camera(p, pose.yaw_rad, self.vehicle.span_m());
        Scene {
            camera,
            objects,
            lines,
            overlay,
            labels: Vec::new(),
            sky_rgb: SKY_RGB,
        }
    }
}

/// The overlay line of the wind `w` (m/s): horizontal speed, the direction it blows from and
/// the vertical part.
pub(super) fn wind_line(w: [f64; 3]) -> String {
    let horizontal = w[0].hypot(w[1]);
    format!(
        "wind {:.1} m/s from {:03.0} deg, vertical {:+.1} m/s",
        horizontal,
        // The direction it blows from, clockwise from north (+y), as weather reports.
        (w[0].atan2(w[1]).to_degrees() + 180.0).rem_euclid(360.0),
        w[2]
    )
}
