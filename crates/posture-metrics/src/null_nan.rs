//! Metrics undefined for a record are NaN in Rust and `null` in JSON (JSON has no NaN; serde_json
//! writes a non-finite `f64` as `null`). [`f64()`] reads such a `null` back as NaN, so a summary
//! with undefined metrics (a run of one step, a run that falls at once) reads back from the
//! files it was written to (`#[serde(deserialize_with = "posture_metrics::null_nan::f64")]`).

use serde::{Deserialize, Deserializer};

/// A number, or `null` read as NaN.
///
/// # Errors
/// The deserializer's error for anything that is neither a number nor `null`.
pub fn f64<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Option::<f64>::deserialize(d).map(|v| v.unwrap_or(f64::NAN))
}
