//! `granular_edmd._core`, the compiled half of the Python package: scenes, runs (the GIL released, Ctrl-C checked between samples), stepping by hand, sweeps task by task, the f1 fits and the theory, on numpy arrays.
//!
//! The Python half (`python/granular_edmd/__init__.py`) wraps these in the package's API:
//! `Result` objects, progress bars, temporary folders for runs without one.

mod fits;
mod runs;
mod scene;
mod simulation;
mod sweeps;
mod theory;

use granular_edmd::error::Error;
use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::fits::*;
use crate::runs::*;
use crate::scene::*;
use crate::simulation::*;
use crate::sweeps::*;
use crate::theory::*;

create_exception!(
    _core,
    SceneError,
    PyValueError,
    "A scene key or value is refused; the message names the key, as the command line's does."
);
create_exception!(
    _core,
    CheckpointError,
    PyValueError,
    "A checkpoint cannot be used: damaged, of another version, of another scene, or missing."
);
create_exception!(
    _core,
    EngineError,
    PyRuntimeError,
    "The engine cannot go on: an inelastic collapse, a stall, or no events left."
);
create_exception!(
    _core,
    StallError,
    EngineError,
    "Simulated time stopped advancing while events went on (the engine's message says why and what to change)."
);
create_exception!(
    _core,
    CollapseError,
    EngineError,
    "An inelastic collapse: a few disks collided without end in finite time."
);
create_exception!(
    _core,
    FolderInUseError,
    PyRuntimeError,
    "Another run holds the run folder (its pid and host are in the message)."
);

/// The Python exception of a library error.
pub(crate) fn py_err(e: Error) -> PyErr {
    let message = e.to_string();
    match e {
        Error::Scene { .. } | Error::SceneSyntax { .. } => SceneError::new_err(message),
        Error::Checkpoint { .. } => CheckpointError::new_err(message),
        Error::Stall { .. } => StallError::new_err(message),
        Error::Collapse { .. } => CollapseError::new_err(message),
        Error::NoEvents
        | Error::EventLimit { .. }
        | Error::WallLimit { .. }
        | Error::Interrupted => EngineError::new_err(message),
        Error::Locked { .. } => FolderInUseError::new_err(message),
        Error::Io { path, source } => match source.raw_os_error() {
            // OSError(errno, strerror, filename) becomes its subclass (FileNotFoundError, …).
            Some(errno) => {
                let text = source.to_string();
                let strerror = text.split(" (os error").next().unwrap_or(&text).to_string();
                PyOSError::new_err((errno, strerror, path.display().to_string()))
            }
            None => PyOSError::new_err(message),
        },
        Error::InfeasiblePacking(_) | Error::InvalidState(_) | Error::Input(_) => {
            PyValueError::new_err(message)
        }
    }
}

/// The compiled half of the `granular_edmd` package.
#[pymodule]
pub(crate) fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyScene>()?;
    m.add_class::<PySimulation>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(resume, m)?)?;
    m.add_function(wrap_pyfunction!(fit_f1, m)?)?;
    m.add_function(wrap_pyfunction!(fit_run, m)?)?;
    m.add_function(wrap_pyfunction!(babic, m)?)?;
    m.add_function(wrap_pyfunction!(jenkins_richman_temperature, m)?)?;
    m.add_function(wrap_pyfunction!(haff_rate, m)?)?;
    m.add_function(wrap_pyfunction!(shear_state, m)?)?;
    m.add_function(wrap_pyfunction!(moment_source, m)?)?;
    m.add_function(wrap_pyfunction!(chute_moments, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_task, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_collect, m)?)?;
    m.add_function(wrap_pyfunction!(request_stop, m)?)?;
    m.add_function(wrap_pyfunction!(clear_stop, m)?)?;
    let py = m.py();
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("CheckpointError", py.get_type::<CheckpointError>())?;
    m.add("EngineError", py.get_type::<EngineError>())?;
    m.add("StallError", py.get_type::<StallError>())?;
    m.add("CollapseError", py.get_type::<CollapseError>())?;
    m.add("FolderInUseError", py.get_type::<FolderInUseError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
