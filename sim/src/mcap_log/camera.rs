//! Onboard camera frames in `log.mcap` (and the live view): per camera `/<v>/camera/<c>/image`
//! (`foxglove.RawImage`, `rgb8`), `/<v>/camera/<c>/depth` (`32FC1`, metres along the optical
//! axis, +inf where nothing is hit), `/<v>/camera/<c>/segmentation` (`16UC1`, the labels of the
//! camera's JSON), each in the frame `<v>/<c>`, with `/<v>/camera/<c>/calibration`
//! (`foxglove.CameraCalibration`, pinhole, no distortion) beside every frame and the transform
//! `<v>` -> `<v>/<c>` (the mount, in the optical convention Foxglove's image frames use: +z
//! forward, +x right, +y down) on `/<v>/tf` once, at the first frame.

use foxglove::messages::{CameraCalibration, FrameTransform, Quaternion, RawImage, Vector3};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};

use super::scene;

/// One camera frame as the rig hands it to the writer.
#[derive(Debug, Clone)]
pub struct CameraImage {
    /// The camera's name.
    pub camera: String,
    /// Simulation time of the frame, s.
    pub t_s: f64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Pinhole intrinsics, pixels: (fx, fy, cx, cy).
    pub intrinsics: [f64; 4],
    /// The mount in the body frame: position, m, and rotation body-from-camera (w, x, y, z) of
    /// the camera frame (+x forward, +z up in the image).
    pub mount: ([f64; 3], [f64; 4]),
    /// Colour, 3 bytes a pixel, top row first (`None`: not recorded).
    pub rgb: Option<Vec<u8>>,
    /// Depth, m, top row first.
    pub depth_m: Option<Vec<f32>>,
    /// Segmentation labels, top row first.
    pub segmentation: Option<Vec<u16>>,
}

/// The frame of camera `camera` on vehicle `vehicle`.
pub fn frame_id(vehicle: &str, camera: &str) -> String {
    format!("{vehicle}/{camera}")
}

/// The topic of output `what` (`image`, `depth`, `segmentation`, `calibration`).
pub fn topic(vehicle: &str, camera: &str, what: &str) -> String {
    format!("/{vehicle}/camera/{camera}/{what}")
}

/// A raw image message.
pub fn raw_image(img: &CameraImage, frame: &str, encoding: &str, bytes_per_px: u32, data: Vec<u8>) -> RawImage {
    RawImage {
        timestamp: Some(scene::timestamp(img.t_s)),
        frame_id: frame.into(),
        width: img.width,
        height: img.height,
        encoding: encoding.into(),
        step: img.width * bytes_per_px,
        data: data.into(),
    }
}

/// Little-endian bytes of `v`.
pub fn le_bytes<T: Copy, const N: usize>(v: &[T], to: impl Fn(T) -> [u8; N]) -> Vec<u8> {
    let mut b = Vec::with_capacity(v.len() * N);
    for &x in v {
        b.extend_from_slice(&to(x));
    }
    b
}

/// The pinhole calibration of `img` (ROS/Foxglove convention: K, R = I, P = [K | 0]).
pub fn calibration(img: &CameraImage, frame: &str) -> CameraCalibration {
    let [fx, fy, cx, cy] = img.intrinsics;
    CameraCalibration {
        timestamp: Some(scene::timestamp(img.t_s)),
        frame_id: frame.into(),
        width: img.width,
        height: img.height,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: vec![fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
        r: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: vec![fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
    }
}

/// The rotation camera-from-optical: the optical frame's +z is the camera's +x (forward),
/// its +x the camera's -y (right), its +y the camera's -z (down).
fn camera_from_optical() -> UnitQuaternion<f64> {
    let m = Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
}

/// The transform vehicle -> camera (optical) frame of `img`'s mount, at t = 0.
pub fn mount_transform(img: &CameraImage, vehicle: &str, frame: &str) -> FrameTransform {
    let [w, x, y, z] = img.mount.1;
    let body_from_camera = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
    let q = body_from_camera * camera_from_optical();
    let p = img.mount.0;
    FrameTransform {
        timestamp: Some(scene::timestamp(0.0)),
        parent_frame_id: vehicle.into(),
        child_frame_id: frame.into(),
        translation: Some(Vector3 {
            x: p[0],
            y: p[1],
            z: p[2],
        }),
        rotation: Some(Quaternion {
            w: q.w,
            x: q.i,
            y: q.j,
            z: q.k,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3 as V;

    #[test]
    fn the_optical_axes_are_forward_right_down_of_the_camera() {
        let q = camera_from_optical();
        assert!((q * V::z() - V::x()).norm() < 1e-12, "optical z = camera forward");
        assert!((q * V::x() + V::y()).norm() < 1e-12, "optical x = camera right");
        assert!((q * V::y() + V::z()).norm() < 1e-12, "optical y = camera down");
    }

    #[test]
    fn the_calibration_projects_with_the_intrinsics() {
        let img = CameraImage {
            camera: "c".into(),
            t_s: 0.5,
            width: 64,
            height: 48,
            intrinsics: [40.0, 40.0, 31.5, 23.5],
            mount: ([0.0; 3], [1.0, 0.0, 0.0, 0.0]),
            rgb: None,
            depth_m: None,
            segmentation: None,
        };
        let c = calibration(&img, "v/c");
        // A point 2 m ahead, 0.5 m right, 0.25 m down (optical) lands at u = fx x/z + cx.
        let (x, y, z) = (0.5, 0.25, 2.0);
        let u = (c.p[0] * x + c.p[2] * z) / z;
        let v = (c.p[5] * y + c.p[6] * z) / z;
        assert_eq!((u, v), (40.0 * 0.25 + 31.5, 40.0 * 0.125 + 23.5));
        assert_eq!(le_bytes(&[1.0f32], f32::to_le_bytes), 1.0f32.to_le_bytes());
    }
}
