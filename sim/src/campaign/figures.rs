//! The figures of a campaign report (PNG, plotters): the success rate (share of runs that
//! completed) of each controller against each numeric axis, and box plots of a tracking RMSE
//! per controller over the completed runs.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::CampaignError;
use super::merge::Table;
use crate::plots::{FONT, colour, register_fonts};

/// Axes with at most this many distinct values get one bin per value; others 10 equal bins.
const MAX_DISTINCT: usize = 12;
/// Bins of a continuous axis.
const BINS: usize = 10;

/// One bin of an axis: its range and, per controller, (runs, completed runs).
#[derive(Debug, Clone, PartialEq)]
pub struct Bin {
    /// Lower edge (the value itself for a discrete axis).
    pub lo: f64,
    /// Upper edge.
    pub hi: f64,
    /// Per controller (table order): runs in the bin, and how many completed.
    pub counts: Vec<(u64, u64)>,
    /// Log-spaced (of a log-uniform axis).
    pub log: bool,
}

impl Bin {
    /// Centre of the bin (geometric for a log-spaced bin).
    pub fn centre(&self) -> f64 {
        if self.log {
            (self.lo * self.hi).sqrt()
        } else {
            0.5 * (self.lo + self.hi)
        }
    }
}

/// The success counts of every controller against numeric axis `axis`.
pub fn success_by_axis(t: &Table, axis: usize) -> Vec<Bin> {
    let values: Vec<(f64, usize, bool)> = t
        .rows
        .iter()
        .filter_map(|r| {
            let c = t.info.controllers.iter().position(|c| *c == r.controller)?;
            Some((t.axis_value(r, axis)?, c, r.status == "completed"))
        })
        .collect();
    let mut distinct: Vec<f64> = values.iter().map(|v| v.0).collect();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    let n = t.info.controllers.len();
    let info = &t.info.axes[axis];
    let discrete = info.range.is_none() && distinct.len() <= MAX_DISTINCT;
    // Continuous axes: 10 bins over the drawn range (log-spaced for log-uniform draws).
    let (lo, hi) = info.range.map_or_else(
        || {
            (
                distinct.first().copied().unwrap_or(0.0),
                distinct.last().copied().unwrap_or(1.0),
            )
        },
        |[lo, hi]| (lo, hi),
    );
    let log = info.log && lo > 0.0;
    let (to, from) = if log {
        (f64::ln as fn(f64) -> f64, f64::exp as fn(f64) -> f64)
    } else {
        ((|x| x) as fn(f64) -> f64, (|x| x) as fn(f64) -> f64)
    };
    let (a, w) = (to(lo), (to(hi) - to(lo)) / BINS as f64);
    let mut bins: Vec<Bin> = if discrete {
        distinct
            .iter()
            .map(|&v| Bin {
                lo: v,
                hi: v,
                counts: vec![(0, 0); n],
                log: false,
            })
            .collect()
    } else {
        (0..BINS)
            .map(|k| Bin {
                lo: from(a + k as f64 * w),
                hi: from(a + (k + 1) as f64 * w),
                counts: vec![(0, 0); n],
                log,
            })
            .collect()
    };
    for (v, c, ok) in values {
        let k = if discrete {
            bins.iter().position(|b| b.lo == v).unwrap_or(0)
        } else if w > 0.0 {
            (((to(v) - a) / w).max(0.0) as usize).min(BINS - 1)
        } else {
            0
        };
        bins[k].counts[c].0 += 1;
        bins[k].counts[c].1 += u64::from(ok);
    }
    bins
}

/// The RMSE metric of the box plots: `rmse_position_m` when kept, else the first `rmse_*`.
pub fn box_metric(t: &Table) -> Option<&str> {
    t.info
        .metrics
        .iter()
        .find(|m| *m == "rmse_position_m")
        .or_else(|| t.info.metrics.iter().find(|m| m.starts_with("rmse")))
        .map(String::as_str)
}

/// Quartiles and whiskers (1.5 IQR, clipped to the data) of sorted values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoxStats {
    /// Lower whisker.
    pub low: f64,
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Upper whisker.
    pub high: f64,
}

/// Quantile `p` of sorted values (linear interpolation between order statistics).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    let x = p * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    if i + 1 < sorted.len() {
        sorted[i] * (1.0 - f) + sorted[i + 1] * f
    } else {
        sorted[i]
    }
}

/// Box statistics of sorted, non-empty values.
pub fn box_stats(sorted: &[f64]) -> BoxStats {
    let (q1, median, q3) = (quantile(sorted, 0.25), quantile(sorted, 0.5), quantile(sorted, 0.75));
    let iqr = q3 - q1;
    let low = sorted.iter().copied().find(|&v| v >= q1 - 1.5 * iqr).unwrap_or(q1);
    let high = sorted
        .iter()
        .rev()
        .copied()
        .find(|&v| v <= q3 + 1.5 * iqr)
        .unwrap_or(q3);
    BoxStats {
        low,
        q1,
        median,
        q3,
        high,
    }
}

/// The completed runs' values of metric `name`, per controller, sorted.
pub fn metric_by_controller(t: &Table, name: &str) -> Vec<Vec<f64>> {
    let Some(m) = t.metric_index(name) else {
        return vec![Vec::new(); t.info.controllers.len()];
    };
    t.info
        .controllers
        .iter()
        .map(|c| {
            let mut v: Vec<f64> = t
                .rows
                .iter()
                .filter(|r| r.controller == *c && r.status == "completed")
                .filter_map(|r| r.metrics.get(m).copied().flatten())
                .collect();
            v.sort_by(f64::total_cmp);
            v
        })
        .collect()
}

/// A file-name-safe form of an axis key.
pub fn slug(key: &str) -> String {
    let s: String = key
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    s.split('_').filter(|p| !p.is_empty()).collect::<Vec<_>>().join("_")
}

fn fail<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> CampaignError + '_ {
    move |e| CampaignError::Data {
        path: path.to_path_buf(),
        reason: format!("cannot draw: {e}"),
    }
}

/// Draws every figure into `dir`; returns the files.
pub fn draw(t: &Table, dir: &Path) -> Result<Vec<PathBuf>, CampaignError> {
    std::fs::create_dir_all(dir).map_err(super::write_error(dir))?;
    register_fonts(dir).map_err(fail(dir))?;
    let mut files = Vec::new();
    for (i, a) in t.info.axes.iter().enumerate().filter(|(_, a)| a.numeric) {
        let path = dir.join(format!("success_{}.png", slug(&a.key)));
        success_figure(t, i, &path)?;
        files.push(path);
    }
    if let Some(m) = box_metric(t) {
        let path = dir.join(format!("box_{m}.png"));
        box_figure(t, m, &path)?;
        files.push(path);
    }
    Ok(files)
}

fn success_figure(t: &Table, axis: usize, path: &Path) -> Result<(), CampaignError> {
    let bins = success_by_axis(t, axis);
    let key = &t.info.axes[axis].key;
    let (lo, hi) = match (bins.first(), bins.last()) {
        (Some(a), Some(b)) if b.hi > a.lo => (a.lo, b.hi),
        (Some(a), _) => (a.lo - 0.5, a.lo + 0.5),
        _ => (0.0, 1.0),
    };
    let pad = 0.04 * (hi - lo);
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(fail(path))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{}: success rate against {key}", t.info.name), (FONT, 22))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(lo - pad..hi + pad, 0.0..105.0)
        .map_err(fail(path))?;
    chart
        .configure_mesh()
        .x_desc(key.as_str())
        .y_desc("runs completed [%]")
        .label_style((FONT, 15))
        .draw()
        .map_err(fail(path))?;
    for (c, name) in t.info.controllers.iter().enumerate() {
        let points: Vec<(f64, f64)> = bins
            .iter()
            .filter(|b| b.counts[c].0 > 0)
            .map(|b| (b.centre(), 100.0 * b.counts[c].1 as f64 / b.counts[c].0 as f64))
            .collect();
        let col = colour(c);
        // Earlier controllers draw wider, so equal curves stay visible one inside the other.
        let width = 2 + 3 * (t.info.controllers.len() - 1 - c) as u32;
        chart
            .draw_series(LineSeries::new(points.clone(), col.stroke_width(width)))
            .map_err(fail(path))?
            .label(name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(width)));
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, width + 2, col.filled())))
            .map_err(fail(path))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 15))
        .draw()
        .map_err(fail(path))?;
    root.present().map_err(fail(path))
}

fn box_figure(t: &Table, metric: &str, path: &Path) -> Result<(), CampaignError> {
    let data = metric_by_controller(t, metric);
    // Log10 of the values (floored at 1e-12): RMSEs spread over decades.
    let logs: Vec<Vec<f64>> = data
        .iter()
        .map(|v| v.iter().map(|x| x.max(1e-12).log10()).collect())
        .collect();
    let all = logs.iter().flatten().copied();
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let (lo, hi) = if lo <= hi {
        (lo.floor(), hi.ceil().max(lo.floor() + 1.0))
    } else {
        (-3.0, 0.0)
    };
    let n = t.info.controllers.len();
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(fail(path))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("{}: {metric} of the completed runs", t.info.name), (FONT, 22))
        .margin(14)
        .x_label_area_size(20)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.6..n as f64 - 0.4, lo - 0.25..hi)
        .map_err(fail(path))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_desc(format!("{metric} (log scale)"))
        .y_label_formatter(&|y| format!("{:.0e}", 10f64.powf(*y)))
        .label_style((FONT, 15))
        .draw()
        .map_err(fail(path))?;
    for (c, v) in logs.iter().enumerate() {
        let x = c as f64;
        let col = colour(c);
        let label = format!("{} (n = {})", t.info.controllers[c], v.len());
        chart
            .draw_series(std::iter::once(Text::new(label, (x - 0.3, lo - 0.1), (FONT, 16))))
            .map_err(fail(path))?;
        if v.is_empty() {
            continue;
        }
        let s = box_stats(v);
        let w = 0.25;
        let elements: Vec<PathElement<(f64, f64)>> = vec![
            PathElement::new(vec![(x, s.low), (x, s.q1)], col.stroke_width(2)),
            PathElement::new(vec![(x, s.q3), (x, s.high)], col.stroke_width(2)),
            PathElement::new(vec![(x - w / 2.0, s.low), (x + w / 2.0, s.low)], col.stroke_width(2)),
            PathElement::new(vec![(x - w / 2.0, s.high), (x + w / 2.0, s.high)], col.stroke_width(2)),
            PathElement::new(vec![(x - w, s.median), (x + w, s.median)], BLACK.stroke_width(3)),
        ];
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(x - w, s.q1), (x + w, s.q3)],
                col.mix(0.35).filled(),
            )))
            .map_err(fail(path))?;
        chart.draw_series(elements).map_err(fail(path))?;
        let outliers = v.iter().filter(|&&y| y < s.low || y > s.high);
        chart
            .draw_series(outliers.map(|&y| Circle::new((x, y), 3, col.stroke_width(1))))
            .map_err(fail(path))?;
    }
    root.present().map_err(fail(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quartiles_of_known_data() {
        let v: Vec<f64> = (1..=9).map(f64::from).collect();
        let s = box_stats(&v);
        assert_eq!((s.q1, s.median, s.q3), (3.0, 5.0, 7.0));
        assert_eq!((s.low, s.high), (1.0, 9.0));
        let mut w = v.clone();
        w.push(100.0);
        let s = box_stats(&w);
        assert_eq!(s.high, 9.0, "100 lies past 1.5 IQR");
        assert_eq!(
            slug("faults.rotor[0].effect.fraction"),
            "faults_rotor_0_effect_fraction"
        );
    }
}
