//! The figures of a run ([`super::PlotData`]) as descriptions: COP, joint angles, joint
//! torques against time, and the stabilogram diffusion function with its two-region fit
//! (shared with the figure of a recording). Drawn by [`super::svg`].

use posture_metrics as metrics;
use posture_study::reproduce::figure::{Bounds, Figure, Layout, Panel, Series, SeriesStyle, Shade};

use super::PlotData;

/// Palette indices of the run figures' colours.
pub(super) const BLUE: usize = 0;
pub(super) const GREEN: usize = 1;
pub(super) const RED: usize = 2;
/// Black, for points that are no series' colour (a critical point, a mean, a recording).
pub(super) const BLACK: [u8; 3] = [0, 0, 0];
/// Panels of a one-panel and of a two-panel run figure: 1000 px wide, and the 498 and 2 x 369
/// px under the 62 px title band that the 560 and 800 px high figures had before (now with
/// the renderer's 14 px foot under them).
pub(super) const PANEL_ONE: (u32, u32) = (1000, 498);
pub(super) const PANEL_TWO: (u32, u32) = (1000, 369);
/// Legend label of the intervals in which a perturbation acts.
pub(super) const PERTURBATION: &str = "perturbation acts";

/// A layout of panels of `px` pixels under a `subtitle`.
pub(super) fn layout(subtitle: &str, px: (u32, u32)) -> Layout {
    Layout {
        subtitle: subtitle.to_string(),
        panel_px: Some(px),
    }
}

/// A figure of one column.
pub(super) fn figure(name: &str, title: String, panels: Vec<Panel>) -> Figure {
    Figure {
        name: name.into(),
        title,
        caption: String::new(),
        columns: 1,
        panels,
    }
}

/// A solid line of `y` against `x` in palette colour `color`.
pub(super) fn line(label: impl Into<String>, x: &[f64], y: Vec<f64>, color: usize) -> Series {
    Series {
        label: label.into(),
        x: x.to_vec(),
        y,
        color,
        ..Series::default()
    }
}

/// One time-course panel from 0 to `t_end` s; `shade` are time intervals (s) drawn as light
/// bands behind the lines (where perturbations act).
pub(super) fn time_panel(
    title: String,
    y_label: &str,
    t_end: f64,
    series: Vec<Series>,
    shade: &[(f64, f64)],
) -> Panel {
    Panel {
        title,
        x_label: "time (s)".into(),
        y_label: y_label.into(),
        series,
        x_bounds: Bounds::fixed(0.0, t_end.max(1e-9)),
        shades: shade
            .iter()
            .map(|&(from, to)| Shade {
                from,
                to,
                label: PERTURBATION.into(),
            })
            .collect(),
        ..Panel::default()
    }
}

/// Title with the run's end state (fell, interrupted).
fn title(d: &PlotData, what: &str) -> String {
    let mut t = what.to_string();
    if let Some(s) = &d.summary {
        if let (true, Some(at)) = (s.fell, s.fell_at_s) {
            t += &format!(" (fell at t = {at:.2} s)");
        } else if s.truncated {
            t += &format!(" (interrupted after {:.2} s)", d.t_last_s);
        }
    }
    t
}

fn t_end(d: &PlotData) -> f64 {
    d.t_last_s
}

/// The times and the values of an envelope.
fn split(points: &[(f64, f64)], scale: f64) -> (Vec<f64>, Vec<f64>) {
    points.iter().map(|&(t, v)| (t, scale * v)).unzip()
}

pub(super) fn cop_figure(d: &PlotData) -> (Figure, Layout) {
    let caption = match &d.summary {
        Some(s) => format!(
            "COP rms {:.3} mm, range {:.3} mm",
            s.metrics.cop.rms_mm, s.metrics.cop.range_mm
        ),
        None => "COP".to_string(),
    };
    let plant = if d.show_linear_cop {
        "COP (nonlinear plant)"
    } else {
        "COP"
    };
    let (t, cop_mm) = split(&d.cop_m, 1e3);
    let mut series = vec![line(plant, &t, cop_mm, BLUE)];
    if d.show_linear_cop {
        let (t, linear_mm) = split(&d.cop_linear_m, 1e3);
        series.push(Series {
            style: SeriesStyle::Dashed,
            width_px: Some(1),
            ..line("linearized COP* + C x + D u", &t, linear_mm, RED)
        });
    }
    let panel = time_panel(
        caption,
        "COP (mm, anterior +)",
        t_end(d),
        series,
        &d.perturbed,
    );
    (
        figure(
            "cop",
            title(d, "Centre of pressure (cf. Fig. 4)"),
            vec![panel],
        ),
        layout(&d.scenario_line, PANEL_ONE),
    )
}

fn joint_caption(
    d: &PlotData,
    joint: &str,
    pick: fn(&posture_sim::Metrics) -> &metrics::JointMetrics,
    unit: &str,
) -> String {
    match &d.summary {
        Some(s) => {
            let j = pick(&s.metrics);
            if unit == "deg" {
                format!(
                    "{joint}: rms {:.4} deg, max |angle| {:.4} deg",
                    j.rms_deg, j.max_abs_deg
                )
            } else {
                format!("{joint}: energy sum |u dphi| = {:.4} J", j.energy_j)
            }
        }
        None => joint.to_string(),
    }
}

/// An envelope's points `(t, value)`.
type Points = [(f64, f64)];

/// Two time-course panels, ankle above hip, one series each.
fn two_panels(
    d: &PlotData,
    name: &str,
    what: &str,
    y_label: [&str; 2],
    captions: [String; 2],
    series: [(&str, &Points, usize); 2],
) -> (Figure, Layout) {
    let panels = captions
        .into_iter()
        .zip(y_label)
        .zip(series)
        .map(|((caption, y_label), (label, points, color))| {
            let (t, ys) = split(points, 1.0);
            time_panel(
                caption,
                y_label,
                t_end(d),
                vec![line(label, &t, ys, color)],
                &d.perturbed,
            )
        })
        .collect();
    (
        figure(name, title(d, what), panels),
        layout(&d.scenario_line, PANEL_TWO),
    )
}

pub(super) fn angles_figure(d: &PlotData) -> (Figure, Layout) {
    two_panels(
        d,
        "angles",
        "Joint angles (cf. Figs. 5, 7)",
        ["ankle angle theta1 (deg)", "hip angle theta2 (deg)"],
        [
            joint_caption(
                d,
                "Ankle (leg from vertical, forward +)",
                |m| &m.ankle,
                "deg",
            ),
            joint_caption(
                d,
                "Hip (trunk relative to leg, flexion +)",
                |m| &m.hip,
                "deg",
            ),
        ],
        [
            ("theta1", &d.theta1_deg, BLUE),
            ("theta2", &d.theta2_deg, GREEN),
        ],
    )
}

pub(super) fn torques_figure(d: &PlotData) -> (Figure, Layout) {
    two_panels(
        d,
        "torques",
        "Joint torques acting on the body (cf. Fig. 6)",
        ["ankle torque (N m)", "hip torque (N m)"],
        [
            joint_caption(d, "Ankle torque", |m| &m.ankle, "J"),
            joint_caption(d, "Hip torque", |m| &m.hip, "J"),
        ],
        [("u ankle", &d.ankle_nm, BLUE), ("u hip", &d.hip_nm, GREEN)],
    )
}

pub(super) fn sdf_figure(d: &PlotData) -> (Figure, Layout) {
    sdf(
        title(d, "Stabilogram diffusion function (cf. Fig. 8)"),
        &d.scenario_line,
        d.sdf.as_ref(),
        d.sdf_fit.as_ref(),
    )
}

/// The stabilogram diffusion function `curve` with its two-region `fit` and critical point
/// (simulated runs and recordings alike), under `title` and `subtitle`: linear axes from a
/// lag of 0 to the last, and from 0 (or the lowest fit line's end below it) up.
pub(super) fn sdf(
    title: String,
    subtitle: &str,
    curve: Option<&metrics::SdfCurve>,
    fit: Option<&metrics::SdfFit>,
) -> (Figure, Layout) {
    let mut panel = Panel {
        x_label: "time interval Δt (s)".into(),
        y_label: "mean squared COP displacement (mm²)".into(),
        ..Panel::default()
    };
    match curve {
        None => {
            panel.title = "no stabilogram diffusion function".into();
            panel.note = "run too short for the stabilogram diffusion function".into();
        }
        Some(curve) => {
            panel.title = match fit {
                Some(f) => format!(
                    "critical point {:.3} s, {:.4} mm²; D_short {:.4} mm²/s, D_long {:.4} mm²/s",
                    f.critical_time_s, f.critical_msd_mm2, f.d_short_mm2_s, f.d_long_mm2_s
                ),
                None => "two-region fit not available".to_string(),
            };
            panel
                .series
                .push(line("SDF", &curve.lags_s, curve.msd_mm2.clone(), BLUE));
            if let Some(f) = fit {
                for (l, color, name, dcoef) in [
                    (&f.short_term, RED, "short-term fit", f.d_short_mm2_s),
                    (&f.long_term, GREEN, "long-term fit", f.d_long_mm2_s),
                ] {
                    panel.series.push(Series {
                        style: SeriesStyle::Dashed,
                        ..line(
                            format!("{name}, D = {dcoef:.4} mm²/s"),
                            &[l.start_s, l.end_s],
                            vec![l.value_at(l.start_s), l.value_at(l.end_s)],
                            color,
                        )
                    });
                }
                panel.series.push(Series {
                    label: format!(
                        "critical point ({:.3} s, {:.4} mm²)",
                        f.critical_time_s, f.critical_msd_mm2
                    ),
                    x: vec![f.critical_time_s],
                    y: vec![f.critical_msd_mm2],
                    style: SeriesStyle::Points,
                    rgb: Some(BLACK),
                    size_px: Some(6),
                    ..Series::default()
                });
            }
            let lowest = panel
                .series
                .iter()
                .flat_map(|s| s.y.iter().copied())
                .filter(|v| v.is_finite())
                .fold(0.0_f64, f64::min);
            let last_lag = curve.lags_s.last().copied().unwrap_or(1.0);
            panel.x_bounds = Bounds::fixed(0.0, last_lag.max(1e-9));
            panel.y_bounds.min = Some(lowest);
        }
    }
    (
        figure("sdf", title, vec![panel]),
        layout(subtitle, PANEL_ONE),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_without_an_sdf_says_so_in_its_panel() {
        let (fig, frame) = sdf("SDF".into(), "scenario", None, None);
        let svg = super::super::svg::render(&fig, &frame).unwrap();
        assert!(svg.contains("run too short for the stabilogram diffusion function"));
        assert!(svg.contains("scenario"));
        // The axes are not drawn without data: no tick of the time axis.
        assert!(!svg.contains("time interval"));
    }
}
