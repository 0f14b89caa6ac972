//! Posturography metrics: per-joint sway norms and energy (Tables III-IV of Li, Levine & Loeb
//! 2012), centre-of-pressure (COP) statistics, and the stabilogram diffusion function (SDF) of
//! Collins & De Luca (1993) with its two-region fit and critical point.
//!
//! Inputs are SI (angles in rad, torques in N m, COP in m, times in s); outputs are in the units
//! that their field names state (degrees, J, mm, mm², s). Every function validates its input and
//! returns [`MetricsError::InvalidParameter`] naming the parameter, the value and the valid range;
//! none panics on user input.
//!
//! # Conventions that the papers leave open
//!
//! * The norms are taken over all samples given, `k = 0 .. N-1` (the paper writes `k = 1 .. N`
//!   for the 1- and 2-norms and `0 .. N` for the max norm).
//! * `(1/N) ||phi||_2` is exactly what Table III prints: `(1/N) sqrt(sum phi_k^2)`. It is **not**
//!   the RMS and shrinks like `1/sqrt(N)` with the record length (the printed tables are
//!   consistent with `N` of about 6000 samples: the ratio of their `(1/N)||phi||_1` to
//!   `(1/N)||phi||_2` columns is about `0.8 sqrt(N)`). The length-independent RMS is reported
//!   beside it as [`JointMetrics::rms_deg`].
//! * Energy: the table headers print `sum |u Δφ̇|` (a rate increment), while the text defines
//!   `E_i = sum_k |u_i(k) Δφ_i(k)|`; the project (ARCHITECTURE.md §8) uses the angle increment,
//!   `E = sum_k |u_k (phi_{k+1} - phi_k)|`, which has the unit of work (N m rad = J; the paper's
//!   "kg (m/s)²" is the same unit).
//! * COP RMS is taken about the record's mean (the sway amplitude, independent of where the mean
//!   COP lies in front of the ankle), not about zero.
//! * SDF averages over all overlapping pairs available at each lag, see [`stabilogram_diffusion`].
//! * The two-region fit (the project's one procedure, [`fit_sdf_default`], for simulated runs
//!   and recordings alike) is the classic Collins & De Luca analysis: least-squares lines over
//!   the fixed regions `(0, 1] s` and `[2.5, 10] s` on linear axes, and their intersection as
//!   the critical point, see [`fit_sdf_regions`]. A continuous fit with a free breakpoint,
//!   solved exactly, is available as [`fit_sdf`]; on real recordings its breakpoint wanders to
//!   long lags, so it is not the default.
//!
//! This crate knows nothing of bodies: the same functions serve simulated runs and
//! force-plate recordings.
//!
//! - [`sway`]: per-joint norms and energy (Tables III-IV).
//! - [`cop`]: COP statistics of one axis (RMS, range, mean speed, mean frequency).
//! - [`planar`]: planar COP measures (95% prediction ellipse, resultant speed and frequency).
//! - [`filter`]: the zero-phase Butterworth low-pass that data sets apply before publishing a COP.
//! - [`psd`]: Welch's PSD as `scipy.signal.welch` computes it, and the mean frequency.
//! - [`sdf`]: the stabilogram diffusion function.
//! - [`sdf_fit`]: its two-region fit and the project's one SDF lag policy.
//! - [`xcorr`]: normalized cross-correlation and the lag of its peak.

pub mod cop;
pub mod error;
pub mod filter;
pub mod null_nan;
pub mod planar;
pub mod psd;
pub mod sdf;
pub mod sdf_fit;
pub mod sway;
pub mod xcorr;

pub use cop::{
    cop_axis_metrics, cop_metrics, mean_frequency_hz, mean_speed_mm_s, CopAxisMetrics, CopMetrics,
};
pub use error::{MetricsError, Result, MAX_SAMPLE_MAGNITUDE};
pub use filter::{lowpass_zero_phase, BDS_LOWPASS_HZ, FILTFILT_PAD, MIN_NORMALIZED_CUTOFF};
pub use planar::{
    f_quantile_2, planar_cop_metrics, prediction_ellipse, prediction_ellipse_area_cm2,
    resultant_mean_frequency_hz, resultant_mean_speed_cm_s, PlanarCopMetrics, PredictionEllipse,
};
pub use posture_core::{Classify, ErrorKind, InvalidParameter};
pub use psd::{welch, Psd, WelchOptions};
pub use sdf::{
    max_lag_for_record, stabilogram_diffusion, stabilogram_diffusion_cancellable, SdfCurve,
    DEFAULT_SDF_MAX_LAG_S,
};
pub use sdf_fit::{
    fit_sdf, fit_sdf_default, fit_sdf_regions, FittedLine, SdfFit, SdfFitOptions, SdfRegions,
    CDL_LONG_MAX_S, CDL_LONG_MIN_S, CDL_SHORT_MAX_S, DEFAULT_MIN_POINTS_PER_REGION,
};
pub use sway::{joint_energy_j, joint_metrics, sd_deg, JointMetrics};
pub use xcorr::{cross_correlation, cross_correlation_peak, CrossCorrelationPeak};

/// Metres to millimetres.
pub(crate) const MM_PER_M: f64 = 1e3;
