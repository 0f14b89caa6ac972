//! The legend: its swatches (one per labelled series, band or shaded interval) and its
//! place (the corner of the plot holding the fewest points).

use plotters::chart::SeriesAnno;
use plotters::coord::CoordTranslate;
use plotters::prelude::*;
use posture_study::reproduce::figure::Marker;

use super::pe;
use super::style::{BAND_SWATCH_ALPHA, FONT, GREY_, LABEL_FONT, SHADE_, SHADE_ALPHA};
use crate::error::Result;

/// Largest marker radius in the legend, px (its rows are about 20 px apart).
pub(super) const MAX_SWATCH_RADIUS_PX: i32 = 6;

/// What a legend entry shows beside its label.
#[derive(Debug, Clone, Copy)]
pub(super) enum Swatch {
    /// A line of the series' colour and width.
    Line(RGBColor, u32),
    /// A dashed line.
    Dashed(RGBColor, u32),
    /// The series' marker, of its radius (px, at most [`MAX_SWATCH_RADIUS_PX`]).
    Marker(Marker, i32, RGBColor),
    /// A band's fill.
    Band(RGBColor),
    /// A shaded interval's fill.
    Shade,
}

/// Label the series drawn as `anno` with `label`, shown by `swatch`.
pub(super) fn label<'a, DB: DrawingBackend + 'a>(
    anno: &mut SeriesAnno<'a, DB>,
    label: String,
    swatch: Swatch,
) {
    let anno = anno.label(label);
    match swatch {
        Swatch::Line(color, w) => anno.legend(move |(x, y)| {
            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(w))
        }),
        Swatch::Dashed(color, w) => anno.legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (8, 0)], color.stroke_width(w))
                + PathElement::new(vec![(12, 0), (20, 0)], color.stroke_width(w))
        }),
        Swatch::Marker(Marker::Circle, r, color) => {
            anno.legend(move |(x, y)| Circle::new((x + 10, y), r, color.filled()))
        }
        Swatch::Marker(Marker::Cross, r, color) => {
            anno.legend(move |(x, y)| cross!((x + 10, y), r, color.stroke_width(2)))
        }
        Swatch::Marker(Marker::Square, r, color) => {
            anno.legend(move |(x, y)| square!((x + 10, y), r, color.stroke_width(2)))
        }
        Swatch::Marker(Marker::Asterisk, r, color) => {
            anno.legend(move |(x, y)| asterisk!((x + 10, y), r, color.stroke_width(2)))
        }
        Swatch::Band(color) => anno.legend(move |(x, y)| {
            Rectangle::new(
                [(x, y - 5), (x + 20, y + 5)],
                color.mix(BAND_SWATCH_ALPHA).filled(),
            )
        }),
        Swatch::Shade => anno.legend(move |(x, y)| {
            Rectangle::new(
                [(x, y - 6), (x + 20, y + 6)],
                SHADE_.mix(SHADE_ALPHA).filled(),
            )
        }),
    };
}

/// Draw the legend of `chart` at `position`: labels on a translucent white box bordered in
/// grey.
pub(super) fn draw<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<()>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .label_font((FONT, LABEL_FONT))
        .background_style(WHITE.mix(0.85))
        .border_style(GREY_)
        .position(position)
        .draw()
        .map_err(pe)
}

/// Where the legend goes: the corner of the plot holding the fewest points (in axis
/// coordinates, with the axes' ranges and log flags).
pub(super) fn corner(
    points: &[(f64, f64)],
    x: (f64, f64, bool),
    y: (f64, f64, bool),
) -> SeriesLabelPosition {
    let unit = |v: f64, (lo, hi, log): (f64, f64, bool)| {
        if log {
            (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
        } else {
            (v - lo) / (hi - lo)
        }
    };
    // Upper right, upper left, lower right, lower left: the legend box covers about 45 % of
    // the width and 35 % of the height from its corner.
    let mut counts = [0usize; 4];
    for &(px, py) in points {
        let (u, v) = (unit(px, x), unit(py, y));
        let right = u > 0.55;
        let left = u < 0.45;
        let upper = v > 0.65;
        let lower = v < 0.35;
        counts[0] += usize::from(right && upper);
        counts[1] += usize::from(left && upper);
        counts[2] += usize::from(right && lower);
        counts[3] += usize::from(left && lower);
    }
    let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
    match best {
        0 => SeriesLabelPosition::UpperRight,
        1 => SeriesLabelPosition::UpperLeft,
        2 => SeriesLabelPosition::LowerRight,
        _ => SeriesLabelPosition::LowerLeft,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_legend_avoids_the_data() {
        let rising: Vec<(f64, f64)> = (0..20).map(|i| (i as f64, i as f64)).collect();
        let pos = corner(&rising, (0.0, 19.0, false), (0.0, 19.0, false));
        assert!(matches!(pos, SeriesLabelPosition::UpperLeft), "{pos:?}");
        let falling: Vec<(f64, f64)> = (0..20).map(|i| (i as f64, 10f64.powi(-i))).collect();
        let pos = corner(&falling, (0.0, 19.0, false), (1e-19, 1.0, true));
        assert!(matches!(pos, SeriesLabelPosition::UpperRight), "{pos:?}");
    }
}
