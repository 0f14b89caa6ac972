//! The size-dependent strategy: ankle-torque pulses of increasing size.

use serde_json::json;

use super::*;
use crate::error::Result;
use crate::reproduce::figure::{Figure, Panel, RefLine, Series, SeriesStyle};
use crate::reproduce::stats::Estimate;
use crate::reproduce::verdict::{switch_check, Check};
use crate::reproduce::{Claim, Context, RunId, RunResult, Runs};

/// One controller's sweep under one condition: the magnitudes (N m) and their runs.
pub(super) type SweepRow = (LiCondition, ControllerKind, Vec<(f64, RunId)>);
pub(super) type SweepPlan = [SweepRow];

pub(super) fn size_strategy(
    ctx: &Context<'_>,
    runs: &Runs,
    plan: &SweepPlan,
) -> Result<(Claim, Vec<Figure>)> {
    let th = &ctx.settings.thresholds;
    let mut conditions = Vec::new();
    let mut panels = Vec::new();
    for c in CONDITIONS {
        let mut checks = Vec::new();
        let mut headline = None;
        let mut panel = Panel {
            title: c.label(),
            x_label: "ankle pulse, N m (0.2 s)".into(),
            y_label: "peak |hip| / peak |ankle|".into(),
            x_log: true,
            y_log: true,
            hlines: vec![RefLine {
                y: 1.0,
                label: "ankle = hip".into(),
            }],
            ..Panel::default()
        };
        for (k, (_, kind, rows)) in plan.iter().filter(|p| p.0 == c).enumerate() {
            let kind = *kind;
            let ratios: Vec<(f64, f64)> = rows
                .iter()
                .map(|(m, id)| (*m, runs.get(*id)))
                .take_while(|(_, r)| !r.summary.fell)
                .filter_map(|(m, r)| {
                    r.summary
                        .response
                        .as_ref()
                        .and_then(|v| v.first())
                        .map(|p| (m, p.hip_ankle_ratio))
                })
                .collect();
            panel.series.push(Series {
                label: ctrl_name(kind).into(),
                x: ratios.iter().map(|r| r.0).collect(),
                y: ratios.iter().map(|r| r.1).collect(),
                style: SeriesStyle::Line,
                color: k,
                ..Series::default()
            });
            let name = ctrl_name(kind);
            let first_fall = rows
                .iter()
                .find(|(_, id)| runs.get(*id).summary.fell)
                .map(|(m, _)| *m);
            let note = first_fall.map_or("stood at every magnitude".into(), |m| {
                format!("falls from {m} N m")
            });
            if ratios.len() < 2 {
                let all: Vec<&RunResult> = rows.iter().map(|(_, id)| runs.get(*id)).collect();
                checks.push(fell_check(
                    format!("{name}: hip share grows with size"),
                    None,
                    &all,
                ));
                continue;
            }
            let (small, large) = (ratios[0], ratios[ratios.len() - 1]);
            let growth = Estimate::exact(large.1 / small.1);
            if headline.is_none() {
                headline = Some(growth);
            }
            checks.push(
                Check::above(
                    format!(
                        "{name}: growth of hip/ankle from {} to {} N m",
                        small.0, large.0
                    ),
                    Some(growth),
                    th.strategy_growth,
                )
                .with_note(note.clone()),
            );
            checks.push(
                switch_check(small.0, small.1, large.0, large.1, th.exceed_ratio).with_note(note),
            );
        }
        panels.push(panel);
        conditions.push(c.result(
                        headline,
            "Noise-free ankle-torque pulses (deterministic: one run per magnitude), base of support checked; the sweep stops at the first fall.",
            checks,
        ));
    }
    let name = "li2012_size_dependent_strategy".to_string();
    let mut claim = Claim::from_conditions(
        "li2012.size_dependent_strategy",
        "li2012",
        "Sec. V (Tables III-IV, Figs 5 and 7): small perturbations are met with an ankle strategy \
         and large ones with a hip strategy by the NQR (the LQR keeps the ankle strategy), as \
         observed experimentally. Tested here with ankle-torque pulses of increasing size. Ours: \
         the growth of the NQR's hip/ankle peak ratio from the smallest to the largest pulse it \
         stands.",
        json!("hip/ankle below 1 for small and above 1 for large perturbations (NQR)"),
        conditions,
        "",
    );
    claim.figures = vec![name.clone()];
    let fig = Figure {
        name,
        title: "Strategy against perturbation size".into(),
        caption: "Peak |hip| over peak |ankle| angle after a 0.2 s ankle-torque pulse at 1 s, noise-free, \
                  against the pulse's magnitude (until the first fall), NQR and LQR; 100 ms delay \
                  under each reading."
            .into(),
        columns: 2,
        panels,
    };
    Ok((claim, vec![fig]))
}
