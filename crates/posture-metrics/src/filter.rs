//! Zero-phase low-pass filtering of a sampled series, as force-plate data sets apply it before
//! they publish a COP (the Balance Data Set: 10 Hz), so that a simulated COP can be compared
//! with a recorded one like with like.
//!
//! The filter is a second-order Butterworth low-pass section (the `biquad` crate's bilinear
//! design, pre-warped so that its gain at the cutoff is exactly `1/sqrt(2)`) run forward and
//! then backward, as `scipy.signal.filtfilt(*butter(2, fc / (fs / 2)), x)` does:
//!
//! * the result has zero phase and the magnitude response `|H(f)|²` of a fourth-order
//!   filter, `1/2` (-6 dB) at the cutoff;
//! * both ends are extended by odd reflection over `3 max(len(a), len(b)) = 9` samples
//!   (scipy's default `padlen`; fewer for a series shorter than that), and each pass starts in
//!   the steady state of its first sample (scipy's `lfilter_zi` initial conditions), so a
//!   constant passes unchanged (and, away from the ends' start-up transient, so does a line).

use biquad::{Biquad, Coefficients, DirectForm2Transposed, ToHertz, Type, Q_BUTTERWORTH_F64};

use crate::error::{check_positive, check_series, invalid, Result};

/// The low-pass cutoff of the Balance Data Set's published COP, Hz (Santos & Duarte 2016;
/// PhysioNet's description of the data set).
pub const BDS_LOWPASS_HZ: f64 = 10.0;

/// Odd-reflection padding at each end, samples: scipy's `filtfilt` default
/// `3 max(len(a), len(b))` for a second-order section.
pub const FILTFILT_PAD: usize = 9;

/// Smallest ratio `cutoff / rate` accepted: below it the section's poles lie within about
/// `1e-4` of the unit circle and double precision loses the signal in the recursion.
pub const MIN_NORMALIZED_CUTOFF: f64 = 1e-4;

/// `x` (sampled at `rate_hz`) low-pass filtered at `cutoff_hz` by a second-order Butterworth
/// section run forward and backward (zero phase, `|H|²`; see the [module](self) docs).
///
/// `x` needs at least 2 finite samples; `rate_hz > 0`; `cutoff_hz` must lie in
/// `[MIN_NORMALIZED_CUTOFF rate_hz, rate_hz / 2)`.
pub fn lowpass_zero_phase(x: &[f64], rate_hz: f64, cutoff_hz: f64) -> Result<Vec<f64>> {
    check_series("series", x, 2, "sample")?;
    check_positive("rate", rate_hz, "Hz")?;
    let nyquist = rate_hz / 2.0;
    if !(cutoff_hz.is_finite()
        && cutoff_hz >= MIN_NORMALIZED_CUTOFF * rate_hz
        && cutoff_hz < nyquist)
    {
        return Err(invalid(
            "cutoff",
            format!("{cutoff_hz} Hz"),
            format!(
                "a frequency in [{:e}, {nyquist}) Hz (below the Nyquist frequency of the {rate_hz} Hz rate)",
                MIN_NORMALIZED_CUTOFF * rate_hz
            ),
        ));
    }
    let coefficients = Coefficients::<f64>::from_params(
        Type::LowPass,
        rate_hz.hz(),
        cutoff_hz.hz(),
        Q_BUTTERWORTH_F64,
    )
    .map_err(|e| {
        invalid(
            "cutoff",
            format!("{} Hz", posture_core::Num(cutoff_hz)),
            format!("{e:?}"),
        )
    })?;
    let n = x.len();
    let pad = FILTFILT_PAD.min(n - 1);
    // Odd reflection about each end: 2 x[0] - x[i] and 2 x[n-1] - x[n-1-i].
    let mut ext = Vec::with_capacity(n + 2 * pad);
    ext.extend((1..=pad).rev().map(|i| 2.0 * x[0] - x[i]));
    ext.extend_from_slice(x);
    ext.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
    one_pass(&mut ext, coefficients);
    ext.reverse();
    one_pass(&mut ext, coefficients);
    ext.reverse();
    Ok(ext[pad..pad + n].to_vec())
}

/// Filter `y` in place, starting in the steady state of its first sample: the section runs on
/// `y - y[0]` from rest and `y[0]` is added back (the low-pass passes a constant with gain 1).
fn one_pass(y: &mut [f64], coefficients: Coefficients<f64>) {
    let mut section = DirectForm2Transposed::<f64>::new(coefficients);
    let y0 = y[0];
    for v in y.iter_mut() {
        *v = section.run(*v - y0) + y0;
    }
}
