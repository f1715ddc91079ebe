//! Bad input gets a message naming the file, the key and the reason, and exit code 2.

use std::path::Path;
use std::process::Command;

use crate::common::temp_dir;

/// Writes `text` to a scenario file and runs `quadsim check` on it: the exit code and stderr.
pub fn check(dir: &Path, name: &str, text: &str) -> (i32, String) {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args(["check", path.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{stderr}");
    (out.status.code().unwrap_or(-1), stderr)
}

const GOOD: &str = "duration = 10.0\n[controller]\nkind = \"proposed\"\n";

#[test]
fn a_good_file_checks() {
    let dir = temp_dir("good");
    let (code, err) = check(&dir, "good.toml", GOOD);
    assert_eq!(code, 0, "{err}");
}

fn assert_rejected(file: &str, text: &str, key: &str, reason: &str) {
    let dir = temp_dir(file);
    let (code, err) = check(&dir, file, text);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(file), "no file name in: {err}");
    assert!(err.contains(key), "no key `{key}` in: {err}");
    assert!(err.contains(reason), "no reason `{reason}` in: {err}");
}

#[test]
fn unknown_key() {
    assert_rejected(
        "unknown.toml",
        "duration = 10.0\n[controller.surface]\nk3 = 1.0\n",
        "controller.surface",
        "unknown field `k3`",
    );
}

#[test]
fn wrong_type() {
    assert_rejected(
        "type.toml",
        "duration = 10.0\n[controller.proposed]\nalpha = \"big\"\n",
        "controller.proposed.alpha",
        "invalid type",
    );
}

#[test]
fn nan_value() {
    assert_rejected(
        "nan.toml",
        "duration = 10.0\n[disturbance]\nangular_accel_rad_s2 = [0.2, nan, 0.2]\n",
        "disturbance.angular_accel_rad_s2[1]",
        "finite",
    );
}

#[test]
fn negative_duration() {
    assert_rejected("negative.toml", "duration = -5.0\n", "duration", "must be positive");
}

#[test]
fn gain_out_of_range() {
    assert_rejected(
        "beta.toml",
        "duration = 10.0\n[controller.proposed]\nbeta = 1.5\n",
        "controller.proposed.beta",
        "(0, 1)",
    );
}

#[test]
fn unknown_controller() {
    assert_rejected(
        "ctrl.toml",
        "duration = 10.0\n[controller]\nkind = \"lqr\"\n",
        "controller.kind",
        "unknown controller `lqr`",
    );
}

#[test]
fn syntax_error() {
    assert_rejected("syntax.toml", "duration = = 3\n", "syntax.toml", "not valid TOML");
}

#[test]
fn bad_override_names_the_key() {
    let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args(["check", "paper_fault_free", "--set", "duration=inf"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("paper_fault_free.toml") && err.contains("duration") && err.contains("finite"),
        "{err}"
    );
}

/// `quadsim check paper_fault_free --set ARG`: exit code and stderr.
fn check_with(arg: &str) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args(["check", "paper_fault_free", "--set", arg])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    (out.status.code(), err)
}

#[test]
fn an_override_is_one_value_not_two_keys() {
    for arg in ["name=\"x\"\nduration=1", "name=x\nduration=1", "name=x\rduration=1"] {
        let (code, err) = check_with(arg);
        assert_eq!(code, Some(2), "{arg:?}: {err}");
        assert!(err.contains("--set") || err.contains("override"), "{arg:?}: {err}");
        assert!(err.contains("one TOML value"), "{arg:?}: {err}");
    }
    // A multi-line array is still one value.
    let (code, err) = check_with("disturbance.angular_accel_rad_s2=[0.1,\n0.1,\n0.1]");
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn a_duration_below_one_control_step_is_an_error() {
    for d in ["1e-300", "0.001"] {
        let (code, err) = check_with(&format!("duration={d}"));
        assert_eq!(code, Some(2), "{d}: {err}");
        assert!(
            err.contains("duration") && err.contains("one control step"),
            "{d}: {err}"
        );
    }
    // One step (2.5 ms at 400 Hz) is enough.
    let (code, err) = check_with("duration=0.0025");
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn missing_file() {
    let out = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args(["run", "no/such/file.toml"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("no/such/file.toml"), "{err}");
}

/// A rigid-plant scenario pointing at `urdf` (a file written next to it).
fn check_airframe(name: &str, urdf: Option<&str>) -> (i32, String) {
    let dir = temp_dir(name);
    if let Some(text) = urdf {
        std::fs::write(dir.join(format!("{name}.urdf")), text).unwrap();
    }
    let scenario = format!(
        "duration = 1.0\nairframe = \"{name}.urdf\"\n[plant]\nkind = \"rigid\"\n[controller]\nkind = \"pid\"\n"
    );
    check(&dir, &format!("{name}.toml"), &scenario)
}

#[test]
fn missing_urdf_names_the_file() {
    let (code, err) = check_airframe("nowhere", None);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("nowhere.urdf"), "{err}");
}

#[test]
fn zero_mass_urdf_names_the_file_and_element() {
    let urdf = r#"<robot name="bad"><link name="base"><inertial><mass value="0"/><inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" iyz="0"/></inertial></link>
<quadsim_rotor name="r1" xyz="0.1 0 0" axis="0 0 1" spin="ccw" thrust_coeff="1e-5" torque_coeff="1e-7" time_constant="0.02" min_speed="0" max_speed="500" inertia="1e-6"/></robot>"#;
    let (code, err) = check_airframe("zeromass", Some(urdf));
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("zeromass.urdf") && err.contains("mass"), "{err}");
}

#[test]
fn malformed_urdf_names_the_file() {
    let (code, err) = check_airframe("broken", Some("<robot name=\"x\"><link name=\"base\">"));
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("broken.urdf"), "{err}");
}

#[test]
fn rigid_plant_without_airframe() {
    let dir = temp_dir("no-airframe");
    let (code, err) = check(&dir, "noair.toml", "duration = 1.0\n[plant]\nkind = \"rigid\"\n");
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("noair.toml") && err.contains("airframe") && err.contains("required"),
        "{err}"
    );
}

/// A rigid-plant scenario (x_quad) with extra TOML appended.
fn rigid_with(extra: &str) -> String {
    format!(
        "duration = 1.0\nairframe = \"{}/urdf/x_quad.urdf\"\n[plant]\nkind = \"rigid\"\n[controller]\nkind = \"pid\"\n{extra}",
        env!("CARGO_MANIFEST_DIR")
    )
}

#[test]
fn missing_mesh_file_names_the_file_and_key() {
    let extra = "[world]\nobstacles = [{ shape = { kind = \"mesh\", path = \"nowhere.obj\" }, position_m = [1.0, 0.0, 0.0] }]\n";
    assert_rejected(
        "mesh.toml",
        &rigid_with(extra),
        "world.obstacles[0].shape.path",
        "nowhere.obj",
    );
}

#[test]
fn malformed_mesh_file_names_the_file() {
    let dir = temp_dir("badmesh");
    std::fs::write(dir.join("junk.stl"), [0xde, 0xad, 0xbe, 0xef, 1, 2, 3]).unwrap();
    let extra =
        "[world]\nobstacles = [{ shape = { kind = \"mesh\", path = \"junk.stl\" }, position_m = [1.0, 0.0, 0.0] }]\n";
    let (code, err) = check(&dir, "junkmesh.toml", &rigid_with(extra));
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("junkmesh.toml") && err.contains("junk.stl"), "{err}");
}

#[test]
fn obstacle_with_a_non_positive_size() {
    let extra = "[world]\nobstacles = [{ shape = { kind = \"box\", size_m = [1.0, 0.0, 1.0] }, position_m = [1.0, 0.0, 0.0] }]\n";
    assert_rejected("box.toml", &rigid_with(extra), "world.obstacles[0].shape.size_m", "");
}

#[test]
fn fault_on_a_rotor_that_does_not_exist() {
    let extra = "[[faults.rotor]]\nrotor = 7\nstart_s = 0.5\neffect = { kind = \"failure\" }\n";
    assert_rejected("rotor7.toml", &rigid_with(extra), "faults.rotor[0].rotor", "1 to 4");
}

#[test]
fn fault_on_a_sensor_that_does_not_exist() {
    let extra =
        "[[faults.sensor]]\nchannel = \"magnetometer\"\nstart_s = 0.5\nsignal = { shape = \"step\", value = 1.0 }\n";
    assert_rejected("sensor.toml", &rigid_with(extra), "faults.sensor", "magnetometer");
}

#[test]
fn gust_with_a_negative_duration() {
    let extra = "[[wind.layers]]\nkind = \"gust\"\nstart_s = 0.5\nduration_s = -1.0\npeak_m_s = [1.0, 0.0, 0.0]\n";
    assert_rejected("gust.toml", &rigid_with(extra), "wind.layers[0].duration_s", "positive");
}

#[test]
fn odd_video_width() {
    assert_rejected(
        "video.toml",
        "duration = 1.0\n[video]\nwidth = 1281\n",
        "video.width",
        "even",
    );
}

/// A command whose standard output is a pipe the reader has closed (`quadsim scenarios |
/// head -1`) ends quietly with exit 0, as Unix tools do, instead of panicking.
#[test]
fn a_closed_stdout_pipe_ends_every_printing_command_quietly() {
    let commands: [&[&str]; 7] = [
        &["schema"],
        &["schema", "--markdown"],
        &["scenarios"],
        &["controllers"],
        &["gains", "urdf/cf2x.urdf"],
        &["check", "hover", "--print"],
        &["campaign", "assets/campaigns/envelope_cf2x.toml", "--dry-run"],
    ];
    for args in commands {
        let mut child = Command::new(env!("CARGO_BIN_EXE_quadsim"))
            .args(args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // Close the read end at once: every write of the command meets a closed pipe.
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
    }
}

/// Runs quadsim with `args`, failing the test instead of hanging if it takes over 20 s.
fn run_bounded(args: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_quadsim"))
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed().as_secs() > 20 {
            let _ = child.kill();
            panic!("{args:?} did not end within 20 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    (out.status.code(), err)
}

/// A FIFO or a device given where a file is read (a campaign file, an open-loop command file)
/// is refused with the path and what it is, exit 2, without blocking or reading it.
#[cfg(unix)]
#[test]
fn fifos_and_devices_are_refused_where_files_are_read() {
    let dir = temp_dir("fifo_inputs");
    let fifo = dir.join("input.fifo");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let fifo_s = fifo.to_str().unwrap();
    for (file, what) in [(fifo_s, "FIFO"), ("/dev/zero", "device")] {
        let (code, err) = run_bounded(&["campaign", file, "--dry-run"]);
        assert_eq!(code, Some(2), "{file}: {err}");
        assert!(err.contains(file) && err.contains(what), "{file}: {err}");
        let (code, err) = run_bounded(&[
            "check",
            "hover",
            "--set",
            "controller.kind=open_loop",
            "--set",
            &format!("controller.open_loop.file={file}"),
        ]);
        assert_eq!(code, Some(2), "{file}: {err}");
        assert!(err.contains(file) && err.contains("regular file"), "{file}: {err}");
    }
}

/// A controller whose telemetry names would break the log's CSV header (a line break, a
/// comma, a quote, a name equal to a column such as `t` or `x`, a name given twice) is refused
/// before the run with the name and the reason; a plain name is accepted.
#[test]
fn telemetry_names_that_would_corrupt_the_log_header_are_refused() {
    use quadsim::controllers::{Command as Cmd, ControlInput, Controller, ControllerError};
    struct Named(Vec<String>);
    impl Controller for Named {
        fn name(&self) -> &str {
            "named"
        }
        fn update(&mut self, input: &ControlInput<'_>) -> Result<Cmd, ControllerError> {
            Ok(Cmd::Wrench([input.airframe.weight_n(), 0.0, 0.0, 0.0]))
        }
        fn telemetry_names(&self) -> Vec<String> {
            self.0.clone()
        }
        fn write_telemetry(&self, out: &mut [f64]) {
            out.fill(0.0);
        }
    }
    let sc = crate::common::scenario("paper_fault_free", &["duration=0.1"]);
    let run = |names: &[&str]| {
        let mut c = Named(names.iter().map(|s| s.to_string()).collect());
        quadsim::runner::run(&sc, &mut c, quadsim::runner::RunOptions::default())
    };
    for (names, why) in [
        (&["a\nb"][..], "control character"),
        (&["a,b"][..], "comma"),
        (&["say \"hi\""][..], "quote"),
        (&["t"][..], "already a column"),
        (&["x"][..], "already a column"),
        (&["e", "e"][..], "given twice"),
        (&[""][..], "empty"),
    ] {
        let err = run(names).expect_err("refused").to_string();
        assert!(err.contains("telemetry") && err.contains(why), "{names:?}: {err}");
    }
    assert!(run(&["my_gain[1/s]"]).is_ok());
}

/// An empty `open_loop.file` is reported as that key, not as the scenario's folder (which it
/// used to be joined to and read as).
#[test]
fn an_empty_open_loop_file_names_the_key() {
    let (code, err) = run_bounded(&[
        "check",
        "hover",
        "--set",
        "controller.kind=open_loop",
        "--set",
        "controller.open_loop.file=\"\"",
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("open_loop.file") && err.contains("must name a CSV file"),
        "{err}"
    );
    assert!(!err.contains("not a regular file"), "{err}");
}
