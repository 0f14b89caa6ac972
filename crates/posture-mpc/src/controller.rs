//! The [`Controller`] trait shared by the LQR and the NQR.
//!
//! # Timing convention (ARCHITECTURE.md sections 3-4)
//!
//! At step `k` the controller is handed the estimate of the body state at the step at which
//! the command it issues now will act, `x̂(k + n_a | k)` (the estimator has already predicted
//! across the sensory and motor delays using the torques it knows it has commanded). It
//! returns the command `u_c(k)`, which the plant applies at step `k + n_a`. All quantities are
//! in the first paper's dimensionless units (angles rad, rates `d/dτ`, torques in `M g L`).

use nalgebra::{Vector2, Vector4};
use serde::{Deserialize, Serialize};

use crate::error::Result;

/// Which algorithm produced a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Backend {
    /// Linear state feedback `u = -K x`.
    Lqr,
    /// Damped Newton with the Riccati-recursion KKT solve.
    Newton,
    /// Clarabel's interior-point method on the second-order-cone form (fallback).
    Clarabel,
}

/// What happened inside one controller call. Always reported; never an error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ControlStatus {
    /// Which backend produced the command that was returned.
    pub backend: Backend,
    /// Iterations of that backend (0 for LQR).
    pub iterations: usize,
    /// Final Newton decrement `λ²/2` (Newton) or duality gap (Clarabel); 0 for LQR.
    pub decrement: f64,
    /// `true` when Newton failed and Clarabel was used instead.
    pub fell_back: bool,
    /// Wall-clock time spent in the call, seconds.
    pub time_s: f64,
}

impl ControlStatus {
    /// Status of a closed-form linear feedback evaluation.
    pub fn lqr(time_s: f64) -> Self {
        Self {
            backend: Backend::Lqr,
            iterations: 0,
            decrement: 0.0,
            fell_back: false,
            time_s,
        }
    }
}

/// A feedback controller for the (delay-compensated) posture problem.
pub trait Controller: Send {
    /// Short name (`"lqr"`, `"nqr"`).
    fn name(&self) -> &'static str;

    /// The command `u_c(k)` (dimensionless torques `[u_ankle, u_hip] / (M g L)`) for the
    /// predicted state `x̂(k + n_a | k)` (dimensionless `[θ1, θ2, dθ1/dτ, dθ2/dτ]`).
    fn command(&mut self, predicted_state: &Vector4<f64>) -> Result<(Vector2<f64>, ControlStatus)>;

    /// [`Controller::command`] that `cancel` can stop part-way (an iterative solve checks it
    /// every iteration and then fails with [`crate::MpcError::Interrupted`]). The default,
    /// for controllers whose command is a fixed, short computation, ignores `cancel`.
    fn command_cancellable(
        &mut self,
        predicted_state: &Vector4<f64>,
        cancel: posture_core::Cancel<'_>,
    ) -> Result<(Vector2<f64>, ControlStatus)> {
        let _ = cancel;
        self.command(predicted_state)
    }

    /// Forget any warm-start information (start of a new run).
    fn reset(&mut self) {}
}
