//! Solutions of the Riccati equations.

use faer::{c64, Mat};
use nalgebra::SMatrix;

/// Solution of the discrete algebraic Riccati equation.
#[derive(Debug, Clone)]
pub struct DareSolution {
    /// Stabilizing solution `X = Xᵀ ⪰ 0` (n × n).
    pub x: Mat<f64>,
    /// Optimal gain `K = (R + BᵀXB)⁻¹(BᵀXA + Nᵀ)` (m × n), `u = −Kx`.
    pub k: Mat<f64>,
    /// Eigenvalues of `A − BK` (all of modulus < 1).
    pub closed_loop_eigenvalues: Vec<c64>,
    /// Relative residual (see the module documentation).
    pub residual: f64,
    /// Doubling steps performed.
    pub iterations: usize,
}

impl DareSolution {
    /// Spectral radius `max |λ(A − BK)|` (< 1).
    pub fn spectral_radius(&self) -> f64 {
        spectral_radius(&self.closed_loop_eigenvalues)
    }
}

/// Solution of the continuous algebraic Riccati equation.
#[derive(Debug, Clone)]
pub struct CareSolution {
    /// Stabilizing solution `X = Xᵀ ⪰ 0` (n × n).
    pub x: Mat<f64>,
    /// Optimal gain `K = R⁻¹(BᵀX + Nᵀ)` (m × n), `u = −Kx`.
    pub k: Mat<f64>,
    /// Eigenvalues of `A − BK` (all with negative real part).
    pub closed_loop_eigenvalues: Vec<c64>,
    /// Relative residual (see the module documentation).
    pub residual: f64,
    /// Doubling steps performed (for the shift that succeeded).
    pub iterations: usize,
    /// Cayley shift `γ` that was used.
    pub cayley_shift: f64,
}

impl CareSolution {
    /// Spectral abscissa `max Re λ(A − BK)` (< 0).
    pub fn spectral_abscissa(&self) -> f64 {
        spectral_abscissa(&self.closed_loop_eigenvalues)
    }
}

/// Solution of a small DARE on nalgebra fixed-size matrices (see [`super::solve_dare_fixed`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DareSolutionFixed<const N: usize, const M: usize> {
    /// Stabilizing solution `X`.
    pub x: SMatrix<f64, N, N>,
    /// Gain `K = (R + BᵀXB)⁻¹(BᵀXA + Nᵀ)`.
    pub k: SMatrix<f64, M, N>,
    /// Eigenvalues of `A − BK`.
    pub closed_loop_eigenvalues: Vec<c64>,
    /// Relative residual.
    pub residual: f64,
    /// Doubling steps performed.
    pub iterations: usize,
}

impl<const N: usize, const M: usize> DareSolutionFixed<N, M> {
    /// Spectral radius `max |λ(A − BK)|`.
    pub fn spectral_radius(&self) -> f64 {
        spectral_radius(&self.closed_loop_eigenvalues)
    }
}

/// `max |λ|` over a list of eigenvalues (0 for an empty list).
pub fn spectral_radius(eigenvalues: &[c64]) -> f64 {
    eigenvalues.iter().map(|l| l.norm()).fold(0.0, f64::max)
}

/// `max Re λ` over a list of eigenvalues (`−∞` for an empty list).
pub(crate) fn spectral_abscissa(eigenvalues: &[c64]) -> f64 {
    eigenvalues
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max)
}
