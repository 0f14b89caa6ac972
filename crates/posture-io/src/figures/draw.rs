//! Drawing the figures of [`super::PlotData`] with plotters.

use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::CoordTranslate;
use plotters::prelude::*;
use posture_metrics as metrics;

use super::{PlotData, MAX_DRAWN_POINTS};
use crate::error::{IoError, Result};

pub(super) const SIZE_ONE: (u32, u32) = (1000, 560);
pub(super) const SIZE_TWO: (u32, u32) = (1000, 800);
pub(crate) const FONT: &str = "sans-serif";
pub(super) const BLUE_: RGBColor = RGBColor(31, 90, 190);
pub(super) const GREEN_: RGBColor = RGBColor(20, 140, 70);
pub(super) const RED_: RGBColor = RGBColor(205, 30, 30);
pub(crate) const GREY_: RGBColor = RGBColor(120, 120, 120);
/// Line colours, cycled (sweeps, and the series of the reproduction report by colour index).
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 90, 190),
    RGBColor(20, 140, 70),
    RGBColor(205, 30, 30),
    RGBColor(150, 60, 170),
    RGBColor(230, 130, 0),
    RGBColor(0, 150, 160),
    RGBColor(120, 80, 40),
    RGBColor(90, 90, 90),
];

/// Fill of the intervals in which a perturbation acts.
const SHADE_: RGBColor = RGBColor(255, 200, 120);

pub(crate) fn pe<E: std::fmt::Display>(e: E) -> IoError {
    IoError::Figure(e.to_string())
}

/// Draw the axes of `chart` in the style of this crate's figures: `x_desc` and `y_desc`
/// under and beside them, light grid lines.
pub(super) fn draw_mesh<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    x_desc: impl Into<String>,
    y_desc: impl Into<String>,
) -> Result<()>
where
    DB: DrawingBackend,
    X: Ranged + ValueFormatter<X::ValueType>,
    Y: Ranged + ValueFormatter<Y::ValueType>,
{
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(pe)
}

/// Draw the legend of `chart` at `position`: labels of font size `font` on a translucent
/// white box bordered in `border`.
pub(crate) fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    font: f64,
    border: RGBColor,
) -> Result<()>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .label_font((FONT, font))
        .background_style(WHITE.mix(0.85))
        .border_style(border)
        .position(position)
        .draw()
        .map_err(pe)
}

/// Min/max envelope of a series, at most [`MAX_DRAWN_POINTS`] points, in time order.
pub(crate) fn envelope(xs: &[f64], ys: &[f64]) -> Vec<(f64, f64)> {
    let n = xs.len().min(ys.len());
    if n <= MAX_DRAWN_POINTS {
        return xs.iter().copied().zip(ys.iter().copied()).take(n).collect();
    }
    let bucket = n.div_ceil(MAX_DRAWN_POINTS / 2);
    let mut out = Vec::with_capacity(MAX_DRAWN_POINTS + 2);
    let mut start = 0;
    while start < n {
        let end = (start + bucket).min(n);
        let (mut lo, mut hi) = (start, start);
        for i in start..end {
            if ys[i] < ys[lo] {
                lo = i;
            }
            if ys[i] > ys[hi] {
                hi = i;
            }
        }
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push((xs[a], ys[a]));
        if b != a {
            out.push((xs[b], ys[b]));
        }
        start = end;
    }
    out
}

/// Largest magnitude of a value a figure draws (degrees, mm, N m, mm²): far beyond anything
/// a standing body produces, and small enough that the padded axis range and its tick marks
/// stay finite. A series with larger values is refused with a message naming it (an axis
/// padded to infinity would never finish its ticks).
pub const MAX_DRAWN_MAGNITUDE: f64 = 1e12;

/// Axis range covering all finite values, padded by 5 % (1 unit either side if flat).
/// Non-finite values are skipped; values beyond [`MAX_DRAWN_MAGNITUDE`] are an error naming
/// `what`.
pub(crate) fn range_of<'a>(
    what: &str,
    series: impl IntoIterator<Item = &'a [f64]>,
) -> Result<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for &v in s.iter().filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return Ok((-1.0, 1.0));
    }
    let worst = lo.abs().max(hi.abs());
    if worst > MAX_DRAWN_MAGNITUDE {
        return Err(IoError::Figure(format!(
            "{what}: values up to {worst:e} are beyond the drawable range +-{MAX_DRAWN_MAGNITUDE:e}; the run is not a standing body"
        )));
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        lo.abs().max(1.0) * 0.05
    };
    Ok((lo - pad, hi + pad))
}

pub(super) struct Line<'a> {
    pub(super) label: String,
    pub(super) color: RGBColor,
    pub(super) xs: &'a [f64],
    pub(super) ys: &'a [f64],
    pub(super) dashed: bool,
}

/// One time-series panel; `shade` are time intervals (s) drawn as light bands behind the
/// lines (where perturbations act).
pub(super) fn time_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    y_desc: &str,
    t_end: f64,
    lines: &[Line<'_>],
    shade: &[(f64, f64)],
) -> Result<()> {
    let (y0, y1) = range_of(caption, lines.iter().map(|l| l.ys))?;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(88)
        .build_cartesian_2d(0.0..t_end.max(1e-9), y0..y1)
        .map_err(pe)?;
    draw_mesh(&mut chart, "time (s)", y_desc)?;
    for &(a, b) in shade {
        let (a, b) = (a.max(0.0), b.min(t_end));
        if b > a {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(a, y0), (b, y1)],
                    SHADE_.mix(0.45).filled(),
                )))
                .map_err(pe)?;
        }
    }
    for l in lines {
        let pts = envelope(l.xs, l.ys);
        let style = ShapeStyle::from(&l.color).stroke_width(if l.dashed { 1 } else { 2 });
        let color = l.color;
        if l.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, 6, 4, style))
                .map_err(pe)?
        } else {
            chart.draw_series(LineSeries::new(pts, style)).map_err(pe)?
        }
        .label(l.label.clone())
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 15.0, GREY_)?;
    Ok(())
}

/// Title with the run's end state (fell, interrupted).
fn title(d: &PlotData, what: &str) -> String {
    let mut t = what.to_string();
    if let Some(s) = &d.summary {
        if let (true, Some(at)) = (s.fell, s.fell_at_s) {
            t += &format!(" (fell at t = {at:.2} s)");
        } else if s.truncated {
            t += &format!(
                " (interrupted after {:.2} s)",
                d.t_s.last().copied().unwrap_or(0.0)
            );
        }
    }
    t
}

fn with_root<F>(size: (u32, u32), d: &PlotData, what: &str, draw: F) -> Result<String>
where
    F: FnOnce(&DrawingArea<SVGBackend<'_>, plotters::coord::Shift>) -> Result<()>,
{
    titled_svg(size, &title(d, what), &d.scenario_line, draw)
}

/// An SVG of `size` pixels with a bold `title` and a grey `subtitle` above the area that
/// `draw` fills: the frame every figure of this crate shares.
pub(super) fn titled_svg<F>(
    size: (u32, u32),
    title: &str,
    subtitle: &str,
    draw: F,
) -> Result<String>
where
    F: FnOnce(&DrawingArea<SVGBackend<'_>, plotters::coord::Shift>) -> Result<()>,
{
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        let (top, body) = root.split_vertically(62);
        top.draw(&Text::new(
            title.to_string(),
            (12, 8),
            (FONT, 24).into_font().style(FontStyle::Bold),
        ))
        .map_err(pe)?;
        top.draw(&Text::new(
            subtitle.to_string(),
            (12, 38),
            (FONT, 15).into_font().color(&GREY_),
        ))
        .map_err(pe)?;
        draw(&body)?;
        root.present().map_err(pe)?;
    }
    Ok(svg)
}

fn t_end(d: &PlotData) -> f64 {
    d.t_s.last().copied().unwrap_or(0.0)
}

pub(super) fn cop_figure(d: &PlotData) -> Result<String> {
    let to_mm = |v: &[f64]| v.iter().map(|x| 1e3 * x).collect::<Vec<_>>();
    let (plant, linear) = (to_mm(&d.cop_m), to_mm(&d.cop_linear_m));
    let caption = match &d.summary {
        Some(s) => format!(
            "COP rms {:.3} mm, range {:.3} mm",
            s.metrics.cop.rms_mm, s.metrics.cop.range_mm
        ),
        None => "COP".to_string(),
    };
    let mut lines = vec![Line {
        label: if d.show_linear_cop {
            "COP (nonlinear plant)".into()
        } else {
            "COP".into()
        },
        color: BLUE_,
        xs: &d.t_s,
        ys: &plant,
        dashed: false,
    }];
    if d.show_linear_cop {
        lines.push(Line {
            label: "linearized COP* + C x + D u".into(),
            color: RED_,
            xs: &d.t_s,
            ys: &linear,
            dashed: true,
        });
    }
    with_root(SIZE_ONE, d, "Centre of pressure (cf. Fig. 4)", |area| {
        time_panel(
            area,
            &caption,
            "COP (mm, anterior +)",
            t_end(d),
            &lines,
            &d.perturbed,
        )
    })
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

fn two_panels(
    d: &PlotData,
    what: &str,
    y_desc: [&str; 2],
    captions: [String; 2],
    series: [(&str, &[f64], RGBColor); 2],
) -> Result<String> {
    with_root(SIZE_TWO, d, what, |area| {
        let panels = area.split_evenly((2, 1));
        for (i, panel) in panels.iter().enumerate() {
            let (label, ys, color) = series[i];
            time_panel(
                panel,
                &captions[i],
                y_desc[i],
                t_end(d),
                &[Line {
                    label: label.to_string(),
                    color,
                    xs: &d.t_s,
                    ys,
                    dashed: false,
                }],
                &d.perturbed,
            )?;
        }
        Ok(())
    })
}

pub(super) fn angles_figure(d: &PlotData) -> Result<String> {
    two_panels(
        d,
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
            ("theta1", &d.theta1_deg, BLUE_),
            ("theta2", &d.theta2_deg, GREEN_),
        ],
    )
}

pub(super) fn torques_figure(d: &PlotData) -> Result<String> {
    two_panels(
        d,
        "Joint torques acting on the body (cf. Fig. 6)",
        ["ankle torque (N m)", "hip torque (N m)"],
        [
            joint_caption(d, "Ankle torque", |m| &m.ankle, "J"),
            joint_caption(d, "Hip torque", |m| &m.hip, "J"),
        ],
        [
            ("u ankle", &d.ankle_nm, BLUE_),
            ("u hip", &d.hip_nm, GREEN_),
        ],
    )
}

pub(super) fn sdf_figure(d: &PlotData) -> Result<String> {
    sdf_svg(
        &title(d, "Stabilogram diffusion function (cf. Fig. 8)"),
        &d.scenario_line,
        d.sdf.as_ref(),
        d.sdf_fit.as_ref(),
    )
}

/// The stabilogram diffusion function `curve` with its two-region `fit` and critical point
/// (simulated runs and recordings alike), under `title` and `subtitle`.
pub(super) fn sdf_svg(
    title: &str,
    subtitle: &str,
    curve: Option<&metrics::SdfCurve>,
    fit: Option<&metrics::SdfFit>,
) -> Result<String> {
    titled_svg(SIZE_ONE, title, subtitle, |area| {
        let Some(curve) = curve else {
            area.draw(&Text::new(
                "run too short for the stabilogram diffusion function",
                (40, 60),
                (FONT, 20).into_font(),
            ))
            .map_err(pe)?;
            return Ok(());
        };
        let x1 = curve.lags_s.last().copied().unwrap_or(1.0).max(1e-9);
        let fit_ends: Vec<f64> = fit
            .iter()
            .flat_map(|f| [&f.short_term, &f.long_term])
            .flat_map(|l| [l.value_at(l.start_s), l.value_at(l.end_s)])
            .collect();
        let (lo, hi) = range_of(
            "the stabilogram diffusion function",
            [curve.msd_mm2.as_slice(), fit_ends.as_slice()],
        )?;
        let caption = match fit {
            Some(f) => format!(
                "critical point {:.3} s, {:.4} mm²; D_short {:.4} mm²/s, D_long {:.4} mm²/s",
                f.critical_time_s, f.critical_msd_mm2, f.d_short_mm2_s, f.d_long_mm2_s
            ),
            None => "two-region fit not available".to_string(),
        };
        let mut chart = ChartBuilder::on(area)
            .caption(caption, (FONT, 20))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(88)
            .build_cartesian_2d(0.0..x1, lo.min(0.0)..hi)
            .map_err(pe)?;
        draw_mesh(
            &mut chart,
            "time interval Δt (s)",
            "mean squared COP displacement (mm²)",
        )?;
        chart
            .draw_series(LineSeries::new(
                envelope(&curve.lags_s, &curve.msd_mm2),
                BLUE_.stroke_width(2),
            ))
            .map_err(pe)?
            .label("SDF")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE_.stroke_width(2)));
        if let Some(f) = fit {
            for (line, color, name, dcoef) in [
                (&f.short_term, RED_, "short-term fit", f.d_short_mm2_s),
                (&f.long_term, GREEN_, "long-term fit", f.d_long_mm2_s),
            ] {
                let seg = vec![
                    (line.start_s, line.value_at(line.start_s)),
                    (line.end_s, line.value_at(line.end_s)),
                ];
                chart
                    .draw_series(DashedLineSeries::new(seg, 8, 5, color.stroke_width(2)))
                    .map_err(pe)?
                    .label(format!("{name}, D = {dcoef:.4} mm²/s"))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
            }
            chart
                .draw_series(std::iter::once(Circle::new(
                    (f.critical_time_s, f.critical_msd_mm2),
                    6,
                    BLACK.filled(),
                )))
                .map_err(pe)?
                .label(format!(
                    "critical point ({:.3} s, {:.4} mm²)",
                    f.critical_time_s, f.critical_msd_mm2
                ))
                .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.filled()));
        }
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight, 15.0, GREY_)?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_keeps_extremes_and_order() {
        let n = 100_000;
        let xs: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let mut ys: Vec<f64> = (0..n).map(|i| ((i * 7919) % 1000) as f64).collect();
        ys[54_321] = -5000.0;
        let e = envelope(&xs, &ys);
        assert!(e.len() <= MAX_DRAWN_POINTS + 2);
        assert!(e.windows(2).all(|w| w[0].0 < w[1].0));
        assert!(e.iter().any(|p| p.1 == -5000.0));
        assert!(e.iter().any(|p| p.1 == 999.0));
        let short = envelope(&xs[..10], &ys[..10]);
        assert_eq!(short.len(), 10);
    }

    #[test]
    fn range_pads_and_handles_flat_data() {
        let (lo, hi) = range_of("t", [&[1.0, 3.0][..]]).unwrap();
        assert!(lo < 1.0 && hi > 3.0);
        let (lo, hi) = range_of("t", [&[0.0, 0.0][..]]).unwrap();
        assert!(lo < 0.0 && hi > 0.0);
    }
}
