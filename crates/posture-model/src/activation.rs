//! First-order muscle activation per joint (second paper): `τ_a da/dt = u_c - a`.
//!
//! The command `u_c` (torque the nervous system asks for) reaches the joint as the activated
//! torque `a` through a first-order lag of time constant `τ_a` (`activation_tau_s`, default
//! 0.1 s, ARCHITECTURE.md section 6). As a state-space block for both joints
//! (`a = [a_ankle, a_hip]`):
//!
//! ```text
//! ȧ = -(1/τ_a) a + (1/τ_a) u_c,    torque = a        (A = -I/τ_a, B = I/τ_a, C = I, D = 0).
//! ```
//!
//! The time constant is in the caller's time unit (s in SI, `τ = t / β` when dimensionless);
//! the torque unit is whatever `u_c` is in (N m, or `M g L`).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::error::{ModelError, Result};

/// Default activation time constant, s (the second paper's muscle time constant).
pub const DEFAULT_ACTIVATION_TAU_S: f64 = 0.1;

/// The two-joint first-order activation block.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Activation {
    /// Time constant `τ_a`, in the caller's time unit.
    pub tau: f64,
}

impl Activation {
    /// The block with time constant `tau > 0`.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming `activation_tau` when `tau` is not finite and
    /// positive.
    pub fn new(tau: f64) -> Result<Self> {
        if !(tau.is_finite() && tau > 0.0) {
            return Err(ModelError::invalid(
                "activation_tau",
                tau,
                "a finite time constant > 0",
            ));
        }
        Ok(Self { tau })
    }

    /// `A = -I/τ_a` (2 × 2).
    pub fn a(&self) -> DMatrix<f64> {
        DMatrix::identity(2, 2) * (-1.0 / self.tau)
    }

    /// `B = I/τ_a` (2 × 2).
    pub fn b(&self) -> DMatrix<f64> {
        DMatrix::identity(2, 2) * (1.0 / self.tau)
    }

    /// `C = I` (2 × 2): the output is the activated torque itself.
    pub fn c(&self) -> DMatrix<f64> {
        DMatrix::identity(2, 2)
    }

    /// `D = 0` (2 × 2).
    pub fn d(&self) -> DMatrix<f64> {
        DMatrix::zeros(2, 2)
    }

    /// The (double) pole `-1/τ_a`.
    pub fn pole(&self) -> f64 {
        -1.0 / self.tau
    }
}
