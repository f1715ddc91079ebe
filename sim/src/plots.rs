//! PNG figures of runs, after the paper's Figs. 4–12, drawn with `plotters` on a bitmap.
//!
//! Text uses the embedded DejaVu Sans font (registered once as `sans-serif`), so no system
//! fonts are needed. Lines are decimated to at most 4000 points.

use std::fmt::Display;
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};

use crate::error::SimError;
use crate::log::Recording;

/// The only font family used.
pub(crate) const FONT: &str = "sans-serif";
/// DejaVu Sans, registered as [`FONT`].
const FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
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

/// One controller's run, for figures that overlay controllers.
pub struct Series<'a> {
    /// Legend label, e.g. the controller's name.
    pub label: &'a str,
    /// The run's log.
    pub recording: &'a Recording,
}

/// Figs. 4, 6, 9: true position (x, y, z, left column, in m) and attitude (roll, pitch, yaw,
/// right column, in degrees) of each run against time, with the reference.
///
/// The x, y, z and yaw references are drawn once, from the first run; the roll and pitch
/// references are computed by each controller, so each run's own is drawn (thin, dashed).
pub fn tracking(path: &Path, title: &str, runs: &[Series<'_>]) -> Result<(), SimError> {
    // Row-major order of the 3x2 grid: x | roll, y | pitch, z | yaw.
    const STATES: [(&str, &str, f64); 6] = [
        ("x", "x [m]", 1.0),
        ("roll", "roll [deg]", DEG),
        ("y", "y [m]", 1.0),
        ("pitch", "pitch [deg]", DEG),
        ("z", "z [m]", 1.0),
        ("yaw", "yaw [deg]", DEG),
    ];
    let mut panels = Vec::new();
    for (name, ylabel, scale) in STATES {
        let mut lines = Vec::new();
        for (i, run) in runs.iter().enumerate() {
            let points = trace(run.recording, name, scale, path)?;
            lines.push(Line::solid(run.label, points, colour(i)));
        }
        let ref_name = format!("ref_{name}");
        let per_run = matches!(name, "roll" | "pitch") && runs.len() > 1;
        for (i, run) in runs.iter().enumerate().take(if per_run { runs.len() } else { 1 }) {
            let points = trace(run.recording, &ref_name, scale, path)?;
            lines.push(if per_run {
                Line::dashed(format!("reference ({})", run.label), points, colour(i), 1)
            } else {
                Line::dashed("reference", points, BLACK, 2)
            });
        }
        panels.push(Panel { ylabel, lines });
    }
    figure(path, title, (1400, 900), (3, 2), &panels)
}

/// Figs. 5, 7, 10: applied inputs U1 (N) and U2, U3, U4 (N m) of each run against time (2x2 grid).
pub fn inputs(path: &Path, title: &str, runs: &[Series<'_>]) -> Result<(), SimError> {
    const INPUTS: [(&str, &str); 4] = [
        ("U1", "U1 [N]"),
        ("U2", "U2 [N m]"),
        ("U3", "U3 [N m]"),
        ("U4", "U4 [N m]"),
    ];
    let mut panels = Vec::new();
    for (name, ylabel) in INPUTS {
        let mut lines = Vec::new();
        for (i, run) in runs.iter().enumerate() {
            lines.push(Line::solid(
                run.label,
                trace(run.recording, name, 1.0, path)?,
                colour(i),
            ));
        }
        panels.push(Panel { ylabel, lines });
    }
    figure(path, title, (1200, 800), (2, 2), &panels)
}

/// Figs. 8, 11: sensor-fault estimates `f_s_hat_p`, `f_s_hat_r` against the true faults
/// `fault_f_s_p`, `fault_f_s_r` (two stacked panels, rad/s).
pub fn sensor_faults(path: &Path, title: &str, run: &Recording) -> Result<(), SimError> {
    let faults = [
        ("fault_f_s_p", "f_s_hat_p", "f_s,p [rad/s]"),
        ("fault_f_s_r", "f_s_hat_r", "f_s,r [rad/s]"),
    ];
    estimates(path, title, run, faults)
}

/// Fig. 12: actuator-fault estimates `u_a_hat_z` (m/s^2) and `u_a_hat_pitch` (N m) against the
/// true faults `fault_u_a_z`, `fault_u_a_pitch` (two stacked panels).
pub fn actuator_faults(path: &Path, title: &str, run: &Recording) -> Result<(), SimError> {
    let faults = [
        ("fault_u_a_z", "u_a_hat_z", "u_a,z [m/s^2]"),
        ("fault_u_a_pitch", "u_a_hat_pitch", "u_a,pitch [N m]"),
    ];
    estimates(path, title, run, faults)
}

/// Two stacked panels of (true fault column, estimate column, y label).
fn estimates(path: &Path, title: &str, run: &Recording, faults: [(&str, &str, &str); 2]) -> Result<(), SimError> {
    let mut panels = Vec::new();
    for (truth, estimate, ylabel) in faults {
        let lines = vec![
            Line::solid("estimate", trace(run, estimate, 1.0, path)?, PALETTE[1]),
            Line::dashed("true fault", trace(run, truth, 1.0, path)?, BLACK, 2),
        ];
        panels.push(Panel { ylabel, lines });
    }
    figure(path, title, (1200, 800), (2, 1), &panels)
}

/// One line of a panel.
struct Line {
    label: String,
    points: Vec<(f64, f64)>,
    style: ShapeStyle,
    dashed: bool,
}

impl Line {
    fn solid(label: impl Into<String>, points: Vec<(f64, f64)>, colour: RGBColor) -> Self {
        let style = colour.stroke_width(2);
        Self {
            label: label.into(),
            points,
            style,
            dashed: false,
        }
    }

    fn dashed(label: impl Into<String>, points: Vec<(f64, f64)>, colour: RGBColor, width: u32) -> Self {
        let style = colour.stroke_width(width);
        Self {
            label: label.into(),
            points,
            style,
            dashed: true,
        }
    }
}

/// One sub-plot: lines against time.
struct Panel<'a> {
    ylabel: &'a str,
    lines: Vec<Line>,
}

/// Colour of the `i`-th series.
pub(crate) fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Maps any drawing error to [`SimError::Plot`] for `path`.
fn fail<E: Display>(path: &Path) -> impl Fn(E) -> SimError + '_ {
    move |e| SimError::Plot {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// `(t, column * scale)` points of a recording, every k-th row, non-finite values skipped.
fn trace(rec: &Recording, name: &str, scale: f64, path: &Path) -> Result<Vec<(f64, f64)>, SimError> {
    let column = |name: &str| {
        rec.column(name)
            .ok_or_else(|| fail(path)(format!("the recording has no column `{name}`")))
    };
    let (t, y) = (column("t")?, column(name)?);
    let step = t.len().div_ceil(MAX_POINTS).max(1);
    Ok(t.iter()
        .zip(&y)
        .step_by(step)
        .map(|(&t, &y)| (t, y * scale))
        .filter(|(t, y)| t.is_finite() && y.is_finite())
        .collect())
}

/// Range of the values, widened by `margin` of its span; constant data is padded by 10 % (at
/// least 1e-3), and no data gives -1..1.
fn range(values: impl Iterator<Item = f64>, margin: f64) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo {
        (hi - lo) * margin
    } else {
        (0.1 * lo.abs()).max(1e-3)
    };
    (lo - pad, hi + pad)
}

/// A tick label with this many decimals, without the sign of a rounded zero ("-0.0").
fn tick(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(abs) if abs.bytes().all(|b| b == b'0' || b == b'.') => abs.to_string(),
        _ => s,
    }
}

/// Registers the embedded font, once.
pub(crate) fn register_fonts(path: &Path) -> Result<(), SimError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    if *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()) {
        Ok(())
    } else {
        Err(fail(path)("the embedded font DejaVuSans.ttf is invalid"))
    }
}

/// Draws a titled figure of `panels` in a `(rows, columns)` grid, row-major, into a PNG.
fn figure(
    path: &Path,
    title: &str,
    size: (u32, u32),
    grid: (usize, usize),
    panels: &[Panel<'_>],
) -> Result<(), SimError> {
    register_fonts(path)?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| SimError::Output {
            path: path.to_path_buf(),
            source,
        })?;
    }
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(fail(path))?;
    let body = root.titled(title, (FONT, 28)).map_err(fail(path))?;
    for (area, p) in body.split_evenly(grid).iter().zip(panels) {
        panel(area, p, path)?;
    }
    root.present().map_err(fail(path))
}

/// Draws one panel's axes, lines and legend into `area`.
fn panel(area: &DrawingArea<BitMapBackend<'_>, Shift>, p: &Panel<'_>, path: &Path) -> Result<(), SimError> {
    let points = || p.lines.iter().flat_map(|l| l.points.iter());
    let (x0, x1) = range(points().map(|q| q.0), 0.0);
    let (y0, y1) = range(points().map(|q| q.1), 0.05);
    let decimals = (-((y1 - y0) / 10.0).log10().floor()).clamp(0.0, 9.0) as usize;
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(fail(path))?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(p.ylabel)
        .y_label_formatter(&|v| tick(*v, decimals))
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(fail(path))?;
    for l in &p.lines {
        let style = l.style;
        if l.dashed {
            chart
                .draw_series(DashedLineSeries::new(l.points.iter().copied(), 8, 5, style))
                .map_err(fail(path))?
                .label(l.label.as_str())
                .legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 24, y)], 8, 5, style));
        } else {
            chart
                // One path per segment: plotters fills a wide path as one polygon whose joins
                // spike out of the chart where a noisy line turns back on itself.
                .draw_series(l.points.windows(2).map(|w| PathElement::new(vec![w[0], w[1]], style)))
                .map_err(fail(path))?
                .label(l.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
        }
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(fail(path))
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
        tracking(&files[0], "Tracking", &runs).unwrap();
        inputs(&files[1], "Inputs", &runs).unwrap();
        sensor_faults(&files[2], "Sensor faults", &a).unwrap();
        actuator_faults(&files[3], "Actuator faults", &a).unwrap();
        for f in &files {
            let len = std::fs::metadata(f).map(|m| m.len()).unwrap_or(0);
            assert!(len > 10_000, "{}: {len} bytes", f.display());
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn missing_column_is_an_error() {
        let mut rec = Recording::new(vec!["t[s]".into(), "x[m]".into()]);
        rec.push(&[0.0, 1.0]);
        let path = std::env::temp_dir().join("quadsim-plots-missing.png");
        match sensor_faults(&path, "Sensor faults", &rec) {
            Err(SimError::Plot { reason, .. }) => assert!(reason.contains("f_s_hat_p"), "{reason}"),
            other => panic!("expected a plot error, got {other:?}"),
        }
        assert!(!path.exists());
    }
}
