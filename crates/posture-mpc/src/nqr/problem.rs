//! Weights of the NQR problem, the horizon, and the COP power `φ(c) = c^p` with the derivatives
//! and the cancellation-free differences that the Newton iteration needs.

use nalgebra::Vector4;
use serde::{Deserialize, Serialize};

use crate::error::{MpcError, Result};

/// Default look-ahead, seconds (the first paper's 4 s; ARCHITECTURE.md section 3).
pub const DEFAULT_HORIZON_S: f64 = 4.0;

/// Relative tolerance when checking that a horizon is a whole number of steps (absorbs the
/// round-off of decimal inputs such as `4.0 / 0.1`): the delays' tolerance, since both go
/// through the one seconds-to-steps rule [`posture_model::whole_steps`].
pub const HORIZON_STEP_TOLERANCE: f64 = posture_model::delay::DELAY_STEP_TOLERANCE;

/// Longest look-ahead accepted by [`horizon_steps`], s (the paper's is 4 s; the COP cost
/// beyond a minute ahead no longer changes the first command).
pub const MAX_HORIZON_S: f64 = 60.0;

/// Most decisions `N` accepted by [`horizon_steps`]: the solver's memory and each Newton
/// iteration are `O(N)`, so this bounds both (about 10 MB; a few ms per iteration).
pub const MAX_HORIZON_STEPS: usize = 10_000;

/// Largest power `p` of the COP cost accepted by [`NqrWeights::validate`]: `c^p` of a COP
/// within the foot (`|c| < 0.2` in units of `L`) underflows to 0 beyond it.
pub const MAX_COP_POWER: u32 = 32;

pub(crate) fn invalid(name: &str, value: impl std::fmt::Display, valid: &str) -> MpcError {
    MpcError::invalid(name, value, valid)
}

/// Number of decisions `N = horizon / dt` (both in seconds, or both dimensionless), by
/// [`posture_model::whole_steps`].
///
/// The horizon must be a whole, positive number of steps; otherwise the error names
/// `horizon` and the nearest valid horizons.
pub fn horizon_steps(horizon_s: f64, dt_s: f64) -> Result<usize> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(invalid("dt", dt_s, "a finite number > 0"));
    }
    if !(horizon_s.is_finite() && horizon_s > 0.0) {
        return Err(invalid("horizon", horizon_s, "a finite number > 0"));
    }
    if horizon_s > MAX_HORIZON_S {
        return Err(invalid(
            "horizon",
            posture_model::Num(horizon_s),
            &format!("a look-ahead of at most {MAX_HORIZON_S} s"),
        ));
    }
    match posture_model::whole_steps(horizon_s, dt_s) {
        Ok(r) if r > MAX_HORIZON_STEPS => Err(invalid(
            "horizon",
            posture_model::Num(horizon_s),
            &format!(
                "at most {MAX_HORIZON_STEPS} steps of dt = {} (a shorter look-ahead or a longer dt)",
                posture_model::Num(dt_s)
            ),
        )),
        Ok(r) if r >= 1 => Ok(r),
        _ => {
            let n = horizon_s / dt_s;
            let below = (n.floor().max(1.0)) * dt_s;
            let above = (n.ceil().max(1.0)) * dt_s;
            Err(invalid(
                "horizon",
                horizon_s,
                &format!("a positive whole multiple of dt = {dt_s}: nearest {below} or {above}"),
            ))
        }
    }
}

/// Weights of the stage cost `q c^p + r1 u1² + r2 u2²` (dimensionless COP `c` in units of `L`,
/// torques in units of `M g L`; no `1/2` factor and no `dt` factor: ARCHITECTURE.md section 3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NqrWeights {
    /// Weight of the COP power, `>= 0`. Default 10 (first paper).
    pub q: f64,
    /// Weight of the squared ankle torque, `> 0`. Default 1.
    pub r1: f64,
    /// Weight of the squared hip torque, `> 0`. Default 1.
    pub r2: f64,
    /// Even exponent of the COP, `>= 2`. Default 4 (the quartic).
    pub p: u32,
}

impl Default for NqrWeights {
    fn default() -> Self {
        Self {
            q: 10.0,
            r1: 1.0,
            r2: 1.0,
            p: 4,
        }
    }
}

impl NqrWeights {
    /// Check `q >= 0`, `r1, r2 > 0` (all finite) and `p` even `>= 2`; the error names the field.
    pub fn validate(&self) -> Result<()> {
        crate::lqr::check_weights(self.q, self.r1, self.r2)?;
        if self.p < 2 || !self.p.is_multiple_of(2) || self.p > MAX_COP_POWER {
            return Err(invalid(
                "p",
                self.p,
                &format!("an even integer in [2, {MAX_COP_POWER}]"),
            ));
        }
        Ok(())
    }
}

/// Check that a state is finite; the error names `name`.
pub(crate) fn check_state(name: &str, x: &Vector4<f64>) -> Result<()> {
    if x.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(invalid(
            name,
            format!("[{}, {}, {}, {}]", x[0], x[1], x[2], x[3]),
            "four finite numbers",
        ))
    }
}

/// `x^n` by repeated squaring (deterministic on every platform, unlike `powi`).
#[inline]
pub(crate) fn ipow(x: f64, mut n: u32) -> f64 {
    let mut base = x;
    let mut acc = 1.0;
    while n > 0 {
        if n & 1 == 1 {
            acc *= base;
        }
        base *= base;
        n >>= 1;
    }
    acc
}

/// The weighted COP power `q φ(c) = q c^p` with its first two derivatives.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CopPower {
    pub q: f64,
    pub p: u32,
}

impl CopPower {
    /// `q c^p`.
    #[inline(always)]
    pub fn value(&self, c: f64) -> f64 {
        self.q
            * match self.p {
                2 => c * c,
                4 => {
                    let c2 = c * c;
                    c2 * c2
                }
                p => ipow(c, p),
            }
    }

    /// `(q p c^{p-1}, q p (p-1) c^{p-2})`: gradient and curvature of `q c^p`.
    #[inline(always)]
    pub fn derivs(&self, c: f64) -> (f64, f64) {
        match self.p {
            2 => (2.0 * self.q * c, 2.0 * self.q),
            4 => {
                let c2 = c * c;
                (4.0 * self.q * c2 * c, 12.0 * self.q * c2)
            }
            p => {
                let pm2 = ipow(c, p - 2);
                let pf = p as f64;
                (self.q * pf * pm2 * c, self.q * pf * (pf - 1.0) * pm2)
            }
        }
    }

    /// `q ((c + δ)^p - c^p)` without the cancellation of subtracting two large powers:
    /// `(a^p - c^p) = δ Σ_{k<p} a^k c^{p-1-k}` with `a = c + δ`.
    #[inline(always)]
    pub fn diff(&self, c: f64, delta: f64) -> f64 {
        let a = c + delta;
        self.q
            * delta
            * match self.p {
                2 => a + c,
                4 => (a + c) * (a * a + c * c),
                p => {
                    // Horner-like evaluation of Σ a^k c^{p-1-k}.
                    let mut s = 0.0;
                    let mut ak = 1.0;
                    let mut k = 0;
                    while k < p {
                        s = s * c + ak;
                        ak *= a;
                        k += 1;
                    }
                    // s = Σ_k a^k c^{p-1-k} computed as a polynomial in c with
                    // coefficients a^0 .. a^{p-1} (highest power of c first).
                    s
                }
            }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn power_diff_matches_direct_difference() {
        for p in [2, 4, 6, 8] {
            let f = CopPower { q: 3.0, p };
            for &(c, d) in &[(0.3, 0.1), (-0.2, 0.05), (0.5, -0.7), (1e-3, 2e-3)] {
                let direct = f.value(c + d) - f.value(c);
                assert!((f.diff(c, d) - direct).abs() <= 1e-14 * (1.0 + direct.abs()));
            }
        }
    }

    #[test]
    fn power_derivatives_match_finite_differences() {
        for p in [2, 4, 6] {
            let f = CopPower { q: 2.0, p };
            let c = 0.37;
            let h = 1e-6;
            let (g, w) = f.derivs(c);
            let gfd = (f.value(c + h) - f.value(c - h)) / (2.0 * h);
            let wfd = (f.derivs(c + h).0 - f.derivs(c - h).0) / (2.0 * h);
            assert!((g - gfd).abs() < 1e-8 && (w - wfd).abs() < 1e-7);
        }
    }

    #[test]
    fn horizon_steps_rounds_and_rejects() {
        assert_eq!(horizon_steps(4.0, 0.1).unwrap(), 40);
        assert_eq!(horizon_steps(4.0, 0.01).unwrap(), 400);
        assert!(horizon_steps(4.05, 0.1).is_err());
        assert!(horizon_steps(0.0, 0.1).is_err());
    }
}
