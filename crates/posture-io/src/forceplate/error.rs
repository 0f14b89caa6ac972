//! The error type of the force-plate readers.

use std::path::PathBuf;

use posture_core::{Classify, ErrorKind, InvalidParameter};
use thiserror::Error;

/// Everything that can go wrong reading a force-plate file: always bad input (an unreadable
/// file, a wrong header, a bad number), each naming the file and the line and field.
#[derive(Debug, Error)]
pub enum ForcePlateError {
    /// The file cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The header lacks a column that was asked for, or is not the format's.
    #[error("{}: line {line}: {message}", path.display())]
    Header {
        /// The file.
        path: PathBuf,
        /// 1-based line number of the header.
        line: usize,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A field is not a finite number, or a row has the wrong number of fields.
    #[error("{}: line {line}, field {field}: {message}", path.display())]
    Field {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// Column name (or 1-based column number).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The record as a whole is unusable: too few samples, a non-constant sampling rate.
    #[error("{}: {message}", path.display())]
    Record {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A C3D file is damaged or truncated, or one of its parameters is missing or unusable.
    #[error("{}: {field}: {message}", path.display())]
    C3d {
        /// The file.
        path: PathBuf,
        /// The part of the file: `header`, `parameters`, `data`, a parameter as `GROUP:NAME`,
        /// `plate`, or `COP`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A reader option is out of range.
    #[error(transparent)]
    InvalidOption(#[from] InvalidParameter),
    /// The BDS recordings are not in the folder where they were looked for (it holds no
    /// `BDSinfoCOP-subset.tsv`): the bundled data of [`crate::data`] on a machine without the
    /// checkout the program was built from, or an environment variable naming the wrong folder.
    #[error(
        "no BDS recordings in {} (no BDSinfoCOP-subset.tsv there; that folder is {origin}): {hint}",
        dir.display()
    )]
    MissingData {
        /// The folder looked in.
        dir: PathBuf,
        /// How that folder was chosen (an environment variable, or the checkout's `data/`).
        origin: String,
        /// How to point at the data instead.
        hint: String,
    },
    /// The metrics of the record could not be computed.
    #[error("{}: {source}", path.display())]
    Metrics {
        /// The file.
        path: PathBuf,
        /// The metrics error.
        source: posture_metrics::MetricsError,
    },
}

impl Classify for ForcePlateError {
    /// Always [`ErrorKind::BadInput`] for these readers: an unreadable file to read is bad
    /// input too (ARCHITECTURE.md §7).
    fn kind(&self) -> ErrorKind {
        match self {
            Self::Io { .. }
            | Self::Header { .. }
            | Self::Field { .. }
            | Self::Record { .. }
            | Self::C3d { .. }
            | Self::InvalidOption(_)
            | Self::MissingData { .. } => ErrorKind::BadInput,
            Self::Metrics { source, .. } => source.kind(),
        }
    }
}

posture_core::error_helpers!(ForcePlateError);

impl ForcePlateError {
    /// [`ForcePlateError::InvalidOption`] by [`InvalidParameter::new`] (the value formatted
    /// compactly).
    pub(crate) fn invalid(
        name: impl Into<String>,
        value: impl std::fmt::Display,
        valid: impl Into<String>,
    ) -> Self {
        Self::InvalidOption(InvalidParameter::new(name, value, valid))
    }
}

/// Result alias of the force-plate readers.
pub type Result<T> = std::result::Result<T, ForcePlateError>;

#[cfg(test)]
mod kind_tests {
    use super::*;

    /// The kind each variant must have, by a match without a wildcard: a new variant of
    /// [`ForcePlateError`] fails to compile here until it is classified.
    fn expected(e: &ForcePlateError) -> ErrorKind {
        match e {
            ForcePlateError::Io { .. }
            | ForcePlateError::Header { .. }
            | ForcePlateError::Field { .. }
            | ForcePlateError::Record { .. }
            | ForcePlateError::C3d { .. }
            | ForcePlateError::InvalidOption(_)
            | ForcePlateError::MissingData { .. }
            | ForcePlateError::Metrics { .. } => ErrorKind::BadInput,
        }
    }

    #[test]
    fn every_variant_has_its_kind() {
        let p = || std::path::PathBuf::from("x");
        let every = [
            ForcePlateError::Io {
                path: p(),
                source: std::io::Error::from_raw_os_error(2),
            },
            ForcePlateError::Header {
                path: p(),
                line: 1,
                message: "x".into(),
            },
            ForcePlateError::Field {
                path: p(),
                line: 1,
                field: "x".into(),
                message: "x".into(),
            },
            ForcePlateError::Record {
                path: p(),
                message: "x".into(),
            },
            ForcePlateError::C3d {
                path: p(),
                field: "x".into(),
                message: "x".into(),
            },
            ForcePlateError::invalid("rate", 0, "x"),
            ForcePlateError::MissingData {
                dir: p(),
                origin: "x".into(),
                hint: "x".into(),
            },
            ForcePlateError::Metrics {
                path: p(),
                source: posture_metrics::MetricsError::InvalidParameter(InvalidParameter::new(
                    "dt", 0, "x",
                )),
            },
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
