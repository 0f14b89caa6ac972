//! `posture-core`: what every library crate of posture shares about errors, and nothing else.
//!
//! - [`InvalidParameter`]: the one error for a parameter out of range (`invalid NAME = VALUE:
//!   VALID`), built by one constructor that formats the value compactly ([`compact`], [`Num`]),
//!   so an absurd `3e38` reads as `3e38`, never as 39 digits. Every library error enum wraps it.
//! - [`ErrorKind`] and [`Classify`]: the one classification of errors. Every library error
//!   enum implements [`Classify::kind`]; the CLI maps the kind to its exit code and the Python
//!   binding to its exception type, each in one table (see [`ErrorKind`]).
//! - [`Cancel`] and [`Interrupted`]: the one stop flag every long computation checks, and the
//!   error it returns when stopped ([`ErrorKind::Interrupted`]).

mod cancel;
mod num;

pub use cancel::{Cancel, Interrupted};
pub use num::{compact, fmt_num, Num};

use thiserror::Error;

/// What kind of failure an error is: the one classification behind the CLI's exit codes and
/// the Python binding's exception types.
///
/// | kind                        | meaning                                                       | CLI exit code | Python exception          |
/// |-----------------------------|---------------------------------------------------------------|---------------|---------------------------|
/// | [`ErrorKind::BadInput`]     | the caller's input is wrong (a parameter, a file to read)     | 2             | `ValueError`              |
/// | [`ErrorKind::Numerical`]    | a computation failed on valid input (no stabilizing solution, no convergence, a singular matrix, a non-finite value) | 1 | `posture.SolverError` (a `RuntimeError`) |
/// | [`ErrorKind::Io`]           | the operating system failed an output (a write error, a full disk) | 1        | `OSError`                 |
/// | [`ErrorKind::Interrupted`]  | the run was stopped by Ctrl-C / SIGTERM                       | 130           | `KeyboardInterrupt`       |
///
/// Standard output closed by its reader (`EPIPE`) is not an error kind: the CLI ends quietly
/// with 141 (`128 + SIGPIPE`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// The caller's input is wrong: a parameter out of range, a file to read that is
    /// unreadable or not of the expected format, an unusable output path.
    BadInput,
    /// A computation failed although its input was accepted: a Riccati equation without a
    /// stabilizing solution, an iteration that did not converge, a singular matrix, a
    /// non-finite value.
    Numerical,
    /// The operating system failed an operation on a file (creating, writing, renaming; a
    /// full disk).
    Io,
    /// The run was stopped by the user (Ctrl-C, SIGTERM).
    Interrupted,
}

impl ErrorKind {
    /// Every kind, for tables and tests that must cover them all.
    pub const ALL: [ErrorKind; 4] = [
        ErrorKind::BadInput,
        ErrorKind::Numerical,
        ErrorKind::Io,
        ErrorKind::Interrupted,
    ];
}

/// An error that knows its [`ErrorKind`]. Implemented by every library error enum, each by a
/// `match` without a wildcard, so that a new variant does not compile until it is classified.
pub trait Classify {
    /// The kind of this error.
    fn kind(&self) -> ErrorKind;

    /// `true` when the caller's input caused the error (`kind() == ErrorKind::BadInput`).
    fn is_bad_input(&self) -> bool {
        self.kind() == ErrorKind::BadInput
    }
}

/// The inherent helpers of a library error enum that implements [`Classify`], written once:
/// `kind()` and `is_bad_input()` (callable without importing the trait) and, with
/// `invalid`, the `invalid(name, value, valid)` constructor of its
/// `InvalidParameter(InvalidParameter)` variant by [`InvalidParameter::new`] (the value
/// formatted compactly).
///
/// ```text
/// posture_core::error_helpers!(SimError, invalid);
/// ```
#[macro_export]
macro_rules! error_helpers {
    ($t:ty) => {
        impl $t {
            /// `true` when the caller's input caused the error ([`Classify::kind`] is
            /// [`ErrorKind::BadInput`]: exit code 2, Python `ValueError`).
            ///
            /// [`Classify::kind`]: $crate::Classify::kind
            /// [`ErrorKind::BadInput`]: $crate::ErrorKind::BadInput
            pub fn is_bad_input(&self) -> bool {
                $crate::Classify::is_bad_input(self)
            }

            /// The kind of this error ([`Classify::kind`], callable without importing the
            /// trait).
            ///
            /// [`Classify::kind`]: $crate::Classify::kind
            pub fn kind(&self) -> $crate::ErrorKind {
                $crate::Classify::kind(self)
            }
        }
    };
    ($t:ty, invalid) => {
        $crate::error_helpers!($t);
        impl $t {
            /// The `InvalidParameter` variant by [`InvalidParameter::new`] (the value
            /// formatted compactly).
            ///
            /// [`InvalidParameter::new`]: $crate::InvalidParameter::new
            pub fn invalid(
                name: impl Into<String>,
                value: impl std::fmt::Display,
                valid: impl Into<String>,
            ) -> Self {
                Self::InvalidParameter($crate::InvalidParameter::new(name, value, valid))
            }
        }
    };
}

/// A parameter that is non-finite, out of range or inconsistent with another: it names the
/// parameter as the user knows it, the value given and what would have been valid, so that a
/// front end can print it as is (`invalid trunk.com = 2: a number in (0, 1)`). Always
/// [`ErrorKind::BadInput`].
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[error("invalid {name} = {value}: {valid}")]
pub struct InvalidParameter {
    /// Parameter name as the user knows it (for example `trunk.com`, `cop[12]`, `--noise`).
    pub name: String,
    /// The offending value, formatted ([`compact`]: huge or tiny numbers in e-notation).
    pub value: String,
    /// The valid range or set, in words.
    pub valid: String,
}

impl InvalidParameter {
    /// The error for `name = value`, with `valid` saying what would have been valid. The value
    /// is formatted by its `Display` and then made compact ([`compact`]): a number such as
    /// `3e38` printed by `{}` as 39 digits reads `3e38`. This is the one constructor every
    /// `invalid(...)` helper of the libraries goes through.
    pub fn new(
        name: impl Into<String>,
        value: impl std::fmt::Display,
        valid: impl Into<String>,
    ) -> Self {
        Self {
            name: name.into(),
            value: compact(value.to_string()),
            valid: valid.into(),
        }
    }
}

impl Classify for InvalidParameter {
    fn kind(&self) -> ErrorKind {
        ErrorKind::BadInput
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_and_tiny_values_print_in_e_notation() {
        let e = InvalidParameter::new("q", 3e38, "a number in (0, 1e6]");
        assert_eq!(e.to_string(), "invalid q = 3e38: a number in (0, 1e6]");
        assert_eq!(InvalidParameter::new("dt", 2.5e-12, "x").value, "2.5e-12");
        assert_eq!(
            InvalidParameter::new("dt", f64::MAX, "x").value,
            "1.7976931348623157e308"
        );
    }

    #[test]
    fn everyday_values_and_words_are_unchanged() {
        assert_eq!(InvalidParameter::new("a", 0.25, "x").value, "0.25");
        assert_eq!(InvalidParameter::new("a", -3, "x").value, "-3");
        assert_eq!(
            InvalidParameter::new("a", u64::MAX, "x").value,
            "18446744073709551615"
        );
        assert_eq!(InvalidParameter::new("a", f64::NAN, "x").value, "NaN");
        assert_eq!(
            InvalidParameter::new("a", f64::NEG_INFINITY, "x").value,
            "-inf"
        );
        assert_eq!(
            InvalidParameter::new("cop", "a series of 2 samples", "x").value,
            "a series of 2 samples"
        );
        assert_eq!(
            InvalidParameter::new("s", "lqg", "x").to_string(),
            "invalid s = lqg: x"
        );
    }

    #[test]
    fn an_invalid_parameter_is_bad_input() {
        let e = InvalidParameter::new("a", 1, "x");
        assert_eq!(e.kind(), ErrorKind::BadInput);
        assert!(e.is_bad_input());
    }

    #[test]
    fn all_lists_every_kind_once() {
        for k in ErrorKind::ALL {
            // A match without a wildcard: a new kind fails to compile here until listed.
            let listed = match k {
                ErrorKind::BadInput
                | ErrorKind::Numerical
                | ErrorKind::Io
                | ErrorKind::Interrupted => true,
            };
            assert!(listed);
            assert_eq!(ErrorKind::ALL.iter().filter(|&&x| x == k).count(), 1);
        }
    }
}
