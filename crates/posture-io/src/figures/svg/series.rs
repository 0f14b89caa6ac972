//! Drawing a panel's data on its chart, back to front: shaded intervals, bands, reference
//! lines, then the series (lines, dashed lines, markers), each labelled series entered in
//! the legend once.

use plotters::coord::ranged1d::ValueFormatter;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use posture_study::reproduce::figure::{Marker, Panel, Series, SeriesStyle};

use super::legend::{self, Swatch, MAX_SWATCH_RADIUS_PX};
use super::prepare::{drawable, thinned, Prepared};
use super::style::{
    color_of, BAND_ALPHA, FONT, GREY_, LABEL_FONT, LINE_PX, REF_LABEL_GREY, SHADE_, SHADE_ALPHA,
};
use super::{pe, Chart};
use crate::error::Result;

/// The shaded intervals of `p`, clipped to the x range `x` and drawn over the y range `y`.
/// Whether one entered the legend.
pub(super) fn shades<'a, DB, X, Y>(
    chart: &mut Chart<'a, DB, X, Y>,
    p: &Panel,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<bool>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut labelled: Vec<&str> = Vec::new();
    for s in &p.shades {
        let (a, b) = (s.from.max(x.0), s.to.min(x.1));
        if b <= a {
            continue;
        }
        let anno = chart
            .draw_series(std::iter::once(Rectangle::new(
                [(a, y.0), (b, y.1)],
                SHADE_.mix(SHADE_ALPHA).filled(),
            )))
            .map_err(pe)?;
        if !s.label.is_empty() && !labelled.contains(&s.label.as_str()) {
            labelled.push(&s.label);
            legend::label(anno, s.label.clone(), Swatch::Shade);
        }
    }
    Ok(!labelled.is_empty())
}

/// The bands of `p`'s series: a translucent fill under a line, error bars on markers (or
/// for a band of one point). A band is in the legend when its series has no line. Whether
/// one entered the legend.
pub(super) fn bands<'a, DB, X, Y>(
    chart: &mut Chart<'a, DB, X, Y>,
    p: &Panel,
    prep: &Prepared,
) -> Result<bool>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut any_label = false;
    for ((s, bands), lines) in p.series.iter().zip(&prep.bands).zip(&prep.lines) {
        let color = color_of(s);
        let mut labelled = s.label.is_empty() || !lines.is_empty();
        for run in bands {
            if s.style == SeriesStyle::Points || run.len() == 1 {
                for &(x, l, h) in run {
                    let st = color.mix(0.8).stroke_width(2);
                    chart
                        .draw_series(std::iter::once(PathElement::new(vec![(x, l), (x, h)], st)))
                        .map_err(pe)?;
                    chart
                        .draw_series([
                            EmptyElement::at((x, l)) + PathElement::new(vec![(-5, 0), (5, 0)], st),
                            EmptyElement::at((x, h)) + PathElement::new(vec![(-5, 0), (5, 0)], st),
                        ])
                        .map_err(pe)?;
                }
            } else {
                let mut poly: Vec<(f64, f64)> = run.iter().map(|&(x, l, _)| (x, l)).collect();
                poly.extend(run.iter().rev().map(|&(x, _, h)| (x, h)));
                let anno = chart
                    .draw_series(std::iter::once(Polygon::new(
                        poly,
                        color.mix(BAND_ALPHA).filled(),
                    )))
                    .map_err(pe)?;
                if !labelled {
                    labelled = true;
                    any_label = true;
                    legend::label(anno, s.label.clone(), Swatch::Band(color));
                }
            }
        }
    }
    Ok(any_label)
}

/// The horizontal reference lines of `p` across the x range `x`: grey dashes, labelled at
/// their right end.
pub(super) fn reference_lines<'a, DB, X, Y>(
    chart: &mut Chart<'a, DB, X, Y>,
    p: &Panel,
    (x0, x1): (f64, f64),
) -> Result<()>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    for h in p.hlines.iter().filter(|h| drawable(h.y, p.y_log)) {
        chart
            .draw_series(DashedLineSeries::new(
                [(x0, h.y), (x1, h.y)],
                7,
                5,
                GREY_.stroke_width(1),
            ))
            .map_err(pe)?;
        if !h.label.is_empty() {
            chart
                .plotting_area()
                .draw(&Text::new(
                    h.label.clone(),
                    (x1, h.y),
                    (FONT, LABEL_FONT)
                        .into_font()
                        .color(&REF_LABEL_GREY)
                        .pos(Pos::new(HPos::Right, VPos::Bottom)),
                ))
                .map_err(pe)?;
        }
    }
    Ok(())
}

/// The series of `p`: lines (thinned, [`thinned`]) and dashed lines of their width, a single
/// point of a line as a dot, markers. Whether one entered the legend.
pub(super) fn lines<'a, DB, X, Y>(
    chart: &mut Chart<'a, DB, X, Y>,
    p: &Panel,
    prep: &Prepared,
) -> Result<bool>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut any_label = false;
    for (s, lines) in p.series.iter().zip(&prep.lines) {
        let color = color_of(s);
        let width = s.width_px.unwrap_or(LINE_PX);
        let style = color.stroke_width(width);
        let mut labelled = s.label.is_empty();
        for run in lines {
            let anno = match s.style {
                SeriesStyle::Points => {
                    let (st, r) = (color.stroke_width(2), marker_radius(s));
                    match s.marker {
                        Marker::Circle => chart
                            .draw_series(run.iter().map(|&pt| Circle::new(pt, r, color.filled()))),
                        Marker::Cross => chart.draw_series(run.iter().map(|&pt| cross!(pt, r, st))),
                        Marker::Square => {
                            chart.draw_series(run.iter().map(|&pt| square!(pt, r, st)))
                        }
                        Marker::Asterisk => {
                            chart.draw_series(run.iter().map(|&pt| asterisk!(pt, r, st)))
                        }
                    }
                    .map_err(pe)?
                }
                _ if run.len() == 1 => chart
                    .draw_series(run.iter().map(|&pt| Circle::new(pt, 3, color.filled())))
                    .map_err(pe)?,
                SeriesStyle::Line => chart
                    .draw_series(LineSeries::new(thinned(run), style))
                    .map_err(pe)?,
                SeriesStyle::Dashed => chart
                    .draw_series(DashedLineSeries::new(thinned(run), 8, 5, style))
                    .map_err(pe)?,
            };
            if !labelled {
                labelled = true;
                any_label = true;
                let swatch = match s.style {
                    SeriesStyle::Points => {
                        Swatch::Marker(s.marker, marker_radius(s).min(MAX_SWATCH_RADIUS_PX), color)
                    }
                    SeriesStyle::Line => Swatch::Line(color, width),
                    SeriesStyle::Dashed => Swatch::Dashed(color, width),
                };
                legend::label(anno, s.label.clone(), swatch);
            }
        }
    }
    Ok(any_label)
}

/// Radius of the markers of `s`, px: its own, else 4 for a circle and 6 for the others.
fn marker_radius(s: &Series) -> i32 {
    let default = if s.marker == Marker::Circle { 4 } else { 6 };
    s.size_px.map_or(default, |r| r as i32)
}
