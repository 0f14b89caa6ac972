//! Posturography metrics of a user's own arrays: thin wrappers of `posture_model::metrics`.

use numpy::PyArray1;
use posture_metrics::{
    self as metrics, SdfCurve, SdfFit, SdfFitOptions, SdfRegions, DEFAULT_MIN_POINTS_PER_REGION,
};
use pyo3::prelude::*;

use crate::convert::{count, real_series, to_py, Int};
use crate::errors::metrics_err;
use crate::interrupt::run_interruptible;

/// Sway norms and energy of one joint (the first paper's Table III-IV metrics).
///
/// Args:
///     angle_rad: joint angle samples ``phi_0 .. phi_{N-1}``, rad (1-D, ``N >= 1``).
///     torque_nm: joint torque samples, N m, of length ``N`` or ``N - 1`` (``u_k`` acts from
///         ``phi_k`` to ``phi_{k+1}``).
///
/// Returns:
///     dict with ``mean_abs_deg`` ((1/N)||phi||_1, degrees), ``l2_over_n_deg``
///     ((1/N)||phi||_2, degrees, as the paper tabulates it), ``max_abs_deg`` (||phi||_inf,
///     degrees), ``rms_deg`` (degrees) and ``energy_j`` (sum_k |u_k (phi_{k+1} - phi_k)|, J).
///
/// Raises:
///     ValueError: empty angles, a torque series of another length, non-finite samples.
#[pyfunction]
pub fn sway_metrics<'py>(
    py: Python<'py>,
    angle_rad: &Bound<'py, PyAny>,
    torque_nm: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let phi = real_series("angle_rad", angle_rad)?;
    let u = real_series("torque_nm", torque_nm)?;
    let m = metrics::joint_metrics(&phi, &u).map_err(metrics_err)?;
    to_py(py, &m)
}

/// RMS about the mean and range of a centre-of-pressure series.
///
/// Args:
///     cop_m: COP samples, m (1-D, at least one sample).
///
/// Returns:
///     dict with ``rms_mm`` and ``range_mm`` (mm).
///
/// Raises:
///     ValueError: an empty series or a non-finite sample.
#[pyfunction]
pub fn cop_metrics<'py>(py: Python<'py>, cop_m: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let c = real_series("cop_m", cop_m)?;
    let m = metrics::cop_metrics(&c).map_err(metrics_err)?;
    to_py(py, &m)
}

// The Python signatures spell the library's defaults as literals (so that they show in
// `help()` and the stubs); these keep them in step.
const _: () = assert!(metrics::DEFAULT_SDF_MAX_LAG_S == 10.0);
const _: () = assert!(DEFAULT_MIN_POINTS_PER_REGION == 3);

/// `(lags_s, msd_mm2)` as numpy arrays.
type SdfArrays<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// Stabilogram diffusion function (Collins & De Luca 1993) of a COP series: the mean squared
/// COP displacement ``<(COP(t + lag) - COP(t))^2>`` over all overlapping pairs, for lags
/// ``0, dt, 2 dt, .., max_lag``.
///
/// Args:
///     cop_m: COP samples, m, at interval ``dt`` (1-D, at least 2 samples).
///     dt: sampling interval, s (> 0).
///     max_lag: largest lag, s (at least ``dt``, at most the record length); default 10 s.
///
/// Returns:
///     ``(lags_s, msd_mm2)``: two 1-D float64 arrays of the same length, s and mm^2.
///
/// Raises:
///     ValueError: bad ``dt``, ``max_lag`` or ``cop`` (the message names which).
///
/// Releases the GIL while it computes; Ctrl-C stops it within about 50 ms (KeyboardInterrupt).
#[pyfunction]
#[pyo3(signature = (cop_m, dt, max_lag = 10.0))]
pub fn sdf<'py>(
    py: Python<'py>,
    cop_m: &Bound<'py, PyAny>,
    dt: f64,
    max_lag: f64,
) -> PyResult<SdfArrays<'py>> {
    let c = real_series("cop_m", cop_m)?;
    let curve = run_interruptible(py, |stop| {
        metrics::stabilogram_diffusion_cancellable(&c, dt, max_lag, posture_core::Cancel::new(stop))
    })?
    .map_err(metrics_err)?;
    Ok((
        PyArray1::from_vec(py, curve.lags_s),
        PyArray1::from_vec(py, curve.msd_mm2),
    ))
}

/// Two-region (short-term / long-term) straight-line fit of a stabilogram diffusion function
/// with a free breakpoint, the critical point.
///
/// This is not the procedure ``simulate`` and ``analyze`` report (that is
/// :func:`fit_sdf_regions`, the classic fixed regions): on real recordings the free
/// breakpoint wanders to long lags.
///
/// Args:
///     lags_s: lags, s, strictly increasing (as returned by :func:`sdf`).
///     msd_mm2: mean squared displacement, mm^2, same length.
///     fit_min_lag: smallest lag fitted, s (default: the first lag > 0).
///     fit_max_lag: largest lag fitted, s (default: the last).
///     breakpoint_min: smallest allowed critical time, s (default: no bound).
///     breakpoint_max: largest allowed critical time, s (default: no bound).
///     min_points_per_region: fitted points on each side of the critical point (>= 2,
///         default 3).
///
/// Returns:
///     dict with ``critical_time_s``, ``critical_msd_mm2``, ``d_short_mm2_s``,
///     ``d_long_mm2_s`` (diffusion coefficients, half the slopes, mm^2/s), ``short_term`` and
///     ``long_term`` (dicts ``slope_mm2_s``, ``intercept_mm2``, ``start_s``, ``end_s``),
///     ``sse_mm4`` and ``n_points``: the keys of the ``metrics.sdf`` object of
///     ``posture-cli simulate --json``.
///
/// Raises:
///     ValueError: mismatched or non-finite arrays, lags not increasing, an option that leaves
///         too few points or no admissible breakpoint.
#[pyfunction]
#[pyo3(signature = (lags_s, msd_mm2, *, fit_min_lag = None, fit_max_lag = None, breakpoint_min = None, breakpoint_max = None, min_points_per_region = Int::Small(3)),
       text_signature = "(lags_s, msd_mm2, *, fit_min_lag=None, fit_max_lag=None, breakpoint_min=None, breakpoint_max=None, min_points_per_region=3)")]
#[allow(clippy::too_many_arguments)]
pub fn fit_sdf<'py>(
    py: Python<'py>,
    lags_s: &Bound<'py, PyAny>,
    msd_mm2: &Bound<'py, PyAny>,
    fit_min_lag: Option<f64>,
    fit_max_lag: Option<f64>,
    breakpoint_min: Option<f64>,
    breakpoint_max: Option<f64>,
    min_points_per_region: Int,
) -> PyResult<Bound<'py, PyAny>> {
    let options = SdfFitOptions {
        fit_min_lag_s: fit_min_lag,
        fit_max_lag_s: fit_max_lag,
        breakpoint_min_s: breakpoint_min,
        breakpoint_max_s: breakpoint_max,
        min_points_per_region: count(
            "min_points_per_region",
            min_points_per_region,
            "an integer >= 2",
        )?,
    };
    fit_curve(py, lags_s, msd_mm2, |curve| {
        metrics::fit_sdf(curve, &options)
    })
}

/// The classic Collins & De Luca (1993) two-region fit of a stabilogram diffusion function: one
/// least-squares line over the short-term lags ``(short_min, short_max]``, one over the
/// long-term lags ``[long_min, long_max]`` (linear axes), and the critical point where they
/// intersect. With the defaults this is the project's one SDF fit, the ``sdf`` object that
/// :func:`simulate` and :func:`analyze` report.
///
/// Args:
///     lags_s: lags, s, strictly increasing (as returned by :func:`sdf`).
///     msd_mm2: mean squared displacement, mm^2, same length.
///     short_min: lower end of the short-term region, s, exclusive (default 0).
///     short_max: upper end of the short-term region, s (default 1).
///     long_min: lower end of the long-term region, s (default 2.5).
///     long_max: upper end of the long-term region, s (default 10; clipped to the last lag).
///
/// Returns:
///     dict with the keys of :func:`fit_sdf`.
///
/// Raises:
///     ValueError: mismatched or non-finite arrays, lags not increasing, a bad region (named),
///         fewer than 2 points in a region, or lines that do not meet within the lags.
#[pyfunction]
// Literal defaults (pyo3 shows a constant expression as `...` in the signature): they are
// posture_metrics::CDL_SHORT_MAX_S, CDL_LONG_MIN_S and CDL_LONG_MAX_S; tests/test_metrics.py checks
// that this fit with its defaults is the `sdf` that `simulate` reports.
#[pyo3(signature = (lags_s, msd_mm2, *, short_min = 0.0, short_max = 1.0, long_min = 2.5, long_max = 10.0))]
pub fn fit_sdf_regions<'py>(
    py: Python<'py>,
    lags_s: &Bound<'py, PyAny>,
    msd_mm2: &Bound<'py, PyAny>,
    short_min: f64,
    short_max: f64,
    long_min: f64,
    long_max: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let regions = SdfRegions {
        short_min_s: short_min,
        short_max_s: short_max,
        long_min_s: long_min,
        long_max_s: long_max,
    };
    fit_curve(py, lags_s, msd_mm2, |curve| {
        metrics::fit_sdf_regions(curve, &regions)
    })
}

/// The SDF curve of the user's arrays `(lags_s, msd_mm2)` fitted by `fit` with the GIL
/// released, as the dict of the fit (the keys of :func:`fit_sdf`).
fn fit_curve<'py>(
    py: Python<'py>,
    lags_s: &Bound<'py, PyAny>,
    msd_mm2: &Bound<'py, PyAny>,
    fit: impl Send + FnOnce(&SdfCurve) -> metrics::Result<SdfFit>,
) -> PyResult<Bound<'py, PyAny>> {
    let curve = SdfCurve {
        lags_s: real_series("lags_s", lags_s)?,
        msd_mm2: real_series("msd_mm2", msd_mm2)?,
    };
    let fit = py.allow_threads(|| fit(&curve)).map_err(metrics_err)?;
    to_py(py, &fit)
}
