//! The predictability floor (ARCHITECTURE.md section 7): the standard deviation, per joint, of the
//! error of the best possible prediction of the body's state across the loop delay.
//!
//! # Definition
//!
//! At step `k` a controller knows the measurements `y(j) = x(j - n_s) + v(j)`, `j <= k`, and
//! every command it has issued; its command acts at `k + n_a`. Whatever it does, the state at
//! `k + n_a` differs from the best estimate that this information allows by an error whose
//! covariance is
//!
//! ```text
//! P_L = F^L P F^Lᵀ + Σ_{j=0}^{L-1} F^j Q F^jᵀ,      L = n_s + n_a,
//! ```
//!
//! where `z = [x; η]` is the plant state plus the state `η` of the band-limited torque noise,
//! `F = [[Ā, B̄], [0, a I]]` (`a = e^{-dt/τ}`), `Q` the per-step process-noise covariance, and
//! `P` the steady-state covariance of the *filtered* estimate of `z(k - n_s)` from the
//! measurements up to then (the Kalman filter's posterior; with exact measurements of a plant
//! driven by state noise `P = 0`). The commands are known, so they cancel from the error; the
//! error is independent of the past, so in a stationary closed loop no causal controller can
//! make the angles' standard deviation smaller than `sqrt(P_L)` (the closed-loop state is the
//! sum of a function of the past and this error). The floor uses the linearization about
//! upright also for the nonlinear plant (where it is the small-sway limit).
//!
//! `P` is [`posture_mpc::kalman_colored::steady_state_filter`], the covariance of the same
//! filter the Kalman estimator runs.
//!
//! With muscle activation (the LQR with `controller.activation`, and the LQG) the plant state
//! also holds the activation, and the motor noise is noise on the command
//! ([`crate::muscle`]): `z = [x; a; η]` with the `F`, `Q` of
//! [`posture_mpc::kalman_colored::activated_model`]. The floor is then that of the plant's
//! true delays (the LQG's Padé model is its own approximation, not the plant's), and its
//! filter measures only the body's four states (the LQG also measures the ankle torque, so
//! its floor can be lower than this one).

use nalgebra::{Matrix6, Matrix6x2, SMatrix};
use serde::{Deserialize, Serialize};

use posture_model::DiscreteModel;
use posture_mpc::kalman_colored::{
    activated_model, augmented_model, steady_state_filter, ColoredNoise,
};

use crate::error::Result;
use crate::noise;
use crate::scenario::{NoiseInput, Scenario};

/// The floor of one scenario, per joint, in degrees (SI angles; the JSON key is
/// `predictability_floor_deg`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PredictabilityFloor {
    /// Ankle (leg angle `θ1`), deg.
    #[serde(deserialize_with = "posture_metrics::null_nan::f64")]
    pub ankle: f64,
    /// Hip (trunk angle `θ2`), deg.
    #[serde(deserialize_with = "posture_metrics::null_nan::f64")]
    pub hip: f64,
}

impl PredictabilityFloor {
    /// The larger of the two joints, deg.
    pub fn max_deg(&self) -> f64 {
        self.ankle.max(self.hip)
    }
}

/// The per-step noise of a scenario in the controller's dimensionless units (the one scaling
/// rule of [`crate::noise`]).
pub fn noise_model(scenario: &Scenario) -> ColoredNoise {
    let n = &scenario.noise;
    let dt = scenario.timing.dt_s;
    match n.input {
        NoiseInput::State => ColoredNoise {
            state_sigma: noise::state_sigma_per_step(n.sigma, dt),
            torque_sigma: 0.0,
            torque_ar: 0.0,
            sensor_sigma: n.sensor_sigma,
        },
        NoiseInput::Torque => ColoredNoise {
            state_sigma: 0.0,
            torque_sigma: n.sigma,
            torque_ar: noise::torque_ar(n.tau_s, dt),
            sensor_sigma: n.sensor_sigma,
        },
    }
}

/// The covariance `P_L` of the best prediction of `z(k + n_a)` (module docs), dimensionless.
pub fn prediction_error_covariance(
    model: &DiscreteModel,
    loop_delay_steps: usize,
    noise: &ColoredNoise,
) -> Result<SMatrix<f64, 6, 6>> {
    let (f, _, q) = augmented_model(model, noise);
    propagated(&f, &q, noise.sensor_sigma, loop_delay_steps)
}

/// `P_L` for the model `(F, Q)` whose first four states are measured.
fn propagated<const N: usize>(
    f: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    sensor_sigma: f64,
    loop_delay_steps: usize,
) -> Result<SMatrix<f64, N, N>> {
    let (mut p, _) = steady_state_filter(f, q, sensor_sigma)?;
    for _ in 0..loop_delay_steps {
        p = f * p * f.transpose() + q;
    }
    Ok((p + p.transpose()) * 0.5)
}

/// The plant of a scenario as the floor sees it: with or without muscles.
enum FloorModel {
    Body(DiscreteModel),
    Muscles(Matrix6<f64>, Matrix6x2<f64>),
}

impl FloorModel {
    fn of(scenario: &Scenario) -> Result<Self> {
        let (model, units) = DiscreteModel::dimensionless(&scenario.body, scenario.timing.dt_s)?;
        let c = &scenario.controller;
        if c.has_activation() {
            let (phi, gamma) = crate::muscle::pendulum_activation_zoh(scenario, &units)?;
            Ok(Self::Muscles(phi, gamma))
        } else {
            Ok(Self::Body(model))
        }
    }

    /// The `(ankle, hip)` variances of the prediction error across `l` steps.
    fn angle_variances(&self, l: usize, noise: &ColoredNoise) -> Result<(f64, f64)> {
        match self {
            Self::Body(m) => {
                let p = prediction_error_covariance(m, l, noise)?;
                Ok((p[(0, 0)], p[(1, 1)]))
            }
            Self::Muscles(phi, gamma) => {
                let (f, _, q) = activated_model(phi, gamma, noise);
                let p = propagated(&f, &q, noise.sensor_sigma, l)?;
                Ok((p[(0, 0)], p[(1, 1)]))
            }
        }
    }
}

/// The floor of a scenario on its own body, delays and noise.
pub fn predictability_floor(scenario: &Scenario) -> Result<PredictabilityFloor> {
    let d = scenario.delays()?;
    floor_of(
        &FloorModel::of(scenario)?,
        d.n_s + d.n_a,
        &noise_model(scenario),
    )
}

fn floor_of(model: &FloorModel, l: usize, noise: &ColoredNoise) -> Result<PredictabilityFloor> {
    let (va, vh) = model.angle_variances(l, noise)?;
    Ok(PredictabilityFloor {
        ankle: va.max(0.0).sqrt().to_degrees(),
        hip: vh.max(0.0).sqrt().to_degrees(),
    })
}

/// What would be standable: the largest noise level (at the scenario's delays) and the
/// largest delay (each way, at the scenario's noise) whose floor is `target_deg` on the worse
/// joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Standable {
    /// The floor's target, deg (1 deg).
    pub target_deg: f64,
    /// Largest `noise.sigma` with floor <= target at the scenario's delays.
    pub max_noise: f64,
    /// Largest delay each way (sensory = motor, a multiple of `dt`), s, with floor <= target
    /// at the scenario's noise; `None` when even zero delay exceeds it.
    pub max_delay_each_s: Option<f64>,
}

/// Floor target of [`standable`], deg.
pub const STANDABLE_FLOOR_DEG: f64 = 1.0;

/// Search the noise level (bisection on a log scale; the floor grows monotonically with it)
/// and the delay (over whole steps; the floor grows with the loop delay) for [`Standable`].
pub fn standable(scenario: &Scenario) -> Result<Standable> {
    let model = FloorModel::of(scenario)?;
    let d = scenario.delays()?;
    let l = d.n_s + d.n_a;
    let target = STANDABLE_FLOOR_DEG;
    let floor_at = |sigma: f64| -> Result<f64> {
        let mut s = scenario.clone();
        s.noise.sigma = sigma;
        Ok(floor_of(&model, l, &noise_model(&s))?.max_deg())
    };
    // Bracket, then bisect in log space to 1e-4 relative.
    let (mut lo, mut hi) = (0.0_f64, scenario.noise.sigma.max(1e-6));
    while floor_at(hi)? <= target {
        lo = hi;
        hi *= 10.0;
        if hi > 1e6 {
            break;
        }
    }
    if lo == 0.0 {
        lo = hi * 1e-12;
    }
    for _ in 0..60 {
        let mid = (lo * hi).sqrt();
        if floor_at(mid)? <= target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi / lo < 1.0 + 1e-4 {
            break;
        }
    }
    // The floor grows with the loop delay: propagate the filtered covariance two steps
    // (one each way) at a time, up to 2 s each way.
    let noise = noise_model(scenario);
    let max_steps = (2.0 / scenario.timing.dt_s).round() as usize;
    let max_delay = match &model {
        FloorModel::Body(m) => {
            let (f, _, q) = augmented_model(m, &noise);
            largest_delay(&f, &q, noise.sensor_sigma, max_steps, target)?
        }
        FloorModel::Muscles(phi, gamma) => {
            let (f, _, q) = activated_model(phi, gamma, &noise);
            largest_delay(&f, &q, noise.sensor_sigma, max_steps, target)?
        }
    }
    .map(|n| n as f64 * scenario.timing.dt_s);
    Ok(Standable {
        target_deg: target,
        max_noise: lo,
        max_delay_each_s: max_delay,
    })
}

/// The largest delay each way, in steps (up to `max_steps`), whose floor is at most
/// `target_deg` on the worse joint; `None` when even zero delay exceeds it.
fn largest_delay<const N: usize>(
    f: &SMatrix<f64, N, N>,
    q: &SMatrix<f64, N, N>,
    sensor_sigma: f64,
    max_steps: usize,
    target_deg: f64,
) -> Result<Option<usize>> {
    let mut p = propagated(f, q, sensor_sigma, 0)?;
    let mut max_delay = None;
    for n in 0..=max_steps {
        if n > 0 {
            for _ in 0..2 {
                p = f * p * f.transpose() + q;
            }
        }
        let worst = p[(0, 0)].max(p[(1, 1)]).max(0.0).sqrt().to_degrees();
        if worst <= target_deg {
            max_delay = Some(n);
        } else {
            break;
        }
    }
    Ok(max_delay)
}
