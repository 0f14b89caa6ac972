//! The extended plant of the second paper (Mihelj, Munih & Ponikvar 2003, eq. 1):
//! per joint, command `u_c` → Padé delay (order `n`, delay `T` = motor delay) → first-order
//! activation → joint torque into the linearized double inverted pendulum.
//!
//! # State ordering
//!
//! ```text
//! x = [ θ1, θ2, θ̇1, θ̇2,              (pendulum, 4)        indices 0..4
//!       a_ankle, a_hip,               (activation, 2)      indices 4..6
//!       z_ankle[0..n], z_hip[0..n] ]  (delay, 2n)          indices 6..6+2n
//! ```
//!
//! `a` is the activated joint torque (what acts on the body), `z_j` the Padé states of joint
//! `j`. With `n = 4` the state has 14 entries, as in the paper ("14 parameters determine the
//! system state"). A zero motor delay drops the delay block (6 states).
//!
//! # Equations
//!
//! With the pendulum `ẋ_p = A_p x_p + B_p τ`, the Padé block `(A_d, B_d, C_d, D_d)` of
//! [`crate::pade`] (the same for both joints) and the activation time constant `τ_a`:
//!
//! ```text
//! ẋ_p = A_p x_p + B_p a
//! ȧ_j = (C_d z_j + D_d u_j - a_j) / τ_a
//! ż_j = A_d z_j + B_d u_j
//! ```
//!
//! # Outputs
//!
//! - COP: the linearized COP depends on the state and the *acting* torque,
//!   `COP - COP* = C_p x_p + D_p a`, and `a` is a state now, so on the extended state
//!   `COP - COP* = C x + D u` with `C = [C_p, D_p, 0]` and `D = 0` (exactly: the command
//!   reaches the activation through `D_d`, but the activation has no feed-through).
//! - Measurement (eqs. 7-8 of the paper): `y = [θ1, θ2, θ̇1, θ̇2, a_ankle]`, the angles, the
//!   angular rates and the ankle torque, `y = C_y x` with `D_y = 0`.
//!
//! # Units
//!
//! Built from a [`LinearModel`] in either unit system; the activation time constant and the
//! delay are given in seconds and converted to the model's time unit. `time_unit_s` is the
//! length of the model's time unit in seconds (1 in SI, `β = sqrt(L/g)` when dimensionless),
//! so eigenvalues of `A` (or of any closed loop built on it) divided by `time_unit_s` are
//! poles in 1/s. Controllers design on the dimensionless plant (ARCHITECTURE.md section 3):
//! angles rad, rates per `τ`, torques (commands, activations, the measured ankle torque) in
//! `M g L`, COP in `L`.

use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::activation::{Activation, DEFAULT_ACTIVATION_TAU_S};
use crate::body::Body;
use crate::error::{ModelError, Result};
use crate::linear::{LinearModel, UnitSystem, Units};
use crate::pade::{sorted_eigenvalues, Pade};

/// Default Padé order of the motor (processing) delay (the paper's fourth order).
pub const DEFAULT_PADE_ORDER: usize = 4;

/// Default motor (processing) delay, s (the paper's 0.1 s).
pub const DEFAULT_MOTOR_DELAY_S: f64 = 0.1;

/// Number of pendulum states.
pub const PENDULUM_STATES: usize = 4;
/// Number of activation states.
pub const ACTIVATION_STATES: usize = 2;
/// Number of measured outputs `[θ1, θ2, θ̇1, θ̇2, ankle torque]`.
pub const MEASUREMENTS: usize = 5;

/// Which block of the extended plant a state (or a pole) belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StateBlock {
    /// Double inverted pendulum (angles and rates).
    Pendulum,
    /// First-order muscle activation.
    Activation,
    /// Padé approximation of the motor delay.
    Delay,
}

impl StateBlock {
    /// `"pendulum"`, `"activation"` or `"delay"`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Pendulum => "pendulum",
            Self::Activation => "activation",
            Self::Delay => "delay",
        }
    }
}

/// Settings of the extended plant (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExtendedSettings {
    /// Padé order `n` of the motor delay (1..=10; default 4).
    pub pade_order: usize,
    /// Motor (processing) delay `T`, s (default 0.1; 0 drops the delay block).
    pub motor_delay_s: f64,
    /// Activation time constant `τ_a`, s (default 0.1).
    pub activation_tau_s: f64,
}

impl Default for ExtendedSettings {
    fn default() -> Self {
        Self {
            pade_order: DEFAULT_PADE_ORDER,
            motor_delay_s: DEFAULT_MOTOR_DELAY_S,
            activation_tau_s: DEFAULT_ACTIVATION_TAU_S,
        }
    }
}

impl ExtendedSettings {
    /// Checks every field.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming `pade_order`, `motor_delay` or
    /// `activation_tau`.
    pub fn validate(&self) -> Result<()> {
        crate::pade::pade_coefficients(self.pade_order)?;
        if !(self.motor_delay_s.is_finite() && self.motor_delay_s >= 0.0) {
            return Err(ModelError::invalid(
                "motor_delay",
                self.motor_delay_s,
                "a finite number of seconds >= 0",
            ));
        }
        if !(self.activation_tau_s.is_finite() && self.activation_tau_s > 0.0) {
            return Err(ModelError::invalid(
                "activation_tau",
                self.activation_tau_s,
                "a finite number of seconds > 0",
            ));
        }
        Ok(())
    }
}

/// The extended plant: pendulum + activation + Padé delay (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ExtendedPlant {
    /// State matrix (nx × nx), in 1 / time unit.
    pub a: DMatrix<f64>,
    /// Input matrix (nx × 2) for the commands `u_c = [u_ankle, u_hip]`.
    pub b: DMatrix<f64>,
    /// COP row (1 × nx): `COP - COP* = c_cop x + d_cop u`.
    pub c_cop: DMatrix<f64>,
    /// COP feed-through (1 × 2); zero (see the module docs).
    pub d_cop: DMatrix<f64>,
    /// Measurement matrix (5 × nx): `y = [θ1, θ2, θ̇1, θ̇2, a_ankle] = c_meas x + d_meas u`.
    pub c_meas: DMatrix<f64>,
    /// Measurement feed-through (5 × 2); zero.
    pub d_meas: DMatrix<f64>,
    /// Block of each state, in state order.
    pub blocks: Vec<StateBlock>,
    /// The pendulum model the plant was built from.
    pub pendulum: LinearModel,
    /// The Padé block (per joint), `None` for a zero delay.
    pub pade: Option<Pade>,
    /// The activation block.
    pub activation: Activation,
    /// Settings in SI.
    pub settings: ExtendedSettings,
    /// Length of the model's time unit, s (1 in SI, `β` when dimensionless).
    pub time_unit_s: f64,
}

impl ExtendedPlant {
    /// The extended plant on `pendulum` (either unit system). `time_unit_s` is the length of
    /// the pendulum model's time unit in seconds (1 for SI, `units.beta` for dimensionless);
    /// the settings' delay and time constant are converted with it.
    ///
    /// # Errors
    /// Invalid settings (naming the parameter), or a `time_unit_s` that is not finite and
    /// positive, or not 1 for an SI model.
    pub fn new(
        pendulum: &LinearModel,
        settings: &ExtendedSettings,
        time_unit_s: f64,
    ) -> Result<Self> {
        settings.validate()?;
        if !(time_unit_s.is_finite() && time_unit_s > 0.0)
            || (pendulum.units == UnitSystem::Si && time_unit_s != 1.0)
        {
            return Err(ModelError::invalid(
                "time_unit_s",
                time_unit_s,
                "1 for an SI model, beta = sqrt(L/g) > 0 for a dimensionless one",
            ));
        }
        let activation = Activation::new(settings.activation_tau_s / time_unit_s)?;
        let pade = if settings.motor_delay_s > 0.0 {
            Some(Pade::new(
                settings.pade_order,
                settings.motor_delay_s / time_unit_s,
            )?)
        } else {
            None
        };
        let nd = pade.as_ref().map_or(0, |p| p.order);
        let nx = PENDULUM_STATES + ACTIVATION_STATES + 2 * nd;
        let ia = PENDULUM_STATES;
        let iz = ia + ACTIVATION_STATES;
        let inv_tau = 1.0 / activation.tau;

        let mut a = DMatrix::zeros(nx, nx);
        let mut b = DMatrix::zeros(nx, 2);
        for i in 0..4 {
            for j in 0..4 {
                a[(i, j)] = pendulum.a[(i, j)];
            }
            for j in 0..2 {
                a[(i, ia + j)] = pendulum.b[(i, j)];
            }
        }
        for j in 0..2 {
            a[(ia + j, ia + j)] = -inv_tau;
            match &pade {
                Some(p) => {
                    let off = iz + j * nd;
                    for k in 0..nd {
                        a[(ia + j, off + k)] = p.c[(0, k)] * inv_tau;
                        b[(off + k, j)] = p.b[(k, 0)];
                        for l in 0..nd {
                            a[(off + k, off + l)] = p.a[(k, l)];
                        }
                    }
                    b[(ia + j, j)] = p.d * inv_tau;
                }
                None => b[(ia + j, j)] = inv_tau,
            }
        }
        let mut c_cop = DMatrix::zeros(1, nx);
        for j in 0..4 {
            c_cop[(0, j)] = pendulum.c[j];
        }
        for j in 0..2 {
            c_cop[(0, ia + j)] = pendulum.d[j];
        }
        let mut c_meas = DMatrix::zeros(MEASUREMENTS, nx);
        for i in 0..4 {
            c_meas[(i, i)] = 1.0;
        }
        c_meas[(4, ia)] = 1.0;
        let mut blocks = vec![StateBlock::Pendulum; PENDULUM_STATES];
        blocks.extend([StateBlock::Activation; ACTIVATION_STATES]);
        blocks.extend(std::iter::repeat_n(StateBlock::Delay, 2 * nd));
        Ok(Self {
            a,
            b,
            c_cop,
            d_cop: DMatrix::zeros(1, 2),
            c_meas,
            d_meas: DMatrix::zeros(MEASUREMENTS, 2),
            blocks,
            pendulum: *pendulum,
            pade,
            activation,
            settings: *settings,
            time_unit_s,
        })
    }

    /// The extended plant of `body` in SI (time unit 1 s).
    ///
    /// # Errors
    /// As [`LinearModel::linearize`] and [`ExtendedPlant::new`].
    pub fn si(body: &Body, settings: &ExtendedSettings) -> Result<Self> {
        Self::new(&LinearModel::linearize(body)?, settings, 1.0)
    }

    /// The extended plant of `body` in the first paper's dimensionless units (time unit
    /// `β`, torques in `M g L`, COP in `L`): the form the LQG designs on. Also returns the
    /// units.
    ///
    /// # Errors
    /// As [`LinearModel::linearize`] and [`ExtendedPlant::new`].
    pub fn dimensionless(body: &Body, settings: &ExtendedSettings) -> Result<(Self, Units)> {
        let units = Units::of(body);
        let model = LinearModel::linearize(body)?.nondimensional(&units)?;
        Ok((Self::new(&model, settings, units.beta)?, units))
    }

    /// Number of states `6 + 2n` (6 without delay).
    pub fn nx(&self) -> usize {
        self.a.nrows()
    }

    /// Units of the matrices.
    pub fn units(&self) -> UnitSystem {
        self.pendulum.units
    }

    /// Padé order in use (0 without a delay block).
    pub fn pade_order(&self) -> usize {
        self.pade.as_ref().map_or(0, |p| p.order)
    }

    /// Open-loop poles: eigenvalues of `A` (model time unit), sorted by decreasing real
    /// part, then imaginary part.
    pub fn poles(&self) -> Vec<Complex<f64>> {
        sorted_eigenvalues(&self.a)
    }

    /// The open-loop poles block by block, computed from each block alone (`A` is block
    /// triangular, so its spectrum is their union): the pendulum's four, the activation's
    /// `-1/τ_a` twice, each Padé pole twice (one per joint). Model time unit.
    pub fn block_poles(&self) -> Vec<(StateBlock, Complex<f64>)> {
        let mut out: Vec<(StateBlock, Complex<f64>)> = self
            .pendulum
            .poles()
            .into_iter()
            .map(|p| (StateBlock::Pendulum, p))
            .collect();
        let pa = Complex::new(self.activation.pole(), 0.0);
        out.push((StateBlock::Activation, pa));
        out.push((StateBlock::Activation, pa));
        if let Some(p) = &self.pade {
            for _joint in 0..2 {
                out.extend(p.poles().into_iter().map(|z| (StateBlock::Delay, z)));
            }
        }
        out
    }

    /// Linearized COP deviation `c_cop x + d_cop u` (add `pendulum.cop_equilibrium`).
    pub fn cop_deviation(&self, x: &DVector<f64>, u: &DVector<f64>) -> f64 {
        (&self.c_cop * x + &self.d_cop * u)[0]
    }

    /// Measured outputs `c_meas x + d_meas u`.
    pub fn measure(&self, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        &self.c_meas * x + &self.d_meas * u
    }

    /// Exact zero-order-hold discretization with interval `dt` (model time unit):
    /// `exp([[A, B], [0, 0]] dt) = [[Ā, B̄], [0, I]]`. Returns `(Ā, B̄)`.
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] naming `dt` when it is not finite and positive.
    pub fn discretize(&self, dt: f64) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
        zoh(&self.a, &self.b, dt)
    }
}

/// Exact ZOH of `(A, B)` over `dt`: the blocks `Ā`, `B̄` of `exp([[A, B], [0, 0]] dt)`.
///
/// # Errors
/// [`ModelError::InvalidParameter`] naming `dt` when it is not finite and positive.
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, dt: f64) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ModelError::invalid("dt", dt, "a finite number > 0"));
    }
    let (n, m) = (a.nrows(), b.ncols());
    let mut blk = DMatrix::zeros(n + m, n + m);
    blk.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    blk.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    let e = blk.exp();
    Ok((
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    ))
}
