//! The command leads the ankle torque.

use super::*;
use rayon::prelude::*;
use serde_json::json;

use crate::error::Result;
use crate::reproduce::{
    Check, Claim, Context, Estimate, Figure, Panel, RefLine, Series, SeriesStyle,
};
use posture_sim::closed_loop::{run, Recorder, StepRecord};
use posture_sim::scenario::Scenario;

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
    let pool = posture_sim::thread_pool(ctx.settings.threads)?;
    ctx.count_runs(ctx.seeds);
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

pub(super) fn command_leads_torque(ctx: &Context<'_>) -> Result<(Claim, Vec<Figure>)> {
    let t = &ctx.settings.thresholds;
    let conds = [
        Cond::paper("mihelj2003"),
        Cond::split("mihelj2003"),
        Cond::each_way("mihelj2003"),
        Cond::paper("winter"),
        Cond::each_way("winter"),
        Cond::each_way("winter").with_pade(6),
    ];
    let dt = posture_sim::lqg::mihelj2003().timing.dt_s;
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
        conditions.push(cond.result(est, why, vec![check]));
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
