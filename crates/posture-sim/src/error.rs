//! The error type of `posture-sim`.
//!
//! Every variant knows whether it was caused by the caller's input
//! ([`SimError::is_bad_input`]); the CLI's exit code and Python's exception type are both
//! taken from that one classification.

use thiserror::Error;

/// Everything that can go wrong while building or running a scenario.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// A scenario parameter is outside its valid range.
    #[error("invalid {name} = {value}: {valid}")]
    InvalidParameter {
        /// Parameter name as the user knows it (for example `noise`, `seeds`).
        name: String,
        /// The offending value, formatted.
        value: String,
        /// The valid range or set, in words.
        valid: String,
    },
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
}

impl SimError {
    /// Shorthand for [`SimError::InvalidParameter`].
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
            Self::InvalidParameter { .. } | Self::Toml(_) => true,
            Self::Model(e) => e.is_bad_input(),
            Self::Mpc(e) => e.is_bad_input(),
            Self::Metrics(e) => e.is_bad_input(),
            Self::Recorder(_) => false,
        }
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, SimError>;
