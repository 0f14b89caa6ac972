//! Ankle-then-hip strategy over ankle-torque pulses of growing size.

use super::*;
use serde_json::json;

use crate::error::Result;
use crate::reproduce::verdict::switch_check;
use crate::reproduce::{
    Check, Claim, ConditionResult, Context, DelayReading, Estimate, Figure, Panel, RefLine, RunId,
    Runs, Series, Study,
};
use posture_sim::perturbation::{Perturbation, PerturbationChannel, PerturbationKind};
use posture_sim::scenario::ControllerKind;

/// One condition of the strategy claim: a body and a controller, with its runs by magnitude.
pub(super) struct StrategyCond {
    body: &'static str,
    controller: ControllerKind,
    runs: Vec<(f64, RunId)>,
}

impl StrategyCond {
    fn name(&self) -> String {
        posture_sim::sweep::controller_name(self.controller)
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

pub(super) struct Strategy {
    conds: Vec<StrategyCond>,
}

pub(super) fn plan_strategy(ctx: &Context<'_>, study: &mut Study) -> Result<Strategy> {
    let mut conds = Vec::new();
    for (body, controller) in [
        ("mihelj2003", ControllerKind::Lqg),
        ("winter", ControllerKind::Lqg),
        ("mihelj2003", ControllerKind::Lqr),
        ("mihelj2003", ControllerKind::Nqr),
    ] {
        let mut base = Cond::paper(body).scenario()?;
        base.set_controller_kind(controller);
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
    pub(super) fn evaluate(self, ctx: &Context<'_>, runs: &Runs) -> Result<(Claim, Vec<Figure>)> {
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
                    switch_check(m0, r0, m1, r1, STRATEGY_BOUNDARY),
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
