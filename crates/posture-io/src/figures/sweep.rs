//! Figures of a perturbation sweep ([`posture_sim::sweep`]), as SVG:
//!
//! | file                    | content                                                               |
//! | ----------------------- | --------------------------------------------------------------------- |
//! | `response_<controller>.svg` | ankle and hip angle (deg) against time, one line per magnitude, the perturbation's window shaded (cf. the second paper's Fig. 8) |
//! | `ratio.svg`             | `hip_ankle_ratio` against magnitude, one line per controller; a fallen row is a cross (on the magnitude axis when it fell before any response sample) |
//!
//! The time courses are those of each row's first seed; the ratio is the row's (the mean over
//! seeds when there are several). No numerics here.

use plotters::prelude::*;
use posture_sim::sweep::SweepResult;

use super::draw::{
    draw_legend, draw_mesh, pe, range_of, time_panel, titled_svg, Line, GREY_, PALETTE,
};
use crate::error::Result;

/// Name of the ratio figure.
pub const RATIO_FIGURE: &str = "ratio.svg";

/// The controllers of `result`, in order of first appearance.
fn controllers(result: &SweepResult) -> Vec<String> {
    let mut c: Vec<String> = Vec::new();
    for r in &result.rows {
        if !c.contains(&r.controller) {
            c.push(r.controller.clone());
        }
    }
    c
}

/// The sweep's figures: `(file name, SVG)`. `subtitle` describes the scenario and the
/// perturbation, `unit` is the magnitude's unit, `window` the perturbation's interval (s).
pub fn render_sweep(
    result: &SweepResult,
    subtitle: &str,
    unit: &str,
    window: (f64, f64),
) -> Result<Vec<(String, String)>> {
    let mut out = Vec::new();
    for ctrl in controllers(result) {
        let traces: Vec<_> = result
            .traces
            .iter()
            .filter(|t| t.controller == ctrl)
            .collect();
        if traces.is_empty() {
            continue;
        }
        let t_end = traces
            .iter()
            .filter_map(|t| t.t_s.last().copied())
            .fold(0.0, f64::max);
        let svg = titled_svg(
            (1000, 800),
            &format!("Responses to the perturbation, {ctrl} (cf. the second paper's Fig. 8)"),
            subtitle,
            |area| {
                let panels = area.split_evenly((2, 1));
                for (i, (panel, (caption, y_desc))) in panels
                    .iter()
                    .zip([
                        ("Ankle (leg from vertical, forward +)", "theta1 (deg)"),
                        ("Hip (trunk relative to leg, flexion +)", "theta2 (deg)"),
                    ])
                    .enumerate()
                {
                    let lines: Vec<Line<'_>> = traces
                        .iter()
                        .enumerate()
                        .map(|(j, t)| {
                            let fell = result.rows.iter().any(|r| {
                                r.controller == ctrl && r.magnitude == t.magnitude && r.fell
                            });
                            Line {
                                label: format!(
                                    "{} {unit}{}",
                                    t.magnitude,
                                    if fell { " (fell)" } else { "" }
                                ),
                                color: PALETTE[j % PALETTE.len()],
                                xs: &t.t_s,
                                ys: if i == 0 { &t.theta1_deg } else { &t.theta2_deg },
                                dashed: false,
                            }
                        })
                        .collect();
                    time_panel(panel, caption, y_desc, t_end, &lines, &[window])?;
                }
                Ok(())
            },
        )?;
        out.push((format!("response_{ctrl}.svg"), svg));
    }
    out.push((
        RATIO_FIGURE.to_string(),
        ratio_figure(result, subtitle, unit)?,
    ));
    Ok(out)
}

fn ratio_figure(result: &SweepResult, subtitle: &str, unit: &str) -> Result<String> {
    let mags: Vec<f64> = result.rows.iter().map(|r| r.magnitude).collect();
    let ratios: Vec<f64> = result.rows.iter().map(|r| r.hip_ankle_ratio).collect();
    let (x0, x1) = range_of("magnitude", [mags.as_slice()])?;
    let (y0, y1) = range_of("hip_ankle_ratio", [ratios.as_slice(), &[0.0][..]])?;
    titled_svg(
        (1000, 560),
        "Strategy: peak |hip| / peak |ankle| against perturbation magnitude",
        subtitle,
        |area| {
            let mut chart = ChartBuilder::on(area)
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(70)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(pe)?;
            draw_mesh(&mut chart, format!("magnitude ({unit})"), "hip_ankle_ratio")?;
            for (j, ctrl) in controllers(result).iter().enumerate() {
                let color = PALETTE[j % PALETTE.len()];
                let rows: Vec<_> = result
                    .rows
                    .iter()
                    .filter(|r| &r.controller == ctrl && r.hip_ankle_ratio.is_finite())
                    .collect();
                let pts: Vec<(f64, f64)> = rows
                    .iter()
                    .map(|r| (r.magnitude, r.hip_ankle_ratio))
                    .collect();
                chart
                    .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                    .map_err(pe)?
                    .label(ctrl.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                chart
                    .draw_series(rows.iter().map(|r| {
                        let p = (r.magnitude, r.hip_ankle_ratio);
                        if r.fell {
                            Cross::new(p, 7, color.stroke_width(2)).into_dyn()
                        } else {
                            Circle::new(p, 4, color.filled()).into_dyn()
                        }
                    }))
                    .map_err(pe)?;
                // A row that fell before its response had a sample has no ratio: a cross on
                // the magnitude axis marks where the controller fell.
                chart
                    .draw_series(
                        result
                            .rows
                            .iter()
                            .filter(|r| {
                                &r.controller == ctrl && r.fell && !r.hip_ankle_ratio.is_finite()
                            })
                            .map(|r| Cross::new((r.magnitude, y0), 7, color.stroke_width(2))),
                    )
                    .map_err(pe)?;
            }
            draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 15.0, GREY_)?;
            Ok(())
        },
    )
}
