//! The pole claims: open-loop poles, and which poles the regulator and observer move.

use super::*;
use nalgebra::Complex;
use serde_json::json;

use posture_model::StateBlock;
use posture_mpc::lqg::{LqgDesign, TaggedPole};

use crate::error::Result;
use crate::reproduce::{
    Check, Claim, Context, Estimate, Figure, Outcome, Panel, RefLine, Series, SeriesStyle,
};

pub(super) fn c(re: f64, im: f64) -> Complex<f64> {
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

pub(super) fn open_loop_poles(ctx: &Context<'_>) -> Result<(Claim, Vec<Figure>)> {
    let t = &ctx.settings.thresholds;
    let conds = [Cond::paper("mihelj2003"), Cond::paper("winter")];
    let paper = paper_poles();
    let mut conditions = Vec::new();
    let mut panels = Vec::new();
    let mut worst_all = 0.0_f64;
    let mut unstable_by_body = Vec::new();
    for cond in &conds {
        let d = posture_sim::lqg::design(&cond.scenario()?)?;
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
        conditions.push(cond.result(Some(Estimate::exact(worst)), why, checks));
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

pub(super) fn only_pendulum_poles_move(ctx: &Context<'_>) -> Result<(Claim, Vec<Figure>)> {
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
        let d = posture_sim::lqg::design(&cond.scenario()?)?;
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
        conditions.push(cond.result(Some(Estimate::exact(worst)), why, checks));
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
