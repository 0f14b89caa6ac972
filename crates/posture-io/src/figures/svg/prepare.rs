//! A panel's drawable data: the runs of consecutive drawable points of each series and of
//! its band, thinned to at most [`MAX_DRAWN_POINTS`] points per line.

use posture_study::reproduce::figure::Panel;

/// Most points drawn per line (pairs of min and max per bucket of samples).
pub const MAX_DRAWN_POINTS: usize = 4000;

/// Whether `v` can be drawn on an axis (finite, and positive on a logarithmic one).
pub(super) fn drawable(v: f64, log: bool) -> bool {
    v.is_finite() && (!log || v > 0.0)
}

/// A panel's drawable data: per series, the runs of consecutive drawable points, and of
/// drawable band points `(x, low, high)`.
pub(super) struct Prepared {
    pub(super) lines: Vec<Vec<Vec<(f64, f64)>>>,
    pub(super) bands: Vec<Vec<Vec<(f64, f64, f64)>>>,
}

impl Prepared {
    pub(super) fn of(p: &Panel) -> Self {
        let (xl, yl) = (p.x_log, p.y_log);
        let lines =
            p.series
                .iter()
                .map(|s| {
                    let mut runs =
                        runs(s.x.iter().zip(&s.y).map(|(&x, &y)| {
                            (drawable(x, xl) && drawable(y, yl)).then_some((x, y))
                        }));
                    // A closed outline goes back to its first point (when it is drawn unbroken).
                    if s.closed && runs.len() == 1 {
                        let run = &mut runs[0];
                        if run.len() > 2 && run.first() != run.last() {
                            run.push(run[0]);
                        }
                    }
                    runs
                })
                .collect();
        let bands = p
            .series
            .iter()
            .map(|s| match (&s.low, &s.high) {
                (Some(lo), Some(hi)) => {
                    runs(s.x.iter().zip(lo.iter().zip(hi)).map(|(&x, (&l, &h))| {
                        (drawable(x, xl) && drawable(l, yl) && drawable(h, yl)).then_some((
                            x,
                            l.min(h),
                            l.max(h),
                        ))
                    }))
                }
                _ => Vec::new(),
            })
            .collect();
        Self { lines, bands }
    }

    pub(super) fn has_data(&self) -> bool {
        self.lines.iter().flatten().any(|r| !r.is_empty())
            || self.bands.iter().flatten().any(|r| !r.is_empty())
    }

    /// Every point drawn, band edges included (for the legend's corner).
    pub(super) fn points(&self) -> Vec<(f64, f64)> {
        let mut pts: Vec<(f64, f64)> = self.lines.iter().flatten().flatten().copied().collect();
        for &(x, l, h) in self.bands.iter().flatten().flatten() {
            pts.extend([(x, l), (x, h)]);
        }
        pts
    }

    /// Every drawn x and y (band edges included).
    pub(super) fn values(&self) -> (Vec<f64>, Vec<f64>) {
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for &(x, y) in self.lines.iter().flatten().flatten() {
            xs.push(x);
            ys.push(y);
        }
        for &(x, l, h) in self.bands.iter().flatten().flatten() {
            xs.push(x);
            ys.extend([l, h]);
        }
        (xs, ys)
    }
}

/// Consecutive `Some` items, as runs.
pub(super) fn runs<T>(items: impl Iterator<Item = Option<T>>) -> Vec<Vec<T>> {
    let mut out: Vec<Vec<T>> = Vec::new();
    let mut cur: Vec<T> = Vec::new();
    for it in items {
        match it {
            Some(v) => cur.push(v),
            None if !cur.is_empty() => out.push(std::mem::take(&mut cur)),
            None => {}
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// A line's points, at most about [`MAX_DRAWN_POINTS`]: a time course (x never decreasing)
/// as its min/max [`envelope`] (every extreme kept, so it looks like the full series); a
/// path in a plane (x going back and forth, such as a COP path) as every k-th point, its
/// last kept (a closed outline stays closed).
pub(super) fn thinned(run: &[(f64, f64)]) -> Vec<(f64, f64)> {
    if run.len() <= MAX_DRAWN_POINTS {
        return run.to_vec();
    }
    if run.windows(2).all(|w| w[0].0 <= w[1].0) {
        let (xs, ys): (Vec<f64>, Vec<f64>) = run.iter().copied().unzip();
        return envelope(&xs, &ys);
    }
    let stride = run.len().div_ceil(MAX_DRAWN_POINTS);
    let mut out: Vec<(f64, f64)> = run.iter().step_by(stride).copied().collect();
    if !(run.len() - 1).is_multiple_of(stride) {
        out.push(run[run.len() - 1]);
    }
    out
}

/// Min/max envelope of a series, at most [`MAX_DRAWN_POINTS`] points, in time order.
pub fn envelope(xs: &[f64], ys: &[f64]) -> Vec<(f64, f64)> {
    let n = xs.len().min(ys.len());
    if n <= MAX_DRAWN_POINTS {
        return xs.iter().copied().zip(ys.iter().copied()).take(n).collect();
    }
    let bucket = n.div_ceil(MAX_DRAWN_POINTS / 2);
    let mut out = Vec::with_capacity(MAX_DRAWN_POINTS + 2);
    let mut start = 0;
    while start < n {
        let end = (start + bucket).min(n);
        let (mut lo, mut hi) = (start, start);
        for i in start..end {
            if ys[i] < ys[lo] {
                lo = i;
            }
            if ys[i] > ys[hi] {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push((xs[a], ys[a]));
        if b != a {
            out.push((xs[b], ys[b]));
        }
        start = end;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_keeps_extremes_and_order() {
        let n = 100_000;
        let xs: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let mut ys: Vec<f64> = (0..n).map(|i| ((i * 7919) % 1000) as f64).collect();
        ys[54_321] = -5000.0;
        let e = envelope(&xs, &ys);
        assert!(e.len() <= MAX_DRAWN_POINTS + 2);
        assert!(e.windows(2).all(|w| w[0].0 < w[1].0));
        assert!(e.iter().any(|p| p.1 == -5000.0));
        assert!(e.iter().any(|p| p.1 == 999.0));
        let short = envelope(&xs[..10], &ys[..10]);
        assert_eq!(short.len(), 10);
    }

    #[test]
    fn a_path_is_thinned_by_stride_and_keeps_its_ends() {
        // A spiral of 10 001 points: x goes back and forth.
        let path: Vec<(f64, f64)> = (0..=10_000)
            .map(|i| {
                let t = i as f64 * 0.01;
                (t.cos() * t, t.sin() * t)
            })
            .collect();
        let thin = thinned(&path);
        assert!(thin.len() <= MAX_DRAWN_POINTS + 1, "{}", thin.len());
        assert_eq!(thin[0], path[0]);
        assert_eq!(thin[thin.len() - 1], path[path.len() - 1]);
        // Every kept point is one of the path's, in order.
        let mut at = 0;
        for p in &thin {
            at += path[at..]
                .iter()
                .position(|q| q == p)
                .expect("a point of the path");
        }
        // A time course is thinned by its envelope instead.
        let course: Vec<(f64, f64)> = (0..10_000).map(|i| (i as f64, (i % 7) as f64)).collect();
        let e = thinned(&course);
        assert!(e.iter().any(|p| p.1 == 6.0) && e.iter().any(|p| p.1 == 0.0));
        assert!(e.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn runs_break_at_gaps() {
        let r = runs([Some(1), None, Some(2), Some(3), None].into_iter());
        assert_eq!(r, vec![vec![1], vec![2, 3]]);
    }
}
