//! A frame-rate benchmark of the renderer on a fixed scene (for the README's figures and the
//! ignored `bench_render_sizes` test), the bare wgpu loop that video pipelines are measured
//! against ([`bare_loop`]), and the cost of a call of sensor cameras ([`bench_cameras`], the
//! ignored `bench_sensor_cameras` test).

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use super::{
    Camera, FRAME_RING, MeshSource, Object, Pinhole, Polyline, RenderError, Renderer, Scene, SensorCamera,
    SensorGround, SensorObject, SensorRenderer, SensorScene, targets,
};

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

/// The cost of [`SensorRenderer::render_into`] measured by [`bench_cameras`].
#[derive(Debug, Clone)]
pub struct CameraBenchResult {
    /// Cameras a call.
    pub cameras: usize,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Calls timed (after one untimed warm-up call).
    pub calls: u32,
    /// Wall-clock time a call, ms.
    pub ms_per_call: f64,
    /// CPU time of the whole process (every thread: the caller's and the rasteriser's) a
    /// call, ms, from `/proc/self/stat` (`None` where there is none).
    pub cpu_ms_per_call: Option<f64>,
    /// [`SensorRenderer::adapter_info`].
    pub adapter: String,
}

/// CPU time of this process so far (user + system, every thread), s: Linux only, in clock
/// ticks of 1/100 s.
fn process_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which may hold spaces): state is field 3, utime 14,
    // stime 15.
    let fields: Vec<&str> = stat.get(stat.rfind(')')? + 1..)?.split_whitespace().collect();
    let ticks = |k: usize| fields.get(k)?.parse::<f64>().ok();
    Some((ticks(11)? + ticks(12)?) / 100.0)
}

/// Times `calls` calls (after one untimed warm-up call) of `cameras` sensor cameras of
/// `width` x `height` (colour, depth and segmentation, read back) on one scene: the ground,
/// five quadrotors (a body and four rotors each; camera k rides on quadrotor k mod 5 and does
/// not see it), four pillars and a ball. The quadrotors move a little from call to call.
pub fn bench_cameras(
    cameras: usize,
    width: u32,
    height: u32,
    calls: u32,
    allow_gpu: bool,
) -> Result<CameraBenchResult, RenderError> {
    let mut renderer = SensorRenderer::new(width, height, allow_gpu)?;
    let mut scene = camera_bench_scene(&mut renderer);
    let pinhole = Pinhole {
        width_px: width,
        height_px: height,
        hfov_rad: 90f64.to_radians(),
        near_m: 0.05,
        far_m: 100.0,
    };
    let vehicle_eye = |k: usize, call: u32| {
        let a = k as f64 * 1.2 + 0.01 * f64::from(call);
        [3.0 * a.cos(), 3.0 * a.sin(), 1.5 + 0.1 * k as f64]
    };
    let mut rigs: Vec<SensorCamera> = (0..cameras)
        .map(|k| SensorCamera {
            mounted_on: Some((k % 5) as u16),
            ..SensorCamera::new(pinhole, [0.0; 3], [1.0, 0.0, 0.0, 0.0])
        })
        .collect();
    let mut frames = Vec::new();
    let step = |call: u32, scene: &mut SensorScene, rigs: &mut [SensorCamera]| {
        for o in &mut scene.objects {
            if let Some(k) = o.owner {
                let eye = vehicle_eye(usize::from(k), call);
                let base = vehicle_eye(usize::from(k), 0);
                for (p, (e, b)) in o.object.position_m.iter_mut().zip(eye.iter().zip(base)) {
                    *p += e - b;
                }
            }
        }
        for (k, rig) in rigs.iter_mut().enumerate() {
            rig.eye_m = vehicle_eye(k % 5, call);
            // Looking towards the middle of the scene: yaw = direction to the origin.
            let yaw = (-rig.eye_m[1]).atan2(-rig.eye_m[0]);
            rig.rotation_wxyz = [(0.5 * yaw).cos(), 0.0, 0.0, (0.5 * yaw).sin()];
        }
    };
    step(0, &mut scene, &mut rigs);
    renderer.render_into(&scene, &rigs, &mut frames)?;
    let cpu_start = process_cpu_s();
    let start = Instant::now();
    for call in 1..=calls {
        let mut moved = scene.clone();
        step(call, &mut moved, &mut rigs);
        renderer.render_into(&moved, &rigs, &mut frames)?;
    }
    let seconds = start.elapsed().as_secs_f64();
    let cpu = cpu_start.zip(process_cpu_s()).map(|(a, b)| b - a);
    let per_call = |s: f64| 1000.0 * s / f64::from(calls.max(1));
    Ok(CameraBenchResult {
        cameras,
        width,
        height,
        calls,
        ms_per_call: per_call(seconds),
        cpu_ms_per_call: cpu.map(per_call),
        adapter: renderer.adapter_info(),
    })
}

/// The scene of [`bench_cameras`]: labels 1 ground, 2..=6 pillars and ball, 10 + k quadrotor
/// k.
fn camera_bench_scene(renderer: &mut SensorRenderer) -> SensorScene {
    let cube = renderer.add_mesh(MeshSource::UnitBox);
    let cylinder = renderer.add_mesh(MeshSource::UnitCylinder);
    let sphere = renderer.add_mesh(MeshSource::UnitSphere);
    let mut objects = Vec::new();
    for k in 0..5u16 {
        let a = f64::from(k) * 1.2;
        let centre = [3.0 * a.cos(), 3.0 * a.sin(), 1.5 + 0.1 * f64::from(k)];
        let owned = |object| SensorObject {
            owner: Some(k),
            ..SensorObject::new(object, 10 + k)
        };
        let mut body = Object::new(cube, centre, [0.2, 0.2, 0.25, 1.0]);
        body.scale = [0.3, 0.3, 0.08];
        objects.push(owned(body));
        for (dx, dy) in [(0.2, 0.2), (0.2, -0.2), (-0.2, -0.2), (-0.2, 0.2)] {
            let mut rotor = Object::new(
                cylinder,
                [centre[0] + dx, centre[1] + dy, centre[2] + 0.06],
                [0.8, 0.8, 0.85, 1.0],
            );
            rotor.scale = [0.12, 0.12, 0.01];
            objects.push(owned(rotor));
        }
    }
    for k in 0..4u16 {
        let a = f64::from(k) * std::f64::consts::FRAC_PI_2 + 0.4;
        let mut pillar = Object::new(cylinder, [6.0 * a.cos(), 6.0 * a.sin(), 1.5], [0.7, 0.5, 0.3, 1.0]);
        pillar.scale = [0.3, 0.3, 3.0];
        objects.push(SensorObject::new(pillar, 2 + k));
    }
    objects.push(SensorObject::new(
        Object {
            scale: [0.3; 3],
            ..Object::new(sphere, [0.5, -0.5, 0.3], [0.2, 0.4, 0.9, 1.0])
        },
        6,
    ));
    SensorScene {
        objects,
        ground: Some(SensorGround {
            label: 1,
            rgb: [0.42, 0.46, 0.40],
        }),
        sky_rgb: [0.45, 0.65, 0.9],
    }
}
