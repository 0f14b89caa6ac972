//! The data of the report's figures. A claim's evaluation describes what to draw (panels of
//! x-y series with optional 95% bands, reference lines); `posture-io` draws it as SVG. No
//! metric is computed in the drawing code.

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
}

/// A horizontal reference line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RefLine {
    /// Its y value.
    pub y: f64,
    /// Its label.
    pub label: String,
}
