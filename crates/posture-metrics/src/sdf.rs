//! The stabilogram diffusion function (Collins & De Luca 1993).

use serde::{Deserialize, Serialize};

use crate::error::{check_positive, check_series, invalid, whole_steps, Result};
use crate::MM_PER_M;
use posture_core::Cancel;

/// Default largest SDF lag, s (the first paper plots `Δt` from 0 to 10 s).
pub const DEFAULT_SDF_MAX_LAG_S: f64 = 10.0;

/// The project's one SDF lag policy: lags up to [`DEFAULT_SDF_MAX_LAG_S`] (10 s), but at most
/// half the record, `min(10 s, record_s / 2)`, so that every lag averages over at least half
/// of the record's pairs. Simulated runs, recordings and plots all use it.
pub fn max_lag_for_record(record_s: f64) -> f64 {
    DEFAULT_SDF_MAX_LAG_S.min(0.5 * record_s)
}

/// Samples per cache block in the SDF kernel: a block plus the largest usual lag window
/// (1000 samples) stays in the L1/L2 cache, so each lag re-reads cached data.
const SDF_BLOCK: usize = 4096;

/// A stabilogram diffusion function: mean squared COP displacement against time lag.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SdfCurve {
    /// Lags `Δt_m = m dt`, s, for `m = 0 .. L` (so `lags_s[0] = 0`).
    pub lags_s: Vec<f64>,
    /// `<(COP(t + Δt_m) - COP(t))^2>`, mm², same length as `lags_s` (`msd_mm2[0] = 0`).
    pub msd_mm2: Vec<f64>,
}

/// The stabilogram diffusion function of a COP series (Collins & De Luca 1993):
///
/// `SDF(Δt_m) = <(c_{k+m} - c_k)^2> = (1 / (N - m)) sum_{k=0}^{N-m-1} (c_{k+m} - c_k)^2`
///
/// for lags `m = 0 .. L`, `Δt_m = m dt`, where `L` is the largest `m` with `m dt <= max_lag_s`
/// (within a relative 1e-9, so `10 s / 0.01 s` gives exactly `L = 1000`). The average is over
/// **all** `N - m` overlapping pairs available at lag `m` (the time average of one record, which
/// stands in for the papers' ensemble mean); these pairs are not independent, and the number
/// of pairs shrinks with the lag, so the curve is noisier at long lags.
///
/// `cop_m`: COP samples, m, at interval `dt_s`; output in mm² with lags in s.
/// Use [`DEFAULT_SDF_MAX_LAG_S`] (10 s) for the first paper's range.
///
/// Computed directly from the differences (no cancellation, so a constant series gives exactly
/// zero and a large mean offset costs no accuracy), `O(N L)` operations, blocked over time so
/// that the data stay in cache and vectorised with independent partial sums: 0.08 s for
/// `N = 360000` (an hour at 100 Hz) and `L = 1000` in a release build.
///
/// # Errors
/// [`crate::MetricsError::InvalidParameter`] naming `dt` (not finite and > 0), `max_lag` (not
/// finite, less than one `dt`, or longer than the record, `(N - 1) dt`) or `cop` (fewer than 2
/// samples, or `cop[i]` non-finite).
pub fn stabilogram_diffusion(cop_m: &[f64], dt_s: f64, max_lag_s: f64) -> Result<SdfCurve> {
    stabilogram_diffusion_cancellable(cop_m, dt_s, max_lag_s, Cancel::NEVER)
}

/// [`stabilogram_diffusion`] that `cancel` stops: it is checked every `CANCEL_LAGS` lags of
/// each block of `SDF_BLOCK` samples, so a long record stops within milliseconds, with
/// [`crate::MetricsError::Interrupted`]. The curve is the same, bit for bit.
pub fn stabilogram_diffusion_cancellable(
    cop_m: &[f64],
    dt_s: f64,
    max_lag_s: f64,
    cancel: Cancel<'_>,
) -> Result<SdfCurve> {
    check_positive("dt", dt_s, "s")?;
    check_series("cop", cop_m, 2, "COP position in m")?;
    if !max_lag_s.is_finite() {
        return Err(invalid("max_lag", max_lag_s, "a finite lag in s"));
    }
    let n = cop_m.len();
    let record_s = (n - 1) as f64 * dt_s;
    let valid = || {
        format!("at least dt = {dt_s} s and at most the record length (N - 1) dt = {record_s} s (N = {n} samples)")
    };
    let steps = whole_steps(max_lag_s, dt_s);
    if steps < 1.0 || steps > (n - 1) as f64 {
        return Err(invalid("max_lag", max_lag_s, valid()));
    }
    let max_lag = steps as usize;
    let sums = squared_increment_sums(cop_m, max_lag, cancel)?;
    let scale = MM_PER_M * MM_PER_M;
    let msd_mm2 = sums
        .iter()
        .enumerate()
        .map(|(m, s)| {
            if m == 0 {
                0.0
            } else {
                s / (n - m) as f64 * scale
            }
        })
        .collect();
    let lags_s = (0..=max_lag).map(|m| m as f64 * dt_s).collect();
    Ok(SdfCurve { lags_s, msd_mm2 })
}

/// `sums[m] = sum_{k=0}^{N-m-1} (x_{k+m} - x_k)^2` for `m = 0 ..= max_lag` (`sums[0] = 0`).
/// Requires `1 <= max_lag <= x.len() - 1` (checked by the caller).
fn squared_increment_sums(x: &[f64], max_lag: usize, cancel: Cancel<'_>) -> Result<Vec<f64>> {
    let n = x.len();
    let mut sums = vec![0.0; max_lag + 1];
    let mut t0 = 0;
    while t0 < n {
        let t1 = (t0 + SDF_BLOCK).min(n);
        for (m, s) in sums.iter_mut().enumerate().skip(1) {
            if m % CANCEL_LAGS == 1 {
                cancel.check()?;
            }
            // Pairs (k, k + m) with k in [t0, min(t1, n - m)).
            let end = t1.min(n - m);
            if end <= t0 {
                break; // larger lags have no pairs starting in this block either
            }
            *s += sum_sq_diff(&x[t0..end], &x[t0 + m..end + m]);
        }
        t0 = t1;
    }
    Ok(sums)
}

/// The SDF checks its [`Cancel`] once per this many lags of a block (`SDF_BLOCK` samples):
/// at most `SDF_BLOCK x CANCEL_LAGS` squared differences, well under a millisecond, apart.
const CANCEL_LAGS: usize = 1024;

/// `sum_i (b_i - a_i)^2` with eight independent partial sums (vectorisable, and more accurate
/// than one running sum). `a` and `b` have equal lengths.
#[inline]
fn sum_sq_diff(a: &[f64], b: &[f64]) -> f64 {
    const LANES: usize = 8;
    let mut acc = [0.0_f64; LANES];
    let ca = a.chunks_exact(LANES);
    let cb = b.chunks_exact(LANES);
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(p, q)| (q - p) * (q - p))
        .sum();
    for (xa, xb) in ca.zip(cb) {
        for ((s, p), q) in acc.iter_mut().zip(xa).zip(xb) {
            let d = q - p;
            *s += d * d;
        }
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}
