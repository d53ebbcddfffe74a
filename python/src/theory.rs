//! The closed-form theory: Babic's solution for a Couette scene, Jenkins–Richman, Haff.

use crate::scene::*;
use crate::{SceneError, py_err};
use granular_edmd::scenes::AnyScene;
use granular_edmd::scenes::periodic::BoundaryKind;
use pyo3::prelude::*;

/// Babic's steady kinetic theory for a Couette scene, as `granular-edmd theory --json`
/// prints it.
#[pyfunction]
pub(crate) fn babic(py: Python<'_>, scene: &PyScene) -> PyResult<String> {
    let AnyScene::Couette(s) = &scene.scene else {
        return Err(SceneError::new_err(format!(
            "Babic's theory is for Couette scenes; `{}` is a {} scene",
            scene.scene.name(),
            scene.scene.kind().describe()
        )));
    };
    let solution = py.detach(|| s.theory()).map_err(py_err)?;
    // Plain data (NaN becomes null): cannot fail.
    Ok(serde_json::to_string(&solution).expect("plain data"))
}

/// Jenkins & Richman's dilute simple-shear temperature `T` (Grad closure) at restitution
/// `e`, area fraction `nu`, diameter `sigma` and shear rate.
#[pyfunction]
pub(crate) fn jenkins_richman_temperature(e: f64, nu: f64, sigma: f64, shear_rate: f64) -> f64 {
    granular_edmd::theory::dilute_shear_temperature(e, nu, sigma, shear_rate)
}

/// The arguments of [`jenkins_richman_temperature`] for a sheared periodic scene:
/// `(restitution, area fraction, diameter, shear rate)`, the diameter of its first species.
#[pyfunction]
pub(crate) fn shear_state(scene: &PyScene) -> PyResult<(f64, f64, f64, f64)> {
    use granular_edmd::model::boundary::Boundary;
    match &scene.scene {
        AnyScene::Periodic(s) if s.boundary.kind == BoundaryKind::LeesEdwards => {
            let (species, _) = s.species();
            Ok((
                s.collision.restitution,
                s.system.area_fraction,
                species[0].diameter,
                s.lees_edwards().shear_rate(),
            ))
        }
        other => Err(SceneError::new_err(format!(
            "`{}` is not a sheared periodic scene (boundary.kind = \"lees_edwards\")",
            other.name()
        ))),
    }
}

/// Haff's cooling rate per collision, `d ln T / d(C/N)`, with the 2D Sonine correction.
#[pyfunction]
pub(crate) fn haff_rate(e: f64) -> f64 {
    granular_edmd::theory::haff_slope_per_collision(e)
}

/// The collisional source `χ(m C_i C_j)` of the method of moments (Strumendo & Canu Eq. 19)
/// for a homogeneous state, as a `dim × dim` numpy array: the closed form of
/// `granular_edmd::theory::moments`, with the terms quadratic in b.
#[pyfunction]
#[pyo3(signature = (dim, restitution, density, diameter, moments, mass=1.0, g0=1.0))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn moment_source<'py>(
    py: Python<'py>,
    dim: usize,
    restitution: f64,
    density: f64,
    diameter: f64,
    moments: numpy::PyReadonlyArray2<'py, f64>,
    mass: f64,
    g0: f64,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    use granular_edmd::theory::moments::{Grains, State, closed_form};
    use numpy::{PyUntypedArrayMethods, ToPyArray};
    let shape = moments.shape();
    if shape != [dim, dim] {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "M has shape {shape:?}; expected ({dim}, {dim}) for dim = {dim}"
        )));
    }
    let view = moments.as_array();
    let mut m = [[0.0; 3]; 3];
    for i in 0..dim.min(3) {
        for j in 0..dim.min(3) {
            m[i][j] = view[[i, j]];
        }
    }
    let state = State {
        dim,
        density,
        velocity: [0.0; 3],
        moments: m,
    };
    let grains = Grains {
        diameter,
        mass,
        restitution,
        g0,
    };
    let chi = closed_form(&state, &grains, true)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    let out = numpy::ndarray::Array2::from_shape_fn((dim, dim), |(i, j)| chi.second[i][j]);
    Ok(out.to_pyarray(py))
}
