//! The closed loop: true plant, process and sensor noise, delayed measurement, estimator,
//! controller and torque delay (ARCHITECTURE.md sections 4, 5 and 7).
//!
//! # One step `k` (sampling interval `dt`)
//!
//! 1. The controller's measurement is `y(k) = x(k - n_s) + w(k)` (dimensionless, `w` white
//!    with standard deviation `sensor_noise`).
//!
//!    Before `t = 0` the body was held static at its initial angles (zero rates) by the
//!    torques that balance gravity there, and those torques are the command history the
//!    controller knows: so `x(j) = [θ1(0), θ2(0), 0, 0]` and `u(j) = u_hold` for `j < 0`
//!    (`u_hold` from the linear model for the linear plant, the exact gravity torque for the
//!    nonlinear one). The initial rates, if any, start at `t = 0` (a push). This makes the
//!    history consistent with the dynamics, so that with long delays the body does not fall
//!    unobserved during the first loop delay.
//! 2. The estimator turns `y(k)` and the commands it knows into `x̂(k + n_a | k)`.
//! 3. The controller issues `u_c(k)` for that state; it will act at step `k + n_a`.
//! 4. The torque acting during step `k` is `u(k) = u_c(k - n_a)` (zero for `k < n_a`), plus the
//!    torque noise when the process noise enters as torque, plus the `ankle` and `hip`
//!    perturbations active at step `k` ([`crate::perturbation`]; the controller is not told).
//!    A `platform` perturbation (support-surface acceleration `a`, held over the step) adds the
//!    generalized forces of [`posture_model::platform`]: exact on the nonlinear plant (RK4 in
//!    the foot's frame), the equivalent torque `-a Pᵀ` through `B` on the linear plant, and the
//!    term `E a` in the linearized COP.
//!
//!    With muscles (the LQG, `controller.kind = "lqg"`, and the LQR with
//!    `controller.activation`), `u_c(k - n_a)` plus the torque noise is the input of the
//!    muscle activation instead, and `u(k)` is the activation `a(k)` plus the perturbations
//!    ([`crate::muscle`]); steps 2-3 are then the LQG's own observer on the outputs (angles,
//!    rates, ankle torque, [`crate::lqg`]), or the LQR's eight-state Kalman predictor
//!    ([`posture_mpc::kalman_colored::ActivatedKalmanPredictor`]).
//! 5. The COP at step `k` is computed from `x(k)` and `u(k)` (linearized for the linear
//!    plant, the foot balance of [`posture_model::cop`] for the nonlinear one); the step is
//!    recorded; then the plant advances to `x(k+1)`, with the state noise added.
//!
//! The linear plant never "falls", but the first time an angle leaves the small-angle range
//! ([`SMALL_ANGLE_LIMIT_RAD`]) is reported, and a run whose state exceeds
//! [`DIVERGENCE_LIMIT_RAD`] is stopped as diverged. The nonlinear plant falls when the COP
//! leaves the base of support or an angle passes the body's joint limits; the run stops there.
//!
//! Memory: the loop itself allocates only at construction. The per-step record goes to a
//! [`Recorder`] (streamed); for the summary metrics the loop keeps five `f64` columns
//! (two angles, two torques, the COP), 40 bytes per step.
//!
//! Determinism: all randomness comes from one `ChaCha8Rng` seeded with the scenario's seed,
//! drawn in a fixed order (process noise, then sensor noise, each step), so the same scenario
//! gives a bit-identical trajectory. Only the measured solver times differ between runs.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use nalgebra::{Vector2, Vector4};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use posture_model::{
    cop, DelayLine, DelaySteps, DiscreteModel, LinearModel, NonlinearPlant, Units,
};

use crate::error::{Result, SimError};
use crate::scenario::{BaseOfSupport, EstimatorKind, NoiseInput, PlantKind, Scenario};
use crate::summary::{Columns, FallKind, SolverAccumulator};
pub use crate::summary::{Metrics, RunSummary, SolverStats};
use posture_mpc::kalman::{KalmanNoise, KalmanPredictor};
use posture_mpc::ColoredKalmanPredictor;
use posture_mpc::ControlStatus;

/// Beyond this angle (rad, about 11.5°) the linearization is reported as no longer meaningful.
pub const SMALL_ANGLE_LIMIT_RAD: f64 = 0.2;
/// A linear-plant run whose angles exceed this (rad) has diverged and is stopped.
pub const DIVERGENCE_LIMIT_RAD: f64 = std::f64::consts::PI;
/// Largest RK4 substep of the nonlinear plant, s: the fastest open-loop mode of the presets
/// grows at about 16 1/s, so `h λ <= 0.04` keeps RK4's local error near round-off.
pub const MAX_RK4_SUBSTEP_S: f64 = 0.0025;

/// Everything recorded at one step, in SI (angles rad, rates rad/s, torques N m, COP m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepRecord {
    /// Step index `k`.
    pub k: usize,
    /// Simulated time `k dt`, s.
    pub t_s: f64,
    /// True state `x(k)`.
    pub state: [f64; 4],
    /// The controller's estimate `x̂(k + n_a | k)` of the state at which its command acts.
    pub estimate: [f64; 4],
    /// The delayed, noisy measurement `y(k)` of `x(k - n_s)`.
    pub measurement: [f64; 4],
    /// Command `u_c(k)` issued at step `k` (acts at `k + n_a`).
    pub command: [f64; 2],
    /// Torque acting on the body during step `k`: the delayed command plus the torque noise,
    /// or with muscles the activation that sum drives (step 4 of the module docs), plus any
    /// active ankle and hip perturbations (a platform acceleration is not a joint torque and
    /// is not included).
    pub torque: [f64; 2],
    /// COP of the simulated plant, m (linearized for the linear plant).
    pub cop_m: f64,
    /// Linearized COP `COP* + C x + D u`, m (equal to `cop_m` for the linear plant).
    pub cop_linear_m: f64,
    /// Process noise drawn this step (dimensionless; state noise on all four components, or
    /// torque noise on the first two).
    pub process_noise: [f64; 4],
    /// Sensor noise drawn this step (dimensionless).
    pub sensor_noise: [f64; 4],
    /// The controller's status.
    pub status: ControlStatus,
}

/// Receives the per-step records as the simulation runs (streamed: nothing is kept).
pub trait Recorder {
    /// Handle one step. An error stops the run.
    fn record(&mut self, step: &StepRecord) -> std::result::Result<(), String>;
}

/// A recorder that keeps nothing.
#[derive(Debug, Default, Clone, Copy)]
pub struct NullRecorder;

impl Recorder for NullRecorder {
    fn record(&mut self, _: &StepRecord) -> std::result::Result<(), String> {
        Ok(())
    }
}

/// Hands every step to several recorders, in order; the first error stops the run.
pub struct Tee<'a>(pub Vec<&'a mut dyn Recorder>);

impl Recorder for Tee<'_> {
    fn record(&mut self, step: &StepRecord) -> std::result::Result<(), String> {
        for r in &mut self.0 {
            r.record(step)?;
        }
        Ok(())
    }
}

/// A recorder that keeps every step in memory, as columns.
#[derive(Debug, Default, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Time, s.
    pub t_s: Vec<f64>,
    /// True states.
    pub state: Vec<[f64; 4]>,
    /// Estimates `x̂(k + n_a | k)`.
    pub estimate: Vec<[f64; 4]>,
    /// Measurements `y(k)`.
    pub measurement: Vec<[f64; 4]>,
    /// Commands `u_c(k)`, N m.
    pub command: Vec<[f64; 2]>,
    /// Acting torques, N m.
    pub torque: Vec<[f64; 2]>,
    /// Plant COP, m.
    pub cop_m: Vec<f64>,
    /// Linearized COP, m.
    pub cop_linear_m: Vec<f64>,
    /// Process noise.
    pub process_noise: Vec<[f64; 4]>,
    /// Sensor noise.
    pub sensor_noise: Vec<[f64; 4]>,
    /// Controller status.
    pub status: Vec<ControlStatus>,
}

impl Recorder for Trajectory {
    fn record(&mut self, s: &StepRecord) -> std::result::Result<(), String> {
        self.t_s.push(s.t_s);
        self.state.push(s.state);
        self.estimate.push(s.estimate);
        self.measurement.push(s.measurement);
        self.command.push(s.command);
        self.torque.push(s.torque);
        self.cop_m.push(s.cop_m);
        self.cop_linear_m.push(s.cop_linear_m);
        self.process_noise.push(s.process_noise);
        self.sensor_noise.push(s.sensor_noise);
        self.status.push(s.status);
        Ok(())
    }
}

impl<R: Recorder + ?Sized> Recorder for &mut R {
    fn record(&mut self, s: &StepRecord) -> std::result::Result<(), String> {
        (**self).record(s)
    }
}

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

/// The controller of a run: state feedback on the estimator's prediction, or the LQG on
/// the outputs (with its own observer; the plant then applies the muscle activation).
enum Control {
    /// State feedback on the estimator's prediction.
    Feedback(Box<dyn posture_mpc::Controller>, Estimator),
    Lqg(Box<crate::lqg::LqgLoop>),
    /// The LQR with muscle activation (`controller.activation`), with its own predictor.
    Activated(Box<crate::muscle::ActivatedLqrLoop>),
}

impl Control {
    /// The plant's muscles, when it has them.
    fn muscles(&mut self) -> Option<&mut crate::muscle::Muscles> {
        match self {
            Control::Feedback(..) => None,
            Control::Lqg(l) => Some(&mut l.muscles),
            Control::Activated(l) => Some(&mut l.muscles),
        }
    }
}

/// The plant being simulated.
enum Plant {
    Linear,
    Nonlinear(NonlinearPlant),
}

/// The dimensionless discrete model of a scenario (`dt` in units of `β`).
pub fn discrete_model(scenario: &Scenario) -> Result<(DiscreteModel, Units)> {
    Ok(DiscreteModel::dimensionless(
        &scenario.body,
        scenario.timing.dt_s,
    )?)
}

/// The continuous-time dimensionless linear model of a scenario's body.
fn continuous_nd(scenario: &Scenario, units: &Units) -> Result<LinearModel> {
    Ok(LinearModel::linearize(&scenario.body)?.nondimensional(units)?)
}

/// Run a scenario to the end, streaming every step to `recorder`. `stop`, when set from
/// another thread (a Ctrl-C handler), ends the run early; the summary then says `truncated`.
pub fn run(
    scenario: &Scenario,
    recorder: &mut dyn Recorder,
    stop: Option<&AtomicBool>,
) -> Result<RunSummary> {
    scenario.validate()?;
    let (model, units) = discrete_model(scenario)?;
    let delays = scenario.delays()?;
    let lqg = scenario.controller.kind == crate::scenario::ControllerKind::Lqg;
    let activated = scenario.controller.activation && !lqg;
    let body = &scenario.body;
    let plant = match scenario.plant.kind {
        PlantKind::Linear => Plant::Linear,
        PlantKind::Nonlinear => {
            let substeps = (scenario.timing.dt_s / MAX_RK4_SUBSTEP_S).ceil() as usize;
            Plant::Nonlinear(NonlinearPlant::new(
                body.clone(),
                scenario.timing.dt_s,
                substeps,
            ))
        }
    };
    let sigma = scenario.state_noise_per_step();
    let torque_noise = scenario.noise.input == NoiseInput::Torque;
    let torque_ar = crate::noise::torque_ar(scenario.noise.tau_s, scenario.timing.dt_s);
    let torque_innovation = crate::noise::torque_innovation_sigma(
        scenario.noise.sigma,
        scenario.noise.tau_s,
        scenario.timing.dt_s,
    );
    let n = scenario.steps();
    let x0 = units.state_to_nd(&Vector4::from(scenario.initial_state));
    let mut x = x0;
    let x_hist = Vector4::new(x0[0], x0[1], 0.0, 0.0);
    let q0 = Vector2::new(x0[0], x0[1]);
    let u_hold = match &plant {
        Plant::Linear => continuous_nd(scenario, &units)?.holding_input(&q0)?,
        Plant::Nonlinear(_) => {
            units.input_to_nd(&posture_model::dynamics::holding_torque(body, &q0))
        }
    };
    // The LQG (controller.kind = "lqg") runs on the outputs with its own observer, the LQR
    // with activation on its own eight-state predictor, and the plant applies their muscles
    // (crate::muscle); only state feedback uses the estimators above.
    let mut control = if lqg {
        Control::Lqg(Box::new(crate::lqg::LqgLoop::new(
            scenario, &model, &units, q0, u_hold,
        )?))
    } else if activated {
        Control::Activated(Box::new(crate::muscle::ActivatedLqrLoop::new(
            scenario, &model, &units, x_hist, u_hold,
        )?))
    } else {
        let controller = crate::controllers::build(scenario, &model)?;
        let mut estimator = estimator(scenario, &model, delays)?;
        // The estimator knows the held history.
        match &mut estimator {
            Estimator::Kalman(k) => **k = (**k).clone().with_initial_estimate(x_hist),
            Estimator::Colored(k) => **k = (**k).clone().with_initial_estimate(x_hist),
            Estimator::Exact(_) => {}
        }
        for _ in 0..=delays.n_s + delays.n_a {
            estimator.commanded(&u_hold);
        }
        Control::Feedback(controller, estimator)
    };
    // Ring of true states for the sensory delay (x(k - n_s) .. x(k - 1)).
    let mut past_states = DelayLine::new(delays.n_s, x_hist);
    // Ring of commands for the motor delay (u_c(k - n_a) .. u_c(k - 1)).
    let mut pending = DelayLine::new(delays.n_a, u_hold);
    let mut rng = ChaCha8Rng::seed_from_u64(scenario.seed);
    // The torque noise starts in its stationary distribution.
    let mut eta = Vector2::zeros();
    if torque_noise && scenario.noise.sigma > 0.0 {
        eta = Vector2::new(normal(&mut rng), normal(&mut rng)) * scenario.noise.sigma;
    }

    // Perturbations: none in a default scenario, and then none of this runs, so that runs
    // without perturbations are bit-identical to runs before perturbations existed.
    let perturbations = &scenario.perturbation;
    let perturbed = !perturbations.is_empty();
    let platform_cop = if perturbed {
        posture_model::platform::cop_platform_coefficient(body)
    } else {
        0.0
    };
    let mut cols = Columns::with_capacity(n);
    let mut summary_solver = SolverAccumulator::default();
    let mut fell: Option<Fall> = None;
    let mut left_small = None;
    let mut truncated = false;
    let mut steps = 0usize;

    for k in 0..n {
        if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            truncated = true;
            break;
        }
        let t = k as f64 * scenario.timing.dt_s;
        // 1. Delayed measurement.
        let delayed = past_states.oldest_or(x);
        let mut w = [0.0; 4];
        if scenario.noise.sensor_sigma > 0.0 {
            for wi in &mut w {
                *wi = scenario.noise.sensor_sigma * normal(&mut rng);
            }
        }
        let y = delayed + Vector4::from(w);
        // 2-3. Estimate and command.
        let (x_hat, u_c, status) = match &mut control {
            Control::Feedback(controller, estimator) => {
                let x_hat = estimator.update(&y)?;
                let t0 = Instant::now();
                let (u_c, mut status) = controller.command(&x_hat)?;
                status.time_s = t0.elapsed().as_secs_f64();
                estimator.commanded(&u_c);
                (x_hat, u_c, status)
            }
            Control::Lqg(l) => {
                // The ankle-torque sensor's noise, drawn after the four state sensors'.
                let w_torque = if scenario.noise.sensor_sigma > 0.0 {
                    scenario.noise.sensor_sigma * normal(&mut rng)
                } else {
                    0.0
                };
                let t0 = Instant::now();
                let (x_hat, u_c) = l.command(&y, w_torque);
                (x_hat, u_c, ControlStatus::lqr(t0.elapsed().as_secs_f64()))
            }
            Control::Activated(l) => {
                let t0 = Instant::now();
                let (x_hat, u_c) = l.command(&y);
                (x_hat, u_c, ControlStatus::lqr(t0.elapsed().as_secs_f64()))
            }
        };
        summary_solver.add(&status);
        // 4. Acting torque.
        let mut u = pending.push(u_c);
        let mut v = [0.0; 4];
        match scenario.noise.input {
            NoiseInput::State => {
                if sigma > 0.0 {
                    for vi in &mut v {
                        *vi = sigma * normal(&mut rng);
                    }
                }
            }
            NoiseInput::Torque => {
                v[0] = eta[0];
                v[1] = eta[1];
                u += eta;
            }
        }
        if let Some(m) = control.muscles() {
            // The delayed command (plus the motor noise on it) drives the activation; the
            // muscles' torque acts now.
            u = m.activation(u);
        }
        let mut platform_a = 0.0;
        if perturbed {
            let pv = crate::perturbation::values_at(perturbations, t, scenario.timing.dt_s);
            if pv[0] != 0.0 || pv[1] != 0.0 {
                u += units.input_to_nd(&Vector2::new(pv[0], pv[1]));
            }
            platform_a = pv[2];
        }
        // 5. COP, record, advance.
        let x_si = units.state_from_nd(&x);
        let u_si = units.input_from_nd(&u);
        let mut cop_lin = units.cop_from_nd(model.cop_equilibrium + model.cop_deviation(&x, &u));
        if platform_a != 0.0 {
            cop_lin += platform_cop * platform_a;
        }
        let cop_plant = match &plant {
            Plant::Linear => cop_lin,
            Plant::Nonlinear(_) if platform_a != 0.0 => {
                posture_model::platform::cop_foot_balance(body, &x_si, &u_si, platform_a)
            }
            Plant::Nonlinear(_) => cop::cop_foot_balance(body, &x_si, &u_si),
        };
        let record = StepRecord {
            k,
            t_s: t,
            state: x_si.into(),
            estimate: units.state_from_nd(&x_hat).into(),
            measurement: units.state_from_nd(&y).into(),
            command: units.input_from_nd(&u_c).into(),
            torque: u_si.into(),
            cop_m: cop_plant,
            cop_linear_m: cop_lin,
            process_noise: v,
            sensor_noise: w,
            status,
        };
        recorder.record(&record).map_err(SimError::Recorder)?;
        steps += 1;
        if let Plant::Linear = &plant {
            if left_small.is_none()
                && (x[0].abs() > SMALL_ANGLE_LIMIT_RAD || x[1].abs() > SMALL_ANGLE_LIMIT_RAD)
            {
                left_small = Some(t);
            }
        }
        fell = fall_check(scenario, &plant, &x, &x_si, cop_plant).map(|(kind, why)| Fall {
            at_s: t,
            kind,
            reason: why,
        });
        if fell.is_none() {
            cols.push(&x_si, &u_si, cop_plant);
        }
        if fell.is_some() {
            break;
        }
        past_states.push(x);
        if let Control::Lqg(l) = &mut control {
            l.record_activation();
        }
        x = match (&plant, control.muscles()) {
            (Plant::Linear, Some(m)) if platform_a != 0.0 => {
                let u_eq = posture_model::platform::equivalent_torque(body, platform_a);
                m.step_linear(&x, &(u + units.input_to_nd(&u_eq)))
            }
            (Plant::Linear, Some(m)) => m.step_linear(&x, &u),
            (Plant::Nonlinear(p), Some(m)) => {
                units.state_to_nd(&m.step_nonlinear(p, &units, &x_si, &u_si, platform_a))
            }
            (Plant::Linear, _) if platform_a != 0.0 => {
                let u_eq = posture_model::platform::equivalent_torque(body, platform_a);
                model.step(&x, &(u + units.input_to_nd(&u_eq)))
            }
            (Plant::Linear, _) => model.step(&x, &u),
            (Plant::Nonlinear(p), _) if platform_a != 0.0 => {
                units.state_to_nd(&p.step_on_platform(&x_si, &u_si, platform_a))
            }
            (Plant::Nonlinear(p), _) => units.state_to_nd(&p.step(&x_si, &u_si)),
        };
        if torque_noise {
            if torque_innovation > 0.0 {
                let xi = Vector2::new(normal(&mut rng), normal(&mut rng));
                eta = eta * torque_ar + xi * torque_innovation;
            }
        } else {
            x += Vector4::from(v);
        }
    }

    let (metrics, sdf_curve) = cols.metrics(scenario.timing.dt_s)?;
    let response = if perturbed {
        Some(cols.responses(perturbations, body.cop_equilibrium(), scenario.timing.dt_s))
    } else {
        None
    };
    let floor = crate::floor::predictability_floor(scenario)?;
    let verdict = match &fell {
        Some(f) if floor.max_deg() > SMALL_ANGLE_LIMIT_RAD.to_degrees() => {
            let st = crate::floor::standable(scenario)?;
            Some(crate::summary::unstandable_sentence(&floor, &st, f.kind))
        }
        _ => None,
    };
    Ok(RunSummary {
        steps,
        fell: fell.is_some(),
        fell_at_s: fell.as_ref().map(|f| f.at_s),
        fall_kind: fell.as_ref().map(|f| f.kind),
        fall_reason: fell.map(|f| f.reason),
        metrics_until_s: cols.len() as f64 * scenario.timing.dt_s,
        predictability_floor_deg: floor,
        floor_verdict: verdict,
        base_of_support: scenario.plant.base_of_support,
        left_small_angle_range_at_s: left_small,
        truncated,
        metrics,
        sdf_curve,
        solver: summary_solver.finish(match &control {
            Control::Feedback(c, _) => c.name(),
            Control::Lqg(_) => "lqg",
            Control::Activated(_) => "lqr",
        }),
        response,
    })
}

/// The delay-compensating estimator of a state-feedback run, started at rest.
fn estimator(scenario: &Scenario, model: &DiscreteModel, delays: DelaySteps) -> Result<Estimator> {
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

/// A fall: when, which kind, why in words.
struct Fall {
    at_s: f64,
    kind: FallKind,
    reason: String,
}

/// Whether the state or COP of this step is a fall (ARCHITECTURE.md section 7), and why.
///
/// Both plants: the COP leaving `[heel_x, toe_x]` is a `support` fall (unless the scenario
/// ignores the base of support on the linear plant). The nonlinear plant also falls when an
/// angle passes the body's joint limits (`angle`); the linear plant is stopped as `diverged`
/// when an angle exceeds [`DIVERGENCE_LIMIT_RAD`] (or stops being finite).
fn fall_check(
    scenario: &Scenario,
    plant: &Plant,
    x_nd: &Vector4<f64>,
    x_si: &Vector4<f64>,
    cop: f64,
) -> Option<(FallKind, String)> {
    let body = &scenario.body;
    let f = &body.foot;
    let check_support = match plant {
        Plant::Linear => scenario.plant.base_of_support == BaseOfSupport::Check,
        Plant::Nonlinear(_) => true,
    };
    if let Plant::Linear = plant {
        if !(x_nd[0].abs() <= DIVERGENCE_LIMIT_RAD && x_nd[1].abs() <= DIVERGENCE_LIMIT_RAD) {
            return Some((
                FallKind::Diverged,
                format!("the linear model diverged (|angle| > {DIVERGENCE_LIMIT_RAD:.3} rad)"),
            ));
        }
    }
    if check_support && !(cop >= f.heel_x && cop <= f.toe_x) {
        return Some((
            FallKind::Support,
            format!(
                "COP = {:.1} mm left the base of support [{:.1}, {:.1}] mm",
                1e3 * cop,
                1e3 * f.heel_x,
                1e3 * f.toe_x
            ),
        ));
    }
    if let Plant::Nonlinear(_) = plant {
        let l = &body.limits;
        if !(x_si[0] >= l.theta1_min && x_si[0] <= l.theta1_max) {
            return Some((
                FallKind::Angle,
                format!("theta1 = {:.1} deg passed its limit", x_si[0].to_degrees()),
            ));
        }
        if !(x_si[1] >= l.theta2_min && x_si[1] <= l.theta2_max) {
            return Some((
                FallKind::Angle,
                format!("theta2 = {:.1} deg passed its limit", x_si[1].to_degrees()),
            ));
        }
    }
    None
}

/// Run a scenario and keep the whole trajectory in memory.
pub fn simulate(scenario: &Scenario) -> Result<(RunSummary, Trajectory)> {
    let mut traj = Trajectory::default();
    let summary = run(scenario, &mut traj, None)?;
    Ok((summary, traj))
}

/// One standard normal draw.
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}
