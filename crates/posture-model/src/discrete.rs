//! Exact zero-order-hold (ZOH) discretization.
//!
//! With the input held constant over each interval of length `δ`,
//! `x(k+1) = Ā x(k) + B̄ u(k)` with `Ā = e^{A δ}` and `B̄ = ∫_0^δ e^{A s} ds B`
//! (`= A⁻¹ (Ā - I) B` when `A` is invertible; the first paper prints this with a spurious
//! inverse). Both come at once from the matrix exponential of the block matrix
//!
//! ```text
//! exp([[A, B], [0, 0]] δ) = [[Ā, B̄], [0, I]]
//! ```
//!
//! computed by nalgebra's scaling-and-squaring Padé `exp` (Higham 2005, backward error of the
//! order of the unit roundoff for the 6x6 block). The COP map is unchanged by discretization:
//! `COP(k) - COP* = C x(k) + D u(k)` at the sampling instants.

use nalgebra::{Matrix4, Matrix4x2, RowVector2, RowVector4, SMatrix, Vector2, Vector4};
use serde::{Deserialize, Serialize};

use crate::error::{ModelError, Result};
use crate::linear::{LinearModel, UnitSystem};

/// A discrete-time linear model `x(k+1) = a x(k) + b u(k)`, `COP(k) - COP* = c x(k) + d u(k)`,
/// where `u(k)` is the torque acting on the body during step `k` (held over the interval).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DiscreteModel {
    /// Sampling interval, in the time unit of `units` (s, or `τ` when dimensionless).
    pub dt: f64,
    /// `Ā = e^{A dt}`.
    pub a: Matrix4<f64>,
    /// `B̄ = ∫_0^dt e^{A s} ds B`.
    pub b: Matrix4x2<f64>,
    /// COP row for the state.
    pub c: RowVector4<f64>,
    /// COP row for the input.
    pub d: RowVector2<f64>,
    /// Equilibrium COP.
    pub cop_equilibrium: f64,
    /// Units of the matrices.
    pub units: UnitSystem,
}

/// Shortest sampling interval accepted, s ([`check_dt_s`]): 10 µs, far below any
/// physiological time scale; shorter ones only multiply the work (and underflow the tests of
/// whole steps).
pub const MIN_DT_S: f64 = 1e-5;

/// Longest sampling interval accepted, s ([`check_dt_s`]): the body's fastest unstable pole
/// (about 16 1/s for the printed `li2012` body) grows `e^16` over one second; much longer
/// intervals overflow the matrix exponential.
pub const MAX_DT_S: f64 = 1.0;

/// Most e-folds the body's fastest unstable mode may grow over one sampling interval when
/// the band-limited torque noise is estimated, `λ_max dt` (the largest real part of the
/// open-loop poles, 1/s, times `dt`, s): 4. The Kalman predictor of that noise
/// (`posture_mpc::kalman_colored`) iterates the filter Riccati recursion `Φ P Φᵀ + Q` with
/// `‖Φ‖ ≈ e^{λ_max dt}`; the rounding of each step is amplified by `e^{2 λ_max dt}` and, with
/// the exact (noise-free) measurements of the default, the change per step stagnates above
/// the recursion's stagnation tolerance (1e-8 of its norm) once that amplification passes a
/// few thousand (`e^8 ≈ 3000`). Measured on the winter body (`λ_max = 7.40 1/s`): `dt =
/// 0.55 s` (4.07 e-folds) converged, `dt = 0.6 s` (4.44) and longer failed later as
/// "colored-noise filter Riccati recursion did not converge". No controller acts
/// meaningfully on a body that grows e^4 = 55-fold between two samples.
pub const MAX_GROWTH_PER_STEP: f64 = 4.0;

/// The longest sampling interval for `body`, s: [`MAX_GROWTH_PER_STEP`] over its fastest
/// unstable open-loop pole (at most [`MAX_DT_S`]; [`MAX_DT_S`] for a body without one).
///
/// # Errors
/// As [`LinearModel::linearize`] (a body that is not valid).
pub fn max_dt_for_body(body: &crate::Body) -> Result<f64> {
    let growth = LinearModel::linearize(body)?
        .poles()
        .iter()
        .map(|p| p.re)
        .fold(0.0, f64::max);
    Ok(if growth > 0.0 {
        (MAX_GROWTH_PER_STEP / growth).min(MAX_DT_S)
    } else {
        MAX_DT_S
    })
}

/// A sampling interval in seconds must lie in `[MIN_DT_S, MAX_DT_S]`; the error names `name`.
pub fn check_dt_s(name: &str, dt_s: f64) -> Result<()> {
    if dt_s.is_finite() && (MIN_DT_S..=MAX_DT_S).contains(&dt_s) {
        Ok(())
    } else {
        Err(ModelError::invalid(
            name,
            crate::Num(dt_s),
            format!(
                "a number of seconds in [{}, {}]",
                crate::Num(MIN_DT_S),
                MAX_DT_S
            ),
        ))
    }
}

impl LinearModel {
    /// Exact ZOH discretization with sampling interval `dt` (in the model's time unit). A
    /// discretization that overflows (an interval far too long for the model's unstable
    /// poles) is an error naming `dt`.
    pub fn discretize(&self, dt: f64) -> Result<DiscreteModel> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(ModelError::invalid("dt", dt, "a finite number > 0"));
        }
        if !(self.a.iter().chain(self.b.iter())).all(|v| v.is_finite()) {
            return Err(ModelError::invalid(
                "model",
                "non-finite matrices",
                "a finite linear model",
            ));
        }
        let mut blk = SMatrix::<f64, 6, 6>::zeros();
        blk.fixed_view_mut::<4, 4>(0, 0).copy_from(&(self.a * dt));
        blk.fixed_view_mut::<4, 2>(0, 4).copy_from(&(self.b * dt));
        let e = blk.exp();
        if !e.iter().all(|v| v.is_finite()) {
            return Err(ModelError::invalid(
                "dt",
                dt,
                "an interval over which the zero-order hold stays finite (shorter)",
            ));
        }
        Ok(DiscreteModel {
            dt,
            a: e.fixed_view::<4, 4>(0, 0).into_owned(),
            b: e.fixed_view::<4, 2>(0, 4).into_owned(),
            c: self.c,
            d: self.d,
            cop_equilibrium: self.cop_equilibrium,
            units: self.units,
        })
    }
}

impl DiscreteModel {
    /// The dimensionless ZOH model of `body` (the form every controller works with) at the SI
    /// sampling interval `dt_s` (s): linearize, convert to the first paper's units, and
    /// discretize with `dt_s / β`. Also returns the units, for converting back.
    /// A `dt_s` outside `[MIN_DT_S, MAX_DT_S]` is an error naming `dt` with the value in seconds.
    pub fn dimensionless(body: &crate::Body, dt_s: f64) -> Result<(Self, crate::Units)> {
        check_dt_s("dt", dt_s)?;
        let units = crate::Units::of(body);
        let model = LinearModel::linearize(body)?
            .nondimensional(&units)?
            .discretize(units.time_to_nd(dt_s))?;
        Ok((model, units))
    }

    /// One step `a x + b u`.
    pub fn step(&self, x: &Vector4<f64>, u: &Vector2<f64>) -> Vector4<f64> {
        self.a * x + self.b * u
    }

    /// Linearized COP deviation `c x + d u`.
    pub fn cop_deviation(&self, x: &Vector4<f64>, u: &Vector2<f64>) -> f64 {
        (self.c * x)[0] + (self.d * u)[0]
    }

    /// Spectral radius of `a` (> 1: the open loop diverges).
    pub fn spectral_radius(&self) -> f64 {
        self.a
            .complex_eigenvalues()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max)
    }
}
