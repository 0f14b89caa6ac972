//! Settings of the Riccati solvers.

use serde::{Deserialize, Serialize};

use super::util::invalid;
use crate::error::Result;

/// Most doubling steps of a Riccati solve (`[controller.riccati] max_iter`). Doubling converges
/// quadratically, in `≈ log₂(log ε / log ρ)` steps: 16 for a closed-loop spectral radius
/// `ρ = 0.999`, 1000 only for `ρ` within `1e-300` of 1. One step is a few `O(n³)` products of
/// the (at most 500-dimensional) augmented system, so the cap bounds a design to seconds;
/// `max_iter = 1e9` was accepted.
pub const MAX_RICCATI_ITERATIONS: usize = 1000;

/// Settings of the Riccati solvers (Clarabel.rs style: a plain struct with public fields, a
/// documented [`Default`], chainable setters and [`RiccatiSettings::validate`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RiccatiSettings {
    /// Convergence tolerance on the relative change of the doubling iterate,
    /// `‖H_{k+1} − H_k‖_F ≤ tol · ‖H_{k+1}‖_F`. Default `1e-13`.
    pub tol: f64,
    /// Stagnation tolerance: once the relative change is below `stagnation_tol` and stops
    /// decreasing (the rounding floor of an ill-conditioned problem), the iterate is
    /// accepted. Default `1e-9`.
    pub stagnation_tol: f64,
    /// Maximum number of doubling steps. Quadratic convergence needs
    /// `≈ log₂(log ε / log ρ)` steps (about 16 for `ρ = 0.999`). Default `100`, at most
    /// [`MAX_RICCATI_ITERATIONS`].
    pub max_iter: usize,
    /// A converged (and Newton-polished) solution whose relative residual exceeds this is
    /// rejected with [`MpcError::NoConvergence`](crate::MpcError::NoConvergence). A safety net against garbage, whose
    /// residual is `O(1)`; well-conditioned problems reach `O(n ε)`, ill-conditioned ones
    /// (nearly uncontrollable, `‖X‖ ≫ ‖Q‖`) legitimately stop higher. Default `1e-6`.
    pub max_residual: f64,
    /// Cayley shift `γ > 0` for the continuous equation; `None` (default) picks
    /// `γ = ‖Ham‖_F / √(2n)` from the Hamiltonian `[[Ã, −G], [−Q̃, −Ãᵀ]]` and retries with
    /// other shifts if `Ã − γI` is nearly singular.
    pub cayley_shift: Option<f64>,
}

impl Default for RiccatiSettings {
    fn default() -> Self {
        Self {
            tol: 1e-13,
            stagnation_tol: 1e-9,
            max_iter: 100,
            max_residual: 1e-6,
            cayley_shift: None,
        }
    }
}

impl RiccatiSettings {
    /// Sets [`RiccatiSettings::tol`].
    pub fn with_tol(mut self, tol: f64) -> Self {
        self.tol = tol;
        self
    }

    /// Sets [`RiccatiSettings::max_iter`].
    pub fn with_max_iter(mut self, max_iter: usize) -> Self {
        self.max_iter = max_iter;
        self
    }

    /// Sets [`RiccatiSettings::max_residual`].
    pub fn with_max_residual(mut self, max_residual: f64) -> Self {
        self.max_residual = max_residual;
        self
    }

    /// Sets [`RiccatiSettings::cayley_shift`].
    pub fn with_cayley_shift(mut self, gamma: f64) -> Self {
        self.cayley_shift = Some(gamma);
        self
    }

    /// Checks every field: tolerances finite and positive, `max_iter ≥ 1`, shift `> 0`.
    pub fn validate(&self) -> Result<()> {
        let positive = |name: &str, v: f64| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(name, v, "a finite number > 0"))
            }
        };
        positive("riccati tol", self.tol)?;
        positive("riccati stagnation_tol", self.stagnation_tol)?;
        positive("riccati max_residual", self.max_residual)?;
        if let Some(g) = self.cayley_shift {
            positive("riccati cayley_shift", g)?;
        }
        if self.max_iter == 0 || self.max_iter > MAX_RICCATI_ITERATIONS {
            return Err(invalid(
                "riccati max_iter",
                self.max_iter,
                &format!("an integer in [1, {MAX_RICCATI_ITERATIONS}] (MAX_RICCATI_ITERATIONS)"),
            ));
        }
        Ok(())
    }
}
