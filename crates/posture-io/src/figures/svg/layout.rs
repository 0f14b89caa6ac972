//! The page: the title (and subtitle) band, the grid of panels (a panel may span rows), the
//! caption wrapped under the grid.

use plotters::coord::Shift;
use plotters::prelude::*;
use posture_study::reproduce::figure::{Figure, Layout};

use super::style::{CAPTION_FONT, CAPTION_GREY, FONT, GREY_, SUBTITLE_FONT, TITLE_FONT};
use super::text::{chars_fitting, wrap};
use super::{figure_error, panel, pe};
use crate::error::{IoError, Result};

/// Pixels of one panel (width, height) unless the layout gives its own.
pub const PANEL_SIZE: (u32, u32) = (540, 380);
/// Height of the title band, px (with a subtitle: [`HEADER_SUBTITLE_PX`]).
const HEADER_PX: u32 = 46;
const HEADER_SUBTITLE_PX: u32 = 62;
/// Height of one caption line, px.
const CAPTION_LINE_PX: u32 = 19;
/// Room under the caption, px.
const FOOT_PX: u32 = 14;

/// Where a panel goes in the grid: its column, its first row and the rows it spans.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Cell {
    pub(super) col: usize,
    pub(super) row: usize,
    pub(super) rows: usize,
}

/// The cells of panels spanning `spans` rows each (0 counts as 1) in a grid of `cols`
/// columns, placed row by row into the first free cell (a panel spanning rows pushes the
/// ones after it around it), and the grid's row count.
pub(super) fn place(spans: impl IntoIterator<Item = usize>, cols: usize) -> (Vec<Cell>, usize) {
    let mut taken: Vec<Vec<bool>> = Vec::new();
    let mut cells = Vec::new();
    let mut at = 0usize;
    for span in spans {
        let rows = span.max(1);
        loop {
            let (row, col) = (at / cols, at % cols);
            let free = (row..row + rows).all(|r| !taken.get(r).is_some_and(|t| t[col]));
            if free {
                for r in row..row + rows {
                    if taken.len() <= r {
                        taken.resize(r + 1, vec![false; cols]);
                    }
                    taken[r][col] = true;
                }
                cells.push(Cell { col, row, rows });
                at += 1;
                break;
            }
            at += 1;
        }
    }
    let rows = taken.len();
    (cells, rows)
}

/// `fig` as SVG text, framed by `layout` (the caller has validated both).
pub(super) fn page(fig: &Figure, layout: &Layout) -> Result<String> {
    let (pw, ph) = layout.panel_px.unwrap_or(PANEL_SIZE);
    let cols = fig.columns.min(fig.panels.len());
    let (cells, rows) = place(fig.panels.iter().map(|p| p.row_span), cols);
    let width = pw * cols as u32;
    let caption = wrap(
        &fig.caption,
        chars_fitting(f64::from(width) - 24.0, CAPTION_FONT),
        usize::MAX,
    );
    let grid_h = ph * rows as u32;
    let header = if layout.subtitle.is_empty() {
        HEADER_PX
    } else {
        HEADER_SUBTITLE_PX
    };
    let height = header + grid_h + CAPTION_LINE_PX * caption.len() as u32 + FOOT_PX;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        let (top, rest) = root.split_vertically(header);
        top.draw(&Text::new(
            fig.title.clone(),
            (12, 10),
            (FONT, TITLE_FONT).into_font().style(FontStyle::Bold),
        ))
        .map_err(pe)?;
        if !layout.subtitle.is_empty() {
            top.draw(&Text::new(
                layout.subtitle.clone(),
                (12, 38),
                (FONT, SUBTITLE_FONT).into_font().color(&GREY_),
            ))
            .map_err(pe)?;
        }
        let (grid, bottom) = rest.split_vertically(grid_h);
        for (k, line) in caption.iter().enumerate() {
            bottom
                .draw(&Text::new(
                    line.clone(),
                    (12, 6 + CAPTION_LINE_PX as i32 * k as i32),
                    (FONT, CAPTION_FONT).into_font().color(&CAPTION_GREY),
                ))
                .map_err(pe)?;
        }
        for (i, (area, p)) in areas(&grid, &cells, (rows, cols), (pw, ph))
            .iter()
            .zip(&fig.panels)
            .enumerate()
        {
            panel::draw(area, p).map_err(|e| match e {
                IoError::Figure(m) => {
                    figure_error(&fig.name, format!("panel {} (`{}`): {m}", i + 1, p.title))
                }
                other => other,
            })?;
        }
        root.present().map_err(pe)?;
    }
    Ok(svg)
}

/// The drawing areas of `cells` in `grid` (`rows` x `cols` cells of `cell` px).
fn areas<DB: DrawingBackend>(
    grid: &DrawingArea<DB, Shift>,
    cells: &[Cell],
    (rows, cols): (usize, usize),
    (cw, ch): (u32, u32),
) -> Vec<DrawingArea<DB, Shift>> {
    if cells.iter().all(|c| c.rows == 1) {
        // Row by row: the cells are the grid's, in order.
        return grid.split_evenly((rows, cols));
    }
    cells
        .iter()
        .map(|c| {
            grid.clone().shrink(
                (cw * c.col as u32, ch * c.row as u32),
                (cw, ch * c.rows as u32),
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panel_spanning_rows_is_flowed_around() {
        // The stabilogram: AP course, the plane over two rows, ML course under AP.
        let (cells, rows) = place([1, 2, 1], 2);
        assert_eq!(rows, 2);
        let at: Vec<(usize, usize, usize)> = cells.iter().map(|c| (c.col, c.row, c.rows)).collect();
        assert_eq!(at, [(0, 0, 1), (1, 0, 2), (0, 1, 1)]);
        // Without spans: row by row, as many rows as needed.
        let (cells, rows) = place([0; 5], 2);
        assert_eq!(rows, 3);
        assert_eq!((cells[4].col, cells[4].row), (0, 2));
        let (cells, rows) = place([3, 1, 1, 1, 1], 2);
        assert_eq!(rows, 4);
        assert_eq!((cells[4].col, cells[4].row), (0, 3));
    }
}
