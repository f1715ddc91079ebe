//! Clipping of polylines to a panel's data box, with the excursions beyond its y-range.

/// A polyline clipped to `[x0, x1] x [y0, y1]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Clipped {
    /// The visible pieces, each a polyline inside the box.
    pub pieces: Vec<Vec<(f64, f64)>>,
    /// Time of the extreme sample of each run of samples above `y1` (x inside the box).
    pub above: Vec<f64>,
    /// Likewise below `y0`.
    pub below: Vec<f64>,
    /// Samples inside the x-range but outside the y-range.
    pub outside: usize,
}

/// The part of segment `a`-`b` inside the box (Liang-Barsky), if any.
fn segment(a: (f64, f64), b: (f64, f64), (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> Option<[(f64, f64); 2]> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - x0), (dx, x1 - a.0), (-dy, a.1 - y0), (dy, y1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some([(a.0 + t0 * dx, a.1 + t0 * dy), (a.0 + t1 * dx, a.1 + t1 * dy)])
}

/// Clips `points` (in time order) to the box.
pub fn clip(points: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64)) -> Clipped {
    let mut out = Clipped::default();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for w in points.windows(2) {
        match segment(w[0], w[1], xr, yr) {
            // A segment that only touches the box adds nothing.
            Some([p, q]) if p == q => {}
            Some([p, q]) => {
                if current.last() != Some(&p) {
                    if current.len() > 1 {
                        out.pieces.push(std::mem::take(&mut current));
                    }
                    current.clear();
                    current.push(p);
                }
                current.push(q);
            }
            None => {
                if current.len() > 1 {
                    out.pieces.push(std::mem::take(&mut current));
                }
                current.clear();
            }
        }
    }
    if current.len() > 1 {
        out.pieces.push(current);
    }
    if points.len() == 1 && segment(points[0], points[0], xr, yr).is_some() {
        out.pieces.push(vec![points[0]; 2]);
    }
    // Runs of samples beyond the y-range: (side, time of the extreme, extreme value).
    let mut run: Option<(bool, f64, f64)> = None;
    let close = |run: &mut Option<(bool, f64, f64)>, out: &mut Clipped| {
        if let Some((up, t, _)) = run.take() {
            if up { out.above.push(t) } else { out.below.push(t) }
        }
    };
    for &(t, y) in points.iter().filter(|(t, _)| (xr.0..=xr.1).contains(t)) {
        let side = if y > yr.1 {
            Some(true)
        } else if y < yr.0 {
            Some(false)
        } else {
            None
        };
        match (side, &mut run) {
            (None, _) => close(&mut run, &mut out),
            (Some(up), Some((r_up, r_t, r_v))) if *r_up == up => {
                if (up && y > *r_v) || (!up && y < *r_v) {
                    (*r_t, *r_v) = (t, y);
                }
            }
            (Some(up), _) => {
                close(&mut run, &mut out);
                run = Some((up, t, y));
            }
        }
        out.outside += usize::from(side.is_some());
    }
    close(&mut run, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spike_is_cut_at_the_edge_and_reported() {
        let points: Vec<(f64, f64)> = (0..10)
            .map(|k| (k as f64, if (4..6).contains(&k) { 10.0 + k as f64 } else { 0.0 }))
            .collect();
        let c = clip(&points, (0.0, 9.0), (-1.0, 1.0));
        assert_eq!(c.pieces.len(), 2);
        assert_eq!(c.above, [5.0]);
        assert!(c.below.is_empty());
        assert_eq!(c.outside, 2);
        for p in c.pieces.iter().flatten() {
            assert!((-1.0..=1.0).contains(&p.1) && (0.0..=9.0).contains(&p.0), "{p:?}");
        }
        // The pieces end where the line crosses y = 1.
        assert!((c.pieces[0].last().unwrap().1 - 1.0).abs() < 1e-12);
        // The x-range cuts too: only t in [2, 3] is kept.
        let c = clip(&points, (2.0, 3.0), (-1.0, 1.0));
        assert_eq!(c.pieces, [vec![(2.0, 0.0), (3.0, 0.0)]]);
        assert_eq!(c.outside, 0);
    }
}
