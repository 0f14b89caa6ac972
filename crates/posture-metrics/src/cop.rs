//! Centre-of-pressure statistics of one (antero-posterior) series: RMS, range, mean speed and
//! mean frequency.

use serde::{Deserialize, Serialize};

use crate::error::{check_positive, check_series, Result};
use crate::psd::{welch, Psd, WelchOptions};
use crate::MM_PER_M;

/// Centre-of-pressure statistics of one (antero-posterior) COP series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CopMetrics {
    /// `sqrt((1/N) sum_k (c_k - mean(c))^2)`, mm: RMS about the record's mean (population
    /// normalisation `1/N`), so that it measures sway and not the mean COP offset.
    pub rms_mm: f64,
    /// `max_k c_k - min_k c_k`, mm.
    pub range_mm: f64,
}

/// RMS about the mean and range of a COP series given in metres, see [`CopMetrics`].
///
/// # Errors
/// [`crate::MetricsError::InvalidParameter`] naming `cop` for an empty series or `cop[i]` for a
/// non-finite sample.
pub fn cop_metrics(cop_m: &[f64]) -> Result<CopMetrics> {
    check_series("cop", cop_m, 1, "COP position in m")?;
    let n = cop_m.len() as f64;
    let mean = cop_m.iter().sum::<f64>() / n;
    // Two-pass variance: no cancellation against a large mean offset.
    let var = cop_m.iter().map(|c| (c - mean) * (c - mean)).sum::<f64>() / n;
    let (lo, hi) = cop_m
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &c| {
            (lo.min(c), hi.max(c))
        });
    Ok(CopMetrics {
        rms_mm: var.sqrt() * MM_PER_M,
        range_mm: (hi - lo) * MM_PER_M,
    })
}

/// The posturography statistics of one COP axis (ARCHITECTURE.md §8: AP COP RMS, range, mean speed
/// and mean frequency), the same for simulated runs and recordings. The first two fields are
/// those of [`CopMetrics`], computed by [`cop_metrics`] (bit-identical).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CopAxisMetrics {
    /// RMS about the mean, mm (population `1/N`), as [`CopMetrics::rms_mm`].
    #[serde(deserialize_with = "crate::null_nan::f64")]
    pub rms_mm: f64,
    /// `max - min`, mm, as [`CopMetrics::range_mm`].
    #[serde(deserialize_with = "crate::null_nan::f64")]
    pub range_mm: f64,
    /// Mean speed, mm/s: path length over duration, see [`mean_speed_mm_s`].
    #[serde(deserialize_with = "crate::null_nan::f64")]
    pub mean_speed_mm_s: f64,
    /// Mean frequency of Welch's PSD, Hz, see [`mean_frequency_hz`].
    #[serde(deserialize_with = "crate::null_nan::f64")]
    pub mean_freq_hz: f64,
}

impl From<CopAxisMetrics> for CopMetrics {
    fn from(m: CopAxisMetrics) -> Self {
        CopMetrics {
            rms_mm: m.rms_mm,
            range_mm: m.range_mm,
        }
    }
}

/// RMS, range, mean speed and mean frequency of one COP axis given in metres at `rate_hz`,
/// see [`CopAxisMetrics`].
///
/// # Errors
/// As [`mean_frequency_hz`] (which needs at least 3 samples).
pub fn cop_axis_metrics(cop_m: &[f64], rate_hz: f64) -> Result<CopAxisMetrics> {
    let CopMetrics { rms_mm, range_mm } = cop_metrics(cop_m)?;
    Ok(CopAxisMetrics {
        rms_mm,
        range_mm,
        mean_speed_mm_s: mean_speed_mm_s(cop_m, rate_hz)?,
        mean_freq_hz: mean_frequency_hz(cop_m, rate_hz)?,
    })
}

/// Path length of one axis over the record's duration, mm/s:
/// `sum_{k=1}^{N-1} |c_k - c_{k-1}| / (N / rate)`.
///
/// The duration is `N / rate` (the number of samples over the rate), not the `(N - 1) / rate`
/// that the `N - 1` steps span: this is the data set authors' definition of `COPvelo`
/// (`data/bds/README.md`: "divided by N / 100 Hz"), kept so that the published values are
/// reproduced; it is smaller than path / span by the factor `(N - 1) / N`.
///
/// # Errors
/// [`crate::MetricsError::InvalidParameter`] naming `rate` (not finite and > 0), `cop` (fewer
/// than 2 samples) or `cop[i]` (non-finite).
pub fn mean_speed_mm_s(cop_m: &[f64], rate_hz: f64) -> Result<f64> {
    check_positive("rate", rate_hz, "Hz")?;
    check_series("cop", cop_m, 2, "COP position in m")?;
    let path: f64 = cop_m.windows(2).map(|w| (w[1] - w[0]).abs()).sum();
    Ok(path / (cop_m.len() as f64 / rate_hz) * MM_PER_M)
}

/// Mean frequency of one COP axis, Hz: Welch's PSD with the data set authors' segmentation
/// ([`welch`] with [`WelchOptions::default`]: periodic Hann, `nperseg = N/2`, `noverlap = N/4`,
/// `nfft = N/2`, constant detrend per segment, one-sided density), then
/// `trapz(f P, f) / trapz(P, f)` over all bins from 0 Hz to Nyquist
/// ([`Psd::mean_frequency_hz`]). NaN for a constant series (no power).
///
/// # Errors
/// [`crate::MetricsError::InvalidParameter`] naming `rate` (not finite and > 0), `cop` (fewer
/// than 3 samples) or `cop[i]` (non-finite).
pub fn mean_frequency_hz(cop_m: &[f64], rate_hz: f64) -> Result<f64> {
    Ok(cop_psd(cop_m, rate_hz)?.mean_frequency_hz())
}

/// Welch's PSD of a COP axis with the default segmentation, m²/Hz (names errors `cop`). A
/// constant series has no power: its density is exactly 0 (the segment detrend of a constant
/// that is not a binary fraction, such as 0.01 m, leaves rounding residue of about 1e-18 m,
/// whose "mean frequency" would be a number without meaning), so its mean frequency is NaN.
pub(crate) fn cop_psd(cop_m: &[f64], rate_hz: f64) -> Result<Psd> {
    check_positive("rate", rate_hz, "Hz")?;
    check_series("cop", cop_m, 3, "COP position in m")?;
    let mut psd = welch(cop_m, rate_hz, &WelchOptions::default())?;
    if cop_m.iter().all(|v| *v == cop_m[0]) {
        psd.density.iter_mut().for_each(|d| *d = 0.0);
    }
    Ok(psd)
}
