//! The figure of a fit ([`posture_study::fit()`]): recorded against fitted stabilogram diffusion
//! function on log-log axes, each with its band (cf. the first paper's Fig. 9), as SVG.
//!
//! | file          | content |
//! | ------------- | ------- |
//! | `fit_sdf.svg` | the recorded trials' mean SDF (black) with the trials' range (grey band), and the fitted scenario's mean over its seeds (blue) with the seeds' range (blue band), on the fit's comparison lags |
//!
//! No numerics here: the curves are those of the [`FitReport`].

use plotters::prelude::*;
use posture_study::FitReport;

use super::draw::{draw_legend, draw_mesh, pe, titled_svg, FONT, GREY_};
use crate::error::{IoError, Result};

/// Name of the figure.
pub const FIT_SDF_FIGURE: &str = "fit_sdf.svg";

const BLUE_: RGBColor = RGBColor(31, 90, 190);

/// The fit's figure: `(file name, SVG)`. `subtitle` describes the fit (trials, parameters).
pub fn render_fit(report: &FitReport, subtitle: &str) -> Result<Vec<(&'static str, String)>> {
    let lags = &report.sdf_grid_s;
    let (rec, fit) = (&report.recorded, &report.fitted);
    let all = [
        &rec.sdf_min_mm2,
        &rec.sdf_max_mm2,
        &fit.sdf_min_mm2,
        &fit.sdf_max_mm2,
    ];
    let positive = all
        .iter()
        .flat_map(|v| v.iter())
        .copied()
        .filter(|v| v.is_finite() && *v > 0.0);
    let (lo, hi) = positive.fold((f64::INFINITY, 0.0_f64), |(a, b), v| (a.min(v), b.max(v)));
    if !(lo.is_finite() && hi > lo) || lags.len() < 2 {
        return Err(IoError::Figure(
            "the fit's SDF curves have no positive range to draw on log axes".into(),
        ));
    }
    let (x0, x1) = (lags[0], lags[lags.len() - 1]);
    let fmt_ms = |m: &posture_study::fit::MeanSd| format!("{:.2} ± {:.2}", m.mean, m.sd);
    let caption = format!(
        "recorded (n = {}): RMS {} mm, speed {} mm/s;  fitted ({} seeds): RMS {} mm, speed {} mm/s",
        rec.rms_mm.n,
        fmt_ms(&rec.rms_mm),
        fmt_ms(&rec.mean_speed_mm_s),
        fit.rms_mm.n,
        fmt_ms(&fit.rms_mm),
        fmt_ms(&fit.mean_speed_mm_s),
    );
    let svg = titled_svg(
        (1000, 620),
        "Stabilogram diffusion function: recorded against fitted (cf. Fig. 9)",
        subtitle,
        |area| {
            let mut chart = ChartBuilder::on(area)
                .caption(caption, (FONT, 17))
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(88)
                .build_cartesian_2d((x0..x1).log_scale(), (lo / 1.3..hi * 1.3).log_scale())
                .map_err(pe)?;
            draw_mesh(
                &mut chart,
                "time interval Δt (s)",
                "mean squared AP COP displacement (mm²)",
            )?;
            let band = |min: &[f64], max: &[f64]| -> Vec<(f64, f64)> {
                let mut p: Vec<(f64, f64)> =
                    lags.iter().copied().zip(min.iter().copied()).collect();
                p.extend(lags.iter().copied().zip(max.iter().copied()).rev());
                p
            };
            // The bands first (behind the means), each with its legend's swatch.
            for (stats, fill, label) in [
                (rec, GREY_.mix(0.25), "recorded trials (range)"),
                (fit, BLUE_.mix(0.2), "fitted seeds (range)"),
            ] {
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        band(&stats.sdf_min_mm2, &stats.sdf_max_mm2),
                        fill.filled(),
                    )))
                    .map_err(pe)?
                    .label(label)
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 20, y + 5)], fill.filled())
                    });
            }
            for (stats, color, label) in
                [(rec, BLACK, "recorded mean"), (fit, BLUE_, "fitted mean")]
            {
                chart
                    .draw_series(LineSeries::new(
                        lags.iter().copied().zip(stats.sdf_mean_mm2.iter().copied()),
                        color.stroke_width(2),
                    ))
                    .map_err(pe)?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
            }
            draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 15.0, GREY_)?;
            Ok(())
        },
    )?;
    Ok(vec![(FIT_SDF_FIGURE, svg)])
}
