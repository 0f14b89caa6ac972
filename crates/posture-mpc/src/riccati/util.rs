//! Small helpers shared by the Riccati solvers: input checks, symmetrization, eigenvalues.

use faer::{c64, Mat, MatRef};

use super::SYMMETRY_TOL;
use crate::error::{MpcError, Result};

pub(super) fn invalid(name: &str, value: impl std::fmt::Display, valid: &str) -> MpcError {
    MpcError::invalid(name, value, valid)
}

/// A `DimensionMismatch` naming `what` unless `m` is `rows × cols`.
pub(crate) fn check_shape(what: &str, m: MatRef<'_, f64>, rows: usize, cols: usize) -> Result<()> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(MpcError::DimensionMismatch {
            what: what.to_string(),
            expected: format!("{rows}x{cols}"),
            got: format!("{}x{}", m.nrows(), m.ncols()),
        });
    }
    Ok(())
}

pub(super) fn check_finite(what: &str, m: MatRef<'_, f64>) -> Result<()> {
    if m.is_all_finite() {
        Ok(())
    } else {
        Err(MpcError::NonFinite(what.to_string()))
    }
}

/// Checks near-symmetry and returns `(M + Mᵀ)/2`.
pub(super) fn symmetric_part(what: &str, m: MatRef<'_, f64>) -> Result<Mat<f64>> {
    let n = m.nrows();
    let s = Mat::from_fn(n, n, |i, j| 0.5 * (m[(i, j)] + m[(j, i)]));
    let asym = Mat::from_fn(n, n, |i, j| m[(i, j)] - m[(j, i)]).norm_l2();
    let scale = m.norm_l2();
    if asym > SYMMETRY_TOL * scale {
        return Err(invalid(
            what,
            format!("a matrix with relative asymmetry {:.3e}", asym / scale),
            "a symmetric matrix",
        ));
    }
    Ok(s)
}

pub(super) fn symmetrize(m: &mut Mat<f64>) {
    let n = m.nrows();
    for j in 0..n {
        for i in (j + 1)..n {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

pub(super) fn eigenvalues(what: &str, m: MatRef<'_, f64>) -> Result<Vec<c64>> {
    if !m.is_all_finite() {
        return Err(MpcError::NonFinite(what.to_string()));
    }
    m.eigenvalues().map_err(|e| {
        MpcError::SolverFailure(format!("eigenvalues of {what} did not converge ({e:?})"))
    })
}

pub(super) fn fmt_complex(l: c64) -> String {
    if l.im == 0.0 {
        format!("{:.6}", l.re)
    } else {
        format!("{:.6}{:+.6}i", l.re, l.im)
    }
}

pub(super) fn add_diagonal(m: &Mat<f64>, d: f64) -> Mat<f64> {
    let mut out = m.clone();
    for i in 0..out.nrows() {
        out[(i, i)] += d;
    }
    out
}

/// `res / denom` (or `res` when the terms are all zero): the relative residual of the module
/// documentation, for every solver.
pub(super) fn relative(res: f64, denom: f64) -> f64 {
    if denom > 0.0 {
        res / denom
    } else {
        res
    }
}
