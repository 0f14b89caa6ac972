//! Sensory and motor delays, and the delay-augmented system.
//!
//! # Conventions (ARCHITECTURE.md section 4)
//!
//! With sampling interval `δ`, the sensory delay is `τ_s = n_s δ` and the motor delay
//! `τ_a = n_a δ`. The controller sees `y(k) = x(k - n_s)` and knows the commands it has issued;
//! a command `u_c(k)` issued at step `k` acts on the body at step `k + n_a`, so the torque
//! acting during step `k` is `u(k) = u_c(k - n_a)`.
//!
//! # Augmented state (first paper, eq. 21, with separate delays)
//!
//! ```text
//! z(k) = [x(k - n_s); x(k - n_s + 1); ...; x(k); u_c(k - n_a); ...; u_c(k - 1)]
//! ```
//!
//! of dimension `4 (n_s + 1) + 2 n_a`, with
//!
//! ```text
//! z(k+1) = A_z z(k) + B_z u_c(k) + E_z v(k)
//! y(k)   = C_meas z(k)       = [x(k - n_s); u_c(k - n_a); ...; u_c(k - 1)]
//! COP(k) - COP* = c_cop z(k) + d_cop u_c(k)      (d_cop = 0 unless n_a = 0)
//! ```
//!
//! where the `x` blocks shift up by one, the newest is `x(k+1) = Ā x(k) + B̄ u_c(k - n_a)`
//! (`B̄ u_c(k)` through `B_z` when `n_a = 0`), the command blocks shift up and the newest is
//! `u_c(k)`. `E_z` places process noise `v(k)` on the newest `x` block.
//! These explicit (sparse-structured, dynamically sized) matrices are faer matrices; they are
//! the reference formulation. Production code uses the shift-register structure instead:
//! [`DelaySteps::predict`] (or [`DelaySteps::predict_line`]), with the histories kept in
//! [`DelayLine`]s.
//!
//! # Seconds to steps
//!
//! [`whole_steps`] is the one conversion of a span in seconds to whole steps of `dt`
//! ([`delay_steps`] wraps it with validation and the error naming the nearest valid delays).

use faer::Mat;
use nalgebra::{Vector2, Vector4};
use serde::{Deserialize, Serialize};

use crate::discrete::DiscreteModel;
use crate::error::{ModelError, Result};

mod line;
pub use line::DelayLine;

/// Relative tolerance when checking that a delay is a whole number of steps (absorbs the
/// round-off of decimal inputs such as `0.3 / 0.1`).
pub const DELAY_STEP_TOLERANCE: f64 = 1e-9;

/// Longest sensory or motor delay accepted, s ([`delay_steps`]): human loop delays are
/// 0.05-0.3 s each way; two seconds is far beyond any of them and bounds the memory of the
/// delay lines and predictors.
pub const MAX_DELAY_S: f64 = 2.0;

/// Most steps one delay may span ([`delay_steps`]): [`MAX_DELAY_S`] at a 0.1 ms sampling
/// interval. The ring buffers and the predictor's command history are this long at most.
pub const MAX_DELAY_STEPS: usize = 20_000;

/// Largest dimension of the explicit delay-augmented system [`DelaySteps::augment_checked`]
/// builds: its matrices are dense, `nz x nz` (2 MB at 500; 0.3 s delays each way at dt = 0.005 s need 364), and the dense LQR design on it
/// costs `O(nz^3)` per Riccati iteration. The closed loop never builds it (it uses the
/// predictor); this bounds the reference formulation offered to tests and Python.
pub const MAX_AUGMENTED_DIM: usize = 500;

/// Delays in whole sampling intervals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct DelaySteps {
    /// Sensory delay `n_s` (steps).
    pub n_s: usize,
    /// Motor delay `n_a` (steps).
    pub n_a: usize,
}

/// The one rule that turns a span in seconds into whole steps of `dt` (delays here, the MPC
/// horizon in `posture-mpc`): `n = span_s / dt_s` is accepted when it lies within
/// [`DELAY_STEP_TOLERANCE`]` · max(r, 1)` of its nearest whole number `r`, and then `Ok(r)`;
/// otherwise `Err(n)`, the ratio, from which a caller names the nearest valid spans
/// `floor(n) · dt` and `ceil(n) · dt`. The inputs are not validated (see [`delay_steps`]).
pub fn whole_steps(span_s: f64, dt_s: f64) -> std::result::Result<usize, f64> {
    let n = span_s / dt_s;
    let r = n.round();
    if (n - r).abs() <= DELAY_STEP_TOLERANCE * r.max(1.0) {
        Ok(r as usize)
    } else {
        Err(n)
    }
}

/// Convert one delay in seconds to whole steps of `dt` ([`whole_steps`]), or name the nearest
/// valid delays.
pub fn delay_steps(name: &str, delay_s: f64, dt_s: f64) -> Result<usize> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(ModelError::invalid("dt", dt_s, "a finite number > 0 s"));
    }
    if !(delay_s.is_finite() && delay_s >= 0.0) {
        return Err(ModelError::invalid(
            name,
            crate::Num(delay_s),
            "a finite number >= 0 s",
        ));
    }
    if delay_s > MAX_DELAY_S {
        return Err(ModelError::invalid(
            name,
            crate::Num(delay_s),
            format!("a number of seconds in [0, {MAX_DELAY_S}] (human delays are 0.05-0.3 s)"),
        ));
    }
    let n = whole_steps(delay_s, dt_s).map_err(|n| ModelError::DelayNotMultiple {
        name: name.into(),
        value_s: delay_s,
        dt_s,
        below_s: n.floor() * dt_s,
        above_s: n.ceil() * dt_s,
    })?;
    if n > MAX_DELAY_STEPS {
        return Err(ModelError::invalid(
            name,
            crate::Num(delay_s),
            format!(
                "at most {MAX_DELAY_STEPS} steps of dt = {} s",
                crate::Num(dt_s)
            ),
        ));
    }
    Ok(n)
}

/// The explicit delay-augmented system (see the module docs).
#[derive(Debug, Clone)]
pub struct AugmentedSystem {
    /// `A_z`, `nz x nz`.
    pub a: Mat<f64>,
    /// `B_z`, `nz x 2`.
    pub b: Mat<f64>,
    /// Measurement map `C_meas`, `(4 + 2 n_a) x nz`.
    pub c_meas: Mat<f64>,
    /// COP map for the state, `1 x nz`.
    pub c_cop: Mat<f64>,
    /// COP map for the command issued now, `1 x 2`.
    pub d_cop: Mat<f64>,
    /// Process-noise map `E_z`, `nz x 4` (noise on the newest `x` block).
    pub e_noise: Mat<f64>,
    /// The delays.
    pub delays: DelaySteps,
}

impl AugmentedSystem {
    /// State dimension `4 (n_s + 1) + 2 n_a`.
    pub fn dim(&self) -> usize {
        self.a.nrows()
    }
}

impl DelaySteps {
    /// Delays from seconds: `sensory_delay` and `motor_delay` must be whole multiples of `dt`.
    pub fn from_seconds(sensory_delay_s: f64, motor_delay_s: f64, dt_s: f64) -> Result<Self> {
        Ok(Self {
            n_s: delay_steps("sensory_delay", sensory_delay_s, dt_s)?,
            n_a: delay_steps("motor_delay", motor_delay_s, dt_s)?,
        })
    }

    /// Dimension `4 (n_s + 1) + 2 n_a` of the augmented state.
    pub fn augmented_dim(&self) -> usize {
        4 * (self.n_s + 1) + 2 * self.n_a
    }

    /// Index of the first component of `x(k)` (the newest state block) in `z`.
    pub fn current_state_offset(&self) -> usize {
        4 * self.n_s
    }

    /// Index of the first component of `u_c(k - n_a)` (the oldest command) in `z`.
    pub fn command_offset(&self) -> usize {
        4 * (self.n_s + 1)
    }

    /// [`DelaySteps::augment`], refusing (before any allocation) an augmented state larger
    /// than [`MAX_AUGMENTED_DIM`]; the error names the delays.
    pub fn augment_checked(&self, model: &DiscreteModel) -> Result<AugmentedSystem> {
        let nz = self.augmented_dim();
        if nz > MAX_AUGMENTED_DIM {
            return Err(ModelError::invalid(
                "sensory_delay, motor_delay",
                format!("{} and {} steps", self.n_s, self.n_a),
                format!(
                    "delays whose augmented state 4 (n_s + 1) + 2 n_a = {nz} is at most {MAX_AUGMENTED_DIM} (shorter delays or a longer dt)"
                ),
            ));
        }
        Ok(self.augment(model))
    }

    /// Build the explicit augmented matrices for `model`.
    pub fn augment(&self, model: &DiscreteModel) -> AugmentedSystem {
        let (ns, na) = (self.n_s, self.n_a);
        let nz = self.augmented_dim();
        let xo = self.current_state_offset();
        let uo = self.command_offset();
        let mut a = Mat::<f64>::zeros(nz, nz);
        let mut b = Mat::<f64>::zeros(nz, 2);
        // Shift of the x blocks.
        for i in 0..4 * ns {
            a[(i, i + 4)] = 1.0;
        }
        // Newest x block: Ā x(k) + B̄ u_c(k - n_a).
        for i in 0..4 {
            for j in 0..4 {
                a[(xo + i, xo + j)] = model.a[(i, j)];
            }
            for j in 0..2 {
                if na > 0 {
                    a[(xo + i, uo + j)] = model.b[(i, j)];
                } else {
                    b[(xo + i, j)] = model.b[(i, j)];
                }
            }
        }
        // Shift of the command blocks; the newest is u_c(k).
        if na > 0 {
            for i in 0..2 * (na - 1) {
                a[(uo + i, uo + i + 2)] = 1.0;
            }
            b[(uo + 2 * (na - 1), 0)] = 1.0;
            b[(uo + 2 * (na - 1) + 1, 1)] = 1.0;
        }
        // Measurement: oldest x block and every command block.
        let mut c_meas = Mat::<f64>::zeros(4 + 2 * na, nz);
        for i in 0..4 {
            c_meas[(i, i)] = 1.0;
        }
        for i in 0..2 * na {
            c_meas[(4 + i, uo + i)] = 1.0;
        }
        // COP(k) = c x(k) + d u(k), u(k) = u_c(k - n_a).
        let mut c_cop = Mat::<f64>::zeros(1, nz);
        let mut d_cop = Mat::<f64>::zeros(1, 2);
        for j in 0..4 {
            c_cop[(0, xo + j)] = model.c[j];
        }
        for j in 0..2 {
            if na > 0 {
                c_cop[(0, uo + j)] = model.d[j];
            } else {
                d_cop[(0, j)] = model.d[j];
            }
        }
        let mut e_noise = Mat::<f64>::zeros(nz, 4);
        for i in 0..4 {
            e_noise[(xo + i, i)] = 1.0;
        }
        AugmentedSystem {
            a,
            b,
            c_meas,
            c_cop,
            d_cop,
            e_noise,
            delays: *self,
        }
    }

    /// Exact delay predictor: propagate the delayed state `x(k - n_s)` through the torques
    /// acting during steps `k - n_s, ..., k + n_a - 1` (`acting_torques`, oldest first, length
    /// `n_s + n_a`, i.e. the commands `u_c(k - n_s - n_a), ..., u_c(k - 1)`) to `x(k + n_a)`,
    /// the state at the step when the command issued now acts.
    pub fn predict(
        &self,
        model: &DiscreteModel,
        x_delayed: &Vector4<f64>,
        acting_torques: &[Vector2<f64>],
    ) -> Result<Vector4<f64>> {
        self.check_history(acting_torques.len())?;
        Ok(propagate(model, x_delayed, acting_torques.iter()))
    }

    /// [`DelaySteps::predict`] with the acting torques held in a [`DelayLine`] of length
    /// `n_s + n_a` (oldest first, as [`DelayLine::iter`] yields them).
    pub fn predict_line(
        &self,
        model: &DiscreteModel,
        x_delayed: &Vector4<f64>,
        acting_torques: &DelayLine<Vector2<f64>>,
    ) -> Result<Vector4<f64>> {
        self.check_history(acting_torques.len())?;
        Ok(propagate(model, x_delayed, acting_torques.iter()))
    }
}

impl DelaySteps {
    /// The predictor's torque history must hold exactly `n_s + n_a` torques.
    fn check_history(&self, len: usize) -> Result<()> {
        if len != self.n_s + self.n_a {
            return Err(ModelError::invalid(
                "acting_torques.len()",
                len,
                format!("n_s + n_a = {}", self.n_s + self.n_a),
            ));
        }
        Ok(())
    }
}

/// `x` stepped through the torques in the order given (oldest first).
pub fn propagate<'a>(
    model: &DiscreteModel,
    x: &Vector4<f64>,
    torques: impl Iterator<Item = &'a Vector2<f64>>,
) -> Vector4<f64> {
    torques.fold(*x, |x, u| model.step(&x, u))
}
