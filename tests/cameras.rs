//! Onboard cameras recorded during a run (`[[sensors.camera]]`, feature `render`): the mount's
//! pose math, the files a run writes (MP4 frame count, the JSON's frames, intrinsics, labels
//! and the depth of a wall seen ahead), a log that the cameras leave unchanged, and bad camera
//! config refused with its key and exit code 2, and camera faults (`[[faults.camera]]`) seen in
//! the JSON's frames. Rendering tests skip without a software
//! adapter, and fail instead when `CI=true` (as in `video.rs`).

use std::path::Path;

use quadsim::cameras::Mount;
use quadsim::controllers::frames;
use quadsim::scenario::Scenario;

use crate::common::{airframe_path, fly, temp_dir};
use crate::video::{adapter_available, assert_ffprobe_frames};

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

#[test]
fn a_camera_ahead_and_pitched_down_on_a_yawed_vehicle_is_where_the_hand_computation_puts_it() {
    // 0.1 m ahead of the body origin, pitched 30 degrees down; the vehicle at (1, 2, 3) m yawed
    // 90 degrees (body +x along world +y).
    let mount = Mount::new([0.1, 0.0, 0.0], [0.0, 30.0, 0.0]);
    let q = frames::quat_from_euler_zyx([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
    let pose = mount.world_pose([1.0, 2.0, 3.0], &q);
    // Ahead along world +y.
    assert!(close(pose.eye_m, [1.0, 2.1, 3.0], 1e-12), "{:?}", pose.eye_m);
    // The optical axis: body (cos 30, 0, -sin 30), yawed onto world y.
    let (s, c) = (0.5, 3f64.sqrt() / 2.0);
    assert!(close(pose.forward(), [0.0, c, -s], 1e-12), "{:?}", pose.forward());
    // The image's up: body (sin 30, 0, cos 30), yawed likewise.
    assert!(close(pose.up(), [0.0, s, c], 1e-12), "{:?}", pose.up());
    // A level, unyawed vehicle with the default mount looks along world +x.
    let level = Mount::new([0.0; 3], [0.0; 3]).world_pose([0.0; 3], &frames::quat_from_euler_zyx([0.0; 3]));
    assert!(close(level.forward(), [1.0, 0.0, 0.0], 1e-15));
}

/// Hover at the origin, a wall whose near face is 2.9 m ahead (x = 2.9 m), a forward camera
/// 0.1 m ahead of the body origin.
fn wall_scenario(dir: &Path, duration_s: f64, rate_hz: f64) -> Scenario {
    let text = format!(
        r#"name = "camera_wall"
duration = {duration_s}
airframe = "{airframe}"
[plant]
kind = "rigid"
[plant.rigid]
start_at_hover_speed = true
[initial]
position_m = [0.0, 0.0, 1.0]
[reference]
initial = {{ position_m = [0.0, 0.0, 1.0], yaw_rad = 0.0 }}
[controller]
kind = "pid"
[world]
obstacles = [
    {{ name = "wall", shape = {{ kind = "box", size_m = [0.2, 4.0, 3.0] }}, position_m = [3.0, 0.0, 1.5] }},
]
[[sensors.camera]]
name = "front"
xyz_m = [0.1, 0.0, 0.0]
width = 64
height = 48
fov_deg = 60.0
rate_hz = {rate_hz}
"#,
        airframe = airframe_path("urdf/x_quad.urdf").display()
    );
    let path = dir.join("camera_wall.toml");
    std::fs::write(&path, text).unwrap();
    quadsim::scenario::load(path.to_str().unwrap(), &[])
        .expect("scenario loads")
        .0
}

/// Flies `sc` into `dir`, which must complete.
fn run(sc: &Scenario, dir: &Path) {
    fly(sc, dir);
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(summary.contains("\"completed\""), "{summary}");
}

#[test]
fn a_hover_facing_a_wall_records_the_promised_frames_and_sees_the_wall_at_its_distance() {
    if !adapter_available() {
        return;
    }
    let dir = temp_dir("camera-wall");
    let sc = wall_scenario(&dir, 2.0, 10.0);
    let out = dir.join("run");
    run(&sc, &out);
    // The log ends at 1.9975 s: frames at 0, 0.1, ..., 1.9 s.
    let frames = 20;
    let mp4 = out.join("camera_front.mp4");
    let info = quadsim::video::probe_mp4(&mp4).unwrap();
    assert_eq!((info.width, info.height, info.frames), (64, 48, frames));
    assert_ffprobe_frames(&mp4, frames);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("camera_front.json")).unwrap()).unwrap();
    let list = json["frames"].as_array().unwrap();
    assert_eq!(list.len() as u64, frames);
    for (k, f) in list.iter().enumerate() {
        assert_eq!(f["index"], k);
        let t = f["t_s"].as_f64().unwrap();
        // Each frame on the first logged row (every 2.5 ms) at or after k / 10 s.
        assert!(
            t >= k as f64 * 0.1 - 1e-9 && t < k as f64 * 0.1 + 0.0025,
            "frame {k} at {t} s"
        );
        // The wall's near face is 2.8 m from the eye, straight ahead (the hover barely tilts).
        let centre = f["depth"]["centre_m"].as_f64().unwrap();
        assert!((centre - 2.8).abs() < 0.03, "frame {k}: centre depth {centre} m");
        // The wall fills the middle of the image: its label has the most pixels.
        let pixels = f["label_pixels"].as_object().unwrap();
        let (top, _) = pixels.iter().max_by_key(|(_, n)| n.as_u64()).unwrap();
        assert_eq!(json["labels"][top], "wall", "{pixels:?}");
    }
    assert_eq!(json["labels"]["0"], "sky");
    assert_eq!(json["labels"]["1"], "ground");
    assert_eq!(json["labels"]["3"], "vehicle");
    // fx = (64 / 2) / tan(30 deg), cx = 31.5, cy = 23.5.
    let fx = 32.0 / 30f64.to_radians().tan();
    assert!(
        (json["intrinsics"]["fx"].as_f64().unwrap() - fx).abs() < 1e-9,
        "{}",
        json["intrinsics"]
    );
    assert_eq!(json["intrinsics"]["cx"], 31.5);
    assert_eq!(json["intrinsics"]["cy"], 23.5);
    assert_eq!(json["mount"]["xyz_m"], serde_json::json!([0.1, 0.0, 0.0]));
    assert_eq!(json["video"], "camera_front.mp4");
    // A second run in the folder keeps the first one's camera files in previous/ until it
    // completes.
    run(&sc, &out);
    assert!(out.join("camera_front.json").exists());
    assert!(!out.join("previous").exists());
}

#[test]
fn the_log_is_byte_identical_with_and_without_the_camera() {
    if !adapter_available() {
        return;
    }
    let dir = temp_dir("camera-log");
    let with = wall_scenario(&dir, 1.0, 30.0);
    let mut without = with.clone();
    without.sensors.camera.clear();
    run(&with, &dir.join("with"));
    run(&without, &dir.join("without"));
    assert!(dir.join("with/camera_front.mp4").exists());
    assert!(!dir.join("without/camera_front.mp4").exists());
    let a = std::fs::read(dir.join("with/log.csv")).unwrap();
    let b = std::fs::read(dir.join("without/log.csv")).unwrap();
    assert!(a.len() > 1000);
    assert!(a == b, "log.csv differs with the camera");
}

/// The wall scenario as a fleet in `dir`: vehicle `a` carries the camera (and `a_extra`, TOML
/// lines of its own), vehicle `b` hovers at `b_m` without one.
fn wall_fleet(dir: &Path, duration_s: f64, a_extra: &str, b_m: [f64; 3]) -> Scenario {
    wall_scenario(dir, duration_s, 10.0);
    let mut text = std::fs::read_to_string(dir.join("camera_wall.toml")).unwrap();
    let cameras = text.split_off(text.find("[[sensors.camera]]").unwrap());
    let b = format!("[{}, {}, {}]", b_m[0], b_m[1], b_m[2]);
    text.push_str(&format!(
        "[[vehicles]]\nname = \"a\"\n{a_extra}{}\n[[vehicles]]\nname = \"b\"\n\
         initial = {{ position_m = {b} }}\n\
         reference.initial = {{ position_m = {b}, yaw_rad = 0.0 }}\n",
        cameras.replace("[[sensors.camera]]", "[[vehicles.sensors.camera]]")
    ));
    let path = dir.join("fleet.toml");
    std::fs::write(&path, text).unwrap();
    quadsim::scenario::load(path.to_str().unwrap(), &[])
        .expect("fleet loads")
        .0
}

#[test]
fn a_fleet_vehicle_with_its_own_camera_writes_its_files_into_its_folder() {
    if !adapter_available() {
        return;
    }
    let dir = temp_dir("camera-fleet");
    // The wall scenario's file, its camera moved onto the first of two vehicles.
    let fleet = wall_fleet(
        &dir,
        0.5,
        "faults.camera = [{ camera = \"front\", start_s = 0.15, end_s = 0.35, effect = { kind = \"blackout\" } }]\n",
        [0.0, 2.0, 1.0],
    );
    fly(&fleet, &dir.join("run"));
    let a = dir.join("run/vehicles/a");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("camera_front.json")).unwrap()).unwrap();
    // Frames at 0, 0.1, ..., 0.4 s; the vehicle is the first of the fleet, after the wall.
    assert_eq!(json["frames"].as_array().unwrap().len(), 5);
    assert_eq!(json["labels"]["3"], "a");
    // Vehicle a's camera fault: frames at 0.2 and 0.3 s black.
    let codes: Vec<u64> = json["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["fault"].as_u64().unwrap())
        .collect();
    assert_eq!(codes, [0, 0, 1, 1, 0]);
    assert_eq!(
        quadsim::video::probe_mp4(&a.join("camera_front.mp4")).unwrap().frames,
        5
    );
    assert!(!dir.join("run/vehicles/b/camera_front.json").exists());
    assert!(!dir.join("run/camera_front.json").exists());
}

/// The frames of `camera_front.json` in `dir`.
fn front_frames(dir: &Path) -> Vec<serde_json::Value> {
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("camera_front.json")).unwrap()).unwrap();
    json["frames"].as_array().unwrap().clone()
}

/// The wall scenario of `duration_s` at 10 Hz in a new folder `name`, with the `[faults]`
/// entries `faults` (checked); `None` without a software adapter.
fn faulted_wall(name: &str, duration_s: f64, faults: &str) -> Option<(std::path::PathBuf, Scenario)> {
    if !adapter_available() {
        return None;
    }
    let dir = temp_dir(name);
    let mut sc = wall_scenario(&dir, duration_s, 10.0);
    sc.faults = toml::from_str(faults).unwrap();
    quadsim::scenario::validate(&sc).expect("valid faults");
    Some((dir, sc))
}

#[test]
fn a_blackout_and_a_frozen_window_show_in_the_frames_fault_codes_and_depth_statistics() {
    let faults = r#"
[[camera]]
camera = "front"
start_s = 0.45
end_s = 0.95
effect = { kind = "blackout" }
[[camera]]
camera = "front"
start_s = 1.25
end_s = 1.65
effect = { kind = "frozen" }
"#;
    let Some((dir, sc)) = faulted_wall("camera-faults", 2.0, faults) else {
        return;
    };
    let out = dir.join("run");
    run(&sc, &out);
    let frames = front_frames(&out);
    assert_eq!(frames.len(), 20);
    for (k, f) in frames.iter().enumerate() {
        let (code, depth) = (f["fault"].as_u64().unwrap(), &f["depth"]);
        match k {
            // Frames at 0.5 .. 0.9 s: no image, no return.
            5..=9 => {
                assert_eq!(code, 1, "frame {k}");
                assert!(
                    depth["centre_m"].is_null() && depth["min_m"].is_null(),
                    "frame {k}: {depth}"
                );
                assert_eq!(depth["hit_share"], 0.0, "frame {k}");
                assert_eq!(f["label_pixels"], serde_json::json!({"0": 64 * 48}), "frame {k}");
            }
            // Frames at 1.3 .. 1.6 s: frame 12 (1.2 s) repeated exactly.
            13..=16 => {
                assert_eq!(code, 2, "frame {k}");
                assert_eq!(depth, &frames[12]["depth"], "frame {k}");
                assert_eq!(f["label_pixels"], frames[12]["label_pixels"], "frame {k}");
                // The pose is still the true one.
                assert!(f["t_s"].as_f64().unwrap() > frames[12]["t_s"].as_f64().unwrap());
            }
            _ => {
                assert_eq!(code, 0, "frame {k}");
                let centre = depth["centre_m"].as_f64().unwrap();
                assert!((centre - 2.8).abs() < 0.03, "frame {k}: centre depth {centre} m");
                assert!(depth["hit_share"].as_f64().unwrap() > 0.5, "frame {k}: {depth}");
            }
        }
    }
    // The MP4 still has every frame.
    assert_eq!(
        quadsim::video::probe_mp4(&out.join("camera_front.mp4")).unwrap().frames,
        20
    );
}

#[test]
fn camera_noise_repeats_with_the_seed_and_changes_with_it() {
    let noise = "[[camera]]\ncamera = \"front\"\nstart_s = 0.05\n\
                 effect = { kind = \"noise\", sigma_rgb = 8.0, sigma_depth_m = 0.2 }\n";
    let Some((dir, sc)) = faulted_wall("camera-noise", 0.5, noise) else {
        return;
    };
    let runs: Vec<Vec<serde_json::Value>> = [(0, "a"), (0, "b"), (1, "c")]
        .iter()
        .map(|&(seed, name)| {
            let mut s = sc.clone();
            s.seed = seed;
            run(&s, &dir.join(name));
            front_frames(&dir.join(name))
        })
        .collect();
    assert_eq!(runs[0], runs[1], "same seed, same frames");
    assert_ne!(runs[0], runs[2], "another seed, other noise");
    assert!(runs[0][1..].iter().all(|f| f["fault"] == 3));
    assert_eq!(runs[0][0]["fault"], 0);
    // A second noisy camera draws from its own stream: the first one's frames are unchanged.
    let mut two = sc.clone();
    let mut down = two.sensors.camera[0].clone();
    down.name = "down".into();
    down.rpy_deg = [0.0, 45.0, 0.0];
    two.sensors.camera.push(down);
    let mut fault = two.faults.camera[0].clone();
    fault.camera = "down".into();
    two.faults.camera.push(fault);
    quadsim::scenario::validate(&two).expect("valid");
    run(&two, &dir.join("d"));
    assert_eq!(
        front_frames(&dir.join("d")),
        runs[0],
        "another camera changed front's noise"
    );
    assert!(dir.join("d/camera_down.json").exists());
}

/// `quadsim check` of a scenario with the camera entries `entries`.
fn check_camera(name: &str, entries: &str) -> (i32, String) {
    let text = format!("duration = 2.0\n[controller]\nkind = \"proposed\"\n{entries}");
    crate::bad_input::check(&temp_dir(name), &format!("{name}.toml"), &text)
}

fn camera(name: &str, extra: &str) -> String {
    format!("[[sensors.camera]]\nname = \"{name}\"\nwidth = 64\nheight = 48\nfov_deg = 60.0\nrate_hz = 10.0\n{extra}")
}

#[test]
fn bad_camera_config_is_refused_naming_the_key_with_exit_code_2() {
    let (code, err) = check_camera("camera-good", &camera("front", ""));
    assert_eq!(code, 0, "{err}");
    let cases = [
        (
            "camera-duplicate",
            format!("{}{}", camera("front", ""), camera("front", "")),
            "sensors.camera[1].name",
            "earlier camera",
        ),
        (
            "camera-odd",
            camera("front", "").replace("width = 64", "width = 63"),
            "sensors.camera[0].width",
            "even",
        ),
        (
            "camera-rate",
            camera("front", "").replace("rate_hz = 10.0", "rate_hz = 5000.0"),
            "sensors.camera[0].rate_hz",
            "rates.control_hz",
        ),
        (
            "camera-nan",
            camera("front", "xyz_m = [nan, 0.0, 0.0]\n"),
            "sensors.camera[0].xyz_m",
            "finite",
        ),
        (
            "camera-name",
            camera("front/left", ""),
            "sensors.camera[0].name",
            "plain name",
        ),
    ];
    let fault = |effect: &str, window: &str| {
        format!(
            "{}[[faults.camera]]\ncamera = \"front\"\n{window}\neffect = {{ {effect} }}\n",
            camera("front", "")
        )
    };
    let w = "start_s = 1.0\nend_s = 1.5";
    let (code, err) = check_camera(
        "camera-fault-good",
        &fault(
            "kind = \"smudge\", radius_px = 10.0, center_px = [10.0, 20.0], strength = 0.5",
            w,
        ),
    );
    assert_eq!(code, 0, "{err}");
    let cases = cases.into_iter().chain([
        (
            "camera-fault-name",
            fault("kind = \"blackout\"", w).replace("camera = \"front\"\nstart", "camera = \"back\"\nstart"),
            "faults.camera[0].camera",
            "no camera `back`",
        ),
        (
            "camera-fault-nan",
            fault("kind = \"noise\", sigma_rgb = nan", w),
            "faults.camera[0].effect.sigma_rgb",
            "finite",
        ),
        (
            "camera-fault-sigma",
            fault("kind = \"noise\", sigma_depth_m = -0.1", w),
            "faults.camera[0].effect.sigma_depth_m",
            "negative",
        ),
        (
            "camera-fault-radius",
            fault("kind = \"smudge\", radius_px = 100.0", w),
            "faults.camera[0].effect.radius_px",
            "larger side",
        ),
        (
            "camera-fault-strength",
            fault("kind = \"smudge\", radius_px = 10.0, strength = 1.5", w),
            "faults.camera[0].effect.strength",
            "at most 1",
        ),
        (
            "camera-fault-window",
            fault("kind = \"frozen\"", "start_s = 1.0\nend_s = 0.5"),
            "faults.camera[0].end_s",
            "after start_s",
        ),
        (
            "camera-fault-kind",
            fault("kind = \"fog\"", w),
            "faults.camera[0].effect",
            "fog",
        ),
    ]);
    for (file, text, key, reason) in cases {
        let (code, err) = check_camera(file, &text);
        assert_eq!(code, 2, "{file}: {err}");
        assert!(err.contains(key), "{file}: no key `{key}` in: {err}");
        assert!(err.contains(reason), "{file}: no reason `{reason}` in: {err}");
    }
}

/// The messages of `topic` in the MCAP file at `path`: (log time ns, payload).
#[cfg(feature = "mcap")]
fn mcap_messages(path: &Path, topic: &str) -> Vec<(u64, Vec<u8>)> {
    let bytes = std::fs::read(path).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(Result::unwrap)
        .filter(|m| m.channel.topic == topic)
        .map(|m| (m.log_time, m.data.into_owned()))
        .collect()
}

#[cfg(feature = "mcap")]
#[test]
fn the_mcap_log_holds_every_camera_frame_with_its_calibration_and_mount() {
    use foxglove::messages::{CameraCalibration, FrameTransforms, RawImage};
    use prost::Message as _;
    if !adapter_available() {
        return;
    }
    let dir = temp_dir("camera-mcap");
    let mut sc = wall_scenario(&dir, 2.0, 10.0);
    sc.log.format = quadsim::scenario::LogFormats::new(vec![
        quadsim::scenario::LogFormat::Csv,
        quadsim::scenario::LogFormat::Mcap,
    ]);
    let out = dir.join("run");
    run(&sc, &out);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("camera_front.json")).unwrap()).unwrap();
    let frames = json["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 20);
    let file = out.join("log.mcap");
    let topic = |what: &str| format!("/vehicle/camera/front/{what}");
    let depth = mcap_messages(&file, &topic("depth"));
    let image = mcap_messages(&file, &topic("image"));
    let labels = mcap_messages(&file, &topic("segmentation"));
    let calibration = mcap_messages(&file, &topic("calibration"));
    for (what, list) in [
        ("depth", &depth),
        ("image", &image),
        ("segmentation", &labels),
        ("calibration", &calibration),
    ] {
        assert_eq!(list.len(), frames.len(), "{what}: a message per frame");
    }
    for ((t_ns, data), f) in depth.iter().zip(frames) {
        let t = f["t_s"].as_f64().unwrap();
        assert_eq!(*t_ns, (t * 1e9).round() as u64);
        let m = RawImage::decode(&data[..]).unwrap();
        assert_eq!((m.width, m.height, m.encoding.as_str(), m.step), (64, 48, "32FC1", 256));
        assert_eq!(m.frame_id, "vehicle/front");
        let d: Vec<f32> = m
            .data
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
            .collect();
        // The centre as the JSON computes it (the four pixels around the image's centre), to
        // the bit: the same frame.
        let centre = (d[23 * 64 + 31] + d[23 * 64 + 32] + d[24 * 64 + 31] + d[24 * 64 + 32]) / 4.0;
        assert_eq!(centre, f["depth"]["centre_m"].as_f64().unwrap() as f32, "t = {t}");
    }
    let rgb = RawImage::decode(&image[0].1[..]).unwrap();
    assert_eq!(
        (rgb.encoding.as_str(), rgb.step, rgb.data.len()),
        ("rgb8", 192, 64 * 48 * 3)
    );
    let seg = RawImage::decode(&labels[0].1[..]).unwrap();
    let wall_label = seg
        .data
        .chunks_exact(2)
        .map(|b| u16::from_le_bytes([b[0], b[1]]))
        .nth(24 * 64 + 32);
    assert_eq!(
        wall_label,
        Some(quadsim::cameras::FIRST_OBSTACLE_LABEL),
        "the wall is ahead"
    );
    // The pinhole of the JSON: fx = (W/2) / tan(hfov/2).
    let cal = CameraCalibration::decode(&calibration[0].1[..]).unwrap();
    let fx = 32.0 / (30f64.to_radians()).tan();
    assert!(
        (cal.k[0] - fx).abs() < 1e-9 && (cal.k[4] - fx).abs() < 1e-9,
        "{:?}",
        cal.k
    );
    assert_eq!((cal.k[2], cal.k[5]), (31.5, 23.5));
    // The mount, once on /vehicle/tf: the optical +z is the body's +x (the camera looks ahead),
    // +y the body's -z (image rows go down), the eye 0.1 m ahead.
    let mount = mcap_messages(&file, "/vehicle/tf")
        .into_iter()
        .flat_map(|(_, d)| FrameTransforms::decode(&d[..]).unwrap().transforms)
        .find(|t| t.child_frame_id == "vehicle/front")
        .expect("the camera's mount transform");
    assert_eq!(mount.parent_frame_id, "vehicle");
    let p = mount.translation.unwrap();
    assert_eq!((p.x, p.y, p.z), (0.1, 0.0, 0.0));
    let q = mount.rotation.unwrap();
    let q = frames::quat_from_wxyz([q.w, q.x, q.y, q.z]);
    let z = q * nalgebra::Vector3::z();
    let y = q * nalgebra::Vector3::y();
    assert!((z - nalgebra::Vector3::x()).norm() < 1e-12, "{z}");
    assert!((y + nalgebra::Vector3::z()).norm() < 1e-12, "{y}");
}

/// Wraps the scenario's controller: at each new frame of the first camera, the position goal
/// along x becomes `target_m` from what the camera's centre pixels see (the goal the depth
/// says, x now + depth - target); the scenario's own setpoint is ignored. Keeps each frame's
/// index, time and centre depth.
struct DepthKeeper {
    inner: Box<dyn quadsim::controllers::Controller>,
    target_m: f64,
    goal_x_m: Option<f64>,
    seen: Vec<(u64, f64, f32)>,
}

impl quadsim::controllers::Controller for DepthKeeper {
    fn name(&self) -> &str {
        "depth_keeper"
    }

    fn update(
        &mut self,
        input: &quadsim::controllers::ControlInput<'_>,
    ) -> Result<quadsim::controllers::Command, quadsim::controllers::ControllerError> {
        let f = &input.cameras[0];
        if f.is_taken() && self.seen.last().is_none_or(|s| s.0 != f.index) {
            // A frame is given at the control instant it was taken: the depth and the
            // measured position are of the same instant.
            assert_eq!(f.time_s, input.time_s, "a new frame is of this instant");
            let w = f.width as usize;
            let (r, c) = (f.height as usize / 2, w / 2);
            let d = &f.depth_m;
            let centre = (d[(r - 1) * w + c - 1] + d[(r - 1) * w + c] + d[r * w + c - 1] + d[r * w + c]) / 4.0;
            self.seen.push((f.index, f.time_s, centre));
            self.goal_x_m = Some(input.measurement.position_m[0] + f64::from(centre) - self.target_m);
        }
        let mut reference = *input.reference;
        if let Some(x) = self.goal_x_m {
            reference.position_m[0] = x;
        }
        self.inner.update(&quadsim::controllers::ControlInput {
            reference: &reference,
            ..*input
        })
    }
}

#[test]
fn a_controller_that_sees_the_wall_only_through_depth_stops_at_the_distance_it_keeps() {
    if !adapter_available() {
        return;
    }
    let dir = temp_dir("camera-keeper");
    let sc = wall_scenario(&dir, 6.0, 20.0);
    let out = dir.join("run");
    std::fs::create_dir_all(&out).unwrap();
    let built = quadsim::runner::build_plant(&sc).unwrap();
    let inner = quadsim::runner::build_controller_for(&sc, &built.info, crate::common::registry()).unwrap();
    let mut keeper = DepthKeeper {
        inner,
        target_m: 1.0,
        goal_x_m: None,
        seen: Vec::new(),
    };
    let scene = quadsim::scene::SceneDescription::of(&sc, "depth_keeper", "rigid").unwrap();
    let rig = quadsim::cameras::open_rig(&sc, (&scene, &[]), (0, "vehicle"), &out)
        .unwrap()
        .expect("the scenario has a camera");
    let opts = quadsim::runner::RunOptions {
        record: true,
        ..Default::default()
    };
    let report = quadsim::runner::run_on_with(&sc, built, &mut keeper, opts, &mut [], Some(Box::new(rig))).unwrap();
    assert_eq!(report.status, quadsim::runner::Status::Completed, "{:?}", report.reason);
    // The controller saw every frame the camera recorded, the same images (the JSON's centre
    // depth, to the bit), at 20 Hz.
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("camera_front.json")).unwrap()).unwrap();
    let frames = json["frames"].as_array().unwrap();
    assert_eq!(keeper.seen.len(), frames.len());
    assert_eq!(frames.len(), 120, "frames at 0, 0.05, ..., 5.95 s");
    for ((index, t, centre), f) in keeper.seen.iter().zip(frames) {
        assert_eq!(*index, f["index"].as_u64().unwrap() + 1);
        assert_eq!(*t, f["t_s"].as_f64().unwrap());
        assert_eq!(*centre, f["depth"]["centre_m"].as_f64().unwrap() as f32);
    }
    // It started 2.8 m from the wall (the setpoint says stay at x = 0) and flew to where the
    // depth ahead is 1 m: the eye (0.1 m ahead of the body) 1 m from the face at x = 2.9 m,
    // i.e. x = 1.8 m. 2 cm: the PID's settling after 6 s and the hover's tilt on the depth.
    let rec = &report.recording;
    let x = rec.column("x").unwrap();
    let x_end = *x.last().unwrap();
    assert!((x_end - 1.8).abs() < 0.02, "x at the end {x_end} m");
    let (_, _, last) = keeper.seen.last().unwrap();
    assert!((f64::from(*last) - 1.0).abs() < 0.02, "depth ahead at the end {last} m");
}

#[test]
fn a_fleet_vehicle_camera_sees_the_other_vehicle_ahead_with_its_label() {
    if !adapter_available() {
        return;
    }
    let dir = temp_dir("camera-fleet-peer");
    // Vehicle a (camera ahead, 0.1 m in front of its origin) at x = 0; vehicle b hovers 2 m
    // ahead of it, between it and the wall (its face at x = 2.9 m), 2 cm lower: x_quad's body
    // box (0.12 x 0.08 x 0.04 m, its centre 2 cm above the origin) is then centred on a's
    // optical axis.
    let fleet = wall_fleet(&dir, 0.3, "", [2.0, 0.0, 0.98]);
    fly(&fleet, &dir.join("run"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run/vehicles/a/camera_front.json")).unwrap()).unwrap();
    // Labels: 0 sky, 1 ground, 2 the wall, then the vehicles: a 3, b 4.
    assert_eq!(json["labels"]["3"], "a");
    assert_eq!(json["labels"]["4"], "b");
    // Ahead: b's body box, its near face 2 - 0.06 m from a's origin, 1.84 m from the eye
    // (the wall behind it is at 2.8 m); 1 cm: the hovers' drift and tilt over 0.3 s.
    for f in json["frames"].as_array().unwrap() {
        let b_pixels = f["label_pixels"]["4"].as_u64().unwrap_or(0);
        assert!(b_pixels > 0, "b is in view: {}", f["label_pixels"]);
        let centre = f["depth"]["centre_m"].as_f64().unwrap();
        assert!((centre - 1.84).abs() < 0.01, "depth ahead {centre} m");
    }
}

/// An external controller that asks for the camera frames (`ready.cameras`): it answers the
/// hover wrench and reports, from each frame line, the mean of the 4 centre depth pixels
/// (`wall_depth[m]`, the last frame's) and the frame lines seen (`frames_seen[1]`); the log's
/// columns drop the units (`wall_depth`, `frames_seen`).
const WALL_DEPTH_PY: &str = r#"import base64, json, struct, sys
hello = json.loads(sys.stdin.readline())
a = hello["airframe"]
u1 = a["mass_kg"] * a["gravity_m_s2"]
print(json.dumps({"type": "ready", "protocol": "quadsim-controller", "version": 1,
                  "command": "wrench", "telemetry": ["wall_depth[m]", "frames_seen[1]"],
                  "name": "wall_depth", "cameras": True}), flush=True)
depth, seen = 0.0, 0
for line in sys.stdin:
    if line.startswith("{"):
        f = json.loads(line)
        if f["type"] == "frame":
            w, h = f["width"], f["height"]
            d = struct.unpack("<%df" % (w * h), base64.b64decode(f["depth_m"]))
            depth = sum(d[(h // 2 - j) * w + w // 2 - i] for j in (0, 1) for i in (0, 1)) / 4
            seen += 1
        continue
    print(json.dumps([u1, 0.0, 0.0, 0.0, depth, seen]), flush=True)
"#;

/// The wall scenario flown by an external Python controller that asks for the frames: it sees
/// the wall at its distance in the depth image from the first frame on, and gets each frame of
/// `camera_front.json` once, at the control step the frame was taken.
#[test]
fn an_external_controller_gets_the_frames_and_sees_the_wall_in_their_depth() {
    if !adapter_available() {
        return;
    }
    let dir = temp_dir("camera-external");
    wall_scenario(&dir, 1.0, 10.0);
    let script = dir.join("wall_depth.py");
    std::fs::write(&script, WALL_DEPTH_PY).unwrap();
    let text = std::fs::read_to_string(dir.join("camera_wall.toml")).unwrap().replace(
        "[controller]\nkind = \"pid\"\n",
        &format!(
            "[controller]\nkind = \"external\"\n[controller.external]\ncommand = [\"python3\", {:?}]\n",
            script.display().to_string()
        ),
    );
    assert!(text.contains("kind = \"external\""));
    let path = dir.join("external.toml");
    std::fs::write(&path, text).unwrap();
    let sc = quadsim::scenario::load(path.to_str().unwrap(), &[])
        .expect("scenario loads")
        .0;
    let out = dir.join("run");
    run(&sc, &out);
    let frames = front_frames(&out);
    // Frames at 0, 0.1, ..., 0.9 s.
    assert_eq!(frames.len(), 10);
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let t = crate::common::csv_column(&log, "t");
    let depth = crate::common::csv_column(&log, "wall_depth");
    let seen = crate::common::csv_column(&log, "frames_seen");
    // Every frame once: the child's count at the end is the JSON's.
    assert_eq!(*seen.last().unwrap(), frames.len() as f64);
    for (k, f) in frames.iter().enumerate() {
        // The row of the frame's time answers the step that brought it.
        let t_k = f["t_s"].as_f64().unwrap();
        let row = t.iter().position(|&t| (t - t_k).abs() < 1e-9).unwrap();
        assert_eq!(seen[row], (k + 1) as f64, "frame {k} at {t_k} s");
        if row > 0 {
            assert_eq!(seen[row - 1], k as f64, "frame {k} at {t_k} s");
        }
    }
    // The wall's near face is 2.8 m from the eye, from the first frame on (at t = 0).
    assert_eq!(seen[0], 1.0);
    for (i, d) in depth.iter().enumerate() {
        assert!((d - 2.8).abs() < 0.03, "t = {} s: centre depth {d} m", t[i]);
    }
}

#[test]
fn on_every_airframe_the_cameras_see_the_wall_ahead_and_the_ground_below_not_the_vehicle() {
    if !adapter_available() {
        return;
    }
    // The project's airframes and the public anchors when present: a forward camera sees the
    // wall's face 2.8 m from its eye, and one at the body origin looking down sees the ground
    // 1 m below, through the vehicle's own arms and body (a camera never sees its vehicle).
    // 3 cm: each airframe's hover tilt and height error within 1 s from the hover start.
    for airframe in crate::common::airframes() {
        let dir = temp_dir("camera-airframes");
        wall_scenario(&dir, 1.0, 10.0);
        let text = std::fs::read_to_string(dir.join("camera_wall.toml")).unwrap();
        let text = text.replace(
            &format!("airframe = \"{}\"", airframe_path("urdf/x_quad.urdf").display()),
            &format!("airframe = \"{}\"", airframe.display()),
        ) + "[[sensors.camera]]\nname = \"down\"\nrpy_deg = [0.0, 90.0, 0.0]\nwidth = 32\nheight = 32\n\
              fov_deg = 60.0\nrate_hz = 10.0\noutputs = [\"depth\", \"segmentation\"]\nvideo = false\n";
        let path = dir.join("airframe.toml");
        std::fs::write(&path, text).unwrap();
        let sc = quadsim::scenario::load(path.to_str().unwrap(), &[]).expect("loads").0;
        assert_eq!(sc.airframe.as_deref(), Some(airframe.as_path()));
        let out = dir.join("run");
        run(&sc, &out);
        let read = |name: &str| -> serde_json::Value {
            serde_json::from_str(&std::fs::read_to_string(out.join(format!("camera_{name}.json"))).unwrap()).unwrap()
        };
        let (front, down) = (read("front"), read("down"));
        for (json, want) in [(&front, 2.8), (&down, 1.0)] {
            let frames = json["frames"].as_array().unwrap();
            assert_eq!(frames.len(), 10, "{}", airframe.display());
            for f in frames {
                let d = f["depth"]["centre_m"].as_f64().unwrap();
                assert!(
                    (d - want).abs() < 0.03,
                    "{}: depth {d} m, expected {want} m",
                    airframe.display()
                );
            }
        }
        // The downward camera's labels: the ground only (its own vehicle is not drawn for it).
        for f in down["frames"].as_array().unwrap() {
            let labels: Vec<&String> = f["label_pixels"].as_object().unwrap().keys().collect();
            assert_eq!(labels, ["1"], "{}: {}", airframe.display(), f["label_pixels"]);
        }
    }
}
