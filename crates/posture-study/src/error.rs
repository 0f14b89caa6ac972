//! The error type of `posture-study`.
//!
//! Every variant knows whether it was caused by the caller's input
//! ([`StudyError::is_bad_input`]); the CLI's exit code and Python's exception type are both
//! taken from that one classification. Errors of the simulation (`posture-sim`), of the model
//! and of the metrics are wrapped unchanged, with their own message and classification.

use thiserror::Error;

/// Everything that can go wrong while fitting a scenario or running the reproduction study.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum StudyError {
    /// A setting of a fit or of the study, or a recording, is outside its valid range.
    #[error("invalid {name} = {value}: {valid}")]
    InvalidParameter {
        /// Parameter name as the user knows it (for example `budget`, `recordings`).
        name: String,
        /// The offending value, formatted.
        value: String,
        /// The valid range or set, in words.
        valid: String,
    },
    /// An error of a scenario or of a simulated run.
    #[error(transparent)]
    Sim(#[from] posture_sim::SimError),
    /// An error of the model crate (a body preset, a body scaled to a subject's size).
    #[error(transparent)]
    Model(#[from] posture_model::ModelError),
    /// An error of the metrics (of a recording or of a simulated run).
    #[error(transparent)]
    Metrics(#[from] posture_metrics::MetricsError),
}

impl StudyError {
    /// Shorthand for [`StudyError::InvalidParameter`].
    pub fn invalid(
        name: impl Into<String>,
        value: impl ToString,
        valid: impl Into<String>,
    ) -> Self {
        Self::InvalidParameter {
            name: name.into(),
            value: posture_model::compact(value.to_string()),
            valid: valid.into(),
        }
    }

    /// `true` when the caller's input caused the error (exit code 2, Python `ValueError`);
    /// `false` for a failure of a computation or of an output (exit code 1, Python
    /// `SolverError` or `OSError`).
    pub fn is_bad_input(&self) -> bool {
        match self {
            Self::InvalidParameter { .. } => true,
            Self::Sim(e) => e.is_bad_input(),
            Self::Model(e) => e.is_bad_input(),
            Self::Metrics(e) => e.is_bad_input(),
        }
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, StudyError>;
