//! A frame-rate benchmark of the renderer on a fixed scene (for the README's figures and the
//! ignored `bench_render_sizes` test), and the bare wgpu loop that video pipelines are
//! measured against ([`bare_loop`]).

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use super::{Camera, FRAME_RING, MeshSource, Object, Polyline, RenderError, Renderer, Scene, targets};

impl Renderer {
    /// Records and submits `scene`'s passes as [`Renderer::submit`] does, and nothing after
    /// them: no copy of the image, no readback, no overlay.
    fn draw_only(&mut self, scene: &Scene) -> Result<wgpu::SubmissionIndex, RenderError> {
        self.gpu.take_async_error("rendering")?;
        let (encoder, scopes) = self.record(scene)?;
        let submission = self.gpu.queue.submit([encoder.finish()]);
        self.gpu.check(scopes, "rendering")?;
        Ok(submission)
    }

    /// Waits until the device has finished `submission`.
    fn wait_for(&self, submission: wgpu::SubmissionIndex) -> Result<(), RenderError> {
        self.gpu
            .device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(submission),
                timeout: None,
            })
            .map(|_| ())
            .map_err(targets::gpu_error)
    }
}

/// A bare wgpu loop: draws `scenes` in order with `renderer`'s adapter, pipelines and targets,
/// each frame's shadow and scene passes recorded and submitted exactly as
/// [`Renderer::submit`] does, with nothing after them (no copy of the image to a buffer, no
/// readback, no overlay, no encoder). Like `submit`, it keeps up to [`FRAME_RING`] frames in
/// flight. Returns the number of frames and the time until the last one was drawn: the
/// baseline a video pipeline (the same scenes, then readback, overlay, composition and
/// encoding) is measured against.
pub fn bare_loop<'a>(
    renderer: &mut Renderer,
    scenes: impl IntoIterator<Item = &'a Scene>,
) -> Result<(u64, Duration), RenderError> {
    let start = Instant::now();
    let mut in_flight = VecDeque::new();
    let mut frames = 0;
    for scene in scenes {
        if in_flight.len() >= FRAME_RING
            && let Some(oldest) = in_flight.pop_front()
        {
            renderer.wait_for(oldest)?;
        }
        in_flight.push_back(renderer.draw_only(scene)?);
        frames += 1;
    }
    if let Some(last) = in_flight.pop_back() {
        renderer.wait_for(last)?;
    }
    renderer.gpu.take_async_error("rendering")?;
    Ok((frames, start.elapsed()))
}

/// Frames per second of [`Renderer::render`] (render and readback) measured by
/// [`bench_frames`].
#[derive(Debug, Clone)]
pub struct BenchResult {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Frames timed (after one warm-up frame).
    pub frames: u32,
    /// Frames per second.
    pub fps: f64,
    /// [`Renderer::adapter_info`].
    pub adapter: String,
}

/// Renders `frames` frames (after one untimed warm-up frame) of a scene of 25 objects (four
/// quadrotors of five parts each, four pillars and a ball), a trail and an overlay, at `width` x
/// `height`, and reports the frame rate of render + readback.
/// Shadows are on ([`Renderer::set_shadows`]).
pub fn bench_frames(width: u32, height: u32, frames: u32, allow_gpu: bool) -> Result<BenchResult, RenderError> {
    bench_frames_with(width, height, frames, allow_gpu, true)
}

/// [`bench_frames`] with shadows on or off.
pub(super) fn bench_frames_with(
    width: u32,
    height: u32,
    frames: u32,
    allow_gpu: bool,
    shadows: bool,
) -> Result<BenchResult, RenderError> {
    let mut renderer = Renderer::new(width, height, allow_gpu)?;
    renderer.set_shadows(shadows);
    let mut scene = bench_scene(&mut renderer);
    renderer.render(&scene)?;
    let start = Instant::now();
    for i in 0..frames {
        scene.camera.eye_m[0] = 6.0 + 0.01 * f64::from(i);
        scene.overlay[0] = format!("frame {i}");
        renderer.render(&scene)?;
    }
    let seconds = start.elapsed().as_secs_f64();
    Ok(BenchResult {
        width,
        height,
        frames,
        fps: f64::from(frames) / seconds,
        adapter: renderer.adapter_info(),
    })
}

/// The 25-object scene of [`bench_frames`].
pub(super) fn bench_scene(renderer: &mut Renderer) -> Scene {
    let cube = renderer.add_mesh(MeshSource::UnitBox);
    let cylinder = renderer.add_mesh(MeshSource::UnitCylinder);
    let sphere = renderer.add_mesh(MeshSource::UnitSphere);
    let disc = renderer.add_mesh(MeshSource::Disc);
    let mut objects = Vec::new();
    for k in 0..4 {
        let centre = [f64::from(k) * 1.5 - 2.0, 0.5 * f64::from(k), 1.0 + 0.3 * f64::from(k)];
        let mut body = Object::new(cube, centre, [0.2, 0.2, 0.25, 1.0]);
        body.scale = [0.3, 0.3, 0.08];
        objects.push(body);
        for (dx, dy) in [(0.2, 0.2), (0.2, -0.2), (-0.2, -0.2), (-0.2, 0.2)] {
            let mut rotor = Object::new(
                disc,
                [centre[0] + dx, centre[1] + dy, centre[2] + 0.06],
                [0.8, 0.8, 0.85, 0.5],
            );
            rotor.scale = [0.12, 0.12, 1.0];
            objects.push(rotor);
        }
    }
    for k in 0..4 {
        let mut pillar = Object::new(cylinder, [-4.0 + 2.0 * f64::from(k), 4.0, 1.5], [0.7, 0.5, 0.3, 1.0]);
        pillar.scale = [0.3, 0.3, 3.0];
        objects.push(pillar);
    }
    objects.push(Object {
        scale: [0.3; 3],
        ..Object::new(sphere, [2.0, -2.0, 0.3], [0.2, 0.4, 0.9, 1.0])
    });
    let trail = (0..200).map(|i| {
        let t = f64::from(i) * 0.05;
        [3.0 * t.cos(), 3.0 * t.sin(), 1.0 + 0.1 * t]
    });
    Scene {
        camera: Camera::looking_at([6.0, -8.0, 4.0], [0.0, 0.0, 1.0]),
        objects,
        lines: vec![Polyline {
            points_m: trail.collect(),
            rgba: [1.0, 0.8, 0.1, 1.0],
            width_px: 2.0,
        }],
        overlay: vec!["frame 0".into(), "t = 0.000 s".into(), "bench scene".into()],
        labels: vec![],
        sky_rgb: [0.45, 0.65, 0.9],
    }
}
