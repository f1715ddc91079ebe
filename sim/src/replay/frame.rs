//! One run's scene at a given time: the vehicle from its logged pose, rotor discs turning at
//! the logged speeds and coloured by health, obstacles (dynamic ones at their logged pose),
//! trail, reference, wind arrow, overlay.

use nalgebra::{UnitQuaternion, Vector3};
use quadsim_controllers::frames;

use super::camera::CameraConfig;
use crate::error::{Error, SimError};
use crate::log::Recording;
use crate::render::{MeshId, MeshSource, Object, Polyline, Renderer, Scene};
use crate::scene::{SceneDescription, VisualShape};
use crate::world::ObstacleShape;

/// Quaternion `[w, x, y, z]` of fixed-axis roll, pitch, yaw (URDF rpy = Z-Y-X Euler).
fn q_rpy(rpy: [f64; 3]) -> [f64; 4] {
    frames::quat_to_wxyz(&frames::quat_from_euler_zyx(rpy))
}

/// `v` rotated by `q`.
fn rotate(q: &UnitQuaternion<f64>, v: [f64; 3]) -> [f64; 3] {
    (q * Vector3::from(v)).into()
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// A mesh and how to place it in its owner's frame.
struct Part {
    mesh: MeshId,
    xyz_m: [f64; 3],
    q: UnitQuaternion<f64>,
    scale: [f64; 3],
    rgba: [f32; 4],
}

/// Column indices of the log the frames read.
struct Cols {
    t: usize,
    pos: [usize; 3],
    quat: [usize; 4],
    yaw: usize,
    reference: [usize; 3],
    wind: Option<[usize; 3]>,
    speeds: Vec<usize>,
    health: Vec<Option<usize>>,
    /// The logged poses of the dynamic obstacles (`statics[i]` is obstacle `i`).
    obstacles: super::ObstacleTrack,
}

fn col(log: &Recording, name: &str) -> Result<usize, Error> {
    log.index(name).ok_or_else(|| {
        Error::from(SimError::RunFile {
            path: "log.csv".into(),
            what: "run log",
            message: format!("no column `{name}`"),
        })
    })
}

/// Builds the scene of one run at successive times (times must not decrease).
pub struct FrameBuilder<'a> {
    scene: &'a SceneDescription,
    status: &'a str,
    camera: CameraConfig,
    /// The airframe's span, rotor tip to rotor tip, m (scales the camera and the markers).
    span_m: f64,
    cols: Cols,
    statics: Vec<Object>,
    body: Vec<Part>,
    disc: MeshId,
    blade: MeshId,
    marker: MeshId,
    row: usize,
    last_t: f64,
    blade_angle: Vec<f64>,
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
        let (cube, cyl, ball) = (
            renderer.add_mesh(MeshSource::UnitBox),
            renderer.add_mesh(MeshSource::UnitCylinder),
            renderer.add_mesh(MeshSource::UnitSphere),
        );
        let mesh_of = |shape: &VisualShape, renderer: &mut Renderer| -> Result<(MeshId, [f64; 3]), Error> {
            Ok(match shape {
                VisualShape::Box { size_m } => (cube, *size_m),
                VisualShape::Cylinder { radius_m, length_m } => (cyl, [*radius_m, *radius_m, *length_m]),
                VisualShape::Sphere { radius_m } => (ball, [*radius_m; 3]),
                VisualShape::Mesh { path, scale } => {
                    let m = crate::world::load_mesh(path).map_err(|e| Error::Render {
                        path: path.clone(),
                        source: Box::new(e),
                    })?;
                    let id = renderer.add_mesh(MeshSource::Triangles {
                        vertices: m.vertices.iter().map(|v| v.map(|x| x as f32)).collect(),
                        triangles: m.triangles,
                    });
                    (id, *scale)
                }
            })
        };
        let mut body = Vec::new();
        for v in &scene.visuals {
            let (mesh, scale) = mesh_of(&v.shape, renderer)?;
            body.push(Part {
                mesh,
                xyz_m: v.xyz_m,
                q: frames::quat_from_euler_zyx(v.rpy_rad),
                scale,
                rgba: v.rgba,
            });
        }
        let mut statics = Vec::new();
        for o in &scene.obstacles {
            let rgba = o
                .color_rgb
                .map_or([0.6, 0.6, 0.62, 1.0], |c| [c[0] as f32, c[1] as f32, c[2] as f32, 1.0]);
            let (mesh, scale) = match &o.shape {
                ObstacleShape::Box { size_m } => (cube, *size_m),
                ObstacleShape::Cylinder { radius_m, length_m } => (cyl, [*radius_m, *radius_m, *length_m]),
                ObstacleShape::Sphere { radius_m } => (ball, [*radius_m; 3]),
                ObstacleShape::Mesh { path, scale } => mesh_of(
                    &VisualShape::Mesh {
                        path: path.clone(),
                        scale: *scale,
                    },
                    renderer,
                )?,
            };
            statics.push(Object {
                mesh,
                position_m: o.position_m,
                rotation_wxyz: q_rpy(o.rpy_rad),
                scale,
                rgba,
            });
        }
        let rotors = scene.rotors.len();
        let cols = Cols {
            t: col(log, "t")?,
            pos: [col(log, "x")?, col(log, "y")?, col(log, "z")?],
            quat: [col(log, "qw")?, col(log, "qx")?, col(log, "qy")?, col(log, "qz")?],
            yaw: col(log, "yaw")?,
            reference: [col(log, "ref_x")?, col(log, "ref_y")?, col(log, "ref_z")?],
            wind: match (log.index("wind_x"), log.index("wind_y"), log.index("wind_z")) {
                (Some(a), Some(b), Some(c)) => Some([a, b, c]),
                _ => None,
            },
            speeds: (1..=rotors)
                .map(|i| col(log, &format!("w{i}")))
                .collect::<Result<_, _>>()?,
            health: (1..=rotors).map(|i| log.index(&format!("health_w{i}"))).collect(),
            obstacles: super::ObstacleTrack::new(&scene.obstacles, log),
        };
        Ok(Self {
            scene,
            status,
            camera,
            span_m: scene.span_m(),
            cols,
            statics,
            body,
            disc: renderer.add_mesh(MeshSource::Disc),
            blade: cube,
            marker: ball,
            row: 0,
            last_t: 0.0,
            blade_angle: vec![0.0; rotors],
        })
    }

    /// The scene at time `t_s` (the last row of `log` at or before it; `log` must be the one
    /// given to [`FrameBuilder::new`], possibly longer now).
    pub fn scene_at(&mut self, log: &Recording, t_s: f64) -> Scene {
        let rows = log.len();
        if rows == 0 {
            // Nothing logged yet (a live run before its first row): the static scene only.
            return Scene {
                camera: crate::render::Camera::looking_at([-6.0, -8.0, 5.0], [0.0; 3]),
                objects: self.statics.clone(),
                lines: Vec::new(),
                overlay: vec![format!("{}: nothing logged", self.scene.scenario)],
                sky_rgb: [0.45, 0.62, 0.85],
            };
        }
        while self.row + 1 < rows && log.row(self.row + 1)[self.cols.t] <= t_s {
            self.row += 1;
        }
        let row = log.row(self.row.min(rows.saturating_sub(1)));
        let c = &self.cols;
        let p = c.pos.map(|i| row[i]);
        let q = frames::quat_from_wxyz(c.quat.map(|i| row[i]));
        let dt = (t_s - self.last_t).max(0.0);
        self.last_t = t_s;
        let mut objects = self.statics.clone();
        for (i, o) in objects.iter_mut().enumerate() {
            (o.position_m, o.rotation_wxyz) = c.obstacles.pose(i, row, (o.position_m, o.rotation_wxyz));
        }
        for part in &self.body {
            objects.push(Object {
                mesh: part.mesh,
                position_m: add(p, rotate(&q, part.xyz_m)),
                rotation_wxyz: frames::quat_to_wxyz(&(q * part.q)),
                scale: part.scale,
                rgba: part.rgba,
            });
        }
        for (k, r) in self.scene.rotors.iter().enumerate() {
            let w = row[c.speeds[k]];
            let health = c.health[k].map_or(1.0, |i| row[i]).clamp(0.0, 1.0) as f32;
            // Healthy green to failed red.
            let rgba = [0.15 + 0.8 * (1.0 - health), 0.2 + 0.6 * health, 0.2, 0.55];
            let hub = add(p, rotate(&q, add(r.position_m, [0.0, 0.0, 0.01])));
            objects.push(Object {
                mesh: self.disc,
                position_m: hub,
                rotation_wxyz: frames::quat_to_wxyz(&q),
                scale: [r.radius_m, r.radius_m, 1.0],
                rgba,
            });
            // A blade turning at the logged speed (seen through the frame rate, it aliases).
            self.blade_angle[k] = (self.blade_angle[k] + r.spin * w * dt) % std::f64::consts::TAU;
            let a = self.blade_angle[k];
            let qb = q * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a);
            objects.push(Object {
                mesh: self.blade,
                position_m: add(hub, rotate(&q, [0.0, 0.0, 0.005])),
                rotation_wxyz: frames::quat_to_wxyz(&qb),
                scale: [2.0 * r.radius_m, 0.12 * r.radius_m, 0.004],
                rgba: [0.1, 0.1, 0.1, 1.0],
            });
        }
        let reference = c.reference.map(|i| row[i]);
        objects.push(Object {
            mesh: self.marker,
            position_m: reference,
            rotation_wxyz: [1.0, 0.0, 0.0, 0.0],
            // A sphere of a seventh of the span: beside the vehicle, not around it.
            scale: [self.span_m / 7.0; 3],
            rgba: [1.0, 0.85, 0.1, 0.9],
        });
        // The last 10 s of the path, every 0.1 s.
        let t_now = row[c.t];
        let mut trail = Vec::new();
        let mut k = self.row;
        let log_rate_hz = if t_now > 0.0 { self.row as f64 / t_now } else { 1.0 };
        let stride = ((0.1 * log_rate_hz).round() as usize).max(1);
        loop {
            let r = log.row(k);
            if t_now - r[c.t] > 10.0 {
                break;
            }
            trail.push(c.pos.map(|i| r[i]));
            if k < stride {
                break;
            }
            k -= stride;
        }
        let mut lines = vec![Polyline {
            points_m: trail,
            rgba: [0.95, 0.5, 0.1, 0.9],
            width_px: 2.0,
        }];
        let wind = c.wind.map(|wc| wc.map(|i| row[i]));
        if let Some(wind) = wind {
            let speed = (wind[0] * wind[0] + wind[1] * wind[1] + wind[2] * wind[2]).sqrt();
            if speed > 0.05 {
                // Above the vehicle, half a span long per m/s.
                let base = add(p, [0.0, 0.0, 1.3 * self.span_m]);
                lines.push(Polyline {
                    points_m: vec![base, add(base, wind.map(|v| 0.55 * self.span_m * v))],
                    rgba: [0.2, 0.8, 1.0, 1.0],
                    width_px: 3.0,
                });
            }
        }
        let mut overlay = vec![
            format!("t = {:6.2} s   {}", t_now, self.scene.controller),
            match &self.scene.airframe {
                Some(a) => format!("{}, {} plant, {a}", self.scene.scenario, self.scene.plant),
                None => format!("{}, {} plant", self.scene.scenario, self.scene.plant),
            },
            format!("pos ({:.2}, {:.2}, {:.2}) m", p[0], p[1], p[2]),
        ];
        if let Some(w) = wind {
            let horizontal = w[0].hypot(w[1]);
            overlay.push(format!(
                "wind {:.1} m/s from {:03.0} deg, vertical {:+.1} m/s",
                horizontal,
                // The direction it blows from, clockwise from north (+y), as weather reports.
                (w[0].atan2(w[1]).to_degrees() + 180.0).rem_euclid(360.0),
                w[2]
            ));
        }
        for f in &self.scene.faults {
            if t_now > f.onset_s && f.end_s.is_none_or(|e| t_now <= e) {
                overlay.push(format!("{:.1} s: {}", f.onset_s, f.label));
            }
        }
        if self.row + 1 >= rows && !self.status.is_empty() {
            overlay.push(format!("status: {}", self.status));
        }
        let camera = self.camera.camera(p, row[c.yaw], self.span_m);
        Scene {
            camera,
            objects,
            lines,
            overlay,
            sky_rgb: [0.45, 0.62, 0.85],
        }
    }
}
