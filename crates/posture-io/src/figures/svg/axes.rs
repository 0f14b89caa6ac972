//! Axes: their ranges (padded from the data, fixed ends, equal aspect), the mesh with its
//! numeric tick labels, and categorical tick labels (wrapped or upright).

use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use posture_study::reproduce::figure::{Bounds, Panel};

use super::prepare::drawable;
use super::style::{DESC_FONT, FONT, LABEL_FONT, LIGHT_GRID};
use super::text::{chars_fitting, px_of_chars, wrap};
use super::{pe, Chart};
use crate::error::{IoError, Result};
use crate::report::format::truncate;

/// Largest magnitude of a value a figure draws (degrees, mm, N m, mm²): far beyond anything
/// a standing body produces, and small enough that the padded axis range and its tick marks
/// stay finite. A series with larger values is refused with a message naming it (an axis
/// padded to infinity would never finish its ticks).
pub const MAX_DRAWN_MAGNITUDE: f64 = 1e12;

/// Fraction of the data range added on either side of a linear axis, and of its decades on
/// a logarithmic one.
const PAD_FRACTION: f64 = 0.05;
/// Light grid lines between two labelled ones (plotters' default of 10 crowds a panel).
const LIGHT_LINES: usize = 4;
/// Most lines of a categorical tick label.
const MAX_TICK_LINES: usize = 3;
/// Longest upright tick label, characters (the rest is cut with `…`).
const MAX_UPRIGHT_CHARS: usize = 24;
/// Least room between two upright labels, px (about a line of the label font).
const UPRIGHT_GAP_PX: f64 = 12.0;
/// Height of the x label area with numeric ticks, px.
pub(super) const X_LABEL_AREA_PX: u32 = 44;

/// Axis range covering all finite values, padded by 5 % (1 unit either side if flat).
/// Non-finite values are skipped; values beyond [`MAX_DRAWN_MAGNITUDE`] are an error naming
/// `what`.
pub(super) fn range_of<'a>(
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
        PAD_FRACTION * (hi - lo)
    } else {
        lo.abs().max(1.0) * 0.05
    };
    Ok((lo - pad, hi + pad))
}

/// The axis range over `values` (`what` names the axis in errors): padded by 5 % on a linear
/// axis; on a logarithmic one, padded by the same fraction of its decades (a factor of 2
/// either side of a single value).
pub(super) fn axis_range(what: &str, values: &[f64], log: bool) -> Result<(f64, f64)> {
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
    let pad = (hi / lo).powf(PAD_FRACTION);
    Ok((lo / pad, hi * pad))
}

/// The x and y ranges of panel `p` drawing the values `xs`, `ys` (its data, tick positions
/// and reference lines): the data's padded range, with the ends the panel fixes. A
/// categorical axis reaches half a category beyond its first and last.
pub(super) fn panel_ranges(
    p: &Panel,
    mut xs: Vec<f64>,
    mut ys: Vec<f64>,
    categorical: bool,
    tick_positions: &[f64],
) -> Result<((f64, f64), (f64, f64))> {
    xs.extend(p.x_bounds.min.into_iter().chain(p.x_bounds.max));
    ys.extend(p.y_bounds.min.into_iter().chain(p.y_bounds.max));
    let x = if categorical && !p.x_log {
        let mut pos = tick_positions.to_vec();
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
    let y = axis_range("y", &ys, p.y_log)?;
    Ok((fixed(x, p.x_bounds), fixed(y, p.y_bounds)))
}

/// `range` with the ends that `bounds` fixes.
fn fixed((lo, hi): (f64, f64), bounds: Bounds) -> (f64, f64) {
    (bounds.min.unwrap_or(lo), bounds.max.unwrap_or(hi))
}

/// Ranges widened about their centres so that a unit takes as many pixels on both axes of a
/// plotting area of `plot_px` pixels (an ellipse keeps its shape).
pub(super) fn equal_aspect(
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    (pw, ph): (f64, f64),
) -> ((f64, f64), (f64, f64)) {
    let per_px = ((x1 - x0) / pw).max((y1 - y0) / ph);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hx, hy) = (0.5 * per_px * pw, 0.5 * per_px * ph);
    ((cx - hx, cx + hx), (cy - hy, cy + hy))
}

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

/// A tick at `v` on a linear axis spanning `range`: 0 where it is 0 but for rounding
/// (plotters' ticks are sums of steps, `-2.22e-16` for the 0 of -1 .. 1).
fn snapped(v: f64, (lo, hi): (f64, f64)) -> f64 {
    if v.abs() <= 1e-12 * (hi - lo).abs() {
        0.0
    } else {
        v
    }
}

/// Draw the mesh of `chart` over the axis ranges `x`, `y`: light grid lines, numeric tick
/// labels ([`tick_label`], a linear axis' rounded zero as 0) and the axes' descriptions; no
/// numeric x labels on a categorical axis.
pub(super) fn draw_mesh<DB, X, Y>(
    chart: &mut Chart<'_, DB, X, Y>,
    p: &Panel,
    categorical: bool,
    (x, y): ((f64, f64), (f64, f64)),
) -> Result<()>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let label =
        |v: f64, range: (f64, f64), log: bool| tick_label(if log { v } else { snapped(v, range) });
    let x_label = |v: &f64| label(*v, x, p.x_log);
    let y_label = |v: &f64| label(*v, y, p.y_log);
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(p.x_label.clone())
        .y_desc(p.y_label.clone())
        .x_label_formatter(&x_label)
        .y_label_formatter(&y_label)
        .label_style((FONT, LABEL_FONT))
        .axis_desc_style((FONT, DESC_FONT))
        .light_line_style(LIGHT_GRID)
        .max_light_lines(LIGHT_LINES);
    if categorical {
        mesh.disable_x_mesh().x_labels(0);
    }
    mesh.draw().map_err(pe)
}

/// How a panel's categorical tick labels are drawn.
pub(super) enum TickLayout {
    /// Numeric ticks (no `x_ticks`).
    None,
    /// Horizontal, each wrapped into lines.
    Wrapped(Vec<(f64, Vec<String>)>),
    /// Upright (turned a quarter), cut to [`MAX_UPRIGHT_CHARS`]; every k-th when crowded.
    Upright(Vec<(f64, String)>),
}

impl TickLayout {
    /// Categorical tick labels at `ticks` on an x axis spanning `x` (logarithmic when `log`)
    /// over `plot_w` pixels: wrapped to the room between two ticks, or turned upright when a
    /// word does not fit (every k-th label when even upright ones would overlap).
    pub(super) fn of(ticks: &[(f64, &str)], x: (f64, f64), log: bool, plot_w: f64) -> Self {
        if ticks.is_empty() {
            return Self::None;
        }
        let unit = |v: f64| {
            if log {
                (v.ln() - x.0.ln()) / (x.1.ln() - x.0.ln())
            } else {
                (v - x.0) / (x.1 - x.0)
            }
        };
        let mut ticks: Vec<(f64, &str)> = ticks.to_vec();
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
            return Self::Wrapped(
                ticks
                    .iter()
                    .map(|(x, l)| (*x, wrap(l, width, MAX_TICK_LINES)))
                    .collect(),
            );
        }
        let every = (UPRIGHT_GAP_PX / gap_px.max(1e-9)).ceil().max(1.0) as usize;
        Self::Upright(
            ticks
                .iter()
                .step_by(every)
                .map(|(x, l)| (*x, truncate(l, MAX_UPRIGHT_CHARS)))
                .collect(),
        )
    }

    /// Height of the x label area under the plot, px.
    pub(super) fn area_px(&self) -> u32 {
        match self {
            Self::None => X_LABEL_AREA_PX,
            Self::Wrapped(t) => 26 + 15 * t.iter().map(|t| t.1.len()).max().unwrap_or(1) as u32,
            Self::Upright(t) => {
                let longest = t.iter().map(|t| t.1.chars().count()).max().unwrap_or(1);
                30 + px_of_chars(longest, LABEL_FONT)
            }
        }
    }

    /// Draw the labels under the plot of `chart` (in `area`, the panel), at the bottom of
    /// the y range `y0`, with a tick mark each.
    pub(super) fn draw<DB, X, Y>(
        &self,
        area: &DrawingArea<DB, Shift>,
        chart: &Chart<'_, DB, X, Y>,
        y0: f64,
    ) -> Result<()>
    where
        DB: DrawingBackend,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let base = area.get_base_pixel();
        let (x_px, _) = chart.plotting_area().get_pixel_range();
        let at = |x: f64| {
            let (px, py) = chart.backend_coord(&(x, y0));
            (x_px.contains(&px) || px == x_px.end).then_some((px - base.0, py - base.1))
        };
        let tick_mark = |(px, py): (i32, i32)| {
            area.draw(&PathElement::new(
                vec![(px, py), (px, py + 5)],
                BLACK.stroke_width(1),
            ))
            .map_err(pe)
        };
        match self {
            Self::None => {}
            Self::Wrapped(t) => {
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
            Self::Upright(t) => {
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
        Ok(())
    }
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
    fn a_rounded_zero_tick_is_zero() {
        assert_eq!(
            tick_label(snapped(-2.220446049250313e-16, (-1.1, 1.1))),
            "0"
        );
        assert_eq!(tick_label(snapped(1e-7, (0.0, 2e-6))), "1e-7");
        assert_eq!(snapped(0.5, (-1.0, 1.0)), 0.5);
    }

    #[test]
    fn log_ranges_skip_non_positive_values() {
        let (lo, hi) = axis_range("y", &[-1.0, 0.0, 0.1, 10.0], true).unwrap();
        assert!(lo > 0.0 && lo < 0.1 && hi > 10.0);
        let (lo, hi) = axis_range("y", &[5.0], true).unwrap();
        assert!(lo < 5.0 && hi > 5.0);
        assert!(axis_range("y", &[1e20], true).is_err());
    }

    #[test]
    fn range_pads_and_handles_flat_data() {
        let (lo, hi) = range_of("t", [&[1.0, 3.0][..]]).unwrap();
        assert!(lo < 1.0 && hi > 3.0);
        let (lo, hi) = range_of("t", [&[0.0, 0.0][..]]).unwrap();
        assert!(lo < 0.0 && hi > 0.0);
        let e = range_of("the COP", [&[1e13][..]]).unwrap_err().to_string();
        assert!(e.contains("the COP") && e.contains("drawable range"), "{e}");
    }

    #[test]
    fn fixed_ends_and_equal_aspect() {
        let p = Panel {
            x_bounds: Bounds::fixed(0.0, 30.0),
            y_bounds: Bounds {
                min: Some(0.0),
                max: None,
            },
            ..Panel::default()
        };
        let (x, y) = panel_ranges(&p, vec![0.0, 30.0], vec![1.0, 11.0], false, &[]).unwrap();
        assert_eq!(x, (0.0, 30.0));
        assert_eq!(y.0, 0.0);
        assert!((y.1 - 11.55).abs() < 1e-12, "{y:?}");
        // 10 x 2 units on 100 x 100 px: the y range widens to 10 units, about its centre.
        let (x, y) = equal_aspect((0.0, 10.0), (4.0, 6.0), (100.0, 100.0));
        assert_eq!(x, (0.0, 10.0));
        assert_eq!(y, (0.0, 10.0));
    }
}
