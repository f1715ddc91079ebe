//! Axis ranges robust to a few outlier samples, and tick formats chosen by the range.

/// Fraction of the samples each tail of a robust range may leave outside (0.5 %: the range
/// holds at least 99 % of the samples).
pub const TAIL: f64 = 0.005;
/// Margin added on each side of a range, as a fraction of its span.
const MARGIN: f64 = 0.06;
/// The full range is kept when it is at most this many times the robust span (nothing would
/// be gained by clipping).
const KEEP_FULL: f64 = 1.5;
/// Ticks per axis plotters aims at.
pub const TICKS: usize = 8;

/// A y-range from the samples: the [`TAIL`] and 1 - [`TAIL`] quantiles of the finite values,
/// or their full range when that is at most `KEEP_FULL` times wider, widened by a margin.
/// Constant data is padded by 10 % (at least 1e-3); no data gives -1..1.
pub fn robust_range(values: &[f64]) -> (f64, f64) {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (-1.0, 1.0);
    }
    v.sort_by(f64::total_cmp);
    let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    let (min, max) = (v[0], v[v.len() - 1]);
    let (lo, hi) = (q(TAIL), q(1.0 - TAIL));
    let (lo, hi) = if hi <= lo || max - min <= KEEP_FULL * (hi - lo) {
        (min, max)
    } else {
        (lo, hi)
    };
    padded(lo, hi, MARGIN)
}

/// The full range of the values (no margin); no finite value gives 0..1.
pub fn full_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if lo > hi { (0.0, 1.0) } else { padded(lo, hi, 0.0) }
}

/// `lo..hi` widened by `margin` of its span; an empty span is padded by 10 % (at least 1e-3).
fn padded(lo: f64, hi: f64, margin: f64) -> (f64, f64) {
    let pad = if hi > lo {
        (hi - lo) * margin
    } else {
        (0.1 * lo.abs()).max(1e-3)
    };
    (lo - pad, hi + pad)
}

/// How the ticks of an axis are written: (value - `offset`) / 10^`exponent` with `decimals`
/// decimals; the axis label names the offset and the scaled unit (`z - 1 [1e-7 m]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickFormat {
    /// Subtracted from every tick value (0: none); used when the span is below 1e-3 of the
    /// values' magnitude, so that `1.00000030` becomes `3.0` on a `z - 1 [1e-7 m]` axis.
    pub offset: f64,
    /// Decimals of the offset as written in the label.
    offset_decimals: usize,
    /// Power of ten the tick values are given in (0: plain).
    pub exponent: i32,
    /// Decimals of each tick label.
    pub decimals: usize,
}

/// Floor of log10 of `m` (0 for zero or non-finite), with a relative tolerance of 1e-9 so
/// that 1e-5 computed as 9.99999999e-6 is of magnitude -5.
fn magnitude(m: f64) -> i32 {
    if m > 0.0 && m.is_finite() {
        (m * (1.0 + 1e-9)).log10().floor() as i32
    } else {
        0
    }
}

/// The coarsest round number within 5 spans of the middle of `lo..hi`, with its decimals.
fn round_offset(lo: f64, hi: f64) -> (f64, usize) {
    let (mid, span) = (0.5 * (lo + hi), hi - lo);
    let mut p = magnitude(mid.abs());
    loop {
        let unit = 10f64.powi(p);
        let off = (mid / unit).round() * unit;
        if (mid - off).abs() <= 5.0 * span || p < -15 {
            return (off, (-p).max(0) as usize);
        }
        p -= 1;
    }
}

impl TickFormat {
    /// The format of an axis over `lo..hi`: an offset when the span is below 1e-3 of the
    /// magnitude; values plain when their largest magnitude (after the offset) is within
    /// [1e-2, 1e5), otherwise scaled by its power of ten; decimals enough to tell about
    /// [`TICKS`] ticks apart.
    pub fn for_range(lo: f64, hi: f64) -> Self {
        let m = lo.abs().max(hi.abs());
        let (offset, offset_decimals) = if hi > lo && hi - lo < 1e-3 * m {
            round_offset(lo, hi)
        } else {
            (0.0, 0)
        };
        let (lo, hi) = (lo - offset, hi - offset);
        let e = magnitude(lo.abs().max(hi.abs()));
        let exponent = if (-2..5).contains(&e) { 0 } else { e };
        let span = (hi - lo) / 10f64.powi(exponent);
        let decimals = if span > 0.0 && span.is_finite() {
            (-(span / TICKS as f64).log10().floor()).clamp(0.0, 9.0) as usize
        } else {
            1
        };
        Self {
            offset,
            offset_decimals,
            exponent,
            decimals,
        }
    }

    /// The label of the tick at `v`, without the sign of a rounded zero ("-0.0").
    pub fn label(&self, v: f64) -> String {
        let decimals = self.decimals;
        let s = format!("{:.decimals$}", (v - self.offset) / 10f64.powi(self.exponent));
        match s.strip_prefix('-') {
            Some(abs) if abs.bytes().all(|b| b == b'0' || b == b'.') => abs.to_string(),
            _ => s,
        }
    }

    /// The axis label of quantity `name` in `unit`: `roll [deg]`, `roll [1e-5 deg]` when the
    /// ticks are scaled, `z - 1 [1e-7 m]` with an offset.
    pub fn axis_label(&self, name: &str, unit: &str) -> String {
        let unit = if self.exponent == 0 {
            unit.to_string()
        } else {
            format!("1e{} {unit}", self.exponent)
        };
        if self.offset == 0.0 {
            format!("{name} [{unit}]")
        } else {
            let (sign, off) = if self.offset < 0.0 {
                ('+', -self.offset)
            } else {
                ('-', self.offset)
            };
            let off = format!("{off:.0$}", self.offset_decimals);
            let off = if off.contains('.') {
                off.trim_end_matches('0').trim_end_matches('.')
            } else {
                &off
            };
            format!("{name} {sign} {off} [{unit}]")
        }
    }

    /// Longest tick label over `lo..hi`, in characters.
    pub fn widest(&self, lo: f64, hi: f64) -> usize {
        (0..=TICKS)
            .map(|k| self.label(lo + (hi - lo) * k as f64 / TICKS as f64).chars().count())
            .max()
            .unwrap_or(1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robust_range_excludes_a_spike_and_holds_99_percent() {
        // A unit sine with a 20-sample spike to 15 (the eq. (39) transient in roll, deg).
        let mut v: Vec<f64> = (0..10_000).map(|k| (k as f64 * 0.01).sin()).collect();
        for s in &mut v[4000..4020] {
            *s = 15.0;
        }
        v[7000] = -40.0;
        let (lo, hi) = robust_range(&v);
        assert!(hi < 15.0 && lo > -40.0, "{lo}..{hi}");
        let inside = v.iter().filter(|x| (lo..=hi).contains(x)).count();
        assert!(inside as f64 >= 0.99 * v.len() as f64, "{inside} of {}", v.len());
        // The sine itself sets the range: about -1..1 with the margin.
        assert!((hi - 1.0).abs() < 0.2 && (lo + 1.0).abs() < 0.2, "{lo}..{hi}");
    }

    #[test]
    fn robust_range_keeps_a_range_the_data_spans() {
        // A step 0 -> 1 (x reference): nothing is an outlier, the full range stays.
        let v: Vec<f64> = (0..1000).map(|k| if k < 100 { 0.0 } else { 1.0 }).collect();
        let (lo, hi) = robust_range(&v);
        assert!(lo < 0.0 && hi > 1.0, "{lo}..{hi}");
        assert_eq!(robust_range(&[]), (-1.0, 1.0));
        let (lo, hi) = robust_range(&[2.0, 2.0, f64::NAN]);
        assert!(lo < 2.0 && hi > 2.0);
    }

    #[test]
    fn tick_formats_follow_the_range() {
        let tiny = TickFormat::for_range(-2.0e-7, 2.0e-7);
        assert_eq!(tiny.exponent, -7);
        assert_eq!(tiny.label(2.0e-7), "2.0");
        assert_eq!(tiny.axis_label("roll", "rad"), "roll [1e-7 rad]");
        let unit = TickFormat::for_range(0.997, 1.003);
        assert_eq!(unit.exponent, 0);
        assert_eq!(unit.label(1.0005), "1.0005");
        let deg = TickFormat::for_range(-14.0, 4.0);
        assert_eq!((deg.exponent, deg.label(-10.0).as_str()), (0, "-10"));
        assert_eq!(TickFormat::for_range(-0.02, 0.18).label(-1e-9), "0.00");
        assert!(tiny.widest(-2.0e-7, 2.0e-7) <= 4);
        // z after the 1 m step: offset 1, the rest in 1e-7 m.
        let z = TickFormat::for_range(0.9999997, 1.0000003);
        assert_eq!(z.axis_label("z", "m"), "z - 1 [1e-7 m]");
        assert_eq!(z.label(1.0000002), "2.0");
        let yaw = TickFormat::for_range(4.99999, 5.00001);
        assert_eq!(yaw.axis_label("yaw", "deg"), "yaw - 5 [1e-5 deg]");
        let near = TickFormat::for_range(0.9964995, 0.9965005);
        assert_eq!(near.axis_label("x", "m"), "x - 0.9965 [1e-7 m]");
    }
}
