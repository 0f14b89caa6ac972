//! The error type of `posture-mpc`.
//!
//! Errors are for things that went wrong (bad input, a problem with no solution, a numerical
//! breakdown). Solver *outcomes* (converged, hit the iteration cap, fell back to Clarabel) are
//! status values returned next to a result, never errors.

use posture_core::{Classify, ErrorKind, InvalidParameter};
use thiserror::Error;

/// Everything that can go wrong in `posture-mpc`.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MpcError {
    /// A user-supplied parameter is outside its valid range.
    #[error(transparent)]
    InvalidParameter(#[from] InvalidParameter),
    /// Matrix dimensions that do not fit together.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which argument.
        what: String,
        /// Expected shape.
        expected: String,
        /// Shape received.
        got: String,
    },
    /// `(A, B)` is not stabilizable: no feedback makes the closed loop stable.
    #[error("not stabilizable: {0}")]
    NotStabilizable(String),
    /// `(A, C)` is not detectable (the dual of [`MpcError::NotStabilizable`]).
    #[error("not detectable: {0}")]
    NotDetectable(String),
    /// An iterative method did not reach its tolerance.
    #[error("{method} did not converge after {iterations} iterations (residual {residual:e})")]
    NoConvergence {
        /// Method name.
        method: String,
        /// Iterations performed.
        iterations: usize,
        /// Last residual or change measure.
        residual: f64,
    },
    /// A NaN or infinity appeared.
    #[error("non-finite value in {0}")]
    NonFinite(String),
    /// A matrix that must be invertible (or positive definite) is not.
    #[error("singular or indefinite matrix in {0}")]
    Singular(String),
    /// Both the primary solver and its fallback failed.
    #[error("solver failure: {0}")]
    SolverFailure(String),
    /// An error from the model crate.
    #[error(transparent)]
    Model(#[from] posture_model::ModelError),
    /// The computation was stopped by its [`posture_core::Cancel`] (Ctrl-C, SIGTERM); it has
    /// no result.
    #[error(transparent)]
    Interrupted(#[from] posture_core::Interrupted),
}

impl Classify for MpcError {
    /// Bad input: a parameter out of range, matrices that do not fit together (the caller
    /// handed them), or a bad input of the model crate. Everything else is a numerical failure
    /// of the computation.
    fn kind(&self) -> ErrorKind {
        match self {
            Self::InvalidParameter(_) | Self::DimensionMismatch { .. } => ErrorKind::BadInput,
            Self::NotStabilizable(_)
            | Self::NotDetectable(_)
            | Self::NoConvergence { .. }
            | Self::NonFinite(_)
            | Self::Singular(_)
            | Self::SolverFailure(_) => ErrorKind::Numerical,
            Self::Model(e) => e.kind(),
            Self::Interrupted(e) => e.kind(),
        }
    }
}

posture_core::error_helpers!(MpcError, invalid);

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, MpcError>;

#[cfg(test)]
mod kind_tests {
    use super::*;

    /// The kind each variant must have, by a match without a wildcard: a new variant of
    /// [`MpcError`] fails to compile here until it is classified.
    fn expected(e: &MpcError) -> ErrorKind {
        match e {
            MpcError::InvalidParameter(_) | MpcError::DimensionMismatch { .. } => {
                ErrorKind::BadInput
            }
            MpcError::NotStabilizable(_)
            | MpcError::NotDetectable(_)
            | MpcError::NoConvergence { .. }
            | MpcError::NonFinite(_)
            | MpcError::Singular(_)
            | MpcError::SolverFailure(_)
            | MpcError::Model(_) => ErrorKind::Numerical,
            MpcError::Interrupted(_) => ErrorKind::Interrupted,
        }
    }

    #[test]
    fn every_variant_has_its_kind() {
        let every = [
            MpcError::invalid("q", 1, "x"),
            MpcError::DimensionMismatch {
                what: "a".into(),
                expected: "1".into(),
                got: "2".into(),
            },
            MpcError::NotStabilizable("x".into()),
            MpcError::NotDetectable("x".into()),
            MpcError::NoConvergence {
                method: "x".into(),
                iterations: 1,
                residual: 1.0,
            },
            MpcError::NonFinite("x".into()),
            MpcError::Singular("x".into()),
            MpcError::SolverFailure("x".into()),
            MpcError::Model(posture_model::ModelError::Singular("x".into())),
            MpcError::Interrupted(posture_core::Interrupted),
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
