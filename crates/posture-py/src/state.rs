//! The pickle form of the run results: the library's serde values as CBOR bytes.
//!
//! CBOR (ciborium) rather than JSON: it is binary (a 60 s trajectory is about a megabyte, not
//! three), keeps every `f64` bit for bit, and keeps NaN and infinities, which JSON cannot
//! represent. The bytes are an implementation detail of pickling, read back only by the same
//! version of the package (pickle's usual contract for extension types).

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::errors::internal;

/// `v` as CBOR bytes.
pub fn to_state<T: Serialize>(v: &T) -> PyResult<Vec<u8>> {
    let mut out = Vec::new();
    ciborium::into_writer(v, &mut out).map_err(internal)?;
    Ok(out)
}

/// A value back from the bytes of [`to_state`]; `ValueError` naming `what` for bytes that are
/// not such a value (a corrupted or foreign pickle).
pub fn from_state<T: DeserializeOwned>(what: &str, bytes: &[u8]) -> PyResult<T> {
    ciborium::from_reader(bytes).map_err(|e| {
        PyValueError::new_err(format!(
            "invalid {what} pickle state ({} bytes): {e}; expected the bytes that this \
             version of posture pickles",
            bytes.len()
        ))
    })
}
