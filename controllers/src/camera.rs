//! [`CameraFrame`]: the latest image of one onboard camera, as a controller receives it in
//! [`crate::ControlInput::cameras`].
//!
//! The simulator renders each `[[sensors.camera]]` of the vehicle at the camera's rate (frames
//! at t = k / rate_hz, each at the first control instant at or after it, from the true pose at
//! that instant, camera faults applied) and shows the controller every camera's latest frame at
//! every control step: a frame is new when its [`CameraFrame::index`] changed.
//!
//! Image layout: row-major from the top-left pixel, rows of `width` pixels, the camera looking
//! along its +x with +z up in the image (see the scenario's `[[sensors.camera]]`).

/// The latest frame of one onboard camera.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CameraFrame {
    /// The camera's name (`[[sensors.camera]] name`).
    pub name: String,
    /// Frames taken so far by this camera (1 for the first); 0 before the first frame, when
    /// the images are empty.
    pub index: u64,
    /// Simulation time the frame was taken, s (the age of a frame is `time_s` of the input
    /// minus this); 0 before the first frame.
    pub time_s: f64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Pinhole intrinsics in pixels: focal lengths fx, fy and principal point cx, cy.
    pub intrinsics_px: [f64; 4],
    /// The camera's mount in the body frame: the eye's position, m, and the rotation body from
    /// camera as a quaternion (w, x, y, z).
    pub mount: ([f64; 3], [f64; 4]),
    /// Colour, 3 bytes (R, G, B) per pixel; empty when the camera's `outputs` leave out "rgb".
    pub rgb: Vec<u8>,
    /// Distance along the optical axis, m, per pixel (+inf where nothing is within `far_m`);
    /// empty without "depth".
    pub depth_m: Vec<f32>,
    /// Segmentation label per pixel (0 sky, 1 ground, 2.. the obstacles in scenario order,
    /// then the vehicles); empty without "segmentation".
    pub segmentation: Vec<u16>,
}

impl CameraFrame {
    /// Whether a frame has been taken yet.
    pub fn is_taken(&self) -> bool {
        self.index > 0
    }
}
