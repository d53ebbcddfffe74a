//! `Scene`: a scene of any kind, from a bundled name, a file or TOML text, with keys set from Python values.

use crate::{SceneError, py_err};
use granular_edmd::scenes::AnyScene;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::PathBuf;

/// A scene of any kind.
#[pyclass(name = "Scene", module = "granular_edmd._core")]
#[derive(Clone)]
pub(crate) struct PyScene {
    pub(crate) scene: AnyScene,
}

#[pymethods]
impl PyScene {
    /// The bundled scene `name` (`system_i`, `babic_case_i`, `chute_azanza`, …; see
    /// `Scene.bundled_names()`).
    #[staticmethod]
    pub(crate) fn bundled(name: &str) -> PyResult<Self> {
        let text = granular_edmd::scenes::bundled(name).ok_or_else(|| {
            SceneError::new_err(format!(
                "no bundled scene `{name}`: one of {}",
                bundled_names().join(", ")
            ))
        })?;
        Self::from_toml(text)
    }

    /// The names of the bundled scenes.
    #[staticmethod]
    pub(crate) fn bundled_names() -> Vec<&'static str> {
        bundled_names()
    }

    /// A scene file of any kind.
    #[staticmethod]
    pub(crate) fn load(path: PathBuf) -> PyResult<Self> {
        let scene = AnyScene::load(&path, &[]).map_err(py_err)?;
        Ok(Self { scene })
    }

    /// A scene from TOML text.
    #[staticmethod]
    pub(crate) fn from_toml(text: &str) -> PyResult<Self> {
        let scene = AnyScene::parse(text, "<toml text>", &[]).map_err(py_err)?;
        Ok(Self { scene })
    }

    /// Sets several keys at once, validated together (as several `--set` do: for keys that
    /// bound each other, e.g. `run.duration` and `run.profile_window`); values as in
    /// [`Self::set`].
    pub(crate) fn update(&mut self, values: &Bound<'_, PyDict>) -> PyResult<()> {
        let mut overrides = Vec::with_capacity(values.len());
        for (k, v) in values.iter() {
            overrides.push(assignment(&k.extract::<String>()?, &v)?);
        }
        self.scene = self.scene.with_overrides(&overrides).map_err(py_err)?;
        Ok(())
    }

    /// Sets `key` to `value`, as `--set key=value` does (same keys, same validation): a
    /// string is read as the command line reads its text (TOML, or a bare word), a number,
    /// bool, list or dict as that TOML value.
    pub(crate) fn set(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.scene = self
            .scene
            .with_overrides(&[assignment(key, value)?])
            .map_err(py_err)?;
        Ok(())
    }

    /// The scene as TOML (what `scene.toml` of its run folder holds).
    pub(crate) fn to_toml(&self) -> PyResult<String> {
        self.scene.to_toml().map_err(py_err)
    }

    /// `"periodic"`, `"couette"` or `"chute"`.
    #[getter]
    pub(crate) fn kind(&self) -> &'static str {
        self.scene.kind().name()
    }

    /// The scene's name (its run folder's name under `out/`).
    #[getter]
    pub(crate) fn name(&self) -> String {
        self.scene.name().to_string()
    }

    pub(crate) fn __repr__(&self) -> String {
        format!("Scene({:?}, kind={:?})", self.scene.name(), self.kind())
    }

    pub(crate) fn __eq__(&self, other: &Self) -> bool {
        self.scene == other.scene
    }
}

pub(crate) fn bundled_names() -> Vec<&'static str> {
    granular_edmd::scenes::BUNDLED
        .iter()
        .map(|(n, _)| *n)
        .collect()
}

/// `key=value` as `--set` takes it: a string as it stands (TOML, or a bare word), any other
/// value (bool, int, float, list/tuple, dict) as its TOML literal.
pub(crate) fn assignment(key: &str, value: &Bound<'_, PyAny>) -> PyResult<String> {
    let text = match value.cast::<PyString>() {
        Ok(s) => s.extract::<String>()?,
        Err(_) => to_toml_value(value)?.to_string(),
    };
    Ok(format!("{key}={text}"))
}

pub(crate) fn to_toml_value(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    use toml::Value;
    Ok(if v.is_instance_of::<PyBool>() {
        Value::Boolean(v.extract()?)
    } else if v.is_instance_of::<PyInt>() {
        Value::Integer(v.extract()?)
    } else if v.is_instance_of::<PyFloat>() {
        Value::Float(v.extract()?)
    } else if let Ok(s) = v.cast::<PyString>() {
        Value::String(s.extract()?)
    } else if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        Value::Array(
            v.try_iter()?
                .map(|x| to_toml_value(&x?))
                .collect::<PyResult<_>>()?,
        )
    } else if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            t.insert(k.extract()?, to_toml_value(&x)?);
        }
        Value::Table(t)
    } else if let Ok(f) = v.extract::<f64>() {
        // numpy scalars and other numbers.
        Value::Float(f)
    } else {
        return Err(PyTypeError::new_err(format!(
            "a scene value is a bool, int, float, str, list or dict, not {}",
            v.get_type().name()?
        )));
    })
}
