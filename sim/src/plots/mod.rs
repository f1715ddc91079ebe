//! PNG figures of runs, after the paper's Figs. 4–12, drawn with `plotters` on a bitmap.
//!
//! Text uses the embedded DejaVu Sans font (registered once as `sans-serif`), so no system
//! fonts are needed. Lines are decimated to at most 4000 points. The first series (the
//! proposed controller in `repro`) is drawn solid and on top, the others dashed under it; the
//! legend sits in a strip under the title, outside the data. Y-ranges come from the signals'
//! quantiles ([`axis::robust_range`]), so a short transient does not flatten the rest: samples
//! beyond the range are clipped, marked with a triangle at the edge and counted in the chart's
//! caption. With [`Marks`] the fault onsets of the scenario are drawn as labelled vertical
//! lines and each panel gets a zoom panel on the RMSE window beside it.

use std::fmt::Display;
use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use crate::error::Error;
use crate::log::Recording;
use crate::scenario::{PlantKind, Scenario};

pub mod axis;
mod clip;
mod draw;
mod onsets;

use draw::{Dash, Line, Panel, figure};
pub use onsets::{Marks, Onset, fault_onsets};

/// The only font family used.
pub(crate) const FONT: &str = "sans-serif";
/// DejaVu Sans, registered as [`FONT`].
const FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
/// Most points drawn per line (every k-th row is kept).
const MAX_POINTS: usize = 4000;
/// Series colours, in order: blue, red, green, orange, purple, teal.
const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 90, 200),
    RGBColor(210, 30, 30),
    RGBColor(0, 150, 60),
    RGBColor(230, 130, 0),
    RGBColor(140, 50, 170),
    RGBColor(0, 160, 170),
];
/// Radians to degrees.
const DEG: f64 = 180.0 / std::f64::consts::PI;
/// Legend rank of the first per-run reference line (after every run and the shared reference).
const REFERENCE_RANK: usize = 100;

/// One controller's run, for figures that overlay controllers.
pub struct Series<'a> {
    /// Legend label, e.g. the controller's name.
    pub label: &'a str,
    /// The run's log.
    pub recording: &'a Recording,
}

/// What a figure drew besides its lines.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Drawn {
    /// Times of the fault-onset lines drawn, s, ascending, each once.
    pub onsets_s: Vec<f64>,
    /// Samples left outside the y-ranges (over every chart, zoom charts included).
    pub clipped_samples: usize,
}

/// Figure size (px) for a grid of `(rows, columns)` panels, wider when each has a zoom panel.
fn size(grid: (usize, usize), marks: &Marks) -> (u32, u32) {
    let zoom = marks.zoom_s.is_some();
    let width = match (grid.1, zoom) {
        (1, false) => 1200,
        (1, true) => 1500,
        (c, false) => 700 * c as u32,
        (c, true) => 950 * c as u32,
    };
    let height = match (grid.0, zoom) {
        (r, false) if r >= 3 => 900,
        (r, true) if r >= 3 => 1000,
        (_, false) => 800,
        (_, true) => 850,
    };
    (width, height)
}

/// The line of the `i`-th run: the first solid and drawn last (on top), the others dashed.
fn run_line(i: usize, label: &str, points: Vec<(f64, f64)>) -> Line {
    Line {
        label: label.to_string(),
        points,
        colour: colour(i),
        width: 2,
        dash: if i == 0 { Dash::Solid } else { Dash::Dashed },
        rank: i,
    }
}

/// The lines of every run of `name`, the first run last (on top).
fn run_lines(runs: &[Series<'_>], name: &str, scale: f64, path: &Path) -> Result<Vec<Line>, Error> {
    let mut lines = Vec::new();
    for (i, run) in runs.iter().enumerate().rev() {
        lines.push(run_line(i, run.label, trace(run.recording, name, scale, path)?));
    }
    Ok(lines)
}

/// A figure title's description of a run: the scenario, the airframe file (rigid, fast plant) or
/// `paper plant`, and the seed: `sensor_fault (paper plant, seed 0)`.
pub fn scenario_title(sc: &Scenario) -> String {
    match &sc.airframe {
        Some(a) if matches!(sc.plant.kind, PlantKind::Rigid | PlantKind::Fast) => format!(
            "{} ({}, seed {})",
            sc.name,
            a.file_name()
                .map_or_else(|| a.display().to_string(), |f| f.to_string_lossy().into_owned()),
            sc.seed
        ),
        _ => format!("{} (paper plant, seed {})", sc.name, sc.seed),
    }
}

/// A colour mixed halfway with white.
fn light(c: RGBColor) -> RGBColor {
    let mix = |v: u8| ((u16::from(v) + 255) / 2) as u8;
    RGBColor(mix(c.0), mix(c.1), mix(c.2))
}

/// [`tracking_with`] without marks (no onsets, no zoom panels).
pub fn tracking(path: &Path, title: &str, runs: &[Series<'_>]) -> Result<Drawn, Error> {
    tracking_with(path, title, runs, &Marks::default())
}

/// Figs. 4, 6, 9: true position (x, y, z, left column, in m) and attitude (roll, pitch, yaw,
/// right column, in degrees) of each run against time, with the reference.
///
/// The x, y, z and yaw references are drawn once, from the first run, thin and dashed on top;
/// the roll and pitch references are computed by each controller, so each run's own is drawn
/// (light, dotted, under the runs).
pub fn tracking_with(path: &Path, title: &str, runs: &[Series<'_>], marks: &Marks) -> Result<Drawn, Error> {
    // Row-major order of the 3x2 grid: x | roll, y | pitch, z | yaw.
    const STATES: [(&str, &str, f64); 6] = [
        ("x", "m", 1.0),
        ("roll", "deg", DEG),
        ("y", "m", 1.0),
        ("pitch", "deg", DEG),
        ("z", "m", 1.0),
        ("yaw", "deg", DEG),
    ];
    let mut panels = Vec::new();
    for (name, unit, scale) in STATES {
        let ref_name = format!("ref_{name}");
        let per_run = matches!(name, "roll" | "pitch") && runs.len() > 1;
        let mut lines = Vec::new();
        if per_run {
            for (i, run) in runs.iter().enumerate().rev() {
                lines.push(Line {
                    label: format!("reference ({})", run.label),
                    points: trace(run.recording, &ref_name, scale, path)?,
                    colour: light(colour(i)),
                    width: 2,
                    dash: Dash::Dotted,
                    rank: REFERENCE_RANK + i,
                });
            }
        }
        lines.extend(run_lines(runs, name, scale, path)?);
        if let (false, Some(run)) = (per_run, runs.first()) {
            lines.push(Line {
                label: "reference".to_string(),
                points: trace(run.recording, &ref_name, scale, path)?,
                colour: BLACK,
                width: 1,
                dash: Dash::Dashed,
                rank: REFERENCE_RANK - 1,
            });
        }
        panels.push(Panel { name, unit, lines });
    }
    figure(path, title, size((3, 2), marks), (3, 2), &panels, marks)
}

/// [`inputs_with`] without marks.
pub fn inputs(path: &Path, title: &str, runs: &[Series<'_>]) -> Result<Drawn, Error> {
    inputs_with(path, title, runs, &Marks::default())
}

/// Figs. 5, 7, 10: applied inputs U1 (N) and U2, U3, U4 (N m) of each run against time (2x2 grid).
pub fn inputs_with(path: &Path, title: &str, runs: &[Series<'_>], marks: &Marks) -> Result<Drawn, Error> {
    const INPUTS: [(&str, &str); 4] = [("U1", "N"), ("U2", "N m"), ("U3", "N m"), ("U4", "N m")];
    let mut panels = Vec::new();
    for (name, unit) in INPUTS {
        panels.push(Panel {
            name,
            unit,
            lines: run_lines(runs, name, 1.0, path)?,
        });
    }
    figure(path, title, size((2, 2), marks), (2, 2), &panels, marks)
}

/// Figs. 8, 11: sensor-fault estimates `f_s_hat_p`, `f_s_hat_r` against the true faults
/// `fault_f_s_p`, `fault_f_s_r` (two stacked panels, rad/s).
pub fn sensor_faults(path: &Path, title: &str, run: &Recording, marks: &Marks) -> Result<Drawn, Error> {
    let faults = [
        ("fault_f_s_p", "f_s_hat_p", "f_s,p", "rad/s"),
        ("fault_f_s_r", "f_s_hat_r", "f_s,r", "rad/s"),
    ];
    estimates(path, title, run, faults, marks)
}

/// Fig. 12: actuator-fault estimates `u_a_hat_z` (m/s^2) and `u_a_hat_pitch` (N m) against the
/// true faults `fault_u_a_z`, `fault_u_a_pitch` (two stacked panels).
pub fn actuator_faults(path: &Path, title: &str, run: &Recording, marks: &Marks) -> Result<Drawn, Error> {
    let faults = [
        ("fault_u_a_z", "u_a_hat_z", "u_a,z", "m/s^2"),
        ("fault_u_a_pitch", "u_a_hat_pitch", "u_a,pitch", "N m"),
    ];
    estimates(path, title, run, faults, marks)
}

/// Two stacked panels of (true fault column, estimate column, name, unit).
fn estimates(
    path: &Path,
    title: &str,
    run: &Recording,
    faults: [(&str, &str, &str, &str); 2],
    marks: &Marks,
) -> Result<Drawn, Error> {
    let mut panels = Vec::new();
    for (truth, estimate, name, unit) in faults {
        let lines = vec![
            Line {
                label: "estimate".to_string(),
                points: trace(run, estimate, 1.0, path)?,
                colour: PALETTE[1],
                width: 2,
                dash: Dash::Solid,
                rank: 0,
            },
            Line {
                label: "true fault".to_string(),
                points: trace(run, truth, 1.0, path)?,
                colour: BLACK,
                width: 2,
                dash: Dash::Dashed,
                rank: 1,
            },
        ];
        panels.push(Panel { name, unit, lines });
    }
    figure(path, title, size((2, 1), marks), (2, 1), &panels, marks)
}

/// Colour of the `i`-th series.
pub(crate) fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Maps any drawing error to [`Error::Plot`] for `path`.
fn fail<E: Display>(path: &Path) -> impl Fn(E) -> Error + '_ {
    move |e| Error::Plot {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// `(t, column * scale)` points of a recording, non-finite values skipped. Long recordings are
/// decimated to at most [`MAX_POINTS`] buckets of consecutive rows, each giving its smallest
/// and its largest value in time order: extremes survive and a limit cycle whose period
/// divides the bucket length is not aliased into a smooth line.
fn trace(rec: &Recording, name: &str, scale: f64, path: &Path) -> Result<Vec<(f64, f64)>, Error> {
    let column = |name: &str| {
        rec.column(name)
            .ok_or_else(|| fail(path)(format!("the recording has no column `{name}`")))
    };
    let (t, y) = (column("t")?, column(name)?);
    let points: Vec<(f64, f64)> = t
        .iter()
        .zip(&y)
        .map(|(&t, &y)| (t, y * scale))
        .filter(|(t, y)| t.is_finite() && y.is_finite())
        .collect();
    Ok(decimate(&points, MAX_POINTS))
}

/// At most `buckets` min/max pairs of `points` (see [`trace`]); short inputs are returned as
/// they are.
pub(super) fn decimate(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if points.len() <= 2 * buckets {
        return points.to_vec();
    }
    let k = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets);
    for chunk in points.chunks(k) {
        let by_y = |a: &&(f64, f64), b: &&(f64, f64)| a.1.total_cmp(&b.1);
        let (Some(lo), Some(hi)) = (chunk.iter().min_by(by_y), chunk.iter().max_by(by_y)) else {
            continue;
        };
        if lo.0 <= hi.0 {
            out.extend([*lo, *hi]);
        } else {
            out.extend([*hi, *lo]);
        }
    }
    out
}

/// Registers the embedded font, once.
pub(crate) fn register_fonts(path: &Path) -> Result<(), Error> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    if *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()) {
        Ok(())
    } else {
        Err(fail(path)("the embedded font DejaVuSans.ttf is invalid"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every column the figures read, with a few seconds of smooth, noisy and constant data.
    fn synthetic(phase: f64) -> Recording {
        let names = [
            "t[s]",
            "x[m]",
            "y[m]",
            "z[m]",
            "roll[rad]",
            "pitch[rad]",
            "yaw[rad]",
            "ref_x[m]",
            "ref_y[m]",
            "ref_z[m]",
            "ref_roll[rad]",
            "ref_pitch[rad]",
            "ref_yaw[rad]",
            "U1[N]",
            "U2[N m]",
            "U3[N m]",
            "U4[N m]",
            "fault_f_s_p[rad/s]",
            "fault_f_s_r[rad/s]",
            "fault_u_a_z[m/s^2]",
            "fault_u_a_pitch[N m]",
            "f_s_hat_p[rad/s]",
            "f_s_hat_r[rad/s]",
            "u_a_hat_z[m/s^2]",
            "u_a_hat_pitch[N m]",
        ];
        let mut rec = Recording::new(names.iter().map(|s| s.to_string()).collect());
        for k in 0..6000 {
            let t = k as f64 * 0.0025;
            let s = (t + phase).sin();
            let noise = ((k * 7919) % 101) as f64 / 101.0 - 0.5;
            let step = if t > 5.0 { 1.0 } else { 0.0 };
            let lag = 1.0 - (-(t - 5.0).max(0.0) * 3.0).exp();
            rec.push(&[
                t,
                s,
                s * 0.5,
                1.0 + 0.1 * s,
                0.05 * s,
                0.04 * s,
                0.0,
                (t).sin(),
                0.5 * t.sin(),
                1.0,
                0.05 * t.sin(),
                0.04 * t.sin(),
                0.0,
                9.81 + noise,
                0.01 * noise,
                0.02 * s,
                0.0,
                0.2 * step,
                0.1 * (t * 0.5).sin(),
                -2.0 * step,
                0.0,
                0.2 * lag + 0.01 * noise,
                0.1 * (t * 0.5).sin() + 0.01 * noise,
                -2.0 * lag,
                0.0,
            ]);
        }
        rec
    }

    #[test]
    fn draws_all_figures() {
        let dir = std::env::temp_dir().join(format!(
            "quadsim-plots-{}-{:?}",
            std::process::id(),
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap_or_default()
                .as_nanos()
        ));
        let (a, b) = (synthetic(0.0), synthetic(0.3));
        let runs = [
            Series {
                label: "proposed",
                recording: &a,
            },
            Series {
                label: "baseline",
                recording: &b,
            },
        ];
        let files = ["tracking.png", "inputs.png", "sensor_faults.png", "actuator_faults.png"].map(|f| dir.join(f));
        let marks = Marks {
            onsets: vec![
                Onset {
                    t_s: 5.0,
                    label: "gyro_p".into(),
                },
                Onset {
                    t_s: 99.0,
                    label: "after the run".into(),
                },
            ],
            zoom_s: Some([5.0, 15.0]),
        };
        tracking(&files[0], "Tracking", &runs).unwrap();
        let drawn = inputs_with(&files[1], "Inputs", &runs, &marks).unwrap();
        // Only the onset inside the run is drawn.
        assert_eq!(drawn.onsets_s, [5.0]);
        sensor_faults(&files[2], "Sensor faults", &a, &marks).unwrap();
        actuator_faults(&files[3], "Actuator faults", &a, &Marks::default()).unwrap();
        for f in &files {
            let len = std::fs::metadata(f).map(|m| m.len()).unwrap_or(0);
            assert!(len > 10_000, "{}: {len} bytes", f.display());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn onsets_drawn_are_the_schedules_and_a_spike_is_clipped() {
        let (sc, _) = crate::scenario::load("paper_actuator_sensor_fault", &[]).unwrap();
        let marks = Marks::of(&sc);
        // 100 s of a small signal with a 0.5 s spike 100 times larger (the eq. (39) transient).
        let mut rec = synthetic(0.0);
        let mut spiky = Recording::new(rec.columns().to_vec());
        let n = rec.len();
        for k in 0..n {
            let mut row = rec.row(k).to_vec();
            row[0] = k as f64 * 100.0 / n as f64;
            if (1000..1030).contains(&k) {
                row[4] = 5.0; // roll, rad
            }
            spiky.push(&row);
        }
        rec = spiky;
        let series = [Series {
            label: "proposed",
            recording: &rec,
        }];
        let path = std::env::temp_dir().join(format!("quadsim-plots-onsets-{}.png", std::process::id()));
        let drawn = tracking_with(&path, "Tracking", &series, &marks).unwrap();
        let schedule: Vec<f64> = fault_onsets(&sc.faults).iter().map(|o| o.t_s).collect();
        assert_eq!(drawn.onsets_s, schedule);
        assert_eq!(drawn.onsets_s, [40.0, 60.0, 80.0]);
        assert!(drawn.clipped_samples > 0, "{drawn:?}");
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn decimation_keeps_extremes_and_does_not_alias() {
        // A 10-sample limit cycle of 40,000 samples, decimated into 4000 buckets of 10: a
        // pick of every 10th sample would be a constant line.
        let points: Vec<(f64, f64)> = (0..40_000).map(|k| (k as f64, (k % 10) as f64)).collect();
        let d = decimate(&points, 4000);
        assert!(d.len() <= 8000);
        let (lo, hi) = d
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), p| (lo.min(p.1), hi.max(p.1)));
        assert_eq!((lo, hi), (0.0, 9.0));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "time order");
        assert_eq!(decimate(&points[..100], 4000).len(), 100);
    }

    #[test]
    fn missing_column_is_an_error() {
        let mut rec = Recording::new(vec!["t[s]".into(), "x[m]".into()]);
        rec.push(&[0.0, 1.0]);
        let path = std::env::temp_dir().join("quadsim-plots-missing.png");
        match sensor_faults(&path, "Sensor faults", &rec, &Marks::default()) {
            Err(Error::Plot { reason, .. }) => assert!(reason.contains("f_s_hat_p"), "{reason}"),
            other => panic!("expected a plot error, got {other:?}"),
        }
        assert!(!path.exists());
    }
}
