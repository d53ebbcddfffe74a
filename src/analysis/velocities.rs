//! Velocities for the f1 fits: checks, NPY input, and Goldhirsch–Tan's density/temperature
//! windows over a run's snapshots.

use crate::error::{Error, Result};
use crate::model::geometry::Vec2;
use crate::model::particle::Particle;
use serde::Serialize;

/// Fewest velocities the Goldhirsch–Tan fit takes.
pub const MIN_PARTICLES: usize = 2000;

/// Checks a `(M, 2)` array of fluctuating velocities: at least `min` of them, all finite,
/// not all zero.
pub fn check(c: &[Vec2], min: usize) -> Result<()> {
    if c.len() < min {
        return Err(Error::Input(format!(
            "{} velocities: the fit needs at least {min} (Goldhirsch–Tan used ~10⁵ per window)",
            c.len()
        )));
    }
    if let Some(i) = c
        .iter()
        .position(|v| !(v[0].is_finite() && v[1].is_finite()))
    {
        return Err(Error::Input(format!(
            "velocity {i} is not finite: {:?}",
            c[i]
        )));
    }
    if c.iter().all(|v| v[0] == 0.0 && v[1] == 0.0) {
        return Err(Error::Input("all velocities are zero".into()));
    }
    Ok(())
}

/// The velocity scale: `√2 σ̂` with `σ̂` the robust standard deviation of a component
/// ([`super::screen::robust`]), which is `√⟨|c|²⟩` for a Gaussian and which no share of
/// outliers below one half can move far; `√⟨|c|²⟩` itself (without overflow or underflow for
/// any finite magnitudes) when more than half of the components are equal.
pub fn scale(c: &[Vec2]) -> f64 {
    let (_, sigma) = super::screen::robust(c);
    if sigma > 0.0 && sigma.is_finite() {
        return std::f64::consts::SQRT_2 * sigma;
    }
    rms(c)
}

fn rms(c: &[Vec2]) -> f64 {
    let top = c
        .iter()
        .map(|v| v[0].abs().max(v[1].abs()))
        .fold(0.0, f64::max);
    if top == 0.0 {
        return 0.0;
    }
    let mean = c
        .iter()
        .map(|v| (v[0] / top).powi(2) + (v[1] / top).powi(2))
        .sum::<f64>()
        / c.len() as f64;
    top * mean.sqrt()
}

/// A density or temperature window `centre ± half_width`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Window {
    /// Centre.
    pub centre: f64,
    /// Half width.
    pub half_width: f64,
}

impl Window {
    fn contains(&self, x: f64) -> bool {
        (x - self.centre).abs() <= self.half_width
    }
}

/// Steps 1–3 of the algorithm on snapshots: coarse-grain each on a `grid × grid` partition
/// of the box, keep the cells whose number density and temperature fall in the windows, and
/// return the fluctuating velocities `c = v − V_cell` of their particles, over all snapshots.
/// An empty or too small selection is an error that says how many cells and particles fell
/// in and suggests windows around the most populated density–temperature bin.
pub fn window_velocities(
    snapshots: &[Vec<Particle>],
    masses: &[f64],
    size: Vec2,
    grid: usize,
    density: Window,
    temperature: Window,
) -> Result<Vec<Vec2>> {
    // Cells finer than a tenth of the mean spacing hold no statistics (and a grid of 10⁸ a
    // side would not fit in memory).
    let particles = snapshots.iter().map(Vec::len).max().unwrap_or(0);
    let finest = crate::measure::fields::finest_grid(particles);
    if grid == 0 || grid > finest {
        return Err(Error::Input(format!(
            "--grid {grid}: from 1 to {finest} cells a side for {particles} particles (finer \
             cells than a tenth of the mean spacing hold no statistics)"
        )));
    }
    if !(size[0] > 0.0 && size[1] > 0.0 && size[0].is_finite() && size[1].is_finite()) {
        return Err(Error::Input(format!(
            "box {size:?}: sides must be positive and finite"
        )));
    }
    let cw = [size[0] / grid as f64, size[1] / grid as f64];
    let cell_of = |r: Vec2| {
        ((r[1] / cw[1]) as usize).min(grid - 1) * grid + ((r[0] / cw[0]) as usize).min(grid - 1)
    };
    let (mut out, mut cells, mut seen) = (Vec::new(), 0usize, Vec::new());
    for snap in snapshots {
        let fields = crate::measure::Fields::compute(snap, masses, size, grid, None);
        let keep: Vec<bool> = (0..grid * grid)
            .map(|c| {
                let (rho, t) = (fields.density[c], fields.temperature[c]);
                if t.is_finite() {
                    seen.push((rho, t));
                }
                t.is_finite() && density.contains(rho) && temperature.contains(t)
            })
            .collect();
        cells += keep.iter().filter(|k| **k).count();
        for p in snap {
            let c = cell_of(p.position);
            if keep[c] {
                let v = fields.velocity[c];
                out.push([p.velocity[0] - v[0], p.velocity[1] - v[1]]);
            }
        }
    }
    if out.len() < MIN_PARTICLES {
        return Err(Error::Input(format!(
            "the windows density {} ± {} and temperature {} ± {} hold {cells} cells and {} particles over {} snapshots (the fit needs {MIN_PARTICLES}); {}",
            density.centre,
            density.half_width,
            temperature.centre,
            temperature.half_width,
            out.len(),
            snapshots.len(),
            suggest(&seen)
        )));
    }
    Ok(out)
}

/// Suggests windows around the most populated bin of a 10 × 10 density–temperature histogram.
fn suggest(cells: &[(f64, f64)]) -> String {
    if cells.is_empty() {
        return "no cell has two or more particles: use a coarser grid".into();
    }
    let range = |f: &dyn Fn(&(f64, f64)) -> f64| {
        cells
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    };
    let ((r0, r1), (t0, t1)) = (range(&|c| c.0), range(&|c| c.1));
    let bins = 10usize;
    let idx = |v: f64, lo: f64, hi: f64| {
        if hi > lo {
            (((v - lo) / (hi - lo)) * bins as f64) as usize
        } else {
            0
        }
        .min(bins - 1)
    };
    let mut hist = vec![0usize; bins * bins];
    for c in cells {
        hist[idx(c.0, r0, r1) * bins + idx(c.1, t0, t1)] += 1;
    }
    let (best, count) = hist
        .iter()
        .enumerate()
        .max_by_key(|(_, n)| **n)
        .map(|(i, n)| (i, *n))
        .unwrap_or((0, 0));
    let (dr, dt) = ((r1 - r0) / bins as f64, (t1 - t0) / bins as f64);
    let (rc, tc) = (
        r0 + (best / bins) as f64 * dr + 0.5 * dr,
        t0 + (best % bins) as f64 * dt + 0.5 * dt,
    );
    format!(
        "the cells span density {r0:.4e}…{r1:.4e} and temperature {t0:.4e}…{t1:.4e}; the most populated bin ({count} cells) suggests density {rc:.4e} ± {:.4e} and temperature {tc:.4e} ± {:.4e}",
        0.5 * dr,
        0.5 * dt
    )
}

/// Velocities from an NPY array of shape `(M, 2)` (float32 or float64, C or Fortran order).
pub fn velocities_from_npy(path: &std::path::Path) -> Result<Vec<Vec2>> {
    crate::io::npy::read_pairs(path, "fluctuating velocities")
}

/// The fluctuating velocities of the cells of a measured periodic run's snapshots (its folder
/// `run`: `snapshots/` and `summary.json`, for the box) inside the density and temperature
/// windows, on a `grid` × `grid` coarse-graining: what `granular-edmd fit --run` fits.
pub fn run_window_velocities(
    run: &std::path::Path,
    grid: usize,
    density: Window,
    temperature: Window,
) -> Result<Vec<Vec2>> {
    let path = run.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| crate::error::Error::io(&path, e))?;
    let summary: crate::scenes::periodic::PeriodicSummary = serde_json::from_str(&text)
        .map_err(|e| crate::error::Error::Input(format!("{}: {e}", path.display())))?;
    let snaps = crate::io::snapshot::read(run)?;
    window_velocities(
        &snaps.frames,
        &snaps.masses(),
        summary.box_size,
        grid,
        density,
        temperature,
    )
}
