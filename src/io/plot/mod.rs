//! PNG plots a person would rather look at than read: line plots with error bars, grey-scale fields.
//!
//! Drawn with `plotters` and a bundled font when the crate's `plots` feature is on (it is in
//! the default build); without it every plot is skipped and its note says so.

use crate::error::Result;
use std::path::Path;

#[cfg(feature = "plots")]
mod draw;
mod series;

pub use series::{PlotNote, Series, Style};

/// A line plot of `series` on linear axes, written as PNG (800×560). Points or error bars
/// that are not finite are left out and counted in the returned note.
pub fn lines(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<PlotNote> {
    #[cfg(feature = "plots")]
    return draw::lines(path, title, x_label, y_label, series);
    #[cfg(not(feature = "plots"))]
    {
        let _ = (title, x_label, y_label, series);
        Ok(not_built(path))
    }
}

/// Largest field drawn (cells per side): one pixel per cell, so a bigger grid would be an
/// image of more than 2000 × 2000 pixels.
pub const MAX_FIELD_GRID: usize = 2000;

/// A grid×grid field as grey shades (lighter = higher, Goldhirsch–Tan's convention), the
/// shades spanning the 2nd to 98th percentile; row 0 at the bottom; `NaN` cells in red.
/// Grids above [`MAX_FIELD_GRID`] are not drawn (the note says so).
pub fn field(path: &Path, title: &str, grid: usize, values: &[f64]) -> Result<PlotNote> {
    if grid == 0 || grid > MAX_FIELD_GRID || values.len() != grid * grid {
        return Ok(Some(format!(
            "{}: not drawn ({grid}×{grid} grid, {} values; at most {MAX_FIELD_GRID} a side)",
            path.display(),
            values.len()
        )));
    }
    #[cfg(feature = "plots")]
    return draw::field(path, title, grid, values);
    #[cfg(not(feature = "plots"))]
    {
        let _ = title;
        Ok(not_built(path))
    }
}

/// The note of a plot skipped because the crate was built without its `plots` feature.
#[cfg(not(feature = "plots"))]
fn not_built(path: &Path) -> PlotNote {
    Some(format!(
        "{}: not drawn (granular-edmd built without its `plots` feature)",
        path.display()
    ))
}
