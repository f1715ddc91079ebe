//! Messages of the external-controller protocol, version [`VERSION`] (see
//! `docs/controller-protocol.md`): JSON lines, the handshake as objects, the per-step traffic as
//! flat arrays of numbers.

use std::io::Write;

use serde::Deserialize;
use serde_json::{Map, Value, json};

use crate::types::{AirframeInfo, ControlInput};

/// Protocol name, in both handshake messages.
pub const PROTOCOL: &str = "quadsim-controller";
/// Protocol version.
pub const VERSION: u64 = 1;

/// Names of the numbers of a step message, in order.
pub const STEP_FIELDS: [&str; 27] = [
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
];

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
    /// The child's name for itself, for messages.
    pub name: String,
    /// Each answer starts with the index of the step it answers (`echo_step: true`), so that
    /// an answer to another step is an error naming both.
    pub echo_step: bool,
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
        "version": VERSION,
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
        "step_fields": STEP_FIELDS,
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
    if wire.protocol != PROTOCOL || wire.version != VERSION {
        return Err(format!(
            "child speaks {} version {}; this simulator speaks {PROTOCOL} version {VERSION}",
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
        name: wire.name,
        echo_step: wire.echo_step,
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

/// Writes the step line (with its newline) of `input` into `out` (cleared first).
pub fn write_step(out: &mut Vec<u8>, input: &ControlInput<'_>) {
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
    for g in groups {
        for &v in g {
            out.push(b',');
            push_f64(out, &mut buf, v);
        }
    }
    out.extend_from_slice(b"]\n");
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
            ..Default::default()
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
        };
        let mut out = Vec::new();
        write_step(&mut out, &input);
        let v: Vec<f64> = serde_json::from_slice(&out).expect("valid JSON");
        assert_eq!(v.len(), STEP_FIELDS.len());
        assert_eq!(
            v,
            [
                1.0, 0.0025, 0.0025, 1.0, 2.0, 3.0, 0.5, -0.25, 0.0, 0.1, -0.2, 0.3, 1e-7, 0.0, -2.5, 0.0, 0.0, 9.81,
                4.0, 5.0, 6.0, 0.7, 1.0, 7.0, 0.01, -0.02, 0.0
            ]
        );
        assert_eq!(*out.last().expect("line"), b'\n');
    }

    #[test]
    fn hello_carries_the_airframe_and_rotors() {
        let af = AirframeInfo::paper();
        let line = hello(&af, 0.0025, &Map::new());
        let v: Value = serde_json::from_slice(&line).expect("JSON");
        assert_eq!(v["version"], 1);
        assert_eq!(v["airframe"]["rotors"].as_array().expect("rotors").len(), 4);
        assert_eq!(v["airframe"]["mass_kg"], 0.74);
        assert_eq!(v["step_fields"].as_array().expect("fields").len(), STEP_FIELDS.len());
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
        let v2 = br#"{"type":"ready","protocol":"quadsim-controller","version":2,"command":"wrench"}"#;
        assert!(parse_ready(v2).expect_err("version").contains("version 2"));
        let bad = br#"{"type":"ready","protocol":"quadsim-controller","version":1,"command":"thrust"}"#;
        assert!(parse_ready(bad).expect_err("command").contains("`thrust`"));
    }
}
