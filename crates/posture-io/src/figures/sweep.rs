//! Figures of a perturbation sweep ([`posture_sim::sweep`]), as SVG:
//!
//! | file                    | content                                                               |
//! | ----------------------- | --------------------------------------------------------------------- |
//! | `response_<controller>.svg` | ankle and hip angle (deg) against time, one line per magnitude, the perturbation's window shaded (cf. the second paper's Fig. 8) |
//! | `ratio.svg`             | `hip_ankle_ratio` against magnitude, one line per controller; a fallen row is a cross (on the magnitude axis when it fell before any response sample) |
//!
//! The time courses are those of each row's first seed; the ratio is the row's (the mean over
//! seeds when there are several). No numerics here.

use posture_sim::sweep::SweepResult;
use posture_study::reproduce::figure::{Bounds, Marker, Panel, Series, SeriesStyle};

use super::run::{figure, layout, line, time_panel, PANEL_ONE, PANEL_TWO};
use super::svg;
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
        let panels = [
            ("Ankle (leg from vertical, forward +)", "theta1 (deg)"),
            ("Hip (trunk relative to leg, flexion +)", "theta2 (deg)"),
        ]
        .into_iter()
        .enumerate()
        .map(|(i, (caption, y_label))| {
            let lines = traces
                .iter()
                .enumerate()
                .map(|(j, t)| {
                    let fell = result
                        .rows
                        .iter()
                        .any(|r| r.controller == ctrl && r.magnitude == t.magnitude && r.fell);
                    let label = format!(
                        "{} {unit}{}",
                        t.magnitude,
                        if fell { " (fell)" } else { "" }
                    );
                    let ys = if i == 0 { &t.theta1_deg } else { &t.theta2_deg };
                    line(label, &t.t_s, ys.clone(), j)
                })
                .collect();
            time_panel(caption.into(), y_label, t_end, lines, &[window])
        })
        .collect();
        let fig = figure(
            &format!("response_{ctrl}"),
            format!("Responses to the perturbation, {ctrl} (cf. the second paper's Fig. 8)"),
            panels,
        );
        out.push((
            format!("response_{ctrl}.svg"),
            svg::render(&fig, &layout(subtitle, PANEL_TWO))?,
        ));
    }
    out.push((
        RATIO_FIGURE.to_string(),
        ratio_figure(result, subtitle, unit)?,
    ));
    Ok(out)
}

/// `hip_ankle_ratio` against magnitude, one line per controller with a dot per row that
/// stood and a cross per row that fell (on the magnitude axis, at 0, when it fell before
/// any response sample and so has no ratio).
fn ratio_figure(result: &SweepResult, subtitle: &str, unit: &str) -> Result<String> {
    let mut series = Vec::new();
    for (j, ctrl) in controllers(result).iter().enumerate() {
        let rows: Vec<_> = result
            .rows
            .iter()
            .filter(|r| &r.controller == ctrl)
            .collect();
        let with_ratio: Vec<_> = rows
            .iter()
            .filter(|r| r.hip_ankle_ratio.is_finite())
            .collect();
        let (mags, ratios): (Vec<f64>, Vec<f64>) = with_ratio
            .iter()
            .map(|r| (r.magnitude, r.hip_ankle_ratio))
            .unzip();
        series.push(line(ctrl.clone(), &mags, ratios, j));
        // A row that stood has its ratio; one that fell before any response sample has
        // none: its cross goes on the magnitude axis.
        let points = |fell: bool| -> (Vec<f64>, Vec<f64>) {
            rows.iter()
                .filter(|r| r.fell == fell && (fell || r.hip_ankle_ratio.is_finite()))
                .map(|r| {
                    let y = if r.hip_ankle_ratio.is_finite() {
                        r.hip_ankle_ratio
                    } else {
                        0.0
                    };
                    (r.magnitude, y)
                })
                .unzip()
        };
        let (x, y) = points(false);
        series.push(Series {
            x,
            y,
            style: SeriesStyle::Points,
            color: j,
            ..Series::default()
        });
        let (x, y) = points(true);
        if !x.is_empty() {
            series.push(Series {
                label: format!("{ctrl} fell"),
                x,
                y,
                style: SeriesStyle::Points,
                color: j,
                marker: Marker::Cross,
                ..Series::default()
            });
        }
    }
    let panel = Panel {
        title: "one line per controller; a cross where it fell".into(),
        x_label: format!("magnitude ({unit})"),
        y_label: "hip_ankle_ratio".into(),
        series,
        y_bounds: Bounds {
            min: Some(0.0),
            max: None,
        },
        ..Panel::default()
    };
    let fig = figure(
        "ratio",
        "Strategy: peak |hip| / peak |ankle| against perturbation magnitude".into(),
        vec![panel],
    );
    svg::render(&fig, &layout(subtitle, PANEL_ONE))
}
