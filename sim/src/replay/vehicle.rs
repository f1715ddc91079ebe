//! One vehicle of a replay at successive times ([`VehicleTrack`]): its parts from the logged
//! pose, rotor discs turning at the logged speeds and coloured by health, its reference
//! marker, trail and wind arrow. A run's frame ([`super::FrameBuilder`]) has one; a fleet's
//! ([`super::FleetBuilder`]) one per vehicle.

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use quadsim_controllers::frames;

use super::meshes::{AddMesh, Meshes};
use crate::error::{Error, SimError};
use crate::log::Recording;
use crate::render::{MeshId, Object, Polyline};
use crate::scene::SceneDescription;

/// `v` rotated by `q`.
fn rotate(q: &UnitQuaternion<f64>, v: [f64; 3]) -> [f64; 3] {
    (q * Vector3::from(v)).into()
}

pub(crate) fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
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

/// A vehicle's body: the visuals of its scene description, placed by its pose.
pub(crate) struct Body {
    parts: Vec<Part>,
}

impl Body {
    /// Uploads the meshes of `scene`'s visuals to `renderer`.
    pub fn new(renderer: &mut impl AddMesh, meshes: &Meshes, scene: &SceneDescription) -> Result<Self, Error> {
        let mut parts = Vec::new();
        for v in &scene.visuals {
            let (mesh, scale) = meshes.shape(&v.shape, renderer)?;
            parts.push(Part {
                mesh,
                xyz_m: v.xyz_m,
                q: frames::quat_from_euler_zyx(v.rpy_rad),
                scale,
                rgba: v.rgba,
            });
        }
        Ok(Self { parts })
    }

    /// Appends the parts of the body at position `p` (m) and attitude `q` (body to world).
    pub fn push(&self, p: [f64; 3], q: &UnitQuaternion<f64>, objects: &mut Vec<Object>) {
        for part in &self.parts {
            objects.push(Object {
                mesh: part.mesh,
                position_m: add(p, rotate(q, part.xyz_m)),
                rotation_wxyz: frames::quat_to_wxyz(&(q * part.q)),
                scale: part.scale,
                rgba: part.rgba,
            });
        }
    }
}

/// Column indices of the log a vehicle's frames read.
struct Cols {
    t: usize,
    pos: [usize; 3],
    quat: [usize; 4],
    yaw: usize,
    reference: [usize; 3],
    wind: Option<[usize; 3]>,
    speeds: Vec<usize>,
    health: Vec<Option<usize>>,
}

impl Cols {
    /// Finds the columns of a vehicle with `rotors` rotors in `log` (read from `path`, named
    /// in the error when one is missing).
    fn new(log: &Recording, rotors: usize, path: &Path) -> Result<Self, Error> {
        let col = |name: &str| {
            log.index(name).ok_or_else(|| {
                Error::from(SimError::RunFile {
                    path: path.to_path_buf(),
                    what: "run log",
                    message: format!("no column `{name}`"),
                })
            })
        };
        Ok(Self {
            t: col("t")?,
            pos: [col("x")?, col("y")?, col("z")?],
            quat: [col("qw")?, col("qx")?, col("qy")?, col("qz")?],
            yaw: col("yaw")?,
            reference: [col("ref_x")?, col("ref_y")?, col("ref_z")?],
            wind: match (log.index("wind_x"), log.index("wind_y"), log.index("wind_z")) {
                (Some(a), Some(b), Some(c)) => Some([a, b, c]),
                _ => None,
            },
            speeds: (1..=rotors).map(|i| col(&format!("w{i}"))).collect::<Result<_, _>>()?,
            health: (1..=rotors).map(|i| log.index(&format!("health_w{i}"))).collect(),
        })
    }
}

/// Where a vehicle is in the row shown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Pose {
    /// The row's time, s.
    pub t_s: f64,
    /// Position, m.
    pub p_m: [f64; 3],
    /// Heading, rad.
    pub yaw_rad: f64,
    /// The logged wind, m/s, if the log has it.
    pub wind_m_s: Option<[f64; 3]>,
}

/// One vehicle's scene at successive times (times must not decrease).
pub(super) struct VehicleTrack<'a> {
    scene: &'a SceneDescription,
    /// The airframe's span, rotor tip to rotor tip, m (scales the camera and the markers).
    span_m: f64,
    cols: Cols,
    body: Body,
    disc: MeshId,
    blade: MeshId,
    marker: MeshId,
    row: usize,
    last_t: f64,
    blade_angle: Vec<f64>,
}

impl<'a> VehicleTrack<'a> {
    /// Uploads the vehicle's meshes of `scene` to `renderer` and finds the columns it reads in
    /// `log` (read from `log_path`, which errors name).
    pub fn new(
        renderer: &mut impl AddMesh,
        meshes: &mut Meshes,
        scene: &'a SceneDescription,
        log: &Recording,
        log_path: PathBuf,
    ) -> Result<Self, Error> {
        let body = Body::new(renderer, meshes, scene)?;
        let rotors = scene.rotors.len();
        Ok(Self {
            scene,
            span_m: scene.span_m(),
            cols: Cols::new(log, rotors, &log_path)?,
            body,
            disc: meshes.disc(renderer),
            blade: meshes.cube,
            marker: meshes.ball,
            row: 0,
            last_t: 0.0,
            blade_angle: vec![0.0; rotors],
        })
    }

    /// The vehicle's scene description.
    pub fn scene(&self) -> &'a SceneDescription {
        self.scene
    }

    /// The airframe's span, m.
    pub fn span_m(&self) -> f64 {
        self.span_m
    }

    /// Moves to the last row of `log` at or before `t_s` (the first row when none is) and
    /// returns it; `None` when `log` has no rows.
    pub fn seek<'l>(&mut self, log: &'l Recording, t_s: f64) -> Option<&'l [f64]> {
        let rows = log.len();
        if rows == 0 {
            return None;
        }
        while self.row + 1 < rows && log.row(self.row + 1)[self.cols.t] <= t_s {
            self.row += 1;
        }
        Some(log.row(self.row.min(rows - 1)))
    }

    /// Whether the row shown is the last of `log`.
    pub fn at_end(&self, log: &Recording) -> bool {
        self.row + 1 >= log.len()
    }

    /// The pose in `row` (from [`VehicleTrack::seek`]).
    pub fn pose(&self, row: &[f64]) -> Pose {
        let c = &self.cols;
        Pose {
            t_s: row[c.t],
            p_m: c.pos.map(|i| row[i]),
            yaw_rad: row[c.yaw],
            wind_m_s: c.wind.map(|wc| wc.map(|i| row[i])),
        }
    }

    /// Appends the vehicle at frame time `t_s` in `row` (from [`VehicleTrack::seek`] of
    /// `log`) to `objects` (parts, rotor discs and blades, reference marker) and `lines`
    /// (trail of the last 10 s, wind arrow); returns its pose.
    pub fn draw(
        &mut self,
        log: &Recording,
        row: &[f64],
        t_s: f64,
        objects: &mut Vec<Object>,
        lines: &mut Vec<Polyline>,
    ) -> Pose {
        let c = &self.cols;
        let pose = self.pose(row);
        let p = pose.p_m;
        let q = frames::quat_from_wxyz(c.quat.map(|i| row[i]));
        let dt = (t_s - self.last_t).max(0.0);
        self.last_t = t_s;
        self.body.push(p, &q, objects);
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
        objects.push(Object {
            mesh: self.marker,
            position_m: c.reference.map(|i| row[i]),
            rotation_wxyz: [1.0, 0.0, 0.0, 0.0],
            // A sphere of a seventh of the span: beside the vehicle, not around it.
            scale: [self.span_m / 7.0; 3],
            rgba: [1.0, 0.85, 0.1, 0.9],
        });
        lines.push(Polyline {
            points_m: self.trail(log, pose.t_s),
            rgba: [0.95, 0.5, 0.1, 0.9],
            width_px: 2.0,
        });
        if let Some(wind) = pose.wind_m_s {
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
        pose
    }

    /// The last 10 s of the path up to the row shown (logged at `t_now`), every 0.1 s.
    fn trail(&self, log: &Recording, t_now: f64) -> Vec<[f64; 3]> {
        let c = &self.cols;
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
        trail
    }
}
