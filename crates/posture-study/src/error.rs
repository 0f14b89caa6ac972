//! The error type of `posture-study`.
//!
//! Every variant has a [`posture_core::ErrorKind`] ([`Classify::kind`]); the CLI's exit code
//! and Python's exception type are both taken from that one classification. Errors of the
//! simulation (`posture-sim`), of the model and of the metrics are wrapped unchanged, with
//! their own message and kind.

use posture_core::{Classify, ErrorKind, InvalidParameter};
use thiserror::Error;

/// Everything that can go wrong while fitting a scenario or running the reproduction study.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum StudyError {
    /// A setting of a fit or of the study, or a recording, is outside its valid range.
    #[error(transparent)]
    InvalidParameter(#[from] InvalidParameter),
    /// An error of a scenario or of a simulated run.
    #[error(transparent)]
    Sim(#[from] posture_sim::SimError),
    /// An error of the model crate (a body preset, a body scaled to a subject's size).
    #[error(transparent)]
    Model(#[from] posture_model::ModelError),
    /// An error of the metrics (of a recording or of a simulated run).
    #[error(transparent)]
    Metrics(#[from] posture_metrics::MetricsError),
    /// The study was stopped by its stop flag (Ctrl-C, SIGTERM) before it had a result.
    #[error(transparent)]
    Interrupted(#[from] posture_core::Interrupted),
}

impl Classify for StudyError {
    /// Bad input for the study's own parameters; the kind of the wrapped error otherwise.
    fn kind(&self) -> ErrorKind {
        match self {
            Self::InvalidParameter(_) => ErrorKind::BadInput,
            Self::Sim(e) => e.kind(),
            Self::Model(e) => e.kind(),
            Self::Metrics(e) => e.kind(),
            Self::Interrupted(e) => e.kind(),
        }
    }
}

posture_core::error_helpers!(StudyError, invalid);

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, StudyError>;

#[cfg(test)]
mod kind_tests {
    use super::*;

    /// The kind each variant must have, by a match without a wildcard: a new variant of
    /// [`StudyError`] fails to compile here until it is classified.
    fn expected(e: &StudyError) -> ErrorKind {
        match e {
            StudyError::InvalidParameter(_) | StudyError::Model(_) | StudyError::Metrics(_) => {
                ErrorKind::BadInput
            }
            StudyError::Sim(_) => ErrorKind::Io,
            StudyError::Interrupted(_) => ErrorKind::Interrupted,
        }
    }

    #[test]
    fn every_variant_has_its_kind() {
        let every = [
            StudyError::invalid("budget", 0, "x"),
            StudyError::Sim(posture_sim::SimError::Recorder("x".into())),
            StudyError::Model(posture_model::ModelError::Toml("x".into())),
            StudyError::Metrics(posture_metrics::MetricsError::InvalidParameter(
                InvalidParameter::new("dt", 0, "x"),
            )),
            StudyError::Interrupted(posture_core::Interrupted),
        ];
        for e in &every {
            assert_eq!(e.kind(), expected(e), "{e}");
            assert_eq!(e.is_bad_input(), expected(e) == ErrorKind::BadInput, "{e}");
        }
        let mut seen: Vec<_> = every.iter().map(std::mem::discriminant).collect();
        seen.dedup();
        assert_eq!(seen.len(), every.len());
    }
}
