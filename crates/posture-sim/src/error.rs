//! The error type of `posture-sim`.
//!
//! Every variant has a [`posture_core::ErrorKind`] ([`Classify::kind`]); the CLI's exit code
//! and Python's exception type are both taken from that one classification.

use posture_core::{Classify, ErrorKind, InvalidParameter};
use thiserror::Error;

/// Everything that can go wrong while building or running a scenario.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// A scenario parameter is outside its valid range.
    #[error(transparent)]
    InvalidParameter(#[from] InvalidParameter),
    /// A scenario file that cannot be parsed.
    #[error("cannot parse scenario TOML: {0}")]
    Toml(String),
    /// An error of the model crate (body, delays, linearization).
    #[error(transparent)]
    Model(#[from] posture_model::ModelError),
    /// An error of a controller or estimator design.
    #[error(transparent)]
    Mpc(#[from] posture_mpc::MpcError),
    /// An error of the metrics.
    #[error(transparent)]
    Metrics(#[from] posture_metrics::MetricsError),
    /// A recorder failed (for example a full disk under an output file).
    #[error("cannot record the run: {0}")]
    Recorder(String),
    /// The run was stopped by its stop flag (Ctrl-C, SIGTERM) where a complete run was needed
    /// ([`crate::closed_loop::run_to_end`]): there is no result.
    #[error(transparent)]
    Interrupted(#[from] posture_core::Interrupted),
}

impl Classify for SimError {
    /// Bad input for a parameter or a scenario file; the kind of the wrapped error for the
    /// model, controller and metrics errors; [`ErrorKind::Io`] for a recorder that failed.
    fn kind(&self) -> ErrorKind {
        match self {
            Self::InvalidParameter(_) | Self::Toml(_) => ErrorKind::BadInput,
            Self::Model(e) => e.kind(),
            Self::Mpc(e) => e.kind(),
            Self::Metrics(e) => e.kind(),
            Self::Recorder(_) => ErrorKind::Io,
            Self::Interrupted(e) => e.kind(),
        }
    }
}

posture_core::error_helpers!(SimError, invalid);

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, SimError>;

#[cfg(test)]
mod kind_tests {
    use super::*;

    /// The kind each variant must have, by a match without a wildcard: a new variant of
    /// [`SimError`] fails to compile here until it is classified.
    fn expected(e: &SimError) -> ErrorKind {
        match e {
            SimError::InvalidParameter(_)
            | SimError::Toml(_)
            | SimError::Model(_)
            | SimError::Metrics(_) => ErrorKind::BadInput,
            SimError::Mpc(_) => ErrorKind::Numerical,
            SimError::Recorder(_) => ErrorKind::Io,
            SimError::Interrupted(_) => ErrorKind::Interrupted,
        }
    }

    #[test]
    fn every_variant_has_its_kind() {
        let every = [
            SimError::invalid("noise", 1, "x"),
            SimError::Toml("x".into()),
            SimError::Model(posture_model::ModelError::Toml("x".into())),
            SimError::Mpc(posture_mpc::MpcError::NotDetectable("x".into())),
            SimError::Metrics(posture_metrics::MetricsError::InvalidParameter(
                InvalidParameter::new("dt", 0, "x"),
            )),
            SimError::Recorder("x".into()),
            SimError::Interrupted(posture_core::Interrupted),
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
