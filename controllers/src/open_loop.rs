//! Open-loop playback (`open_loop`): plays rotor speeds or a body wrench from a CSV file, for
//! system identification or to replay a recorded command.
//!
//! ## File format
//!
//! Plain CSV, comma-separated, one header line and then one row per sample; blank lines and
//! lines starting with `#` are skipped.
//!
//! - The first column is the time in seconds (any header name, `time_s` by convention), strictly
//!   increasing from row to row.
//! - With `command = "wrench"`, four value columns: U1 thrust (N), U2, U3, U4 torques (N m), e.g.
//!   `time_s,u1_n,u2_nm,u3_nm,u4_nm`.
//! - With `command = "rotor_speeds"`, one value column per rotor of the airframe, in its rotor
//!   order, rad/s (e.g. `time_s,w1_rad_s,w2_rad_s,w3_rad_s,w4_rad_s`); each speed must lie within
//!   the rotor's `[min_speed_rad_s, max_speed_rad_s]`.
//! - `columns` picks the time column and the value columns by header name from a wider file (a
//!   simulator log, say); without it the file must have exactly one time and the value columns.
//!
//! Between rows the command is interpolated linearly in time (`interpolation = "linear"`) or held
//! from the last row at or before the time (`"hold"`, zero-order hold). Before the first row the
//! first row is played, after the last row the last one.
//!
//! Every fault (missing file, wrong number of columns, a value that is not a finite number, time
//! not increasing, a rotor speed out of range) is an error naming the file and the line.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::controller::Controller;
use crate::error::ControllerError;
use crate::types::{AirframeInfo, Command, ControlInput};

/// Registry name.
pub const NAME: &str = "open_loop";

/// What the file's value columns are.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum PlaybackCommand {
    /// U1 (N), U2, U3, U4 (N m).
    #[default]
    Wrench,
    /// One speed per rotor, rad/s.
    RotorSpeeds,
}

/// How the command is computed between rows.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Interpolation {
    /// Linear in time.
    #[default]
    Linear,
    /// Zero-order hold: the last row at or before the time.
    Hold,
}

/// Settings of `open_loop` (`[controller.open_loop]`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(default, deny_unknown_fields)]
pub struct OpenLoopConfig {
    /// The CSV file. A relative path is taken relative to the working directory of the process
    /// (the simulator resolves it against the scenario's folder before building).
    pub file: PathBuf,
    /// What the value columns are: `"wrench"` (default) or `"rotor_speeds"`.
    pub command: PlaybackCommand,
    /// `"linear"` (default) or `"hold"`.
    pub interpolation: Interpolation,
    /// Header names of the time column and then the value columns, to pick from a wider file.
    pub columns: Option<Vec<String>>,
}

/// The playback controller (registry name `open_loop`).
#[derive(Debug, Clone)]
pub struct OpenLoop {
    command: PlaybackCommand,
    interpolation: Interpolation,
    /// Row times, s, strictly increasing.
    times: Vec<f64>,
    /// Row values, `width` per row.
    values: Vec<f64>,
    width: usize,
    /// Scratch for the interpolated row.
    row: Vec<f64>,
}

fn file_error(path: &str, line: Option<usize>, reason: impl Into<String>) -> ControllerError {
    ControllerError::File {
        path: path.into(),
        line,
        reason: reason.into(),
        source: None,
    }
}

impl OpenLoop {
    /// Reads and checks the file of `cfg` for `af` (its rotor count and speed limits).
    /// `control_dt_s` is not used: the file carries its own times.
    pub fn new(cfg: &OpenLoopConfig, af: &AirframeInfo, _control_dt_s: f64) -> Result<Self, ControllerError> {
        if cfg.file.as_os_str().is_empty() {
            return Err(ControllerError::InvalidConfig {
                key: "open_loop.file".into(),
                reason: "must name a CSV file".into(),
            });
        }
        let path = cfg.file.display().to_string();
        let text = read_regular(&cfg.file).map_err(|e| ControllerError::File {
            path: path.clone(),
            line: None,
            reason: format!("cannot read: {e}"),
            source: Some(e),
        })?;
        Self::parse(&text, &path, cfg, af)
    }

    /// Parses the file contents `text` (named `path` in errors).
    pub fn parse(text: &str, path: &str, cfg: &OpenLoopConfig, af: &AirframeInfo) -> Result<Self, ControllerError> {
        let width = match cfg.command {
            PlaybackCommand::Wrench => 4,
            PlaybackCommand::RotorSpeeds => af.rotor_count(),
        };
        if width == 0 {
            return Err(ControllerError::Airframe {
                name: NAME.into(),
                quantity: "rotors".into(),
                reason: "is empty, so rotor speeds cannot be played".into(),
            });
        }
        // A CSV file (the csv crate: quoted fields, any line ending), `#` comment lines and
        // blank lines skipped, fields trimmed. (The csv crate's own comment option is not used:
        // it leaves comment lines out of the positions, and the errors name physical lines.)
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        // A record's position may point at the line break before it (CRLF, blank lines): its
        // line is that of its first byte after the breaks.
        let line_of = |p: &csv::Position| {
            let bytes = text.as_bytes();
            let mut end = usize::try_from(p.byte()).unwrap_or(usize::MAX).min(bytes.len());
            while end < bytes.len() && matches!(bytes[end], b'\r' | b'\n') {
                end += 1;
            }
            bytes[..end].iter().filter(|&&b| b == b'\n').count() + 1
        };
        let mut lines = reader
            .records()
            .map(|r| {
                r.map(|r| (r.position().map_or(0, line_of), r))
                    .map_err(|e| file_error(path, e.position().map(line_of), format!("is not valid CSV: {e}")))
            })
            .filter(|r| !matches!(r, Ok((_, rec)) if rec.get(0).is_some_and(|f| f.starts_with('#'))));
        let (header_line, header_record) = lines
            .next()
            .ok_or_else(|| file_error(path, None, "has no header line"))??;
        let names: Vec<&str> = header_record.iter().collect();
        let header = names.join(",");
        let picks: Vec<usize> = match &cfg.columns {
            Some(wanted) => {
                if wanted.len() != width + 1 {
                    return Err(ControllerError::InvalidConfig {
                        key: "open_loop.columns".into(),
                        reason: format!("names {} columns; the time and {width} values are needed", wanted.len()),
                    });
                }
                let mut picks = Vec::with_capacity(wanted.len());
                for w in wanted {
                    let i = names.iter().position(|n| n == w).ok_or_else(|| {
                        file_error(
                            path,
                            Some(header_line),
                            format!("has no column `{w}` (header: {header})"),
                        )
                    })?;
                    picks.push(i);
                }
                picks
            }
            None => {
                if names.len() != width + 1 {
                    let what = match cfg.command {
                        PlaybackCommand::Wrench => "the wrench U1..U4".to_string(),
                        PlaybackCommand::RotorSpeeds => format!("the speeds of the airframe's {width} rotors"),
                    };
                    return Err(file_error(
                        path,
                        Some(header_line),
                        format!(
                            "has {} columns; expected {} (the time and {what})",
                            names.len(),
                            width + 1
                        ),
                    ));
                }
                (0..=width).collect()
            }
        };
        let mut times = Vec::new();
        let mut values = Vec::new();
        for line in lines {
            let (line_no, record) = line?;
            let fields: Vec<&str> = record.iter().collect();
            if fields.len() != names.len() {
                return Err(file_error(
                    path,
                    Some(line_no),
                    format!("has {} fields; the header has {}", fields.len(), names.len()),
                ));
            }
            for (k, &col) in picks.iter().enumerate() {
                let v: f64 = fields[col].parse().map_err(|_| {
                    file_error(
                        path,
                        Some(line_no),
                        format!("`{}` in column `{}` is not a number", fields[col], names[col]),
                    )
                })?;
                if !v.is_finite() {
                    return Err(file_error(
                        path,
                        Some(line_no),
                        format!("`{}` in column `{}` is not a finite number", fields[col], names[col]),
                    ));
                }
                if k == 0 {
                    if let Some(&last) = times.last()
                        && v <= last
                    {
                        return Err(file_error(
                            path,
                            Some(line_no),
                            format!("time {v} s does not increase (previous row: {last} s)"),
                        ));
                    }
                    times.push(v);
                } else {
                    if cfg.command == PlaybackCommand::RotorSpeeds {
                        let r = &af.rotors[k - 1];
                        if v < r.min_speed_rad_s || v > r.max_speed_rad_s {
                            return Err(file_error(
                                path,
                                Some(line_no),
                                format!(
                                    "rotor {k} speed {v} rad/s (column `{}`) is outside [{}, {}] rad/s",
                                    names[col], r.min_speed_rad_s, r.max_speed_rad_s
                                ),
                            ));
                        }
                    }
                    values.push(v);
                }
            }
        }
        if times.is_empty() {
            return Err(file_error(path, None, "has a header but no rows"));
        }
        Ok(Self {
            command: cfg.command,
            interpolation: cfg.interpolation,
            times,
            values,
            width,
            row: vec![0.0; width],
        })
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True when there are no rows (never, once built).
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Fills `self.row` with the command at time `t` (s).
    fn sample(&mut self, t: f64) {
        let w = self.width;
        let row = |i: usize| &self.values[i * w..(i + 1) * w];
        // Index of the first row after t.
        let next = self.times.partition_point(|&ti| ti <= t);
        let n = self.times.len();
        if next == 0 || next == n || self.interpolation == Interpolation::Hold {
            let i = next.saturating_sub(1);
            self.row.copy_from_slice(&self.values[i * w..(i + 1) * w]);
            return;
        }
        let (t0, t1) = (self.times[next - 1], self.times[next]);
        let s = (t - t0) / (t1 - t0);
        let (a, b) = (row(next - 1), row(next));
        for k in 0..w {
            self.row[k] = a[k] + s * (b[k] - a[k]);
        }
    }
}

impl Controller for OpenLoop {
    fn name(&self) -> &str {
        NAME
    }

    fn update(&mut self, input: &ControlInput<'_>) -> Result<Command, ControllerError> {
        self.sample(input.time_s);
        Ok(match self.command {
            PlaybackCommand::Wrench => Command::Wrench([self.row[0], self.row[1], self.row[2], self.row[3]]),
            PlaybackCommand::RotorSpeeds => Command::RotorSpeeds(self.row.clone()),
        })
    }
}

/// Largest command file read, bytes (a day of 1 kHz rows of five numbers).
const MAX_FILE_BYTES: u64 = 64 << 20;

/// Reads a regular UTF-8 file of at most [`MAX_FILE_BYTES`]: a FIFO, a device or a directory
/// is refused before it is opened (it would block or never end), a larger file before it is
/// read.
fn read_regular(path: &std::path::Path) -> std::io::Result<String> {
    use std::io::{Error, ErrorKind, Read};
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(Error::new(ErrorKind::InvalidInput, "not a regular file"));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(Error::new(
            ErrorKind::InvalidData,
            format!(
                "file is too large: {} bytes, at most {MAX_FILE_BYTES} are read",
                meta.len()
            ),
        ));
    }
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(MAX_FILE_BYTES + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(Error::new(
            ErrorKind::InvalidData,
            "file grew past the size limit while read",
        ));
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{CONTROL_DT, RigidBody, fly, hover_at, x_quad};
    use std::fmt::Write;

    fn cfg(command: PlaybackCommand, interpolation: Interpolation) -> OpenLoopConfig {
        OpenLoopConfig {
            file: PathBuf::from("test.csv"),
            command,
            interpolation,
            columns: None,
        }
    }

    fn parse(text: &str, c: &OpenLoopConfig) -> Result<OpenLoop, ControllerError> {
        OpenLoop::parse(text, "test.csv", c, &x_quad())
    }

    /// The file is read as CSV, not split on commas: quoted names (a column name with a comma
    /// in it, as spreadsheets write them), CRLF line ends and comment lines all read, and the
    /// line numbers of errors count every physical line.
    #[test]
    fn quoted_fields_and_crlf_read_as_csv() {
        let mut c = cfg(PlaybackCommand::Wrench, Interpolation::Hold);
        c.columns = Some(vec!["t".into(), "U1, N".into(), "U2".into(), "U3".into(), "U4".into()]);
        let text = "# a comment\r\n\"t\",\"U1, N\",U2,U3,U4\r\n0,9.81,0,0,0\r\n1,10,0,0,0\r\n";
        let p = parse(text, &c).expect("a CSV file with quoted names and CRLF reads");
        assert_eq!(p.times, [0.0, 1.0]);
        let bad = parse(&format!("{text}2,oops,0,0,0\r\n"), &c).unwrap_err().to_string();
        assert!(
            bad.contains("test.csv:5:") && bad.contains("oops") && bad.contains("U1, N"),
            "{bad}"
        );
    }

    /// A `px4` flight's commands, written to a CSV and played back with zero-order hold at the
    /// same control times, give the same commands and, on the deterministic test plant, the
    /// same trajectory to the last bit.
    #[test]
    fn reproduces_a_recorded_command() {
        let af = x_quad();
        let start = RigidBody::at_rest([0.0, 0.0, 1.0], [0.0; 3]);
        let mut px4 = crate::px4::Px4Cascade::new(&Default::default(), &af, CONTROL_DT).expect("px4");
        let recorded = fly(&mut px4, &af, start.clone(), hover_at([1.0, -0.5, 1.5]), 3.0);
        let mut csv = String::from("# recorded from px4\ntime_s,u1_n,u2_nm,u3_nm,u4_nm\n");
        for s in &recorded {
            writeln!(csv, "{:?},{:?},{:?},{:?},{:?}", s.t, s.u[0], s.u[1], s.u[2], s.u[3]).expect("write");
        }
        let dir = std::env::temp_dir().join(format!("quadsim-open-loop-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let file = dir.join("recorded.csv");
        std::fs::write(&file, &csv).expect("write csv");
        let config = OpenLoopConfig {
            file: file.clone(),
            ..cfg(PlaybackCommand::Wrench, Interpolation::Hold)
        };
        let mut player = OpenLoop::new(&config, &af, CONTROL_DT).expect("reads");
        assert_eq!(player.len(), recorded.len());
        let replayed = fly(&mut player, &af, start, hover_at([0.0; 3]), 3.0);
        std::fs::remove_dir_all(&dir).ok();
        for (a, b) in recorded.iter().zip(&replayed) {
            assert_eq!(a.u, b.u, "t = {}", a.t);
            assert_eq!(a.body.p, b.body.p, "t = {}", a.t);
        }
        let moved = (recorded.last().expect("run").body.p - start_position()).norm();
        assert!(moved > 0.3, "the recorded flight moved {moved} m");
    }

    fn start_position() -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(0.0, 0.0, 1.0)
    }

    /// Linear interpolation between rows and hold outside them; zero-order hold between rows.
    #[test]
    fn interpolates_in_time() {
        let text = "time_s,w1,w2,w3,w4\n0,100,200,300,400\n1,200,200,100,400\n";
        let mut lin = parse(text, &cfg(PlaybackCommand::RotorSpeeds, Interpolation::Linear)).expect("parses");
        lin.sample(0.25);
        assert_eq!(lin.row, vec![125.0, 200.0, 250.0, 400.0]);
        lin.sample(-1.0);
        assert_eq!(lin.row, vec![100.0, 200.0, 300.0, 400.0]);
        lin.sample(7.0);
        assert_eq!(lin.row, vec![200.0, 200.0, 100.0, 400.0]);
        let mut hold = parse(text, &cfg(PlaybackCommand::RotorSpeeds, Interpolation::Hold)).expect("parses");
        hold.sample(0.999);
        assert_eq!(hold.row, vec![100.0, 200.0, 300.0, 400.0]);
        hold.sample(1.0);
        assert_eq!(hold.row, vec![200.0, 200.0, 100.0, 400.0]);
        // Rotor speeds reach the test plant as the allocation's wrench.
        let af = x_quad();
        let u = crate::testing::wrench_of_speeds(&af, &[800.0; 4]);
        assert!((u[0] - 4.0 * 8.5e-6 * 640_000.0).abs() < 1e-9 && u[1].abs() < 1e-12 && u[3].abs() < 1e-12);
    }

    /// Columns picked by name from a wider file, such as a simulator log.
    #[test]
    fn picks_columns_by_name() {
        let text = "t,x,u1,u2,u3,u4,z\n0,9,1,2,3,4,9\n0.5,9,5,6,7,8,9\n";
        let c = OpenLoopConfig {
            columns: Some(["t", "u1", "u2", "u3", "u4"].map(String::from).to_vec()),
            ..cfg(PlaybackCommand::Wrench, Interpolation::Hold)
        };
        let mut p = parse(text, &c).expect("parses");
        p.sample(0.6);
        assert_eq!(p.row, vec![5.0, 6.0, 7.0, 8.0]);
        let c = OpenLoopConfig {
            columns: Some(["t", "u1", "u2", "u3", "u5"].map(String::from).to_vec()),
            ..c
        };
        let err = parse(text, &c).expect_err("fails").to_string();
        assert!(err.starts_with("test.csv:1:") && err.contains("`u5`"), "{err}");
    }

    /// Each malformed file gives an error naming the file and the line.
    #[test]
    fn bad_files_name_file_and_line() {
        let rotors = cfg(PlaybackCommand::RotorSpeeds, Interpolation::Linear);
        let cases = [
            ("time_s,w1,w2,w3\n0,1,2,3\n", "test.csv:1:", "4 rotors"),
            (
                "# c\ntime_s,w1,w2,w3,w4\n0,1,2,3,4\n0.1,1,NaN,3,4\n",
                "test.csv:4:",
                "not a finite number",
            ),
            (
                "time_s,w1,w2,w3,w4\n0,1,2,3,4\n0.1,1,2,3,4\n0.1,1,2,3,4\n",
                "test.csv:4:",
                "does not increase",
            ),
            (
                "time_s,w1,w2,w3,w4\n0,1,2,3,4\n0.1,1,x,3,4\n",
                "test.csv:3:",
                "`x` in column `w2`",
            ),
            ("time_s,w1,w2,w3,w4\n0,1,2,3\n", "test.csv:2:", "4 fields"),
            ("time_s,w1,w2,w3,w4\n0,1,2,3,901\n", "test.csv:2:", "outside [0, 900]"),
            ("time_s,w1,w2,w3,w4\n", "test.csv:", "no rows"),
        ];
        for (text, at, what) in cases {
            let err = parse(text, &rotors).expect_err("must fail").to_string();
            assert!(err.starts_with(at) && err.contains(what), "{text:?}: {err}");
        }
        let wrench = cfg(PlaybackCommand::Wrench, Interpolation::Hold);
        let err = parse("t,u1,u2,u3,u4,u5\n", &wrench).expect_err("fails").to_string();
        assert!(err.contains("has 6 columns; expected 5"), "{err}");
        let missing = OpenLoopConfig {
            file: PathBuf::from("/nonexistent/quadsim/commands.csv"),
            ..wrench
        };
        let err = OpenLoop::new(&missing, &x_quad(), CONTROL_DT)
            .expect_err("fails")
            .to_string();
        assert!(
            err.starts_with("/nonexistent/quadsim/commands.csv: cannot read"),
            "{err}"
        );
        let err = OpenLoop::new(&OpenLoopConfig::default(), &x_quad(), CONTROL_DT).expect_err("fails");
        assert!(err.to_string().contains("open_loop.file"), "{err}");
    }
}
