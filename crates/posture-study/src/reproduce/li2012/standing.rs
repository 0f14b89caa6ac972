//! Figs 4-6: standing with 100, 200 and 300 ms delays.

use serde_json::json;

use super::*;
use crate::error::Result;
use crate::reproduce::figure::{Figure, Panel, RefLine, Series, SeriesStyle};
use crate::reproduce::stats::Estimate;
use crate::reproduce::verdict::Check;
use crate::reproduce::{Claim, ConditionResult, Context, Runs};
use posture_sim::floor::predictability_floor;

pub(super) fn stands(
    ctx: &Context<'_>,
    runs: &Runs,
    plan: &[StandPlan],
) -> Result<(Claim, Vec<Figure>)> {
    let t = ctx.settings.thresholds.stand_fraction;
    let mut conditions = Vec::new();
    let mut frac_panel = Panel {
        title: "fraction of seeds that stood (95% Wilson interval)".into(),
        x_label: "delay d, ms".into(),
        y_label: "fraction stood".into(),
        hlines: vec![RefLine {
            y: t,
            label: "threshold".into(),
        }],
        ..Panel::default()
    };
    let mut floor_panel = Panel {
        title: "predictability floor (larger joint)".into(),
        x_label: "delay d, ms".into(),
        y_label: "floor, deg".into(),
        y_log: true,
        hlines: vec![RefLine {
            y: 1.0,
            label: "1 deg".into(),
        }],
        ..Panel::default()
    };
    for (ci, c) in CONDITIONS.iter().enumerate() {
        let mut checks = Vec::new();
        let (mut stood_all, mut n_all) = (0, 0);
        let mut s_frac = Series {
            label: c.label(),
            style: SeriesStyle::Line,
            color: ci,
            low: Some(Vec::new()),
            high: Some(Vec::new()),
            ..Series::default()
        };
        let mut s_floor = Series {
            label: c.label(),
            style: SeriesStyle::Line,
            color: ci,
            ..Series::default()
        };
        for p in plan.iter().filter(|p| p.cond == *c) {
            let (d, s) = (&p.delay_s, &p.scenario);
            let all = runs.all(&p.checked);
            let stood = all.iter().filter(|r| !r.summary.fell).count();
            stood_all += stood;
            n_all += all.len();
            let e = Estimate::proportion(stood, all.len());
            let floor = floor_words(s);
            if let Ok(f) = predictability_floor(s) {
                s_floor.x.push(d * 1000.0);
                s_floor.y.push(f.max_deg());
            }
            s_frac.x.push(d * 1000.0);
            s_frac.y.push(e.mean);
            if let Some(v) = s_frac.low.as_mut() {
                v.push(e.ci95_low);
            }
            if let Some(v) = s_frac.high.as_mut() {
                v.push(e.ci95_high);
            }
            let note = [falls_note(&all), floor]
                .iter()
                .filter(|s| !s.is_empty())
                .cloned()
                .collect::<Vec<_>>()
                .join("; ");
            checks.push(
                Check::above(
                    format!(
                        "fraction of seeds standing, {} ms (loop {} ms)",
                        (d * 1000.0).round(),
                        (c.reading.loop_s(*d) * 1000.0).round()
                    ),
                    Some(e),
                    t,
                )
                .with_paper(1.0)
                .with_note(note),
            );
            let free = runs.all(&p.ignored);
            let bounded = free.iter().filter(|r| !r.summary.fell).count();
            checks.push(
                Check::above(
                    format!("fraction of seeds whose angles stay bounded with the base of support ignored (the paper's linear model), {} ms", (d * 1000.0).round()),
                    Some(Estimate::proportion(bounded, free.len())),
                    t,
                )
                .with_paper(1.0)
                .with_note(falls_note(&free)),
            );
        }
        frac_panel.series.push(s_frac);
        floor_panel.series.push(s_floor);
        conditions.push(c.result(
                        Some(Estimate::proportion(stood_all, n_all)),
            "Two checks per delay: standing with the base of support checked on the paper's linear plant (a COP off the foot is a fall), and bounded angles with it ignored, as the paper's linear model ran (only a divergence past pi ends a run). Ours: the fraction standing with the base of support checked.",
            checks,
        ));
    }
    // What the numbers say, in words: where anything stood, and where only the angles did.
    let passed = |c: &ConditionResult, what: &str| -> Vec<String> {
        c.checks
            .iter()
            .filter(|k| k.outcome == crate::reproduce::Outcome::Pass && k.label.starts_with(what))
            .filter_map(|k| {
                k.label
                    .rsplit(", ")
                    .next()
                    .map(|d| format!("{} at {d}", c.label))
            })
            .collect()
    };
    let stood: Vec<String> = conditions
        .iter()
        .flat_map(|c| passed(c, "fraction of seeds standing"))
        .collect();
    let bounded: Vec<String> = conditions
        .iter()
        .flat_map(|c| passed(c, "fraction of seeds whose angles"))
        .collect();
    let finding = format!(
        "With the base of support checked, most seeds stand under {}. With it ignored, as the paper's linear model ran, the angles stay bounded under {}. Where it falls, the predictability floor (in each check's note) says why: the noise drawn within one loop delay, amplified by the unstable poles, is beyond what any controller can correct; and the paper's white state noise moves the COP off the foot before the angles grow.",
        if stood.is_empty() { "no condition at any delay".to_string() } else { stood.join(", ") },
        if bounded.is_empty() { "no condition at any delay".to_string() } else { bounded.join(", ") }
    );
    let name = "li2012_stands_with_delays".to_string();
    let mut claim = Claim::from_conditions(
        "li2012.stands_with_delays",
        "li2012",
        "Figs 4-6 (Sec. V-A): with noise 0.01 the NQR (q = 10) keeps the body standing, its COP \
         and joint angles bounded, with delays of 100, 200 and 300 ms. Ours: the fraction of all \
         seeds over the three delays that stood (COP on the foot for the whole run).",
        json!(1.0),
        conditions,
        finding,
    );
    claim.figures = vec![name.clone()];
    let fig = Figure {
        name,
        title: "Standing with 100-300 ms delays (noise 0.01, NQR)".into(),
        caption: format!(
            "Left: fraction of {} seeds that stood for {} s with the COP on the foot (Wilson 95% \
             interval). Right: the predictability floor of each condition (log scale); no causal \
             controller sways less.",
            ctx.seeds, ctx.duration_s
        ),
        columns: 2,
        panels: vec![frac_panel, floor_panel],
    };
    Ok((claim, vec![fig]))
}
