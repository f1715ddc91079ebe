//! Drawing of a figure: a title, a legend strip outside the data, and a grid of panels, each
//! with an optional zoom panel beside it; y-ranges from [`robust_range`], samples beyond them
//! clipped and marked with triangles at the edge, fault onsets as labelled vertical lines.

use std::path::Path;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::axis::{TICKS, TickFormat, full_range, robust_range};
use super::clip::{Clipped, clip};
use super::{Drawn, FONT, Marks, fail, register_fonts};
use crate::error::{Error, SimError};

/// Height of one row of the legend strip under the title, px.
const LEGEND_ROW_PX: u32 = 26;
/// Fraction of a panel's width given to the full-run chart when a zoom panel is beside it.
const FULL_FRACTION: f64 = 0.6;
/// Colour of the fault-onset lines and labels.
const ONSET: RGBColor = RGBColor(120, 120, 120);
/// Rows of onset labels above a chart (labels that would overlap move to the next row).
const LABEL_ROWS: usize = 2;
/// Height of one row of onset labels, px.
const LABEL_ROW_PX: i32 = 13;

/// How a line is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dash {
    /// Continuous.
    Solid,
    /// Long dashes.
    Dashed,
    /// Short dots.
    Dotted,
}

/// One line of a panel. Lines are drawn in order (the last on top); the legend lists them by
/// `rank`.
pub struct Line {
    /// Legend label.
    pub label: String,
    /// (t s, value) points in time order.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub colour: RGBColor,
    /// Stroke width, px.
    pub width: u32,
    /// Stroke pattern.
    pub dash: Dash,
    /// Legend order (smaller first).
    pub rank: usize,
}

/// One sub-plot: lines against time, with the quantity's name and unit for the y label.
pub struct Panel<'a> {
    /// Quantity (`roll`).
    pub name: &'a str,
    /// Unit (`deg`).
    pub unit: &'a str,
    /// Lines, in drawing order.
    pub lines: Vec<Line>,
}

type Area<'b> = DrawingArea<BitMapBackend<'b>, Shift>;

/// Draws a titled figure of `panels` in a `(rows, columns)` grid, row-major, into a PNG.
pub fn figure(
    path: &Path,
    title: &str,
    size: (u32, u32),
    grid: (usize, usize),
    panels: &[Panel<'_>],
    marks: &Marks,
) -> Result<Drawn, Error> {
    register_fonts(path)?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| SimError::Output {
            path: path.to_path_buf(),
            source,
        })?;
    }
    let mut pixels = vec![0u8; size.0 as usize * size.1 as usize * 3];
    let drawn = {
        let root = BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area();
        draw_figure(&root, path, title, grid, panels, marks)?
    };
    let png = encode_png(&pixels, size).map_err(fail(path))?;
    crate::output::write_atomic(path, &png)?;
    Ok(drawn)
}

/// `rgb` (rows of `size.0` RGB pixels) as a PNG: fast compression with adaptive filters, as
/// small as the default setting's files were before (0.5-1 MB for the paper figures) in a third
/// of its time; the default compression makes 5x smaller files for 150 ms more per run.
fn encode_png(rgb: &[u8], size: (u32, u32)) -> Result<Vec<u8>, image::ImageError> {
    use image::ImageEncoder;
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    let mut out = Vec::with_capacity(rgb.len() / 8);
    PngEncoder::new_with_quality(&mut out, CompressionType::Fast, FilterType::Adaptive).write_image(
        rgb,
        size.0,
        size.1,
        image::ColorType::Rgb8,
    )?;
    Ok(out)
}

/// Draws the figure onto `root` (see [`figure`]).
fn draw_figure(
    root: &DrawingArea<BitMapBackend<'_>, Shift>,
    path: &Path,
    title: &str,
    grid: (usize, usize),
    panels: &[Panel<'_>],
    marks: &Marks,
) -> Result<Drawn, Error> {
    root.fill(&WHITE).map_err(fail(path))?;
    let body = root.titled(title, (FONT, 26)).map_err(fail(path))?;
    let keys = legend_keys(panels, marks);
    let layout = legend_layout(&body, &keys, body.dim_in_pixel().0);
    let rows = layout.iter().map(|p| p.1).max().unwrap_or(0) as u32 + 1;
    let (strip, cells) = body.split_vertically(rows * LEGEND_ROW_PX + 8);
    let mut drawn = Drawn::default();
    for (area, p) in cells.split_evenly(grid).iter().zip(panels) {
        let full_x = full_range(p.lines.iter().flat_map(|l| l.points.iter().map(|q| q.0)));
        match marks.zoom_s {
            Some([a, b]) => {
                let w = area.dim_in_pixel().0;
                let (left, right) = area.split_horizontally((f64::from(w) * FULL_FRACTION) as u32);
                chart(root, &left, p, full_x, marks, String::new(), &mut drawn, path)?;
                let caption = format!("zoom: t in [{a}, {b}] s");
                chart(root, &right, p, (a, b), marks, caption, &mut drawn, path)?;
            }
            None => chart(root, area, p, full_x, marks, String::new(), &mut drawn, path)?,
        }
    }
    legend(&strip, &keys, &layout, drawn.clipped_samples > 0, path)?;
    root.present().map_err(fail(path))?;
    drawn.onsets_s.sort_by(f64::total_cmp);
    drawn.onsets_s.dedup();
    Ok(drawn)
}

/// One entry of the legend strip.
enum Key<'a> {
    /// A line label (its first line's style).
    Line(&'a Line),
    /// The fault-onset marker.
    Onset,
    /// The edge triangles of clipped samples.
    Clipped,
}

impl Key<'_> {
    fn label(&self) -> &str {
        match self {
            Key::Line(l) => &l.label,
            Key::Onset => "fault onset (scenario schedule)",
            Key::Clipped => "beyond the y-range",
        }
    }
}

/// Every distinct line label once, by rank, then the onset marker (when the figure has onsets)
/// and the edge markers (drawn only when some samples were clipped).
fn legend_keys<'a>(panels: &'a [Panel<'a>], marks: &Marks) -> Vec<Key<'a>> {
    let mut lines: Vec<&Line> = Vec::new();
    for l in panels.iter().flat_map(|p| &p.lines) {
        if !lines.iter().any(|k| k.label == l.label) {
            lines.push(l);
        }
    }
    lines.sort_by_key(|l| l.rank);
    let mut keys: Vec<Key<'a>> = lines.into_iter().map(Key::Line).collect();
    if !marks.onsets.is_empty() {
        keys.push(Key::Onset);
    }
    keys.push(Key::Clipped);
    keys
}

/// Legend text style.
fn legend_text() -> TextStyle<'static> {
    TextStyle::from((FONT, 15).into_font())
}

/// Position (x px, row) of each key in a strip `width` px wide, wrapping to a new row.
fn legend_layout(area: &Area<'_>, keys: &[Key<'_>], width: u32) -> Vec<(i32, i32)> {
    let text = legend_text();
    let (mut x, mut row) = (24, 0);
    keys.iter()
        .map(|k| {
            let w = area
                .estimate_text_size(k.label(), &text)
                .map_or(8 * k.label().len() as i32, |s| s.0 as i32)
                + 38;
            if x > 24 && x + w > width as i32 - 10 {
                (x, row) = (24, row + 1);
            }
            let at = (x, row);
            x += w + 28;
            at
        })
        .collect()
}

/// Draws the legend strip; the edge-marker key only when some samples were `clipped`.
fn legend(area: &Area<'_>, keys: &[Key<'_>], layout: &[(i32, i32)], clipped: bool, path: &Path) -> Result<(), Error> {
    let text = legend_text();
    for (k, &(x, row)) in keys.iter().zip(layout) {
        let y = LEGEND_ROW_PX as i32 / 2 + 4 + row * LEGEND_ROW_PX as i32;
        let drawn = match k {
            Key::Line(l) => {
                let style = l.colour.stroke_width(l.width);
                let pts = vec![(x, y), (x + 30, y)];
                match l.dash {
                    Dash::Solid => area.draw(&PathElement::new(pts, style)),
                    Dash::Dashed => area.draw(&DashedPathElement::new(pts, 9, 6, style)),
                    Dash::Dotted => area.draw(&DashedPathElement::new(pts, 2, 4, style)),
                }
            }
            Key::Onset => area.draw(&DashedPathElement::new(
                vec![(x + 15, y - 10), (x + 15, y + 10)],
                4,
                3,
                ONSET.stroke_width(1),
            )),
            Key::Clipped if !clipped => continue,
            Key::Clipped => {
                let up = Polygon::new(vec![(x + 8, y - 7), (x + 3, y + 5), (x + 13, y + 5)], BLACK.filled());
                let down = Polygon::new(vec![(x + 22, y + 5), (x + 17, y - 7), (x + 27, y - 7)], BLACK.filled());
                area.draw(&up).and_then(|_| area.draw(&down))
            }
        };
        drawn.map_err(fail(path))?;
        area.draw(&Text::new(k.label().to_string(), (x + 38, y - 8), text.clone()))
            .map_err(fail(path))?;
    }
    Ok(())
}

/// Draws one chart of panel `p` over the time range `xr` into `area`: axes, onset lines with
/// labels (on `root`, above the chart), the clipped lines and the edge markers.
#[allow(clippy::too_many_arguments)]
fn chart(
    root: &Area<'_>,
    area: &Area<'_>,
    p: &Panel<'_>,
    xr: (f64, f64),
    marks: &Marks,
    mut caption: String,
    drawn: &mut Drawn,
    path: &Path,
) -> Result<(), Error> {
    let in_x = |q: &&(f64, f64)| q.0 >= xr.0 && q.0 <= xr.1;
    let ys: Vec<f64> = p
        .lines
        .iter()
        .flat_map(|l| l.points.iter().filter(in_x).map(|q| q.1))
        .collect();
    let yr = robust_range(&ys);
    let (fy, fx) = (TickFormat::for_range(yr.0, yr.1), TickFormat::for_range(xr.0, xr.1));
    let clipped: Vec<Clipped> = p.lines.iter().map(|l| clip(&l.points, xr, yr)).collect();
    let outside: usize = clipped.iter().map(|c| c.outside).sum();
    drawn.clipped_samples += outside;
    if outside > 0 {
        let share = 100.0 * outside as f64 / ys.len().max(1) as f64;
        let note = format!("{share:.2} % of samples beyond the y-range");
        caption = if caption.is_empty() {
            note
        } else {
            format!("{caption}; {note}")
        };
    }
    let onsets: Vec<_> = marks.onsets.iter().filter(|o| o.t_s >= xr.0 && o.t_s <= xr.1).collect();
    let label_px = 9 * fy.widest(yr.0, yr.1) as u32 + 34;
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(10)
        .margin_top(if onsets.is_empty() {
            10
        } else {
            8 + LABEL_ROWS as u32 * LABEL_ROW_PX as u32
        })
        .x_label_area_size(42)
        .y_label_area_size(label_px);
    if !caption.is_empty() {
        builder.caption(caption, (FONT, 13));
    }
    let mut chart = builder.build_cartesian_2d(xr.0..xr.1, yr.0..yr.1).map_err(fail(path))?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(fy.axis_label(p.name, p.unit))
        .x_labels(10)
        .y_labels(TICKS)
        .x_label_formatter(&|v| fx.label(*v))
        .y_label_formatter(&|v| fy.label(*v))
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()
        .map_err(fail(path))?;

    let label_style = TextStyle::from((FONT, 12).into_font()).color(&ONSET);
    let top = area.get_base_pixel().1 + 4;
    let mut row_end = [i32::MIN; LABEL_ROWS];
    for o in onsets {
        chart
            .draw_series(DashedLineSeries::new(
                [(o.t_s, yr.0), (o.t_s, yr.1)],
                5,
                4,
                ONSET.stroke_width(1),
            ))
            .map_err(fail(path))?;
        let px = chart.backend_coord(&(o.t_s, yr.1)).0 + 3;
        let w = root
            .estimate_text_size(&o.label, &label_style)
            .map_or(7 * o.label.len() as i32, |s| s.0 as i32);
        if let Some(row) = (0..LABEL_ROWS).find(|&r| row_end[r] < px) {
            root.draw(&Text::new(
                o.label.clone(),
                (px, top + row as i32 * LABEL_ROW_PX),
                label_style.clone(),
            ))
            .map_err(fail(path))?;
            row_end[row] = px + w + 4;
        }
        drawn.onsets_s.push(o.t_s);
    }

    for (l, c) in p.lines.iter().zip(&clipped) {
        let style = l.colour.stroke_width(l.width);
        for piece in &c.pieces {
            // One bucket (its lowest and highest point) per pixel column the piece spans: more
            // points than that draw the same pixels over and over.
            let columns = match (piece.first(), piece.last()) {
                (Some(a), Some(b)) => (chart.backend_coord(b).0 - chart.backend_coord(a).0).unsigned_abs() as usize + 1,
                _ => 1,
            };
            let piece = &super::decimate(piece, columns);
            let points = piece.iter().copied();
            match l.dash {
                // One path per segment: plotters fills a wide path as one polygon whose joins
                // spike out of the chart where a noisy line turns back on itself.
                Dash::Solid => chart
                    .draw_series(piece.windows(2).map(|w| PathElement::new(vec![w[0], w[1]], style)))
                    .map(|_| ()),
                Dash::Dashed => chart
                    .draw_series(DashedLineSeries::new(points, 9, 6, style))
                    .map(|_| ()),
                Dash::Dotted => chart
                    .draw_series(DashedLineSeries::new(points, 2, 4, style))
                    .map(|_| ()),
            }
            .map_err(fail(path))?;
        }
    }
    // Edge markers last, on top; at most one per 1 % of the time axis and line.
    let gap = 0.01 * (xr.1 - xr.0);
    for (l, c) in p.lines.iter().zip(&clipped) {
        for (times, y, tri) in [
            (&c.above, yr.1, [(0, 0), (-5, 9), (5, 9)]),
            (&c.below, yr.0, [(0, 0), (-5, -9), (5, -9)]),
        ] {
            let mut last = f64::NEG_INFINITY;
            for &t in times {
                if t - last < gap {
                    continue;
                }
                last = t;
                let marker = EmptyElement::at((t, y)) + Polygon::new(tri.to_vec(), l.colour.filled());
                chart.draw_series(std::iter::once(marker)).map_err(fail(path))?;
            }
        }
    }
    Ok(())
}
