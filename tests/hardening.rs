//! Hostile input (issue 9): each class of the issue's examples gets a clear error naming the
//! file, the key and the reason (exit 2 at the command line), never a hang, an abort or a panic.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use quadsim::SimError;
use quadsim::scenario::{Override, load, load_str};

use crate::common::temp_dir;

fn quadsim(args: &[&str]) -> (i32, String) {
    let out: Output = Command::new(env!("CARGO_BIN_EXE_quadsim")).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    (out.status.code().unwrap_or(-1), stderr)
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn sets(set: &[&str]) -> Vec<Override> {
    set.iter().map(|s| s.parse().expect("override")).collect()
}

/// Loads a built-in scenario with overrides and returns the error text, asserting it names
/// the scenario file, the key and the reason.
fn rejected(name: &str, set: &[&str], key: &str, reason: &str) -> String {
    let e = load(name, &sets(set)).expect_err("must be rejected").to_string();
    assert!(e.contains(&format!("{name}.toml")), "no file in: {e}");
    assert!(e.contains(key), "no key `{key}` in: {e}");
    assert!(e.contains(reason), "no reason `{reason}` in: {e}");
    e
}

// --- Hangs and aborts: counts and rates are bounded before anything runs. ---

#[test]
fn run_length_and_rates_are_bounded() {
    rejected("hover", &["duration=1e300"], "`duration`", "at most 1e8");
    rejected(
        "hover",
        &["rates.physics_hz=1e12"],
        "rates.physics_hz",
        "at most 1000000 Hz",
    );
    // 3e5 s at 400 Hz: 1.2e8 control steps (the 73 GB reservation of the issue).
    rejected("paper_sensor_fault", &["duration=3e5"], "`duration`", "1.200e8 ticks");
    // Just below the bound loads (1e8 ticks is the documented maximum).
    load("paper_sensor_fault", &sets(&["duration=2.5e5"])).unwrap();
    rejected(
        "hover",
        &["sensors.position.rate_hz=1e20"],
        "sensors.position.rate_hz",
        "at most 400 Hz",
    );
}

#[cfg(unix)]
#[test]
fn mesh_files_must_be_regular() {
    let dir = temp_dir("mesh-special");
    let fifo = dir.join("pipe.obj");
    let c = std::ffi::CString::new(fifo.as_os_str().as_encoded_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    std::os::unix::fs::symlink("/dev/zero", dir.join("zero.stl")).unwrap();
    for (file, why) in [("pipe.obj", "FIFO"), ("zero.stl", "a device")] {
        let text = format!(
            "duration = 1.0\nairframe = \"{}\"\n[plant]\nkind = \"rigid\"\n[[world.obstacles]]\n\
             shape = {{ kind = \"mesh\", path = \"{file}\" }}\nposition_m = [3, 0, 0]\n",
            root().join("urdf/x_quad.urdf").display()
        );
        let path = dir.join("s.toml");
        std::fs::write(&path, text).unwrap();
        let started = std::time::Instant::now();
        let (code, err) = quadsim(&["check", path.to_str().unwrap()]);
        assert!(started.elapsed().as_secs() < 30, "took {:?}", started.elapsed());
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("world.obstacles[0].shape.path"), "{err}");
        assert!(err.contains(why), "{err}");
    }
}

#[test]
fn a_deep_set_key_is_an_error_not_a_stack_overflow() {
    // 55,000 segments: too long an argument; 40 segments: too deep a key.
    let key = vec!["a"; 55_000].join(".");
    let e = format!("{key}=1").parse::<Override>().unwrap_err().to_string();
    assert!(e.contains("110001 bytes long; at most 65536"), "{e}");
    let (code, err) = quadsim(&["check", "hover", "--set", &format!("{key}=1")]);
    assert_eq!(code, 2, "{err}");
    let key = vec!["a"; 40].join(".");
    let e = format!("{key}=1").parse::<Override>().unwrap_err().to_string();
    assert!(e.contains("40 segments; at most 32"), "{e}");
    // A hand-built override with no key is an error too, not a panic.
    let o = Override {
        arg: "=1".into(),
        key: vec![],
        value: toml::Value::Integer(1),
    };
    assert!(load("hover", &[o]).is_err());
}

// --- Panics: shapes and rotor axes are checked when the airframe is read. ---

fn urdf_variant(dir: &Path, name: &str, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("urdf/x_quad.urdf")).unwrap();
    assert!(text.contains(from), "{from}");
    let p = dir.join(name);
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p
}

#[test]
fn negative_cylinder_and_downward_rotor_are_input_errors() {
    let dir = temp_dir("urdf-panics");
    let cyl = urdf_variant(
        &dir,
        "negcyl.urdf",
        "<box size=\"0.5 0.5 0.06\"/>",
        "<cylinder radius=\"-0.1\" length=\"0.1\"/>",
    );
    let down = urdf_variant(&dir, "down.urdf", "axis=\"0 0 1\"", "axis=\"0 0 -1\"");
    for (urdf, what) in [(&cyl, "<cylinder radius>"), (&down, "`axis`")] {
        let set = format!("airframe={}", urdf.display());
        let (code, err) = quadsim(&["check", "hover", "--set", &set]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains(urdf.file_name().unwrap().to_str().unwrap()), "{err}");
        assert!(err.contains(what), "{err}");
    }
    let e = quadsim::airframe::load(&down).unwrap_err().to_string();
    assert!(e.contains("must point up"), "{e}");
}

#[test]
fn deeply_nested_urdf_is_an_error_not_a_stack_overflow() {
    let dir = temp_dir("deep-urdf");
    let n = 20_000;
    let text = format!("<robot name=\"r\">{}{}</robot>", "<a>".repeat(n), "</a>".repeat(n));
    let p = dir.join("deep.urdf");
    std::fs::write(&p, text).unwrap();
    let e = quadsim::airframe::load(&p).unwrap_err().to_string();
    assert!(e.contains("deep.urdf") && e.contains("20001 deep; at most 64"), "{e}");
}

// --- Accepted nonsense: shapes are strict and magnitudes bounded. ---

#[test]
fn tables_given_as_arrays_and_unknown_reference_keys_are_rejected() {
    let p = Path::new("arrays.toml");
    let e = load_str("duration = 1.0\nrates = [1000, 2000]\n", p, &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("arrays.toml") && e.contains("`rates`") && e.contains("expected a table"),
        "{e}"
    );
    let text = "duration = 1.0\n[[world.obstacles]]\nshape = [\"sphere\", 1.0]\nposition_m = [1, 0, 0]\n";
    assert!(load_str(text, p, &[]).is_err());
    let text = "duration = 1.0\n[reference]\ninitial = { position_m = [0, 0, 1], yaw_rad = 0, speed = 3 }\n";
    let e = load_str(text, p, &[]).unwrap_err().to_string();
    assert!(
        e.contains("reference.initial") && e.contains("unknown field `speed`"),
        "{e}"
    );
}

#[test]
fn every_built_in_scenario_re_serializes_so_the_shape_check_applies() {
    // The strict-shape check compares the file with the re-serialized scenario; a scenario that
    // cannot be serialized would skip it silently.
    for (name, _, _) in quadsim::scenario::BUILTIN {
        let (sc, _) = load(name, &[]).unwrap();
        assert!(toml::Value::try_from(&sc).is_ok(), "{name}");
    }
}

#[test]
fn wind_of_1e80_is_rejected() {
    let text = "duration = 1.0\nairframe = \"x.urdf\"\n[plant]\nkind = \"rigid\"\n[[wind.layers]]\n\
                kind = \"constant\"\nvelocity_m_s = [1e80, 0, 0]\n";
    let e = load_str(text, Path::new("windy.toml"), &[]).unwrap_err().to_string();
    assert!(e.contains("windy.toml"), "{e}");
    assert!(e.contains("wind.layers[0].velocity_m_s"), "{e}");
    assert!(e.contains("at most 150 m/s"), "{e}");
    rejected(
        "obstacle_gusts",
        &["plant.rigid.air_density_kg_m3=1e6"],
        "air_density_kg_m3",
        "at most 100",
    );
}

// --- Misleading messages. ---

#[test]
fn rotor_zero_directory_and_relative_airframe_messages() {
    let text = std::fs::read_to_string(root().join("assets/scenarios/rotor_failure.toml"))
        .unwrap()
        .replacen("rotor = 1\n", "rotor = 0\n", 1);
    let path = root().join("assets/scenarios/rotor_failure.toml");
    let e = load_str(&text, &path, &[]).unwrap_err().to_string();
    assert!(
        e.contains("rotor_failure.toml") && e.contains("faults.rotor[0].rotor"),
        "{e}"
    );
    assert!(e.contains("numbered from 1"), "{e}");
    assert!(!e.contains("18446744073709551615"), "{e}");

    let dir = temp_dir("dir-scenario");
    let (code, err) = quadsim(&["check", dir.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("is a directory"), "{err}");

    std::fs::write(
        dir.join("rel.toml"),
        "duration = 1.0\nairframe = \"../frames/none.urdf\"\n[plant]\nkind = \"rigid\"\n",
    )
    .unwrap();
    let (code, err) = quadsim(&["check", dir.join("rel.toml").to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("`airframe`") && err.contains("no such file"), "{err}");
    assert!(err.contains("relative to the scenario's folder"), "{err}");
    let (code, err) = quadsim(&["check", "hover", "--set", "airframe=no/such.urdf"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("relative to the working folder"), "{err}");
}

#[test]
fn obstacle_errors_name_the_scenario_not_the_airframe() {
    // A mesh on a line passes the mesh checks, but a dynamic obstacle needs a convex hull.
    let dir = temp_dir("flat-mesh");
    std::fs::write(dir.join("flat.obj"), "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap();
    let text = format!(
        "duration = 1.0\nairframe = \"{}\"\n[plant]\nkind = \"rigid\"\n[[world.obstacles]]\n\
         shape = {{ kind = \"mesh\", path = \"flat.obj\" }}\nposition_m = [3, 0, 0]\ndynamic = true\n",
        root().join("urdf/x_quad.urdf").display()
    );
    let path = dir.join("flat.toml");
    std::fs::write(&path, text).unwrap();
    let (sc, _) = load(path.to_str().unwrap(), &[]).unwrap();
    let e = match quadsim::runner::build_plant(&sc) {
        Err(e) => e,
        Ok(_) => panic!("a flat dynamic mesh builds"),
    };
    assert!(e.is_input_error());
    let msg = e.to_string();
    assert!(matches!(e, SimError::Scenario(_)), "{msg}");
    assert!(
        msg.contains("flat.toml") && msg.contains("world.obstacles[0].shape"),
        "{msg}"
    );
    assert!(!msg.contains("x_quad.urdf"), "{msg}");
}

/// A finished run folder of a short hover (no video).
fn run_folder(name: &str) -> PathBuf {
    let dir = temp_dir(name).join("run");
    let (code, err) = quadsim(&["run", "hover", "--set", "duration=0.05", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(dir.join("scene.json").is_file() && dir.join("log.csv").is_file());
    dir
}

#[test]
fn run_folder_files_have_their_own_errors() {
    let dir = run_folder("runfiles");
    let log = dir.join("log.csv");
    let text = std::fs::read_to_string(&log).unwrap();
    let header = text.lines().next().unwrap().to_string();

    std::fs::write(&log, format!("{header}\n")).unwrap();
    let (code, err) = quadsim(&["render", dir.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    // Without the `render` feature, `render` says that before it reads anything.
    if cfg!(feature = "render") {
        assert!(err.contains("log.csv") && err.contains("no rows"), "{err}");
    } else {
        assert!(err.contains("without the `render` feature"), "{err}");
    }
    assert!(!err.contains("TOML"), "{err}");

    std::fs::write(&log, format!("{header}\n1,2,oops\n")).unwrap();
    let e = quadsim::log::read_csv(&log).unwrap_err();
    assert!(e.is_input_error());
    let msg = e.to_string();
    assert!(
        msg.contains("log.csv") && msg.contains("line 2") && !msg.contains("TOML"),
        "{msg}"
    );

    std::fs::write(dir.join("scene.json"), "{ not json").unwrap();
    let e = quadsim::scene::SceneDescription::read(&dir.join("scene.json")).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("scene.json") && msg.contains("scene description"), "{msg}");
    assert!(!msg.contains("TOML"), "{msg}");
    assert!(e.is_input_error());

    // A run killed mid-line: the rows before the partial line still read.
    let rows: Vec<&str> = text.lines().collect();
    assert!(rows.len() >= 3, "{}", rows.len());
    let partial = format!("{}\n{}\n{}", rows[0], rows[1], &rows[2][..rows[2].len() / 2]);
    std::fs::write(&log, partial).unwrap();
    assert_eq!(quadsim::log::read_csv(&log).unwrap().len(), 1);
    // ... but a malformed line that ends with a newline is an error.
    std::fs::write(
        &log,
        format!("{}\n{}\n{}\n", rows[0], rows[1], &rows[2][..rows[2].len() / 2]),
    )
    .unwrap();
    assert!(quadsim::log::read_csv(&log).is_err());

    let e = quadsim::log::read_csv(&dir).unwrap_err().to_string();
    assert!(e.contains("is a directory"), "{e}");
}

#[cfg(feature = "render")]
#[test]
fn msaa_3_is_an_input_error() {
    let dir = run_folder("msaa");
    let (code, err) = quadsim(&["render", dir.to_str().unwrap(), "--msaa", "3"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("msaa") && err.contains("1 or 4"), "{err}");
    assert!(!dir.join("video.mp4").exists());
    // `run --render` checks the option before it simulates: no log is written.
    let fresh = temp_dir("msaa-run").join("run");
    let (code, err) = quadsim(&[
        "run",
        "hover",
        "--set",
        "duration=0.05",
        "--out",
        fresh.to_str().unwrap(),
        "--render",
        "--msaa",
        "3",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("msaa"), "{err}");
    assert!(
        !fresh.join("log.csv").exists(),
        "simulated before checking the video options"
    );
}

/// A visual mesh the airframe names but that is not there never stops `check`, `gains` or a
/// run: each says so as a warning naming the file and the mesh, and flies; an `arm` of a
/// gym-pybullet-drones file that disagrees with its rotors is a warning with both values.
#[test]
fn airframe_notes_are_warnings_that_stop_nothing() {
    let dir = crate::common::temp_dir("airframe-notes");
    let text = std::fs::read_to_string(root().join("urdf/x_quad.urdf")).unwrap();
    let urdf = dir.join("no_mesh.urdf");
    std::fs::write(
        &urdf,
        text.replace(
            r#"<box size="0.5 0.025 0.012"/>"#,
            r#"<mesh filename="meshes/arm.stl"/>"#,
        ),
    )
    .unwrap();
    let airframe = format!("airframe={}", urdf.display());
    for args in [
        vec!["check", "hover", "--set", &airframe],
        vec!["gains", urdf.to_str().unwrap()],
    ] {
        let (code, err) = quadsim(&args);
        assert_eq!(code, 0, "{args:?}: {err}");
        assert_eq!(
            err.lines().filter(|l| l.contains("meshes/arm.stl")).count(),
            1,
            "{args:?}: once: {err}"
        );
        assert!(
            err.contains("no_mesh.urdf: warning:") && err.contains("drawn as a box"),
            "{args:?}: {err}"
        );
    }
    let cf = std::fs::read_to_string(root().join("urdf/cf2x.urdf")).unwrap();
    let wrong = dir.join("cf_arm.urdf");
    std::fs::write(&wrong, cf.replace(r#"arm="0.0397""#, r#"arm="0.2""#)).unwrap();
    let (code, err) = quadsim(&["gains", wrong.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains(r#"arm="0.2" m disagrees"#) && err.contains("0.0395"),
        "{err}"
    );
}
