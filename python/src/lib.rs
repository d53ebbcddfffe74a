//! `granular_edmd._core`, the compiled half of the Python package: scenes, runs (the GIL released, Ctrl-C checked between samples), stepping by hand, the f1 fits and the theory, on numpy arrays.
//!
//! The Python half (`python/granular_edmd/__init__.py`) wraps these in the package's API:
//! `Result` objects, progress bars, temporary folders for runs without one.

use granular_edmd::analysis::f1_likelihood::LikelihoodOptions;
use granular_edmd::analysis::f1_report::{self, Method};
use granular_edmd::analysis::goldhirsch_tan::FitOptions;
use granular_edmd::analysis::velocities::Window;
use granular_edmd::engine::{EngineOptions, Simulation as Sim};
use granular_edmd::error::Error;
use granular_edmd::io::checkpoint;
use granular_edmd::model::boundary::{LeesEdwards, Periodic};
use granular_edmd::model::law::AnyLaw;
use granular_edmd::runner::dispatch::{Engine, choose_calendar};
use granular_edmd::runner::stop::{self, Stop};
use granular_edmd::scenes::periodic::{BoundaryKind, PeriodicScene};
use granular_edmd::scenes::{AnyScene, KindWork, Progress, SceneKind};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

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
fn py_err(e: Error) -> PyErr {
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

/// A scene of any kind.
#[pyclass(name = "Scene", module = "granular_edmd._core")]
#[derive(Clone)]
struct PyScene {
    scene: AnyScene,
}

#[pymethods]
impl PyScene {
    /// The bundled scene `name` (`system_i`, `babic_case_i`, `chute_azanza`, …; see
    /// `Scene.bundled_names()`).
    #[staticmethod]
    fn bundled(name: &str) -> PyResult<Self> {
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
    fn bundled_names() -> Vec<&'static str> {
        bundled_names()
    }

    /// A scene file of any kind.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let scene = AnyScene::load(&path, &[]).map_err(py_err)?;
        Ok(Self { scene })
    }

    /// A scene from TOML text.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<Self> {
        let scene = AnyScene::parse(text, "<toml text>", &[]).map_err(py_err)?;
        Ok(Self { scene })
    }

    /// Sets several keys at once, validated together (as several `--set` do: for keys that
    /// bound each other, e.g. `run.duration` and `run.profile_window`); values as in
    /// [`Self::set`].
    fn update(&mut self, values: &Bound<'_, PyDict>) -> PyResult<()> {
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
    fn set(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.scene = self
            .scene
            .with_overrides(&[assignment(key, value)?])
            .map_err(py_err)?;
        Ok(())
    }

    /// The scene as TOML (what `scene.toml` of its run folder holds).
    fn to_toml(&self) -> PyResult<String> {
        self.scene.to_toml().map_err(py_err)
    }

    /// `"periodic"`, `"couette"` or `"chute"`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.scene.kind().name()
    }

    /// The scene's name (its run folder's name under `out/`).
    #[getter]
    fn name(&self) -> String {
        self.scene.name().to_string()
    }

    fn __repr__(&self) -> String {
        format!("Scene({:?}, kind={:?})", self.scene.name(), self.kind())
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.scene == other.scene
    }
}

fn bundled_names() -> Vec<&'static str> {
    granular_edmd::scenes::BUNDLED
        .iter()
        .map(|(n, _)| *n)
        .collect()
}

/// `key=value` as `--set` takes it: a string as it stands (TOML, or a bare word), any other
/// value (bool, int, float, list/tuple, dict) as its TOML literal.
fn assignment(key: &str, value: &Bound<'_, PyAny>) -> PyResult<String> {
    let text = match value.cast::<PyString>() {
        Ok(s) => s.extract::<String>()?,
        Err(_) => to_toml_value(value)?.to_string(),
    };
    Ok(format!("{key}={text}"))
}

fn to_toml_value(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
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

/// Calls the Python progress callback and checks for Ctrl-C at most every 0.1 s, from a run
/// that released the GIL. A KeyboardInterrupt (or the callback's own error) asks the run to
/// stop at its next sample boundary; the error is kept for raising once the run is over.
struct Watch<'a> {
    callback: Option<&'a Py<PyAny>>,
    last: Option<Instant>,
    pending: Option<PyErr>,
}

impl Watch<'_> {
    fn see(&mut self, p: Progress) {
        let due = self
            .last
            .is_none_or(|t| t.elapsed() >= Duration::from_millis(100));
        if !due && p.done < p.total {
            return;
        }
        self.last = Some(Instant::now());
        Python::attach(|py| {
            if self.pending.is_some() {
                return;
            }
            let result = py.check_signals().and_then(|()| match self.callback {
                Some(cb) => cb.call1(py, (p.done, p.total, p.phase)).map(drop),
                None => Ok(()),
            });
            if let Err(e) = result {
                stop::request_stop_for(Stop::Interrupt);
                self.pending = Some(e);
            }
        });
    }
}

/// Runs `scene` (or continues the checkpoint in `out`) into `out` with the GIL released;
/// returns `summary.json`'s text. A KeyboardInterrupt during the run stops it at its next
/// sample boundary, with a checkpoint, and is raised.
fn run_in(
    py: Python<'_>,
    scene: &AnyScene,
    out: &Path,
    checkpoint: Option<&checkpoint::Checkpoint>,
    progress: Option<&Py<PyAny>>,
) -> PyResult<String> {
    /// A run waiting for the type of its scene's kind.
    struct Run<'a, 'w> {
        scene: &'a AnyScene,
        out: &'a Path,
        checkpoint: Option<&'a checkpoint::Checkpoint>,
        watch: &'a mut Watch<'w>,
    }
    impl KindWork for Run<'_, '_> {
        type Output = granular_edmd::error::Result<String>;
        fn run<K: SceneKind>(self) -> Self::Output {
            let scene = K::of_any(self.scene).expect("a scene of its own kind");
            let summary = scene.run_in(self.out, self.checkpoint, &mut |p| self.watch.see(p))?;
            // Plain structs with string keys (NaN becomes null): cannot fail.
            Ok(serde_json::to_string(&summary).expect("summary serializes"))
        }
    }
    let mut watch = Watch {
        callback: progress,
        last: None,
        pending: None,
    };
    let result = py.detach(|| {
        scene.kind().work(Run {
            scene,
            out,
            checkpoint,
            watch: &mut watch,
        })
    });
    // The request was this run's; later runs go to their end.
    if watch.pending.is_some() {
        stop::clear_stop();
    }
    match (watch.pending, result) {
        (Some(e), _) => Err(e),
        (None, r) => r.map_err(py_err),
    }
}

/// Runs a scene into `out` (created if need be) as `granular-edmd run SCENE --out OUT` does:
/// every output file, checkpoints as the scene asks; returns `summary.json`'s text.
#[pyfunction]
#[pyo3(signature = (scene, out, progress=None))]
fn run(
    py: Python<'_>,
    scene: &PyScene,
    out: PathBuf,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    run_in(py, &scene.scene, &out, None, progress.as_ref())
}

/// Continues the run in `out` as `granular-edmd run --resume OUT` does; returns
/// `summary.json`'s text (a complete run's as it is).
#[pyfunction]
#[pyo3(signature = (out, progress=None))]
fn resume(py: Python<'_>, out: PathBuf, progress: Option<Py<PyAny>>) -> PyResult<String> {
    if !checkpoint::any(&out) {
        let summary = out.join("summary.json");
        if let Ok(text) = std::fs::read_to_string(&summary)
            && serde_json::from_str::<serde_json::Value>(&text).is_ok_and(|v| v["complete"] == true)
        {
            return Ok(text);
        }
        // Killed before its first checkpoint: the same run again, from its scene.
        if let Some(scene) = AnyScene::of_folder(&out).map_err(py_err)? {
            return run_in(py, &scene, &out, None, progress.as_ref());
        }
    }
    let ck = checkpoint::latest(&out).map_err(py_err)?;
    let scene = AnyScene::of_checkpoint(&ck).map_err(py_err)?;
    run_in(py, &scene, &out, Some(&ck), progress.as_ref())
}

/// The engine of a periodic scene, stepped by hand.
enum Stepper {
    Periodic(Engine<Periodic>),
    Sheared(Engine<LeesEdwards>),
}

/// Calls `$body` with the engine inside a [`Stepper`], whatever its boundary.
macro_rules! with_engine {
    ($s:expr, $sim:ident => $body:expr) => {
        match $s {
            Stepper::Periodic($sim) => $body,
            Stepper::Sheared($sim) => $body,
        }
    };
}

/// A periodic scene's initial state in the engine, advanced by hand.
#[pyclass(name = "Simulation", module = "granular_edmd._core", unsendable)]
struct PySimulation {
    engine: Stepper,
    n: usize,
    /// The time the last `advance(time=…)` went to (the engine's clock stands at the last
    /// event before it); `None` after an advance by collisions.
    at: Option<f64>,
}

fn build<B: granular_edmd::model::boundary::Boundary>(
    scene: &PeriodicScene,
    boundary: B,
) -> granular_edmd::error::Result<Engine<B>> {
    let (species, counts) = scene.species();
    let i = &scene.initial;
    let particles =
        granular_edmd::model::init::particles(&boundary, &species, &counts, i.temperature, i.seed)?;
    let c = &scene.collision;
    let options = EngineOptions {
        cell_size: scene.engine.cell_size,
        reorder: scene.engine.reorder,
        ..EngineOptions::default()
    };
    let law = AnyLaw::choose(c.restitution, c.tc, c.g_min);
    let mut sim = Sim::with_calendar(boundary, law, &species, &particles, options)?;
    choose_calendar(&mut sim, scene.engine.calendar);
    scene.make_rough(&mut sim, &particles)?;
    Ok(sim)
}

#[pymethods]
impl PySimulation {
    /// The initial state of a periodic scene (its boundary, species, initial temperature
    /// and seed, collision law and engine keys), at time 0, restitution in force.
    #[new]
    fn new(scene: &PyScene) -> PyResult<Self> {
        let AnyScene::Periodic(s) = &scene.scene else {
            return Err(SceneError::new_err(format!(
                "Simulation steps periodic scenes; `{}` is a {} scene: run it with run()",
                scene.scene.name(),
                scene.scene.kind().describe()
            )));
        };
        s.validate().map_err(py_err)?;
        let engine = match s.boundary.kind {
            BoundaryKind::Periodic => Stepper::Periodic(
                build(
                    s,
                    Periodic {
                        size: s.system.box_size,
                    },
                )
                .map_err(py_err)?,
            ),
            BoundaryKind::LeesEdwards => {
                Stepper::Sheared(build(s, s.lees_edwards()).map_err(py_err)?)
            }
        };
        let n = with_engine!(&engine, sim => sim.particles().len());
        Ok(Self {
            engine,
            n,
            at: None,
        })
    }

    /// Advances by `collisions` more collisions or to simulated `time` (exactly one of the
    /// two), with the GIL released; Ctrl-C is checked between pieces of the advance and
    /// raises KeyboardInterrupt (the state is then wherever the last piece ended).
    #[pyo3(signature = (*, collisions=None, time=None))]
    fn advance(
        &mut self,
        py: Python<'_>,
        collisions: Option<u64>,
        time: Option<f64>,
    ) -> PyResult<()> {
        let chunk = (self.n as u64).max(1000);
        match (collisions, time) {
            (Some(c), None) => {
                let mut left = c;
                while left > 0 {
                    let k = left.min(chunk);
                    py.detach(
                        || with_engine!(&mut self.engine, sim => sim.run_collisions(k, &mut ())),
                    )
                    .map_err(py_err)?;
                    left -= k;
                    self.at = None;
                    py.check_signals()?;
                }
                Ok(())
            }
            (None, Some(t)) => {
                let now = self.time();
                if !(t.is_finite() && t >= now) {
                    return Err(PyValueError::new_err(format!(
                        "time = {t}: a finite time at or after the present, {now}"
                    )));
                }
                // Sixteen pieces, so that Ctrl-C is heard while a long advance runs.
                for k in 1..=16 {
                    let target = if k == 16 {
                        t
                    } else {
                        now + (t - now) * k as f64 / 16.0
                    };
                    py.detach(
                        || with_engine!(&mut self.engine, sim => sim.run_until(target, &mut ())),
                    )
                    .map_err(py_err)?;
                    self.at = Some(target);
                    py.check_signals()?;
                }
                Ok(())
            }
            _ => Err(PyValueError::new_err(
                "give exactly one of collisions=… or time=…",
            )),
        }
    }

    /// Simulated time.
    #[getter]
    fn time(&self) -> f64 {
        self.at
            .unwrap_or_else(|| with_engine!(&self.engine, sim => sim.time()))
    }

    /// Collisions so far.
    #[getter]
    fn collisions(&self) -> u64 {
        with_engine!(&self.engine, sim => sim.counts().collision)
    }

    /// Positions at [`Self::time`], `(N, 2)` float64, disks in id order, folded into the
    /// box: a new array (a copy of the state) on every read.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.column(py, |p| p.position)
    }

    /// Velocities, `(N, 2)` float64 (lab frame under shear): a new array on every read.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.column(py, |p| p.velocity)
    }

    /// Species index of every disk, `(N,)` uint32.
    #[getter]
    fn species<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        let s: Vec<u32> = with_engine!(&self.engine, sim => sim.particles_at(sim.time()).iter().map(|p| p.species).collect());
        PyArray1::from_vec(py, s)
    }

    /// Angular velocities `(N,)` float64 in id order (counter-clockwise positive), a new
    /// array on every read; `None` for smooth disks, which carry no spin.
    #[getter]
    fn spins<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        let w = with_engine!(&self.engine, sim => sim.spins())?;
        Some(PyArray1::from_vec(py, w))
    }

    /// Rotational temperature `Σ I (ω − ⟨ω⟩)²/N` of rough disks; `None` for smooth ones.
    #[getter]
    fn rotational_temperature(&self) -> Option<f64> {
        with_engine!(&self.engine, sim => sim.rotational_temperature())
    }

    /// Mean peculiar kinetic energy per disk, `T`.
    #[getter]
    fn temperature(&self) -> f64 {
        with_engine!(&self.engine, sim =>
            granular_edmd::scenes::periodic::temperature_and_flatness(sim).0)
    }

    /// Number of disks.
    fn __len__(&self) -> usize {
        self.n
    }
}

impl PySimulation {
    fn column<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(&granular_edmd::model::particle::Particle) -> [f64; 2],
    ) -> Bound<'py, PyArray2<f64>> {
        let t = self.time();
        let flat: Vec<f64> =
            with_engine!(&self.engine, sim => sim.particles_at(t).iter().flat_map(&f).collect());
        let n = flat.len() / 2;
        PyArray1::from_vec(py, flat)
            .reshape([n, 2])
            .expect("2 n values reshape to (n, 2)")
    }
}

/// Fluctuating velocities from an `(M, 2)` float64 or float32 array.
fn pairs(v: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 2]>> {
    let read = |a: PyReadonlyArray2<'_, f64>| -> PyResult<Vec<[f64; 2]>> {
        if a.shape()[1] != 2 {
            return Err(PyValueError::new_err(format!(
                "velocities of shape {:?}: expected (M, 2)",
                a.shape()
            )));
        }
        Ok(a.as_array()
            .rows()
            .into_iter()
            .map(|r| [r[0], r[1]])
            .collect())
    };
    if let Ok(a) = v.extract::<PyReadonlyArray2<'_, f64>>() {
        return read(a);
    }
    if let Ok(a) = v.extract::<PyReadonlyArray2<'_, f32>>() {
        if a.shape()[1] != 2 {
            return Err(PyValueError::new_err(format!(
                "velocities of shape {:?}: expected (M, 2)",
                a.shape()
            )));
        }
        return Ok(a
            .as_array()
            .rows()
            .into_iter()
            .map(|r| [f64::from(r[0]), f64::from(r[1])])
            .collect());
    }
    Err(PyTypeError::new_err(
        "velocities: a numpy array of shape (M, 2), float32 or float64",
    ))
}

/// Fits f1 to fluctuating velocities as `granular-edmd fit` does; returns `fit.json`'s text
/// (the Goldhirsch–Tan block at its top level, the likelihood fit under `"mle"`).
#[pyfunction]
#[pyo3(signature = (velocities, method="mle", harmonics=None, speed_window=None, bootstrap=16))]
fn fit_f1(
    py: Python<'_>,
    velocities: &Bound<'_, PyAny>,
    method: &str,
    harmonics: Option<usize>,
    speed_window: Option<(f64, f64)>,
    bootstrap: usize,
) -> PyResult<String> {
    let c = pairs(velocities)?;
    fit_pairs(py, &c, method, harmonics, speed_window, bootstrap, None)
}

fn fit_pairs(
    py: Python<'_>,
    c: &[[f64; 2]],
    method: &str,
    harmonics: Option<usize>,
    speed_window: Option<(f64, f64)>,
    bootstrap: usize,
    window: Option<[Window; 2]>,
) -> PyResult<String> {
    let method: Method = method.parse().map_err(PyValueError::new_err)?;
    let speed_window = match speed_window {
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
        .detach(|| f1_report::fit(c, method, FitOptions { bootstrap, seed: 1 }, &options))
        .map_err(py_err)?;
    report.window = window;
    // Plain data with string keys (NaN becomes null): cannot fail.
    Ok(serde_json::to_string(&report).expect("fit serializes"))
}

/// Fits f1 to the cells of a measured periodic run in the density and temperature windows
/// (`(centre, half_width)` each), as `granular-edmd fit --run OUT` does; returns `fit.json`'s
/// text.
#[pyfunction]
#[pyo3(signature = (out, density, temperature, grid=100, method="mle", harmonics=None, speed_window=None, bootstrap=16))]
#[allow(clippy::too_many_arguments)] // the keyword arguments of the Python function
fn fit_run(
    py: Python<'_>,
    out: PathBuf,
    density: (f64, f64),
    temperature: (f64, f64),
    grid: usize,
    method: &str,
    harmonics: Option<usize>,
    speed_window: Option<(f64, f64)>,
    bootstrap: usize,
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
    fit_pairs(
        py,
        &c,
        method,
        harmonics,
        speed_window,
        bootstrap,
        Some([d, t]),
    )
}

/// Babic's steady kinetic theory for a Couette scene, as `granular-edmd theory --json`
/// prints it.
#[pyfunction]
fn babic(py: Python<'_>, scene: &PyScene) -> PyResult<String> {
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
fn jenkins_richman_temperature(e: f64, nu: f64, sigma: f64, shear_rate: f64) -> f64 {
    granular_edmd::theory::dilute_shear_temperature(e, nu, sigma, shear_rate)
}

/// The arguments of [`jenkins_richman_temperature`] for a sheared periodic scene:
/// `(restitution, area fraction, diameter, shear rate)`, the diameter of its first species.
#[pyfunction]
fn shear_state(scene: &PyScene) -> PyResult<(f64, f64, f64, f64)> {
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
fn haff_rate(e: f64) -> f64 {
    granular_edmd::theory::haff_slope_per_collision(e)
}

/// The compiled half of the `granular_edmd` package.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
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
