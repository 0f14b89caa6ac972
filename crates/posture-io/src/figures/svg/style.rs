//! The renderer's fonts and colours (one style for every figure of the crate).

use plotters::style::RGBColor;
use posture_study::reproduce::figure::Series;

/// Font family of every text.
pub(super) const FONT: &str = "sans-serif";
/// Font sizes (plotters' units; the SVG's `font-size` is these / 1.24).
pub(super) const TITLE_FONT: f64 = 24.0;
pub(super) const SUBTITLE_FONT: f64 = 15.0;
pub(super) const CAPTION_FONT: f64 = 16.0;
pub(super) const PANEL_TITLE_FONT: f64 = 18.0;
pub(super) const LABEL_FONT: f64 = 14.0;
pub(super) const DESC_FONT: f64 = 15.0;
/// Font size of the note of a panel without data.
pub(super) const NOTE_FONT: f64 = 17.0;

/// Line colours by a series' colour index (cycled).
pub(super) const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 90, 190),
    RGBColor(20, 140, 70),
    RGBColor(205, 30, 30),
    RGBColor(150, 60, 170),
    RGBColor(230, 130, 0),
    RGBColor(0, 150, 160),
    RGBColor(120, 80, 40),
    RGBColor(90, 90, 90),
];
/// Subtitles, reference lines, notes and the legend's border.
pub(super) const GREY_: RGBColor = RGBColor(120, 120, 120);
/// The caption under the grid.
pub(super) const CAPTION_GREY: RGBColor = RGBColor(70, 70, 70);
/// Reference lines' labels.
pub(super) const REF_LABEL_GREY: RGBColor = RGBColor(90, 90, 90);
/// The frame of a panel without data.
pub(super) const FRAME_GREY: RGBColor = RGBColor(200, 200, 200);
/// Light grid lines.
pub(super) const LIGHT_GRID: RGBColor = RGBColor(238, 238, 238);
/// Fill of a shaded interval (where a perturbation acts), and its opacity.
pub(super) const SHADE_: RGBColor = RGBColor(255, 200, 120);
pub(super) const SHADE_ALPHA: f64 = 0.45;
/// Fill opacity of a band, and of its legend swatch.
pub(super) const BAND_ALPHA: f64 = 0.18;
pub(super) const BAND_SWATCH_ALPHA: f64 = 0.35;
/// Default stroke width of a line, px.
pub(super) const LINE_PX: u32 = 2;

/// The colour of `s`: its RGB when given, else the palette's by its colour index.
pub(super) fn color_of(s: &Series) -> RGBColor {
    match s.rgb {
        Some([r, g, b]) => RGBColor(r, g, b),
        None => PALETTE[s.color % PALETTE.len()],
    }
}
