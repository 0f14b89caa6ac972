//! The second paper's LQG (Mihelj, Munih & Ponikvar 2003) in the closed loop
//! (`controller.kind = "lqg"`, DESIGN.md section 6).
//!
//! # What the plant does
//!
//! Per joint, the command `u_c(k)` issued at step `k` (held over one step) passes the **true,
//! pure motor delay** `n_a dt` and then the **first-order muscle activation**
//! `τ_a ȧ = u_d − a` (`controller.activation_tau_s`), and the activated torque `a` acts on
//! the body. The activation is integrated exactly: with the delayed command `u_d(k)` held
//! over `[k dt, (k+1) dt)`, `a(t) = u_d + (a(k) − u_d) e^{−(t − k dt)/τ_a}`, so
//! `a(k+1) = α a(k) + (1 − α) u_d(k)`, `α = e^{−dt/τ_a}`. The linear plant advances the
//! pendulum and the activation together by the exact zero-order hold of the 6-state
//! `[[A_p, B_p], [0, −I/τ_a]]` (driven by `u_d`); the nonlinear plant evaluates the closed
//! form of `a(t)` at every RK4 stage. Torques that are not commands (band-limited motor noise,
//! perturbations: whatever the closed loop adds to "the torque acting during step k" on top
//! of the activation) act directly on the body, held over the step; they do not pass the
//! activation. The recorded torque of step `k` is the torque acting at `t = k dt`,
//! `a(k)` plus those additions (the activation varies within the step).
//!
//! # What the LQG measures
//!
//! `y(k) = [θ1, θ2, dθ1/dτ, dθ2/dτ, a_ankle]` (dimensionless: rad, rad/τ, `M g L`), taken
//! `n_s` steps late like every measurement (`x(k − n_s)` plus sensor noise). The measured
//! ankle torque is the **activation torque** `a_ankle(k − n_s)` (the muscle's own torque, not
//! including motor noise or perturbations), plus white noise of standard deviation
//! `noise.sensor_sigma` (in `M g L`), drawn after the four state-sensor draws of the step.
//!
//! # Sensory delay: handled
//!
//! A nonzero sensory delay is handled, not rejected: the design model's Padé block
//! approximates the whole loop delay `(n_s + n_a) dt`. This is exact for a linear plant:
//! with `x'(k) = x(k − n_s)` the measured signal is `x'(k)`, and `x'` is driven by the
//! commands delayed by `n_s + n_a` steps (a sensory delay can be moved through the plant to
//! the actuator side), so the LQG's model is that of `x'`. Its state estimate (the recorded
//! `estimate`, the pendulum part of `x̂(k|k)`) is therefore of the body `n_s` steps ago. The
//! paper's case (its 0.1 s "processing delay") is `n_s = 0`, `n_a = 0.1 s` (the
//! `mihelj2003` scenario).
//!
//! # Observer noise
//!
//! The design uses [`posture_mpc::LqgNoise::default`] (documented there); the scenario's
//! noise levels are those of the simulated plant, not the LQG's assumptions.

use nalgebra::{Matrix4x2, Matrix6, Matrix6x2, Vector2, Vector4, Vector6};

use posture_model::{
    DelayLine, DiscreteModel, ExtendedPlant, ExtendedSettings, LinearModel, Units, MAX_PADE_ORDER,
};
use posture_mpc::lqg::{LqgController, LqgDesign, LqgNoise, LqgSettings, LqgWeights};

use crate::error::{Result, SimError};
use crate::scenario::{ControllerKind, Delays, Noise, PlantKind, PlantSpec, Scenario};

/// Largest activation time constant accepted, s (a muscle is far faster; this only guards
/// against typos such as milliseconds given as seconds).
pub const MAX_ACTIVATION_TAU_S: f64 = 10.0;

/// The `mihelj2003` named scenario: the second paper's subject (`mihelj2003` body) on the
/// nonlinear plant, LQG with a 0.1 s activation and a 4th-order Padé model of the 0.1 s
/// processing (motor) delay, no sensory delay, small white state noise
/// ([`crate::scenario::SMALL_STATE_NOISE`]), dt 0.01 s, 60 s.
pub fn mihelj2003() -> Scenario {
    let mut s = Scenario {
        body: posture_model::Body::mihelj2003(),
        delays: Delays {
            sensory_s: 0.0,
            motor_s: 0.1,
        },
        noise: Noise {
            sigma: crate::scenario::SMALL_STATE_NOISE,
            ..Noise::default()
        },
        controller: crate::scenario::ControllerSpec::default(),
        plant: PlantSpec {
            kind: PlantKind::Nonlinear,
            ..PlantSpec::default()
        },
        ..Scenario::default()
    };
    s.controller.kind = ControllerKind::Lqg;
    s.controller.activation_tau_s = 0.1;
    s.controller.pade_order = 4;
    s
}

/// Checks the LQG fields of `[controller]` (checked for every kind: the defaults are valid).
///
/// # Errors
/// [`SimError::InvalidParameter`] naming `controller.activation_tau_s` or
/// `controller.pade_order`.
pub fn validate(s: &Scenario) -> Result<()> {
    let c = &s.controller;
    let tau = c.activation_tau_s;
    if !(tau.is_finite() && tau > 0.0 && tau <= MAX_ACTIVATION_TAU_S) {
        return Err(SimError::invalid(
            "controller.activation_tau_s",
            tau,
            format!("a number of seconds in (0, {MAX_ACTIVATION_TAU_S}]"),
        ));
    }
    if !(1..=MAX_PADE_ORDER).contains(&c.pade_order) {
        return Err(SimError::invalid(
            "controller.pade_order",
            c.pade_order,
            format!("an integer in [1, {MAX_PADE_ORDER}]"),
        ));
    }
    Ok(())
}

/// The extended-plant settings of a scenario's LQG: its Padé order and activation time
/// constant, and the whole loop delay `(n_s + n_a) dt` as the modelled delay (see the
/// module docs).
///
/// # Errors
/// Invalid delays (not multiples of `dt`).
pub fn extended_settings(s: &Scenario) -> Result<ExtendedSettings> {
    let d = s.delays()?;
    Ok(ExtendedSettings {
        pade_order: s.controller.pade_order,
        motor_delay_s: (d.n_s + d.n_a) as f64 * s.timing.dt_s,
        activation_tau_s: s.controller.activation_tau_s,
    })
}

/// The LQG design of a scenario (whatever its `controller.kind`): the dimensionless extended
/// plant of its body with [`extended_settings`], its `q`, `r1`, `r2`, the default observer
/// noise and its Riccati settings.
///
/// # Errors
/// Invalid scenario; the design's errors.
pub fn design(s: &Scenario) -> Result<LqgDesign> {
    s.validate()?;
    let (plant, _) = ExtendedPlant::dimensionless(&s.body, &extended_settings(s)?)?;
    let c = &s.controller;
    Ok(LqgDesign::new(
        &plant,
        &LqgWeights {
            q: c.q,
            r1: c.r1,
            r2: c.r2,
        },
        &LqgNoise::default(),
        &LqgSettings { riccati: c.riccati },
    )?)
}

/// The LQG and the muscle activation of the plant, for one run (dimensionless units).
pub(crate) struct LqgLoop {
    ctrl: LqgController,
    /// Activation state `a(k)` of both joints, `M g L`.
    act: Vector2<f64>,
    /// Past ankle activations for the measurement (`n_s` long).
    act_hist: DelayLine<f64>,
    /// `e^{−dt/τ_a}`.
    alpha: f64,
    /// Activation time constant, s.
    tau_s: f64,
    /// Exact ZOH of pendulum + activation (6 states) driven by the delayed command.
    phi: Matrix6<f64>,
    gamma: Matrix6x2<f64>,
    /// ZOH input matrix of the pendulum alone (for the torques that bypass the activation).
    b_direct: Matrix4x2<f64>,
    /// Most recent delayed command `u_d(k)`.
    u_delayed: Vector2<f64>,
}

impl LqgLoop {
    /// The loop's LQG for `s`, started from a body held at `q0` (rad) by `u_hold` (`M g L`)
    /// for all `t < 0`: the activation, the measured-torque history and the LQG's prediction
    /// start there.
    pub(crate) fn new(
        s: &Scenario,
        model: &DiscreteModel,
        units: &Units,
        q0: Vector2<f64>,
        u_hold: Vector2<f64>,
    ) -> Result<Self> {
        let design = design(s)?;
        let mut ctrl = design.controller(s.timing.dt_s)?;
        let held = design.held_state([q0[0], q0[1]], [u_hold[0], u_hold[1]])?;
        ctrl.set_prediction(held.as_slice())?;
        let settings = ExtendedSettings {
            motor_delay_s: 0.0,
            ..extended_settings(s)?
        };
        let nd = LinearModel::linearize(&s.body)?.nondimensional(units)?;
        let six = ExtendedPlant::new(&nd, &settings, units.beta)?;
        let (phi, gamma) = six.discretize(s.timing.dt_s / units.beta)?;
        let d = s.delays()?;
        let tau_s = s.controller.activation_tau_s;
        Ok(Self {
            ctrl,
            act: u_hold,
            act_hist: DelayLine::new(d.n_s, u_hold[0]),
            alpha: (-s.timing.dt_s / tau_s).exp(),
            tau_s,
            phi: Matrix6::from_fn(|i, j| phi[(i, j)]),
            gamma: Matrix6x2::from_fn(|i, j| gamma[(i, j)]),
            b_direct: model.b,
            u_delayed: u_hold,
        })
    }

    /// The command `u_c(k)` for the delayed state measurement `y` and the ankle-torque sensor
    /// noise `w_torque`; also returns the pendulum part of the LQG's estimate `x̂(k|k)`.
    pub(crate) fn command(
        &mut self,
        y: &Vector4<f64>,
        w_torque: f64,
    ) -> (Vector4<f64>, Vector2<f64>) {
        let a_meas = self.act_hist.oldest_or(self.act[0]) + w_torque;
        let u = self.ctrl.command(&[y[0], y[1], y[2], y[3], a_meas]);
        let e = self.ctrl.estimate();
        (
            Vector4::new(e[0], e[1], e[2], e[3]),
            Vector2::new(u[0], u[1]),
        )
    }

    /// The torque the muscles produce at the start of step `k`, given the command that leaves
    /// the motor delay now (`u_d(k)`): the activation `a(k)`.
    pub(crate) fn activation(&mut self, u_delayed: Vector2<f64>) -> Vector2<f64> {
        self.u_delayed = u_delayed;
        self.act
    }

    /// Advance the linear plant (dimensionless) one step from `x`, with `u` the torque at the
    /// start of the step (`a(k)` plus any direct torque); advances the activation too.
    pub(crate) fn step_linear(&mut self, x: &Vector4<f64>, u: &Vector2<f64>) -> Vector4<f64> {
        let direct = u - self.act;
        let x6 = Vector6::new(x[0], x[1], x[2], x[3], self.act[0], self.act[1]);
        let next = self.phi * x6 + self.gamma * self.u_delayed;
        let xp = Vector4::new(next[0], next[1], next[2], next[3]) + self.b_direct * direct;
        self.advance_activation();
        xp
    }

    /// Advance the nonlinear plant (SI) one step of its `dt` with its RK4 substeps;
    /// `u_si` the torque at the start of the step (N m), `units` to convert the activation,
    /// `platform_a` the support-surface acceleration held over the step (m/s², 0 for none:
    /// [`posture_model::platform::derivative`] is then the plain rigid-body derivative).
    pub(crate) fn step_nonlinear(
        &mut self,
        plant: &posture_model::NonlinearPlant,
        units: &Units,
        x_si: &Vector4<f64>,
        u_si: &Vector2<f64>,
        platform_a: f64,
    ) -> Vector4<f64> {
        let derivative = |x: &Vector4<f64>, u: &Vector2<f64>| {
            posture_model::platform::derivative(&plant.body, x, u, platform_a)
        };
        let a0 = units.input_from_nd(&self.act);
        let ud = units.input_from_nd(&self.u_delayed);
        let direct = u_si - a0;
        let tau = self.tau_s;
        let torque = |t: f64| ud + (a0 - ud) * (-t / tau).exp() + direct;
        let n = plant.substeps.max(1);
        let h = plant.dt / n as f64;
        let mut x = *x_si;
        for i in 0..n {
            let t = i as f64 * h;
            let (u0, um, u1) = (torque(t), torque(t + 0.5 * h), torque(t + h));
            let k1 = derivative(&x, &u0);
            let k2 = derivative(&(x + k1 * (0.5 * h)), &um);
            let k3 = derivative(&(x + k2 * (0.5 * h)), &um);
            let k4 = derivative(&(x + k3 * h), &u1);
            x += (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (h / 6.0);
        }
        self.advance_activation();
        x
    }

    fn advance_activation(&mut self) {
        self.act_hist.push(self.act[0]);
        self.act = self.act * self.alpha + self.u_delayed * (1.0 - self.alpha);
    }
}
