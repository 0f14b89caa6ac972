//! The Kalman filter/predictor in closed loop with the LQR on the default body
//! (dimensionless units, seeded noise):
//!
//! - with zero sensor noise it is the exact delay predictor (identical arithmetic) and, in a
//!   noise-free run, predicts the true state `x(k + n_a)`;
//! - with noise its innovations are white and have the predicted covariance; a filter with a
//!   wrong noise model fails the same statistics (so the checks can fail);
//! - it predicts better than the exact predictor applied to noisy measurements.

mod common;

use common::model;
use nalgebra::{Matrix4, Vector2, Vector4};
use posture_model::{DelaySteps, DiscreteModel};
use posture_mpc::kalman::{KalmanNoise, KalmanPredictor};
use posture_mpc::lqr::{design, LqrDesign, LqrWeights};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Samples used for the statistics (after [`BURN_IN`]).
const SAMPLES: usize = 40_000;
/// Steps discarded at the start (the filter starts from the upright estimate, not from the
/// steady-state error distribution; its error transient decays within ~100 steps).
const BURN_IN: usize = 500;
/// Lags of the whiteness test.
const MAX_LAG: usize = 20;
/// For white whitened innovations each entry of the lag-`l` sample cross-correlation matrix
/// is ≈ N(0, 1/SAMPLES). 16 entries × 20 lags = 320 statistics; a bound of 4.5 standard
/// errors is exceeded by chance with probability ≈ 320 · 7e-6 ≈ 2e-3 (and the seeds are
/// fixed), while a mis-specified filter exceeds it many times over (checked below).
const WHITENESS_SIGMAS: f64 = 4.5;
/// Sample covariance of the whitened innovations vs `I`: the standard error of an entry is
/// ≤ √(2 / SAMPLES) ≈ 0.007; 5 standard errors.
const COVARIANCE_SIGMAS: f64 = 5.0;

#[derive(Clone, Copy)]
enum Noise {
    State(f64),
    Torque(f64),
}

/// A closed-loop run: plant `x(k+1) = A x + B (u_c(k − n_a) + n_u) + v`,
/// `y(k) = x(k − n_s) + w`, LQR on the estimator's `x̂(k + n_a | k)`. Returns the
/// measurements, the commands, the true states (index `k + n_s` holds `x(k)`) and the
/// estimator's predictions.
struct Run {
    y: Vec<Vector4<f64>>,
    u: Vec<Vector2<f64>>,
    x: Vec<Vector4<f64>>,
    pred: Vec<Vector4<f64>>,
}

#[allow(clippy::too_many_arguments)]
fn run(
    m: &DiscreteModel,
    lqr: &LqrDesign,
    delays: DelaySteps,
    kp: &mut KalmanPredictor,
    noise: Noise,
    sensor_sigma: f64,
    x0: Vector4<f64>,
    steps: usize,
    seed: u64,
) -> Run {
    let (n_s, n_a) = (delays.n_s, delays.n_a);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut gauss = move || -> f64 { StandardNormal.sample(&mut rng) };
    // History for t < 0: x(−n_s) = x0, zero torque.
    let mut x = Vec::with_capacity(steps + n_s + 1);
    let mut xi = x0;
    for _ in 0..n_s {
        x.push(xi);
        xi = m.a * xi;
    }
    x.push(xi);
    let mut out = Run {
        y: Vec::with_capacity(steps),
        u: Vec::with_capacity(steps),
        x: Vec::new(),
        pred: Vec::with_capacity(steps),
    };
    let mut prev = Vector2::zeros();
    for k in 0..steps {
        let w = Vector4::from_fn(|_, _| sensor_sigma * gauss());
        let y = x[k] + w; // x[k] is x(k − n_s)
        let xhat = kp.update(&y, &prev);
        let u_c = lqr.command(&xhat);
        prev = u_c;
        out.y.push(y);
        out.u.push(u_c);
        out.pred.push(xhat);
        let u_act = if k >= n_a {
            out.u[k - n_a]
        } else {
            Vector2::zeros()
        };
        let xk = x[k + n_s];
        let next = match noise {
            Noise::State(s) => m.step(&xk, &u_act) + Vector4::from_fn(|_, _| s * gauss()),
            Noise::Torque(s) => m.step(&xk, &(u_act + Vector2::from_fn(|_, _| s * gauss()))),
        };
        x.push(next);
    }
    out.x = x;
    out
}

/// Whitened innovations `S^{-1/2} e` (Cholesky factor) of a filter replayed on recorded
/// measurements and commands.
fn whitened_innovations(
    kp: &mut KalmanPredictor,
    y: &[Vector4<f64>],
    u: &[Vector2<f64>],
) -> Vec<Vector4<f64>> {
    let mut prev = Vector2::zeros();
    let mut out = Vec::with_capacity(y.len());
    for (yk, uk) in y.iter().zip(u) {
        kp.update(yk, &prev);
        prev = *uk;
        let l = kp.innovation_covariance().cholesky().unwrap().l();
        out.push(l.solve_lower_triangular(kp.innovation()).unwrap());
    }
    out
}

/// `(max |R_l[i,j]| over l = 1..MAX_LAG, max |R_0 − I|)` in units of the standard error.
fn whiteness(e: &[Vector4<f64>]) -> (f64, f64) {
    let e = &e[BURN_IN..];
    let n = e.len() as f64;
    let corr = |lag: usize| -> Matrix4<f64> {
        let mut r = Matrix4::zeros();
        for k in lag..e.len() {
            r += e[k] * e[k - lag].transpose();
        }
        r / n
    };
    let se = 1.0 / n.sqrt();
    let worst_lag = (1..=MAX_LAG)
        .map(|l| corr(l).amax() / se)
        .fold(0.0, f64::max);
    let cov_err = (corr(0) - Matrix4::identity()).amax() / ((2.0 / n).sqrt());
    (worst_lag, cov_err)
}

fn check_white(noise: Noise, dt_s: f64, delay_s: f64, sensor_sigma: f64, seed: u64) {
    let m = model(dt_s);
    let delays = DelaySteps::from_seconds(delay_s, delay_s, dt_s).unwrap();
    let lqr = design(&m, &LqrWeights::default()).unwrap();
    let kn = match noise {
        Noise::State(s) => KalmanNoise::state(s, sensor_sigma),
        Noise::Torque(s) => KalmanNoise::torque(s, &m.b, sensor_sigma),
    };
    let mut kp = KalmanPredictor::new(&m, delays, &kn).unwrap();
    let r = run(
        &m,
        &lqr,
        delays,
        &mut kp,
        noise,
        sensor_sigma,
        Vector4::zeros(),
        SAMPLES + BURN_IN,
        seed,
    );
    let mut replay = KalmanPredictor::new(&m, delays, &kn).unwrap();
    let e = whitened_innovations(&mut replay, &r.y, &r.u);
    let (lag, cov) = whiteness(&e);
    eprintln!("matched filter: worst lag statistic {lag:.2} σ, covariance error {cov:.2} σ");
    assert!(
        lag < WHITENESS_SIGMAS,
        "innovations not white: {lag:.2} standard errors"
    );
    assert!(
        cov < COVARIANCE_SIGMAS,
        "innovation covariance off: {cov:.2} standard errors"
    );

    // Negative control: a filter that believes the sensor is 10 times quieter than it is.
    let mut wrong_noise = kn;
    wrong_noise.sensor_sigma = sensor_sigma / 10.0;
    let mut wrong = KalmanPredictor::new(&m, delays, &wrong_noise).unwrap();
    let (lag_w, cov_w) = whiteness(&whitened_innovations(&mut wrong, &r.y, &r.u));
    eprintln!(
        "mis-specified filter: worst lag statistic {lag_w:.2} σ, covariance error {cov_w:.2} σ"
    );
    assert!(lag_w > 2.0 * WHITENESS_SIGMAS && cov_w > 2.0 * COVARIANCE_SIGMAS);

    // The filter predicts x(k + n_a) better than taking the noisy measurement as exact.
    let mut exact = KalmanPredictor::new(
        &m,
        delays,
        &KalmanNoise {
            sensor_sigma: 0.0,
            ..kn
        },
    )
    .unwrap();
    let (mut mse_kf, mut mse_exact) = (0.0, 0.0);
    let mut prev = Vector2::zeros();
    for k in 0..r.y.len() {
        let p_exact = exact.update(&r.y[k], &prev);
        prev = r.u[k];
        if k >= BURN_IN && k + delays.n_a < r.y.len() {
            let truth = r.x[k + delays.n_s + delays.n_a];
            mse_kf += (r.pred[k] - truth).norm_squared();
            mse_exact += (p_exact - truth).norm_squared();
        }
    }
    assert!(
        mse_kf < mse_exact,
        "Kalman MSE {mse_kf:e} not below exact-predictor MSE {mse_exact:e}"
    );
}

#[test]
fn innovations_white_state_noise() {
    // The paper's σ = 0.01 at dt = 0.01 s, sensor noise comparable to the per-step sway.
    check_white(
        Noise::State(state_noise_sigma_per_step(0.01, 0.01)),
        0.01,
        0.1,
        2e-3,
        11,
    );
}

#[test]
fn innovations_white_torque_noise() {
    check_white(
        Noise::Torque(torque_noise_sigma_per_step(0.01, 0.1)),
        0.1,
        0.2,
        1e-3,
        12,
    );
}

/// The exact predictor written out: propagate `y(k)` through the `n_s + n_a` commands
/// `u_c(k − n_s − n_a), …, u_c(k − 1)`.
#[test]
fn zero_sensor_noise_is_the_exact_predictor() {
    for &(dt_s, ds, da) in &[
        (0.01, 0.1, 0.1),
        (0.01, 0.0, 0.3),
        (0.01, 0.2, 0.0),
        (0.1, 0.3, 0.1),
        (0.01, 0.0, 0.0),
    ] {
        let m = model(dt_s);
        let delays = DelaySteps::from_seconds(ds, da, dt_s).unwrap();
        let (n_s, n_a) = (delays.n_s, delays.n_a);
        let lqr = design(&m, &LqrWeights::default()).unwrap();
        let sigma = state_noise_sigma_per_step(0.01, dt_s);
        let mut kp = KalmanPredictor::new(&m, delays, &KalmanNoise::state(sigma, 0.0)).unwrap();
        assert!(kp.is_exact());
        let r = run(
            &m,
            &lqr,
            delays,
            &mut kp,
            Noise::State(sigma),
            0.0,
            Vector4::new(0.01, 0.0, 0.0, 0.0),
            500,
            7,
        );
        let mut hist = vec![Vector2::zeros(); n_s + n_a];
        hist.extend_from_slice(&r.u);
        for k in 0..r.y.len() {
            let expected = delays
                .predict(&m, &r.y[k], &hist[k..k + n_s + n_a])
                .unwrap();
            // Identical operations in identical order: equal to the last bit.
            assert_eq!(r.pred[k], expected, "dt {dt_s} delays {delays:?} step {k}");
        }
    }
}

/// Without any noise the prediction is the true future state `x(k + n_a)` (to rounding):
/// checks the timing of measurements, commands and torques end to end.
#[test]
fn noise_free_prediction_is_the_true_future_state() {
    // Rounding of up to 60 steps of an unstable model (growth < 1e2) on O(1e-2) states.
    const PREDICTION_TOL: f64 = 1e-13;
    for &(dt_s, ds, da) in &[
        (0.01, 0.1, 0.1),
        (0.01, 0.3, 0.3),
        (0.1, 0.2, 0.1),
        (0.01, 0.0, 0.1),
    ] {
        let m = model(dt_s);
        let delays = DelaySteps::from_seconds(ds, da, dt_s).unwrap();
        let lqr = design(&m, &LqrWeights::default()).unwrap();
        let mut kp = KalmanPredictor::new(&m, delays, &KalmanNoise::state(1e-3, 0.0)).unwrap();
        let r = run(
            &m,
            &lqr,
            delays,
            &mut kp,
            Noise::State(0.0),
            0.0,
            Vector4::new(0.01, -0.01, 0.0, 0.0),
            400,
            1,
        );
        for k in 0..r.pred.len() - delays.n_a {
            let truth = r.x[k + delays.n_s + delays.n_a];
            assert!(
                (r.pred[k] - truth).amax() <= PREDICTION_TOL,
                "dt {dt_s} {delays:?} step {k}"
            );
        }
    }
}

/// Per-step state-noise standard deviation for a level `sigma` defined at 0.1 s (ARCHITECTURE.md
/// section 5; the production rule lives in `posture-sim`): `sigma sqrt(dt / 0.1 s)`.
fn state_noise_sigma_per_step(sigma: f64, dt_s: f64) -> f64 {
    sigma * (dt_s / 0.1).sqrt()
}

/// Per-step white torque-noise standard deviation: `sigma sqrt(0.1 s / dt)`.
fn torque_noise_sigma_per_step(sigma: f64, dt_s: f64) -> f64 {
    sigma * (0.1 / dt_s).sqrt()
}
