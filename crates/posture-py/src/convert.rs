//! Copying library values into Python objects: serde values to dicts and lists, matrices and
//! columns to numpy arrays, numpy array-likes to `Vec<f64>`. No arithmetic.

use nalgebra::{Complex, Dim, Matrix, RawStorage};
use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use serde::Serialize;
use serde_json::Value;

use crate::errors::{internal, invalid};

/// A JSON value as the equivalent Python object (`null` -> `None`, objects -> `dict`, ...).
pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => {
            if n.is_f64() {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let list = PyList::empty(py);
            for x in a {
                list.append(json_to_py(py, x)?)?;
            }
            list.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// Any serializable library value as a Python object, with its serde (= CLI JSON) keys.
pub fn to_py<'py, T: Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    let value = serde_json::to_value(v).map_err(internal)?;
    json_to_py(py, &value)
}

/// A nalgebra matrix as a 2-D numpy array of the same shape.
pub fn matrix<'py, R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    py: Python<'py>,
    m: &Matrix<f64, R, C, S>,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// A faer matrix as a 2-D numpy array of the same shape.
pub fn faer_matrix<'py>(py: Python<'py>, m: &faer::Mat<f64>) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// Complex numbers as a 1-D `complex128` array.
pub fn complex<'py>(py: Python<'py>, v: &[Complex<f64>]) -> Bound<'py, PyArray1<Complex<f64>>> {
    PyArray1::from_slice(py, v)
}

/// Rows of `K` numbers as an `(n, K)` array.
pub fn rows<'py, const K: usize>(py: Python<'py>, v: &[[f64; K]]) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((v.len(), K), |(i, j)| v[i][j]).into_pyarray(py)
}

/// Columns `lo..hi` of rows of `K` numbers as an `(n, hi - lo)` array.
pub fn columns<'py, const K: usize>(
    py: Python<'py>,
    v: &[[f64; K]],
    lo: usize,
    hi: usize,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((v.len(), hi - lo), |(i, j)| v[i][lo + j]).into_pyarray(py)
}

/// A 1-D numpy array (or anything numpy converts to one of float64) as a `Vec<f64>`.
pub fn series(a: &PyArrayLike1<'_, f64, AllowTypeChange>) -> Vec<f64> {
    a.as_array().to_vec()
}

/// `obj` as a 1-D array of reals: a complex array (or a list with a complex number) is a
/// `ValueError` naming `name`, where numpy's conversion would drop the imaginary parts with
/// only a warning.
pub fn real_array1<'py>(
    name: &str,
    obj: &Bound<'py, PyAny>,
) -> PyResult<PyArrayLike1<'py, f64, AllowTypeChange>> {
    refuse_complex(name, obj)?;
    obj.extract()
}

/// `obj` as a `Vec<f64>` of reals ([`real_array1`]: a complex array is a `ValueError` naming
/// `name`).
pub fn real_series(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    Ok(series(&real_array1(name, obj)?))
}

/// `obj` is not a complex array (numpy's `iscomplexobj`): a `ValueError` naming `name` if it
/// is, where numpy's conversion would drop the imaginary parts with only a warning.
pub fn refuse_complex(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<()> {
    let complex = obj
        .py()
        .import("numpy")?
        .call_method1("iscomplexobj", (obj,))?
        .is_truthy()?;
    if complex {
        let shown = obj.repr().map_or_else(|_| "?".into(), |r| r.to_string());
        return Err(invalid(
            name,
            shown.chars().take(80).collect::<String>(),
            "real numbers (a complex array is not truncated to its real part)",
        ));
    }
    Ok(())
}

/// A state `[θ1, θ2, θ̇1, θ̇2]` from a 1-D array-like of 4 numbers.
pub fn state4(name: &str, a: &PyArrayLike1<'_, f64, AllowTypeChange>) -> PyResult<[f64; 4]> {
    let v = a.as_array();
    if v.len() != 4 {
        return Err(invalid(
            name,
            format!("an array of {} numbers", v.len()),
            "4 numbers [theta1 (rad), theta2 (rad), theta1_dot (rad/s), theta2_dot (rad/s)]",
        ));
    }
    Ok([v[0], v[1], v[2], v[3]])
}

/// A Python integer keyword of any size: one beyond `i64` is kept as its text, so that the
/// range check names the keyword in a `ValueError` instead of pyo3 raising an unnamed
/// `OverflowError` while extracting it.
#[derive(Debug, Clone)]
pub enum Int {
    /// An integer in `i64`.
    Small(i64),
    /// A larger one (positive or negative), as Python writes it.
    Huge(String),
}

impl<'py> FromPyObject<'py> for Int {
    fn extract_bound(ob: &Bound<'py, PyAny>) -> PyResult<Self> {
        match ob.extract::<i64>() {
            Ok(v) => Ok(Int::Small(v)),
            Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(ob.py()) => {
                Ok(Int::Huge(ob.str()?.to_string()))
            }
            Err(e) => Err(e),
        }
    }
}

impl From<i64> for Int {
    fn from(v: i64) -> Self {
        Int::Small(v)
    }
}

impl std::fmt::Display for Int {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Int::Small(v) => write!(f, "{v}"),
            Int::Huge(t) => f.write_str(t),
        }
    }
}

/// A non-negative Python integer as `usize` (a `ValueError` naming `name`, its value and
/// `valid` otherwise: negative, or beyond 64 bits).
pub fn count(name: &str, v: impl Into<Int>, valid: &str) -> PyResult<usize> {
    let v = v.into();
    match v {
        Int::Small(i) => usize::try_from(i).map_err(|_| invalid(name, i, valid)),
        Int::Huge(_) => Err(invalid(name, &v, valid)),
    }
}
