//! The errors of the binding: every library error becomes a Python exception by its
//! [`ErrorKind`], through one table ([`exception`]).
//!
//! | kind                       | exception                                      |
//! |----------------------------|------------------------------------------------|
//! | [`ErrorKind::BadInput`]    | `ValueError` (the message names the parameter, its value and what is valid) |
//! | [`ErrorKind::Numerical`]   | `posture.SolverError`, a subclass of `RuntimeError` |
//! | [`ErrorKind::Io`]          | `OSError` (only a real failure of the operating system: a write error, a full disk) |
//! | [`ErrorKind::Interrupted`] | `KeyboardInterrupt`                            |
//!
//! [`Error`] converts from every library error (`From<ModelError>`, `From<MpcError>`, ...)
//! and from `PyErr`, and into `PyErr` (pyo3 accepts `Result<T, E>` with `E: Into<PyErr>`);
//! the `*_err` functions are that conversion for the `map_err` call sites.

use posture_core::{Classify, ErrorKind, InvalidParameter};
use posture_io::forceplate::ForcePlateError;
use posture_io::IoError;
use posture_metrics::MetricsError;
use posture_model::ModelError;
use posture_mpc::MpcError;
use posture_sim::SimError;
use posture_study::StudyError;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyValueError};
use pyo3::PyErr;

pyo3::create_exception!(
    posture,
    SolverError,
    PyRuntimeError,
    "A solver failed: a Riccati equation without a stabilizing solution (not stabilizable / \
     not detectable), an iteration that did not converge, a non-finite value, a singular \
     matrix, or both the NQR's Newton method and its Clarabel fallback failing."
);

/// The one table of the binding: the Python exception of an error of `kind`.
pub fn exception(kind: ErrorKind, message: String) -> PyErr {
    match kind {
        ErrorKind::BadInput => PyValueError::new_err(message),
        ErrorKind::Numerical => SolverError::new_err(message),
        ErrorKind::Io => PyOSError::new_err(message),
        ErrorKind::Interrupted => PyKeyboardInterrupt::new_err(message),
    }
}

/// An error of the binding: a library error (its kind and message) or a Python exception
/// already raised (by an argument's conversion, a callback, a signal handler).
#[derive(Debug)]
pub enum Error {
    /// An error of the libraries, raised as [`exception`] of its kind.
    Library {
        /// Its classification.
        kind: ErrorKind,
        /// Its message, as the library writes it.
        message: String,
    },
    /// A Python exception, raised as is.
    Python(PyErr),
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Self {
        Self::Python(e)
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> Self {
        match e {
            Error::Library { kind, message } => exception(kind, message),
            Error::Python(e) => e,
        }
    }
}

/// `From` each classified library error: its kind and its message.
macro_rules! from_classified {
    ($($t:ty),* $(,)?) => {
        $(impl From<$t> for Error {
            fn from(e: $t) -> Self {
                Self::Library { kind: Classify::kind(&e), message: e.to_string() }
            }
        })*
    };
}

from_classified!(
    InvalidParameter,
    ModelError,
    MpcError,
    MetricsError,
    SimError,
    StudyError,
    IoError,
    ForcePlateError,
);

/// `ModelError` to its Python exception (by [`exception`]).
pub fn model_err(e: ModelError) -> PyErr {
    Error::from(e).into()
}

/// `MpcError` to its Python exception (by [`exception`]).
pub fn mpc_err(e: MpcError) -> PyErr {
    Error::from(e).into()
}

/// `MetricsError` to its Python exception (by [`exception`]).
pub fn metrics_err(e: MetricsError) -> PyErr {
    Error::from(e).into()
}

/// `SimError` to its Python exception (by [`exception`]); a recorder that failed is an
/// `OSError`.
pub fn sim_err(e: SimError) -> PyErr {
    Error::from(e).into()
}

/// `StudyError` to its Python exception (by [`exception`]).
pub fn study_err(e: StudyError) -> PyErr {
    Error::from(e).into()
}

/// `IoError` to its Python exception (by [`exception`]): `ValueError` for bad input,
/// `OSError` only for a failure of the operating system.
pub fn io_err(e: IoError) -> PyErr {
    Error::from(e).into()
}

/// `ForcePlateError` to its Python exception (by [`exception`]; always bad input).
pub fn forceplate_err(e: ForcePlateError) -> PyErr {
    Error::from(e).into()
}

/// A `ValueError` in the libraries' format, `invalid NAME = VALUE: VALID`, by the libraries'
/// one constructor ([`InvalidParameter::new`]: huge or tiny numbers in e-notation).
pub fn invalid(name: &str, value: impl std::fmt::Display, valid: &str) -> PyErr {
    Error::from(InvalidParameter::new(name, value, valid)).into()
}

/// A serialization failure (cannot happen for the library's types).
pub fn internal(e: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(format!("internal error in the posture binding: {e}"))
}
