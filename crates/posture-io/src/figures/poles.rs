//! Pole maps like the second paper's Figs. 3, 5 and 6 (Mihelj, Munih & Ponikvar 2003), as
//! SVG, drawn from a [`posture_sim::poles::PoleReport`] (no numerics here):
//!
//! | file                   | paper | content                                                  |
//! | ---------------------- | ----- | -------------------------------------------------------- |
//! | `fig3_open_loop.svg`   | Fig 3 | open-loop poles of the design model                      |
//! | `fig5_regulator.svg`   | Fig 5 | regulator poles `eig(A − BK)`, open-loop poles in grey   |
//! | `fig6_estimator.svg`   | Fig 6 | estimator poles `eig(A − L C)`, open-loop poles in grey  |
//!
//! Markers per block, as in the paper's legends: pendulum `×`, activation (muscle) `□`,
//! delay `*`. Axes in 1/s (real part) and rad/s (imaginary part).

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use posture_sim::poles::{Pole, PoleReport};

use super::draw::{draw_legend, draw_mesh, pe, titled_svg};
use crate::error::Result;

/// Names of the files written by [`write_pole_figures`], in order.
pub const POLE_FIGURES: [&str; 3] = [
    "fig3_open_loop.svg",
    "fig5_regulator.svg",
    "fig6_estimator.svg",
];

const SIZE: (u32, u32) = (900, 700);
/// The open-loop reference poles (lighter than the frame's grey text).
const GREY_: RGBColor = RGBColor(170, 170, 170);
const BLOCKS: [(&str, RGBColor); 3] = [
    ("pendulum", RGBColor(31, 90, 190)),
    ("activation", RGBColor(205, 30, 30)),
    ("delay", RGBColor(20, 140, 70)),
];

/// The muscle (activation) marker of the paper: a square of half-width 6 px at `$c`.
macro_rules! square {
    ($c:expr, $style:expr) => {
        EmptyElement::at($c) + Rectangle::new([(-6, -6), (6, 6)], $style)
    };
}

/// The delay marker of the paper: an asterisk (`×` over `+`) of half-width 8 px at `$c`.
macro_rules! asterisk {
    ($c:expr, $style:expr) => {
        EmptyElement::at($c)
            + Cross::new((0, 0), 6, $style)
            + PathElement::new(vec![(0, -8), (0, 8)], $style)
            + PathElement::new(vec![(-8, 0), (8, 0)], $style)
    };
}

/// One pole map: `poles` by block, `reference` (open loop) in grey when given.
fn pole_map(
    title: &str,
    subtitle: &str,
    poles: &[Pole],
    reference: Option<&[Pole]>,
) -> Result<String> {
    let all = poles.iter().chain(reference.unwrap_or(&[]).iter());
    let (mut x0, mut x1, mut ymax) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for p in all {
        x0 = x0.min(p.re);
        x1 = x1.max(p.re);
        ymax = ymax.max(p.im.abs());
    }
    if !x0.is_finite() {
        (x0, x1) = (-1.0, 1.0);
    }
    x1 = x1.max(0.0);
    let pad = 0.08 * (x1 - x0).max(1.0);
    let (x0, x1) = (x0 - pad, x1 + pad);
    let ymax = (ymax * 1.15).max(0.1 * (x1 - x0));
    titled_svg(SIZE, title, subtitle, |body| {
        let mut chart = ChartBuilder::on(body)
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, -ymax..ymax)
            .map_err(pe)?;
        draw_mesh(&mut chart, "real part (1/s)", "imaginary part (rad/s)")?;
        chart
            .draw_series(LineSeries::new(
                vec![(0.0, -ymax), (0.0, ymax)],
                RGBColor(90, 90, 90).stroke_width(1),
            ))
            .map_err(pe)?;
        // One series per (set, block): the marker type is the block's.
        macro_rules! series {
            ($pts:expr, $color:expr, $label:expr, $block:expr) => {{
                let pts: Vec<(f64, f64)> = $pts;
                let style = $color.stroke_width(2);
                let color = $color;
                match $block {
                    "activation" => chart
                        .draw_series(pts.iter().map(|&c| square!(c, style)))
                        .map_err(pe)?
                        .label($label)
                        .legend(move |(x, y)| square!((x + 10, y), color.stroke_width(2))),
                    "delay" => chart
                        .draw_series(pts.iter().map(|&c| asterisk!(c, style)))
                        .map_err(pe)?
                        .label($label)
                        .legend(move |(x, y)| asterisk!((x + 10, y), color.stroke_width(2))),
                    _ => chart
                        .draw_series(pts.iter().map(|&c| Cross::new(c, 6, style)))
                        .map_err(pe)?
                        .label($label)
                        .legend(move |(x, y)| Cross::new((x + 10, y), 6, color.stroke_width(2))),
                };
            }};
        }
        let of = |set: &[Pole], name: &str| -> Vec<(f64, f64)> {
            set.iter()
                .filter(|p| p.block == Some(name))
                .map(|p| (p.re, p.im))
                .collect()
        };
        if let Some(r) = reference {
            for (name, _) in BLOCKS {
                let pts = of(r, name);
                if !pts.is_empty() {
                    series!(pts, GREY_, format!("open loop: {name}"), name);
                }
            }
        }
        for (name, color) in BLOCKS {
            let pts = of(poles, name);
            if !pts.is_empty() {
                series!(pts, color, name.to_string(), name);
            }
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 15.0, GREY_)?;
        Ok(())
    })
}

/// The three pole maps of `report`: `(file name, SVG text)` in the order of
/// [`POLE_FIGURES`]. `subtitle` describes the scenario.
///
/// # Errors
/// [`crate::IoError::Figure`] when drawing fails.
pub fn render_poles(report: &PoleReport, subtitle: &str) -> Result<Vec<(&'static str, String)>> {
    let ctl = report.controller.to_uppercase();
    Ok(vec![
        (
            POLE_FIGURES[0],
            pole_map(
                &format!("Open-loop poles of the {ctl} design model (cf. Fig. 3)"),
                subtitle,
                &report.open_loop,
                None,
            )?,
        ),
        (
            POLE_FIGURES[1],
            pole_map(
                &format!("{ctl} regulator poles eig(A - BK) (cf. Fig. 5)"),
                subtitle,
                &report.regulator,
                Some(&report.open_loop),
            )?,
        ),
        (
            POLE_FIGURES[2],
            pole_map(
                &format!("{ctl} estimator poles eig(A - LC) (cf. Fig. 6)"),
                subtitle,
                &report.estimator,
                Some(&report.open_loop),
            )?,
        ),
    ])
}

/// Draw the pole maps of `report` into `dir` (the parameter `name`; its parent must exist, it
/// is created if missing), each file complete or absent. Returns their paths.
///
/// # Errors
/// A bad output directory (bad input), drawing or writing failures.
pub fn write_pole_figures(
    name: &str,
    dir: &Path,
    report: &PoleReport,
    subtitle: &str,
) -> Result<Vec<PathBuf>> {
    crate::atomic::check_output_dir(name, dir)?;
    let figures = render_poles(report, subtitle)?;
    super::Staged::write(dir, &figures)?.commit()
}
