//! Figures of a force-plate recording (`posture-cli analyze --plot DIR`), two per trial, named
//! after the file's stem ([`figure_names`]):
//!
//! | file                      | content                                                        |
//! | ------------------------- | -------------------------------------------------------------- |
//! | `STEM_stabilogram.svg`    | AP and ML COP against time (mm), and the ML-AP plane (equal scales) with the COP path and the 95% prediction ellipse |
//! | `STEM_sdf.svg`            | the AP stabilogram diffusion function with its Collins-De Luca two-region fit and critical point (the SDF figure of simulated runs) |
//!
//! No numerics here: the ellipse is [`posture_metrics::prediction_ellipse`] (the covariance and
//! F quantile whose area the analysis reports as `cop.area_cm2`), the SDF and its fit are
//! [`crate::forceplate::recording_sdf`] (what the analysis reports as `sdf_ap`), the numbers in
//! the captions the [`TrialAnalysis`]'s. The time courses are drawn as min/max envelopes of at
//! most [`super::MAX_DRAWN_POINTS`] points; the planar path takes every k-th sample to at most
//! that many points (the axes and the ellipse use every sample).

use std::path::{Path, PathBuf};

use plotters::prelude::*;
use posture_metrics as metrics;

use super::draw::{self, pe, Line, BLUE_, GREEN_, GREY_, RED_};
use super::{Staged, MAX_DRAWN_POINTS};
use crate::error::{IoError, Result};
use crate::forceplate::{recording_sdf, CopRecording, TrialAnalysis};

/// Probability of the drawn prediction ellipse (that of `cop.area_cm2`).
pub const ELLIPSE_PROBABILITY: f64 = 0.95;
/// Points on the drawn ellipse's outline.
const ELLIPSE_POINTS: usize = 360;
const SIZE_STABILOGRAM: (u32, u32) = (1300, 720);

/// The figure files of the recording read from `path`: `STEM_stabilogram.svg`,
/// `STEM_sdf.svg`.
pub fn figure_names(path: &Path) -> [String; 2] {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "recording".to_string());
    [format!("{stem}_stabilogram.svg"), format!("{stem}_sdf.svg")]
}

/// The two figures of `rec` (analysed as `a`), rendered: `(file name, SVG text)`.
///
/// # Errors
/// [`IoError::Figure`] if a value is beyond the drawable range, or the ellipse cannot be
/// computed (fewer than 3 samples).
pub fn render_recording(rec: &CopRecording, a: &TrialAnalysis) -> Result<Vec<(String, String)>> {
    let [stab_name, sdf_name] = figure_names(&rec.source);
    let file = rec
        .source
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| a.file.clone());
    let ellipse = metrics::prediction_ellipse(&rec.ap_m, &rec.ml_m, ELLIPSE_PROBABILITY)
        .map_err(|e| IoError::Figure(format!("{file}: {e}")))?;
    let stab = stabilogram(rec, a, &file, &ellipse)?;
    let (curve, fit) = recording_sdf(rec);
    let sdf = draw::sdf_svg(
        &format!("AP stabilogram diffusion function: {file}"),
        &format!(
            "Collins & De Luca fit: lines over the lags (0, {}] s and [{}, {}] s, linear axes, \
             critical point at their intersection; {} samples at {} Hz",
            metrics::CDL_SHORT_MAX_S,
            metrics::CDL_LONG_MIN_S,
            metrics::CDL_LONG_MAX_S,
            a.n,
            a.rate_hz
        ),
        curve.as_ref(),
        fit.as_ref(),
    )?;
    Ok(vec![(stab_name, stab), (sdf_name, sdf)])
}

/// Render the figures of every trial, then write them into `dir` (the parameter `name`: its
/// parent must exist; it is created if missing), each complete or absent, none renamed into
/// place before all are written. Returns their paths.
///
/// # Errors
/// As [`render_recording`], [`crate::atomic::check_output_dir`], and write errors.
pub fn write_recording_figures(
    name: &str,
    dir: &Path,
    trials: &[(CopRecording, TrialAnalysis)],
) -> Result<Vec<PathBuf>> {
    stage_recording_figures(name, dir, trials)?.commit()
}

/// As [`write_recording_figures`], without renaming the files into place: the caller commits
/// them with its other outputs.
///
/// # Errors
/// As [`write_recording_figures`].
pub fn stage_recording_figures(
    name: &str,
    dir: &Path,
    trials: &[(CopRecording, TrialAnalysis)],
) -> Result<Staged> {
    crate::atomic::check_output_dir(name, dir)?;
    let mut figures = Vec::with_capacity(2 * trials.len());
    for (rec, a) in trials {
        figures.extend(render_recording(rec, a)?);
    }
    for (i, (n, _)) in figures.iter().enumerate() {
        if figures[..i].iter().any(|(m, _)| m == n) {
            return Err(IoError::output(
                name,
                dir.join(n),
                "two recordings with the same file stem would write it",
            ));
        }
    }
    Staged::write(dir, &figures)
}

fn stabilogram(
    rec: &CopRecording,
    a: &TrialAnalysis,
    file: &str,
    ellipse: &metrics::PredictionEllipse,
) -> Result<String> {
    let mm = |v: &[f64]| v.iter().map(|x| 1e3 * x).collect::<Vec<_>>();
    let (ap, ml) = (mm(&rec.ap_m), mm(&rec.ml_m));
    let t: Vec<f64> = (0..rec.len()).map(|k| k as f64 / rec.rate_hz).collect();
    let t_end = t.last().copied().unwrap_or(0.0);
    let subtitle = format!(
        "{} samples at {} Hz ({:.1} s); 95% prediction ellipse {:.4} cm², resultant mean speed \
         {:.4} cm/s, mean frequency {:.4} Hz",
        a.n, a.rate_hz, t_end, a.cop.area_cm2, a.cop.mean_speed_cm_s, a.cop.mean_freq_hz
    );
    draw::titled_svg(
        SIZE_STABILOGRAM,
        &format!("Stabilogram: {file}"),
        &subtitle,
        |body| {
            let (left, right) = body.split_horizontally(760);
            let panels = left.split_evenly((2, 1));
            draw::time_panel(
                &panels[0],
                &format!(
                    "AP (antero-posterior): rms {:.3} mm, range {:.3} mm, mean speed {:.3} mm/s",
                    a.ap.rms_mm, a.ap.range_mm, a.ap.mean_speed_mm_s
                ),
                "AP COP (mm)",
                t_end,
                &[Line {
                    label: "antero-posterior".into(),
                    color: BLUE_,
                    xs: &t,
                    ys: &ap,
                    dashed: false,
                }],
                &[],
            )?;
            draw::time_panel(
                &panels[1],
                "ML (medio-lateral)",
                "ML COP (mm)",
                t_end,
                &[Line {
                    label: "medio-lateral".into(),
                    color: GREEN_,
                    xs: &t,
                    ys: &ml,
                    dashed: false,
                }],
                &[],
            )?;
            plane(&right, &ap, &ml, ellipse, a.cop.area_cm2)
        },
    )
}

/// The ML-AP plane: ML on x, AP on y, equal millimetres per pixel on both axes.
fn plane<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    ap: &[f64],
    ml: &[f64],
    e: &metrics::PredictionEllipse,
    area_cm2: f64,
) -> Result<()> {
    let outline: Vec<(f64, f64)> = e
        .outline(ELLIPSE_POINTS)
        .into_iter()
        .map(|(a, m)| (1e3 * m, 1e3 * a))
        .collect();
    let oml: Vec<f64> = outline.iter().map(|p| p.0).collect();
    let oap: Vec<f64> = outline.iter().map(|p| p.1).collect();
    let (x0, x1) = draw::range_of("the ML COP", [ml, oml.as_slice()])?;
    let (y0, y1) = draw::range_of("the AP COP", [ap, oap.as_slice()])?;
    // Equal scales: measure the plotting area, then widen the narrower span.
    let (margin, x_lab, y_lab) = (12, 45, 70);
    let (pw, ph) = {
        let probe = ChartBuilder::on(area)
            .margin(margin)
            .x_label_area_size(x_lab)
            .y_label_area_size(y_lab)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)
            .map_err(pe)?;
        let (w, h) = probe.plotting_area().dim_in_pixel();
        (f64::from(w.max(1)), f64::from(h.max(1)))
    };
    let per_px = ((x1 - x0) / pw).max((y1 - y0) / ph);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hx, hy) = (0.5 * per_px * pw, 0.5 * per_px * ph);
    let mut chart = ChartBuilder::on(area)
        .margin(margin)
        .x_label_area_size(x_lab)
        .y_label_area_size(y_lab)
        .build_cartesian_2d(cx - hx..cx + hx, cy - hy..cy + hy)
        .map_err(pe)?;
    draw::draw_mesh(&mut chart, "ML COP (mm)", "AP COP (mm)")?;
    let stride = ap.len().div_ceil(MAX_DRAWN_POINTS).max(1);
    let path: Vec<(f64, f64)> = ml
        .iter()
        .zip(ap)
        .step_by(stride)
        .map(|(&x, &y)| (x, y))
        .collect();
    chart
        .draw_series(LineSeries::new(path, BLUE_.mix(0.8).stroke_width(1)))
        .map_err(pe)?
        .label("COP path")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE_.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(outline, RED_.stroke_width(2)))
        .map_err(pe)?
        .label(format!("95% prediction ellipse, {area_cm2:.4} cm²"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED_.stroke_width(2)));
    chart
        .draw_series(std::iter::once(Circle::new(
            (1e3 * e.center_m[1], 1e3 * e.center_m[0]),
            4,
            BLACK.filled(),
        )))
        .map_err(pe)?
        .label("mean")
        .legend(|(x, y)| Circle::new((x + 10, y), 4, BLACK.filled()));
    draw::draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 14.0, GREY_)?;
    Ok(())
}
