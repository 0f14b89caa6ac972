//! Planar (two-axis) COP measures of recordings: the 95% prediction ellipse area, the resultant
//! mean speed and the resultant mean frequency, as the data set authors of the project's real
//! recordings define them (`data/bds/README.md`: `COParea`, `COPvelo`, `COPmfreq`).
//!
//! The axes are named `ap` and `ml` (antero-posterior, medio-lateral) as a user knows them, but
//! the three measures are symmetric in the two axes and do not depend on either axis's sign.

use serde::{Deserialize, Serialize};

use crate::cop::cop_psd;
use crate::error::{check_positive, check_series, invalid, Result};

/// Square metres to square centimetres.
const CM2_PER_M2: f64 = 1e4;
/// Metres to centimetres.
const CM_PER_M: f64 = 1e2;

/// Planar COP measures, see [`planar_cop_metrics`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanarCopMetrics {
    /// Area of the 95% prediction ellipse, cm², see [`prediction_ellipse_area_cm2`].
    pub area_cm2: f64,
    /// Resultant mean speed, cm/s, see [`resultant_mean_speed_cm_s`].
    pub mean_speed_cm_s: f64,
    /// Resultant mean frequency, Hz, see [`resultant_mean_frequency_hz`].
    pub mean_freq_hz: f64,
}

/// The three planar measures of a COP trajectory `(ap_k, ml_k)` in metres at `rate_hz`.
///
/// # Errors
/// As the three functions (which need at least 3 samples and two series of one length).
pub fn planar_cop_metrics(ap_m: &[f64], ml_m: &[f64], rate_hz: f64) -> Result<PlanarCopMetrics> {
    Ok(PlanarCopMetrics {
        area_cm2: prediction_ellipse_area_cm2(ap_m, ml_m, 0.95)?,
        mean_speed_cm_s: resultant_mean_speed_cm_s(ap_m, ml_m, rate_hz)?,
        mean_freq_hz: resultant_mean_frequency_hz(ap_m, ml_m, rate_hz)?,
    })
}

/// Quantile of the F distribution with 2 numerator and `d2` denominator degrees of freedom,
/// `F(p; 2, d2)`, in closed form.
///
/// The CDF of `F(2, d2)` is `P(X <= x) = 1 - (1 + 2 x / d2)^(-d2 / 2)` (the regularized
/// incomplete beta function `I_z(1, d2/2) = 1 - (1 - z)^(d2/2)` at `z = 2x / (2x + d2)`), so
/// `p = 1 - (1 + 2x/d2)^(-d2/2)` solves to `x = (d2 / 2) ((1 - p)^(-2 / d2) - 1)`.
///
/// # Errors
/// [`crate::MetricsError::InvalidParameter`] naming `p` (not in `(0, 1)`) or `d2` (not finite
/// and > 0).
pub fn f_quantile_2(p: f64, d2: f64) -> Result<f64> {
    if !(p > 0.0 && p < 1.0) {
        return Err(invalid("p", p, "a probability in (0, 1)"));
    }
    check_positive("d2", d2, "degrees of freedom")?;
    // exp_m1 / ln_1p keep accuracy for large d2 (where the bracket is close to 0).
    Ok(0.5 * d2 * (-(2.0 / d2) * (-p).ln_1p()).exp_m1())
}

/// The `p` prediction ellipse of the points `(ap_k, ml_k)`, see [`prediction_ellipse`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PredictionEllipse {
    /// Centre (the means), `[ap, ml]`, m.
    pub center_m: [f64; 2],
    /// Sample covariance (normalised by `n - 1`), `[[s_aa, s_am], [s_am, s_mm]]`, m².
    pub covariance_m2: [[f64; 2]; 2],
    /// The scale `k² = F(p; 2, n - 2) 2 (n - 1)(n + 1) / (n (n - 2))`: the ellipse is
    /// `(x - c)ᵀ S⁻¹ (x - c) = k²`.
    pub k2: f64,
    /// Semi-axes, major then minor, m: `sqrt(k² λ)` for the eigenvalues `λ` of `S`.
    pub semi_axes_m: [f64; 2],
    /// Direction of the major axis, rad, measured from the AP axis towards the ML axis.
    pub major_angle_rad: f64,
    /// Area, cm² (`pi sqrt(det S) k²`, the value of [`prediction_ellipse_area_cm2`]).
    pub area_cm2: f64,
}

impl PredictionEllipse {
    /// `n` points `(ap, ml)` in m on the ellipse, the first repeated at the end (a closed
    /// outline for drawing); `n` at least 3.
    pub fn outline(&self, n: usize) -> Vec<(f64, f64)> {
        let n = n.max(3);
        let (c, s) = (self.major_angle_rad.cos(), self.major_angle_rad.sin());
        let [a, b] = self.semi_axes_m;
        (0..=n)
            .map(|i| {
                let t = std::f64::consts::TAU * (i % n) as f64 / n as f64;
                let (u, v) = (a * t.cos(), b * t.sin());
                (
                    self.center_m[0] + u * c - v * s,
                    self.center_m[1] + u * s + v * c,
                )
            })
            .collect()
    }
}

/// The `p` prediction ellipse of the points `(ap_k, ml_k)` (m): the region
/// `(x - c)ᵀ S⁻¹ (x - c) <= k²` with `c` the means, `S` the 2 x 2 sample covariance
/// (normalised by `n - 1`) and `k² = F(p; 2, n - 2) 2 (n - 1)(n + 1) / (n (n - 2))` (the
/// quantile of [`f_quantile_2`]), which holds a new point from the same bivariate normal with
/// probability `p`. Its area `pi sqrt(det S) k²` is [`prediction_ellipse_area_cm2`] (the data
/// set authors' `COParea` for `p = 0.95`). The covariance is computed about the means in two
/// passes (no cancellation against a large mean offset).
///
/// # Errors
/// [`crate::MetricsError::InvalidParameter`] naming `ap` / `ml` (fewer than 3 samples, non-finite
/// samples, different lengths) or `p` (not in `(0, 1)`).
pub fn prediction_ellipse(ap_m: &[f64], ml_m: &[f64], p: f64) -> Result<PredictionEllipse> {
    check_pair(ap_m, ml_m, 3)?;
    let n = ap_m.len() as f64;
    let ma = ap_m.iter().sum::<f64>() / n;
    let mb = ml_m.iter().sum::<f64>() / n;
    let (mut saa, mut sbb, mut sab) = (0.0, 0.0, 0.0);
    for (&a, &b) in ap_m.iter().zip(ml_m) {
        let (da, db) = (a - ma, b - mb);
        saa += da * da;
        sbb += db * db;
        sab += da * db;
    }
    let (saa, sbb, sab) = (saa / (n - 1.0), sbb / (n - 1.0), sab / (n - 1.0));
    // det S >= 0 by Cauchy-Schwarz; clamp the rounding of a degenerate (collinear) sample.
    let det = (saa * sbb - sab * sab).max(0.0);
    let f = f_quantile_2(p, n - 2.0)?;
    let scale = 2.0 * (n - 1.0) * (n + 1.0) / (n * (n - 2.0));
    let area_cm2 = std::f64::consts::PI * det.sqrt() * f * scale * CM2_PER_M2;
    // Eigenvalues of the symmetric 2 x 2 S: their mean +- the radius.
    let (mean, half) = (0.5 * (saa + sbb), 0.5 * (saa - sbb));
    let radius = half.hypot(sab);
    let k2 = f * scale;
    let axis = |lambda: f64| (k2 * lambda.max(0.0)).sqrt();
    Ok(PredictionEllipse {
        center_m: [ma, mb],
        covariance_m2: [[saa, sab], [sab, sbb]],
        k2,
        semi_axes_m: [axis(mean + radius), axis(mean - radius)],
        major_angle_rad: 0.5 * (2.0 * sab).atan2(saa - sbb),
        area_cm2,
    })
}

/// Area of the `p` prediction ellipse of the points `(ap_k, ml_k)` (m), cm²:
///
/// `area = pi sqrt(det S) F(p; 2, n - 2) 2 (n - 1)(n + 1) / (n (n - 2))`
///
/// with `S` the 2 x 2 sample covariance (normalised by `n - 1`) and `F` the quantile of
/// [`f_quantile_2`]: the area of [`prediction_ellipse`], the region that holds a new point
/// from the same bivariate normal with probability `p` (the data set authors' `COParea` for
/// `p = 0.95`).
///
/// # Errors
/// [`crate::MetricsError::InvalidParameter`] naming `ap` / `ml` (fewer than 3 samples, non-finite
/// samples, different lengths) or `p` (not in `(0, 1)`).
pub fn prediction_ellipse_area_cm2(ap_m: &[f64], ml_m: &[f64], p: f64) -> Result<f64> {
    Ok(prediction_ellipse(ap_m, ml_m, p)?.area_cm2)
}

/// Resultant mean speed, cm/s: the planar path length
/// `sum_{k=1}^{N-1} sqrt((ap_k - ap_{k-1})² + (ml_k - ml_{k-1})²)` over the duration `N / rate`
/// (the data set authors' `COPvelo`, see [`crate::mean_speed_mm_s`] for the duration).
///
/// # Errors
/// [`crate::MetricsError::InvalidParameter`] naming `rate`, or `a` / `b` (fewer than 2 samples,
/// non-finite samples, different lengths).
pub fn resultant_mean_speed_cm_s(ap_m: &[f64], ml_m: &[f64], rate_hz: f64) -> Result<f64> {
    check_positive("rate", rate_hz, "Hz")?;
    check_pair(ap_m, ml_m, 2)?;
    let path: f64 = ap_m
        .windows(2)
        .zip(ml_m.windows(2))
        .map(|(a, b)| (a[1] - a[0]).hypot(b[1] - b[0]))
        .sum();
    Ok(path / (ap_m.len() as f64 / rate_hz) * CM_PER_M)
}

/// Resultant mean frequency, Hz: each axis's mean frequency (see [`crate::mean_frequency_hz`])
/// weighted by the plain sum of its PSD bins,
/// `(mf_ap sum(P_ap) + mf_ml sum(P_ml)) / (sum(P_ap) + sum(P_ml))` (the data set authors'
/// `COPmfreq`). An axis without power (constant) gets weight 0; NaN if neither has power.
///
/// # Errors
/// [`crate::MetricsError::InvalidParameter`] naming `rate`, or `a` / `b` (fewer than 3 samples,
/// non-finite samples, different lengths).
pub fn resultant_mean_frequency_hz(ap_m: &[f64], ml_m: &[f64], rate_hz: f64) -> Result<f64> {
    check_positive("rate", rate_hz, "Hz")?;
    check_pair(ap_m, ml_m, 3)?;
    let (pa, pb) = (cop_psd(ap_m, rate_hz)?, cop_psd(ml_m, rate_hz)?);
    let (wa, wb) = (pa.bin_sum(), pb.bin_sum());
    let term = |w: f64, mf: f64| if w > 0.0 { w * mf } else { 0.0 };
    let num = term(wa, pa.mean_frequency_hz()) + term(wb, pb.mean_frequency_hz());
    let den = wa + wb;
    Ok(if den > 0.0 { num / den } else { f64::NAN })
}

fn check_pair(ap_m: &[f64], ml_m: &[f64], min_len: usize) -> Result<()> {
    check_series("ap", ap_m, min_len, "COP position in m")?;
    check_series("ml", ml_m, min_len, "COP position in m")?;
    if ap_m.len() != ml_m.len() {
        return Err(invalid(
            "ml",
            format!("a series of {} samples", ml_m.len()),
            format!("as many samples as ap ({})", ap_m.len()),
        ));
    }
    Ok(())
}
