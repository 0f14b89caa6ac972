//! The band-limited-noise Kalman filter's steady state (`kalman_colored::steady_state_filter`)
//! with exact measurements, where the innovation covariance is ill-conditioned: it converges
//! for every tested noise time constant and step, li2012's torque-noise case among them
//! (which used to end in `NoConvergence` with changes of 1e-15 on a covariance of 2.6e-5),
//! and what it returns is a fixed point of the recursion.

mod common;

use common::model;
use nalgebra::{Matrix4, SMatrix};
use posture_mpc::kalman_colored::{augmented_model, steady_state_filter, ColoredNoise};

/// Relative change of `P` under one more step of the recursion that a returned steady state
/// may show: the filter's own acceptance bound for a recursion that rounding keeps from
/// its strict tolerance (about eight digits of the gain).
const FIXED_POINT_REL_TOL: f64 = 1e-8;

/// One step of the filter Riccati recursion for `y = [I 0] z` (exact measurements).
fn riccati_step<const N: usize>(
    f: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    p: &SMatrix<f64, N, N>,
) -> SMatrix<f64, N, N> {
    let prior = f * p * f.transpose() + q;
    let s: Matrix4<f64> = prior.fixed_view::<4, 4>(0, 0).into_owned();
    let s_inv = s.pseudo_inverse(1e-12 * s.norm()).unwrap();
    let ph: SMatrix<f64, N, 4> = prior.fixed_view::<N, 4>(0, 0).into_owned();
    let next = prior - ph * s_inv * ph.transpose();
    (next + next.transpose()) * 0.5
}

#[test]
fn exact_measurements_with_torque_noise_converge_to_a_fixed_point() {
    for &dt_s in &[0.005, 0.01, 0.02] {
        let m = model(dt_s);
        for &tau_s in &[0.05, 0.1, 1.0, 10.0] {
            let noise = ColoredNoise {
                state_sigma: 0.0,
                torque_sigma: 0.01,
                torque_ar: (-dt_s / tau_s).exp(),
                sensor_sigma: 0.0,
            };
            let (f, _g, q) = augmented_model(&m, &noise);
            let (p, k) = steady_state_filter(&f, &q, 0.0)
                .unwrap_or_else(|e| panic!("dt {dt_s} tau {tau_s}: {e}"));
            assert!(p.iter().chain(k.iter()).all(|v| v.is_finite()));
            let next = riccati_step(&f, &q, &p);
            let rel = (next - p).norm() / p.norm().max(q.norm());
            assert!(
                rel <= FIXED_POINT_REL_TOL,
                "dt {dt_s} tau {tau_s}: one more step changes P by {rel:e} of its norm"
            );
            // Exact measurements: the measured block of the posterior is (nearly) zero, the
            // noise states keep a positive variance.
            let measured = p.fixed_view::<4, 4>(0, 0).norm();
            assert!(
                measured <= 1e-9 * p.norm(),
                "dt {dt_s} tau {tau_s}: {measured:e}"
            );
            assert!(p[(4, 4)] > 0.0 && p[(5, 5)] > 0.0, "dt {dt_s} tau {tau_s}");
        }
    }
}
