//! One panel: its ranges, its chart (title, mesh, data, categorical ticks, legend), or its
//! note in a light frame when it has nothing to draw.

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use posture_study::reproduce::figure::Panel;

use super::axes::{self, TickLayout};
use super::prepare::{drawable, Prepared};
use super::style::{FONT, FRAME_GREY, GREY_, NOTE_FONT, PANEL_TITLE_FONT};
use super::text::{chars_fitting, wrap};
use super::{legend, pe, series};
use crate::error::Result;

/// Pixels left of the plot for the y tick labels and the y axis description.
const Y_LABEL_AREA_PX: u32 = 80;
/// Margin around a panel's chart, px.
const PANEL_MARGIN_PX: u32 = 10;

/// Draw panel `p` into `area`.
pub(super) fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<()> {
    let prep = Prepared::of(p);
    if !prep.has_data() {
        return empty(area, p);
    }
    let (mut xs, mut ys) = prep.values();
    let ticks: Vec<(f64, &str)> = p
        .x_ticks
        .iter()
        .filter(|(x, _)| drawable(*x, p.x_log))
        .map(|(x, l)| (*x, l.as_str()))
        .collect();
    let categorical = !ticks.is_empty();
    let positions: Vec<f64> = ticks.iter().map(|t| t.0).collect();
    xs.extend(&positions);
    ys.extend(
        p.hlines
            .iter()
            .map(|h| h.y)
            .filter(|&y| drawable(y, p.y_log)),
    );
    let (mut x, mut y) = axes::panel_ranges(p, xs, ys, categorical, &positions)?;
    if p.equal_aspect {
        // Measure the plotting area (validate keeps these panels numeric and linear).
        let probe = builder(area, p, axes::X_LABEL_AREA_PX)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)
            .map_err(pe)?;
        let (w, h) = probe.plotting_area().dim_in_pixel();
        (x, y) = axes::equal_aspect(x, y, (f64::from(w.max(1)), f64::from(h.max(1))));
    }
    let points = prep.points();
    let ctx = Ctx {
        p,
        prep: &prep,
        ticks: &ticks,
        x,
        y,
        points: &points,
    };
    let ((x0, x1), (y0, y1)) = (x, y);
    match (p.x_log, p.y_log) {
        (false, false) => chart(area, &ctx, x0..x1, y0..y1),
        (true, false) => chart(area, &ctx, (x0..x1).log_scale(), y0..y1),
        (false, true) => chart(area, &ctx, x0..x1, (y0..y1).log_scale()),
        (true, true) => chart(area, &ctx, (x0..x1).log_scale(), (y0..y1).log_scale()),
    }
}

/// A panel without data: its title and note (or "no data") in a light frame.
fn empty<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<()> {
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    area.draw(&Rectangle::new(
        [(12, 34), (w - 12, h - 12)],
        FRAME_GREY.stroke_width(1),
    ))
    .map_err(pe)?;
    area.draw(&Text::new(
        p.title.clone(),
        (w / 2, 10),
        (FONT, PANEL_TITLE_FONT)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top)),
    ))
    .map_err(pe)?;
    let note = if p.note.is_empty() {
        "no data"
    } else {
        p.note.as_str()
    };
    let lines = wrap(note, chars_fitting(f64::from(w) - 60.0, NOTE_FONT), 6);
    let n = lines.len() as i32;
    for (k, line) in lines.into_iter().enumerate() {
        area.draw(&Text::new(
            line,
            (w / 2, h / 2 - 10 * n + 20 * k as i32),
            (FONT, NOTE_FONT)
                .into_font()
                .color(&GREY_)
                .pos(Pos::new(HPos::Center, VPos::Top)),
        ))
        .map_err(pe)?;
    }
    Ok(())
}

/// What [`chart`] draws.
struct Ctx<'a> {
    p: &'a Panel,
    prep: &'a Prepared,
    ticks: &'a [(f64, &'a str)],
    x: (f64, f64),
    y: (f64, f64),
    /// Every point drawn (for the legend's corner).
    points: &'a [(f64, f64)],
}

/// The chart of panel `p` in `area`, with `x_area` px under the plot for the x labels.
fn builder<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    p: &Panel,
    x_area: u32,
) -> ChartBuilder<'a, 'b, DB> {
    let mut b = ChartBuilder::on(area);
    b.caption(p.title.clone(), (FONT, PANEL_TITLE_FONT))
        .margin(PANEL_MARGIN_PX)
        .x_label_area_size(x_area)
        .y_label_area_size(Y_LABEL_AREA_PX);
    b
}

fn chart<DB, X, Y>(area: &DrawingArea<DB, Shift>, c: &Ctx<'_>, xr: X, yr: Y) -> Result<()>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let p = c.p;
    let (w, _) = area.dim_in_pixel();
    let plot_w = f64::from(w) - f64::from(Y_LABEL_AREA_PX + 2 * PANEL_MARGIN_PX);
    let ticks = TickLayout::of(c.ticks, c.x, p.x_log, plot_w);
    let mut chart = builder(area, p, ticks.area_px())
        .build_cartesian_2d(xr, yr)
        .map_err(pe)?;
    axes::draw_mesh(&mut chart, p, !c.ticks.is_empty(), (c.x, c.y))?;
    // Back to front: shaded intervals, bands, reference lines, the series.
    let mut any_label = series::shades(&mut chart, p, c.x, c.y)?;
    any_label |= series::bands(&mut chart, p, c.prep)?;
    series::reference_lines(&mut chart, p, c.x)?;
    any_label |= series::lines(&mut chart, p, c.prep)?;
    ticks.draw(area, &chart, c.y.0)?;
    if any_label {
        let position = legend::corner(c.points, (c.x.0, c.x.1, p.x_log), (c.y.0, c.y.1, p.y_log));
        legend::draw(&mut chart, position)?;
    }
    Ok(())
}
