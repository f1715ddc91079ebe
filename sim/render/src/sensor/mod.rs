//! Onboard-camera sensors: colour, depth and segmentation images of many cameras per call.
//!
//! A [`SensorRenderer`] draws one shared world ([`SensorScene`]: labelled objects, an optional
//! ground plane, a flat sky) from N [`SensorCamera`]s of the same image size, in one GPU
//! submission with one readback, and returns a [`SensorFrame`] per camera:
//!
//! - `rgb`: the objects and the ground lit like [`crate::Renderer`]'s meshes (Lambert from the
//!   same fixed sun + the same ambient share, two-sided, no shadows), the sky a flat colour.
//! - `depth_m`: distance along the camera's optical axis (its +x) to the surface seen, in
//!   metres, computed in the shader from the surface's position (not read from the depth
//!   buffer); `f32::INFINITY` where nothing is hit (sky, or beyond the far distance).
//! - `segmentation`: the [`SensorObject::label`] of the surface seen, the
//!   [`SensorGround::label`] on the ground, 0 where nothing is hit.
//!
//! One sample per pixel (no multisampling), no overlay, no grid on the ground (a flat colour).
//! Objects are all drawn opaque (their alpha is ignored). The ground is the plane z = 0,
//! drawn as a square centred under each camera reaching its far distance.
//!
//! **Camera frame.** A camera looks along its own +x, with +y to its left and +z up (the
//! body frame of a forward-looking camera, x forward / y left / z up); its pose is the eye
//! position and the rotation world-from-camera, so the identity looks along world +x with
//! world +z up in the image. Image columns grow to the camera's right (-y), rows downwards
//! (-z); a point (x, y, z) in the camera frame (x > 0) projects to the pixel coordinates
//! `u = cx - fx * y / x`, `v = cy - fy * z / x` ([`Intrinsics::project`]), pixel centres at
//! integers (ROS convention), and its depth is x.
//!
//! **Own vehicle.** An object with [`SensorObject::owner`] `Some(k)` is not drawn by the
//! cameras whose [`SensorCamera::mounted_on`] is `Some(k)`: a vehicle's camera does not see
//! the vehicle that carries it; every other camera does.
//!
//! **Batching.** The cameras of a call are drawn into the layers of one array texture (one
//! layer a camera, each at the same pixel origin), so that a camera's frame is bit-equal
//! whether it is rendered alone or among others; all layers are copied into one buffer and
//! read back once.
//!
//! ```no_run
//! use quadsim_render::{MeshSource, Object, Pinhole, SensorCamera, SensorGround, SensorObject,
//!     SensorRenderer, SensorScene};
//! let pinhole = Pinhole { width_px: 64, height_px: 48, hfov_rad: 1.5, near_m: 0.05, far_m: 100.0 };
//! let mut sensors = SensorRenderer::new(64, 48, false)?;
//! let cube = sensors.add_mesh(MeshSource::UnitBox);
//! let scene = SensorScene {
//!     objects: vec![SensorObject::new(Object::new(cube, [3.0, 0.0, 0.5], [0.8, 0.2, 0.2, 1.0]), 2)],
//!     ground: Some(SensorGround { label: 1, rgb: [0.4, 0.45, 0.4] }),
//!     sky_rgb: [0.45, 0.65, 0.9],
//! };
//! let camera = SensorCamera::new(pinhole, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 0.0]);
//! let frames = sensors.render(&scene, &[camera])?;
//! assert_eq!(frames[0].depth_m.len(), 64 * 48);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod camera;
mod pipeline;
mod renderer;
mod targets;
#[cfg(test)]
mod tests;

pub use camera::{Intrinsics, MAX_FAR_M, MIN_NEAR_M, Pinhole, SensorCamera};
pub use renderer::SensorRenderer;

use super::Object;

/// One instance of a mesh in a [`SensorScene`], with its segmentation label.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorObject {
    /// The mesh instance (mesh from [`SensorRenderer::add_mesh`], pose, scale, colour; the
    /// alpha is ignored: everything is opaque).
    pub object: Object,
    /// Written to [`SensorFrame::segmentation`] where the object is seen (0 is what the sky
    /// gets; the caller assigns the rest, e.g. 1 ground, 2.. obstacles, then vehicles).
    pub label: u16,
    /// The vehicle (or other body) it belongs to, if any: cameras mounted on it
    /// ([`SensorCamera::mounted_on`]) do not see it.
    pub owner: Option<u16>,
}

impl SensorObject {
    /// `object` with segmentation label `label`, belonging to no vehicle.
    pub fn new(object: Object, label: u16) -> Self {
        Self {
            object,
            label,
            owner: None,
        }
    }
}

/// The ground: the plane z = 0, in one flat colour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorGround {
    /// Its segmentation label.
    pub label: u16,
    /// Its colour (RGB in 0..1) before lighting (lit like an object with normal +z).
    pub rgb: [f32; 3],
}

/// The world the cameras of one call see (world frame, Z up, metres).
#[derive(Debug, Clone, PartialEq)]
pub struct SensorScene {
    /// The objects.
    pub objects: Vec<SensorObject>,
    /// The ground plane z = 0, or `None` for no ground.
    pub ground: Option<SensorGround>,
    /// Colour of the sky (RGB in 0..1), flat, where nothing is hit.
    pub sky_rgb: [f32; 3],
}

/// The images of one camera, row-major, top row first, `width * height` pixels each.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SensorFrame {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Colour, 3 bytes (R, G, B) a pixel.
    pub rgb: Vec<u8>,
    /// Distance along the optical axis to the surface seen, m; `f32::INFINITY` where nothing
    /// is hit.
    pub depth_m: Vec<f32>,
    /// Label of the surface seen ([`SensorObject::label`], [`SensorGround::label`]); 0 where
    /// nothing is hit.
    pub segmentation: Vec<u16>,
}
