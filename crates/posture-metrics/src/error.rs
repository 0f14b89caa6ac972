//! The error type of `posture-metrics` and the input checks shared by its functions.

use posture_core::{Classify, ErrorKind, InvalidParameter};
use thiserror::Error;

/// Everything that can go wrong in `posture-metrics`: always bad input (a series that is too
/// short, a non-finite sample, an option out of range), named so a front end can print it.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MetricsError {
    /// A parameter or sample is non-finite, out of range or inconsistent with another.
    #[error(transparent)]
    InvalidParameter(#[from] InvalidParameter),
    /// A long computation (the SDF of a long record) was stopped by its
    /// [`posture_core::Cancel`].
    #[error(transparent)]
    Interrupted(#[from] posture_core::Interrupted),
}

impl Classify for MetricsError {
    /// [`ErrorKind::BadInput`], or [`ErrorKind::Interrupted`] for a stopped computation.
    fn kind(&self) -> ErrorKind {
        match self {
            Self::InvalidParameter(_) => ErrorKind::BadInput,
            Self::Interrupted(e) => e.kind(),
        }
    }
}

posture_core::error_helpers!(MetricsError);

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, MetricsError>;

/// Relative slack when converting a time to a whole number of samples, so that for example
/// `10 s / 0.01 s` counts as exactly 1000 lags despite rounding in the division.
const LAG_COUNT_REL_SLACK: f64 = 1e-9;

/// Largest magnitude of a sample accepted by every metric (in the series' own unit): far
/// beyond any recording or simulation, and small enough that sums of squares and of
/// differences stay finite (an absurd series is an error, never a NaN or infinite metric).
pub const MAX_SAMPLE_MAGNITUDE: f64 = 1e100;

/// [`MetricsError::InvalidParameter`] by [`InvalidParameter::new`] (the value formatted
/// compactly).
pub(crate) fn invalid(
    name: impl Into<String>,
    value: impl std::fmt::Display,
    valid: impl Into<String>,
) -> MetricsError {
    MetricsError::InvalidParameter(InvalidParameter::new(name, value, valid))
}

/// `x` must have at least `min_len` samples, all finite.
pub(crate) fn check_series(name: &str, x: &[f64], min_len: usize, what: &str) -> Result<()> {
    if x.len() < min_len {
        return Err(invalid(
            name,
            format!("a series of {} samples", x.len()),
            format!("at least {min_len} samples"),
        ));
    }
    if let Some((i, v)) = x
        .iter()
        .enumerate()
        .find(|(_, v)| !(v.is_finite() && v.abs() <= MAX_SAMPLE_MAGNITUDE))
    {
        return Err(invalid(
            format!("{name}[{i}]"),
            if v.is_finite() {
                format!("{v:e}")
            } else {
                v.to_string()
            },
            format!("a finite {what} with magnitude <= {MAX_SAMPLE_MAGNITUDE:e}"),
        ));
    }
    Ok(())
}

pub(crate) fn check_positive(name: &str, v: f64, unit: &str) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(name, v, format!("a finite number > 0 {unit}")))
    }
}

pub(crate) fn check_finite_opt(name: &str, v: Option<f64>) -> Result<()> {
    match v {
        Some(x) if !x.is_finite() => Err(invalid(name, x, "a finite lag in s")),
        _ => Ok(()),
    }
}

/// The largest whole number `m` with `m * step <= span`, allowing a relative rounding slack.
pub(crate) fn whole_steps(span: f64, step: f64) -> f64 {
    let r = span / step;
    let nearest = r.round();
    if (r - nearest).abs() <= LAG_COUNT_REL_SLACK * nearest.max(1.0) {
        nearest
    } else {
        r.floor()
    }
}

#[cfg(test)]
mod kind_tests {
    use super::*;

    /// The kind each variant must have, by a match without a wildcard: a new variant of
    /// [`MetricsError`] fails to compile here until it is classified.
    fn expected(e: &MetricsError) -> ErrorKind {
        match e {
            MetricsError::InvalidParameter(_) => ErrorKind::BadInput,
            MetricsError::Interrupted(_) => ErrorKind::Interrupted,
        }
    }

    #[test]
    fn every_variant_has_its_kind() {
        let every = [
            invalid("dt", 3e38, "x"),
            MetricsError::Interrupted(posture_core::Interrupted),
        ];
        for e in &every {
            assert_eq!(e.kind(), expected(e), "{e}");
            assert_eq!(e.is_bad_input(), expected(e) == ErrorKind::BadInput, "{e}");
        }
        // One sample per variant.
        let mut seen: Vec<_> = every.iter().map(std::mem::discriminant).collect();
        seen.dedup();
        assert_eq!(seen.len(), every.len());
    }
}
