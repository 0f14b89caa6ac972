//! Welch's power spectral density estimate, exactly as `scipy.signal.welch` computes it with
//! its defaults, and the mean frequency of a spectrum.
//!
//! The data set authors of the project's real recordings (Santos & Duarte 2016, see
//! `data/bds/README.md`) define the COP mean frequency through `scipy.signal.welch`; this
//! module reproduces that estimate bin for bin so that their published values are reproduced.

use realfft::RealFftPlanner;
use serde::{Deserialize, Serialize};

use crate::error::{check_positive, check_series, invalid, Result};

/// A one-sided power spectral density: `density[k]` at `freqs_hz[k] = k rate / nfft`,
/// `k = 0 ..= nfft / 2`, in (unit of the series)² / Hz.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Psd {
    /// Bin frequencies, Hz, from 0 to the Nyquist frequency (included for an even `nfft`).
    pub freqs_hz: Vec<f64>,
    /// One-sided density at each bin, (unit of the series)² / Hz.
    pub density: Vec<f64>,
}

impl Psd {
    /// Mean frequency `trapz(f P, f) / trapz(P, f)`, Hz: trapezoidal integrals over all bins,
    /// 0 Hz to the last bin, as `numpy.trapz` computes them. NaN when the spectrum has no power
    /// (a constant series) or fewer than two bins.
    pub fn mean_frequency_hz(&self) -> f64 {
        let (mut num, mut den) = (0.0, 0.0);
        for k in 1..self.freqs_hz.len() {
            let df = self.freqs_hz[k] - self.freqs_hz[k - 1];
            num += 0.5
                * df
                * (self.freqs_hz[k] * self.density[k] + self.freqs_hz[k - 1] * self.density[k - 1]);
            den += 0.5 * df * (self.density[k] + self.density[k - 1]);
        }
        if den > 0.0 {
            num / den
        } else {
            f64::NAN
        }
    }

    /// The plain sum of the density over all bins, `sum_k P_k` (the weight that the data set
    /// authors give each axis in the resultant mean frequency).
    pub fn bin_sum(&self) -> f64 {
        self.density.iter().sum()
    }
}

/// Segmentation of [`welch`]. `Default` gives the data set authors' choice: `scipy.signal.welch`
/// with `nperseg = ceil(N / 2)` (exactly `N / 2` for the even `N` of the recordings), its default
/// `noverlap = nperseg / 2` (rounded down: `N / 4`) and `nfft = nperseg`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct WelchOptions {
    /// Samples per segment (and FFT length). `None`: `ceil(N / 2)`.
    pub nperseg: Option<usize>,
    /// Samples shared by consecutive segments, `< nperseg`. `None`: `nperseg / 2` (floor).
    pub noverlap: Option<usize>,
}

/// Welch's PSD of `x` sampled at `rate_hz`, exactly as
/// `scipy.signal.welch(x, fs=rate_hz, nperseg=M, noverlap=V)` computes it with its other
/// defaults:
///
/// * periodic Hann window `w_n = 0.5 - 0.5 cos(2 pi n / M)`, `n = 0 .. M-1`
///   (`get_window('hann', M)`, `sym=False`);
/// * segments `s = 0 .. S-1` starting at `s (M - V)`, `S = floor((N - V) / (M - V))` (no padding,
///   no boundary extension: trailing samples that do not fill a segment are unused);
/// * each segment detrended by its own mean (`detrend='constant'`), then windowed;
/// * FFT length `nfft = M`; `|X_k|² / (rate sum_n w_n²)` (`scaling='density'`), doubled for
///   `k = 1 .. nfft/2 - 1` (even `nfft`; for odd `nfft` every bin but DC) to fold the negative
///   frequencies onto the one-sided grid;
/// * the mean over segments (`average='mean'`).
///
/// # Errors
/// [`crate::MetricsError::InvalidParameter`] naming `rate` (not finite and > 0), `x` (fewer than 3
/// samples, `x[i]` non-finite), `nperseg` (< 2 or > N) or `noverlap` (>= nperseg).
pub fn welch(x: &[f64], rate_hz: f64, options: &WelchOptions) -> Result<Psd> {
    check_positive("rate", rate_hz, "Hz")?;
    check_series("x", x, 3, "sample")?;
    let n = x.len();
    let m = options.nperseg.unwrap_or(n.div_ceil(2));
    if m < 2 || m > n {
        return Err(invalid(
            "nperseg",
            m,
            format!("2 ..= {n} samples (the series length)"),
        ));
    }
    let v = options.noverlap.unwrap_or(m / 2);
    if v >= m {
        return Err(invalid(
            "noverlap",
            v,
            format!("0 ..= {} (less than nperseg)", m - 1),
        ));
    }
    let step = m - v;
    let segments = (n - v) / step;
    let window: Vec<f64> = (0..m)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / m as f64).cos())
        .collect();
    let scale = 1.0 / (rate_hz * window.iter().map(|w| w * w).sum::<f64>());

    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(m);
    let mut buf = fft.make_input_vec();
    let mut spectrum = fft.make_output_vec();
    let mut scratch = fft.make_scratch_vec();
    let bins = spectrum.len(); // m / 2 + 1
    let mut acc = vec![0.0; bins];
    for s in 0..segments {
        let seg = &x[s * step..s * step + m];
        let mean = seg.iter().sum::<f64>() / m as f64;
        for ((b, &xi), &w) in buf.iter_mut().zip(seg).zip(&window) {
            *b = (xi - mean) * w;
        }
        fft.process_with_scratch(&mut buf, &mut spectrum, &mut scratch)
            .expect("buffer lengths come from the plan");
        for (a, c) in acc.iter_mut().zip(&spectrum) {
            *a += c.norm_sqr();
        }
    }
    // Fold onto one side: every bin but DC, and but Nyquist for an even length.
    let last_doubled = if m.is_multiple_of(2) { bins - 1 } else { bins };
    let density = acc
        .iter()
        .enumerate()
        .map(|(k, a)| {
            let one_sided = if k >= 1 && k < last_doubled { 2.0 } else { 1.0 };
            a * scale * one_sided / segments as f64
        })
        .collect();
    let freqs_hz = (0..bins).map(|k| k as f64 * rate_hz / m as f64).collect();
    Ok(Psd { freqs_hz, density })
}
