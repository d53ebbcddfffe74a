//! `fit_f1` and `fit_run`: both f1 fits on a numpy array or a run's windows.

use crate::py_err;
use crate::simulation::*;
use granular_edmd::analysis::f1_likelihood::LikelihoodOptions;
use granular_edmd::analysis::f1_report::{self, Method};
use granular_edmd::analysis::goldhirsch_tan::FitOptions;
use granular_edmd::analysis::screen::Outliers;
use granular_edmd::analysis::velocities::Window;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;

/// Fits f1 to fluctuating velocities as `granular-edmd fit` does; returns `fit.json`'s text
/// (the Goldhirsch–Tan block at its top level, the likelihood fit under `"mle"`).
#[pyfunction]
#[pyo3(signature = (velocities, method="mle", harmonics=None, speed_window=None, bootstrap=16, outliers="auto"))]
pub(crate) fn fit_f1(
    py: Python<'_>,
    velocities: &Bound<'_, PyAny>,
    method: &str,
    harmonics: Option<usize>,
    speed_window: Option<(f64, f64)>,
    bootstrap: usize,
    outliers: &str,
) -> PyResult<String> {
    let c = pairs(velocities)?;
    let fit = Fit {
        method,
        harmonics,
        speed_window,
        bootstrap,
        outliers,
    };
    fit_pairs(py, &c, &fit, None)
}

/// The fit's keyword arguments, as Python gave them.
pub(crate) struct Fit<'a> {
    pub(crate) method: &'a str,
    pub(crate) harmonics: Option<usize>,
    pub(crate) speed_window: Option<(f64, f64)>,
    pub(crate) bootstrap: usize,
    pub(crate) outliers: &'a str,
}

pub(crate) fn fit_pairs(
    py: Python<'_>,
    c: &[[f64; 2]],
    fit: &Fit<'_>,
    window: Option<[Window; 2]>,
) -> PyResult<String> {
    let method: Method = fit.method.parse().map_err(PyValueError::new_err)?;
    let outliers: Outliers = fit.outliers.parse().map_err(PyValueError::new_err)?;
    let (harmonics, bootstrap) = (fit.harmonics, fit.bootstrap);
    let speed_window = match fit.speed_window {
        None => [0.0, f64::INFINITY],
        Some((a, b)) if a >= 0.0 && b > a => [a, b],
        Some((a, b)) => {
            return Err(PyValueError::new_err(format!(
                "speed_window = ({a}, {b}): need 0 ≤ vmin < vmax"
            )));
        }
    };
    let options = LikelihoodOptions {
        harmonics,
        speed_window,
    };
    let (mut report, _) = py
        .detach(|| {
            f1_report::fit(
                c,
                method,
                FitOptions { bootstrap, seed: 1 },
                &options,
                outliers,
            )
        })
        .map_err(py_err)?;
    report.window = window;
    // Plain data with string keys (NaN becomes null): cannot fail.
    Ok(serde_json::to_string(&report).expect("fit serializes"))
}

/// Fits f1 to the cells of a measured periodic run in the density and temperature windows
/// (`(centre, half_width)` each), as `granular-edmd fit --run OUT` does; returns `fit.json`'s
/// text.
#[pyfunction]
#[pyo3(signature = (out, density, temperature, grid=100, method="mle", harmonics=None, speed_window=None, bootstrap=16, outliers="auto"))]
#[allow(clippy::too_many_arguments)] // the keyword arguments of the Python function
pub(crate) fn fit_run(
    py: Python<'_>,
    out: PathBuf,
    density: (f64, f64),
    temperature: (f64, f64),
    grid: usize,
    method: &str,
    harmonics: Option<usize>,
    speed_window: Option<(f64, f64)>,
    bootstrap: usize,
    outliers: &str,
) -> PyResult<String> {
    let window = |(centre, half_width): (f64, f64), what: &str| {
        if centre.is_finite() && half_width.is_finite() && half_width > 0.0 {
            Ok(Window { centre, half_width })
        } else {
            Err(PyValueError::new_err(format!(
                "{what} = ({centre}, {half_width}): a finite centre and a positive half width"
            )))
        }
    };
    let (d, t) = (
        window(density, "density")?,
        window(temperature, "temperature")?,
    );
    let c = py
        .detach(|| granular_edmd::analysis::velocities::run_window_velocities(&out, grid, d, t))
        .map_err(py_err)?;
    let fit = Fit {
        method,
        harmonics,
        speed_window,
        bootstrap,
        outliers,
    };
    fit_pairs(py, &c, &fit, Some([d, t]))
}
