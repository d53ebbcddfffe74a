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

/// The method of moments' steady dilute chute (Strumendo & Canu Eqs. 34–39) as JSON: the
/// profiles of `granular_edmd::theory::moments::chute`, in units of the grain diameter and
/// gravity. With `experiment` ("azanza" or "drake") the boundary values, slope and
/// restitution are the paper's Tables I–II, and the given ones override them.
#[pyfunction]
#[pyo3(signature = (experiment=None, dim=3, angle=None, restitution=None, solid_fraction=None, temperature=None, velocity=None, b_xx=None, b_yy=None, b_xy=None, zero_load=false, height=30.0, step=0.02, k_bar=1.0, interval="truncated", gradients=true, own_centre=true, quadratic=true, plate_friction=0.0))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn chute_moments(
    experiment: Option<&str>,
    dim: usize,
    angle: Option<f64>,
    restitution: Option<f64>,
    solid_fraction: Option<f64>,
    temperature: Option<f64>,
    velocity: Option<f64>,
    b_xx: Option<f64>,
    b_yy: Option<f64>,
    b_xy: Option<f64>,
    zero_load: bool,
    height: f64,
    step: f64,
    k_bar: f64,
    interval: &str,
    gradients: bool,
    own_centre: bool,
    quadratic: bool,
    plate_friction: f64,
) -> PyResult<String> {
    use granular_edmd::theory::moments::chute::{Base, ChuteOptions, ChuteProblem, Interval};
    use granular_edmd::theory::moments::experiments::Experiment;
    let value = |e: String| pyo3::exceptions::PyValueError::new_err(e);
    let setup = experiment
        .map(Experiment::parse)
        .transpose()
        .map_err(|e| value(e.to_string()))?
        .map(|e| e.setup(dim));
    let need = |given: Option<f64>, from: Option<f64>, name: &str| {
        given
            .or(from)
            .ok_or_else(|| value(format!("chute_moments: give {name} (or an experiment)")))
    };
    let p = setup.map(|s| s.problem);
    let b = p.map(|p| p.base);
    let mut problem = ChuteProblem {
        dim,
        angle: need(angle, p.map(|p| p.angle), "angle")?,
        restitution: need(restitution, p.map(|p| p.restitution), "restitution")?,
        base: Base {
            solid_fraction: need(
                solid_fraction,
                b.map(|b| b.solid_fraction),
                "solid_fraction",
            )?,
            temperature: need(temperature, b.map(|b| b.temperature), "temperature")?,
            velocity: need(velocity, b.map(|b| b.velocity), "velocity")?,
            b_yy: need(b_yy, b.map(|b| b.b_yy), "b_yy")?,
            b_xx: 0.0,
            b_xy: b_xy.or(b.and_then(|b| b.b_xy)),
        },
        height,
        plate_friction,
        plate_retardation: 0.0,
    };
    problem.base.b_xx = b_xx.or(b.map(|b| b.b_xx)).unwrap_or(if dim == 2 {
        -problem.base.b_yy
    } else {
        f64::NAN
    });
    if !problem.base.b_xx.is_finite() {
        return Err(value(
            "chute_moments: give b_xx (or an experiment) in 3D".into(),
        ));
    }
    if zero_load {
        problem.base.b_xy = None;
    }
    let mut options = ChuteOptions {
        interval: match interval {
            "truncated" => Interval::Truncated,
            "maxwellian" => Interval::Maxwellian,
            "enskog" => Interval::Enskog,
            v => {
                return Err(value(format!(
                    "interval '{v}': truncated, maxwellian or enskog"
                )));
            }
        },
        k_bar,
        step,
        ..ChuteOptions::default()
    };
    options.source.gradients = gradients;
    options.source.own_centre = own_centre;
    options.source.quadratic = quadratic;
    let profile = problem.solve(&options).map_err(|e| value(e.to_string()))?;
    let mut json = serde_json::to_value(&profile).expect("plain data");
    if let Some(s) = setup {
        json["diameter_m"] = s.diameter.into();
        json["gravity"] = s.gravity.into();
        json["base_height"] = s.base_height.into();
    }
    Ok(json.to_string())
}
