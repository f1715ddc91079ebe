//! The sensor camera model: a pinhole with square pixels, posed in the world (see the
//! module documentation of [`crate::sensor`] for the frame convention), and its checks.

use nalgebra::{Matrix3, Matrix4, Quaternion, UnitQuaternion, Vector3};

use crate::RenderError;

/// The least [`Pinhole::near_m`], m.
pub const MIN_NEAR_M: f64 = 1e-6;
/// The greatest [`Pinhole::far_m`], m (and of each coordinate of a camera's eye), so that
/// positions and depths stay well inside f32 range.
pub const MAX_FAR_M: f64 = 1e6;

/// A pinhole camera's image and clipping: square pixels, the optical axis through the image
/// centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pinhole {
    /// Image width, pixels (the [`crate::SensorRenderer`]'s width).
    pub width_px: u32,
    /// Image height, pixels (the [`crate::SensorRenderer`]'s height).
    pub height_px: u32,
    /// Horizontal field of view, rad, in (0, pi).
    pub hfov_rad: f64,
    /// Nearest distance seen along the optical axis, m, in [[`MIN_NEAR_M`], `far_m`).
    pub near_m: f64,
    /// Farthest distance seen along the optical axis, m, in (`near_m`, [`MAX_FAR_M`]]; beyond
    /// it is sky.
    pub far_m: f64,
}

/// Pinhole intrinsics in pixels, ROS convention: pixel centres at integer coordinates, so the
/// top-left pixel's centre is (0, 0) and the optical centre is at (W/2 - 0.5, H/2 - 0.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    /// Focal length along the image columns, pixels.
    pub fx: f64,
    /// Focal length along the image rows, pixels (= `fx`: square pixels).
    pub fy: f64,
    /// Column of the optical centre, pixels.
    pub cx: f64,
    /// Row of the optical centre, pixels.
    pub cy: f64,
}

impl Pinhole {
    /// The intrinsics: `fx = fy = (W/2) / tan(hfov/2)`, `cx = W/2 - 0.5`, `cy = H/2 - 0.5`
    /// (meaningful for a field of view in (0, pi); not checked here).
    pub fn intrinsics(&self) -> Intrinsics {
        let (w, h) = (f64::from(self.width_px), f64::from(self.height_px));
        let f = 0.5 * w / (0.5 * self.hfov_rad).tan();
        Intrinsics {
            fx: f,
            fy: f,
            cx: 0.5 * w - 0.5,
            cy: 0.5 * h - 0.5,
        }
    }

    /// Vertical field of view, rad: `2 atan((H/2) / fy)`.
    pub fn vfov_rad(&self) -> f64 {
        2.0 * (0.5 * f64::from(self.height_px) / self.intrinsics().fy).atan()
    }
}

impl Intrinsics {
    /// Pixel coordinates (column, row; centres at integers) of a point given in the camera
    /// frame (x forward, y left, z up, m), or `None` when it is not in front (x <= 0 or not
    /// finite). Points outside the image are returned too.
    pub fn project(&self, point_m: [f64; 3]) -> Option<[f64; 2]> {
        let [x, y, z] = point_m;
        if !(x > 0.0 && x.is_finite()) {
            return None;
        }
        Some([self.cx - self.fx * y / x, self.cy - self.fy * z / x])
    }
}

/// A camera of a [`crate::SensorRenderer`] call: its pinhole, its pose, and the vehicle it is
/// mounted on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorCamera {
    /// Image size, field of view and clipping.
    pub pinhole: Pinhole,
    /// Eye (centre of projection) position, world frame, m (each coordinate within
    /// [`MAX_FAR_M`]).
    pub eye_m: [f64; 3],
    /// Orientation world-from-camera, quaternion (w, x, y, z) (normalised when used; must be
    /// finite and non-zero). The camera looks along its +x with +z up.
    pub rotation_wxyz: [f64; 4],
    /// The vehicle carrying the camera: objects whose [`crate::SensorObject::owner`] is the
    /// same are not drawn by this camera. `None` sees everything.
    pub mounted_on: Option<u16>,
}

impl SensorCamera {
    /// A camera with `pinhole` at `eye_m` with orientation `rotation_wxyz` (world from
    /// camera), mounted on nothing.
    pub fn new(pinhole: Pinhole, eye_m: [f64; 3], rotation_wxyz: [f64; 4]) -> Self {
        Self {
            pinhole,
            eye_m,
            rotation_wxyz,
            mounted_on: None,
        }
    }

    /// Checks the camera (index `index` in the call) for a renderer of `size` pixels.
    pub(super) fn check(&self, index: usize, size: (u32, u32)) -> Result<(), RenderError> {
        let p = &self.pinhole;
        let fail = |field: &'static str, value: String, expected: String| {
            Err(RenderError::InvalidSensorCamera {
                index,
                field,
                value,
                expected,
            })
        };
        if p.width_px != size.0 {
            return fail(
                "width_px",
                p.width_px.to_string(),
                format!("the renderer's width {}", size.0),
            );
        }
        if p.height_px != size.1 {
            return fail(
                "height_px",
                p.height_px.to_string(),
                format!("the renderer's height {}", size.1),
            );
        }
        if !(p.hfov_rad > 0.0 && p.hfov_rad < std::f64::consts::PI) {
            return fail("hfov_rad", p.hfov_rad.to_string(), "in (0, pi)".into());
        }
        if !(p.near_m >= MIN_NEAR_M && p.near_m < MAX_FAR_M) {
            return fail(
                "near_m",
                p.near_m.to_string(),
                format!("in [{MIN_NEAR_M}, {MAX_FAR_M})"),
            );
        }
        if !(p.far_m > p.near_m && p.far_m <= MAX_FAR_M) {
            return fail(
                "far_m",
                p.far_m.to_string(),
                format!("in (near_m = {}, {MAX_FAR_M}]", p.near_m),
            );
        }
        if !self.eye_m.iter().all(|v| v.abs() <= MAX_FAR_M) {
            return fail(
                "eye_m",
                format!("{:?}", self.eye_m),
                format!("finite, each within {MAX_FAR_M}"),
            );
        }
        if self.rotation().is_none() {
            return fail(
                "rotation_wxyz",
                format!("{:?}", self.rotation_wxyz),
                "finite and non-zero".into(),
            );
        }
        Ok(())
    }

    /// The normalised rotation world-from-camera, or `None` when it is zero or not finite.
    fn rotation(&self) -> Option<UnitQuaternion<f64>> {
        let [w, x, y, z] = self.rotation_wxyz;
        let q = Quaternion::new(w, x, y, z);
        let n = q.norm();
        (n > 0.0 && n.is_finite()).then(|| UnitQuaternion::new_unchecked(q / n))
    }

    /// The optical axis (camera +x) in the world frame, unit.
    pub(super) fn forward(&self) -> Vector3<f64> {
        self.rotation().unwrap_or_default() * Vector3::x()
    }

    /// World-to-clip matrix (wgpu clip space, reversed depth: 1 at `near_m`, 0 at `far_m`).
    /// For a camera that [`SensorCamera::check`] accepted.
    pub(super) fn view_proj(&self) -> Matrix4<f64> {
        let r = self.rotation().unwrap_or_default().to_rotation_matrix().into_inner();
        // Camera (x forward, y left, z up) to the clip-space view axes (x right, y up, z back).
        #[rustfmt::skip]
        let axes = Matrix3::new(
            0.0, -1.0, 0.0,
            0.0, 0.0, 1.0,
            -1.0, 0.0, 0.0,
        );
        let rot = axes * r.transpose();
        let eye = Vector3::from(self.eye_m);
        let mut view = Matrix4::identity();
        view.fixed_view_mut::<3, 3>(0, 0).copy_from(&rot);
        view.fixed_view_mut::<3, 1>(0, 3).copy_from(&(-rot * eye));
        let p = &self.pinhole;
        let i = p.intrinsics();
        let (sx, sy) = (
            i.fx / (0.5 * f64::from(p.width_px)),
            i.fy / (0.5 * f64::from(p.height_px)),
        );
        let (n, f) = (p.near_m, p.far_m);
        #[rustfmt::skip]
        let proj = Matrix4::new(
            sx, 0.0, 0.0, 0.0,
            0.0, sy, 0.0, 0.0,
            0.0, 0.0, n / (f - n), n * f / (f - n),
            0.0, 0.0, -1.0, 0.0,
        );
        proj * view
    }
}
