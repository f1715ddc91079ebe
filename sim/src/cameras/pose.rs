//! Where a mounted camera is: its world pose from the vehicle's pose and the mount.

use nalgebra::{UnitQuaternion, Vector3};
use quadsim_controllers::frames;

use crate::sensors::camera::CameraConfig;

/// A camera's mount on its vehicle, in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mount {
    /// The eye's position in the body frame, m.
    pub xyz_m: [f64; 3],
    /// Body from camera (the camera frame: x forward, y left, z up).
    pub rotation: UnitQuaternion<f64>,
}

impl Mount {
    /// The mount of `cfg`: `xyz_m`, and `rpy_deg` as fixed-axis roll, pitch, yaw (Z-Y-X).
    pub fn of(cfg: &CameraConfig) -> Self {
        Self::new(cfg.xyz_m, cfg.rpy_deg)
    }

    /// A mount at `xyz_m` (body frame, m) with orientation `rpy_deg` (roll, pitch, yaw, Z-Y-X,
    /// degrees; a positive pitch looks down).
    pub fn new(xyz_m: [f64; 3], rpy_deg: [f64; 3]) -> Self {
        Self {
            xyz_m,
            rotation: frames::quat_from_euler_zyx(rpy_deg.map(f64::to_radians)),
        }
    }

    /// The camera's world pose on a vehicle at `p_m` (world, m) with attitude `q_body` (body
    /// to world): the eye `p + R_body * xyz_m` and the rotation world-from-camera
    /// `R_body * R_mount`.
    pub fn world_pose(&self, p_m: [f64; 3], q_body: &UnitQuaternion<f64>) -> CameraPose {
        let eye = Vector3::from(p_m) + q_body * Vector3::from(self.xyz_m);
        CameraPose {
            eye_m: eye.into(),
            rotation: q_body * self.rotation,
        }
    }
}

/// A camera's pose in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPose {
    /// The eye, world frame, m.
    pub eye_m: [f64; 3],
    /// World from camera.
    pub rotation: UnitQuaternion<f64>,
}

impl CameraPose {
    /// The optical axis (camera +x) in the world frame, unit.
    pub fn forward(&self) -> [f64; 3] {
        (self.rotation * Vector3::x()).into()
    }

    /// The image's up direction (camera +z) in the world frame, unit.
    pub fn up(&self) -> [f64; 3] {
        (self.rotation * Vector3::z()).into()
    }

    /// The rotation as a quaternion (w, x, y, z).
    pub fn rotation_wxyz(&self) -> [f64; 4] {
        frames::quat_to_wxyz(&self.rotation)
    }
}
