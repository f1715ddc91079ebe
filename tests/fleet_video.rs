//! Rendering a fleet run (several vehicles in one world, issue 24): a folder built from real
//! one-vehicle runs in `vehicles/<name>/` and a top-level `scene.json` listing them renders
//! every vehicle in one view, each labelled, frame by frame; `quadsim render` does the same
//! from the folder, and a folder with a missing vehicle or a bad scene is an error naming the
//! file. Skipped without a software adapter, like the other video tests.

use std::path::{Path, PathBuf};

use quadsim::render::{DrawnLabel, Renderer};
use quadsim::replay::{CameraConfig, FAULT_LABEL_RGBA, FleetBuilder, FleetRun, LABEL_RGBA};
use quadsim::scene::{SceneDescription, SceneVehicle};

use crate::common::temp_dir;
use crate::video::adapter_available;

const DURATION_S: f64 = 2.0;
const FPS: u32 = 5;
const W: u32 = 320;
const H: u32 = 180;
/// Vehicle `c` loses rotor 1 at this time.
const ONSET_S: f64 = 1.0;

/// A hand-written scenario: an x_quad holding `at` for [`DURATION_S`], rotor 1 failing at
/// [`ONSET_S`] when `fault`.
fn scenario_toml(name: &str, at: [f64; 3], fault: bool) -> String {
    let urdf = Path::new(env!("CARGO_MANIFEST_DIR")).join("urdf/x_quad.urdf");
    let p = format!("[{:.1}, {:.1}, {:.1}]", at[0], at[1], at[2]);
    let mut s = format!(
        "name = \"fleet_{name}\"\nduration = {DURATION_S:.1}\nairframe = \"{}\"\n\n[plant]\nkind = \"rigid\"\n\n\
         [plant.rigid]\nstart_at_hover_speed = true\n\n[initial]\nposition_m = {p}\n\n\
         [reference]\ninitial = {{ position_m = {p}, yaw_rad = 0.0 }}\n\n[controller]\nkind = \"pid\"\n",
        urdf.display()
    );
    if fault {
        s.push_str(&format!(
            "\n[[faults.rotor]]\nrotor = 1\nstart_s = {ONSET_S:.1}\neffect = {{ kind = \"failure\" }}\n"
        ));
    }
    s
}

/// The vehicles of the fleet: name, where it holds, whether it loses a rotor.
const VEHICLES: [(&str, [f64; 3], bool); 3] = [
    ("a", [0.0, 0.0, 2.0], false),
    ("b", [3.0, 1.0, 1.5], false),
    ("c", [-2.0, 2.0, 1.0], true),
];

/// A fleet folder: each vehicle flown by `quadsim run` into `vehicles/<name>/`, and the
/// top-level `scene.json` (the world of the first, no vehicle of its own, the vehicle list).
fn fleet_folder(name: &str) -> PathBuf {
    let dir = temp_dir(name);
    for (v, at, fault) in VEHICLES {
        let toml = dir.join(format!("{v}.toml"));
        std::fs::write(&toml, scenario_toml(v, at, fault)).unwrap();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_quadsim"))
            .arg("run")
            .arg(&toml)
            .args(["--no-plots", "--quiet", "--out"])
            .arg(dir.join("vehicles").join(v))
            .output()
            .unwrap();
        // A vehicle that crashes still leaves its run folder.
        let log = dir.join("vehicles").join(v).join("log.csv");
        assert!(log.is_file(), "{v}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let mut world = SceneDescription::read(&dir.join("vehicles/a/scene.json")).unwrap();
    world.scenario = "fleet of three".into();
    world.visuals.clear();
    world.rotors.clear();
    world.faults.clear();
    world.vehicles = VEHICLES
        .iter()
        .map(|(v, _, _)| SceneVehicle {
            name: v.to_string(),
            dir: format!("vehicles/{v}"),
        })
        .collect();
    world.write(&dir.join("scene.json")).unwrap();
    dir
}

/// The vehicle's logged position at frame time `t_s` (the last row at or before it).
fn position_at(log: &quadsim::log::Recording, t_s: f64) -> [f64; 3] {
    let [t, x, y, z] = ["t", "x", "y", "z"].map(|c| log.index(c).unwrap());
    let row = (0..log.len())
        .take_while(|&i| i == 0 || log.row(i)[t] <= t_s)
        .last()
        .unwrap();
    let r = log.row(row);
    [r[x], r[y], r[z]]
}

/// Pixels of `rgb` inside `label`'s box in `image`, within 64 per channel: text (the box
/// behind it is darkened to at most 2/5 of full scale, 102, so that it cannot pass for white
/// nor for the red label, whose red channel is 255).
fn label_ink(image: &image::RgbaImage, label: &DrawnLabel, rgb: [u8; 3]) -> usize {
    let (x0, y0, x1, y1) = label.rect.expect("drawn");
    (x0..x1)
        .flat_map(|x| (y0..y1).map(move |y| (x, y)))
        .filter(|&(x, y)| {
            let p = image.get_pixel(x, y).0;
            (0..3).all(|i| p[i].abs_diff(rgb[i]) <= 64)
        })
        .count()
}

fn rgb(c: [f32; 4]) -> [u8; 3] {
    [0, 1, 2].map(|i| (c[i] * 255.0).round() as u8)
}

#[test]
fn a_fleet_renders_every_vehicle_labelled_in_one_view_frame_by_frame() {
    if !adapter_available() {
        return;
    }
    let dir = fleet_folder("fleet");
    let world = SceneDescription::read(&dir.join("scene.json")).unwrap();
    let run = FleetRun::read(&dir, world).unwrap();
    assert_eq!(run.vehicles.len(), 3);
    let mut renderer = Renderer::with_samples(W, H, false, 1).unwrap();
    let mut builder = FleetBuilder::new(&mut renderer, &run, CameraConfig::chase()).unwrap();
    let frames = builder.frame_count(FPS);
    assert_eq!(frames, (DURATION_S * f64::from(FPS)) as u64);
    // `c` crashes after losing its rotor: its log is the shortest, and it is shown at its
    // last pose after that.
    let end = |v: &quadsim::replay::FleetVehicle| *v.log.column("t").unwrap().last().unwrap();
    let c_end = end(&run.vehicles[2]);
    assert!(
        c_end < DURATION_S - 0.3 && end(&run.vehicles[0]) > DURATION_S - 0.01,
        "{c_end}"
    );
    let mut red_frames = 0;
    let mut labels_by_frame = Vec::new();
    let mut last_target: Option<[f64; 3]> = None;
    for k in 0..frames {
        let t = k as f64 / f64::from(FPS);
        let scene = builder.scene_at(t);
        // The view follows smoothly: the point looked at moves less than 1 m per frame.
        if let Some(p) = last_target {
            let d = (0..3).map(|i| (scene.camera.target_m[i] - p[i]).powi(2)).sum::<f64>();
            assert!(d.sqrt() < 1.0, "frame {k}: the camera jumped {} m", d.sqrt());
        }
        last_target = Some(scene.camera.target_m);
        let c_status = format!("c: {}", run.vehicles[2].status);
        assert_eq!(
            scene.overlay.contains(&c_status),
            t >= c_end,
            "frame {k}: {:?}",
            scene.overlay
        );
        let image = renderer.render(&scene).unwrap();
        let labels = renderer.last_labels().to_vec();
        if let Ok(d) = std::env::var("QUADSIM_FLEET_FRAMES") {
            image.save(Path::new(&d).join(format!("fleet_{k:02}.png"))).unwrap();
        }
        assert_eq!(labels.len(), run.vehicles.len(), "frame {k}");
        for (v, label) in run.vehicles.iter().zip(&labels) {
            let at = renderer
                .project(&scene.camera, position_at(&v.log, t))
                .unwrap_or_else(|| panic!("frame {k}: {} behind the camera", v.name));
            assert!(
                (0.0..f64::from(W)).contains(&at[0]) && (0.0..f64::from(H)).contains(&at[1]),
                "frame {k} (t = {t}): {} at {at:?}, outside the frame",
                v.name
            );
            assert!(!label.clipped && label.rect.is_some(), "frame {k}: {label:?}");
            let faulted = v.name == "c" && t > ONSET_S;
            let (text, colour) = if faulted {
                ("c: rotor 1 failure".to_string(), FAULT_LABEL_RGBA)
            } else {
                (v.name.clone(), LABEL_RGBA)
            };
            assert_eq!((&label.text, label.rgb), (&text, rgb(colour)), "frame {k}");
            let ink = label_ink(&image, label, label.rgb);
            assert!(ink >= 3, "frame {k}: {ink} pixels of {}'s label colour", v.name);
            if faulted {
                red_frames += 1;
                assert!(
                    scene.overlay.iter().any(|l| l.contains("c: rotor 1 failure")),
                    "frame {k}: {:?}",
                    scene.overlay
                );
            }
        }
        if t <= ONSET_S {
            assert!(
                !scene.overlay.iter().any(|l| l.contains("rotor 1 failure")),
                "frame {k}: {:?}",
                scene.overlay
            );
        }
        labels_by_frame.push(labels);
    }
    // Frames at 1.2, 1.4, 1.6, 1.8 s.
    assert_eq!(red_frames, 4);

    // `quadsim render` on the folder: one view, duration x fps frames, the labels where the
    // library put them.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .arg("render")
        .arg(&dir)
        .args([
            "--width",
            "320",
            "--height",
            "180",
            "--fps",
            "5",
            "--png-frames",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let info = quadsim::video::probe_mp4(&dir.join("video.mp4")).unwrap();
    assert_eq!((info.width, info.height, info.frames), (W, H, frames));
    for (k, labels) in labels_by_frame.iter().enumerate() {
        let png = image::open(dir.join("frames").join(format!("frame_{k:05}.png")))
            .unwrap()
            .to_rgba8();
        for label in labels {
            assert!(label_ink(&png, label, label.rgb) >= 3, "frame {k}: {label:?}");
        }
    }
}

#[test]
fn a_fleet_folder_with_a_missing_vehicle_or_a_bad_scene_is_an_error_naming_the_file() {
    let dir = temp_dir("fleet-bad");
    let world = |vehicles: &[(&str, &str)]| {
        let mut s = serde_json::json!({
            "scenario": "fleet", "controller": "", "plant": "", "visuals": [], "rotors": [],
            "obstacles": [], "faults": [], "ground": true,
        });
        s["vehicles"] = vehicles
            .iter()
            .map(|(n, d)| serde_json::json!({ "name": n, "dir": d }))
            .collect();
        std::fs::write(dir.join("scene.json"), s.to_string()).unwrap();
    };
    let render = || {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_quadsim"))
            .arg("render")
            .arg(&dir)
            .args(["--width", "160", "--height", "90", "--quiet", "--force"])
            .output()
            .unwrap();
        (out.status.code(), String::from_utf8_lossy(&out.stderr).to_string())
    };
    world(&[("a", "vehicles/a")]);
    let (code, err) = render();
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("scene.json") && err.contains("vehicles/a") && err.contains("`a`"),
        "{err}"
    );
    std::fs::create_dir_all(dir.join("vehicles/a")).unwrap();
    std::fs::write(dir.join("vehicles/a/scene.json"), "{ not json").unwrap();
    let (code, err) = render();
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("vehicles/a/scene.json") && err.contains("not valid"),
        "{err}"
    );
    world(&[("a", "../elsewhere")]);
    let (code, err) = render();
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("vehicles[0].dir") && err.contains("../elsewhere"), "{err}");
}

/// The shipped formation (`formation_figure_eight`, cut at 16 s: `right` loses rotor 1 at 14 s
/// and falls) flown and rendered by `quadsim run --render`, checked frame by frame: every
/// vehicle in view and labelled, `right`'s label red from its fault on.
#[test]
fn the_formation_with_its_rotor_loss_renders_every_vehicle_labelled_frame_by_frame() {
    if !adapter_available() {
        return;
    }
    const FPS: u32 = 4;
    const DURATION_S: f64 = 16.0;
    let dir = temp_dir("formation_video").join("run");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args([
            "run",
            "formation_figure_eight",
            "--set",
            "duration=16",
            "--no-plots",
            "--quiet",
        ])
        .args([
            "--render",
            "--width",
            "320",
            "--height",
            "180",
            "--fps",
            "4",
            "--png-frames",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    // Exit 3: a vehicle crashed (the one that lost its rotor), as the scenario says.
    assert_eq!(out.status.code(), Some(3), "{}", String::from_utf8_lossy(&out.stderr));
    let world = SceneDescription::read(&dir.join("scene.json")).unwrap();
    let run = FleetRun::read(&dir, world).unwrap();
    let names: Vec<&str> = run.vehicles.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["lead", "left", "right", "tail"]);
    let mut renderer = Renderer::with_samples(W, H, false, 1).unwrap();
    let mut builder = FleetBuilder::new(&mut renderer, &run, CameraConfig::chase()).unwrap();
    let frames = builder.frame_count(FPS);
    assert_eq!(frames, (DURATION_S * f64::from(FPS)) as u64);
    let info = quadsim::video::probe_mp4(&dir.join("video.mp4")).unwrap();
    assert_eq!((info.width, info.height, info.frames), (W, H, frames));
    let mut red = 0;
    for k in 0..frames {
        let t = k as f64 / f64::from(FPS);
        let scene = builder.scene_at(t);
        let image = renderer.render(&scene).unwrap();
        let labels = renderer.last_labels().to_vec();
        let png = image::open(dir.join("frames").join(format!("frame_{k:05}.png")))
            .unwrap()
            .to_rgba8();
        assert_eq!(labels.len(), 4, "frame {k}");
        for (v, label) in run.vehicles.iter().zip(&labels) {
            let at = renderer
                .project(&scene.camera, position_at(&v.log, t))
                .unwrap_or_else(|| panic!("frame {k}: {} behind the camera", v.name));
            assert!(
                (0.0..f64::from(W)).contains(&at[0]) && (0.0..f64::from(H)).contains(&at[1]),
                "frame {k} (t = {t}): {} at {at:?}, outside the frame",
                v.name
            );
            assert!(!label.clipped && label.rect.is_some(), "frame {k}: {label:?}");
            let faulted = v.name == "right" && t > 14.0;
            let (text, colour) = if faulted {
                ("right: rotor 1 failure".to_string(), FAULT_LABEL_RGBA)
            } else {
                (v.name.clone(), LABEL_RGBA)
            };
            assert_eq!((&label.text, label.rgb), (&text, rgb(colour)), "frame {k}");
            red += usize::from(faulted);
            // The label is in the library's frame and in the CLI's, where the library put it.
            assert!(label_ink(&image, label, label.rgb) >= 3, "frame {k}: {label:?}");
            assert!(label_ink(&png, label, label.rgb) >= 3, "frame {k} (png): {label:?}");
        }
    }
    // Frames at 14.25 to 15.75 s.
    assert_eq!(red, 7);
}
