//! Tests of the external controller: the Python reference clients fly the test plant, and each
//! protocol violation gives its error. They spawn `python3`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use super::*;
use crate::camera::CameraFrame;
use crate::testing::{CONTROL_DT, RigidBody, Sample, fly, fly_with, hover_at, max_after, x_airframes};
use crate::types::{Measurement, Reference};

/// `assets/controllers/` of the repository.
fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/controllers")
}

fn client(script: &str) -> ExternalConfig {
    ExternalConfig {
        command: vec!["python3".into(), assets().join(script).display().to_string()],
        ..Default::default()
    }
}

/// Settling time of the reference clients' position loop: 10 / wp, wp as in hover.py.
fn settle_time(af: &AirframeInfo) -> f64 {
    let l = &af.limits;
    let tau = af.motor_time_constant_s();
    let wn = |limit: f64, j: f64| {
        let w = (limit / j / 0.5).sqrt().min(1.0 / (10.0 * CONTROL_DT));
        if tau > 0.0 { w.min(1.0 / (4.0 * tau)) } else { w }
    };
    let wp = 0.25 * wn(l.u2_max_nm, af.inertia_kg_m2[0]).min(wn(l.u3_max_nm, af.inertia_kg_m2[1]));
    10.0 / wp
}

/// hover.py (PD) and pid.py fly a step from (0, 0, 1) to (0.5, -0.5, 1.5) on cf2x and x_quad
/// through the protocol, and settle within 2 cm after 10 / wp (a critically damped loop is within
/// 5e-4 of the step by then). pid.py's integral pole at -0.3 wp settles more slowly: its linear
/// step response is within 7e-4 of the step after 25 / wp, so it gets 2.5 times that.
#[test]
fn python_clients_fly_the_test_plant() {
    let target = [0.5, -0.5, 1.5];
    for (name, af) in x_airframes() {
        for (script, factor) in [("hover.py", 1.0), ("pid.py", 2.5)] {
            let mut c = ExternalController::new(&client(script), &af, CONTROL_DT).expect("starts");
            assert_eq!(c.telemetry_names()[..2], ["roll_d[rad]", "pitch_d[rad]"]);
            let t_settle = factor * settle_time(&af);
            let start = RigidBody::at_rest([0.0, 0.0, 1.0], [0.0; 3]);
            let run = fly(&mut c, &af, start, hover_at(target), t_settle + 1.0);
            let err = max_after(&run, t_settle, |s| (s.body.p - nalgebra::Vector3::from(target)).norm());
            let mut telemetry = vec![0.0; c.telemetry_names().len()];
            c.write_telemetry(&mut telemetry);
            eprintln!("{name} {script}: |p - p_d| <= {err:.2e} m after {t_settle:.2} s; telemetry {telemetry:?}");
            assert!(err < 0.02, "{name} {script}: {err} m after {t_settle} s");
            // roll_d, pitch_d: level in hover, within the tilt the remaining error asks for.
            assert!(telemetry[..2].iter().all(|v| v.abs() < 0.05), "{telemetry:?}");
        }
    }
}

/// The body is 10 % heavier than the airframe the client is told: hover.py's PD sags by
/// about 0.1 g / kp, pid.py's integral removes the offset (below 5 mm).
#[test]
fn pid_client_removes_a_mass_error() {
    let af = crate::testing::x_quad();
    let mut plant = af.clone();
    plant.mass_kg *= 1.1;
    let t = 2.0 * settle_time(&af);
    let sag = |script: &str| {
        let mut c = ExternalController::new(&client(script), &af, CONTROL_DT).expect("starts");
        let start = RigidBody::at_rest([0.0, 0.0, 1.0], [0.0; 3]);
        let run: Vec<Sample> = fly_with(&mut c, &af, &plant, start, |_| hover_at([0.0, 0.0, 1.0]), t + 0.5);
        max_after(&run, t, |s| (s.body.p.z - 1.0).abs())
    };
    let wp = 10.0 / settle_time(&af);
    let expected_sag = 0.1 * af.gravity_m_s2 / (wp * wp);
    let (pd, pid) = (sag("hover.py"), sag("pid.py"));
    eprintln!("+10 % mass: hover.py sags {pd:.4} m (PD prediction {expected_sag:.4} m), pid.py {pid:.2e} m");
    assert!((pd - expected_sag).abs() < 0.2 * expected_sag, "{pd} vs {expected_sag}");
    assert!(pid < 0.005, "{pid}");
}

/// After a reset, pid.py answers the same steps with the same commands as a fresh one.
#[test]
fn reset_reaches_the_child() {
    let af = crate::testing::cf2x();
    let commands = |c: &mut ExternalController| -> Vec<Command> {
        let r = hover_at([0.01, 0.0, 1.0]);
        (0..50u64)
            .map(|k| {
                let m = Measurement {
                    position_m: [0.0, 0.0, 1.0 + 0.001 * k as f64],
                    ..Default::default()
                };
                c.update(&input(k, &m, &r, &af)).expect("answer")
            })
            .collect()
    };
    let mut used = ExternalController::new(&client("pid.py"), &af, CONTROL_DT).expect("starts");
    let fresh = commands(&mut used);
    assert_ne!(commands(&mut used), fresh, "the integral carries over");
    used.reset();
    assert_eq!(commands(&mut used), fresh);
}

fn input<'a>(k: u64, m: &'a Measurement, r: &'a Reference, af: &'a AirframeInfo) -> ControlInput<'a> {
    ControlInput {
        time_s: k as f64 * CONTROL_DT,
        step: k,
        dt_s: CONTROL_DT,
        measurement: m,
        reference: r,
        airframe: af,
        applied_wrench: None,
        cameras: &[],
    }
}

/// A fake client: does the handshake (telemetry `t1[1]`), writes `starting fake` to stderr, then
/// runs `body` for each step line `line` (the step index in `k`).
fn fake(body: &str) -> ExternalConfig {
    fake_with("", body)
}

/// [`fake`] with more keys in `ready` (`extra`, a Python dict's items with a leading comma).
fn fake_with(extra: &str, body: &str) -> ExternalConfig {
    let script = format!(
        "import json, sys, time, math\n\
         h = json.loads(sys.stdin.readline())\n\
         sys.stderr.write('starting fake\\n'); sys.stderr.flush()\n\
         print(json.dumps({{'type': 'ready', 'protocol': 'quadsim-controller', 'version': 1, \
         'command': 'wrench', 'telemetry': ['t1[1]']{extra}}}), flush=True)\n\
         for line in sys.stdin:\n\
         \x20   k = int(json.loads(line)[0])\n\
         \x20   u = [h['airframe']['mass_kg'] * 9.81, 0.0, 0.0, 0.0, 0.5]\n\
         {body}\n\
         \x20   print(json.dumps(u), flush=True)\n",
        body = body.lines().map(|l| format!("    {l}")).collect::<Vec<_>>().join("\n")
    );
    ExternalConfig {
        command: vec!["python3".into(), "-c".into(), script],
        timeout_s: 0.5,
        ..Default::default()
    }
}

/// Runs `cfg` for up to 20 steps; returns the first error, the child's pid and the steps done.
fn run_until_error(cfg: &ExternalConfig) -> (String, u32, u64) {
    let af = crate::testing::x_quad();
    let mut c = ExternalController::new(cfg, &af, CONTROL_DT).expect("handshake succeeds");
    let pid = c.child_id();
    let m = Measurement::default();
    let r = hover_at([0.0; 3]);
    for k in 0..20 {
        if let Err(e) = c.update(&input(k, &m, &r, &af)) {
            // Later steps fail the same way.
            let again = c.update(&input(k + 1, &m, &r, &af)).expect_err("stays failed");
            assert_eq!(again.to_string(), e.to_string());
            return (e.to_string(), pid, k);
        }
    }
    panic!("no error in 20 steps");
}

/// Linux: a reaped child has no /proc entry (a zombie keeps one).
fn reaped(pid: u32) -> bool {
    !Path::new(&format!("/proc/{pid}")).exists()
}

#[test]
fn protocol_violations_are_clear_errors() {
    let cases: [(&str, &str, &[&str]); 6] = [
        (
            "if k == 3:\n    print('hello there', flush=True); continue",
            "malformed",
            &["bad answer to step 3", "not a JSON array", "hello there"],
        ),
        (
            "if k == 2:\n    u = u[:3]",
            "short",
            &[
                "bad answer to step 2",
                "answer has 3 values; expected 5",
                "(4 command values and 1 telemetry values)",
            ],
        ),
        (
            "if k == 4:\n    u[2] = float('nan')",
            "nan",
            &["bad answer to step 4", "value 3 (`u3_nm`) is NaN"],
        ),
        (
            "if k == 1:\n    u[4] = 'x'",
            "string",
            &["value 5 (`t1[1]`)", "is not a number"],
        ),
        (
            "if k == 5:\n    sys.stderr.write('Traceback: ValueError: bad gain\\n'); sys.exit(3)",
            "exit",
            &[
                "exited (exit status: 3) before answering step 5",
                "ValueError: bad gain",
                "starting fake",
            ],
        ),
        (
            "if k == 2:\n    u = {'error': 'estimator diverged'}",
            "error object",
            &["the child reported at step 2: estimator diverged"],
        ),
    ];
    for (body, what, needles) in cases {
        let (err, pid, _) = run_until_error(&fake(body));
        eprintln!("{what}: {err}");
        for n in needles {
            assert!(err.contains(n), "{what}: `{n}` not in: {err}");
        }
        assert!(err.contains("tail of its stderr:\nstarting fake"), "{what}: {err}");
        assert!(reaped(pid), "{what}: child {pid} not reaped");
    }
}

/// Two answers to one step: the second is not taken as the answer to the next step (which
/// would shift every later command by one step); the error names both steps.
#[test]
fn an_answer_nobody_asked_for_is_an_error() {
    let body =
        "if k == 3:\n    sys.stdout.write(json.dumps(u) + '\\n' + json.dumps(u) + '\\n'); sys.stdout.flush(); continue";
    let (err, pid, k) = run_until_error(&fake(body));
    assert_eq!(k, 4, "{err}");
    assert!(
        err.contains("a line nobody asked for, after its answer to step 3 and before step 4 was sent"),
        "{err}"
    );
    assert!(reaped(pid));
}

/// With `echo_step`, each answer names its step; an answer to another step is an error naming
/// both, even when it came in time.
#[test]
fn an_answer_to_another_step_is_an_error() {
    let body = "u = [k] + u\nif k == 3:\n    u[0] = 2";
    let (err, _, k) = run_until_error(&fake_with(", 'echo_step': True", body));
    assert_eq!(k, 3, "{err}");
    assert!(
        err.contains("the answer to step 2 arrived while step 3 was waiting"),
        "{err}"
    );
    // Without the index the answer is one value short, and the message says what is missing.
    let (err, _, _) = run_until_error(&fake_with(", 'echo_step': True", "if k == 1:\n    pass"));
    assert!(err.contains("bad answer to step 0"), "{err}");
    assert!(
        err.contains("(the step index, 4 command values and 1 telemetry values)"),
        "{err}"
    );
}

/// A child that does not read: the handshake's write has a deadline too (a large `params`
/// table fills the socket's buffer, and the simulator would wait for ever).
#[test]
fn a_child_that_does_not_read_times_out_on_the_write() {
    let af = crate::testing::x_quad();
    let mut params = serde_json::Map::new();
    params.insert("blob".into(), serde_json::Value::String("x".repeat(8 << 20)));
    let cfg = ExternalConfig {
        command: vec!["python3".into(), "-c".into(), "import time; time.sleep(60)".into()],
        startup_timeout_s: 1.0,
        params,
        ..Default::default()
    };
    let start = Instant::now();
    let err = ExternalController::new(&cfg, &af, CONTROL_DT).unwrap_err().to_string();
    eprintln!("after {:?}: {err}", start.elapsed());
    assert!(err.contains("did not read it within startup_timeout_s = 1 s"), "{err}");
}

/// What the child starts is ended with it: the child runs in a process group of its own, and
/// the whole group is killed at the end (a grandchild holding stdout open no longer outlives
/// the run).
#[test]
fn the_childs_own_children_end_with_it() {
    let af = crate::testing::x_quad();
    let cfg = fake("if k == 0:\n    import subprocess\n    g = subprocess.Popen(['sleep', '60'])\nu[4] = float(g.pid)");
    let mut c = ExternalController::new(&cfg, &af, CONTROL_DT).expect("starts");
    let (m, r) = (Measurement::default(), hover_at([0.0; 3]));
    c.update(&input(0, &m, &r, &af)).expect("answers");
    let mut t = [0.0];
    c.write_telemetry(&mut t);
    let grandchild = t[0] as u32;
    assert!(grandchild > 0 && !gone(grandchild), "the grandchild {grandchild} runs");
    drop(c);
    let deadline = Instant::now() + Duration::from_secs(5);
    while !gone(grandchild) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(gone(grandchild), "the grandchild {grandchild} outlived the controller");
}

/// Linux: the process has ended (no /proc entry, or a zombie waiting for its new parent).
fn gone(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Err(_) => true,
        Ok(stat) => stat
            .rsplit_once(')')
            .is_some_and(|(_, rest)| rest.trim_start().starts_with('Z')),
    }
}

/// No answer within `timeout_s`: the error says so after the timeout (not before, and not a
/// multiple of it later), and the child is killed and reaped.
#[test]
fn a_silent_child_times_out() {
    let cfg = fake("if k == 2:\n    time.sleep(30)");
    let af = crate::testing::x_quad();
    let mut c = ExternalController::new(&cfg, &af, CONTROL_DT).expect("handshake succeeds");
    let pid = c.child_id();
    let (m, r) = (Measurement::default(), hover_at([0.0; 3]));
    for k in 0..2 {
        c.update(&input(k, &m, &r, &af)).expect("answers steps 0 and 1");
    }
    let start = Instant::now();
    let err = c.update(&input(2, &m, &r, &af)).expect_err("times out").to_string();
    let elapsed = start.elapsed();
    eprintln!("timeout after {elapsed:?}: {err}");
    assert!(err.contains("no answer to step 2"), "{err}");
    // timeout_s = 0.5 s, then the kill (no grace for a timed-out child) and the reaping: well
    // under 1.5 s on a loaded machine, where a deadline of twice the setting would not be.
    assert!(
        elapsed >= Duration::from_millis(500) && elapsed < Duration::from_millis(1500),
        "{elapsed:?} for timeout_s = 0.5 s"
    );
    assert!(reaped(pid), "child {pid} not reaped");
}

#[test]
fn handshake_failures_are_clear_errors() {
    let af = crate::testing::x_quad();
    let py = |script: &str| ExternalConfig {
        command: vec!["python3".into(), "-c".into(), script.into()],
        startup_timeout_s: 5.0,
        ..Default::default()
    };
    let cases = [
        (
            py(
                "import sys, json\nsys.stdin.readline()\nprint(json.dumps({'type': 'ready', 'protocol': 'quadsim-controller', 'version': 7, 'command': 'wrench'}), flush=True)",
            ),
            "version 7",
        ),
        (
            py("import sys\nsys.stdin.readline()\nprint('ok', flush=True)"),
            "not a valid `ready` object",
        ),
        (
            py("import sys\nsys.stderr.write('ImportError: no module named numpy\\n')\nsys.exit(1)"),
            "exited (exit status: 1) before answering the handshake",
        ),
        (
            ExternalConfig {
                command: vec!["/nonexistent/quadsim-controller".into()],
                ..Default::default()
            },
            "cannot start `/nonexistent/quadsim-controller`",
        ),
        (ExternalConfig::default(), "external.command"),
        (
            ExternalConfig {
                timeout_s: 0.0,
                ..client("hover.py")
            },
            "external.timeout_s",
        ),
    ];
    for (cfg, needle) in cases {
        let err = ExternalController::new(&cfg, &af, CONTROL_DT)
            .expect_err("must fail")
            .to_string();
        eprintln!("{err}");
        assert!(err.contains(needle), "`{needle}` not in: {err}");
    }
    let err = ExternalController::new(
        &py("import sys\nsys.stderr.write('ImportError: no module named numpy\\n')\nsys.exit(1)"),
        &af,
        CONTROL_DT,
    )
    .expect_err("fails")
    .to_string();
    assert!(err.contains("ImportError: no module named numpy"), "{err}");
}

/// Dropping a running controller ends and reaps its child.
#[test]
fn drop_reaps_the_child() {
    let af = crate::testing::x_quad();
    let c = ExternalController::new(&client("hover.py"), &af, CONTROL_DT).expect("starts");
    let pid = c.child_id();
    assert!(!reaped(pid));
    drop(c);
    assert!(reaped(pid), "child {pid} not reaped");
    // A child that ignores the end of its stdin is killed after the grace period.
    let stubborn = ExternalConfig {
        command: vec![
            "python3".into(),
            "-c".into(),
            "import sys, json, time\nsys.stdin.readline()\nprint(json.dumps({'type': 'ready', 'protocol': \
             'quadsim-controller', 'version': 1, 'command': 'wrench'}), flush=True)\ntime.sleep(60)"
                .into(),
        ],
        ..Default::default()
    };
    let c = ExternalController::new(&stubborn, &af, CONTROL_DT).expect("starts");
    let pid = c.child_id();
    let start = Instant::now();
    drop(c);
    assert!(reaped(pid), "child {pid} not reaped");
    assert!(start.elapsed() < Duration::from_secs(3), "{:?}", start.elapsed());
}

/// The example exchange of `docs/controller-protocol.md` is real: its `hello` line is what the
/// simulator sends for the paper airframe at 400 Hz, its step lines are what it sends for the
/// state they describe, and `hover.py` answers them with the lines shown.
#[test]
fn the_documented_exchange_is_real() {
    let doc_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/controller-protocol.md");
    let doc = std::fs::read_to_string(&doc_path).expect("docs/controller-protocol.md");
    let block = doc
        .split("<!-- exchange:begin -->")
        .nth(1)
        .and_then(|rest| rest.split("<!-- exchange:end -->").next())
        .expect("exchange markers");
    let sent: Vec<&str> = block.lines().filter_map(|l| l.strip_prefix("> ")).collect();
    let answered: Vec<&str> = block.lines().filter_map(|l| l.strip_prefix("< ")).collect();

    let af = AirframeInfo::paper();
    let hello = String::from_utf8(protocol::hello(&af, 0.0025, &Map::new())).expect("utf-8");
    let m0 = Measurement {
        position_m: [0.0, 0.0, 1.0],
        accel_m_s2: [0.0, 0.0, 9.81],
        ..Default::default()
    };
    let m1 = Measurement {
        position_m: [0.0, 0.0, 0.999],
        velocity_m_s: [0.0, 0.0, -0.02],
        accel_m_s2: [0.0, 0.0, 9.79],
        ..Default::default()
    };
    let r = Reference {
        position_m: [0.1, 0.0, 1.0],
        yaw_rad: 0.0,
        ..Default::default()
    };
    let mut step0 = Vec::new();
    protocol::write_step(&mut step0, &input(0, &m0, &r, &af), 1);
    let mut step1 = Vec::new();
    let mut in1 = input(1, &m1, &r, &af);
    in1.applied_wrench = Some([7.2594, 0.0, 0.0, 0.0]);
    protocol::write_step(&mut step1, &in1, 1);
    let expected_sent = [
        hello,
        String::from_utf8(step0).expect("utf-8"),
        String::from_utf8(step1).expect("utf-8"),
    ];
    let expected_sent: Vec<&str> = expected_sent.iter().map(|s| s.trim_end()).collect();
    assert_eq!(sent, expected_sent, "the simulator's lines in the document are stale");

    let mut child = std::process::Command::new("python3")
        .arg(assets().join("hover.py"))
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("python3");
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().expect("stdin");
        for l in &sent {
            writeln!(stdin, "{l}").expect("write");
        }
    }
    let out = child.wait_with_output().expect("hover.py runs");
    let got = String::from_utf8(out.stdout).expect("utf-8");
    let got: Vec<&str> = got.lines().collect();
    assert_eq!(answered, got, "hover.py's lines in the document are stale");
}

/// The README's minimal Python client holds altitude: a PD with kp = kd = 4 (a double pole at
/// -2 rad/s) closes a 0.1 m gap to within 1 mm after 5 s on x_quad (motor lag 0.03 s), and
/// leaves x and y alone.
#[test]
fn readme_python_client_holds_altitude() {
    let af = crate::testing::x_quad();
    let mut c = ExternalController::new(&client("minimal.py"), &af, CONTROL_DT).expect("starts");
    let start = RigidBody::at_rest([0.0, 0.0, 0.9], [0.0; 3]);
    let run = fly(&mut c, &af, start, hover_at([0.0, 0.0, 1.0]), 6.0);
    let err = max_after(&run, 5.0, |s| (s.body.p.z - 1.0).abs());
    let drift = max_after(&run, 0.0, |s| s.body.p.x.hypot(s.body.p.y));
    assert!(err < 1e-3, "{err}");
    assert!(drift < 1e-9, "{drift}");
}

/// A synthetic frame of camera `name`, `index` (0: not taken, empty images), `w` x `h`, with the
/// outputs `rgb`, `depth`, `seg`; the pixels depend on the index, the depth has a +inf.
fn camera_frame(name: &str, index: u64, (w, h): (u32, u32), (rgb, depth, seg): (bool, bool, bool)) -> CameraFrame {
    let n = (w * h) as usize;
    let taken = index > 0;
    CameraFrame {
        name: name.into(),
        index,
        time_s: if taken { 0.1 * (index - 1) as f64 } else { 0.0 },
        width: w,
        height: h,
        intrinsics_px: [55.4, 55.4, 0.5 * (w as f64 - 1.0), 0.5 * (h as f64 - 1.0)],
        mount: ([0.1, 0.0, -0.02], [0.9659258262890683, 0.0, 0.25881904510252074, 0.0]),
        rgb: if taken && rgb {
            (0..3 * n).map(|i| (i as u64 * 7 + index) as u8).collect()
        } else {
            Vec::new()
        },
        depth_m: if taken && depth {
            (0..n)
                .map(|i| {
                    if i == 1 {
                        f32::INFINITY
                    } else {
                        0.25 + i as f32 * 0.1 + index as f32
                    }
                })
                .collect()
        } else {
            Vec::new()
        },
        segmentation: if taken && seg {
            (0..n).map(|i| (i as u16).wrapping_mul(4099) ^ index as u16).collect()
        } else {
            Vec::new()
        },
    }
}

/// A client that writes every line it gets to the file `params.record` (flushed before it
/// answers), asks for the cameras when `cameras` is true, and answers a hover wrench with the
/// telemetry `frames[1]`: the frame lines seen so far.
fn recorder(record: &Path, cameras: bool) -> ExternalConfig {
    let script = format!(
        "import json, sys\n\
         h = json.loads(sys.stdin.buffer.readline())\n\
         out = open(h['params']['record'], 'wb')\n\
         print(json.dumps({{'type': 'ready', 'protocol': 'quadsim-controller', 'version': 1, \
         'command': 'wrench', 'telemetry': ['frames[1]']{}}}), flush=True)\n\
         n = 0\n\
         for line in sys.stdin.buffer:\n\
         \x20   out.write(line); out.flush()\n\
         \x20   if line.startswith(b'{{'):\n\
         \x20       n += json.loads(line)['type'] == 'frame'\n\
         \x20       continue\n\
         \x20   print(json.dumps([h['airframe']['mass_kg'] * 9.81, 0.0, 0.0, 0.0, n]), flush=True)\n",
        if cameras { ", 'cameras': True" } else { "" }
    );
    let mut params = Map::new();
    params.insert("record".into(), Value::String(record.display().to_string()));
    ExternalConfig {
        command: vec!["python3".into(), "-c".into(), script],
        params,
        ..Default::default()
    }
}

fn temp_file(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadsim-external-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

/// The cameras of steps 0 to 5: "front" (colour, depth and segmentation, 5 x 3) takes its first
/// frame at step 1 and its second at step 3; "down" (depth only, 4 x 2) its first at step 3.
fn camera_steps() -> Vec<Vec<CameraFrame>> {
    let front = |i| camera_frame("front", i, (5, 3), (true, true, true));
    let down = |i| camera_frame("down", i, (4, 2), (false, true, false));
    [(0, 0), (1, 0), (1, 0), (2, 1), (2, 1), (2, 1)]
        .into_iter()
        .map(|(f, d)| vec![front(f), down(d)])
        .collect()
}

/// Flies `cfg` through [`camera_steps`] (a reset after step 4, if `reset`); returns the lines the
/// child got after the handshake, the step lines the simulator wrote, and the child's frame
/// count after each step.
fn fly_cameras(cfg: &ExternalConfig, record: &Path, reset: bool) -> (Vec<Vec<u8>>, Vec<Vec<u8>>, Vec<f64>) {
    let af = crate::testing::x_quad();
    let mut c = ExternalController::new(cfg, &af, CONTROL_DT).expect("starts");
    let m = Measurement {
        position_m: [0.0, 0.0, 1.0],
        ..Default::default()
    };
    let r = hover_at([0.0, 0.0, 1.0]);
    let (mut steps, mut counts) = (Vec::new(), Vec::new());
    for (k, cams) in camera_steps().iter().enumerate() {
        if reset && k == 5 {
            c.reset();
        }
        let mut inp = input(k as u64, &m, &r, &af);
        inp.cameras = cams;
        c.update(&inp).expect("answers");
        let mut line = Vec::new();
        protocol::write_step(&mut line, &inp, 1);
        steps.push(line);
        let mut t = [0.0];
        c.write_telemetry(&mut t);
        counts.push(t[0]);
    }
    drop(c);
    let got = std::fs::read(record).expect("the child's record");
    let lines = got.split_inclusive(|&b| b == b'\n').map(<[u8]>::to_vec).collect();
    (lines, steps, counts)
}

/// Checks a `frame` line against `f`: every field, and the images decoded from base64 equal to
/// the frame's buffers bit for bit (+inf included); keys of empty images left out.
fn check_frame_line(line: &[u8], f: &CameraFrame) {
    let v: Value = serde_json::from_slice(line).expect("a frame line is JSON");
    assert_eq!(*line.last().expect("line"), b'\n');
    assert_eq!(v["type"], "frame");
    assert_eq!(v["camera"], f.name.as_str());
    assert_eq!(v["index"], f.index);
    assert_eq!(v["time_s"], f.time_s);
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64()),
        (Some(f.width as u64), Some(f.height as u64))
    );
    assert_eq!(v["intrinsics_px"], serde_json::json!(f.intrinsics_px));
    assert_eq!(v["mount_xyz_m"], serde_json::json!(f.mount.0));
    assert_eq!(v["mount_wxyz"], serde_json::json!(f.mount.1));
    let decoded = |key: &str| -> Option<Vec<u8>> {
        v.get(key).map(|s| {
            data_encoding::BASE64
                .decode(s.as_str().expect("base64 is a string").as_bytes())
                .expect("standard base64")
        })
    };
    assert_eq!(decoded("rgb"), (!f.rgb.is_empty()).then(|| f.rgb.clone()));
    let depth = decoded("depth_m").map(|b| {
        b.chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes")).to_bits())
            .collect::<Vec<_>>()
    });
    let expected: Vec<u32> = f.depth_m.iter().map(|d| d.to_bits()).collect();
    assert_eq!(depth, (!expected.is_empty()).then_some(expected));
    let seg = decoded("segmentation").map(|b| {
        b.chunks_exact(2)
            .map(|c| u16::from_le_bytes(c.try_into().expect("2 bytes")))
            .collect::<Vec<_>>()
    });
    assert_eq!(seg, (!f.segmentation.is_empty()).then(|| f.segmentation.clone()));
    let keys = v.as_object().expect("object").len();
    let images = [!f.rgb.is_empty(), !f.depth_m.is_empty(), !f.segmentation.is_empty()];
    assert_eq!(keys, 9 + images.iter().filter(|&&b| b).count(), "{v}");
}

/// A child that asks for the cameras gets a `frame` line for each new frame (index changed,
/// taken), before that step's line and in the cameras' order, with the images' exact bytes; the
/// step lines are unchanged, and after a reset the latest frames come again.
#[test]
fn a_child_that_asks_for_the_cameras_gets_each_new_frame_once() {
    let record = temp_file("cameras-on.jsonl");
    let (lines, steps, counts) = fly_cameras(&recorder(&record, true), &record, true);
    let cams = camera_steps();
    let expected: Vec<(usize, Option<&CameraFrame>)> = vec![
        (0, None),
        (1, Some(&cams[1][0])),
        (1, None),
        (2, None),
        (3, Some(&cams[3][0])),
        (3, Some(&cams[3][1])),
        (3, None),
        (4, None),
        // The reset, then both cameras' latest frames again.
        (5, Some(&cams[5][0])),
        (5, Some(&cams[5][1])),
        (5, None),
    ];
    let mut lines = lines.iter();
    for (k, frame) in expected {
        if k == 5 && frame.is_some_and(|f| f.name == "front") {
            assert_eq!(lines.next().expect("the reset"), protocol::RESET);
        }
        let line = lines.next().expect("a line");
        match frame {
            Some(f) => check_frame_line(line, f),
            None => assert_eq!(line, &steps[k], "step {k}"),
        }
    }
    assert!(lines.next().is_none());
    assert_eq!(counts, [0.0, 1.0, 1.0, 3.0, 3.0, 5.0]);
}

/// A child that does not ask for them gets exactly the step lines, as before the cameras.
#[test]
fn a_child_that_does_not_ask_for_the_cameras_gets_the_step_lines_only() {
    let record = temp_file("cameras-off.jsonl");
    let (lines, steps, counts) = fly_cameras(&recorder(&record, false), &record, false);
    assert_eq!(lines, steps);
    assert_eq!(counts, [0.0; 6]);
}

/// A 1024 x 1024 frame with colour, depth and segmentation (12.6 MB of base64, far more
/// than the socket holds) reaches the child whole within the default timeout: the child reads
/// while the simulator writes, and answers only the step line.
#[test]
fn a_large_frame_reaches_the_child() {
    let script = "import json, sys, base64\n\
         h = json.loads(sys.stdin.buffer.readline())\n\
         print(json.dumps({'type': 'ready', 'protocol': 'quadsim-controller', 'version': 1, \
         'command': 'wrench', 'telemetry': ['bytes[1]', 'depth[m]'], 'cameras': True}), flush=True)\n\
         got, d = 0, 0.0\n\
         for line in sys.stdin.buffer:\n\
         \x20   if line.startswith(b'{'):\n\
         \x20       f = json.loads(line)\n\
         \x20       raw = [base64.b64decode(f[k]) for k in ('rgb', 'depth_m', 'segmentation')]\n\
         \x20       got = sum(len(r) for r in raw)\n\
         \x20       import struct; d = struct.unpack_from('<f', raw[1], 4 * 5)[0]\n\
         \x20       continue\n\
         \x20   print(json.dumps([h['airframe']['mass_kg'] * 9.81, 0.0, 0.0, 0.0, got, d]), flush=True)\n";
    let cfg = ExternalConfig {
        command: vec!["python3".into(), "-c".into(), script.into()],
        ..Default::default()
    };
    let af = crate::testing::x_quad();
    let mut c = ExternalController::new(&cfg, &af, CONTROL_DT).expect("starts");
    let (m, r) = (Measurement::default(), hover_at([0.0; 3]));
    let big = [camera_frame("big", 1, (1024, 1024), (true, true, true))];
    let mut line = Vec::new();
    protocol::write_frame(&mut line, &big[0]);
    assert!(line.len() > 12_000_000, "{} bytes", line.len());
    let mut inp = input(0, &m, &r, &af);
    inp.cameras = &big;
    let start = Instant::now();
    c.update(&inp).expect("answers");
    eprintln!("a {} byte frame line and its step in {:?}", line.len(), start.elapsed());
    let mut t = [0.0; 2];
    c.write_telemetry(&mut t);
    assert_eq!(t, [(1024 * 1024 * 9) as f64, big[0].depth_m[5] as f64]);
}

/// The frame line of `docs/controller-protocol.md` ("Camera frames (opt-in)") is what the
/// simulator writes for the frame it describes, and its base64 holds the images it describes.
#[test]
fn the_documented_frame_is_real() {
    let doc_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/controller-protocol.md");
    let doc = std::fs::read_to_string(&doc_path).expect("docs/controller-protocol.md");
    let block = doc
        .split("<!-- frame:begin -->")
        .nth(1)
        .and_then(|rest| rest.split("<!-- frame:end -->").next())
        .expect("frame markers");
    let documented = block
        .lines()
        .find_map(|l| l.strip_prefix("> {"))
        .map(|l| format!("{{{l}\n"))
        .expect("a frame line");
    let fx = 1.0 / 30f64.to_radians().tan();
    let frame = CameraFrame {
        name: "front".into(),
        index: 3,
        time_s: 0.2,
        width: 2,
        height: 2,
        intrinsics_px: [fx, fx, 0.5, 0.5],
        mount: ([0.1, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]),
        // Sky and wall; wall and ground.
        rgb: vec![135, 206, 235, 128, 128, 128, 128, 128, 128, 90, 160, 60],
        depth_m: vec![f32::INFINITY, 2.8, 2.8, 1.5],
        segmentation: vec![0, 2, 2, 1],
    };
    let mut line = Vec::new();
    protocol::write_frame(&mut line, &frame);
    assert_eq!(String::from_utf8(line).expect("utf-8"), documented);
    check_frame_line(documented.as_bytes(), &frame);
    // +inf is the bytes 00 00 80 7f.
    assert_eq!(f32::INFINITY.to_le_bytes(), [0x00, 0x00, 0x80, 0x7f]);
}

/// A child that asks for the cameras and then stops reading: the big write fails after
/// `timeout_s` (not a multiple of it later: the deadline is for the whole write), naming the
/// frames, and the child is reaped.
#[test]
fn a_child_that_stops_reading_frames_times_out_on_the_write() {
    let script = "import json, sys, time\n\
         sys.stdin.readline()\n\
         print(json.dumps({'type': 'ready', 'protocol': 'quadsim-controller', 'version': 1, \
         'command': 'wrench', 'cameras': True}), flush=True)\n\
         time.sleep(60)\n";
    let cfg = ExternalConfig {
        command: vec!["python3".into(), "-c".into(), script.into()],
        timeout_s: 0.5,
        ..Default::default()
    };
    let af = crate::testing::x_quad();
    let mut c = ExternalController::new(&cfg, &af, CONTROL_DT).expect("starts");
    let pid = c.child_id();
    let (m, r) = (Measurement::default(), hover_at([0.0; 3]));
    let big = [camera_frame("big", 1, (512, 512), (true, true, true))];
    let mut inp = input(0, &m, &r, &af);
    inp.cameras = &big;
    let start = Instant::now();
    let err = c.update(&inp).expect_err("cannot send").to_string();
    let elapsed = start.elapsed();
    eprintln!("after {elapsed:?}: {err}");
    assert!(
        err.contains("cannot send step 0 (after 1 camera frame, ")
            && err.contains("bytes in all): the child has not read its input for timeout_s = 0.5 s"),
        "{err}"
    );
    assert!(
        elapsed >= Duration::from_millis(500) && elapsed < Duration::from_millis(900),
        "{elapsed:?} for timeout_s = 0.5 s"
    );
    assert!(reaped(pid), "child {pid} not reaped");
}
