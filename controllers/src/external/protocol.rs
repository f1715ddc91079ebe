//! Messages of the external-controller protocol, versions 1 and [`VERSION`] (see
//! `docs/controller-protocol.md`): JSON lines, the handshake as objects, the per-step traffic as
//! flat arrays of numbers. Version 2 appends the attitude quaternion and the setpoint's
//! derivatives to version 1's step line ([`STEP_FIELDS`]); the child chooses its version in
//! `ready`. A child that asks for them in `ready` (`"cameras": true`) also gets a `frame` object
//! line for each new camera frame before the step line ([`write_frame`]).

use std::io::Write;

use data_encoding::BASE64;
use serde::Deserialize;
use serde_json::{Map, Value, json};

use crate::camera::CameraFrame;
use crate::frames;
use crate::types::{AirframeInfo, ControlInput};

/// Protocol name, in both handshake messages.
pub const PROTOCOL: &str = "quadsim-controller";
/// The newest protocol version this simulator speaks.
pub const VERSION: u64 = 2;
/// Every version this simulator speaks (the hello's `versions`); the hello's `version` stays 1
/// so that version-1 clients, which check it, keep working.
pub const VERSIONS: [u64; 2] = [1, VERSION];

/// Names of the numbers of a version-2 step message, in order: version 1's
/// ([`step_fields_v1`]), then the attitude quaternion and the setpoint's derivatives.
pub const STEP_FIELDS: [&str; 41] = [
    "step",
    "time_s",
    "dt_s",
    "x_m",
    "y_m",
    "z_m",
    "vx_m_s",
    "vy_m_s",
    "vz_m_s",
    "roll_rad",
    "pitch_rad",
    "yaw_rad",
    "p_rad_s",
    "q_rad_s",
    "r_rad_s",
    "ax_m_s2",
    "ay_m_s2",
    "az_m_s2",
    "x_ref_m",
    "y_ref_m",
    "z_ref_m",
    "yaw_ref_rad",
    "applied_valid",
    "u1_applied_n",
    "u2_applied_nm",
    "u3_applied_nm",
    "u4_applied_nm",
    "qw",
    "qx",
    "qy",
    "qz",
    "vx_ref_m_s",
    "vy_ref_m_s",
    "vz_ref_m_s",
    "ax_ref_m_s2",
    "ay_ref_m_s2",
    "az_ref_m_s2",
    "jx_ref_m_s3",
    "jy_ref_m_s3",
    "jz_ref_m_s3",
    "yaw_rate_ref_rad_s",
];

/// Number of the numbers of a version-1 step message.
pub const STEP_FIELDS_V1_LEN: usize = 27;

/// Names of the numbers of a version-1 step message, in order.
pub fn step_fields_v1() -> &'static [&'static str] {
    &STEP_FIELDS[..STEP_FIELDS_V1_LEN]
}

/// The kind of command the child answers with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum CommandKind {
    /// Four numbers: U1 (N), U2, U3, U4 (N m).
    Wrench,
    /// One speed per rotor, rad/s.
    RotorSpeeds,
}

/// The child's answer to the handshake.
#[derive(Debug, Clone, PartialEq)]
pub struct Ready {
    /// `"wrench"` or `"rotor_speeds"`.
    pub command: CommandKind,
    /// Telemetry names (with units in brackets), in the order of the step answers.
    pub telemetry: Vec<String>,
    /// The protocol version the child speaks, 1 or 2 (the step line it reads).
    pub version: u64,
    /// The child's name for itself: its label in plots, tables, overlays and file names.
    pub name: String,
    /// Each answer starts with the index of the step it answers (`echo_step: true`), so that
    /// an answer to another step is an error naming both.
    pub echo_step: bool,
    /// The child asks for the onboard cameras' frames (`cameras: true`): a `frame` line for
    /// each new frame before the step line ([`write_frame`]).
    pub cameras: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ReadyWire {
    #[serde(rename = "type")]
    kind: String,
    protocol: String,
    version: u64,
    command: String,
    #[serde(default)]
    telemetry: Vec<String>,
    #[serde(default)]
    name: String,
    #[serde(default)]
    echo_step: bool,
    #[serde(default)]
    cameras: bool,
}

/// The handshake line (with its newline) for `af` at `control_dt_s`, with the user's `params`.
pub fn hello(af: &AirframeInfo, control_dt_s: f64, params: &Map<String, Value>) -> Vec<u8> {
    let rotors: Vec<Value> = af
        .rotors
        .iter()
        .map(|r| {
            json!({
                "position_m": r.position_m,
                "axis": r.axis,
                "spin_sign": r.spin_sign,
                "thrust_coeff_n_s2": r.thrust_coeff_n_s2,
                "torque_coeff_nm_s2": r.torque_coeff_nm_s2,
                "min_speed_rad_s": r.min_speed_rad_s,
                "max_speed_rad_s": r.max_speed_rad_s,
                "time_constant_s": r.time_constant_s,
                "inertia_kg_m2": r.inertia_kg_m2,
                "allocation_column": r.allocation_column(),
            })
        })
        .collect();
    let l = &af.limits;
    let msg = json!({
        "type": "hello",
        "protocol": PROTOCOL,
        "version": 1,
        "versions": VERSIONS,
        "control_dt_s": control_dt_s,
        "control_rate_hz": 1.0 / control_dt_s,
        "airframe": {
            "mass_kg": af.mass_kg,
            "inertia_kg_m2": af.inertia_kg_m2,
            "arm_length_m": af.arm_length_m,
            "thrust_coeff_n_s2": af.thrust_coeff_n_s2,
            "drag_coeff_nm_s2": af.drag_coeff_nm_s2,
            "rotor_inertia_kg_m2": af.rotor_inertia_kg_m2,
            "gravity_m_s2": af.gravity_m_s2,
            "limits": {
                "u1_min_n": l.u1_min_n,
                "u1_max_n": l.u1_max_n,
                "u2_max_nm": l.u2_max_nm,
                "u3_max_nm": l.u3_max_nm,
                "u4_max_nm": l.u4_max_nm,
            },
            "rotors": rotors,
        },
        "step_fields": step_fields_v1(),
        "step_fields_v2": &STEP_FIELDS[..],
        "params": params,
    });
    let mut line = serde_json::to_vec(&msg).expect("a JSON value serialises");
    line.push(b'\n');
    line
}

/// The reset line.
pub const RESET: &[u8] = b"{\"type\":\"reset\"}\n";

/// Parses the child's handshake answer.
pub fn parse_ready(line: &[u8]) -> Result<Ready, String> {
    let wire: ReadyWire =
        serde_json::from_slice(line).map_err(|e| format!("handshake answer is not a valid `ready` object: {e}"))?;
    if wire.kind != "ready" {
        return Err(format!("handshake answer has type `{}`, expected `ready`", wire.kind));
    }
    if wire.protocol != PROTOCOL || !VERSIONS.contains(&wire.version) {
        return Err(format!(
            "child speaks {} version {}; this simulator speaks {PROTOCOL} versions 1 and {VERSION}",
            wire.protocol, wire.version
        ));
    }
    let command = match wire.command.as_str() {
        "wrench" => CommandKind::Wrench,
        "rotor_speeds" => CommandKind::RotorSpeeds,
        other => {
            return Err(format!(
                "handshake `command` is `{other}`; expected `wrench` or `rotor_speeds`"
            ));
        }
    };
    Ok(Ready {
        command,
        telemetry: wire.telemetry,
        version: wire.version,
        name: wire.name,
        echo_step: wire.echo_step,
        cameras: wire.cameras,
    })
}

fn push_f64(out: &mut Vec<u8>, buf: &mut ryu::Buffer, v: f64) {
    if v.is_finite() {
        out.extend_from_slice(buf.format_finite(v).as_bytes());
    } else if v.is_nan() {
        out.extend_from_slice(b"NaN");
    } else if v > 0.0 {
        out.extend_from_slice(b"Infinity");
    } else {
        out.extend_from_slice(b"-Infinity");
    }
}

/// Writes the step line (with its newline) of `input` into `out` (cleared first), in protocol
/// `version` (1 or 2: version 2 appends the quaternion and the setpoint's derivatives).
pub fn write_step(out: &mut Vec<u8>, input: &ControlInput<'_>, version: u64) {
    out.clear();
    out.push(b'[');
    // Step indices are exact in an f64 far beyond any run; written as integers.
    write!(out, "{}", input.step).expect("writing to a Vec");
    let mut buf = ryu::Buffer::new();
    let m = input.measurement;
    let r = input.reference;
    let (valid, applied) = match input.applied_wrench {
        Some(u) => (1.0, u),
        None => (0.0, [0.0; 4]),
    };
    let scalars = [input.time_s, input.dt_s];
    let groups: [&[f64]; 9] = [
        &scalars,
        &m.position_m,
        &m.velocity_m_s,
        &m.euler_rad,
        &m.gyro_rad_s,
        &m.accel_m_s2,
        &r.position_m,
        &[r.yaw_rad, valid],
        &applied,
    ];
    let mut push_all = |groups: &[&[f64]]| {
        for g in groups {
            for &v in *g {
                out.push(b',');
                push_f64(out, &mut buf, v);
            }
        }
    };
    push_all(&groups);
    if version >= 2 {
        // The measured attitude as a quaternion (w, x, y, z), body to world, as the log.
        let q = frames::quat_to_wxyz(&frames::quat_from_euler_zyx(m.euler_rad));
        push_all(&[
            &q,
            &r.velocity_m_s,
            &r.acceleration_m_s2,
            &r.jerk_m_s3,
            &[r.yaw_rate_rad_s],
        ]);
    }
    out.extend_from_slice(b"]\n");
}

/// Appends the `frame` line (with its newline) of `frame` to `out`: a JSON object with the
/// camera's name, the frame's index and time, its size, intrinsics and mount, and its images in
/// standard base64 with padding (RFC 4648): `rgb` the bytes, `depth_m` little-endian f32 (+inf
/// where nothing is hit), `segmentation` little-endian u16; a key is left out when its image is
/// empty (the camera's `outputs` leave it out). Writes straight into `out` (no other buffer
/// grows with the image).
pub fn write_frame(out: &mut Vec<u8>, frame: &CameraFrame) {
    let mut buf = ryu::Buffer::new();
    out.extend_from_slice(b"{\"type\":\"frame\",\"camera\":");
    serde_json::to_writer(&mut *out, &frame.name).expect("a string serialises");
    write!(out, ",\"index\":{},\"time_s\":", frame.index).expect("writing to a Vec");
    push_f64(out, &mut buf, frame.time_s);
    write!(out, ",\"width\":{},\"height\":{}", frame.width, frame.height).expect("writing to a Vec");
    let (xyz, wxyz) = &frame.mount;
    for (key, values) in [
        ("intrinsics_px", &frame.intrinsics_px[..]),
        ("mount_xyz_m", &xyz[..]),
        ("mount_wxyz", &wxyz[..]),
    ] {
        write!(out, ",\"{key}\":[").expect("writing to a Vec");
        for (i, &v) in values.iter().enumerate() {
            if i > 0 {
                out.push(b',');
            }
            push_f64(out, &mut buf, v);
        }
        out.push(b']');
    }
    if !frame.rgb.is_empty() {
        out.extend_from_slice(b",\"rgb\":\"");
        let start = out.len();
        out.resize(start + BASE64.encode_len(frame.rgb.len()), 0);
        BASE64.encode_mut(&frame.rgb, &mut out[start..]);
        out.push(b'"');
    }
    if !frame.depth_m.is_empty() {
        out.extend_from_slice(b",\"depth_m\":\"");
        push_base64_le(out, &frame.depth_m, |v| v.to_le_bytes());
        out.push(b'"');
    }
    if !frame.segmentation.is_empty() {
        out.extend_from_slice(b",\"segmentation\":\"");
        push_base64_le(out, &frame.segmentation, |v| v.to_le_bytes());
        out.push(b'"');
    }
    out.extend_from_slice(b"}\n");
}

/// Appends the base64 of `values` as little-endian bytes (`le`, N bytes each) to `out`, through
/// a small stack buffer: 3072 bytes a chunk, a multiple of 3 (so only the last chunk can end in
/// padding) and of N = 2 and 4.
fn push_base64_le<T: Copy, const N: usize>(out: &mut Vec<u8>, values: &[T], le: impl Fn(T) -> [u8; N]) {
    const CHUNK: usize = 3072;
    let mut bytes = [0u8; CHUNK];
    let mut at = out.len();
    out.resize(at + BASE64.encode_len(values.len() * N), 0);
    for chunk in values.chunks(CHUNK / N) {
        let n = chunk.len() * N;
        for (dst, &v) in bytes.chunks_exact_mut(N).zip(chunk) {
            dst.copy_from_slice(&le(v));
        }
        let len = BASE64.encode_len(n);
        BASE64.encode_mut(&bytes[..n], &mut out[at..at + len]);
        at += len;
    }
    debug_assert_eq!(at, out.len());
}

/// What a step answer holds.
#[derive(Debug, PartialEq)]
#[non_exhaustive]
pub enum Answer {
    /// The numbers, in `values`.
    Values,
    /// The child reported an error.
    Error(String),
}

/// Parses a step answer: a flat JSON array of exactly `expected` finite numbers (names from
/// `names` for messages) into `values` (cleared first), or an `{"error": "..."}` object.
pub fn parse_answer(
    line: &[u8],
    expected: usize,
    names: &dyn Fn(usize) -> String,
    values: &mut Vec<f64>,
) -> Result<Answer, String> {
    values.clear();
    let text = std::str::from_utf8(line)
        .map_err(|_| "answer is not UTF-8".to_string())?
        .trim();
    if text.starts_with('{') {
        let v: Value =
            serde_json::from_str(text).map_err(|e| format!("answer is not valid JSON ({e}): {}", excerpt(text)))?;
        return match v.get("error") {
            Some(Value::String(s)) => Ok(Answer::Error(s.clone())),
            Some(other) => Ok(Answer::Error(other.to_string())),
            None => Err(format!(
                "answer is an object without `error`; expected an array of numbers: {}",
                excerpt(text)
            )),
        };
    }
    let inner = text
        .strip_prefix('[')
        .and_then(|t| t.strip_suffix(']'))
        .ok_or_else(|| format!("answer is not a JSON array of numbers: {}", excerpt(text)))?;
    if !inner.trim().is_empty() {
        for (i, tok) in inner.split(',').enumerate() {
            let tok = tok.trim();
            let v: f64 = tok
                .parse()
                .map_err(|_| format!("value {} (`{}`) is not a number: `{}`", i + 1, names(i), excerpt(tok)))?;
            if !v.is_finite() {
                return Err(format!(
                    "value {} (`{}`) is {tok}, not a finite number",
                    i + 1,
                    names(i)
                ));
            }
            values.push(v);
        }
    }
    if values.len() != expected {
        return Err(format!("answer has {} values; expected {expected}", values.len()));
    }
    Ok(Answer::Values)
}

/// At most 200 characters of `s`, for messages.
pub fn excerpt(s: &str) -> String {
    const MAX: usize = 200;
    if s.len() <= MAX {
        s.to_string()
    } else {
        let mut end = MAX;
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        format!("{}...", &s[..end])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::{Measurement, Reference};

    #[test]
    fn step_line_has_every_field_in_order() {
        let m = Measurement {
            position_m: [1.0, 2.0, 3.0],
            velocity_m_s: [0.5, -0.25, 0.0],
            euler_rad: [0.1, -0.2, 0.3],
            gyro_rad_s: [1e-7, 0.0, -2.5],
            accel_m_s2: [0.0, 0.0, 9.81],
        };
        let r = Reference {
            position_m: [4.0, 5.0, 6.0],
            yaw_rad: 0.7,
            velocity_m_s: [0.1, 0.2, 0.3],
            acceleration_m_s2: [-1.0, -2.0, -3.0],
            jerk_m_s3: [10.0, 20.0, 30.0],
            yaw_rate_rad_s: 0.05,
        };
        let af = AirframeInfo::paper();
        let input = ControlInput {
            time_s: 0.0025,
            step: 1,
            dt_s: 0.0025,
            measurement: &m,
            reference: &r,
            airframe: &af,
            applied_wrench: Some([7.0, 0.01, -0.02, 0.0]),
            cameras: &[],
        };
        let v1_values = [
            1.0, 0.0025, 0.0025, 1.0, 2.0, 3.0, 0.5, -0.25, 0.0, 0.1, -0.2, 0.3, 1e-7, 0.0, -2.5, 0.0, 0.0, 9.81, 4.0,
            5.0, 6.0, 0.7, 1.0, 7.0, 0.01, -0.02, 0.0,
        ];
        let mut out = Vec::new();
        write_step(&mut out, &input, 1);
        let v: Vec<f64> = serde_json::from_slice(&out).expect("valid JSON");
        assert_eq!(v.len(), step_fields_v1().len());
        assert_eq!(v, v1_values);
        assert_eq!(*out.last().expect("line"), b'\n');

        // Version 2: the same numbers, then the quaternion and the derivatives.
        write_step(&mut out, &input, 2);
        let v: Vec<f64> = serde_json::from_slice(&out).expect("valid JSON");
        assert_eq!(v.len(), STEP_FIELDS.len());
        assert_eq!(v[..STEP_FIELDS_V1_LEN], v1_values);
        assert_eq!(
            v[STEP_FIELDS_V1_LEN + 4..],
            [0.1, 0.2, 0.3, -1.0, -2.0, -3.0, 10.0, 20.0, 30.0, 0.05]
        );
        // The quaternion is the Euler angles' attitude: it rotates body z onto the same axis.
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(v[27], v[28], v[29], v[30]));
        let expected = frames::rotation_from_euler_zyx(m.euler_rad);
        assert!((q.to_rotation_matrix().matrix() - expected.matrix()).norm() < 1e-15);
        // Z-Y-X Euler (roll 0.1, pitch -0.2, yaw 0.3) as a quaternion, by hand:
        let (cr, sr) = (0.05f64.cos(), 0.05f64.sin());
        let (cp, sp) = ((-0.1f64).cos(), (-0.1f64).sin());
        let (cy, sy) = (0.15f64.cos(), 0.15f64.sin());
        let by_hand = [
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ];
        for k in 0..4 {
            assert!(
                (v[27 + k] - by_hand[k]).abs() < 1e-15,
                "q[{k}] = {} vs {}",
                v[27 + k],
                by_hand[k]
            );
        }
        assert_eq!(STEP_FIELDS[27], "qw");
        assert_eq!(STEP_FIELDS[40], "yaw_rate_ref_rad_s");
    }

    #[test]
    fn ready_chooses_the_version() {
        let ready =
            |v: u64| format!(r#"{{"type":"ready","protocol":"quadsim-controller","version":{v},"command":"wrench"}}"#);
        assert_eq!(parse_ready(ready(1).as_bytes()).expect("v1").version, 1);
        assert_eq!(parse_ready(ready(2).as_bytes()).expect("v2").version, 2);
        let err = parse_ready(ready(3).as_bytes()).expect_err("v3");
        assert!(err.contains("version 3") && err.contains("versions 1 and 2"), "{err}");
    }

    #[test]
    fn hello_carries_the_airframe_and_rotors() {
        let af = AirframeInfo::paper();
        let line = hello(&af, 0.0025, &Map::new());
        let v: Value = serde_json::from_slice(&line).expect("JSON");
        // `version` stays 1 for version-1 clients; `versions` says what this simulator speaks.
        assert_eq!(v["version"], 1);
        assert_eq!(v["versions"], json!([1, 2]));
        assert_eq!(v["airframe"]["rotors"].as_array().expect("rotors").len(), 4);
        assert_eq!(v["airframe"]["mass_kg"], 0.74);
        assert_eq!(v["step_fields"].as_array().expect("fields").len(), STEP_FIELDS_V1_LEN);
        assert_eq!(v["step_fields_v2"].as_array().expect("fields").len(), STEP_FIELDS.len());
        assert_eq!(v["control_rate_hz"], 400.0);
    }

    #[test]
    fn answers_are_checked() {
        let names = |i: usize| format!("v{i}");
        let mut vals = Vec::new();
        assert_eq!(
            parse_answer(b"[1.5, 2, -3e-2, 4]\n", 4, &names, &mut vals),
            Ok(Answer::Values)
        );
        assert_eq!(vals, [1.5, 2.0, -0.03, 4.0]);
        let err = parse_answer(b"[1, 2, 3]", 4, &names, &mut vals).expect_err("short");
        assert!(err.contains("3 values; expected 4"), "{err}");
        let err = parse_answer(b"[1, NaN, 3, 4]", 4, &names, &mut vals).expect_err("nan");
        assert!(err.contains("value 2 (`v1`) is NaN"), "{err}");
        let err = parse_answer(b"[1, nan, 3, 4]", 4, &names, &mut vals).expect_err("nan");
        assert!(err.contains("not a finite number"), "{err}");
        let err = parse_answer(b"[1, \"a\", 3, 4]", 4, &names, &mut vals).expect_err("string");
        assert!(err.contains("is not a number"), "{err}");
        let err = parse_answer(b"hello", 4, &names, &mut vals).expect_err("junk");
        assert!(err.contains("not a JSON array"), "{err}");
        assert_eq!(
            parse_answer(br#"{"error": "diverged"}"#, 4, &names, &mut vals),
            Ok(Answer::Error("diverged".into()))
        );
        assert_eq!(parse_answer(b"[]", 0, &names, &mut vals), Ok(Answer::Values));
    }

    #[test]
    fn ready_is_checked() {
        let ok =
            br#"{"type":"ready","protocol":"quadsim-controller","version":1,"command":"wrench","telemetry":["a[m]"]}"#;
        let r = parse_ready(ok).expect("ready");
        assert_eq!(r.command, CommandKind::Wrench);
        assert_eq!(r.telemetry, ["a[m]"]);
        let v9 = br#"{"type":"ready","protocol":"quadsim-controller","version":9,"command":"wrench"}"#;
        assert!(parse_ready(v9).expect_err("version").contains("version 9"));
        let bad = br#"{"type":"ready","protocol":"quadsim-controller","version":1,"command":"thrust"}"#;
        assert!(parse_ready(bad).expect_err("command").contains("`thrust`"));
    }
}
