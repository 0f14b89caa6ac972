//! State feedback on a predicted state (the LQR and the NQR in the closed loop): the
//! scenario's delay-compensating estimator (`estimator`, ARCHITECTURE.md section 4) turns
//! the delayed measurement into `x̂(k + n_a | k)`, and a [`posture_mpc::Controller`] issues the
//! command for that state. The loop sees it as one [`LoopController`].

use std::time::Instant;

use nalgebra::{Vector2, Vector4};

use posture_core::Cancel;
use posture_model::{DelayLine, DelaySteps, DiscreteModel};
use posture_mpc::kalman::{KalmanNoise, KalmanPredictor};
use posture_mpc::{ColoredKalmanPredictor, Controller};

use crate::controllers::{Decision, Held, LoopController, Measurement};
use crate::error::Result;
use crate::scenario::{ControllerKind, EstimatorKind, NoiseInput, Scenario};

/// The delay-compensating estimators.
enum Estimator {
    /// `x̂(k - n_s) = y(k)`, then the exact predictor.
    Exact(Box<ExactPredictor>),
    /// Kalman filter for `x(k - n_s)`, then the exact predictor.
    Kalman(Box<KalmanPredictor>),
    /// Kalman filter for `x(k - n_s)` and the band-limited torque noise, then the predictor.
    Colored(Box<ColoredKalmanPredictor>),
}

/// The exact delay predictor with a torque history ring of fixed size `n_s + n_a`.
struct ExactPredictor {
    model: DiscreteModel,
    delays: DelaySteps,
    history: DelayLine<Vector2<f64>>,
}

impl ExactPredictor {
    fn update(&mut self, y: &Vector4<f64>) -> Result<Vector4<f64>> {
        Ok(self.delays.predict_line(&self.model, y, &self.history)?)
    }
    fn push(&mut self, u: &Vector2<f64>) {
        self.history.push(*u);
    }
}

impl Estimator {
    /// The estimator of `scenario.estimator` for its noise input, started at rest.
    fn of(scenario: &Scenario, model: &DiscreteModel, delays: DelaySteps) -> Result<Self> {
        Ok(match (scenario.estimator, scenario.noise.input) {
            (EstimatorKind::Exact, _) => Estimator::Exact(Box::new(ExactPredictor {
                model: *model,
                delays,
                history: DelayLine::new(delays.n_s + delays.n_a, Vector2::zeros()),
            })),
            (EstimatorKind::Kalman, NoiseInput::State) => {
                let noise = KalmanNoise {
                    process_covariance: crate::noise::state_covariance(
                        scenario.noise.sigma,
                        scenario.timing.dt_s,
                    ),
                    riccati: scenario.controller.riccati,
                    ..KalmanNoise::state(0.0, scenario.noise.sensor_sigma)
                };
                Estimator::Kalman(Box::new(KalmanPredictor::new(model, delays, &noise)?))
            }
            (EstimatorKind::Kalman, NoiseInput::Torque) => {
                let noise = crate::floor::noise_model(scenario);
                Estimator::Colored(Box::new(ColoredKalmanPredictor::new(
                    model, delays, &noise,
                )?))
            }
        })
    }

    /// Start from the held history: the estimate `x_hist`, and the holding command issued
    /// at every step before `t = 0`.
    fn held(mut self, held: &Held, delays: DelaySteps) -> Self {
        match &mut self {
            Estimator::Kalman(k) => **k = (**k).clone().with_initial_estimate(held.x_hist),
            Estimator::Colored(k) => **k = (**k).clone().with_initial_estimate(held.x_hist),
            Estimator::Exact(_) => {}
        }
        for _ in 0..=delays.n_s + delays.n_a {
            self.commanded(&held.u_hold);
        }
        self
    }

    fn update(&mut self, y: &Vector4<f64>) -> Result<Vector4<f64>> {
        match self {
            Estimator::Exact(p) => p.update(y),
            Estimator::Kalman(k) => Ok(k.predict_from(y)?),
            Estimator::Colored(k) => Ok(k.predict_from(y)),
        }
    }

    fn commanded(&mut self, u: &Vector2<f64>) {
        match self {
            Estimator::Exact(p) => p.push(u),
            Estimator::Kalman(k) => k.commanded(u),
            Estimator::Colored(k) => k.commanded(u),
        }
    }
}

/// A state-feedback controller on the scenario's estimator (module docs).
pub(crate) struct FeedbackLoop {
    kind: ControllerKind,
    controller: Box<dyn Controller>,
    estimator: Estimator,
}

impl FeedbackLoop {
    /// `controller` (of kind `kind`) on the estimator of `scenario`, which knows the held
    /// history `held`.
    pub(crate) fn new(
        kind: ControllerKind,
        controller: Box<dyn Controller>,
        scenario: &Scenario,
        model: &DiscreteModel,
        held: &Held,
    ) -> Result<Self> {
        let delays = scenario.delays()?;
        let estimator = Estimator::of(scenario, model, delays)?.held(held, delays);
        Ok(Self {
            kind,
            controller,
            estimator,
        })
    }
}

impl LoopController for FeedbackLoop {
    fn kind(&self) -> ControllerKind {
        self.kind
    }

    /// The estimate `x̂(k + n_a | k)`, the feedback's command for it, and its status (the
    /// time is that of the feedback alone, not of the estimator).
    fn step(&mut self, m: &Measurement, cancel: Cancel<'_>) -> Result<Decision> {
        let x_hat = self.estimator.update(&m.state)?;
        let t0 = Instant::now();
        let (u_c, mut status) = self.controller.command_cancellable(&x_hat, cancel)?;
        status.time_s = t0.elapsed().as_secs_f64();
        self.estimator.commanded(&u_c);
        Ok(Decision {
            estimate: x_hat,
            command: u_c,
            status,
        })
    }
}
