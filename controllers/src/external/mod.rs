//! External-process controllers (`external`): a controller in another program, spoken to in
//! lock step over its stdin and stdout with the protocol of `docs/controller-protocol.md`
//! ([`protocol`]).
//!
//! The child is started by [`ExternalController::new`], which sends the handshake (airframe
//! constants including the rotors, the control rate, the step fields, the user's `params`) and
//! waits for the child's `ready` (its command kind and telemetry names). Each
//! [`Controller::update`] sends one step line and waits for one answer; a child that asked for
//! the cameras in `ready` (`"cameras": true`) gets, before the step line, one `frame` line for
//! each camera whose frame is new since the last one it was sent. Malformed data, the wrong
//! number of values, a NaN, no answer within `timeout_s` or the child exiting is a
//! [`ControllerError::Failed`] whose message ends with the tail of the child's stderr; after it
//! every later update fails the same way. Dropping the controller closes the child's stdin, gives
//! it a moment to exit, then kills it and reaps it (no zombies).
//!
//! Unix only (the child's stdin and stdout are one Unix stream socket, so that reads can time
//! out without a helper thread on the hot path).

pub mod protocol;

#[cfg(unix)]
mod process;

use std::path::PathBuf;
use std::time::Duration;

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::check::Invalid;
use crate::checks;
use crate::controller::Controller;
use crate::error::ControllerError;
use crate::types::{AirframeInfo, Command, ControlInput};
use protocol::{Answer, CommandKind};

/// Registry name.
pub const NAME: &str = "external";

/// Settings of `external` (`[controller.external]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct ExternalConfig {
    /// Program and arguments, e.g. `["python3", "assets/controllers/hover.py"]`.
    pub command: Vec<String>,
    /// Working directory of the child (default: the simulator's).
    pub working_dir: Option<PathBuf>,
    /// Longest wait for the answer to one step, s.
    pub timeout_s: f64,
    /// Longest wait for the answer to the handshake (interpreter start-up included), s.
    pub startup_timeout_s: f64,
    /// Free-form parameters handed to the child in the handshake (`params`).
    pub params: Map<String, Value>,
}

impl Default for ExternalConfig {
    fn default() -> Self {
        Self {
            command: Vec::new(),
            working_dir: None,
            timeout_s: 2.0,
            startup_timeout_s: 10.0,
            params: Map::new(),
        }
    }
}

impl ExternalConfig {
    /// Checks the settings; keys in errors are relative to `controller.`.
    pub fn validate(&self) -> Result<(), ControllerError> {
        if self.command.first().is_none_or(|c| c.is_empty()) {
            return Err(Invalid::new(
                "external.command",
                "must name a program, e.g. [\"python3\", \"assets/controllers/hover.py\"]",
            )
            .into());
        }
        checks::within("external.timeout_s", self.timeout_s, 0.0, 3600.0, true)?;
        checks::within("external.startup_timeout_s", self.startup_timeout_s, 0.0, 3600.0, true)?;
        Ok(())
    }
}

/// A controller running in a child process (registry name `external`).
#[derive(Debug)]
pub struct ExternalController {
    #[cfg(unix)]
    child: process::ChildProcess,
    /// The command line, for messages.
    label: String,
    kind: CommandKind,
    /// Number of command values per answer.
    width: usize,
    telemetry_names: Vec<String>,
    telemetry: Vec<f64>,
    out: Vec<u8>,
    line: Vec<u8>,
    values: Vec<f64>,
    /// Answers start with the step index they answer (`ready.echo_step`).
    echo_step: bool,
    /// The protocol version the child chose in `ready` (the step line it reads).
    version: u64,
    /// The child asked for the camera frames (`ready.cameras`).
    cameras: bool,
    /// Per camera (by position in [`ControlInput::cameras`]), the index of the last frame sent
    /// to the child (0: none).
    sent_index: Vec<u64>,
    /// The new frames' lines and then the step line, when a step brings new frames (reused: it
    /// keeps the capacity of the largest such step).
    frames_out: Vec<u8>,
    /// The child's `ready.name` made fit for labels and file names, or [`NAME`].
    display_name: String,
    /// Where `roll_d[rad]`, `pitch_d[rad]` and `yaw_d[rad]` are in the telemetry: the attitude
    /// reference (roll and pitch both needed; yaw defaults to the setpoint's).
    attitude_at: Option<[Option<usize>; 3]>,
    /// The attitude reference of the last answer, rad.
    attitude_ref: [f64; 3],
    /// The step of the last answer, for messages.
    last_answered: Option<u64>,
    /// `timeout_s` and `startup_timeout_s`, s, for messages.
    timeout_s: f64,
    startup_timeout_s: f64,
    /// Set once the child failed: every later update returns it.
    failed: Option<String>,
}

#[cfg(unix)]
impl ExternalController {
    /// Starts the child of `cfg` for `af` at the control period `control_dt_s` (s) and performs
    /// the handshake.
    pub fn new(cfg: &ExternalConfig, af: &AirframeInfo, control_dt_s: f64) -> Result<Self, ControllerError> {
        cfg.validate()?;
        checks::control_dt(NAME, control_dt_s)?;
        let label = label_of(&cfg.command);
        let startup = Duration::from_secs_f64(cfg.startup_timeout_s);
        let child = process::ChildProcess::spawn(&cfg.command, cfg.working_dir.as_deref(), startup).map_err(|e| {
            let dir = cfg
                .working_dir
                .as_ref()
                .map(|d| format!(" in {}", d.display()))
                .unwrap_or_default();
            fail(&label, format!("cannot start `{label}`{dir}: {e}"))
        })?;
        let mut c = Self {
            child,
            label,
            kind: CommandKind::Wrench,
            width: 4,
            telemetry_names: Vec::new(),
            telemetry: Vec::new(),
            out: Vec::with_capacity(1024),
            line: Vec::with_capacity(1024),
            values: Vec::with_capacity(64),
            echo_step: false,
            version: 1,
            cameras: false,
            sent_index: Vec::new(),
            frames_out: Vec::new(),
            display_name: NAME.to_string(),
            attitude_at: None,
            attitude_ref: [0.0; 3],
            last_answered: None,
            timeout_s: cfg.timeout_s,
            startup_timeout_s: cfg.startup_timeout_s,
            failed: None,
        };
        let hello = protocol::hello(af, control_dt_s, &cfg.params);
        if let Err(e) = c.child.send(&hello) {
            if e.kind() == std::io::ErrorKind::TimedOut {
                return Err(c.die(format!(
                    "cannot send the handshake ({} bytes): the child did not read it within \
                     startup_timeout_s = {} s",
                    hello.len(),
                    c.startup_timeout_s
                )));
            }
            let how = c
                .child
                .finish()
                .map_or("did not take it".to_string(), |s| format!("exited ({s})"));
            return Err(c.fail_with(format!("cannot send the handshake ({e}): the child {how}")));
        }
        if let Err(e) = c.child.read_line(&mut c.line) {
            let what = format!("the handshake (within startup_timeout_s = {} s)", cfg.startup_timeout_s);
            return Err(c.read_failure(e, &what));
        }
        let ready = match protocol::parse_ready(&c.line) {
            Ok(r) => r,
            Err(reason) => {
                let line = protocol::excerpt(String::from_utf8_lossy(&c.line).trim());
                return Err(c.die(format!("{reason}; got: {line}")));
            }
        };
        c.kind = ready.command;
        c.width = match ready.command {
            CommandKind::Wrench => 4,
            CommandKind::RotorSpeeds => af.rotor_count(),
        };
        if c.width == 0 {
            return Err(c.die("answers with rotor speeds, but the airframe has no rotors".into()));
        }
        c.telemetry = vec![0.0; ready.telemetry.len()];
        c.telemetry_names = ready.telemetry;
        let at = |name: &str| c.telemetry_names.iter().position(|n| n == name);
        c.attitude_at = match (at(ATTITUDE_NAMES[0]), at(ATTITUDE_NAMES[1])) {
            (Some(r), Some(p)) => Some([Some(r), Some(p), at(ATTITUDE_NAMES[2])]),
            _ => None,
        };
        c.echo_step = ready.echo_step;
        c.version = ready.version;
        c.cameras = ready.cameras;
        c.display_name = display_name(&ready.name);
        if let Err(e) = c.child.set_timeout(Duration::from_secs_f64(cfg.timeout_s)) {
            return Err(c.die(format!("cannot set the timeout: {e}")));
        }
        Ok(c)
    }

    /// The child's process id.
    pub fn child_id(&self) -> u32 {
        self.child.id()
    }

    /// Ends the child and returns the error for `reason`, with the stderr tail.
    fn die(&mut self, reason: String) -> ControllerError {
        self.child.kill();
        self.fail_with(reason)
    }

    fn fail_with(&mut self, reason: String) -> ControllerError {
        let tail = self.child.stderr_tail();
        let msg = if tail.is_empty() {
            format!("{reason} (the child wrote nothing to stderr)")
        } else {
            format!("{reason}; the tail of its stderr:\n{tail}")
        };
        self.failed = Some(msg.clone());
        fail(&self.label, msg)
    }

    /// The error for a failed read while waiting for `what`.
    fn read_failure(&mut self, e: process::ReadError, what: &str) -> ControllerError {
        match e {
            process::ReadError::Timeout => self.die(format!("no answer to {what}")),
            process::ReadError::Closed => {
                let status = self.child.finish();
                let how = status.map_or("closed its stdout".to_string(), |s| format!("exited ({s})"));
                self.fail_with(format!("the child {how} before answering {what}"))
            }
            process::ReadError::Io(e) => self.die(format!("reading the answer to {what}: {e}")),
        }
    }

    /// Writes into `frames_out` the `frame` line of each camera of `input` whose frame is taken
    /// and not the one last sent to the child, then the step line (`out`); returns the number of
    /// frames (0: `frames_out` is not used).
    fn write_new_frames(&mut self, input: &ControlInput<'_>) -> usize {
        self.sent_index.resize(input.cameras.len(), 0);
        self.frames_out.clear();
        let mut n = 0;
        for (frame, sent) in input.cameras.iter().zip(&mut self.sent_index) {
            if frame.index != *sent {
                *sent = frame.index;
                if frame.is_taken() {
                    protocol::write_frame(&mut self.frames_out, frame);
                    n += 1;
                }
            }
        }
        if n > 0 {
            self.frames_out.extend_from_slice(&self.out);
        }
        n
    }

    /// The name of value `i` of an answer (0-based), for messages.
    fn value_name(&self, i: usize) -> String {
        let i = match (self.echo_step, i) {
            (true, 0) => return "step".into(),
            (true, i) => i - 1,
            (false, i) => i,
        };
        if i < self.width {
            match self.kind {
                CommandKind::Wrench => ["u1_n", "u2_nm", "u3_nm", "u4_nm"][i].to_string(),
                CommandKind::RotorSpeeds => format!("w{}_rad_s", i + 1),
            }
        } else {
            self.telemetry_names
                .get(i - self.width)
                .cloned()
                .unwrap_or_else(|| "beyond the telemetry".into())
        }
    }
}

#[cfg(not(unix))]
impl ExternalController {
    /// External controllers need a Unix system.
    pub fn new(_cfg: &ExternalConfig, _af: &AirframeInfo, _control_dt_s: f64) -> Result<Self, ControllerError> {
        Err(fail(
            "external",
            "external controllers are only supported on Unix systems".into(),
        ))
    }
}

/// The command line for messages: joined, newlines shown as spaces, at most 80 characters.
fn label_of(command: &[String]) -> String {
    let joined = command.join(" ").replace(['\n', '\r'], " ");
    match joined.char_indices().nth(77) {
        Some((i, _)) => format!("{}...", &joined[..i]),
        None => joined,
    }
}

fn fail(label: &str, reason: String) -> ControllerError {
    ControllerError::Failed {
        name: format!("{NAME} ({label})"),
        reason,
    }
}

/// The child's `ready.name` as a label that is also a file name: at most 40 characters of
/// ASCII letters, digits, `.`, `-` and `_` (others become `_`), not starting with `.`; [`NAME`]
/// when nothing is left.
pub fn display_name(name: &str) -> String {
    let cleaned: String = name
        .trim()
        .chars()
        .take(40)
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') {
                c
            } else {
                '_'
            }
        })
        .collect();
    let cleaned = cleaned.trim_start_matches('.');
    if cleaned.chars().all(|c| c == '_') {
        NAME.to_string()
    } else {
        cleaned.to_string()
    }
}

#[cfg(unix)]
impl Controller for ExternalController {
    /// The child's `ready.name` ([`display_name`]), `external` when it gave none.
    fn name(&self) -> &str {
        &self.display_name
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControllerError> {
        if let Some(msg) = &self.failed {
            return Err(fail(&self.label, msg.clone()));
        }
        // Lock step: nothing may be waiting before a step is sent. A second answer to the last
        // step would otherwise be read as the answer to this one, and every later one shifted.
        match self.child.unread() {
            Ok([]) => {}
            Ok(extra) => {
                let extra = protocol::excerpt(String::from_utf8_lossy(extra).lines().next().unwrap_or("").trim());
                let after = self.last_answered.map_or("after the handshake".to_string(), |k| {
                    format!("after its answer to step {k}")
                });
                return Err(self.die(format!(
                    "the child wrote a line nobody asked for, {after} and before step {} was sent \
                     (one answer per step): {extra}",
                    input.step
                )));
            }
            Err(e) => return Err(self.read_failure(e, &format!("step {}", input.step))),
        }
        protocol::write_step(&mut self.out, input, self.version);
        let new_frames = if self.cameras { self.write_new_frames(input) } else { 0 };
        // One write: the new frames' lines, then the step line.
        let sent = if new_frames > 0 {
            self.child.send(&self.frames_out)
        } else {
            self.child.send(&self.out)
        };
        if let Err(e) = sent {
            let with = match new_frames {
                0 => String::new(),
                n => format!(
                    " (after {n} camera frame{}, {} bytes in all)",
                    if n == 1 { "" } else { "s" },
                    self.frames_out.len()
                ),
            };
            if e.kind() == std::io::ErrorKind::TimedOut {
                return Err(self.die(format!(
                    "cannot send step {}{with}: the child has not read its input for timeout_s = {} s",
                    input.step, self.timeout_s
                )));
            }
            let status = self.child.finish();
            let how = status.map_or(String::new(), |s| format!(" (the child exited, {s})"));
            return Err(self.fail_with(format!("cannot send step {}{with}: {e}{how}", input.step)));
        }
        let mut line = std::mem::take(&mut self.line);
        let read = self.child.read_line(&mut line);
        self.line = line;
        if let Err(e) = read {
            return Err(self.read_failure(e, &format!("step {} (t = {} s)", input.step, input.time_s)));
        }
        let skip = usize::from(self.echo_step);
        let expected = skip + self.width + self.telemetry.len();
        let mut values = std::mem::take(&mut self.values);
        let parsed = protocol::parse_answer(&self.line, expected, &|i| self.value_name(i), &mut values);
        self.values = values;
        match parsed {
            Ok(Answer::Values) => {}
            Ok(Answer::Error(msg)) => return Err(self.die(format!("the child reported at step {}: {msg}", input.step))),
            Err(reason) => {
                let reason = if reason.contains("values; expected") {
                    let echo = if self.echo_step { "the step index, " } else { "" };
                    format!(
                        "{reason} ({echo}{} command values and {} telemetry values)",
                        self.width,
                        self.telemetry.len()
                    )
                } else {
                    reason
                };
                return Err(self.die(format!("bad answer to step {}: {reason}", input.step)));
            }
        }
        if self.echo_step && self.values[0] != input.step as f64 {
            return Err(self.die(format!(
                "the answer to step {} arrived while step {} was waiting for its answer",
                self.values[0], input.step
            )));
        }
        self.last_answered = Some(input.step);
        let values = &self.values[skip..];
        self.telemetry.copy_from_slice(&values[self.width..]);
        if let Some(at) = self.attitude_at {
            let yaw = input.reference.yaw_rad;
            self.attitude_ref = [0, 1, 2].map(|k| at[k].map_or(yaw, |i| self.telemetry[i]));
        }
        Ok(match self.kind {
            CommandKind::Wrench => Command::Wrench([values[0], values[1], values[2], values[3]]),
            CommandKind::RotorSpeeds => Command::RotorSpeeds(values[..self.width].to_vec()),
        })
    }

    fn reset(&mut self) {
        if self.failed.is_none()
            && let Err(e) = self.child.send(protocol::RESET)
        {
            let _ = self.die(format!("cannot send the reset: {e}"));
        }
        self.telemetry.iter_mut().for_each(|v| *v = 0.0);
        // The child starts over: the next step brings every camera's latest frame again.
        self.sent_index.iter_mut().for_each(|i| *i = 0);
    }

    fn telemetry_names(&self) -> Vec<String> {
        self.telemetry_names.clone()
    }

    fn write_telemetry(&self, out: &mut [f64]) {
        out[..self.telemetry.len()].copy_from_slice(&self.telemetry);
    }

    /// The telemetry `roll_d[rad]`, `pitch_d[rad]` (and `yaw_d[rad]`, else the setpoint's yaw),
    /// when the child reports both; otherwise none.
    fn attitude_reference(&self) -> Option<[f64; 3]> {
        self.attitude_at.map(|_| self.attitude_ref)
    }
}

/// Telemetry names that carry the child's attitude reference (the built-in controllers'
/// names): the attitude errors and plots use it.
pub const ATTITUDE_NAMES: [&str; 3] = ["roll_d[rad]", "pitch_d[rad]", "yaw_d[rad]"];

#[cfg(all(test, unix))]
mod tests;
