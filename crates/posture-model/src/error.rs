//! The error type of `posture-model`.

pub use posture_core::{compact, fmt_num, Classify, ErrorKind, InvalidParameter, Num};
use thiserror::Error;

/// Everything that can go wrong in `posture-model`. Each variant names the parameter, the
/// value that was given and what would have been valid, so that a front end can print it as is.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A parameter is non-finite, out of range or inconsistent with another.
    #[error(transparent)]
    InvalidParameter(#[from] InvalidParameter),
    /// A delay that is not a whole number of sampling intervals.
    #[error(
        "invalid {name} = {} s: not a multiple of dt = {} s; nearest valid delays are {} s and {} s",
        Num(*value_s), Num(*dt_s), Num(*below_s), Num(*above_s)
    )]
    DelayNotMultiple {
        /// `sensory_delay` or `motor_delay`.
        name: String,
        /// The delay given, s.
        value_s: f64,
        /// The sampling interval, s.
        dt_s: f64,
        /// Nearest valid delay below, s.
        below_s: f64,
        /// Nearest valid delay above, s.
        above_s: f64,
    },
    /// A body preset name that does not exist.
    #[error("unknown body preset `{name}`: valid presets are {valid}")]
    UnknownPreset {
        /// The name given.
        name: String,
        /// The valid names, comma separated.
        valid: String,
    },
    /// A body file that cannot be parsed.
    #[error("cannot parse body TOML: {0}")]
    Toml(String),
    /// A matrix that must be invertible is singular (degenerate parameters).
    #[error("singular matrix in {0}")]
    Singular(String),
}

impl Classify for ModelError {
    /// Every variant is bad input but a singular matrix, which is a degenerate computation.
    fn kind(&self) -> ErrorKind {
        match self {
            Self::InvalidParameter(_)
            | Self::DelayNotMultiple { .. }
            | Self::UnknownPreset { .. }
            | Self::Toml(_) => ErrorKind::BadInput,
            Self::Singular(_) => ErrorKind::Numerical,
        }
    }
}

posture_core::error_helpers!(ModelError, invalid);

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, ModelError>;

#[cfg(test)]
mod kind_tests {
    use super::*;

    /// The kind each variant must have, by a match without a wildcard: a new variant of
    /// [`ModelError`] fails to compile here until it is classified.
    fn expected(e: &ModelError) -> ErrorKind {
        match e {
            ModelError::InvalidParameter(_)
            | ModelError::DelayNotMultiple { .. }
            | ModelError::UnknownPreset { .. }
            | ModelError::Toml(_) => ErrorKind::BadInput,
            ModelError::Singular(_) => ErrorKind::Numerical,
        }
    }

    #[test]
    fn every_variant_has_its_kind() {
        let every = [
            ModelError::invalid("dt", 0, "x"),
            ModelError::DelayNotMultiple {
                name: "motor_delay".into(),
                value_s: 0.013,
                dt_s: 0.01,
                below_s: 0.01,
                above_s: 0.02,
            },
            ModelError::UnknownPreset {
                name: "x".into(),
                valid: "li2012".into(),
            },
            ModelError::Toml("x".into()),
            ModelError::Singular("x".into()),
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
