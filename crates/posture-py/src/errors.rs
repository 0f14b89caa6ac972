//! Mapping of the library errors to Python exceptions.
//!
//! - Bad input (`InvalidParameter`, `DelayNotMultiple`, `UnknownPreset`, `Toml`,
//!   `DimensionMismatch`): `ValueError`, with the library's message (it names the parameter,
//!   its value and what is valid).
//! - Solver trouble (`NotStabilizable`, `NotDetectable`, `NoConvergence`, `NonFinite`,
//!   `Singular`, `SolverFailure`): `posture.SolverError`, a subclass of `RuntimeError`.
//! - File errors of `posture-io`: `ValueError` for bad input (unreadable or foreign MCAP
//!   file, unusable output path), `OSError` for failures (write error, full disk).

use posture_io::IoError;
use posture_metrics::MetricsError;
use posture_model::ModelError;
use posture_mpc::MpcError;
use posture_sim::SimError;
use posture_study::StudyError;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::PyErr;

pyo3::create_exception!(
    posture,
    SolverError,
    PyRuntimeError,
    "A solver failed: a Riccati equation without a stabilizing solution (not stabilizable / \
     not detectable), an iteration that did not converge, a non-finite value, a singular \
     matrix, or both the NQR's Newton method and its Clarabel fallback failing."
);

/// The one classification of the libraries (`is_bad_input`) to an exception type.
fn classified(bad_input: bool, message: String) -> PyErr {
    if bad_input {
        PyValueError::new_err(message)
    } else {
        SolverError::new_err(message)
    }
}

/// `ModelError` to a Python exception.
pub fn model_err(e: ModelError) -> PyErr {
    classified(e.is_bad_input(), e.to_string())
}

/// `MpcError` to a Python exception.
pub fn mpc_err(e: MpcError) -> PyErr {
    classified(e.is_bad_input(), e.to_string())
}

/// `MetricsError` to a Python exception.
pub fn metrics_err(e: MetricsError) -> PyErr {
    classified(e.is_bad_input(), e.to_string())
}

/// `SimError` to a Python exception; a recorder that failed (an output file that cannot be
/// written, a full disk) is an `OSError`, not a solver failure.
pub fn sim_err(e: SimError) -> PyErr {
    match e {
        SimError::Recorder(m) => PyOSError::new_err(m),
        e => classified(e.is_bad_input(), e.to_string()),
    }
}

/// `StudyError` to a Python exception: a wrapped `SimError`, `ModelError` or `MetricsError` as
/// those are,
/// the study's own bad input a `ValueError`.
pub fn study_err(e: StudyError) -> PyErr {
    match e {
        StudyError::Sim(e) => sim_err(e),
        StudyError::Model(e) => model_err(e),
        StudyError::Metrics(e) => metrics_err(e),
        e => classified(e.is_bad_input(), e.to_string()),
    }
}

/// `IoError` to a Python exception: `ValueError` for bad input (a file that is not one of
/// ours, an unusable output path), `OSError` for failures (a write error, a full disk).
pub fn io_err(e: IoError) -> PyErr {
    if e.is_bad_input() {
        PyValueError::new_err(e.to_string())
    } else {
        PyOSError::new_err(e.to_string())
    }
}

/// A `ValueError` in the libraries' format: `invalid NAME = VALUE: VALID`.
pub fn invalid(name: &str, value: impl std::fmt::Display, valid: &str) -> PyErr {
    PyValueError::new_err(format!("invalid {name} = {value}: {valid}"))
}

/// A serialization failure (cannot happen for the library's types).
pub fn internal(e: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(format!("internal error in the posture binding: {e}"))
}
