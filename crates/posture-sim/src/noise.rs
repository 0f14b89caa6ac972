//! The one noise-scaling rule (ARCHITECTURE.md section 5).
//!
//! The first paper defines its noise level `σ` at a sampling interval of 0.1 s
//! ([`NOISE_REFERENCE_DT_S`]). So that the noise intensity, and with it the sway, does not
//! depend on `dt`:
//!
//! - state noise (white, on the four dimensionless states, added once per step) has per-step
//!   standard deviation `σ √(dt / 0.1 s)`, covariance `σ² (dt / 0.1 s) I`;
//! - torque (motor) noise is a real joint torque, band-limited by a first-order low-pass of
//!   time constant `τ`: `η(k+1) = a η(k) + √(1 - a²) σ ξ(k)`, `a = e^{-dt/τ}`, `ξ` standard
//!   normal, so that `σ` (in `M g L`) is its stationary standard deviation and its spectrum
//!   does not depend on `dt` (for `dt << τ`). It is held over each step.

use nalgebra::Matrix4;

/// Sampling interval at which the paper defines its noise levels, s.
pub const NOISE_REFERENCE_DT_S: f64 = 0.1;

/// Per-step standard deviation of state noise of level `sigma` at `dt_s`: `σ √(dt / 0.1 s)`.
pub fn state_sigma_per_step(sigma: f64, dt_s: f64) -> f64 {
    sigma * (dt_s / NOISE_REFERENCE_DT_S).sqrt()
}

/// Per-step process-noise covariance of state noise: `σ² (dt / 0.1 s) I`.
pub fn state_covariance(sigma: f64, dt_s: f64) -> Matrix4<f64> {
    let s = state_sigma_per_step(sigma, dt_s);
    Matrix4::identity() * (s * s)
}

/// The per-step autoregressive coefficient `a = e^{-dt/τ}` of the torque noise.
pub fn torque_ar(tau_s: f64, dt_s: f64) -> f64 {
    (-dt_s / tau_s).exp()
}

/// The standard deviation `√(1 - a²) σ` of the torque noise's per-step innovation.
pub fn torque_innovation_sigma(sigma: f64, tau_s: f64, dt_s: f64) -> f64 {
    let a = torque_ar(tau_s, dt_s);
    (1.0 - a * a).sqrt() * sigma
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaling_rule() {
        // Exact formulas; 1e-15 is rounding of sqrt, exp and products.
        const TOL: f64 = 1e-15;
        assert!((state_sigma_per_step(0.01, 0.01) - 0.01 * 0.1_f64.sqrt()).abs() < TOL);
        assert!((state_sigma_per_step(0.02, 0.1) - 0.02).abs() < TOL);
        assert!((state_covariance(0.01, 0.01)[(0, 0)] - 1e-5).abs() < TOL);
        assert!((torque_ar(0.1, 0.01) - (-0.1_f64).exp()).abs() < TOL);
        let s = torque_innovation_sigma(0.02, 0.1, 0.01);
        assert!((s * s - 0.02 * 0.02 * (1.0 - (-0.2_f64).exp())).abs() < TOL);
    }

    #[test]
    fn the_torque_process_is_stationary_at_sigma() {
        // Var η(k+1) = a² Var η(k) + (1 - a²) σ² keeps Var = σ²; 1e-15: rounding.
        for (tau, dt) in [(0.1, 0.005), (0.1, 0.01), (0.05, 0.02)] {
            let a = torque_ar(tau, dt);
            let s = torque_innovation_sigma(1.0, tau, dt);
            assert!((a * a + s * s - 1.0).abs() < 1e-15);
        }
    }
}
