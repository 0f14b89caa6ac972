//! The Collins-De Luca two-region fit of a stabilogram diffusion function.

use serde::{Deserialize, Serialize};

use crate::error::{check_finite_opt, check_series, invalid, Result};
use crate::sdf::SdfCurve;

/// Default minimum number of fitted SDF points on each side of the critical point.
pub const DEFAULT_MIN_POINTS_PER_REGION: usize = 3;

/// A straight line `msd = intercept_mm2 + slope_mm2_s * Δt` over `[start_s, end_s]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FittedLine {
    /// Slope, mm²/s.
    pub slope_mm2_s: f64,
    /// Value at `Δt = 0`, mm² (an extrapolation for the long-term line).
    pub intercept_mm2: f64,
    /// First lag of the region, s.
    pub start_s: f64,
    /// Last lag of the region, s.
    pub end_s: f64,
}

impl FittedLine {
    /// The line's value at lag `t_s` (s), mm².
    pub fn value_at(&self, t_s: f64) -> f64 {
        self.intercept_mm2 + self.slope_mm2_s * t_s
    }
}

/// The Collins-De Luca two-region description of an SDF: a short-term and a long-term straight
/// line that meet at the critical point. See [`fit_sdf`] for the fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SdfFit {
    /// Critical time `Δt_c`, s: where the two lines meet (the free breakpoint).
    pub critical_time_s: f64,
    /// Fitted SDF value at the critical time, mm².
    pub critical_msd_mm2: f64,
    /// Short-term diffusion coefficient `D_s = slope_short / 2`, mm²/s (one-dimensional
    /// `<Δx²> = 2 D Δt`, as Collins & De Luca define it).
    pub d_short_mm2_s: f64,
    /// Long-term diffusion coefficient `D_l = slope_long / 2`, mm²/s.
    pub d_long_mm2_s: f64,
    /// The short-term line, from the first fitted lag to the critical time.
    pub short_term: FittedLine,
    /// The long-term line, from the critical time to the last fitted lag.
    pub long_term: FittedLine,
    /// Residual sum of squares of the fit, mm⁴.
    pub sse_mm4: f64,
    /// Number of SDF points used in the fit.
    pub n_points: usize,
}

/// Options of [`fit_sdf`]. `Default` gives: lags from the first non-zero lag to the last,
/// breakpoint anywhere that leaves [`DEFAULT_MIN_POINTS_PER_REGION`] points on each side.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SdfFitOptions {
    /// Smallest lag included in the fit, s. `None`: the first lag `> 0`, so the point
    /// `Δt = 0` (where the SDF is 0 by construction) is excluded: it is not forced through the
    /// origin, because measurement noise adds a step `2 σ²` to every lag `> 0` but not to lag 0.
    /// `Some(0.0)` includes the origin.
    pub fit_min_lag_s: Option<f64>,
    /// Largest lag included in the fit, s. `None`: the curve's last lag.
    pub fit_max_lag_s: Option<f64>,
    /// Smallest allowed critical time, s. `None`: no bound beyond `min_points_per_region`.
    pub breakpoint_min_s: Option<f64>,
    /// Largest allowed critical time, s. `None`: no bound beyond `min_points_per_region`.
    pub breakpoint_max_s: Option<f64>,
    /// Minimum number of fitted points with `Δt <= Δt_c` and with `Δt >= Δt_c` (at least 2).
    pub min_points_per_region: usize,
}

impl Default for SdfFitOptions {
    fn default() -> Self {
        Self {
            fit_min_lag_s: None,
            fit_max_lag_s: None,
            breakpoint_min_s: None,
            breakpoint_max_s: None,
            min_points_per_region: DEFAULT_MIN_POINTS_PER_REGION,
        }
    }
}

/// Fit the Collins-De Luca two-region model to an SDF.
///
/// **Model.** A continuous piecewise-linear function of the lag with one free breakpoint `Δt_c`
/// (the critical time): `msd = y_c + b_s (Δt - Δt_c)` for `Δt <= Δt_c` and
/// `msd = y_c + b_l (Δt - Δt_c)` for `Δt >= Δt_c`. The short-term and long-term lines therefore
/// meet at the critical point `(Δt_c, y_c)` by construction, and `D = b / 2`.
///
/// **Fit.** Ordinary least squares over the SDF points with lags in
/// `[fit_min_lag_s, fit_max_lag_s]` (default: all lags except `Δt = 0`), minimising the total
/// squared error over `y_c`, `b_s`, `b_l` **and** `Δt_c`, with `Δt_c` restricted to
/// `[breakpoint_min_s, breakpoint_max_s]` and to leave at least `min_points_per_region` points
/// with `Δt <= Δt_c` and with `Δt >= Δt_c`. The breakpoint is not restricted to the lag grid.
/// The minimum is found exactly (Hudson 1966, "Fitting segmented curves whose join points have
/// to be estimated", JASA 61): for each gap between consecutive lags `[t_p, t_{p+1}]` (clipped to
/// the allowed range) the optimum is either the two independent least-squares lines of the
/// points on each side, if they intersect inside the gap, or the continuous fit with the join
/// at one end of the gap. All candidates are scored in `O(1)` each from prefix sums (so the fit
/// costs `O(L)`), and the best is refitted directly from the points for accuracy. Ties (for
/// example a straight-line SDF) go to the earliest critical time.
///
/// # Errors
/// [`crate::MetricsError::InvalidParameter`] naming `lags_s` / `msd_mm2` (different lengths,
/// non-finite values, lags not strictly increasing), `min_points_per_region` (< 2),
/// `fit_min_lag_s`, `fit_max_lag_s`, `breakpoint_min_s`, `breakpoint_max_s` (non-finite, or a
/// range that leaves too few points or no admissible breakpoint).
pub fn fit_sdf(curve: &SdfCurve, options: &SdfFitOptions) -> Result<SdfFit> {
    let (t, y) = (&curve.lags_s, &curve.msd_mm2);
    check_curve(t, y)?;
    let m = options.min_points_per_region;
    if m < 2 {
        return Err(invalid("min_points_per_region", m, "an integer >= 2"));
    }
    check_finite_opt("fit_min_lag_s", options.fit_min_lag_s)?;
    check_finite_opt("fit_max_lag_s", options.fit_max_lag_s)?;
    check_finite_opt("breakpoint_min_s", options.breakpoint_min_s)?;
    check_finite_opt("breakpoint_max_s", options.breakpoint_max_s)?;

    // Fitted points: a contiguous index range because the lags increase.
    let lo = match options.fit_min_lag_s {
        None => t.iter().position(|&v| v > 0.0),
        Some(a) => t.iter().position(|&v| v >= a),
    }
    .unwrap_or(t.len());
    let hi_excl = match options.fit_max_lag_s {
        None => t.len(),
        Some(b) => t.iter().rposition(|&v| v <= b).map_or(0, |i| i + 1),
    };
    let n = hi_excl.saturating_sub(lo);
    if n < 2 * m {
        let (name, value) = match (options.fit_max_lag_s, options.fit_min_lag_s) {
            (Some(b), _) => ("fit_max_lag_s", b.to_string()),
            (None, Some(a)) => ("fit_min_lag_s", a.to_string()),
            (None, None) => ("lags_s", format!("a series of {} samples", t.len())),
        };
        return Err(invalid(
            name,
            value,
            format!(
                "a fit range holding at least 2 min_points_per_region = {} SDF points with lag > 0 by default (it holds {n})",
                2 * m
            ),
        ));
    }
    let ts = &t[lo..hi_excl];
    let ys = &y[lo..hi_excl];

    // Admissible breakpoints: at least m points on each closed side, and the user's range.
    let a = ts[m - 1].max(options.breakpoint_min_s.unwrap_or(f64::NEG_INFINITY));
    let b = ts[n - m].min(options.breakpoint_max_s.unwrap_or(f64::INFINITY));
    if a > b {
        // a > b needs a user bound: the lower one if it alone exceeds b, else the upper one.
        let (name, value) = match options.breakpoint_min_s {
            Some(bmin) if bmin > b => ("breakpoint_min_s", bmin),
            _ => ("breakpoint_max_s", options.breakpoint_max_s.unwrap_or(b)),
        };
        return Err(invalid(
            name,
            value,
            format!(
                "a breakpoint range that meets [{}, {}] s (the lags leaving {m} fitted points on each side), with breakpoint_min_s <= breakpoint_max_s",
                ts[m - 1],
                ts[n - m]
            ),
        ));
    }

    let best = best_candidate(ts, ys, m, a, b);
    Ok(refit(ts, ys, best))
}

/// Which continuous fit is optimal.
#[derive(Debug, Clone, Copy)]
enum Candidate {
    /// Join at `tc` with points `0..=p` on the short line and `p+1..` on the long line.
    Hinge { tc: f64, p: usize },
    /// Independent least-squares lines on `0..=p` and `p+1..`, meeting inside the gap.
    Independent { p: usize },
}

/// Running sums of `(1, u, u², v, uv, v²)` with `u = t - t_mean`, `v = y - y_mean`.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    n: f64,
    u: f64,
    uu: f64,
    v: f64,
    uv: f64,
    vv: f64,
}

impl Sums {
    fn minus(&self, o: &Sums) -> Sums {
        Sums {
            n: self.n - o.n,
            u: self.u - o.u,
            uu: self.uu - o.uu,
            v: self.v - o.v,
            uv: self.uv - o.uv,
            vv: self.vv - o.vv,
        }
    }

    /// Least-squares line of a segment: (mean u, mean v, slope, SSE).
    fn line(&self) -> (f64, f64, f64, f64) {
        let mu = self.u / self.n;
        let mv = self.v / self.n;
        let suu = self.uu - self.u * mu;
        let suv = self.uv - self.u * mv;
        let svv = self.vv - self.v * mv;
        let slope = suv / suu;
        (mu, mv, slope, (svv - slope * suv).max(0.0))
    }

    /// Moments of `w = u - uc` on this segment: (sum w, sum w², sum w v).
    fn shifted(&self, uc: f64) -> (f64, f64, f64) {
        (
            self.u - self.n * uc,
            self.uu - 2.0 * uc * self.u + self.n * uc * uc,
            self.uv - uc * self.v,
        )
    }
}

/// Solve the hinge normal equations for parameters `(c, b1, b2)` of
/// `v = c + b1 w` (left) / `c + b2 w` (right) given the segment moments of `w` and `v`.
/// Returns `(c, b1, b2)`. Needs `l2 > 0`, `r2 > 0` (at least two distinct lags each side).
fn solve_hinge(nt: f64, sv: f64, l: (f64, f64, f64), r: (f64, f64, f64)) -> (f64, f64, f64) {
    let (l1, l2, lv) = l;
    let (r1, r2, rv) = r;
    let den = nt - l1 * l1 / l2 - r1 * r1 / r2;
    let c = (sv - l1 * lv / l2 - r1 * rv / r2) / den;
    let b1 = (lv - l1 * c) / l2;
    let b2 = (rv - r1 * c) / r2;
    (c, b1, b2)
}

/// Score every candidate of Hudson's algorithm from prefix sums and return the best.
/// `[a, b]` is the admissible breakpoint range, non-empty and inside `[ts[m-1], ts[n-m]]`.
fn best_candidate(ts: &[f64], ys: &[f64], m: usize, a: f64, b: f64) -> Candidate {
    let n = ts.len();
    let tm = ts.iter().sum::<f64>() / n as f64;
    let ym = ys.iter().sum::<f64>() / n as f64;
    let mut prefix = Vec::with_capacity(n + 1);
    let mut s = Sums::default();
    prefix.push(s);
    for (&t, &y) in ts.iter().zip(ys) {
        let (u, v) = (t - tm, y - ym);
        s.n += 1.0;
        s.u += u;
        s.uu += u * u;
        s.v += v;
        s.uv += u * v;
        s.vv += v * v;
        prefix.push(s);
    }
    let total = prefix[n];

    let mut best: Option<(f64, Candidate)> = None;
    let mut consider = |sse: f64, c: Candidate| {
        if sse.is_finite() && best.is_none_or(|(s0, _)| sse < s0) {
            best = Some((sse, c));
        }
    };
    // Partition p: points 0..=p left, p+1..n right; gap [ts[p], ts[p+1]].
    for p in (m - 1)..(n - m) {
        let ga = ts[p].max(a);
        let gb = ts[p + 1].min(b);
        if ga > gb {
            continue;
        }
        let left = prefix[p + 1];
        let right = total.minus(&left);
        for tc in [ga, gb] {
            let uc = tc - tm;
            let (c, b1, b2) = solve_hinge(total.n, total.v, left.shifted(uc), right.shifted(uc));
            let sse = total.vv - c * total.v - b1 * left.shifted(uc).2 - b2 * right.shifted(uc).2;
            consider(sse.max(0.0), Candidate::Hinge { tc, p });
            if ga == gb {
                break;
            }
        }
        let (lu, lv, ls, lsse) = left.line();
        let (ru, rv, rs, rsse) = right.line();
        if ls != rs {
            // Intersection of v = lv + ls (u - lu) and v = rv + rs (u - ru), in t.
            let u_x = (rv - lv + ls * lu - rs * ru) / (ls - rs);
            let t_x = u_x + tm;
            if t_x >= ga && t_x <= gb {
                consider(lsse + rsse, Candidate::Independent { p });
            }
        }
    }
    // The loop always considers at least the hinge at `a` (the gap containing it is admissible).
    best.map_or(Candidate::Hinge { tc: a, p: m - 1 }, |(_, c)| c)
}

/// The checks both fits share: finite, equally long series with strictly increasing lags.
fn check_curve(t: &[f64], y: &[f64]) -> Result<()> {
    check_series("lags_s", t, 0, "lag in s")?;
    check_series("msd_mm2", y, 0, "mean squared displacement in mm²")?;
    if t.len() != y.len() {
        return Err(invalid(
            "msd_mm2",
            format!("a series of {} samples", y.len()),
            format!("as many samples as lags_s ({})", t.len()),
        ));
    }
    if let Some(i) = (1..t.len()).find(|&i| t[i] <= t[i - 1]) {
        return Err(invalid(
            format!("lags_s[{i}]"),
            t[i],
            format!(
                "strictly increasing lags (> lags_s[{}] = {})",
                i - 1,
                t[i - 1]
            ),
        ));
    }
    Ok(())
}

/// Two-pass least-squares line through `(ts, ys)`: (mean t, mean y, slope).
fn direct_line(ts: &[f64], ys: &[f64]) -> (f64, f64, f64) {
    let n = ts.len() as f64;
    let mt = ts.iter().sum::<f64>() / n;
    let my = ys.iter().sum::<f64>() / n;
    let (mut stt, mut sty) = (0.0, 0.0);
    for (&t, &y) in ts.iter().zip(ys) {
        stt += (t - mt) * (t - mt);
        sty += (t - mt) * (y - my);
    }
    (mt, my, sty / stt)
}

/// Refit the chosen candidate directly from the points and assemble the result.
fn refit(ts: &[f64], ys: &[f64], cand: Candidate) -> SdfFit {
    let n = ts.len();
    let (tc, yc, b1, b2) = match cand {
        Candidate::Independent { p } => {
            let (lt, ly, ls) = direct_line(&ts[..=p], &ys[..=p]);
            let (rt, ry, rs) = direct_line(&ts[p + 1..], &ys[p + 1..]);
            let tc = (ry - ly + ls * lt - rs * rt) / (ls - rs);
            (tc, ly + ls * (tc - lt), ls, rs)
        }
        Candidate::Hinge { tc, p } => {
            let ym = ys.iter().sum::<f64>() / n as f64;
            let moments = |tt: &[f64], yy: &[f64]| {
                tt.iter()
                    .zip(yy)
                    .fold((0.0, 0.0, 0.0), |(s1, s2, sv), (&t, &y)| {
                        let w = t - tc;
                        (s1 + w, s2 + w * w, sv + w * (y - ym))
                    })
            };
            let l = moments(&ts[..=p], &ys[..=p]);
            let r = moments(&ts[p + 1..], &ys[p + 1..]);
            let sv = ys.iter().map(|y| y - ym).sum::<f64>();
            let (c, b1, b2) = solve_hinge(n as f64, sv, l, r);
            (tc, c + ym, b1, b2)
        }
    };
    let sse = ts
        .iter()
        .zip(ys)
        .map(|(&t, &y)| {
            let f = if t <= tc {
                yc + b1 * (t - tc)
            } else {
                yc + b2 * (t - tc)
            };
            (y - f) * (y - f)
        })
        .sum();
    SdfFit {
        critical_time_s: tc,
        critical_msd_mm2: yc,
        d_short_mm2_s: b1 / 2.0,
        d_long_mm2_s: b2 / 2.0,
        short_term: FittedLine {
            slope_mm2_s: b1,
            intercept_mm2: yc - b1 * tc,
            start_s: ts[0],
            end_s: tc,
        },
        long_term: FittedLine {
            slope_mm2_s: b2,
            intercept_mm2: yc - b2 * tc,
            start_s: tc,
            end_s: ts[n - 1],
        },
        sse_mm4: sse,
        n_points: n,
    }
}

/// Upper end of the short-term region of [`SdfRegions::collins_de_luca`], s.
pub const CDL_SHORT_MAX_S: f64 = 1.0;
/// Lower end of the long-term region of [`SdfRegions::collins_de_luca`], s.
pub const CDL_LONG_MIN_S: f64 = 2.5;
/// Upper end of the long-term region of [`SdfRegions::collins_de_luca`], s (the papers' SDF
/// range; clipped to the curve's last lag).
pub const CDL_LONG_MAX_S: f64 = 10.0;

/// Fixed lag regions of the classic Collins & De Luca (1993) SDF analysis: one straight line
/// fitted to the short-term region, one to the long-term region, and the critical point where
/// they intersect. See [`fit_sdf_regions`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SdfRegions {
    /// Short-term region `(short_min_s, short_max_s]`, s (the lower end is exclusive, so the
    /// default 0 leaves out the point `Δt = 0` where the SDF is 0 by construction).
    pub short_min_s: f64,
    /// Upper end of the short-term region, s (inclusive).
    pub short_max_s: f64,
    /// Long-term region `[long_min_s, long_max_s]`, s, clipped to the curve's last lag.
    pub long_min_s: f64,
    /// Upper end of the long-term region, s.
    pub long_max_s: f64,
}

impl SdfRegions {
    /// The classic regions: short-term `(0, 1] s`, long-term `[2.5, 10] s`
    /// ([`CDL_SHORT_MAX_S`], [`CDL_LONG_MIN_S`], [`CDL_LONG_MAX_S`]).
    pub const fn collins_de_luca() -> Self {
        Self {
            short_min_s: 0.0,
            short_max_s: CDL_SHORT_MAX_S,
            long_min_s: CDL_LONG_MIN_S,
            long_max_s: CDL_LONG_MAX_S,
        }
    }
}

impl Default for SdfRegions {
    fn default() -> Self {
        Self::collins_de_luca()
    }
}

/// The project's one SDF fit procedure, used for simulated runs and recordings alike:
/// [`fit_sdf_regions`] with the classic Collins & De Luca regions.
///
/// # Errors
/// As [`fit_sdf_regions`].
pub fn fit_sdf_default(curve: &SdfCurve) -> Result<SdfFit> {
    fit_sdf_regions(curve, &SdfRegions::collins_de_luca())
}

/// Fit the Collins & De Luca (1993) two-region description of an SDF over fixed lag regions.
///
/// **Procedure.** On linear axes (mean squared displacement in mm² against lag in s), one
/// ordinary least-squares line through the SDF points with lags in the short-term region
/// `(short_min_s, short_max_s]` and another through those in the long-term region
/// `[long_min_s, long_max_s]`; the critical point is where the two lines intersect,
/// `Δt_c = (a_l - a_s) / (b_s - b_l)`, `y_c = a_s + b_s Δt_c`, and `D = b / 2` for each region.
/// This is the classic analysis (Collins & De Luca 1993, Exp. Brain Res. 95:308-318: short-term
/// up to about 1 s, long-term from about 2.5 s to 10 s). Unlike the free-breakpoint fit
/// [`fit_sdf`], the regions do not move with the curve, so the critical point is not pulled to
/// long lags by the noisy, often non-monotone long-lag part of a real recording's SDF: on the
/// 24 trials of subjects 1 and 12 in `data/bds` it lies between 0.5 and 3.2 s (the
/// free-breakpoint fit puts four young adults' eyes-open trials at 4.6 to 8.8 s; over all 120
/// bundled trials it lies in 0.33-3.5 s on 118, see posture-io's forceplate tests), and on
/// simulated runs with a clean plateau the two agree (0.98 against 0.89 s on the default
/// scenario, seed 0).
///
/// The lines of the result cover their fitted regions, each extended to the critical time when
/// that lies beyond the region (so that a figure draws them meeting); `sse_mm4` is the sum of
/// both regions' squared residuals and `n_points` their number of points.
///
/// # Errors
/// [`crate::MetricsError::InvalidParameter`] naming `lags_s` / `msd_mm2` (as [`fit_sdf`]), a region
/// bound (non-finite, negative, an empty or reversed region, the short-term region not before
/// the long-term one, or fewer than 2 SDF points in a region: for example a record too short
/// for lags of 2.5 s), or `msd_mm2` when the two lines are parallel or meet outside
/// `(0, last lag]`, where there is no critical point.
pub fn fit_sdf_regions(curve: &SdfCurve, regions: &SdfRegions) -> Result<SdfFit> {
    let (t, y) = (&curve.lags_s, &curve.msd_mm2);
    check_curve(t, y)?;
    let r = regions;
    for (name, v) in [
        ("short_min_s", r.short_min_s),
        ("short_max_s", r.short_max_s),
        ("long_min_s", r.long_min_s),
        ("long_max_s", r.long_max_s),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid(name, v, "a finite lag >= 0 s"));
        }
    }
    if r.short_max_s <= r.short_min_s {
        return Err(invalid(
            "short_max_s",
            r.short_max_s,
            format!("a lag > short_min_s = {} s", r.short_min_s),
        ));
    }
    if r.long_min_s < r.short_max_s {
        return Err(invalid(
            "long_min_s",
            r.long_min_s,
            format!(
                "a lag >= short_max_s = {} s (the regions must not overlap)",
                r.short_max_s
            ),
        ));
    }
    if r.long_max_s <= r.long_min_s {
        return Err(invalid(
            "long_max_s",
            r.long_max_s,
            format!("a lag > long_min_s = {} s", r.long_min_s),
        ));
    }
    // The lags are increasing, so each region is a contiguous index range. The same relative
    // slack as the lag grid (`10 s / 0.01 s` is exactly lag 1000) keeps grid points on the
    // bounds inside.
    let slack = |b: f64| b * 1e-9;
    let range = |lo_excl: Option<f64>, lo_incl: Option<f64>, hi: f64| {
        let start = t
            .iter()
            .position(|&v| match (lo_excl, lo_incl) {
                (Some(a), _) => v > a + slack(a),
                (None, Some(a)) => v >= a - slack(a),
                (None, None) => true,
            })
            .unwrap_or(t.len());
        let end = t
            .iter()
            .rposition(|&v| v <= hi + slack(hi))
            .map_or(0, |i| i + 1);
        start..end.max(start)
    };
    let short = range(Some(r.short_min_s), None, r.short_max_s);
    let long = range(None, Some(r.long_min_s), r.long_max_s);
    let last = t.last().copied().unwrap_or(0.0);
    for (name, value, idx) in [
        ("short_max_s", r.short_max_s, &short),
        ("long_min_s", r.long_min_s, &long),
    ] {
        if idx.len() < 2 {
            return Err(invalid(
                name,
                value,
                format!(
                    "a region holding at least 2 SDF points (it holds {}; the SDF's lags reach {last} s)",
                    idx.len()
                ),
            ));
        }
    }
    let (st, sy) = (&t[short.clone()], &y[short]);
    let (lt, ly) = (&t[long.clone()], &y[long]);
    let (ms_t, ms_y, bs) = direct_line(st, sy);
    let (ml_t, ml_y, bl) = direct_line(lt, ly);
    let (a_s, a_l) = (ms_y - bs * ms_t, ml_y - bl * ml_t);
    let tc = (a_l - a_s) / (bs - bl);
    if !(tc.is_finite() && tc > 0.0 && tc <= last) {
        return Err(invalid(
            "msd_mm2",
            format!(
                "an SDF whose short-term line (slope {bs:.4} mm²/s) and long-term line (slope {bl:.4} mm²/s) meet at Δt = {tc:.4} s"
            ),
            format!("lines that intersect in (0, {last}] s, where the critical point lies"),
        ));
    }
    let sse = |ts: &[f64], ys: &[f64], a: f64, b: f64| -> f64 {
        ts.iter()
            .zip(ys)
            .map(|(&t, &y)| (y - a - b * t).powi(2))
            .sum()
    };
    Ok(SdfFit {
        critical_time_s: tc,
        critical_msd_mm2: a_s + bs * tc,
        d_short_mm2_s: bs / 2.0,
        d_long_mm2_s: bl / 2.0,
        short_term: FittedLine {
            slope_mm2_s: bs,
            intercept_mm2: a_s,
            start_s: st[0],
            end_s: st[st.len() - 1].max(tc),
        },
        long_term: FittedLine {
            slope_mm2_s: bl,
            intercept_mm2: a_l,
            start_s: lt[0].min(tc),
            end_s: lt[lt.len() - 1],
        },
        sse_mm4: sse(st, sy, a_s, bs) + sse(lt, ly, a_l, bl),
        n_points: st.len() + lt.len(),
    })
}
