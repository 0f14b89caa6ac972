//! The figure of a fit ([`posture_study::fit()`]): recorded against fitted stabilogram diffusion
//! function on log-log axes, each with its band (cf. the first paper's Fig. 9), as SVG.
//!
//! | file          | content |
//! | ------------- | ------- |
//! | `fit_sdf.svg` | the recorded trials' mean SDF (black) with the trials' range (grey band), and the fitted scenario's mean over its seeds (blue) with the seeds' range (blue band), on the fit's comparison lags |
//!
//! No numerics here: the curves are those of the [`FitReport`].

use posture_study::reproduce::figure::{Bounds, Panel, Series};
use posture_study::FitReport;

use super::run::{figure, layout, line, BLACK, BLUE};
use super::svg;
use crate::error::{IoError, Result};

/// Name of the figure.
pub const FIT_SDF_FIGURE: &str = "fit_sdf.svg";

/// Panel of the figure: what the 1000 x 620 px figure had under its 62 px title band.
const PANEL: (u32, u32) = (1000, 558);
/// The recorded trials' band (a grey the palette does not hold).
const GREY: [u8; 3] = [120, 120, 120];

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
    // The bands first (behind the means), each with its own legend entry (a series of
    // band only), then the means.
    let band = |label: &str, min: &[f64], max: &[f64]| Series {
        label: label.into(),
        x: lags.clone(),
        y: vec![f64::NAN; lags.len()],
        low: Some(min.to_vec()),
        high: Some(max.to_vec()),
        ..Series::default()
    };
    let series = vec![
        Series {
            rgb: Some(GREY),
            ..band(
                "recorded trials (range)",
                &rec.sdf_min_mm2,
                &rec.sdf_max_mm2,
            )
        },
        Series {
            color: BLUE,
            ..band("fitted seeds (range)", &fit.sdf_min_mm2, &fit.sdf_max_mm2)
        },
        Series {
            rgb: Some(BLACK),
            ..line("recorded mean", lags, rec.sdf_mean_mm2.clone(), BLUE)
        },
        line("fitted mean", lags, fit.sdf_mean_mm2.clone(), BLUE),
    ];
    let panel = Panel {
        title: caption,
        x_label: "time interval Δt (s)".into(),
        y_label: "mean squared AP COP displacement (mm²)".into(),
        x_log: true,
        y_log: true,
        series,
        x_bounds: Bounds::fixed(lags[0], lags[lags.len() - 1]),
        ..Panel::default()
    };
    let fig = figure(
        "fit_sdf",
        "Stabilogram diffusion function: recorded against fitted (cf. Fig. 9)".into(),
        vec![panel],
    );
    Ok(vec![(
        FIT_SDF_FIGURE,
        svg::render(&fig, &layout(subtitle, PANEL))?,
    )])
}
