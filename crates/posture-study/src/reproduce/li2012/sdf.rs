//! Fig. 8: the SDF's two regions and its change with delay.

use serde_json::json;

use super::*;
use crate::error::Result;
use crate::reproduce::figure::{Figure, Panel, Series, SeriesStyle};
use crate::reproduce::realdata;
use crate::reproduce::stats::Estimate;
use crate::reproduce::verdict::Check;
use crate::reproduce::{Claim, Context, RunId, RunResult, Runs};

/// Whether a run's SDF has two regions: a Collins-De Luca fit whose short-term slope exceeds
/// the long-term one.
fn two_regions(r: &RunResult) -> bool {
    !r.summary.fell
        && r.summary
            .metrics
            .sdf
            .as_ref()
            .is_some_and(|f| f.d_short_mm2_s > f.d_long_mm2_s && f.critical_time_s > 0.0)
}

pub(super) type GridPlan = [(LiCondition, f64, f64, Vec<RunId>)];

pub(super) fn sdf_two_regions(
    ctx: &Context<'_>,
    runs: &Runs,
    plan: &GridPlan,
) -> Result<(Claim, Vec<Figure>)> {
    let t = ctx.settings.thresholds.two_region_fraction;
    let grid = realdata::grid();
    let mut conditions = Vec::new();
    let mut figures = Vec::new();
    let mut names = Vec::new();
    for c in CONDITIONS {
        let mut checks = Vec::new();
        let mut panels: Vec<Panel> = Vec::new();
        let (mut yes_all, mut n_all) = (0, 0);
        for (_, sigma, d, ids) in plan.iter().filter(|p| p.0 == c) {
            let title = format!("noise {sigma}");
            if panels.last().is_none_or(|p| p.title != title) {
                panels.push(Panel {
                    title,
                    x_label: "lag, s".into(),
                    y_label: "SDF, mm^2".into(),
                    x_log: true,
                    y_log: true,
                    ..Panel::default()
                });
            }
            let all = runs.all(ids);
            let yes = all.iter().filter(|r| two_regions(r)).count();
            yes_all += yes;
            n_all += all.len();
            let e = Estimate::proportion(yes, all.len());
            checks.push(
                Check::above(
                    format!(
                        "fraction of seeds with a two-region SDF, noise {sigma}, {} ms",
                        (d * 1000.0).round()
                    ),
                    Some(e),
                    t,
                )
                .with_paper(1.0)
                .with_note(falls_note(&all)),
            );
            if let Some(p) = panels.last_mut() {
                let k = FIG8_DELAYS.iter().position(|x| x == d).unwrap_or(0);
                match sdf_series(&all, &grid, format!("{} ms", (d * 1000.0).round()), k) {
                    Some(series) => p.series.push(series),
                    None => {
                        let gone = format!("{} ms: every seed diverged", (d * 1000.0).round());
                        p.note = if p.note.is_empty() {
                            gone
                        } else {
                            format!("{}; {gone}", p.note)
                        };
                    }
                }
            }
        }
        let name = format!("li2012_fig8_{}", c.key());
        names.push(name.clone());
        figures.push(Figure {
            name,
            title: format!("Fig. 8 grid: SDF of the AP COP, {}", c.label()),
            caption: format!(
                "One panel per noise level (0.005, 0.01, 0.1, 0.5), one line per delay (0, 100, \
                 200, 300 ms): the mean SDF of the AP COP over the {} seeds that stood (log-log, mm^2 \
                 against s) with the range over them; a delay at which every seed diverged is named \
                 in the panel.",
                ctx.seeds
            ),
            columns: 2,
            panels,
        });
        conditions.push(c.result(
                        Some(Estimate::proportion(yes_all, n_all)),
            "As the paper ran it: linear plant, base of support ignored; a run that diverged has no SDF.",
            checks,
        ));
    }
    let mut claim = Claim::from_conditions(
        "li2012.sdf_two_regions",
        "li2012",
        "Fig. 8 (Sec. VI): \"all of the choices give the characteristic shape of the experimentally \
         observed SDF\" (a short-term region of steep diffusion and a long-term region of shallow \
         diffusion) over the 4 x 4 grid of delays 0-300 ms and noise 0.005-0.5. Ours: the fraction \
         of all runs of the grid with a two-region Collins-De Luca fit.",
        json!(1.0),
        conditions,
        "",
    );
    claim.figures = names;
    Ok((claim, figures))
}

/// The mean SDF over the runs that stood, with their range (`None` when none stood).
fn sdf_series(all: &[&RunResult], grid: &[f64], label: String, color: usize) -> Option<Series> {
    let curves: Vec<Vec<f64>> = standing(all)
        .iter()
        .filter_map(|r| r.summary.sdf_curve.as_ref())
        .map(|c| realdata::sdf_on_grid(c, grid))
        .collect();
    let curves: Vec<&[f64]> = curves.iter().map(Vec::as_slice).collect();
    (!curves.is_empty()).then(|| realdata::grid_series(&label, &curves, color, SeriesStyle::Line))
}

pub(super) fn sdf_delay_effect(
    ctx: &Context<'_>,
    runs: &Runs,
    plan: &GridPlan,
) -> Result<(Claim, Vec<Figure>)> {
    let t = ctx.settings.thresholds.exceed_ratio;
    let mut conditions = Vec::new();
    let mut panels = Vec::new();
    for c in CONDITIONS {
        let mut checks = Vec::new();
        let mut headline = None;
        let mut p_slope = Panel {
            title: format!("short-term D, {}", c.label()),
            x_label: "delay d, ms".into(),
            y_label: "D_short, mm^2/s".into(),
            y_log: true,
            ..Panel::default()
        };
        let mut p_corner = Panel {
            title: format!("SDF at the corner, {}", c.label()),
            x_label: "delay d, ms".into(),
            y_label: "critical SDF, mm^2".into(),
            y_log: true,
            ..Panel::default()
        };
        for (si, &sigma) in FIG8_NOISES.iter().enumerate() {
            let row: Vec<(f64, Vec<&RunResult>)> = FIG8_DELAYS
                .iter()
                .filter_map(|&d| {
                    plan.iter()
                        .find(|p| p.0 == c && p.1 == sigma && p.2 == d)
                        .map(|p| (d, runs.all(&p.3)))
                })
                .collect();
            let mut s1 = Series {
                label: format!("noise {sigma}"),
                color: si,
                ..Series::default()
            };
            let mut s2 = s1.clone();
            for (d, all) in &row {
                let fits: Vec<_> = standing(all)
                    .iter()
                    .filter_map(|r| r.summary.metrics.sdf)
                    .collect();
                if !fits.is_empty() {
                    let k = fits.len() as f64;
                    s1.x.push(d * 1000.0);
                    s1.y.push(fits.iter().map(|f| f.d_short_mm2_s).sum::<f64>() / k);
                    s2.x.push(d * 1000.0);
                    s2.y.push(fits.iter().map(|f| f.critical_msd_mm2).sum::<f64>() / k);
                }
            }
            p_slope.series.push(s1);
            p_corner.series.push(s2);
            for w in row.windows(2) {
                let ((d0, a), (d1, b)) = (&w[0], &w[1]);
                let pairs: Vec<(posture_metrics::SdfFit, posture_metrics::SdfFit)> = a
                    .iter()
                    .zip(b)
                    .filter(|(x, y)| !x.summary.fell && !y.summary.fell)
                    .filter_map(|(x, y)| Some((x.summary.metrics.sdf?, y.summary.metrics.sdf?)))
                    .collect();
                let tag = format!(
                    "noise {sigma}, {} -> {} ms",
                    (d0 * 1000.0).round(),
                    (d1 * 1000.0).round()
                );
                if pairs.is_empty() {
                    let mut both = a.clone();
                    both.extend(b.iter().copied());
                    checks.push(fell_check(
                        format!("initial slope falls, {tag}"),
                        None,
                        &both,
                    ));
                    checks.push(fell_check(format!("corner rises, {tag}"), None, &both));
                    continue;
                }
                let slope: Vec<f64> = pairs
                    .iter()
                    .map(|(x, y)| x.d_short_mm2_s / y.d_short_mm2_s)
                    .collect();
                let corner: Vec<f64> = pairs
                    .iter()
                    .map(|(x, y)| y.critical_msd_mm2 / x.critical_msd_mm2)
                    .collect();
                let es = Estimate::of(&slope);
                if headline.is_none() {
                    headline = es;
                }
                checks.push(Check::above(
                    format!("initial slope falls (D_short ratio shorter/longer delay), {tag}"),
                    es,
                    t,
                ));
                checks.push(Check::above(
                    format!("corner rises (critical SDF ratio longer/shorter delay), {tag}"),
                    Estimate::of(&corner),
                    t,
                ));
            }
        }
        panels.push(p_slope);
        panels.push(p_corner);
        conditions.push(c.result(
            headline,
            "Paired by seed index between adjacent delays of a row.",
            checks,
        ));
    }
    let name = "li2012_sdf_delay_effect".to_string();
    let mut claim = Claim::from_conditions(
        "li2012.sdf_delay_effect",
        "li2012",
        "Fig. 8 (Sec. VI): \"longer delays decrease the slope and increase the height of the \
         corner\" of the SDF. Ours: the short-term diffusion coefficient at the shorter delay over \
         that at the next longer one (noise 0.005, 0 -> 100 ms first), and the critical SDF at the \
         longer over the shorter, for adjacent delays of each noise row.",
        json!("D_short falls and the corner rises with each longer delay"),
        conditions,
        "",
    );
    claim.figures = vec![name.clone()];
    let fig = Figure {
        name,
        title: "SDF against delay: short-term slope and corner".into(),
        caption: format!(
            "Mean over the seeds that stood (of {}) of the Collins-De Luca short-term diffusion \
             coefficient and of the SDF at the critical point, against the delay, one line per noise \
             level. The claim needs the slope to fall and the corner to rise with the delay.",
            ctx.seeds
        ),
        columns: 2,
        panels,
    };
    Ok((claim, vec![fig]))
}
