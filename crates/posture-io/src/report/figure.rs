//! The report's figures ([`posture_study::reproduce::Figure`]) as SVG, drawn with plotters in
//! the style of this crate's other figures ([`crate::figures`]): a bold title, a grid of
//! panels (`columns` per row), the caption wrapped under it.
//!
//! Each panel draws its series on linear or logarithmic axes (values that are not finite,
//! and values `<= 0` on a logarithmic axis, are skipped: a line is broken there), as solid
//! or dashed lines or as markers, in the colour of `PALETTE` given by the series' colour
//! index. A series' band (`low`, `high`) is a translucent fill under a line, or error bars
//! on markers. Reference lines are grey dashes with their label at the right end.
//! Categorical panels (`x_ticks`) label the given positions instead of numeric ticks. The
//! legend goes to the corner with the fewest points. A line of more than
//! [`crate::figures::MAX_DRAWN_POINTS`] points is drawn from its min/max envelope. A panel with nothing to draw shows its
//! note (or "no data").
//!
//! A figure that cannot be drawn as specified (no panels, no columns, series whose lengths
//! differ, a name that is not a file stem) is an [`IoError::Figure`] naming the figure; no
//! numerics here (every number drawn is the claim's).

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use posture_study::reproduce::{Figure, Panel, Series, SeriesStyle};

use crate::error::{IoError, Result};
use crate::figures::draw::{
    draw_legend, envelope, pe, range_of, FONT, GREY_, MAX_DRAWN_MAGNITUDE, PALETTE,
};

/// Pixels of one panel (width, height).
pub const PANEL_SIZE: (u32, u32) = (540, 380);
/// Most panels per row (wider figures do not fit a page).
pub const MAX_COLUMNS: usize = 6;
/// Most panels of one figure.
pub const MAX_PANELS: usize = 120;
/// Most bytes of a figure's name (it is a file stem).
pub const MAX_NAME_BYTES: usize = 100;

/// Height of the title band, px.
const HEADER_PX: u32 = 46;
/// Height of one caption line, px.
const CAPTION_LINE_PX: u32 = 19;
/// Font sizes (plotters' units; the SVG's `font-size` is these / 1.24).
const TITLE_FONT: f64 = 24.0;
const CAPTION_FONT: f64 = 16.0;
const PANEL_TITLE_FONT: f64 = 18.0;
const LABEL_FONT: f64 = 14.0;
const DESC_FONT: f64 = 15.0;
/// Mean advance of a sans-serif character as a fraction of the SVG font size (for wrapping;
/// no font metrics are available to the SVG backend).
const CHAR_WIDTH_EM: f64 = 0.55;
/// Most lines of a categorical tick label.
const MAX_TICK_LINES: usize = 3;
/// Light grid lines between two labelled ones (plotters' default of 10 crowds a panel).
const LIGHT_LINES: usize = 4;
/// Fill opacity of a band.
const BAND_ALPHA: f64 = 0.18;
/// Fraction of the data range added on either side of a linear axis (the rest of the crate's
/// 5 %), and the matching factor per side of a logarithmic one.
const LOG_PAD_FRACTION: f64 = 0.05;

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
/// `1 ..= MAX_PANELS` panels, every series with as many `y` (and `low`, `high`) as `x`, and
/// bands with both edges. The error names the figure, the panel and the series.
pub fn validate(fig: &Figure) -> Result<()> {
    let name = &fig.name;
    if !is_stem(name) {
        return Err(figure_error(
            name,
            format!(
                "the name must be 1 ..= {MAX_NAME_BYTES} letters, digits, `_` or `-` (it is the file stem)"
            ),
        ));
    }
    if !(1..=MAX_COLUMNS).contains(&fig.columns) {
        return Err(figure_error(
            name,
            format!("columns = {}, valid 1 ..= {MAX_COLUMNS}", fig.columns),
        ));
    }
    if fig.panels.is_empty() || fig.panels.len() > MAX_PANELS {
        return Err(figure_error(
            name,
            format!("{} panels, valid 1 ..= {MAX_PANELS}", fig.panels.len()),
        ));
    }
    for (i, p) in fig.panels.iter().enumerate() {
        let at = || format!("panel {} (`{}`)", i + 1, p.title);
        for (j, s) in p.series.iter().enumerate() {
            let series = || format!("{}, series {} (`{}`)", at(), j + 1, s.label);
            if s.x.len() != s.y.len() {
                return Err(figure_error(
                    name,
                    format!(
                        "{}: {} x values but {} y values",
                        series(),
                        s.x.len(),
                        s.y.len()
                    ),
                ));
            }
            match (&s.low, &s.high) {
                (None, None) => {}
                (Some(lo), Some(hi)) if lo.len() == s.x.len() && hi.len() == s.x.len() => {}
                (Some(lo), Some(hi)) => {
                    return Err(figure_error(
                        name,
                        format!(
                            "{}: band of {} low and {} high values for {} x values",
                            series(),
                            lo.len(),
                            hi.len(),
                            s.x.len()
                        ),
                    ))
                }
                _ => {
                    return Err(figure_error(
                        name,
                        format!("{}: a band needs both low and high", series()),
                    ))
                }
            }
        }
        if let Some((x, label)) = p.x_ticks.iter().find(|(x, _)| !x.is_finite()) {
            return Err(figure_error(
                name,
                format!("{}: tick `{label}` at x = {x}", at()),
            ));
        }
    }
    Ok(())
}

/// One figure as SVG text (see the module docs).
///
/// # Errors
/// [`IoError::Figure`] naming the figure, for a spec that [`validate`] refuses or values
/// beyond the drawable range.
pub fn render_figure(fig: &Figure) -> Result<String> {
    validate(fig)?;
    let cols = fig.columns.min(fig.panels.len());
    let rows = fig.panels.len().div_ceil(cols);
    let width = PANEL_SIZE.0 * cols as u32;
    let caption = wrap(
        &fig.caption,
        chars_fitting(f64::from(width) - 24.0, CAPTION_FONT),
        usize::MAX,
    );
    let grid_h = PANEL_SIZE.1 * rows as u32;
    let height = HEADER_PX + grid_h + CAPTION_LINE_PX * caption.len() as u32 + 14;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        let (top, rest) = root.split_vertically(HEADER_PX);
        top.draw(&Text::new(
            fig.title.clone(),
            (12, 10),
            (FONT, TITLE_FONT).into_font().style(FontStyle::Bold),
        ))
        .map_err(pe)?;
        let (grid, bottom) = rest.split_vertically(grid_h);
        for (k, line) in caption.iter().enumerate() {
            bottom
                .draw(&Text::new(
                    line.clone(),
                    (12, 6 + CAPTION_LINE_PX as i32 * k as i32),
                    (FONT, CAPTION_FONT)
                        .into_font()
                        .color(&RGBColor(70, 70, 70)),
                ))
                .map_err(pe)?;
        }
        let cells = grid.split_evenly((rows, cols));
        for (i, (cell, panel)) in cells.iter().zip(&fig.panels).enumerate() {
            draw_panel(cell, panel).map_err(|e| match e {
                IoError::Figure(m) => figure_error(
                    &fig.name,
                    format!("panel {} (`{}`): {m}", i + 1, panel.title),
                ),
                other => other,
            })?;
        }
        root.present().map_err(pe)?;
    }
    Ok(svg)
}

/// Characters of a font of plotters size `font` that fit in `px` pixels.
fn chars_fitting(px: f64, font: f64) -> usize {
    ((px / (CHAR_WIDTH_EM * font / 1.24)).floor() as usize).max(4)
}

/// `text` wrapped at spaces into lines of at most `width` characters (a longer word gets a
/// line of its own), at most `max_lines` (the last one cut with `…`).
fn wrap(text: &str, width: usize, max_lines: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for paragraph in text.lines() {
        let mut line = String::new();
        for word in paragraph.split_whitespace() {
            if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
                lines.push(std::mem::take(&mut line));
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(word);
        }
        if !line.is_empty() {
            lines.push(line);
        }
    }
    if lines.len() > max_lines {
        lines.truncate(max_lines);
        if let Some(last) = lines.last_mut() {
            *last = super::format::truncate(&format!("{last} …"), width);
            if !last.ends_with('…') {
                last.push('…');
            }
        }
    }
    lines
}

/// Whether `v` can be drawn on an axis (finite, and positive on a logarithmic one).
fn drawable(v: f64, log: bool) -> bool {
    v.is_finite() && (!log || v > 0.0)
}

/// A panel's drawable data: per series, the runs of consecutive drawable points, and of
/// drawable band points `(x, low, high)`.
struct Prepared {
    lines: Vec<Vec<Vec<(f64, f64)>>>,
    bands: Vec<Vec<Vec<(f64, f64, f64)>>>,
}

impl Prepared {
    fn of(p: &Panel) -> Self {
        let (xl, yl) = (p.x_log, p.y_log);
        let lines = p
            .series
            .iter()
            .map(|s| {
                runs(
                    s.x.iter()
                        .zip(&s.y)
                        .map(|(&x, &y)| (drawable(x, xl) && drawable(y, yl)).then_some((x, y))),
                )
            })
            .collect();
        let bands = p
            .series
            .iter()
            .map(|s| match (&s.low, &s.high) {
                (Some(lo), Some(hi)) => {
                    runs(s.x.iter().zip(lo.iter().zip(hi)).map(|(&x, (&l, &h))| {
                        (drawable(x, xl) && drawable(l, yl) && drawable(h, yl)).then_some((
                            x,
                            l.min(h),
                            l.max(h),
                        ))
                    }))
                }
                _ => Vec::new(),
            })
            .collect();
        Self { lines, bands }
    }

    fn has_data(&self) -> bool {
        self.lines.iter().flatten().any(|r| !r.is_empty())
            || self.bands.iter().flatten().any(|r| !r.is_empty())
    }

    /// Every point drawn, band edges included (for the legend's corner).
    fn points(&self) -> Vec<(f64, f64)> {
        let mut pts: Vec<(f64, f64)> = self.lines.iter().flatten().flatten().copied().collect();
        for &(x, l, h) in self.bands.iter().flatten().flatten() {
            pts.extend([(x, l), (x, h)]);
        }
        pts
    }

    /// Every drawn x and y (band edges included).
    fn values(&self) -> (Vec<f64>, Vec<f64>) {
        let (mut xs, mut ys) = (Vec::new(), Vec::new());
        for &(x, y) in self.lines.iter().flatten().flatten() {
            xs.push(x);
            ys.push(y);
        }
        for &(x, l, h) in self.bands.iter().flatten().flatten() {
            xs.push(x);
            ys.extend([l, h]);
        }
        (xs, ys)
    }
}

/// Consecutive `Some` items, as runs.
fn runs<T>(items: impl Iterator<Item = Option<T>>) -> Vec<Vec<T>> {
    let mut out: Vec<Vec<T>> = Vec::new();
    let mut cur: Vec<T> = Vec::new();
    for it in items {
        match it {
            Some(v) => cur.push(v),
            None if !cur.is_empty() => out.push(std::mem::take(&mut cur)),
            None => {}
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// The axis range over `values` (`what` names the axis in errors): padded as the crate's
/// other figures on a linear axis; on a logarithmic one, padded by the same fraction of
/// its decades (a factor of 2 either side of a single value).
fn axis_range(what: &str, values: &[f64], log: bool) -> Result<(f64, f64)> {
    if !log {
        return range_of(what, [values]);
    }
    let (lo, hi) = values
        .iter()
        .filter(|v| drawable(**v, true))
        .fold((f64::INFINITY, 0.0_f64), |(a, b), &v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return Ok((0.1, 10.0));
    }
    if hi > MAX_DRAWN_MAGNITUDE {
        return Err(IoError::Figure(format!(
            "{what}: values up to {hi:e} are beyond the drawable range {MAX_DRAWN_MAGNITUDE:e}"
        )));
    }
    if hi <= lo * (1.0 + 1e-9) {
        return Ok((lo / 2.0, hi * 2.0));
    }
    let pad = (hi / lo).powf(LOG_PAD_FRACTION);
    Ok((lo / pad, hi * pad))
}

/// Where the legend goes: the corner of the plot holding the fewest points (`lines` in
/// axis coordinates, with the axes' ranges and log flags).
fn legend_corner(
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

/// A line's points, as the min/max envelope of the crate's other figures when there are more
/// than [`crate::figures::MAX_DRAWN_POINTS`] (every extreme kept, the file stays small).
fn thinned(run: &[(f64, f64)]) -> Vec<(f64, f64)> {
    if run.len() <= crate::figures::MAX_DRAWN_POINTS {
        return run.to_vec();
    }
    let (xs, ys): (Vec<f64>, Vec<f64>) = run.iter().copied().unzip();
    envelope(&xs, &ys)
}

fn color_of(s: &Series) -> RGBColor {
    PALETTE[s.color % PALETTE.len()]
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<()> {
    let prep = Prepared::of(p);
    if !prep.has_data() {
        return empty_panel(area, p);
    }
    let (mut xs, mut ys) = prep.values();
    let ticks: Vec<(f64, &str)> = p
        .x_ticks
        .iter()
        .filter(|(x, _)| drawable(*x, p.x_log))
        .map(|(x, l)| (*x, l.as_str()))
        .collect();
    let categorical = !ticks.is_empty();
    xs.extend(ticks.iter().map(|t| t.0));
    ys.extend(
        p.hlines
            .iter()
            .map(|h| h.y)
            .filter(|&y| drawable(y, p.y_log)),
    );
    let (x0, x1) = if categorical && !p.x_log {
        // Half a category's width beyond the first and last.
        let mut pos: Vec<f64> = ticks.iter().map(|t| t.0).collect();
        pos.sort_by(f64::total_cmp);
        pos.dedup();
        let gap = pos
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        let half = if gap.is_finite() { gap / 2.0 } else { 0.5 };
        let (lo, hi) = xs
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        // (range_of only for its check of the magnitudes.)
        range_of("x", [&[lo, hi][..]])?;
        (lo - half, hi + half)
    } else {
        axis_range("x", &xs, p.x_log)?
    };
    let (y0, y1) = axis_range("y", &ys, p.y_log)?;
    let points = prep.points();
    let ctx = PanelCtx {
        p,
        prep: &prep,
        ticks: &ticks,
        x: (x0, x1),
        y: (y0, y1),
        points: &points,
    };
    match (p.x_log, p.y_log) {
        (false, false) => chart_panel(area, &ctx, x0..x1, y0..y1),
        (true, false) => chart_panel(area, &ctx, (x0..x1).log_scale(), y0..y1),
        (false, true) => chart_panel(area, &ctx, x0..x1, (y0..y1).log_scale()),
        (true, true) => chart_panel(area, &ctx, (x0..x1).log_scale(), (y0..y1).log_scale()),
    }
}

/// A panel without data: its title and note in a light frame.
fn empty_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<()> {
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    area.draw(&Rectangle::new(
        [(12, 34), (w - 12, h - 12)],
        RGBColor(200, 200, 200).stroke_width(1),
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
    let lines = wrap(note, chars_fitting(f64::from(w) - 60.0, 17.0), 6);
    let n = lines.len() as i32;
    for (k, line) in lines.into_iter().enumerate() {
        area.draw(&Text::new(
            line,
            (w / 2, h / 2 - 10 * n + 20 * k as i32),
            (FONT, 17.0)
                .into_font()
                .color(&GREY_)
                .pos(Pos::new(HPos::Center, VPos::Top)),
        ))
        .map_err(pe)?;
    }
    Ok(())
}

struct PanelCtx<'a> {
    p: &'a Panel,
    prep: &'a Prepared,
    ticks: &'a [(f64, &'a str)],
    x: (f64, f64),
    y: (f64, f64),
    /// Every point drawn (for the legend's corner).
    points: &'a [(f64, f64)],
}

/// How a panel's categorical tick labels are drawn.
enum TickLayout {
    /// Numeric ticks (no `x_ticks`).
    None,
    /// Horizontal, each wrapped into lines.
    Wrapped(Vec<(f64, Vec<String>)>),
    /// Upright (turned a quarter), cut to [`MAX_UPRIGHT_CHARS`]; every k-th when crowded.
    Upright(Vec<(f64, String)>),
}

/// Longest upright tick label, characters (the rest is cut with `…`).
const MAX_UPRIGHT_CHARS: usize = 24;
/// Least room between two upright labels, px (about a line of the label font).
const UPRIGHT_GAP_PX: f64 = 12.0;

fn tick_layout(c: &PanelCtx<'_>, plot_w: f64) -> TickLayout {
    if c.ticks.is_empty() {
        return TickLayout::None;
    }
    let unit = |v: f64| {
        if c.p.x_log {
            (v.ln() - c.x.0.ln()) / (c.x.1.ln() - c.x.0.ln())
        } else {
            (v - c.x.0) / (c.x.1 - c.x.0)
        }
    };
    let mut ticks: Vec<(f64, &str)> = c.ticks.to_vec();
    ticks.sort_by(|a, b| a.0.total_cmp(&b.0));
    let gap_px = ticks
        .windows(2)
        .map(|w| unit(w[1].0) - unit(w[0].0))
        .fold(1.0_f64, f64::min)
        * plot_w;
    let width = chars_fitting(gap_px - 4.0, LABEL_FONT);
    let longest_word = ticks
        .iter()
        .flat_map(|t| t.1.split_whitespace())
        .map(|w| w.chars().count())
        .max()
        .unwrap_or(0);
    let lines = ticks
        .iter()
        .map(|t| wrap(t.1, width, usize::MAX).len())
        .max()
        .unwrap_or(1);
    if longest_word <= width && lines <= MAX_TICK_LINES {
        return TickLayout::Wrapped(
            ticks
                .iter()
                .map(|(x, l)| (*x, wrap(l, width, MAX_TICK_LINES)))
                .collect(),
        );
    }
    let every = (UPRIGHT_GAP_PX / gap_px.max(1e-9)).ceil().max(1.0) as usize;
    TickLayout::Upright(
        ticks
            .iter()
            .step_by(every)
            .map(|(x, l)| (*x, super::format::truncate(l, MAX_UPRIGHT_CHARS)))
            .collect(),
    )
}

/// Pixels left of the plot for the y tick labels and the y axis description.
const Y_LABEL_AREA_PX: u32 = 80;
/// Margin around a panel's chart, px.
const PANEL_MARGIN_PX: u32 = 10;

/// An axis tick's number: at most 4 significant digits, trailing zeros dropped, and
/// e-notation for very small or large magnitudes (`1e-7`, not `1.0000000000001e-7`, which is
/// what a log axis's computed ticks print as otherwise).
pub fn tick_label(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v == 0.0 { "0".into() } else { String::new() };
    }
    let trim = |t: String| {
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    };
    let mag = v.abs().log10().floor() as i32;
    if !(-3..5).contains(&mag) {
        let t = format!("{v:.3e}");
        let (m, e) = t.split_once('e').unwrap_or((&t, "0"));
        return format!("{}e{e}", trim(m.to_string()));
    }
    let decimals = (3 - mag).max(0) as usize;
    trim(format!("{v:.decimals$}"))
}

fn chart_panel<DB, X, Y>(
    area: &DrawingArea<DB, Shift>,
    c: &PanelCtx<'_>,
    xr: X,
    yr: Y,
) -> Result<()>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let p = c.p;
    let (w, _) = area.dim_in_pixel();
    // Categorical tick labels: wrapped to the room between two ticks, or turned upright when
    // a word does not fit (every k-th label when even upright ones would overlap).
    let plot_w = f64::from(w) - f64::from(Y_LABEL_AREA_PX + 2 * PANEL_MARGIN_PX);
    let ticks = tick_layout(c, plot_w);
    let x_area = match &ticks {
        TickLayout::None => 44,
        TickLayout::Wrapped(t) => 26 + 15 * t.iter().map(|t| t.1.len()).max().unwrap_or(1) as u32,
        TickLayout::Upright(t) => {
            let longest = t.iter().map(|t| t.1.chars().count()).max().unwrap_or(1);
            30 + (longest as f64 * CHAR_WIDTH_EM * LABEL_FONT / 1.24).ceil() as u32
        }
    };
    let mut chart = ChartBuilder::on(area)
        .caption(p.title.clone(), (FONT, PANEL_TITLE_FONT))
        .margin(PANEL_MARGIN_PX)
        .x_label_area_size(x_area)
        .y_label_area_size(Y_LABEL_AREA_PX)
        .build_cartesian_2d(xr, yr)
        .map_err(pe)?;
    {
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(p.x_label.clone())
            .y_desc(p.y_label.clone())
            .x_label_formatter(&|v| tick_label(*v))
            .y_label_formatter(&|v| tick_label(*v))
            .label_style((FONT, LABEL_FONT))
            .axis_desc_style((FONT, DESC_FONT))
            .light_line_style(RGBColor(238, 238, 238))
            .max_light_lines(LIGHT_LINES);
        if !c.ticks.is_empty() {
            mesh.disable_x_mesh().x_labels(0);
        }
        mesh.draw().map_err(pe)?;
    }
    let (x0, x1) = c.x;
    // Bands first (behind everything); a band is in the legend when its series has no line.
    let mut any_label = false;
    for ((s, bands), lines) in p.series.iter().zip(&c.prep.bands).zip(&c.prep.lines) {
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
                    anno.label(s.label.clone()).legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 20, y + 5)], color.mix(0.35).filled())
                    });
                }
            }
        }
    }
    // Reference lines, labelled at their right end.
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
                        .color(&RGBColor(90, 90, 90))
                        .pos(Pos::new(HPos::Right, VPos::Bottom)),
                ))
                .map_err(pe)?;
        }
    }
    // The series.
    for (s, lines) in p.series.iter().zip(&c.prep.lines) {
        let color = color_of(s);
        let style = color.stroke_width(2);
        let mut labelled = s.label.is_empty();
        for run in lines {
            let anno = match s.style {
                SeriesStyle::Points => chart
                    .draw_series(run.iter().map(|&pt| Circle::new(pt, 4, color.filled())))
                    .map_err(pe)?,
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
                let anno = anno.label(s.label.clone());
                match s.style {
                    SeriesStyle::Points => {
                        anno.legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()))
                    }
                    SeriesStyle::Line => anno.legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    }),
                    SeriesStyle::Dashed => anno.legend(move |(x, y)| {
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (8, 0)], color.stroke_width(2))
                            + PathElement::new(vec![(12, 0), (20, 0)], color.stroke_width(2))
                    }),
                };
            }
        }
    }
    // Categorical tick labels under the plot.
    let base = area.get_base_pixel();
    let (x_px, _) = chart.plotting_area().get_pixel_range();
    let at = |x: f64| {
        let (px, py) = chart.backend_coord(&(x, c.y.0));
        (x_px.contains(&px) || px == x_px.end).then_some((px - base.0, py - base.1))
    };
    let tick_mark = |(px, py): (i32, i32)| {
        area.draw(&PathElement::new(
            vec![(px, py), (px, py + 5)],
            BLACK.stroke_width(1),
        ))
        .map_err(pe)
    };
    match &ticks {
        TickLayout::None => {}
        TickLayout::Wrapped(t) => {
            for (x, lines) in t {
                let Some((px, py)) = at(*x) else { continue };
                tick_mark((px, py))?;
                for (k, line) in lines.iter().enumerate() {
                    area.draw(&Text::new(
                        line.clone(),
                        (px, py + 8 + 15 * k as i32),
                        (FONT, LABEL_FONT)
                            .into_font()
                            .color(&BLACK)
                            .pos(Pos::new(HPos::Center, VPos::Top)),
                    ))
                    .map_err(pe)?;
                }
            }
        }
        TickLayout::Upright(t) => {
            for (x, label) in t {
                let Some((px, py)) = at(*x) else { continue };
                tick_mark((px, py))?;
                area.draw(&Text::new(
                    label.clone(),
                    (px, py + 8),
                    (FONT, LABEL_FONT)
                        .into_font()
                        .transform(FontTransform::Rotate270)
                        .color(&BLACK)
                        .pos(Pos::new(HPos::Right, VPos::Center)),
                ))
                .map_err(pe)?;
            }
        }
    }
    if any_label {
        let corner = legend_corner(c.points, (c.x.0, c.x.1, p.x_log), (c.y.0, c.y.1, p.y_log));
        draw_legend(&mut chart, corner, LABEL_FONT, GREY_)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(1.000_000_000_000_1e-7), "1e-7");
        assert_eq!(tick_label(1e-11), "1e-11");
        assert_eq!(tick_label(10.0), "10");
        assert_eq!(tick_label(0.01), "0.01");
        assert_eq!(tick_label(100000.0), "1e5");
        assert_eq!(tick_label(2.5), "2.5");
        assert_eq!(tick_label(-40.0), "-40");
        assert_eq!(tick_label(0.0), "0");
    }

    #[test]
    fn wrapping_and_runs() {
        let w = wrap("one two three four five", 9, 10);
        assert_eq!(w, ["one two", "three", "four five"]);
        let cut = wrap("one two three four five", 9, 2);
        assert_eq!(cut.len(), 2);
        assert!(cut[1].ends_with('…'));
        let r = runs([Some(1), None, Some(2), Some(3), None].into_iter());
        assert_eq!(r, vec![vec![1], vec![2, 3]]);
    }

    #[test]
    fn the_legend_avoids_the_data() {
        let rising: Vec<(f64, f64)> = (0..20).map(|i| (i as f64, i as f64)).collect();
        let pos = legend_corner(&rising, (0.0, 19.0, false), (0.0, 19.0, false));
        assert!(matches!(pos, SeriesLabelPosition::UpperLeft), "{pos:?}");
        let falling: Vec<(f64, f64)> = (0..20).map(|i| (i as f64, 10f64.powi(-i))).collect();
        let pos = legend_corner(&falling, (0.0, 19.0, false), (1e-19, 1.0, true));
        assert!(matches!(pos, SeriesLabelPosition::UpperRight), "{pos:?}");
    }

    #[test]
    fn log_ranges_skip_non_positive_values() {
        let (lo, hi) = axis_range("y", &[-1.0, 0.0, 0.1, 10.0], true).unwrap();
        assert!(lo > 0.0 && lo < 0.1 && hi > 10.0);
        let (lo, hi) = axis_range("y", &[5.0], true).unwrap();
        assert!(lo < 5.0 && hi > 5.0);
        assert!(axis_range("y", &[1e20], true).is_err());
    }
}
