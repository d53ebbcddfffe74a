//! PNG plots a person would rather look at than read: line plots with error bars, grey-scale fields.

use crate::error::{Error, Result};
use plotters::prelude::*;
use std::path::Path;

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Joined by lines.
    Line,
    /// Markers (with error bars when given).
    Points,
}

/// One named series of a line plot.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// `(x, y)` points.
    pub points: Vec<(f64, f64)>,
    /// Optional standard errors of `y` (drawn as ±1 error bars).
    pub errors: Option<Vec<f64>>,
    /// Line or markers.
    pub style: Style,
}

impl Series {
    /// A line through `points`.
    pub fn line(name: &str, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            errors: None,
            style: Style::Line,
        }
    }
    /// Markers at `points` with error bars `errors`.
    pub fn points(name: &str, points: Vec<(f64, f64)>, errors: Option<Vec<f64>>) -> Self {
        Self {
            name: name.into(),
            points,
            errors,
            style: Style::Points,
        }
    }
}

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

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// A line plot of `series` on linear axes, written as PNG (800×560).
pub fn lines(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    font();
    let finite = |v: f64| v.is_finite();
    let mut xs = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .filter(|v| finite(*v));
    let first = xs
        .next()
        .ok_or_else(|| plot_error(path, "no finite points"))?;
    let (mut x0, mut x1) = (first, first);
    for x in xs {
        x0 = x0.min(x);
        x1 = x1.max(x);
    }
    let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for (k, p) in s.points.iter().enumerate() {
            let e = s.errors.as_ref().map_or(0.0, |e| e[k]);
            if finite(p.1) {
                y0 = y0.min(p.1 - e.max(0.0));
                y1 = y1.max(p.1 + e.max(0.0));
            }
        }
    }
    let pad = |a: f64, b: f64| {
        if b > a {
            0.05 * (b - a)
        } else {
            0.5 * a.abs().max(1e-12)
        }
    };
    let (px, py) = (pad(x0, x1), pad(y0, y1));
    let root = BitMapBackend::new(path, (800, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d((x0 - px)..(x1 + px), (y0 - py)..(y1 + py))
        .map_err(|e| plot_error(path, e))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| plot_error(path, e))?;
    for (k, s) in series.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|p| finite(p.0) && finite(p.1))
            .collect();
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
                if let Some(err) = &s.errors {
                    let bars = s
                        .points
                        .iter()
                        .zip(err)
                        .filter(|(p, e)| finite(p.1) && e.is_finite());
                    chart
                        .draw_series(bars.map(|(&(x, y), &e)| {
                            PathElement::new(vec![(x, y - e), (x, y + e)], color.stroke_width(1))
                        }))
                        .map_err(|e| plot_error(path, e))?;
                }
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
    root.present().map_err(|e| plot_error(path, e))
}

/// A grid×grid field as grey shades (lighter = higher, Goldhirsch–Tan's convention), the
/// shades spanning the 2nd to 98th percentile; row 0 at the bottom; `NaN` cells in red.
pub fn field(path: &Path, title: &str, grid: usize, values: &[f64]) -> Result<()> {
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
    root.present().map_err(|e| plot_error(path, e))
}
