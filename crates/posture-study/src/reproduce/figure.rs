//! The data of every figure: the report's (a claim's evaluation describes what to draw:
//! panels of x-y series with optional 95% bands, reference lines) and the figures of runs,
//! recordings, fits, pole maps and sweeps that `posture-io` builds (shaded time intervals,
//! markers, closed outlines such as a prediction ellipse, equal-aspect planes, fixed axis
//! ends, a subtitle and larger panels through [`Layout`]). `posture-io` draws every one of
//! them with one SVG renderer. No metric is computed in the drawing code.
//!
//! Every field added after the report's first figures has a default that draws as before
//! (`..Panel::default()`, `..Series::default()`), so a figure that does not use it is
//! unchanged.

use serde::{Deserialize, Serialize};

/// One figure: `figures/NAME.svg`, a grid of panels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Figure {
    /// File stem (`li2012_table_magnitudes`): letters, digits, `_` and `-` only.
    pub name: String,
    /// Title above the grid.
    pub title: String,
    /// Caption under it (what is drawn, with units and conditions).
    pub caption: String,
    /// Panels per row of the grid (at least 1).
    pub columns: usize,
    /// The panels, row by row.
    pub panels: Vec<Panel>,
}

/// One panel of a figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// X axis label, with units.
    pub x_label: String,
    /// Y axis label, with units.
    pub y_label: String,
    /// Logarithmic x axis (every x must be > 0).
    pub x_log: bool,
    /// Logarithmic y axis (every y must be > 0).
    pub y_log: bool,
    /// The series.
    pub series: Vec<Series>,
    /// Horizontal reference lines.
    pub hlines: Vec<RefLine>,
    /// Tick labels at given x positions (a categorical axis); empty: numeric ticks.
    pub x_ticks: Vec<(f64, String)>,
    /// A note written in the panel when it has no data (`every seed fell`).
    pub note: String,
    /// Shaded x intervals behind the data (where a perturbation acts).
    #[serde(default)]
    pub shades: Vec<Shade>,
    /// Fixed ends of the x axis; a free end follows the data, padded.
    #[serde(default)]
    pub x_bounds: Bounds,
    /// Fixed ends of the y axis; a free end follows the data, padded.
    #[serde(default)]
    pub y_bounds: Bounds,
    /// Equal units per pixel on both axes (a plane such as ML against AP COP): the narrower
    /// range is widened about its centre. Linear numeric axes only.
    #[serde(default)]
    pub equal_aspect: bool,
    /// Rows of the grid the panel spans (0 or 1: one); the panels after it flow around it.
    #[serde(default)]
    pub row_span: usize,
}

/// A shaded interval of the x axis, the panel's full height.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Shade {
    /// Where it starts (x units).
    pub from: f64,
    /// Where it ends (x units, `>= from`).
    pub to: f64,
    /// Legend label (empty: not in the legend).
    pub label: String,
}

/// Fixed ends of an axis (`None`: from the data).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Bounds {
    /// The lower end.
    pub min: Option<f64>,
    /// The upper end.
    pub max: Option<f64>,
}

impl Bounds {
    /// Both ends fixed.
    pub fn fixed(min: f64, max: f64) -> Self {
        Self {
            min: Some(min),
            max: Some(max),
        }
    }
}

/// The marker of a [`SeriesStyle::Points`] series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Marker {
    /// A filled circle.
    #[default]
    Circle,
    /// A cross (`×`).
    Cross,
    /// An open square (`□`).
    Square,
    /// An asterisk (`×` over `+`).
    Asterisk,
}

/// How a figure is framed on its page. The report's figures use the default: a title, a grid
/// of 540 x 380 px panels, the caption under it. (Beside the [`Figure`] rather than in it:
/// every figure of the study is a struct literal naming all of `Figure`'s fields.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Layout {
    /// A grey line under the title (the scenario of a run); empty: none.
    #[serde(default)]
    pub subtitle: String,
    /// Pixels of one grid cell (width, height); `None`: the report's 540 x 380.
    #[serde(default)]
    pub panel_px: Option<(u32, u32)>,
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SeriesStyle {
    /// A solid line.
    #[default]
    Line,
    /// A dashed line.
    Dashed,
    /// Markers only.
    Points,
}

/// One series: `y` against `x`, with an optional band (`low`, `high`, same length).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// X values.
    pub x: Vec<f64>,
    /// Y values (non-finite values are not drawn).
    pub y: Vec<f64>,
    /// Lower edge of the band (for example the 95% interval or the range over seeds).
    pub low: Option<Vec<f64>>,
    /// Upper edge of the band.
    pub high: Option<Vec<f64>>,
    /// Line, dashed line or markers.
    pub style: SeriesStyle,
    /// Colour index into the report's palette (series of the same index share a colour).
    pub color: usize,
    /// The marker of a `Points` series.
    #[serde(default)]
    pub marker: Marker,
    /// A line drawn back to its first point (an outline, such as a prediction ellipse), when
    /// no undrawable value breaks it.
    #[serde(default)]
    pub closed: bool,
    /// Colour as RGB, instead of the palette's `color` (black, or a grey for references).
    #[serde(default)]
    pub rgb: Option<[u8; 3]>,
    /// Stroke width of a line or dashed line, px (`None`: 2).
    #[serde(default)]
    pub width_px: Option<u32>,
    /// Radius (half-width) of a `Points` series' markers, px (`None`: 4 for a circle, 6 for
    /// the others).
    #[serde(default)]
    pub size_px: Option<u32>,
}

/// A horizontal reference line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RefLine {
    /// Its y value.
    pub y: f64,
    /// Its label.
    pub label: String,
}
