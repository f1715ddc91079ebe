//! Rendering runs to video (feature `render`): frame count and size of the MP4, and the vehicle
//! drawn where its logged pose projects. Skipped, with a message, when the machine has no
//! software graphics adapter, and failed instead when `CI=true` (`.ci/run` installs Mesa's
//! lavapipe).

use quadsim::render::{Camera, RenderError, Renderer};
use quadsim::replay::{CameraConfig, FrameBuilder, RunView, VideoOptions, render_video};
use quadsim::scene::SceneDescription;

use crate::common::{scenario, simulate, temp_dir};

/// Whether a software adapter exists; without one the test skips, except in CI (`CI=true`),
/// where a missing adapter fails it.
pub fn adapter_available() -> bool {
    match Renderer::new(64, 36, false) {
        Ok(_) => true,
        Err(e @ RenderError::NoAdapter { .. }) => {
            assert!(
                std::env::var("CI").as_deref() != Ok("true"),
                "CI=true and no software adapter: {e}"
            );
            eprintln!("skipping: {e}");
            false
        }
        Err(e) => panic!("renderer failed: {e}"),
    }
}

/// An independent decoder counts the frames of `mp4` (FFmpeg's ffprobe): required in CI,
/// which installs it; elsewhere the check says it is skipped.
pub fn assert_ffprobe_frames(mp4: &std::path::Path, frames: u64) {
    let probe = std::process::Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-count_frames",
            "-select_streams",
            "v:0",
            "-show_entries",
            "stream=nb_read_frames",
            "-of",
            "csv=p=0",
        ])
        .arg(mp4)
        .output();
    match probe {
        Ok(out) => {
            let n = String::from_utf8_lossy(&out.stdout).trim().to_string();
            assert_eq!(
                n,
                frames.to_string(),
                "ffprobe: {n} {}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        Err(e) if std::env::var("CI").is_ok_and(|v| v == "true") => {
            panic!("CI=true and no ffprobe ({e}): .ci/run installs it")
        }
        Err(e) => eprintln!("skipped: the ffprobe frame count (ffprobe: {e})"),
    }
}

#[test]
fn a_run_renders_to_an_mp4_of_duration_times_fps_frames() {
    if !adapter_available() {
        return;
    }
    let dir = temp_dir("video");
    let sc = scenario("hover", &["duration=2.0"]);
    let r = simulate(&sc, None);
    let scene = SceneDescription::of(&sc, &r.controller, &r.plant).unwrap();
    let views = [
        RunView {
            scene: &scene,
            log: &r.recording,
            status: "completed".into(),
        },
        RunView {
            scene: &scene,
            log: &r.recording,
            status: "completed".into(),
        },
    ];
    let opts = VideoOptions {
        width: 320,
        height: 180,
        fps: 10,
        gif: Some(dir.join("v.gif")),
        ..Default::default()
    };
    let mp4 = dir.join("v.mp4");
    let report = render_video(&views, &opts, &mp4).unwrap();
    // The log ends at 1.9975 s: frames at 0, 0.1, ..., 1.9 s.
    assert_eq!(report.frames, 20);
    let info = quadsim::video::probe_mp4(&mp4).unwrap();
    assert_eq!((info.width, info.height, info.frames), (320, 180, 20));
    assert!((info.duration_s - 2.0).abs() < 1e-3, "{info:?}");
    assert!(std::fs::metadata(dir.join("v.gif")).unwrap().len() > 1000);
    assert_ffprobe_frames(&mp4, 20);
}

#[test]
fn the_vehicle_appears_where_its_logged_pose_projects() {
    if !adapter_available() {
        return;
    }
    let sc = scenario("hover", &["duration=3.0"]);
    let r = simulate(&sc, None);
    let scene = SceneDescription::of(&sc, &r.controller, &r.plant).unwrap();
    let (w, h) = (320u32, 180u32);
    let mut renderer = Renderer::new(w, h, false).unwrap();
    let eye = [-2.0, -1.5, 2.0];
    let mut with = FrameBuilder::new(&mut renderer, &scene, &r.recording, "", CameraConfig::fixed(eye)).unwrap();
    let t = 2.5;
    let s = with.scene_at(&r.recording, t);
    // The overlay names the airframe the run flew.
    let urdf = sc
        .airframe
        .as_deref()
        .and_then(|p| p.file_name())
        .unwrap()
        .to_str()
        .unwrap();
    assert!(
        s.overlay.iter().any(|l| l.contains(urdf)),
        "{urdf} not in {:?}",
        s.overlay
    );
    let full = renderer.render(&s).unwrap();
    // The same scene without the vehicle, its rotors and the reference marker: the difference
    // is the vehicle.
    let mut bare = s.clone();
    bare.objects.clear();
    bare.lines.clear();
    bare.overlay.clear();
    let mut plain = s.clone();
    plain.overlay.clear();
    plain.lines.clear();
    plain.objects.pop(); // the reference marker
    let (a, b) = (renderer.render(&plain).unwrap(), renderer.render(&bare).unwrap());
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
    for (x, y, p) in a.enumerate_pixels() {
        let q = b.get_pixel(x, y);
        let d: i32 = (0..3).map(|c| (i32::from(p[c]) - i32::from(q[c])).abs()).sum();
        if d > 60 {
            sx += f64::from(x);
            sy += f64::from(y);
            n += 1.0;
        }
    }
    assert!(n > 20.0, "the vehicle covers only {n} pixels");
    let row = (t * 400.0) as usize;
    let pos = ["x", "y", "z"].map(|c| r.recording.column(c).unwrap()[row]);
    let target = Camera::looking_at(eye, pos);
    let expect = renderer.project(&s.camera, pos).expect("in front of the camera");
    assert_eq!(s.camera.eye_m, target.eye_m);
    // The vehicle's pixels centre on its projected position within 3 px (the body is not
    // symmetric about the base link in the image: arms, discs and perspective).
    let (cx, cy) = (sx / n, sy / n);
    assert!(
        (cx - expect[0]).abs() < 3.0 && (cy - expect[1]).abs() < 3.0,
        "centroid ({cx}, {cy}) vs projection {expect:?}"
    );
    assert_ne!(full, b, "the frame with the vehicle must differ from the empty scene");
}

#[test]
fn live_rendering_alongside_the_run_gives_the_same_frames_as_rendering_after_it() {
    if !adapter_available() {
        return;
    }
    let dir = temp_dir("live-video");
    let sc = scenario("hover", &["duration=1.5"]);
    let scene = SceneDescription::of(&sc, "pid", "rigid").unwrap();
    let opts = VideoOptions {
        width: 160,
        height: 90,
        fps: 20,
        png_frames: Some(dir.join("live")),
        ..Default::default()
    };
    let (tx, rx) = std::sync::mpsc::channel();
    let live = dir.join("live.mp4");
    let report = std::thread::scope(|s| {
        let h = s.spawn(|| quadsim::replay::render_live(&scene, rx, &opts, &live));
        let mut sink = quadsim::replay::LiveSink(tx);
        let built = quadsim::runner::build_plant(&sc).unwrap();
        let registry = quadsim::controllers::registry::Registry::default();
        let mut c = quadsim::runner::build_controller_for(&sc, &built.info, &registry).unwrap();
        let r = quadsim::runner::run_on(
            &sc,
            built,
            c.as_mut(),
            quadsim::runner::RunOptions {
                csv: None,
                record: true,
                cancel: None,
            },
            &mut [&mut sink],
        )
        .unwrap();
        drop(sink);
        (r, h.join().unwrap().unwrap())
    });
    let (run, video) = report;
    assert_eq!(video.frames, 30);
    assert_eq!(quadsim::video::probe_mp4(&live).unwrap().frames, 30);
    // The same frames from the finished log (no overlay status line, as live).
    let views = [RunView {
        scene: &scene,
        log: &run.recording,
        status: String::new(),
    }];
    let after = VideoOptions {
        png_frames: Some(dir.join("after")),
        ..opts.clone()
    };
    render_video(&views, &after, &dir.join("after.mp4")).unwrap();
    for k in [0, 15, 29] {
        let f = format!("frame_{k:05}.png");
        let (a, b) = (
            image::open(dir.join("live").join(&f)).unwrap(),
            image::open(dir.join("after").join(&f)).unwrap(),
        );
        assert!(a == b, "frame {k} differs between live and offline rendering");
    }
}

#[test]
fn quadsim_render_re_renders_a_finished_run_from_its_folder() {
    if !adapter_available() {
        return;
    }
    let dir = temp_dir("cli-render");
    let bin = env!("CARGO_BIN_EXE_quadsim");
    let run = std::process::Command::new(bin)
        .args(["run", "hover", "--no-plots", "--set", "duration=1.0", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(dir.join("scene.json").is_file());
    let out = std::process::Command::new(bin)
        .arg("render")
        .arg(&dir)
        .args(["--width", "160", "--height", "90", "--fps", "5"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // Neither Mesa's XDG_RUNTIME_DIR complaint nor OpenH264's rate-control warning reaches
    // the user.
    let noise = String::from_utf8_lossy(&out.stderr);
    assert!(
        !noise.contains("[OpenH264]") && !noise.contains("XDG_RUNTIME_DIR"),
        "{noise}"
    );
    // The log ends at 0.9975 s: frames at 0, 0.2, ..., 0.8 s.
    let info = quadsim::video::probe_mp4(&dir.join("video.mp4")).unwrap();
    assert_eq!((info.width, info.height, info.frames), (160, 90, 5));
    let bad = std::process::Command::new(bin)
        .args(["render", "--camera", "sideways"])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2), "{}", String::from_utf8_lossy(&bad.stderr));
    let render = |extra: &[&str]| {
        std::process::Command::new(bin)
            .arg("render")
            .arg(&dir)
            .args(["--height", "90", "--quiet"])
            .args(extra)
            .output()
            .unwrap()
    };
    let first = std::fs::read(dir.join("video.mp4")).unwrap();
    // Never replaced without --force; --msaa 3 and odd sizes are bad input.
    for extra in [
        &["--width", "160"][..],
        &["--width", "160", "--msaa", "3"][..],
        &["--width", "161", "--force"][..],
        // Below the encoder's 16 x 16 macroblock: an option error, not the encoder's.
        &["--width", "8", "--force"][..],
    ] {
        let out = render(extra);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{extra:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let small = String::from_utf8_lossy(&render(&["--width", "2", "--force"]).stderr).to_string();
    assert!(small.contains("width") && small.contains("from 16 to 3840"), "{small}");
    assert_eq!(std::fs::read(dir.join("video.mp4")).unwrap(), first);
    // A log cut short (a run killed while writing, a copy that stopped): the logged part is
    // shown, and the user is told what is missing, naming the file.
    let cut = temp_dir("cli-render-cut");
    for f in ["scene.json", "summary.json"] {
        std::fs::copy(dir.join(f), cut.join(f)).unwrap();
    }
    let log = std::fs::read(dir.join("log.csv")).unwrap();
    std::fs::write(cut.join("log.csv"), &log[..log.len() / 2]).unwrap();
    let out = std::process::Command::new(bin)
        .arg("render")
        .arg(&cut)
        .args(["--width", "160", "--height", "90", "--fps", "5", "--quiet"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("log.csv: the log is truncated: its last line is incomplete (left out)")
            && err.contains("but summary.json says the run flew 1 s"),
        "{err}"
    );
    // A log with a header and no rows (a run that failed at once) is an error naming it.
    std::fs::write(cut.join("log.csv"), log.split(|b| *b == b'\n').next().unwrap()).unwrap();
    let out = std::process::Command::new(bin)
        .args(["render", "--force"])
        .arg(&cut)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("log.csv") && err.contains("no rows"), "{err}");
    // --beside writes its own file and leaves both folders' videos as they were.
    let other = temp_dir("cli-render-other");
    let run = std::process::Command::new(bin)
        .args(["run", "hover", "--no-plots", "--set", "duration=0.5", "--out"])
        .arg(&other)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let beside = render(&["--width", "160", "--fps", "5", "--beside", other.to_str().unwrap()]);
    assert!(beside.status.success(), "{}", String::from_utf8_lossy(&beside.stderr));
    let name = format!("video_beside_{}.mp4", other.file_name().unwrap().to_string_lossy());
    // Two panels of 80 px side by side.
    assert_eq!(quadsim::video::probe_mp4(&dir.join(name)).unwrap().width, 160);
    assert_eq!(std::fs::read(dir.join("video.mp4")).unwrap(), first);
    assert!(!other.join("video.mp4").exists());
    // --out FILE, and --force replaces.
    let out_file = other.join("mine.mp4");
    assert!(
        render(&["--width", "160", "--fps", "5", "--out", out_file.to_str().unwrap()])
            .status
            .success()
    );
    assert_eq!(quadsim::video::probe_mp4(&out_file).unwrap().frames, 5);
    assert!(render(&["--width", "160", "--force", "--fps", "10"]).status.success());
    assert_eq!(quadsim::video::probe_mp4(&dir.join("video.mp4")).unwrap().frames, 10);
}

/// Pixels of `with` that differ from `without` by more than 60 (sum over RGB).
fn differing_pixels(with: &image::RgbaImage, without: &image::RgbaImage) -> usize {
    with.pixels()
        .zip(without.pixels())
        .filter(|(p, q)| (0..3).map(|c| (i32::from(p[c]) - i32::from(q[c])).abs()).sum::<i32>() > 60)
        .count()
}

/// (vehicle pixels, reference-marker pixels) of one frame of `sc` flown for its duration,
/// at `t_s`, with the camera keys of `video`.
fn vehicle_and_marker_pixels(
    sc: &quadsim::scenario::Scenario,
    video: &quadsim::scenario::VideoConfig,
    t_s: f64,
) -> (usize, usize) {
    let r = simulate(sc, None);
    let scene = SceneDescription::of(sc, &r.controller, &r.plant).unwrap();
    let mut renderer = Renderer::new(320, 180, false).unwrap();
    let mut b = FrameBuilder::new(&mut renderer, &scene, &r.recording, "", CameraConfig::of(video)).unwrap();
    let mut s = b.scene_at(&r.recording, t_s);
    s.overlay.clear();
    s.lines.clear();
    let statics = scene.obstacles.len();
    let full = renderer.render(&s).unwrap();
    let mut no_marker = s.clone();
    no_marker.objects.pop();
    let mut bare = no_marker.clone();
    bare.objects.truncate(statics);
    let (a, b, c) = (
        full,
        renderer.render(&no_marker).unwrap(),
        renderer.render(&bare).unwrap(),
    );
    (differing_pixels(&b, &c), differing_pixels(&a, &b))
}

/// Issue 10 item 7: by default the chase camera frames the airframe whatever its size (a 9 cm
/// Crazyflie included): the vehicle covers at least 0.2 % of the image, and the reference
/// marker is smaller than the vehicle. Every airframe in `urdf/` and the anchors is flown.
#[test]
fn the_chase_camera_frames_every_airframe_and_the_marker_is_smaller_than_it() {
    if !adapter_available() {
        return;
    }
    let mut files: Vec<std::path::PathBuf> = ["urdf", "../shared/anchors/urdf"]
        .iter()
        .flat_map(|d| {
            std::fs::read_dir(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(d))
                .into_iter()
                .flatten()
        })
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "urdf"))
        .collect();
    files.sort();
    let mut flown = Vec::new();
    for f in &files {
        let set = [format!("airframe={}", f.display()), "duration=2.0".to_string()];
        let o: Vec<quadsim::scenario::Override> = set.iter().map(|s| s.parse().unwrap()).collect();
        let sc = match quadsim::scenario::load("hover", &o) {
            Ok((sc, _)) => sc,
            Err(e) => {
                eprintln!("{}: not a flyable airframe for hover: {e}", f.display());
                continue;
            }
        };
        let built = match quadsim::runner::build_plant(&sc) {
            Ok(b) => b,
            Err(e) => {
                eprintln!("{}: not flyable: {e}", f.display());
                continue;
            }
        };
        let registry = quadsim::controllers::registry::Registry::default();
        if quadsim::runner::build_controller_for(&sc, &built.info, &registry).is_err() {
            eprintln!("{}: no pid controller for it", f.display());
            continue;
        }
        let (vehicle, marker) = vehicle_and_marker_pixels(&sc, &quadsim::scenario::VideoConfig::default(), 1.9);
        let image = 320 * 180;
        // Over 0.2 % of the image: a 1280x720 frame shows the vehicle over more than 1800
        // pixels.
        assert!(
            vehicle * 500 > image,
            "{}: the vehicle covers {vehicle} of {image} pixels",
            f.display()
        );
        assert!(
            marker < vehicle,
            "{}: marker {marker} px, vehicle {vehicle} px",
            f.display()
        );
        flown.push(f.file_name().unwrap().to_string_lossy().into_owned());
    }
    for must in ["x_quad.urdf", "cf2x.urdf"] {
        assert!(flown.iter().any(|f| f == must), "{must} was not flown: {flown:?}");
    }
}

/// Issue 10 item 7: `--camera top-down` shows the paper plant's quadrotor.
#[test]
fn the_top_down_camera_shows_the_paper_quad() {
    if !adapter_available() {
        return;
    }
    let sc = scenario("paper_fault_free", &["duration=2.0"]);
    let video = quadsim::scenario::VideoConfig {
        camera: quadsim::scenario::CameraKind::TopDown,
        ..Default::default()
    };
    let (vehicle, _) = vehicle_and_marker_pixels(&sc, &video, 1.9);
    // Seen from 6 spans above, the quadrotor is about a seventh of the image height across;
    // its arms and hub (the discs are translucent) cover over 0.2 % of the pixels (12 spans
    // above: 0.07 %, measured).
    assert!(
        vehicle * 500 > 320 * 180,
        "the paper quad covers {vehicle} pixels seen from above"
    );
}

/// Issue 9: a render that fails half-way leaves the previous video untouched and no
/// temporary file behind.
#[test]
fn a_failed_render_leaves_the_previous_video_untouched() {
    if !adapter_available() {
        return;
    }
    let dir = temp_dir("failed-render");
    let sc = scenario("hover", &["duration=1.0"]);
    let r = simulate(&sc, None);
    let scene = SceneDescription::of(&sc, &r.controller, &r.plant).unwrap();
    let mp4 = dir.join("video.mp4");
    std::fs::write(&mp4, b"the earlier, good video").unwrap();
    // Frame 3 cannot be written as PNG: a folder has its name.
    let frames = dir.join("frames");
    std::fs::create_dir_all(frames.join("frame_00003.png")).unwrap();
    let opts = VideoOptions {
        width: 160,
        height: 90,
        fps: 10,
        png_frames: Some(frames),
        ..Default::default()
    };
    let views = [RunView {
        scene: &scene,
        log: &r.recording,
        status: "completed".into(),
    }];
    let err = render_video(&views, &opts, &mp4).unwrap_err();
    assert!(err.to_string().contains("frame_00003.png"), "{err}");
    assert_eq!(std::fs::read(&mp4).unwrap(), b"the earlier, good video");
    assert!(!quadsim::replay::partial_path(&mp4).exists());
    // A successful render replaces it.
    let ok = VideoOptions {
        png_frames: None,
        ..opts
    };
    render_video(&views, &ok, &mp4).unwrap();
    assert_eq!(quadsim::video::probe_mp4(&mp4).unwrap().frames, 10);
    assert!(!quadsim::replay::partial_path(&mp4).exists());
}

/// Frames `frame_*.png` in `dir`, sorted.
fn frames_in(dir: &std::path::Path) -> Vec<image::RgbImage> {
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .collect();
    paths.sort();
    paths.iter().map(|p| image::open(p).unwrap().to_rgb8()).collect()
}

/// Standard deviation of the luminance over columns `x0..x1`: 0 for a blank (cleared) frame.
fn luminance_std(img: &image::RgbImage, x0: u32, x1: u32) -> f64 {
    let lum: Vec<f64> = (x0..x1)
        .flat_map(|x| (0..img.height()).map(move |y| (x, y)))
        .map(|(x, y)| {
            let p = img.get_pixel(x, y);
            0.299 * f64::from(p[0]) + 0.587 * f64::from(p[1]) + 0.114 * f64::from(p[2])
        })
        .collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    (lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64).sqrt()
}

/// The frames are drawn: both panels of each have structure (ground, grid, objects, text),
/// the panels show different runs, and the picture changes over time.
fn assert_not_blank(frames: &[image::RgbImage], what: &str) {
    let w = frames[0].width();
    for (k, f) in frames.iter().enumerate() {
        for (x0, x1) in [(0, w / 2), (w / 2, w)] {
            let s = luminance_std(f, x0, x1);
            assert!(
                s > 8.0,
                "{what}: frame {k}, columns {x0}..{x1}: luminance std {s}, blank"
            );
        }
    }
    assert!(
        frames.first() != frames.last(),
        "{what}: first and last frames are identical"
    );
}

fn quadsim<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> std::process::Output {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args(args)
        .output()
        .unwrap();
    let shown: Vec<_> = args.iter().map(|a| a.as_ref().to_string_lossy()).collect();
    assert!(
        out.status.success(),
        "quadsim {shown:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

#[test]
fn render_beside_draws_the_main_jobs_two_runs_side_by_side() {
    // The main job's library part (both controllers in parallel, 2 s), then its video step as
    // `quadsim render A --beside B` at 128x72 and 10 frames/s, with PNG frames and a GIF.
    if !adapter_available() {
        return;
    }
    let dir = temp_dir("smoke-beside");
    let set: Vec<quadsim::scenario::Override> = vec!["duration=2.0".parse().unwrap()];
    let job = quadsim::flagship::fly_both(&crate::common::session(), &dir, &set).expect("main job runs");
    let (a, b) = (&job.flights[0].dir, &job.flights[1].dir);
    let mut args: Vec<std::ffi::OsString> = vec!["render".into(), a.into(), "--beside".into(), b.into()];
    args.extend(
        [
            "--width",
            "128",
            "--height",
            "72",
            "--fps",
            "10",
            "--png-frames",
            "--gif",
        ]
        .map(Into::into),
    );
    quadsim(&args);
    // Without --out, `render A --beside B` writes A/video_beside_B.mp4 (never A's own video).
    let mp4 = a.join("video_beside_baseline.mp4");
    assert!(!a.join("video.mp4").exists());
    // The logs end at 1.9975 s: frames at 0, 0.1, ..., 1.9 s.
    let info = quadsim::video::probe_mp4(&mp4).unwrap();
    assert_eq!((info.width, info.height, info.frames), (128, 72, 20), "{info:?}");
    let frames = frames_in(&a.join("frames"));
    assert_eq!(frames.len(), 20);
    assert_eq!((frames[0].width(), frames[0].height()), (128, 72));
    assert_not_blank(&frames, "render --beside");
    // The left panel is the first run, the right the second: they differ.
    let half = |f: &image::RgbImage, x0: u32| image::imageops::crop_imm(f, x0, 0, 64, 72).to_image();
    assert!(
        half(&frames[19], 0) != half(&frames[19], 64),
        "both panels show the same picture"
    );
    assert!(std::fs::metadata(mp4.with_extension("gif")).unwrap().len() > 1000);
}

#[test]
fn repro_render_writes_one_side_by_side_video_per_scenario() {
    if !adapter_available() {
        return;
    }
    let dir = temp_dir("smoke-repro-render");
    let mut args: Vec<std::ffi::OsString> = [
        "repro",
        "--scenario",
        "fault_free",
        "--set",
        "duration=2.0",
        "--no-plots",
        "--render",
        "--width",
        "128",
        "--height",
        "72",
        "--fps",
        "5",
        "--png-frames",
        "--out",
    ]
    .map(Into::into)
    .to_vec();
    args.push(dir.clone().into());
    quadsim(&args);
    let info = quadsim::video::probe_mp4(&dir.join("video_fault_free.mp4")).unwrap();
    assert_eq!((info.width, info.height, info.frames), (128, 72, 10), "{info:?}");
    let frames = frames_in(&dir.join("frames"));
    assert_eq!(frames.len(), 10);
    assert_not_blank(&frames, "repro --render");
    assert!(dir.join("rmse.json").is_file() && dir.join("tables.md").is_file());
    // Each repro run is an ordinary run folder: `quadsim render` replays the pair from their
    // `scene.json` and `log.csv` into the same frames that repro drew from memory.
    let replay = dir.join("replay");
    std::fs::create_dir_all(&replay).unwrap();
    let mut args: Vec<std::ffi::OsString> = vec![
        "render".into(),
        dir.join("fault_free/proposed").into(),
        "--beside".into(),
        dir.join("fault_free/baseline").into(),
        "--out".into(),
        replay.join("replay.mp4").into(),
    ];
    args.extend(["--width", "128", "--height", "72", "--fps", "5", "--png-frames"].map(Into::into));
    quadsim(&args);
    let info = quadsim::video::probe_mp4(&replay.join("replay.mp4")).unwrap();
    assert_eq!((info.width, info.height, info.frames), (128, 72, 10), "{info:?}");
    let replayed = frames_in(&replay.join("frames"));
    assert_eq!(replayed.len(), frames.len());
    for (k, (a, b)) in frames.iter().zip(&replayed).enumerate() {
        assert!(a == b, "frame {k}: the replay differs from repro's own video");
    }
}

#[test]
fn the_main_job_runs_end_to_end_at_a_small_size() {
    // `quadsim` without a subcommand, shortened and small: both runs, the table, the figures
    // and the side-by-side video with its GIF.
    if !adapter_available() {
        return;
    }
    let dir = temp_dir("smoke-main-job");
    let mut args: Vec<std::ffi::OsString> = vec!["--out".into(), dir.clone().into()];
    args.extend(
        [
            "--set",
            "duration=2.0",
            "--width",
            "128",
            "--height",
            "72",
            "--fps",
            "5",
        ]
        .map(Into::into),
    );
    quadsim(&args);
    let info = quadsim::video::probe_mp4(&dir.join("obstacle_gusts.mp4")).unwrap();
    // The logs end at 1.9975 s: frames at 0, 0.2, ..., 1.8 s.
    assert_eq!((info.width, info.height, info.frames), (128, 72, 10), "{info:?}");
    for f in [
        "obstacle_gusts.gif",
        "metrics.md",
        "tracking.png",
        "inputs.png",
        "proposed/log.csv",
        "proposed/summary.json",
        "proposed/scene.json",
        "baseline/log.csv",
        "baseline/summary.json",
        "baseline/scene.json",
    ] {
        assert!(dir.join(f).exists(), "missing {f}");
    }
    let table = std::fs::read_to_string(dir.join("metrics.md")).unwrap();
    assert!(table.contains("proposed") && table.contains("baseline"), "{table}");
}
