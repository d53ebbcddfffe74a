//! The drawing itself, with `plotters` (feature `plots`).

use super::series::{FieldMap, MovieFrame, MovieSpec, Panel, PlotNote, Series, Style};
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

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// What a chart drew: the finite points and all points.
struct Drawn {
    drawn: usize,
    total: usize,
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
    let root = BitMapBackend::new(path, (800, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let d = chart(
        &root,
        path,
        Some(title),
        (x_label, y_label),
        series,
        false,
        true,
    )?;
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(note(path, &d))
}

/// See [`super::panels`].
pub(super) fn panels(
    path: &Path,
    title: &str,
    axis_label: &str,
    panels: &[Panel],
    height_up: bool,
) -> Result<PlotNote> {
    font();
    let n = panels.len().max(1);
    // Side by side, at most six to a row; or stacked.
    let (rows, cols) = if height_up {
        (n.div_ceil(6), n.div_ceil(n.div_ceil(6)))
    } else {
        (n, 1)
    };
    let size = if height_up {
        (290 * cols as u32 + 40, 560 * rows as u32 + 40)
    } else {
        (860, 230 * n as u32 + 60)
    };
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let root = root
        .titled(title, ("sans-serif", 22))
        .map_err(|e| plot_error(path, e))?;
    let areas = root.split_evenly((rows, cols));
    let mut all = Drawn { drawn: 0, total: 0 };
    // A legend where a panel names a series no panel before it did (the first, and panels
    // with series of their own), so that one legend does not repeat in every panel.
    let mut named: Vec<&str> = Vec::new();
    for (area, p) in areas.iter().zip(panels) {
        let (x, y) = if height_up {
            (p.label.as_str(), axis_label)
        } else {
            (axis_label, p.label.as_str())
        };
        let names = p
            .series
            .iter()
            .map(|s| s.name.as_str())
            .filter(|n| !n.is_empty());
        let legend = names.clone().any(|n| !named.contains(&n));
        named.extend(names);
        let d = chart(area, path, None, (x, y), &p.series, height_up, legend)?;
        all.drawn += d.drawn;
        all.total += d.total;
    }
    root.present().map_err(|e| plot_error(path, e))?;
    Ok(note(path, &all))
}

/// The note of points left out.
fn note(path: &Path, d: &Drawn) -> PlotNote {
    (d.drawn < d.total).then(|| {
        format!(
            "{}: {} of {} points not finite, left out",
            path.display(),
            d.total - d.drawn,
            d.total
        )
    })
}

/// One chart of `series` on `area`; `transpose`: each point `(x, y)` drawn at `(y, x)` with
/// its error bar across (a profile against a height axis drawn upwards).
fn chart(
    area: &Area,
    path: &Path,
    title: Option<&str>,
    (x_label, y_label): (&str, &str),
    series: &[Series],
    transpose: bool,
    legend: bool,
) -> Result<Drawn> {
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
    let values = series.iter().flat_map(|s| {
        s.points
            .iter()
            .enumerate()
            .filter(|(_, p)| finite(p))
            .flat_map(move |(k, p)| [p.1 - error(s, k), p.1 + error(s, k)])
    });
    // Error bars widen the value axis by at most the points' own span on each side, so that
    // one huge bar (a nearly empty bin) does not flatten every point; longer bars are cut at
    // the axis.
    // The finite span of the points' abscissae (`pick` = 0) or values (1).
    let span_of = |pick: usize| {
        finite_range(
            series
                .iter()
                .flat_map(|s| s.points.iter())
                .filter(|p| finite(p))
                .map(move |p| if pick == 0 { p.0 } else { p.1 }),
        )
    };
    let points_only = span_of(1);
    let values = match (finite_range(values), points_only) {
        (Some((lo, hi)), Some((a, b))) if b > a => Some((lo.max(a - (b - a)), hi.min(b + (b - a)))),
        (v, _) => v,
    };
    let abscissae = span_of(0);
    let (a_range, v_range) = match (abscissae, values) {
        (Some(a), Some(v)) => (padded(a), padded(v)),
        _ => (0.0..1.0, 0.0..1.0),
    };
    let (x_range, y_range) = if transpose {
        (v_range, a_range)
    } else {
        (a_range, v_range)
    };
    let place = move |(a, v): (f64, f64)| if transpose { (v, a) } else { (a, v) };
    let (v_lo, v_hi) = if transpose {
        (x_range.start, x_range.end)
    } else {
        (y_range.start, y_range.end)
    };
    let (x_span, y_span) = (x_range.end - x_range.start, y_range.end - y_range.start);
    let mut builder = ChartBuilder::on(area);
    if let Some(t) = title {
        builder.caption(t, ("sans-serif", 22));
    }
    let mut chart = builder
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(x_range, y_range)
        .map_err(|e| plot_error(path, e))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_labels(if transpose { 4 } else { 8 })
        .x_label_formatter(&|v| tick(*v, x_span))
        .y_label_formatter(&|v| tick(*v, y_span))
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| plot_error(path, e))?;
    if drawn == 0 {
        let (w, h) = area.dim_in_pixel();
        area.draw(&Text::new(
            "no finite values to draw",
            (w as i32 / 2 - 100, h as i32 / 2),
            ("sans-serif", 18),
        ))
        .map_err(|e| plot_error(path, e))?;
        return Ok(Drawn { drawn, total });
    }
    let mut named = false;
    for (k, s) in series.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(finite).map(place).collect();
        let legend = move |(x, y): (i32, i32)| {
            PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
        };
        let labelled = |a: &mut plotters::chart::SeriesAnno<'_, BitMapBackend<'_>>| {
            if !s.name.is_empty() {
                a.label(&s.name).legend(legend);
            }
        };
        named |= !s.name.is_empty();
        match s.style {
            Style::Line => {
                let a = chart
                    .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                    .map_err(|e| plot_error(path, e))?;
                labelled(a);
            }
            Style::Points => {
                let bars = s
                    .points
                    .iter()
                    .enumerate()
                    .filter(|(k, p)| finite(p) && error(s, *k) > 0.0);
                let cut = |v: f64| v.clamp(v_lo, v_hi);
                chart
                    .draw_series(bars.map(|(k, &(x, y))| {
                        let e = error(s, k);
                        PathElement::new(
                            vec![place((x, cut(y - e))), place((x, cut(y + e)))],
                            color.stroke_width(1),
                        )
                    }))
                    .map_err(|e| plot_error(path, e))?;
                let a = chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
                    .map_err(|e| plot_error(path, e))?;
                labelled(a);
            }
        }
    }
    if named && legend {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(("sans-serif", 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| plot_error(path, e))?;
    }
    Ok(Drawn { drawn, total })
}

/// See [`super::fields`] (the grids are checked there).
pub(super) fn fields(
    path: &Path,
    title: &str,
    maps: &[FieldMap],
    extent: [f64; 2],
    length_unit: &str,
) -> Result<PlotNote> {
    use plotters::style::colors::colormaps::{ColorMap, ViridisRGB};
    font();
    let cols = maps.len().clamp(1, 2);
    let rows = maps.len().div_ceil(cols).max(1);
    let root =
        BitMapBackend::new(path, (560 * cols as u32, 480 * rows as u32 + 40)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
    let root = root
        .titled(title, ("sans-serif", 22))
        .map_err(|e| plot_error(path, e))?;
    let mut bad = 0;
    for (area, m) in root.split_evenly((rows, cols)).iter().zip(maps) {
        let g = m.grid;
        let (lo, hi) = super::series::percentile_span(m.values.iter().copied());
        let shade = |v: f64| shade(v, lo, hi);
        let (w, _) = area.dim_in_pixel();
        let (map_area, bar_area) = area.split_horizontally(w - 110);
        let (cw, ch) = (extent[0] / g as f64, extent[1] / g as f64);
        let mut chart = ChartBuilder::on(&map_area)
            .caption(m.label, ("sans-serif", 17))
            .margin(8)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..extent[0], 0.0..extent[1])
            .map_err(|e| plot_error(path, e))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(format!("x ({length_unit})"))
            .y_desc(format!("y ({length_unit})"))
            .x_labels(5)
            .y_labels(5)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| plot_error(path, e))?;
        let cells = (0..g * g).map(|k| {
            let (r, c) = (k / g, k % g);
            let v = m.values[k];
            let color = if v.is_finite() {
                ViridisRGB.get_color(shade(v) as f32)
            } else {
                RGBColor(200, 0, 0)
            };
            let (x, y) = (c as f64 * cw, r as f64 * ch);
            Rectangle::new([(x, y), (x + cw, y + ch)], color.filled())
        });
        chart.draw_series(cells).map_err(|e| plot_error(path, e))?;
        bad += m.values.iter().filter(|v| !v.is_finite()).count();
        colour_bar(&bar_area, (lo, hi), None, &|s| {
            ViridisRGB.get_color(s as f32)
        })
        .map_err(|e| plot_error(path, e))?;
    }
    root.present().map_err(|e| plot_error(path, e))?;
    Ok((bad > 0).then(|| format!("{}: {bad} cells not finite, drawn red", path.display())))
}

/// A colour bar from `lo` to `hi` in `area` (the map's position of a value in [0, 1] given to
/// `colour`), labelled `label` when given.
fn colour_bar(
    area: &Area,
    (lo, hi): (f64, f64),
    label: Option<&str>,
    colour: &dyn Fn(f64) -> RGBColor,
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    let mut bar = ChartBuilder::on(area);
    bar.margin_top(36)
        .margin_bottom(48)
        .margin_right(8)
        .y_label_area_size(70);
    if let Some(label) = label {
        bar.caption(label, ("sans-serif", 13));
    }
    let mut bar = bar.build_cartesian_2d(0.0..1.0, lo..hi)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(6)
        .y_label_formatter(&|v| tick(*v, hi - lo))
        .label_style(("sans-serif", 12))
        .draw()?;
    let steps = 100;
    let dv = (hi - lo) / steps as f64;
    bar.draw_series((0..steps).map(|k| {
        let v = lo + k as f64 * dv;
        let c = colour(((k as f64 + 0.5) / steps as f64).clamp(0.0, 1.0));
        Rectangle::new([(0.0, v), (1.0, v + dv)], c.filled())
    }))?;
    Ok(())
}

/// An axis tick on an axis `span` long: plain with at most four significant digits
/// (trailing zeros dropped) from 0.01 to 10⁴, else in scientific notation; 0 where the
/// ticks' arithmetic left a round-off of it.
fn tick(v: f64, span: f64) -> String {
    let v = if v.abs() < 1e-9 * span.abs() { 0.0 } else { v };
    if v == 0.0 || (1e-2..1e4).contains(&v.abs()) {
        let decimals = (3 - v.abs().log10().floor() as i32).clamp(0, 5) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.2e}")
    }
}

/// Blue through white to red (the ends of Moreland's cool–warm map) at `s` in [0, 1].
fn diverging(s: f64) -> RGBColor {
    let (a, m, b) = (
        [59.0, 76.0, 192.0],
        [221.0, 221.0, 221.0],
        [180.0, 4.0, 38.0],
    );
    let (from, to, t) = if s < 0.5 {
        (a, m, 2.0 * s)
    } else {
        (m, b, 2.0 * s - 1.0)
    };
    let c = |k: usize| (from[k] + (to[k] - from[k]) * t).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// See [`super::movie`].
pub(super) fn movie(
    path: &Path,
    spec: &MovieSpec,
    frames: &mut dyn Iterator<Item = Result<MovieFrame>>,
) -> Result<usize> {
    use plotters::style::colors::colormaps::{ColorMap, ViridisRGB};
    font();
    let [x0, x1, y0, y1] = spec.extent;
    let w = spec.width;
    let h = ((w as f64 * (y1 - y0) / (x1 - x0)).round() as u32).clamp(16, 4000);
    let (top, bar_width) = (34, 140);
    let size = (w + bar_width, (h + top).max(260));
    let root = BitMapBackend::gif(path, size, spec.delay_ms)
        .map_err(|e| plot_error(path, e))?
        .into_drawing_area();
    let (lo, hi) = spec.span;
    let shade = |v: f64| shade(v, lo, hi);
    let colour = |s: f64| {
        if spec.diverging {
            diverging(s)
        } else {
            ViridisRGB.get_color(s as f32)
        }
    };
    let scale = w as f64 / (x1 - x0);
    let mut count = 0;
    for frame in frames {
        let frame = frame?;
        root.fill(&WHITE).map_err(|e| plot_error(path, e))?;
        let (map, bar) = root.split_horizontally(w);
        map.draw_text(
            &frame.caption,
            &("sans-serif", 15).into_font().color(&BLACK),
            (6, 8),
        )
        .map_err(|e| plot_error(path, e))?;
        let px = |x: f64, y: f64| {
            (
                ((x - x0) * scale).round() as i32,
                top as i32 + ((y1 - y) * scale).round() as i32,
            )
        };
        for &[x, y, r, v] in &frame.disks {
            let radius = (r * scale).round().max(1.0) as u32;
            let fill = colour(shade(v)).filled();
            map.draw(&Circle::new(px(x, y), radius, fill))
                .map_err(|e| plot_error(path, e))?;
        }
        map.draw(&Rectangle::new(
            [px(x0, y1), px(x1, y0)],
            BLACK.stroke_width(1),
        ))
        .map_err(|e| plot_error(path, e))?;
        colour_bar(&bar, spec.span, Some(&spec.colour_label), &colour)
            .map_err(|e| plot_error(path, e))?;
        root.present().map_err(|e| plot_error(path, e))?;
        count += 1;
    }
    Ok(count)
}

/// The colour map's position of `v` on the span `lo..hi`, in [0, 1] (computed in f64: values
/// beyond f32's range would make the map's own normalization NaN; a degenerate span gives the
/// middle).
fn shade(v: f64, lo: f64, hi: f64) -> f64 {
    let s = (v - lo) / (hi - lo);
    if s.is_finite() {
        s.clamp(0.0, 1.0)
    } else {
        0.5
    }
}
