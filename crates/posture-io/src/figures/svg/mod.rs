//! The one SVG renderer of the crate: every figure, the reproduction report's and those of
//! runs, recordings, fits, pole maps and sweeps, is a declarative [`Figure`] (with its
//! [`Layout`]) drawn here with plotters' SVG backend (no system fonts or libraries).
//!
//! A figure is a bold title (with a grey subtitle when its layout gives one), a grid of
//! panels (`columns` per row; a panel may span rows) and the caption wrapped under it.
//! Each panel draws its series on linear or logarithmic axes (values that are not finite,
//! and values `<= 0` on a logarithmic axis, are skipped: a line is broken there), as solid
//! or dashed lines of a given width, closed outlines, or markers (circles, crosses, squares,
//! asterisks), in the colour of the palette given by the series' colour index or its own
//! RGB. A series' band (`low`, `high`) is a translucent fill under a line, or error bars on
//! markers. Shaded x intervals lie behind the data; reference lines are grey dashes with
//! their label at the right end. An axis reaches the data padded by 5 % unless the panel
//! fixes its ends; an equal-aspect panel widens one range so that a unit takes as many
//! pixels on both axes. Categorical panels (`x_ticks`) label the given positions instead of
//! numeric ticks. The legend goes to the corner with the fewest points. A line of more than
//! [`MAX_DRAWN_POINTS`] points is drawn thinned ([`prepare`]: the min/max envelope of a time
//! course, every k-th point of a path in a plane). A panel with nothing to draw shows its
//! note (or "no data").
//!
//! The jobs are split by file: [`layout`] (the page and the grid), `panel` (one panel),
//! [`axes`] (ranges, mesh, tick labels), [`prepare`] (the drawable points and thinning),
//! `series` (drawing the data), `legend` (swatches and the corner), `markers` (cross,
//! square, asterisk), `text` (fitting and wrapping) and `style` (fonts, colours).
//!
//! A figure that cannot be drawn as specified (no panels, no columns, series whose lengths
//! differ, a name that is not a file stem, ...) is an [`IoError::Figure`] naming the figure;
//! no numerics here (every number drawn is the figure's).

#[macro_use]
mod markers;
pub mod axes;
pub mod layout;
mod legend;
mod panel;
pub mod prepare;
mod series;
mod style;
mod text;

use plotters::coord::cartesian::Cartesian2d;
use plotters::prelude::ChartContext;
use posture_study::reproduce::figure::{Figure, Layout, SeriesStyle};

use crate::error::{IoError, Result};

pub use axes::{tick_label, MAX_DRAWN_MAGNITUDE};
pub use layout::PANEL_SIZE;
pub use prepare::{envelope, MAX_DRAWN_POINTS};

/// A chart of a panel.
type Chart<'a, DB, X, Y> = ChartContext<'a, DB, Cartesian2d<X, Y>>;

/// Most panels per row (wider figures do not fit a page).
pub const MAX_COLUMNS: usize = 6;
/// Most panels of one figure.
pub const MAX_PANELS: usize = 120;
/// Most bytes of a figure's name (it is a file stem).
pub const MAX_NAME_BYTES: usize = 100;
/// Most rows a panel spans.
pub const MAX_ROW_SPAN: usize = 6;
/// Least and most pixels of a layout's panel, either way.
pub const PANEL_PX_RANGE: (u32, u32) = (100, 4000);
/// Widest stroke of a line, px.
pub const MAX_WIDTH_PX: u32 = 12;
/// Largest marker radius, px.
pub const MAX_SIZE_PX: u32 = 20;

/// A drawing error (plotters') as an [`IoError::Figure`].
pub(crate) fn pe<E: std::fmt::Display>(e: E) -> IoError {
    IoError::Figure(e.to_string())
}

fn figure_error(name: &str, what: impl std::fmt::Display) -> IoError {
    IoError::Figure(format!("figure `{name}`: {what}"))
}

/// Whether `name` is a figure's file stem: 1 ..= [`MAX_NAME_BYTES`] ASCII letters, digits,
/// `_` or `-` (so it is safe in a path and a link).
pub fn is_stem(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= MAX_NAME_BYTES
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// Check that `fig` can be drawn: a file-stem name, `1 ..= MAX_COLUMNS` columns,
/// `1 ..= MAX_PANELS` panels, every series with as many `y` (and `low`, `high`) as `x`,
/// bands with both edges, a line width of `1 ..= MAX_WIDTH_PX` and a marker radius of
/// `1 ..= MAX_SIZE_PX` px, finite tick positions and
/// shaded intervals, fixed axis ends that are finite, increasing (and positive on a
/// logarithmic axis), equal aspect only on linear numeric axes, and row spans of at most
/// [`MAX_ROW_SPAN`]. The error names the figure, the panel and the series.
pub fn validate(fig: &Figure) -> Result<()> {
    let name = &fig.name;
    let fail = |what: String| Err(figure_error(name, what));
    if !is_stem(name) {
        return fail(format!(
            "the name must be 1 ..= {MAX_NAME_BYTES} letters, digits, `_` or `-` (it is the file stem)"
        ));
    }
    if !(1..=MAX_COLUMNS).contains(&fig.columns) {
        return fail(format!(
            "columns = {}, valid 1 ..= {MAX_COLUMNS}",
            fig.columns
        ));
    }
    if fig.panels.is_empty() || fig.panels.len() > MAX_PANELS {
        return fail(format!(
            "{} panels, valid 1 ..= {MAX_PANELS}",
            fig.panels.len()
        ));
    }
    for (i, p) in fig.panels.iter().enumerate() {
        let at = || format!("panel {} (`{}`)", i + 1, p.title);
        for (j, s) in p.series.iter().enumerate() {
            let series = || format!("{}, series {} (`{}`)", at(), j + 1, s.label);
            if s.x.len() != s.y.len() {
                return fail(format!(
                    "{}: {} x values but {} y values",
                    series(),
                    s.x.len(),
                    s.y.len()
                ));
            }
            match (&s.low, &s.high) {
                (None, None) => {}
                (Some(lo), Some(hi)) if lo.len() == s.x.len() && hi.len() == s.x.len() => {}
                (Some(lo), Some(hi)) => {
                    return fail(format!(
                        "{}: band of {} low and {} high values for {} x values",
                        series(),
                        lo.len(),
                        hi.len(),
                        s.x.len()
                    ))
                }
                _ => return fail(format!("{}: a band needs both low and high", series())),
            }
            if let Some(w) = s.width_px.filter(|w| !(1..=MAX_WIDTH_PX).contains(w)) {
                return fail(format!(
                    "{}: width {w} px, valid 1 ..= {MAX_WIDTH_PX}",
                    series()
                ));
            }
            if let Some(r) = s.size_px.filter(|r| !(1..=MAX_SIZE_PX).contains(r)) {
                return fail(format!(
                    "{}: marker radius {r} px, valid 1 ..= {MAX_SIZE_PX}",
                    series()
                ));
            }
            if s.closed && s.style == SeriesStyle::Points {
                return fail(format!("{}: markers cannot be a closed outline", series()));
            }
        }
        if let Some((x, label)) = p.x_ticks.iter().find(|(x, _)| !x.is_finite()) {
            return fail(format!("{}: tick `{label}` at x = {x}", at()));
        }
        if let Some(s) = p
            .shades
            .iter()
            .find(|s| !(s.from.is_finite() && s.to.is_finite() && s.from <= s.to))
        {
            return fail(format!(
                "{}: shaded interval [{}, {}] (finite, from <= to)",
                at(),
                s.from,
                s.to
            ));
        }
        for (axis, b, log) in [("x", p.x_bounds, p.x_log), ("y", p.y_bounds, p.y_log)] {
            let ends = [b.min, b.max];
            if let Some(v) = ends
                .iter()
                .flatten()
                .find(|v| !v.is_finite() || (log && **v <= 0.0))
            {
                return fail(format!(
                    "{}: fixed {axis} end {v} (finite{})",
                    at(),
                    if log { ", > 0 on a log axis" } else { "" }
                ));
            }
            if let (Some(lo), Some(hi)) = (b.min, b.max) {
                if lo >= hi {
                    return fail(format!(
                        "{}: fixed {axis} range [{lo}, {hi}] is empty",
                        at()
                    ));
                }
            }
        }
        if p.equal_aspect && (p.x_log || p.y_log || !p.x_ticks.is_empty()) {
            return fail(format!(
                "{}: equal aspect needs linear numeric axes (no log axis, no x_ticks)",
                at()
            ));
        }
        if p.row_span > MAX_ROW_SPAN {
            return fail(format!(
                "{}: spans {} rows, valid 0 ..= {MAX_ROW_SPAN}",
                at(),
                p.row_span
            ));
        }
    }
    Ok(())
}

/// Check that `layout` can frame a figure: panels of [`PANEL_PX_RANGE`] pixels either way.
fn validate_layout(name: &str, layout: &Layout) -> Result<()> {
    let (lo, hi) = PANEL_PX_RANGE;
    match layout.panel_px {
        Some((w, h)) if !((lo..=hi).contains(&w) && (lo..=hi).contains(&h)) => Err(figure_error(
            name,
            format!("panels of {w} x {h} px, valid {lo} ..= {hi} either way"),
        )),
        _ => Ok(()),
    }
}

/// One figure of the reproduction report as SVG text: [`render`] with the default layout.
///
/// # Errors
/// As [`render`].
pub fn render_figure(fig: &Figure) -> Result<String> {
    render(fig, &Layout::default())
}

/// One figure as SVG text, framed by `layout` (see the module docs).
///
/// # Errors
/// [`IoError::Figure`] naming the figure, for a figure that [`validate`] refuses, a layout
/// out of range, or values beyond the drawable range ([`MAX_DRAWN_MAGNITUDE`]).
pub fn render(fig: &Figure, layout: &Layout) -> Result<String> {
    validate(fig)?;
    validate_layout(&fig.name, layout)?;
    layout::page(fig, layout)
}
