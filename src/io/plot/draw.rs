//! The drawing itself, with `plotters` (feature `plots`).

use super::series::{PlotNote, Series, Style};
use crate::error::{Error, Result};
use plotters::prelude::*;
use std::path::Path;

fn font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The font ships inside the `dejavu` crate, so plots need nothing installed.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

fn plot_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Input(format!("plot {}: {e}", path.display()))
}

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(127, 127, 127),
];

/// Finite `(lo, hi)` of `values`, or `None` when no value is finite.
fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values.filter(|v| v.is_finite()).fold(None, |r, v| match r {
        None => Some((v, v)),
        Some((lo, hi)) => Some((v.min(lo), v.max(hi))),
    })
}

/// An axis range around `[a, b]` with 5% padding; a point gets a unit-relative width, and
/// ranges whose width overflows are clamped to the largest finite span.
fn padded((a, b): (f64, f64)) -> std::ops::Range<f64> {
    let half = f64::MAX / 4.0;
    let (a, b) = (a.clamp(-half, half), b.clamp(-half, half));
    let pad = if b > a {
        0.05 * (b - a)
    } else {
        0.5 * a.abs().max(1e-12)
    };
    (a - pad)..(b + pad)
}

/// See [`super::lines`].
pub(super) fn lines(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<PlotNote> {
    font();
    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let total: usize = series.iter().map(|s| s.points.len()).sum();
    let drawn: usize = series
        .iter()
        .map(|s| s.points.iter().filter(|p| finite(p)).count())
        .sum();
    let error = |s: &Series, k: usize| {
        s.errors
            .as_ref()
            .and_then(|e| e.get(k).copied())
            .filter(|e| e.is_finite())
            .map_or(0.0, f64::abs)
    };
    let ys = series.iter().flat_map(|s| {
        s.points
            .iter()
            .enumerate()
            .filter(|(_, p)| finite(p))
            .flat_map(move |(k, p)| [p.1 - error(s, k), p.1 + error(s, k)])
    });
    let x_range = finite_range(
        series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| finite(p))
            .map(|p| p.0),
    );
    let (x_range, y_range) = match (x_range, finite_range(ys)) {
        (Some(x), Some(y)) => (padded(x), padded(y)),
        _ => (0.0..1.0, 0.0..1.0),
    };
    let root = BitMapBackend::new(path, (800, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(x_range, y_range)
        .map_err(|e| plot_error(path, e))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| plot_error(path, e))?;
    let note = (drawn < total).then(|| {
        format!(
            "{}: {} of {total} points not finite, left out",
            path.display(),
            total - drawn
        )
    });
    if drawn == 0 {
        root.draw(&Text::new(
            "no finite values to draw",
            (300, 270),
            ("sans-serif", 20),
        ))
        .map_err(|e| plot_error(path, e))?;
        root.present().map_err(|e| plot_error(path, e))?;
        return Ok(note);
    }
    for (k, s) in series.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(finite).collect();
        let legend = move |(x, y): (i32, i32)| {
            PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
        };
        match s.style {
            Style::Line => {
                chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                    .map_err(|e| plot_error(path, e))?
                    .label(&s.name)
                    .legend(legend);
            }
            Style::Points => {
                let bars = s
                    .points
                    .iter()
                    .enumerate()
                    .filter(|(k, p)| finite(p) && error(s, *k) > 0.0);
                chart
                    .draw_series(bars.map(|(k, &(x, y))| {
                        let e = error(s, k);
                        PathElement::new(vec![(x, y - e), (x, y + e)], color.stroke_width(1))
                    }))
                    .map_err(|e| plot_error(path, e))?;
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
                    .map_err(|e| plot_error(path, e))?
                    .label(&s.name)
                    .legend(legend);
            }
        }
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| plot_error(path, e))?;
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(note)
}

/// See [`super::field`] (the grid is checked there).
pub(super) fn field(path: &Path, title: &str, grid: usize, values: &[f64]) -> Result<PlotNote> {
    font();
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    let q = |f: f64| {
        sorted
            .get(((sorted.len() as f64 - 1.0) * f) as usize)
            .copied()
            .unwrap_or(0.0)
    };
    let (lo, hi) = (q(0.02), q(0.98));
    let px = (600 / grid).max(1) as i32;
    let side = px as u32 * grid as u32;
    let root = BitMapBackend::new(path, (side + 40, side + 70)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    root.draw(&Text::new(
        format!("{title}  [{lo:.3e} … {hi:.3e}]"),
        (20, 12),
        ("sans-serif", 18),
    ))
    .map_err(|e| plot_error(path, e))?;
    for r in 0..grid {
        for c in 0..grid {
            let v = values[r * grid + c];
            let color = if v.is_finite() {
                let s = if hi > lo {
                    ((v - lo) / (hi - lo)).clamp(0.0, 1.0)
                } else {
                    0.5
                };
                let g = (30.0 + 220.0 * s) as u8;
                RGBColor(g, g, g)
            } else {
                RGBColor(200, 0, 0)
            };
            let (x, y) = (20 + c as i32 * px, 50 + (grid - 1 - r) as i32 * px);
            root.draw(&Rectangle::new([(x, y), (x + px, y + px)], color.filled()))
                .map_err(|e| plot_error(path, e))?;
        }
    }
    root.present().map_err(|e| plot_error(path, e))?;
    let bad = values.iter().filter(|v| !v.is_finite()).count();
    Ok((bad > 0).then(|| format!("{}: {bad} cells not finite, drawn red", path.display())))
}
