//! Claims of `mihelj2003` (Mihelj, Munih & Ponikvar 2003): the LQG with the COP cost, muscle
//! activation, a Padé model of the processing delay and a Kalman observer.
//!
//! # The claims
//!
//! - `mihelj2003.open_loop_poles` (Methods, "Stance dynamics", Fig. 3): the open-loop poles of
//!   the linearized plant. The text prints no pole values (Fig. 3 is a plot); what it gives
//!   fixes the delay and activation poles: a 4th-order Padé model of a 0.1 s delay has its
//!   poles at the roots of `Q_4(sT)` ([`PADE4_ROOTS`] / 0.1 s), and a first-order activation of
//!   time constant 0.1 s has its pole at -10 1/s. Ours are the eigenvalues of the assembled
//!   extended plant matrix of the LQG design, each checked within `pole_rel_tol` of those
//!   values; the pendulum's numbers are not testable, but the text's "two of the double
//!   inverted pendulum poles are located in the right half plane" and "the poles pertaining
//!   to the Padé functions and muscle activation dynamics are all stable" are.
//! - `mihelj2003.only_pendulum_poles_move` (Methods, "Control algorithm", Figs 3, 5 and 6):
//!   "the designed control system shifts only the poles of the double inverted pendulum
//!   structure, while the poles pertaining to the activation dynamics and signal processing
//!   remain unchanged". Each non-pendulum pole of the regulator `A - BK` and of the observer
//!   `A - L C`, matched one-to-one to an open-loop pole (posture-mpc's greedy matching), must
//!   move by less than `pole_move_tol` relative to it.
//! - `mihelj2003.command_leads_torque_100ms` (Results, "Intact subject perturbed standing"):
//!   "the artificial control system response precedes the subject generated torque by at
//!   least 100 ms". Ours: the lag of the peak of the cross-correlation of the LQG's ankle
//!   command with the ankle torque acting on the body, one value per seed, above
//!   `lead_min_s`.
//! - `mihelj2003.ankle_then_hip_strategy` (Discussion; Conclusions): the controller chooses
//!   "the ankle strategy for smaller disturbances" and switches "to the hip strategy for
//!   larger disturbances". Ours: noise-free ankle-torque pulses of growing size, the
//!   hip/ankle peak ratio of each run ([`posture_sim::response`]).
//!
//! # Conditions and the reading of the delay
//!
//! The paper has one delay, the 0.1 s "processing delay" of the CNS, as a pure delay on the
//! command path before the activation (its Fig. 1). Its own model is therefore the
//! [`DelayReading::Loop`] reading with the whole delay on the motor side: sensory 0, motor
//! 0.1 s (the `mihelj2003` scenario). The [`DelayReading::EachWay`] reading is this
//! project's `--delay 0.1`: 0.1 s sensory plus 0.1 s motor, a 0.2 s loop. The LQG's design
//! model has the Padé block of the whole loop delay ([`posture_sim::lqg`]), so the poles depend on
//! the loop delay only: the loop split evenly (50 ms sensory + 50 ms motor, the framework's
//! [`DelayReading::split`]) has the same poles as the paper's 0 + 100 ms and is a separate
//! condition only of the lead claim, whose lag follows the motor part. Each claim runs on the
//! paper's `mihelj2003` body and on the realistic `winter` body; everything else is the
//! `mihelj2003` scenario's.

mod lead;
mod poles;
mod strategy;

use lead::command_leads_torque;
use poles::{only_pendulum_poles_move, open_loop_poles};
use strategy::plan_strategy;

use posture_model::Body;

use super::verdict::Check;
use super::{ConditionResult, Context, DelayReading, Estimate, Pending, Runs, Study};
use crate::error::Result;
use posture_sim::scenario::{Delays, Scenario};

const PAPER: &str = "mihelj2003";

/// The paper's processing delay, s ("processing delays equal to 0.1 s").
pub const PAPER_DELAY_S: f64 = 0.1;

/// The paper's muscle activation time constant, s ("a muscle dynamics time constant of
/// 0.1 s").
pub const PAPER_ACTIVATION_TAU_S: f64 = 0.1;

/// The paper's Padé order ("approximated with the fourth order Pade functions").
pub const PAPER_PADE_ORDER: usize = 4;

/// The roots of the 4th-order Padé denominator `Q_4(p) = 1 + p/2 + 3p²/28 + p³/84 + p⁴/1680`
/// (`p = sT`; monic: `p⁴ + 20p³ + 180p² + 840p + 1680`), to six decimals, as `(re, im)`: the
/// delay poles of the paper's Fig. 3 are these divided by its 0.1 s delay. Computed
/// independently of `posture-model`'s realization (a Durand-Kerner iteration on the monic
/// polynomial), so that the check tests the assembled design matrix.
pub const PADE4_ROOTS: [(f64, f64); 4] = [
    (-4.207_579, 5.314_836),
    (-4.207_579, -5.314_836),
    (-5.792_421, 1.734_468),
    (-5.792_421, -1.734_468),
];

/// Largest lag searched for the cross-correlation peak, s: well beyond the longest command
/// path of the conditions (0.1 s delay plus a 0.1 s activation, whose lag is below its time
/// constant), so the peak is never clipped.
pub const MAX_LEAD_LAG_S: f64 = 1.0;

/// Ankle-torque pulse magnitudes of the strategy sweep, N m: from 1 N m (linear regime) up to
/// the 40 N m at which the README's sweep saw every controller fall on the paper's body.
pub const STRATEGY_MAGNITUDES_NM: [f64; 10] =
    [1.0, 2.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0];

/// Start of the strategy pulse, s (after one second of standing still: the response window's
/// baseline is upright rest in a noise-free run).
pub const STRATEGY_PULSE_START_S: f64 = 1.0;

/// Duration of the strategy pulse, s (the README's ankle-pulse sweeps).
pub const STRATEGY_PULSE_S: f64 = 0.2;

/// Length of a strategy run, s (or the study's run length when shorter): the peaks of the
/// response to a 0.2 s pulse come within 1.2 s of its start and the noise-free responses of
/// the LQG, LQR and NQR settle (2% band, [`posture_sim::response`]) within 3 s of it, at 1 and at
/// 30 N m on both bodies.
pub const STRATEGY_RUN_S: f64 = 10.0;

/// A fall this soon after the pulse's start, s, is "on the pulse's first step" (one 0.01 s
/// step, with room for round-off).
const FIRST_STEP_S: f64 = 0.015;

/// A hip/ankle ratio of 1 separates an ankle strategy (below) from a hip strategy (above).
pub const STRATEGY_BOUNDARY: f64 = 1.0;

/// Relative shifts below this are drawn at this value on the figures' log axes (the
/// round-off of the designs is about 1e-14).
const LOG_FLOOR: f64 = 1e-16;

/// One condition: body and the reading of the paper's delay (and a Padé order).
#[derive(Debug, Clone)]
struct Cond {
    body: &'static str,
    reading: DelayReading,
    /// How the delays are placed.
    placement: Placement,
    pade_order: usize,
}

/// Where the paper's 0.1 s goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Placement {
    /// The paper's model: all of it on the command path (sensory 0, motor 0.1 s).
    Command,
    /// The whole loop split evenly: 0.05 s sensory, 0.05 s motor ([`DelayReading::split`]).
    Split,
    /// 0.1 s each way: a 0.2 s loop.
    EachWay,
}

impl Cond {
    /// The paper's model: 0.1 s on the command path ([`DelayReading::Loop`]).
    const fn paper(body: &'static str) -> Self {
        Self {
            body,
            reading: DelayReading::Loop,
            placement: Placement::Command,
            pade_order: PAPER_PADE_ORDER,
        }
    }

    /// The 0.1 s loop split evenly between sensing and acting ([`DelayReading::Loop`]).
    const fn split(body: &'static str) -> Self {
        Self {
            placement: Placement::Split,
            ..Self::paper(body)
        }
    }

    /// 0.1 s each way ([`DelayReading::EachWay`]).
    const fn each_way(body: &'static str) -> Self {
        Self {
            reading: DelayReading::EachWay,
            placement: Placement::EachWay,
            ..Self::paper(body)
        }
    }

    fn with_pade(mut self, order: usize) -> Self {
        self.pade_order = order;
        self
    }

    fn delays(&self) -> Delays {
        let (sensory_s, motor_s) = match self.placement {
            Placement::Command => (0.0, PAPER_DELAY_S),
            Placement::Split => DelayReading::Loop.split(PAPER_DELAY_S),
            Placement::EachWay => DelayReading::EachWay.split(PAPER_DELAY_S),
        };
        Delays { sensory_s, motor_s }
    }

    /// The `mihelj2003` scenario with this body, delays and Padé order.
    fn scenario(&self) -> Result<Scenario> {
        let mut s = posture_sim::lqg::mihelj2003();
        s.body = Body::preset(self.body)?;
        s.delays = self.delays();
        s.controller.pade_order = self.pade_order;
        s.controller.activation_tau_s = PAPER_ACTIVATION_TAU_S;
        Ok(s)
    }

    /// The result of this condition from its checks: its body, delay reading and label, with
    /// our headline number `ours` and the explanation `why`.
    fn result(
        &self,
        ours: Option<Estimate>,
        why: impl AsRef<str>,
        checks: Vec<Check>,
    ) -> ConditionResult {
        ConditionResult::from_checks(self.body, self.reading, self.label(), ours, why, checks)
    }

    fn label(&self) -> String {
        let body = if self.body == "mihelj2003" {
            "mihelj2003 body (the paper's subject)"
        } else {
            "winter body (realistic)"
        };
        let delay = match self.placement {
            Placement::Command => "100 ms processing delay on the command path (the paper's model)",
            Placement::Split => "100 ms loop split 50 ms sensory + 50 ms motor",
            Placement::EachWay => {
                "100 ms sensory + 100 ms motor (200 ms loop, the each-way reading)"
            }
        };
        let pade = if self.pade_order == PAPER_PADE_ORDER {
            String::new()
        } else {
            format!(", Padé order {} instead of the paper's 4", self.pade_order)
        };
        format!("{body}, {delay}{pade}")
    }

    fn short(&self) -> String {
        let d = match self.placement {
            Placement::Command => "0+0.1 s",
            Placement::Split => "0.05+0.05 s",
            Placement::EachWay => "0.1+0.1 s",
        };
        let pade = if self.pade_order == PAPER_PADE_ORDER {
            String::new()
        } else {
            format!(", Padé {}", self.pade_order)
        };
        format!("{}, {d}{pade}", self.body)
    }
}

/// Plan this module's claims: the strategy sweep's runs go into `study`; the poles are
/// computed, and the runs of the lead claim (which need the time courses) are run, when the
/// claims are evaluated.
pub fn plan<'a>(ctx: &Context<'_>, study: &mut Study) -> Result<Vec<Pending<'a>>> {
    let strategy = plan_strategy(ctx, study)?;
    Ok(vec![
        Box::new(|ctx: &Context<'_>, _: &Runs| open_loop_poles(ctx)),
        Box::new(|ctx: &Context<'_>, _: &Runs| only_pendulum_poles_move(ctx)),
        Box::new(|ctx: &Context<'_>, _: &Runs| command_leads_torque(ctx)),
        Box::new(move |ctx: &Context<'_>, runs: &Runs| strategy.evaluate(ctx, runs)),
    ])
}

#[cfg(test)]
mod tests {
    use super::poles::c;
    use super::*;

    /// The tabulated roots are those of `Q_4` to their six decimals: `|Q_4(p)|` at a root,
    /// relative to the size of its terms, is below the rounding's effect (`~1e-6`).
    #[test]
    fn pade4_roots_are_roots() {
        let q = posture_model::pade_coefficients(4).unwrap();
        for &(re, im) in &PADE4_ROOTS {
            let p = c(re, im);
            let (mut v, mut scale) = (c(0.0, 0.0), 0.0);
            for (k, ck) in q.iter().enumerate() {
                let term = p.powu(k as u32) * *ck;
                v += term;
                scale += term.norm();
            }
            assert!(v.norm() / scale < 1e-6, "{p}: {}", v.norm() / scale);
        }
    }

    /// The even split of the loop has the paper's design (the LQG models the loop delay).
    #[test]
    fn split_and_command_path_share_the_design() {
        let a = posture_sim::lqg::design(&Cond::paper("mihelj2003").scenario().unwrap()).unwrap();
        let b = posture_sim::lqg::design(&Cond::split("mihelj2003").scenario().unwrap()).unwrap();
        assert_eq!(a.gain, b.gain);
        assert_eq!(Cond::split("winter").delays().sensory_s, 0.05);
    }
}
