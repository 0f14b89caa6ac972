//! Normalized cross-correlation of two equally sampled series and the lag of its peak (the
//! second paper's "the command leads the measured torque by about the activation time").
//!
//! # Definition
//!
//! With the means removed, `r(l) = Σ_k x(k) y(k + l) / sqrt(Σ x² Σ y²)` over the overlapping
//! samples, for `l = −max_lag ..= max_lag`. A positive peak lag means `y` **follows** `x`
//! (`y(k) ≈ x(k − l)`). `r` is in `[−1, 1]`; the peak is the largest `r` (not `|r|`: a lag
//! is sought at which the two move together).

use crate::error::{check_series, invalid, Result};

/// The peak of the cross-correlation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrossCorrelationPeak {
    /// Lag of the peak in samples (positive: `y` follows `x`).
    pub lag_samples: isize,
    /// Lag of the peak in seconds (`lag_samples · dt`).
    pub lag_s: f64,
    /// `r` at the peak.
    pub correlation: f64,
}

/// The normalized cross-correlation `r(l)`, `l = −max_lag ..= max_lag` (index `l + max_lag`).
///
/// # Errors
/// Series of different lengths or shorter than `max_lag + 2`, non-finite samples, or a
/// constant series (its correlation is undefined).
pub fn cross_correlation(x: &[f64], y: &[f64], max_lag: usize) -> Result<Vec<f64>> {
    check_series("x", x, max_lag + 2, "sample")?;
    check_series("y", y, max_lag + 2, "sample")?;
    if x.len() != y.len() {
        return Err(invalid(
            "y",
            format!("a series of {} samples", y.len()),
            format!("the length of x ({} samples)", x.len()),
        ));
    }
    let n = x.len();
    let mx = x.iter().sum::<f64>() / n as f64;
    let my = y.iter().sum::<f64>() / n as f64;
    let xc: Vec<f64> = x.iter().map(|v| v - mx).collect();
    let yc: Vec<f64> = y.iter().map(|v| v - my).collect();
    let sx = xc.iter().map(|v| v * v).sum::<f64>();
    let sy = yc.iter().map(|v| v * v).sum::<f64>();
    if sx <= 0.0 || sy <= 0.0 {
        return Err(invalid(
            if sx <= 0.0 { "x" } else { "y" },
            "a constant series",
            "a series that varies",
        ));
    }
    let norm = (sx * sy).sqrt();
    let m = max_lag as isize;
    Ok((-m..=m)
        .map(|l| {
            let mut s = 0.0;
            for k in 0..n as isize {
                let j = k + l;
                if j >= 0 && j < n as isize {
                    s += xc[k as usize] * yc[j as usize];
                }
            }
            s / norm
        })
        .collect())
}

/// The lag of the largest `r(l)` (see the module docs), with sampling interval `dt` (s).
///
/// # Errors
/// As [`cross_correlation`]; `dt` not finite and positive.
pub fn cross_correlation_peak(
    x: &[f64],
    y: &[f64],
    max_lag: usize,
    dt: f64,
) -> Result<CrossCorrelationPeak> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(invalid("dt", dt, "a finite number of seconds > 0"));
    }
    let r = cross_correlation(x, y, max_lag)?;
    let (i, &c) = r
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .ok_or_else(|| invalid("max_lag", max_lag, "an integer >= 0"))?;
    let lag = i as isize - max_lag as isize;
    Ok(CrossCorrelationPeak {
        lag_samples: lag,
        lag_s: lag as f64 * dt,
        correlation: c,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A delayed copy peaks at its delay with r = 1 up to the missing overlap.
    #[test]
    fn delayed_copy_peaks_at_its_delay() {
        let x: Vec<f64> = (0..2000)
            .map(|k| ((k as f64) * 0.37).sin() + ((k as f64) * 0.011).cos() + (k * k % 7) as f64)
            .collect();
        let d = 13;
        let y: Vec<f64> = (0..2000)
            .map(|k| if k >= d { x[k - d] } else { 0.0 })
            .collect();
        let p = cross_correlation_peak(&x, &y, 50, 0.01).unwrap();
        assert_eq!(p.lag_samples, 13);
        assert!((p.lag_s - 0.13).abs() < 1e-12);
        assert!(p.correlation > 0.98, "{}", p.correlation);
        // Swapped: y leads, negative lag.
        assert_eq!(
            cross_correlation_peak(&y, &x, 50, 0.01)
                .unwrap()
                .lag_samples,
            -13
        );
    }

    #[test]
    fn bad_input_is_named() {
        let e = cross_correlation(
            &[1.0; 10],
            &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 1.0],
            3,
        )
        .unwrap_err();
        assert!(e.to_string().contains("constant"), "{e}");
        let e = cross_correlation(&[1.0, 2.0, 3.0, 4.0], &[1.0, 2.0, 3.0], 1).unwrap_err();
        assert!(e.to_string().contains("invalid y"), "{e}");
        let e = cross_correlation_peak(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0], 0, 0.0).unwrap_err();
        assert!(e.to_string().contains("dt"), "{e}");
    }
}
