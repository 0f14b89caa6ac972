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
//!   hip/ankle peak ratio of each run ([`crate::response`]).
//!
//! # Conditions and the reading of the delay
//!
//! The paper has one delay, the 0.1 s "processing delay" of the CNS, as a pure delay on the
//! command path before the activation (its Fig. 1). Its own model is therefore the
//! [`DelayReading::Loop`] reading with the whole delay on the motor side: sensory 0, motor
//! 0.1 s (the `mihelj2003` scenario). The [`DelayReading::EachWay`] reading is this
//! project's `--delay 0.1`: 0.1 s sensory plus 0.1 s motor, a 0.2 s loop. The LQG's design
//! model has the Padé block of the whole loop delay ([`crate::lqg`]), so the poles depend on
//! the loop delay only: the loop split evenly (50 ms sensory + 50 ms motor, the framework's
//! [`DelayReading::split`]) has the same poles as the paper's 0 + 100 ms and is a separate
//! condition only of the lead claim, whose lag follows the motor part. Each claim runs on the
//! paper's `mihelj2003` body and on the realistic `winter` body; everything else is the
//! `mihelj2003` scenario's.

use nalgebra::Complex;
use rayon::prelude::*;
use serde_json::json;

use posture_model::{Body, StateBlock};
use posture_mpc::lqg::{LqgDesign, TaggedPole};

use super::{
    Check, Claim, ConditionResult, Context, DelayReading, Estimate, Figure, Outcome, Panel,
    Pending, RefLine, RunId, Runs, Series, SeriesStyle, Study,
};
use crate::closed_loop::{run, Recorder, StepRecord};
use crate::error::{Result, SimError};
use crate::perturbation::{Perturbation, PerturbationChannel, PerturbationKind};
use crate::scenario::{ControllerKind, Delays, Scenario};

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
/// the LQG, LQR and NQR settle (2% band, [`crate::response`]) within 3 s of it, at 1 and at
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
        let mut s = crate::lqg::mihelj2003();
        s.body = Body::preset(self.body)?;
        s.delays = self.delays();
        s.controller.pade_order = self.pade_order;
        s.controller.activation_tau_s = PAPER_ACTIVATION_TAU_S;
        Ok(s)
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

// ---------------------------------------------------------------------------------------
// Poles

fn c(re: f64, im: f64) -> Complex<f64> {
    Complex::new(re, im)
}

fn fmt_pole(z: Complex<f64>) -> String {
    if z.im.abs() < 5e-3 {
        format!("{:.2}", z.re)
    } else {
        format!("{:.2}{:+.2}i", z.re, z.im)
    }
}

/// `|a - b| / |b|`.
fn rel(a: Complex<f64>, b: Complex<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

/// The poles the paper's stated parameters give: the Padé roots over the delay (each twice,
/// one Padé block per joint, so listed once) and the activation pole, 1/s.
fn paper_poles() -> Vec<(StateBlock, Complex<f64>)> {
    let mut v: Vec<(StateBlock, Complex<f64>)> = PADE4_ROOTS
        .iter()
        .map(|&(re, im)| (StateBlock::Delay, c(re, im) / PAPER_DELAY_S))
        .collect();
    v.push((
        StateBlock::Activation,
        c(-1.0 / PAPER_ACTIVATION_TAU_S, 0.0),
    ));
    v
}

/// Eigenvalues of the assembled design matrix `A`, 1/s, each tagged with the block of the
/// nearest block pole (the design's `open_loop_poles`).
fn assembled_poles(d: &LqgDesign) -> Vec<(StateBlock, Complex<f64>)> {
    let b = d.time_unit_s;
    d.plant
        .a
        .complex_eigenvalues()
        .iter()
        .map(|&z| {
            let block = d
                .open_loop_poles
                .iter()
                .min_by(|x, y| (x.1 - z).norm().total_cmp(&(y.1 - z).norm()))
                .map(|x| x.0)
                .unwrap_or(StateBlock::Pendulum);
            (block, z / b)
        })
        .collect()
}

fn block_name(b: StateBlock) -> &'static str {
    match b {
        StateBlock::Pendulum => "pendulum",
        StateBlock::Activation => "activation",
        StateBlock::Delay => "Padé delay",
    }
}

fn open_loop_poles(ctx: &Context<'_>) -> Result<(Claim, Vec<Figure>)> {
    let t = &ctx.settings.thresholds;
    let conds = [Cond::paper("mihelj2003"), Cond::paper("winter")];
    let paper = paper_poles();
    let mut conditions = Vec::new();
    let mut panels = Vec::new();
    let mut worst_all = 0.0_f64;
    let mut unstable_by_body = Vec::new();
    for cond in &conds {
        let d = crate::lqg::design(&cond.scenario()?)?;
        let ours = assembled_poles(&d);
        let mut checks = Vec::new();
        let mut worst = 0.0_f64;
        for &(block, p) in &paper {
            let nearest = ours
                .iter()
                .filter(|(b, _)| *b == block)
                .map(|&(_, z)| z)
                .min_by(|x, y| rel(*x, p).total_cmp(&rel(*y, p)));
            let label = format!(
                "{} pole {} 1/s (from the paper's {}): relative distance of ours",
                block_name(block),
                fmt_pole(p),
                if block == StateBlock::Delay {
                    "0.1 s delay, 4th-order Padé"
                } else {
                    "0.1 s activation time constant"
                }
            );
            checks.push(match nearest {
                Some(z) => {
                    let r = rel(z, p);
                    worst = worst.max(r);
                    let mut k = Check::below(label, Some(Estimate::exact(r)), t.pole_rel_tol)
                        .with_paper(0.0)
                        .with_note(format!("ours {}", fmt_pole(z)));
                    k.rule = format!("< {:e}", t.pole_rel_tol);
                    k
                }
                None => Check::not_testable(label, "no pole of this block in the design"),
            });
        }
        let mut pend: Vec<Complex<f64>> = ours
            .iter()
            .filter(|(b, _)| *b == StateBlock::Pendulum)
            .map(|&(_, z)| z)
            .collect();
        pend.sort_by(|x, y| y.re.total_cmp(&x.re).then(y.im.total_cmp(&x.im)));
        let list = pend
            .iter()
            .map(|z| fmt_pole(*z))
            .collect::<Vec<_>>()
            .join(", ");
        checks.push(Check::not_testable(
            "pendulum poles, 1/s",
            format!(
                "the paper plots them (Fig. 3) but prints no values, and the model report it \
                 cites for them [10] is not available; ours: {list}"
            ),
        ));
        let unstable = pend.iter().filter(|z| z.re > 0.0).count();
        checks.push(count_check(
            "pendulum poles in the right half plane (the text: two)",
            unstable,
            2,
        ));
        let max_re = ours
            .iter()
            .filter(|(b, _)| *b != StateBlock::Pendulum)
            .map(|(_, z)| z.re)
            .fold(f64::NEG_INFINITY, f64::max);
        checks.push(Check::below(
            "largest real part of the Padé and activation poles, 1/s (the text: all stable)",
            Some(Estimate::exact(max_re)),
            0.0,
        ));
        worst_all = worst_all.max(worst);
        unstable_by_body.push(format!(
            "{unstable} on the {} body ({})",
            cond.body,
            pend.iter()
                .filter(|z| z.re > 0.0)
                .map(|z| fmt_pole(*z))
                .collect::<Vec<_>>()
                .join(" and ")
        ));
        let why = format!(
            "Our delay and activation poles (eigenvalues of the assembled {}-state design \
             matrix) are within {worst:.1e} (relative) of the values the paper's parameters \
             give; the pendulum poles are {list} 1/s ({unstable} unstable).",
            d.plant.a.nrows()
        );
        conditions.push(ConditionResult::from_checks(
            cond.body,
            cond.reading,
            cond.label(),
            Some(Estimate::exact(worst)),
            why,
            checks,
        ));
        panels.push(pole_map_panel(
            &format!("{} body, 0.1 s delay", cond.body),
            &ours,
            &paper,
        ));
    }
    let fig = Figure {
        name: "mihelj2003_open_loop_poles".into(),
        title: "Open-loop poles of the LQG's design model (paper's Fig. 3)".into(),
        caption: "Eigenvalues of the 14-state design matrix (pendulum, two activations, two \
                  4th-order Padé blocks of the 0.1 s delay), 1/s, against the delay and \
                  activation poles the paper's stated parameters give (its Fig. 3 prints no \
                  numbers). Each Padé and activation pole is double (one block per joint)."
            .into(),
        columns: 2,
        panels,
    };
    let mut claim = Claim::from_conditions(
        "mihelj2003.open_loop_poles",
        PAPER,
        "Open-loop poles of the linearized plant for a 64 kg, 1.74 m subject with 0.1 s \
         processing delays (4th-order Padé) and a 0.1 s muscle time constant (Methods, \
         'Stance dynamics', Fig. 3): the Padé and activation poles are all stable and mostly \
         far in the left half plane, and two of the double inverted pendulum's poles lie in \
         the right half plane.",
        json!(
            "Fig. 3 (a plot, no printed values): delay poles at the 4th-order Padé roots over \
             0.1 s (-57.92 ± 17.34i, -42.08 ± 53.15i 1/s), activation poles at -10 1/s, two \
             unstable pendulum poles"
        ),
        conditions,
        format!(
            "Our design's delay and activation poles lie within {worst_all:.1e} (relative) of \
             those the paper's 0.1 s delay, 4th-order Padé and 0.1 s activation give (the \
             paper's own values are a plot); it prints no pendulum poles to compare. Unstable \
             pendulum poles (1/s): {}.",
            unstable_by_body.join("; ")
        ),
    );
    claim.figures = vec![fig.name.clone()];
    Ok((claim, vec![fig]))
}

/// A check that an integer count equals the paper's.
fn count_check(label: &str, ours: usize, paper: usize) -> Check {
    Check {
        label: label.into(),
        paper_value: Some(paper as f64),
        ours: Some(Estimate::exact(ours as f64)),
        rule: format!("= {paper}"),
        outcome: if ours == paper {
            Outcome::Pass
        } else {
            Outcome::Fail
        },
        note: String::new(),
    }
}

fn points(label: &str, z: &[Complex<f64>], color: usize) -> Series {
    Series {
        label: label.into(),
        x: z.iter().map(|p| p.re).collect(),
        y: z.iter().map(|p| p.im).collect(),
        style: SeriesStyle::Points,
        color,
        ..Series::default()
    }
}

fn pole_map_panel(
    title: &str,
    ours: &[(StateBlock, Complex<f64>)],
    paper: &[(StateBlock, Complex<f64>)],
) -> Panel {
    let of = |v: &[(StateBlock, Complex<f64>)], b: StateBlock| -> Vec<Complex<f64>> {
        v.iter().filter(|x| x.0 == b).map(|x| x.1).collect()
    };
    Panel {
        title: title.into(),
        x_label: "real part, 1/s".into(),
        y_label: "imaginary part, rad/s".into(),
        series: vec![
            points("ours: pendulum", &of(ours, StateBlock::Pendulum), 0),
            points("ours: activation", &of(ours, StateBlock::Activation), 1),
            points("ours: Padé delay", &of(ours, StateBlock::Delay), 2),
            points(
                "paper's parameters: activation",
                &of(paper, StateBlock::Activation),
                3,
            ),
            points(
                "paper's parameters: Padé delay",
                &of(paper, StateBlock::Delay),
                4,
            ),
        ],
        ..Panel::default()
    }
}

/// The relative shift of a tagged pole from the open-loop pole it was matched to.
fn rel_shift(p: &TaggedPole) -> f64 {
    p.shift() / p.open_loop.norm()
}

fn only_pendulum_poles_move(ctx: &Context<'_>) -> Result<(Claim, Vec<Figure>)> {
    let t = &ctx.settings.thresholds;
    let conds = [
        Cond::paper("mihelj2003"),
        Cond::each_way("mihelj2003"),
        Cond::paper("winter"),
        Cond::each_way("winter"),
    ];
    let mut conditions = Vec::new();
    let mut shift_panels = Vec::new();
    let mut map_panels = Vec::new();
    // Over all conditions: the largest shift of a delay pole, and per part the counts of
    // activation poles that moved (fewest, most).
    let mut delay_shift_all = 0.0_f64;
    let mut act_moved: [(usize, usize); 2] = [(usize::MAX, 0); 2];
    for cond in &conds {
        let d = crate::lqg::design(&cond.scenario()?)?;
        let b = d.time_unit_s;
        let mut checks = Vec::new();
        let mut worst = 0.0_f64;
        let mut moved: Vec<String> = Vec::new();
        let mut series = Vec::new();
        let mut ticks = Vec::new();
        for (pi, (part, poles)) in [
            ("regulator", &d.regulator_poles),
            ("observer", &d.observer_poles),
        ]
        .into_iter()
        .enumerate()
        {
            let mut tagged: Vec<&TaggedPole> = poles
                .iter()
                .filter(|p| p.block != StateBlock::Pendulum)
                .collect();
            // Activation first, then the delay poles by decreasing real part.
            tagged.sort_by(|x, y| {
                (x.block == StateBlock::Delay)
                    .cmp(&(y.block == StateBlock::Delay))
                    .then(y.open_loop.re.total_cmp(&x.open_loop.re))
                    .then(y.open_loop.im.total_cmp(&x.open_loop.im))
            });
            let mut ys = Vec::new();
            let mut n_act_moved = 0;
            for (i, p) in tagged.iter().enumerate() {
                let r = rel_shift(p);
                worst = worst.max(r);
                let from = p.open_loop / b;
                let to = p.value / b;
                let label = format!(
                    "{part}: {} pole {} 1/s, relative shift",
                    block_name(p.block),
                    fmt_pole(from)
                );
                let mut check = Check::below(label, Some(Estimate::exact(r)), t.pole_move_tol)
                    .with_note(format!("now {}", fmt_pole(to)));
                check.rule = format!("< {:e}", t.pole_move_tol);
                if check.outcome != Outcome::Pass && p.block == StateBlock::Activation {
                    n_act_moved += 1;
                }
                if check.outcome != Outcome::Pass {
                    moved.push(format!(
                        "the {part} moves the {} pole {} to {}",
                        block_name(p.block),
                        fmt_pole(from),
                        fmt_pole(to)
                    ));
                }
                checks.push(check);
                ys.push(r.max(LOG_FLOOR));
                if pi == 0 {
                    ticks.push((
                        i as f64,
                        format!(
                            "{} {}",
                            if p.block == StateBlock::Delay {
                                "P"
                            } else {
                                "A"
                            },
                            fmt_pole(from)
                        ),
                    ));
                }
            }
            act_moved[pi] = (
                act_moved[pi].0.min(n_act_moved),
                act_moved[pi].1.max(n_act_moved),
            );
            series.push(Series {
                label: part.into(),
                x: (0..ys.len()).map(|i| i as f64).collect(),
                y: ys,
                style: SeriesStyle::Points,
                color: pi,
                ..Series::default()
            });
        }
        let max_delay_shift = d
            .regulator_poles
            .iter()
            .chain(&d.observer_poles)
            .filter(|p| p.block == StateBlock::Delay)
            .map(rel_shift)
            .fold(0.0, f64::max);
        delay_shift_all = delay_shift_all.max(max_delay_shift);
        let why = format!(
            "The Padé delay poles {} (largest relative shift {max_delay_shift:.1e}){}",
            if max_delay_shift < t.pole_move_tol {
                "stay"
            } else {
                "move"
            },
            if moved.is_empty() {
                ".".to_string()
            } else {
                format!("; but {}.", moved.join("; "))
            }
        );
        conditions.push(ConditionResult::from_checks(
            cond.body,
            cond.reading,
            cond.label(),
            Some(Estimate::exact(worst)),
            why,
            checks,
        ));
        shift_panels.push(Panel {
            title: cond.short(),
            x_label: "open-loop pole (A activation, P Padé), 1/s".into(),
            y_label: "relative shift".into(),
            y_log: true,
            series,
            hlines: vec![RefLine {
                y: t.pole_move_tol,
                label: "pole_move_tol".into(),
            }],
            x_ticks: ticks,
            ..Panel::default()
        });
        let per_s =
            |v: &[TaggedPole]| -> Vec<Complex<f64>> { v.iter().map(|p| p.value / b).collect() };
        let ol: Vec<Complex<f64>> = d.open_loop_poles.iter().map(|x| x.1 / b).collect();
        map_panels.push(Panel {
            title: cond.short(),
            x_label: "real part, 1/s".into(),
            y_label: "imaginary part, rad/s".into(),
            series: vec![
                points("open loop", &ol, 0),
                points("regulator A - BK", &per_s(&d.regulator_poles), 1),
                points("observer A - LC", &per_s(&d.observer_poles), 2),
            ],
            ..Panel::default()
        });
    }
    let shifts = Figure {
        name: "mihelj2003_pole_shifts".into(),
        title: "How far the regulator and the observer move each non-pendulum pole".into(),
        caption: format!(
            "Relative shift |closed - open| / |open| of each activation (A) and Padé (P) pole \
             under the LQG's regulator and observer (one-to-one nearest matching), log scale; \
             shifts below {LOG_FLOOR:.0e} drawn at {LOG_FLOOR:.0e}. The line is \
             pole_move_tol: below it a pole 'does not move'. Each pole is double (one per \
             joint)."
        ),
        columns: 2,
        panels: shift_panels,
    };
    let map = Figure {
        name: "mihelj2003_closed_loop_poles".into(),
        title: "Open-loop, regulator and observer poles (paper's Figs 5-6)".into(),
        caption: "Poles of the design model, of A - BK and of A - LC, 1/s, per condition.".into(),
        columns: 2,
        panels: map_panels,
    };
    let mut claim = Claim::from_conditions(
        "mihelj2003.only_pendulum_poles_move",
        PAPER,
        "'The designed control system shifts only the poles of the double inverted pendulum \
         structure, while the poles pertaining to the activation dynamics and signal \
         processing remain unchanged' (Methods, 'Control algorithm', comparing Figs 3 and 6, \
         for both the regulator and the Kalman estimator).",
        json!("no delay or activation pole moves under the regulator or the estimator"),
        conditions,
        pole_move_finding(delay_shift_all, act_moved, t.pole_move_tol),
    );
    claim.figures = vec![shifts.name.clone(), map.name.clone()];
    Ok((claim, vec![shifts, map]))
}

/// The claim-level finding of `only_pendulum_poles_move`, from the largest delay-pole shift
/// and the (fewest, most) activation poles moved by the regulator and by the observer.
fn pole_move_finding(delay_shift: f64, act_moved: [(usize, usize); 2], tol: f64) -> String {
    let count = |(lo, hi): (usize, usize)| {
        if lo == hi {
            format!("{lo} of its 2")
        } else {
            format!("{lo} to {hi} of its 2")
        }
    };
    let delay_stays = delay_shift < tol;
    let act_stays = act_moved[0].1 == 0 && act_moved[1].1 == 0;
    let delay = if delay_stays {
        format!(
            "the Padé delay poles stay under every condition (largest relative shift \
             {delay_shift:.1e}: the all-pass block cancels from both spectral factorizations)"
        )
    } else {
        format!("the Padé delay poles move (largest relative shift {delay_shift:.1e})")
    };
    let verdict = match (delay_stays, act_stays) {
        (true, true) => "the paper's statement holds",
        (true, false) => "the paper's statement holds for the delay poles, not the activation's",
        (false, true) => "the paper's statement holds for the activation poles, not the delay's",
        (false, false) => "neither kind stays",
    };
    format!(
        "In our design {delay}; the regulator moves {} activation poles (the COP cost is of \
         rank one) and the observer, which measures the ankle torque, {}: {verdict}.",
        count(act_moved[0]),
        count(act_moved[1])
    )
}

// ---------------------------------------------------------------------------------------
// Command leads torque

/// Keeps the ankle command and the ankle torque acting on the body.
#[derive(Default)]
struct AnkleRecorder {
    command: Vec<f64>,
    torque: Vec<f64>,
}

impl Recorder for AnkleRecorder {
    fn record(&mut self, s: &StepRecord) -> std::result::Result<(), String> {
        self.command.push(s.command[0]);
        self.torque.push(s.torque[0]);
        Ok(())
    }
}

/// One seed of the lead claim.
struct LeadRun {
    fell_at_s: Option<f64>,
    /// Peak lag (s) and correlation; absent when the run fell (the lag of a fall is not that
    /// of standing) or was not usable (`skipped`).
    peak: Option<(f64, f64)>,
    /// `r(l)` for `l = 0 ..= max_lag` (the positive lags: the torque following).
    curve: Vec<f64>,
    /// Why a run that did not fall has no lag (stopped early, or a series without variation).
    skipped: Option<String>,
}

fn lead_runs(ctx: &Context<'_>, cond: &Cond) -> Result<Vec<LeadRun>> {
    let mut base = cond.scenario()?;
    base.timing.duration_s = ctx.duration_s;
    let dt = base.timing.dt_s;
    let max_lag = (MAX_LEAD_LAG_S / dt).round() as usize;
    let threads = ctx.settings.threads;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SimError::invalid("threads", threads, e.to_string()))?;
    pool.install(|| {
        (0..ctx.seeds as u64)
            .into_par_iter()
            .map(|i| {
                let s = Scenario {
                    seed: base.seed.wrapping_add(i),
                    ..base.clone()
                };
                let mut rec = AnkleRecorder::default();
                let summary = run(&s, &mut rec, ctx.stop)?;
                let mut out = LeadRun {
                    fell_at_s: None,
                    peak: None,
                    curve: Vec::new(),
                    skipped: None,
                };
                if summary.fell {
                    out.fell_at_s = summary.fell_at_s.or(Some(0.0));
                    return Ok(out);
                }
                if summary.truncated {
                    out.skipped = Some("stopped early".into());
                    return Ok(out);
                }
                let peak = posture_metrics::cross_correlation(&rec.command, &rec.torque, max_lag)
                    .and_then(|r| {
                        posture_metrics::cross_correlation_peak(
                            &rec.command,
                            &rec.torque,
                            max_lag,
                            dt,
                        )
                        .map(|p| (r, p))
                    });
                match peak {
                    Ok((r, p)) => {
                        out.peak = Some((p.lag_s, p.correlation));
                        out.curve = r[max_lag..].to_vec();
                    }
                    Err(e) => out.skipped = Some(format!("no cross-correlation: {e}")),
                }
                Ok(out)
            })
            .collect()
    })
}

fn command_leads_torque(ctx: &Context<'_>) -> Result<(Claim, Vec<Figure>)> {
    let t = &ctx.settings.thresholds;
    let conds = [
        Cond::paper("mihelj2003"),
        Cond::split("mihelj2003"),
        Cond::each_way("mihelj2003"),
        Cond::paper("winter"),
        Cond::each_way("winter"),
        Cond::each_way("winter").with_pade(6),
    ];
    let dt = crate::lqg::mihelj2003().timing.dt_s;
    let mut conditions = Vec::new();
    let mut lag_series = Vec::new();
    let mut curve_series = Vec::new();
    let (mut stood, mut fell) = (Vec::new(), Vec::new());
    let mut ticks = Vec::new();
    for (ci, cond) in conds.iter().enumerate() {
        let runs = lead_runs(ctx, cond)?;
        let n = runs.len();
        let lags: Vec<f64> = runs.iter().filter_map(|r| r.peak.map(|p| p.0)).collect();
        let corr: Vec<f64> = runs.iter().filter_map(|r| r.peak.map(|p| p.1)).collect();
        let falls: Vec<f64> = runs.iter().filter_map(|r| r.fell_at_s).collect();
        let est = Estimate::of(&lags);
        let label = "lag of the command-to-ankle-torque cross-correlation peak, s";
        let mut notes = Vec::new();
        if !falls.is_empty() {
            notes.push(format!(
                "{} of {n} seeds fell (first at {:.2} s), their lag not counted",
                falls.len(),
                falls.iter().copied().fold(f64::INFINITY, f64::min)
            ));
        }
        let skipped: Vec<&str> = runs.iter().filter_map(|r| r.skipped.as_deref()).collect();
        if let Some(first) = skipped.first() {
            notes.push(format!(
                "{} of {n} seeds without a lag ({first})",
                skipped.len()
            ));
        }
        let fall_note = notes.join("; ");
        let check = match est {
            Some(e) => Check::above(label, Some(e), t.lead_min_s)
                .with_paper(0.1)
                .with_note(fall_note.clone()),
            None if falls.len() == n => Check::not_testable(
                label,
                format!(
                    "every seed fell ({fall_note}): this LQG does not stand under this \
                     condition, so there is no standing torque to correlate"
                ),
            ),
            None => Check::not_testable(label, format!("no seed gives a lag: {fall_note}")),
        };
        let why = match est {
            Some(e) => format!(
                "The command leads the ankle torque by {:.3} s (95% interval {:.3} to {:.3}, \
                 {} seeds, r = {:.3} at the peak): the {:.2} s motor delay plus the \
                 activation's lag.{}",
                e.mean,
                e.ci95_low,
                e.ci95_high,
                e.n,
                corr.iter().sum::<f64>() / corr.len().max(1) as f64,
                cond.scenario()?.delays.motor_s,
                if fall_note.is_empty() {
                    String::new()
                } else {
                    format!(" {fall_note}.")
                }
            ),
            None if falls.len() < n => format!("No seed gives a lag: {fall_note}."),
            None => format!(
                "All {n} seeds fall (first at {:.2} s): this LQG, with its Padé model of order \
                 {} of the {:.1} s loop delay, does not keep this body upright on the \
                 nonlinear plant.",
                falls.iter().copied().fold(f64::INFINITY, f64::min),
                cond.pade_order,
                cond.scenario()?.delays.sensory_s + cond.scenario()?.delays.motor_s
            ),
        };
        match est {
            Some(e) => stood.push(format!("{} ({:.3} s)", cond.short(), e.mean)),
            None => fell.push(cond.short()),
        }
        conditions.push(ConditionResult::from_checks(
            cond.body,
            cond.reading,
            cond.label(),
            est,
            why,
            vec![check],
        ));
        lag_series.push(Series {
            label: cond.short(),
            x: vec![ci as f64; lags.len()],
            y: lags.clone(),
            style: SeriesStyle::Points,
            color: ci,
            ..Series::default()
        });
        ticks.push((ci as f64, cond.short()));
        if let Some(r) = runs.iter().find(|r| !r.curve.is_empty()) {
            curve_series.push(Series {
                label: cond.short(),
                x: (0..r.curve.len()).map(|l| l as f64 * dt).collect(),
                y: r.curve.clone(),
                color: ci,
                ..Series::default()
            });
        }
    }
    let lag_panel = Panel {
        title: "peak lag per seed".into(),
        x_label: "condition".into(),
        y_label: "command-to-torque lag, s".into(),
        series: lag_series,
        hlines: vec![RefLine {
            y: t.lead_min_s,
            label: "lead_min_s (paper: at least 0.1 s)".into(),
        }],
        x_ticks: ticks,
        note: "conditions without points: every seed fell".into(),
        ..Panel::default()
    };
    let curve_panel = Panel {
        title: "cross-correlation, first standing seed".into(),
        x_label: "lag (torque after command), s".into(),
        y_label: "r".into(),
        series: curve_series,
        hlines: Vec::new(),
        note: "no condition stood".into(),
        ..Panel::default()
    };
    let fig = Figure {
        name: "mihelj2003_command_lead".into(),
        title: "The LQG's ankle command leads the ankle torque".into(),
        caption: format!(
            "Left: lag of the peak of the normalized cross-correlation of the ankle command \
             with the ankle torque acting on the body, per seed ({} seeds of {} s, nonlinear \
             plant, the mihelj2003 scenario's noise); the line is lead_min_s. Right: the \
             cross-correlation over positive lags for the first standing seed.",
            ctx.seeds, ctx.duration_s
        ),
        columns: 2,
        panels: vec![lag_panel, curve_panel],
    };
    let mut claim = Claim::from_conditions(
        "mihelj2003.command_leads_torque_100ms",
        PAPER,
        "'The artificial control system response precedes the subject generated torque by at \
         least 100 ms', with a correlation of 0.98 at the peak; the lead is about the muscle \
         activation dynamics (Results, 'Intact subject perturbed standing', Figs 9-10). \
         Ours: the LQG's ankle command against the ankle torque that acts on the simulated \
         body (after the processing delay and the activation).",
        json!(0.1),
        conditions,
        format!(
            "Mean peak lag where the LQG stands: {}; the pure processing delay alone is 0.1 s \
             and the activation adds its lag.{}",
            if stood.is_empty() {
                "none stands".to_string()
            } else {
                stood.join(", ")
            },
            if fell.is_empty() {
                String::new()
            } else {
                format!(
                    " Every seed falls under {} (not testable; see the condition).",
                    fell.join(" and ")
                )
            }
        ),
    );
    claim.figures = vec![fig.name.clone()];
    Ok((claim, vec![fig]))
}

// ---------------------------------------------------------------------------------------
// Strategy

/// One condition of the strategy claim: a body and a controller, with its runs by magnitude.
struct StrategyCond {
    body: &'static str,
    controller: ControllerKind,
    runs: Vec<(f64, RunId)>,
}

impl StrategyCond {
    fn name(&self) -> String {
        crate::sweep::controller_name(self.controller)
    }

    fn label(&self) -> String {
        let role = if self.controller == ControllerKind::Lqg {
            "the paper's LQG, with the 0.1 s activation"
        } else {
            "for comparison, no activation"
        };
        format!(
            "{} body, {} ({role}), 100 ms processing delay, noise-free {} s ankle pulses",
            self.body,
            self.name().to_uppercase(),
            STRATEGY_PULSE_S
        )
    }
}

struct Strategy {
    conds: Vec<StrategyCond>,
}

fn plan_strategy(ctx: &Context<'_>, study: &mut Study) -> Result<Strategy> {
    let mut conds = Vec::new();
    for (body, controller) in [
        ("mihelj2003", ControllerKind::Lqg),
        ("winter", ControllerKind::Lqg),
        ("mihelj2003", ControllerKind::Lqr),
        ("mihelj2003", ControllerKind::Nqr),
    ] {
        let mut base = Cond::paper(body).scenario()?;
        base.controller.kind = controller;
        base.noise.sigma = 0.0;
        base.noise.sensor_sigma = 0.0;
        base.timing.duration_s = ctx.duration_s.min(STRATEGY_RUN_S);
        let mut runs = Vec::new();
        for &m in &STRATEGY_MAGNITUDES_NM {
            let mut s = base.clone();
            s.perturbation = vec![Perturbation {
                kind: PerturbationKind::Pulse,
                channel: PerturbationChannel::Ankle,
                magnitude: m,
                start_s: STRATEGY_PULSE_START_S,
                duration_s: STRATEGY_PULSE_S,
                frequency_hz: None,
            }];
            s.validate()?;
            runs.push((m, study.run(s, false)));
        }
        conds.push(StrategyCond {
            body,
            controller,
            runs,
        });
    }
    Ok(Strategy { conds })
}

impl Strategy {
    fn evaluate(self, ctx: &Context<'_>, runs: &Runs) -> Result<(Claim, Vec<Figure>)> {
        let t = &ctx.settings.thresholds;
        let mut conditions = Vec::new();
        let mut panels: Vec<Panel> = Vec::new();
        let (mut summaries, mut switches) = (Vec::new(), Vec::new());
        for (ci, cond) in self.conds.iter().enumerate() {
            // Magnitudes in increasing order up to (excluding) the first fall.
            let mut standing: Vec<(f64, f64)> = Vec::new();
            let mut fell_at: Option<(f64, f64)> = None;
            for &(m, id) in &cond.runs {
                let r = runs.get(id);
                if r.summary.fell {
                    fell_at = Some((m, r.summary.fell_at_s.unwrap_or(f64::NAN)));
                    break;
                }
                let ratio = r
                    .summary
                    .response
                    .as_ref()
                    .and_then(|v| v.first())
                    .map(|p| p.hip_ankle_ratio)
                    .unwrap_or(f64::NAN);
                standing.push((m, ratio));
            }
            let fall_text = match fell_at {
                Some((m, at)) => format!(
                    "falls at {m} N m (at {at:.2} s{})",
                    if at - STRATEGY_PULSE_START_S < FIRST_STEP_S {
                        ", on the pulse's first step"
                    } else {
                        ""
                    }
                ),
                None => format!(
                    "stands at every magnitude up to {} N m",
                    STRATEGY_MAGNITUDES_NM[STRATEGY_MAGNITUDES_NM.len() - 1]
                ),
            };
            let (checks, ours, why) = if standing.len() < 2 {
                (
                    vec![Check::not_testable(
                        "hip/ankle ratio growth",
                        format!("fewer than two magnitudes stand ({fall_text})"),
                    )],
                    None,
                    format!("Fewer than two magnitudes stand: {fall_text}."),
                )
            } else {
                let (m0, r0) = standing[0];
                let (m1, r1) = standing[standing.len() - 1];
                let growth = r1 / r0;
                let g = Estimate::exact(growth);
                let mut growth_check = Check::above(
                    format!("hip/ankle ratio at {m1} N m / at {m0} N m"),
                    Some(g),
                    t.strategy_growth,
                );
                if !growth.is_finite() {
                    growth_check = Check::not_testable(
                        "hip/ankle ratio growth",
                        "a response without an ankle peak",
                    );
                }
                let checks = vec![
                    growth_check,
                    Check::below(
                        format!("hip/ankle ratio at the smallest pulse, {m0} N m (ankle strategy)"),
                        Some(Estimate::exact(r0)),
                        STRATEGY_BOUNDARY,
                    ),
                    Check::above(
                        format!(
                            "hip/ankle ratio at the largest standing pulse, {m1} N m (hip strategy)"
                        ),
                        Some(Estimate::exact(r1)),
                        STRATEGY_BOUNDARY,
                    ),
                ];
                let kind = |r: f64| {
                    if r < STRATEGY_BOUNDARY {
                        "ankle"
                    } else {
                        "hip"
                    }
                };
                let same = standing.iter().all(|&(_, r)| kind(r) == kind(r0));
                let switched = kind(r0) == "ankle" && kind(r1) == "hip";
                summaries.push(format!(
                    "{} on the {} body {r0:.2} at {m0} N m to {r1:.2} at {m1} N m",
                    cond.name().to_uppercase(),
                    cond.body
                ));
                if switched {
                    switches.push(cond.name().to_uppercase());
                }
                let why = format!(
                    "Hip/ankle ratio {r0:.3} at {m0} N m ({}-dominated) and {r1:.3} at {m1} N m \
                     ({}-dominated), a factor {growth:.3}; it {fall_text}. {}",
                    kind(r0),
                    kind(r1),
                    if same {
                        format!("No switch: a {} strategy at every size.", kind(r0))
                    } else if switched {
                        "The strategy switches from ankle to hip with size.".to_string()
                    } else {
                        "The dominant joint changes with size, but not from ankle to hip."
                            .to_string()
                    }
                );
                (checks, Some(g), why)
            };
            conditions.push(ConditionResult::from_checks(
                cond.body,
                DelayReading::Loop,
                cond.label(),
                ours,
                why,
                checks,
            ));
            let series = Series {
                label: format!("{}, {}", cond.name().to_uppercase(), cond.body),
                x: standing.iter().map(|x| x.0).collect(),
                y: standing.iter().map(|x| x.1).collect(),
                color: ci,
                ..Series::default()
            };
            let title = format!("{} body", cond.body);
            match panels.iter_mut().find(|p| p.title == title) {
                Some(p) => p.series.push(series),
                None => panels.push(Panel {
                    title,
                    x_label: "ankle pulse magnitude, N m".into(),
                    y_label: "hip / ankle peak ratio".into(),
                    x_log: true,
                    series: vec![series],
                    hlines: vec![RefLine {
                        y: STRATEGY_BOUNDARY,
                        label: "ankle below, hip above".into(),
                    }],
                    note: "every magnitude fell".into(),
                    ..Panel::default()
                }),
            }
        }
        let fig = Figure {
            name: "mihelj2003_strategy".into(),
            title: "Hip/ankle peak ratio against the size of an ankle-torque pulse".into(),
            caption: format!(
                "Noise-free {STRATEGY_PULSE_S} s ankle-torque pulses at {STRATEGY_PULSE_START_S} \
                 s, nonlinear plant, 0.1 s processing delay; |peak hip| / |peak ankle| of each \
                 run, up to the largest magnitude that stands. A strategy switch would cross \
                 the line at 1 from below."
            ),
            columns: 2,
            panels,
        };
        let mut claim = Claim::from_conditions(
            "mihelj2003.ankle_then_hip_strategy",
            PAPER,
            "'The resulting controller behaves functionally like the CNS, choosing the ankle \
             strategy for smaller disturbances and switching to the hip strategy for larger \
             disturbances' (Discussion); 'the control system implements the ankle strategy \
             when the body sway is small, and generates the combined ankle hip and hip \
             strategy when rejection of large perturbations is required' (Conclusions).",
            json!("ankle strategy for small perturbations, hip strategy for large ones"),
            conditions,
            format!(
                "{} Hip/ankle ratio from the smallest pulse to the largest that stands: {}. \
                 The LQG and the LQR are linear feedback laws: a larger pulse gives a \
                 proportionally larger response, and only the plant's nonlinearity (small \
                 below the magnitudes that fall) can change the ratio.",
                if switches.is_empty() {
                    "No controller switches from an ankle to a hip strategy.".to_string()
                } else {
                    format!("{} switch from ankle to hip.", switches.join(", "))
                },
                if summaries.is_empty() {
                    "none computed".to_string()
                } else {
                    summaries.join("; ")
                }
            ),
        );
        claim.figures = vec![fig.name.clone()];
        Ok((claim, vec![fig]))
    }
}

#[cfg(test)]
mod tests {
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
        let a = crate::lqg::design(&Cond::paper("mihelj2003").scenario().unwrap()).unwrap();
        let b = crate::lqg::design(&Cond::split("mihelj2003").scenario().unwrap()).unwrap();
        assert_eq!(a.gain, b.gain);
        assert_eq!(Cond::split("winter").delays().sensory_s, 0.05);
    }
}
