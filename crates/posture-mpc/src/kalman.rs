//! Kalman filter/predictor for the delayed measurement (dimensionless units).
//!
//! # Model
//!
//! ```text
//! x(k+1) = A x(k) + B u(k) + v(k),     v(k) ~ N(0, W)      (W = σ_w² I for state noise)
//! y(k)   = x(k − n_s) + w(k),          w(k) ~ N(0, σ_v² I)
//! u(k)   = u_c(k − n_a)                (the command issued at k − n_a acts at k)
//! ```
//!
//! # Structure (not a dense DARE on the 4(n_s+1)+2n_a augmented state)
//!
//! The delayed state `ξ(k) = x(k − n_s)` obeys `ξ(k+1) = A ξ(k) + B u_c(k − n_s − n_a) + v`
//! with a known input and is measured directly, `y(k) = ξ(k) + w(k)`. A **4-state Kalman
//! filter** estimates it:
//!
//! ```text
//! ξ̂(k|k−1) = A ξ̂(k−1|k−1) + B u_c(k−1−n_s−n_a),     P(k|k−1) = A P(k−1|k−1) Aᵀ + W
//! e(k) = y(k) − ξ̂(k|k−1),                            S = P(k|k−1) + σ_v² I
//! L = P(k|k−1) S⁻¹,   ξ̂(k|k) = ξ̂(k|k−1) + L e(k),    P(k|k) = (I−L)P(I−L)ᵀ + σ_v² L Lᵀ
//! ```
//!
//! By default with the **steady-state** gain from the filter DARE
//! `P = APAᵀ − AP(P + V)⁻¹PAᵀ + W` (the dual of the LQR's, solved by
//! [`crate::riccati::solve_dare_fixed`] with `(Aᵀ, I, W, V)`); optionally time-varying
//! (Joseph form). Then the **exact predictor** propagates `ξ̂(k|k) = x̂(k − n_s|k)` through
//! the `n_s + n_a` torques `u_c(k − n_s − n_a), …, u_c(k − 1)` the controller has issued to
//! `x̂(k + n_a | k)`, the state at the step when the command issued now acts.
//!
//! With `σ_v = 0` the gain is exactly `I` (`ξ̂(k|k) = y(k)` is set, not computed), and the
//! estimator *is* the exact delay predictor [`posture_model::DelaySteps::predict`].
//!
//! The commands are kept in a [`DelayLine`] of `n_s + n_a + 1` entries allocated once in
//! [`KalmanPredictor::new`]; a step allocates nothing.
//!
//! # Noise
//!
//! The predictor takes per-step covariances; how a scenario's noise level becomes them (the
//! paper's `σ` defined at 0.1 s, scaled to `dt`) is the one noise-scaling rule of
//! `posture-sim`.

use nalgebra::{Matrix4, Matrix4x2, Vector2, Vector4};
use posture_model::delay::propagate;
use posture_model::{DelayLine, DelaySteps, DiscreteModel};
use serde::{Deserialize, Serialize};

use crate::error::{MpcError, Result};
use crate::riccati::{solve_dare_fixed, RiccatiSettings};

/// Which filter gain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum KalmanGain {
    /// Constant gain from the filter DARE (default).
    #[default]
    SteadyState,
    /// Riccati recursion from the given prior covariance `P(0|−1)` of `x(−n_s)`.
    TimeVarying {
        /// Covariance of the initial estimate (symmetric positive semidefinite).
        initial_covariance: Matrix4<f64>,
    },
}

/// Noise model and options of the [`KalmanPredictor`] (dimensionless, per step).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct KalmanNoise {
    /// Process-noise covariance `W` per step (symmetric PSD).
    pub process_covariance: Matrix4<f64>,
    /// Sensor-noise standard deviation `σ_v ≥ 0` of each delayed measurement component.
    pub sensor_sigma: f64,
    /// Steady-state (default) or time-varying gain.
    pub gain: KalmanGain,
    /// Settings of the filter DARE.
    pub riccati: RiccatiSettings,
}

impl KalmanNoise {
    /// State noise `W = σ_w² I` with the per-step `σ_w` given by the caller, sensor noise
    /// `σ_v`.
    pub fn state(sigma_w_per_step: f64, sensor_sigma: f64) -> Self {
        Self {
            process_covariance: Matrix4::identity() * (sigma_w_per_step * sigma_w_per_step),
            sensor_sigma,
            gain: KalmanGain::SteadyState,
            riccati: RiccatiSettings::default(),
        }
    }

    /// Torque noise with per-step standard deviation `σ_u` entering through `b`:
    /// `W = σ_u² b bᵀ`.
    pub fn torque(sigma_u_per_step: f64, b: &Matrix4x2<f64>, sensor_sigma: f64) -> Self {
        Self {
            process_covariance: b * b.transpose() * (sigma_u_per_step * sigma_u_per_step),
            ..Self::state(0.0, sensor_sigma)
        }
    }

    /// Switch to the time-varying gain with prior covariance `p0`.
    pub fn time_varying(mut self, p0: Matrix4<f64>) -> Self {
        self.gain = KalmanGain::TimeVarying {
            initial_covariance: p0,
        };
        self
    }

    /// Checks `σ_v` finite and `≥ 0`, `W` (and `P0`) finite, symmetric and PSD.
    ///
    /// # Errors
    /// [`MpcError::InvalidParameter`] naming the field.
    pub fn validate(&self) -> Result<()> {
        if !(self.sensor_sigma.is_finite() && self.sensor_sigma >= 0.0) {
            return Err(MpcError::invalid(
                "sensor_noise",
                self.sensor_sigma,
                "a finite number >= 0 (standard deviation per sample)",
            ));
        }
        check_covariance("process noise covariance", &self.process_covariance)?;
        if let KalmanGain::TimeVarying { initial_covariance } = &self.gain {
            check_covariance("initial covariance", initial_covariance)?;
        }
        self.riccati.validate()
    }
}

/// PSD check tolerance: eigenvalues `≥ −COV_PSD_TOL · ‖M‖_F` (rounding of a product such as
/// `b bᵀ σ²` is a few ulps).
const COV_PSD_TOL: f64 = 1e-12;

fn check_covariance(name: &str, m: &Matrix4<f64>) -> Result<()> {
    let bad = |why: String| {
        MpcError::invalid(
            name,
            why,
            "a finite, symmetric, positive semidefinite 4x4 matrix",
        )
    };
    if !m.iter().all(|v| v.is_finite()) {
        return Err(bad("a matrix with non-finite entries".into()));
    }
    let scale = m.norm();
    if (m - m.transpose()).norm() > 1e-12 * scale {
        return Err(bad("an asymmetric matrix".into()));
    }
    let min = m
        .symmetric_eigenvalues()
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    if min < -COV_PSD_TOL * scale {
        return Err(bad(format!("a matrix with eigenvalue {min:.3e}")));
    }
    Ok(())
}

/// Kalman filter for `x(k − n_s)` followed by the exact predictor to `x(k + n_a)`.
#[derive(Debug, Clone)]
pub struct KalmanPredictor {
    model: DiscreteModel,
    delays: DelaySteps,
    noise: KalmanNoise,
    /// `σ_v = 0`: gain exactly `I`.
    exact: bool,
    /// Steady-state prior covariance, gain and innovation covariance.
    p_ss: Matrix4<f64>,
    l_ss: Matrix4<f64>,
    s_ss: Matrix4<f64>,
    /// Time-varying: posterior covariance `P(k|k)` of the last update.
    p_post: Matrix4<f64>,
    /// Gain and innovation covariance of the last update.
    gain: Matrix4<f64>,
    innovation_cov: Matrix4<f64>,
    innovation: Vector4<f64>,
    /// Initial prior `ξ̂(0|−1)`.
    initial_estimate: Vector4<f64>,
    /// `ξ̂(k|k) = x̂(k − n_s | k)`.
    filtered: Vector4<f64>,
    /// `x̂(k + n_a | k)`.
    predicted: Vector4<f64>,
    /// The last `n_s + n_a + 1` commands `u_c(k − 1 − n_s − n_a), …, u_c(k − 1)`.
    ring: DelayLine<Vector2<f64>>,
    started: bool,
}

impl KalmanPredictor {
    /// Build the estimator; solves the filter DARE for the steady-state gain (also in
    /// time-varying mode, for the accessors). The initial estimate is the upright
    /// equilibrium `0` and the command history is zero.
    ///
    /// # Errors
    /// Invalid noise settings ([`KalmanNoise::validate`]), non-finite model, and the
    /// errors of the filter DARE ([`MpcError::NotStabilizable`] when a mode on the unit
    /// circle receives no process noise).
    pub fn new(model: &DiscreteModel, delays: DelaySteps, noise: &KalmanNoise) -> Result<Self> {
        noise.validate()?;
        let finite = model.a.iter().all(|v| v.is_finite()) && model.b.iter().all(|v| v.is_finite());
        if !finite {
            return Err(MpcError::NonFinite("discrete model matrices".into()));
        }
        let w = (noise.process_covariance + noise.process_covariance.transpose()) * 0.5;
        let exact = noise.sensor_sigma == 0.0;
        let (p_ss, l_ss, s_ss) = if exact {
            (w, Matrix4::identity(), w)
        } else {
            let v = Matrix4::identity() * (noise.sensor_sigma * noise.sensor_sigma);
            let sol = solve_dare_fixed(
                &model.a.transpose(),
                &Matrix4::identity(),
                &w,
                &v,
                None,
                &noise.riccati,
            )
            .map_err(|e| match e {
                MpcError::NotDetectable(m) => MpcError::NotStabilizable(format!(
                    "Kalman filter DARE: {m} (in filter terms: a mode on the unit circle \
                     receives no process noise)"
                )),
                other => other,
            })?;
            let p = sol.x;
            let s = p + v;
            let chol = s
                .cholesky()
                .ok_or_else(|| MpcError::Singular("innovation covariance P + V".into()))?;
            // L = P S⁻¹ = (S⁻¹ P)ᵀ.
            let l = chol.solve(&p).transpose();
            (p, l, s)
        };
        let len = delays.n_s + delays.n_a + 1;
        let mut out = Self {
            model: *model,
            delays,
            noise: *noise,
            exact,
            p_ss,
            l_ss,
            s_ss,
            p_post: Matrix4::zeros(),
            gain: l_ss,
            innovation_cov: s_ss,
            innovation: Vector4::zeros(),
            initial_estimate: Vector4::zeros(),
            filtered: Vector4::zeros(),
            predicted: Vector4::zeros(),
            ring: DelayLine::new(len, Vector2::zeros()),
            started: false,
        };
        out.reset();
        Ok(out)
    }

    /// Use `x0` as the prior `x̂(−n_s | −1)` of the first update (default `0`).
    pub fn with_initial_estimate(mut self, x0: Vector4<f64>) -> Self {
        self.initial_estimate = x0;
        self.reset();
        self
    }

    /// Forget all history: zero commands, initial estimate, initial covariance.
    pub fn reset(&mut self) {
        self.ring.fill(Vector2::zeros());
        self.started = false;
        self.filtered = self.initial_estimate;
        self.predicted = self.initial_estimate;
        self.innovation = Vector4::zeros();
        self.gain = self.l_ss;
        self.innovation_cov = self.s_ss;
        self.p_post = Matrix4::zeros();
    }

    /// One step in the order of the closed loop's protocol (ARCHITECTURE.md section 4): record
    /// `commanded = u_c(k − 1)`, the command issued at the previous step (zero at the first
    /// step), then process `y(k)` and return `x̂(k + n_a | k)`. Equivalent to
    /// [`KalmanPredictor::commanded`] followed by [`KalmanPredictor::predict_from`]
    /// (non-finite input propagates; use `predict_from` for a checked step).
    pub fn update(&mut self, y: &Vector4<f64>, commanded: &Vector2<f64>) -> Vector4<f64> {
        self.commanded(commanded);
        self.step(y)
    }

    /// Record the command `u_c(k)` just issued (it acts at `k + n_a`).
    pub fn commanded(&mut self, u: &Vector2<f64>) {
        self.ring.push(*u);
    }

    /// Process the measurement `y(k)` with the commands recorded so far (up to
    /// `u_c(k − 1)`) and return `x̂(k + n_a | k)`.
    ///
    /// # Errors
    /// [`MpcError::NonFinite`] for a non-finite measurement (the state is left unchanged).
    pub fn predict_from(&mut self, y: &Vector4<f64>) -> Result<Vector4<f64>> {
        if !y.iter().all(|v| v.is_finite()) {
            return Err(MpcError::NonFinite("Kalman measurement y".into()));
        }
        Ok(self.step(y))
    }

    fn step(&mut self, y: &Vector4<f64>) -> Vector4<f64> {
        let a = &self.model.a;
        // Time update with the torque that acted at step k − 1 − n_s: the oldest entry,
        // u_c(k − 1 − n_s − n_a).
        let (x_prior, p_prior) = if self.started {
            let u_old = self.ring.oldest();
            let xp = self.model.step(&self.filtered, &u_old);
            let pp = match self.noise.gain {
                KalmanGain::SteadyState => self.p_ss,
                KalmanGain::TimeVarying { .. } => {
                    let p = a * self.p_post * a.transpose() + self.noise.process_covariance;
                    (p + p.transpose()) * 0.5
                }
            };
            (xp, pp)
        } else {
            let pp = match self.noise.gain {
                KalmanGain::SteadyState => self.p_ss,
                KalmanGain::TimeVarying { initial_covariance } => initial_covariance,
            };
            (self.initial_estimate, pp)
        };
        self.started = true;
        self.innovation = y - x_prior;
        if self.exact {
            self.filtered = *y;
            self.gain = Matrix4::identity();
            self.innovation_cov = p_prior;
            self.p_post = Matrix4::zeros();
        } else {
            match self.noise.gain {
                KalmanGain::SteadyState => {
                    self.gain = self.l_ss;
                    self.innovation_cov = self.s_ss;
                }
                KalmanGain::TimeVarying { .. } => {
                    let sv2 = self.noise.sensor_sigma * self.noise.sensor_sigma;
                    let s = p_prior + Matrix4::identity() * sv2;
                    let l = match s.cholesky() {
                        Some(c) => c.solve(&p_prior).transpose(),
                        None => self.l_ss,
                    };
                    let i_l = Matrix4::identity() - l;
                    let p = i_l * p_prior * i_l.transpose() + l * l.transpose() * sv2;
                    self.p_post = (p + p.transpose()) * 0.5;
                    self.gain = l;
                    self.innovation_cov = s;
                }
            }
            self.filtered = x_prior + self.gain * self.innovation;
        }
        // Exact predictor through u_c(k − n_s − n_a), …, u_c(k − 1).
        let x = propagate(&self.model, &self.filtered, self.ring.iter().skip(1));
        self.predicted = x;
        x
    }

    /// `x̂(k − n_s | k)`: the filtered estimate of the delayed state after the last update.
    pub fn filtered_delayed_estimate(&self) -> &Vector4<f64> {
        &self.filtered
    }

    /// `x̂(k + n_a | k)` of the last update.
    pub fn predicted_state(&self) -> &Vector4<f64> {
        &self.predicted
    }

    /// The last innovation `e(k) = y(k) − x̂(k − n_s | k − 1)`.
    pub fn innovation(&self) -> &Vector4<f64> {
        &self.innovation
    }

    /// Predicted covariance `S = P(k|k−1) + σ_v² I` of the last innovation.
    pub fn innovation_covariance(&self) -> &Matrix4<f64> {
        &self.innovation_cov
    }

    /// Gain `L` used at the last update (`I` when `σ_v = 0`).
    pub fn gain(&self) -> &Matrix4<f64> {
        &self.gain
    }

    /// Steady-state gain `L = P (P + V)⁻¹`.
    pub fn steady_state_gain(&self) -> &Matrix4<f64> {
        &self.l_ss
    }

    /// Steady-state prior covariance `P` (solution of the filter DARE; `W` when `σ_v = 0`).
    pub fn steady_state_covariance(&self) -> &Matrix4<f64> {
        &self.p_ss
    }

    /// The delays.
    pub fn delays(&self) -> DelaySteps {
        self.delays
    }

    /// `true` when `σ_v = 0`: the estimator is the exact delay predictor.
    pub fn is_exact(&self) -> bool {
        self.exact
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{RowVector2, RowVector4};
    use posture_model::UnitSystem;

    /// A model with diagonal `A` (decoupled scalar filters) and arbitrary `B`.
    fn diagonal_model(a: [f64; 4]) -> DiscreteModel {
        DiscreteModel {
            dt: 0.1,
            a: Matrix4::from_diagonal(&Vector4::from(a)),
            b: Matrix4x2::new(0.1, 0.0, 0.0, 0.2, 0.3, 0.1, -0.1, 0.5),
            c: RowVector4::zeros(),
            d: RowVector2::zeros(),
            cop_equilibrium: 0.0,
            units: UnitSystem::Dimensionless,
        }
    }

    /// Positive root of `P² + (v − a² v − w) P − w v = 0`, the scalar filter DARE.
    fn scalar_filter_root(a: f64, w: f64, v: f64) -> f64 {
        let p = v - a * a * v - w;
        let disc = (p * p + 4.0 * w * v).sqrt();
        if p <= 0.0 {
            (-p + disc) / 2.0
        } else {
            2.0 * w * v / (p + disc)
        }
    }

    #[test]
    fn steady_state_matches_scalar_closed_form() {
        // Decoupled: P is diagonal with the scalar roots, L = P / (P + v). The solver
        // reaches rounding level on these well-conditioned problems: 1e-12.
        const CLOSED_FORM_TOL: f64 = 1e-12;
        let a = [1.2, 0.9, 1.05, 0.0];
        let (w, sv) = (0.3_f64, 0.7_f64);
        let kp = KalmanPredictor::new(
            &diagonal_model(a),
            DelaySteps { n_s: 2, n_a: 1 },
            &KalmanNoise::state(w.sqrt(), sv),
        )
        .unwrap();
        let p = kp.steady_state_covariance();
        let l = kp.steady_state_gain();
        for i in 0..4 {
            let pi = scalar_filter_root(a[i], w, sv * sv);
            assert!(
                (p[(i, i)] - pi).abs() <= CLOSED_FORM_TOL * pi,
                "{i}: {} vs {pi}",
                p[(i, i)]
            );
            let li = pi / (pi + sv * sv);
            assert!((l[(i, i)] - li).abs() <= CLOSED_FORM_TOL, "{i}");
            for j in 0..4 {
                if i != j {
                    assert!(
                        p[(i, j)].abs() <= CLOSED_FORM_TOL && l[(i, j)].abs() <= CLOSED_FORM_TOL
                    );
                }
            }
        }
        // a = 0: P = W (nothing to predict), the last diagonal entry.
        assert!((p[(3, 3)] - w).abs() <= CLOSED_FORM_TOL * w);
    }

    #[test]
    fn zero_process_noise_unstable_modes_keep_a_positive_covariance() {
        // W = 0, V > 0, a = 2: P = (a² − 1) v for the unstable mode (the filter must keep
        // correcting it), 0 for the stable ones.
        let kp = KalmanPredictor::new(
            &diagonal_model([2.0, 0.5, 0.5, 0.5]),
            DelaySteps::default(),
            &KalmanNoise::state(0.0, 1.0),
        )
        .unwrap();
        let p = kp.steady_state_covariance();
        assert!((p[(0, 0)] - 3.0).abs() < 1e-10, "{}", p[(0, 0)]);
        assert!(p[(1, 1)].abs() < 1e-10);
    }

    #[test]
    fn time_varying_converges_to_steady_state() {
        // The Riccati recursion converges linearly (rate ρ² of the filter closed loop,
        // here ≤ 0.6² per step); after 200 steps the gap is far below 1e-10.
        const TV_TOL: f64 = 1e-10;
        let model = diagonal_model([1.2, 0.9, 1.05, 0.3]);
        let noise = KalmanNoise::state(0.2, 0.5).time_varying(Matrix4::identity() * 4.0);
        let mut kp = KalmanPredictor::new(&model, DelaySteps { n_s: 1, n_a: 2 }, &noise).unwrap();
        let first = {
            kp.update(&Vector4::zeros(), &Vector2::zeros());
            *kp.gain()
        };
        assert!(
            (first - kp.steady_state_gain()).norm() > 1e-2,
            "must start away from steady state"
        );
        for _ in 0..200 {
            kp.update(&Vector4::zeros(), &Vector2::zeros());
        }
        assert!((kp.gain() - kp.steady_state_gain()).norm() < TV_TOL);
        assert!(
            (kp.innovation_covariance()
                - (kp.steady_state_covariance() + Matrix4::identity() * 0.25))
                .norm()
                < TV_TOL
        );
    }

    #[test]
    fn zero_sensor_noise_gain_is_identity_and_estimate_is_the_measurement() {
        let model = diagonal_model([1.2, 0.9, 1.05, 0.3]);
        let mut kp = KalmanPredictor::new(
            &model,
            DelaySteps { n_s: 3, n_a: 0 },
            &KalmanNoise::state(0.1, 0.0),
        )
        .unwrap();
        assert!(kp.is_exact());
        assert_eq!(*kp.steady_state_gain(), Matrix4::identity());
        let y = Vector4::new(0.1, -0.2, 0.3, 0.05);
        kp.update(&y, &Vector2::new(0.5, -0.5));
        assert_eq!(*kp.filtered_delayed_estimate(), y);
    }

    #[test]
    fn bad_noise_is_named() {
        let model = diagonal_model([1.2, 0.9, 1.05, 0.3]);
        let d = DelaySteps::default();
        let e = KalmanPredictor::new(&model, d, &KalmanNoise::state(0.1, -1.0)).unwrap_err();
        assert!(
            matches!(e, MpcError::InvalidParameter(crate::InvalidParameter { ref name, .. }) if name == "sensor_noise"),
            "{e}"
        );
        let mut n = KalmanNoise::state(0.1, 0.1);
        n.process_covariance[(0, 0)] = -1.0;
        let e = KalmanPredictor::new(&model, d, &n).unwrap_err();
        assert!(
            matches!(e, MpcError::InvalidParameter(crate::InvalidParameter { ref name, .. }) if name == "process noise covariance"),
            "{e}"
        );
        let e = KalmanPredictor::new(&model, d, &KalmanNoise::state(f64::NAN, 0.1)).unwrap_err();
        assert!(
            matches!(
                e,
                MpcError::InvalidParameter(crate::InvalidParameter { .. })
            ),
            "{e}"
        );
        let mut kp = KalmanPredictor::new(&model, d, &KalmanNoise::state(0.1, 0.1)).unwrap();
        assert!(matches!(
            kp.predict_from(&Vector4::new(f64::NAN, 0.0, 0.0, 0.0)),
            Err(MpcError::NonFinite(_))
        ));
    }

    #[test]
    fn unit_circle_mode_without_process_noise_is_an_error() {
        // a = 1 with no process noise on it and V > 0: no stabilizing filter Riccati solution.
        let mut n = KalmanNoise::state(0.1, 0.1);
        n.process_covariance[(0, 0)] = 0.0;
        let e = KalmanPredictor::new(
            &diagonal_model([1.0, 0.5, 0.5, 0.5]),
            DelaySteps::default(),
            &n,
        )
        .unwrap_err();
        assert!(matches!(e, MpcError::NotStabilizable(_)), "{e}");
    }
}
