//! `Simulation`: the engine stepped by hand from Python, its state as numpy arrays.

/// Calls `$body` with the engine inside a [`Stepper`], whatever its boundary.
macro_rules! with_engine {
    ($s:expr, $sim:ident => $body:expr) => {
        match $s {
            Stepper::Periodic($sim) => $body,
            Stepper::Sheared($sim) => $body,
        }
    };
}

use crate::runs::*;
use crate::scene::*;
use crate::{SceneError, py_err};
use granular_edmd::engine::{EngineOptions, Simulation as Sim};
use granular_edmd::model::boundary::Periodic;
use granular_edmd::model::law::AnyLaw;
use granular_edmd::runner::dispatch::{Engine, choose_calendar};
use granular_edmd::scenes::AnyScene;
use granular_edmd::scenes::periodic::{BoundaryKind, PeriodicScene};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

/// A periodic scene's initial state in the engine, advanced by hand.
#[pyclass(name = "Simulation", module = "granular_edmd._core", unsendable)]
pub(crate) struct PySimulation {
    engine: Stepper,
    n: usize,
    /// The time the last `advance(time=…)` went to (the engine's clock stands at the last
    /// event before it); `None` after an advance by collisions.
    at: Option<f64>,
}

pub(crate) fn build<B: granular_edmd::model::boundary::Boundary>(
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
    pub(crate) fn new(scene: &PyScene) -> PyResult<Self> {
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
    pub(crate) fn advance(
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
    pub(crate) fn time(&self) -> f64 {
        self.at
            .unwrap_or_else(|| with_engine!(&self.engine, sim => sim.time()))
    }

    /// Collisions so far.
    #[getter]
    pub(crate) fn collisions(&self) -> u64 {
        with_engine!(&self.engine, sim => sim.counts().collision)
    }

    /// Positions at [`Self::time`], `(N, 2)` float64, disks in id order, folded into the
    /// box: a new array (a copy of the state) on every read.
    #[getter]
    pub(crate) fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.column(py, |p| p.position)
    }

    /// Velocities, `(N, 2)` float64 (lab frame under shear): a new array on every read.
    #[getter]
    pub(crate) fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        self.column(py, |p| p.velocity)
    }

    /// Species index of every disk, `(N,)` uint32.
    #[getter]
    pub(crate) fn species<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        let s: Vec<u32> = with_engine!(&self.engine, sim => sim.particles_at(sim.time()).iter().map(|p| p.species).collect());
        PyArray1::from_vec(py, s)
    }

    /// Angular velocities `(N,)` float64 in id order (counter-clockwise positive), a new
    /// array on every read; `None` for smooth disks, which carry no spin.
    #[getter]
    pub(crate) fn spins<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        let w = with_engine!(&self.engine, sim => sim.spins())?;
        Some(PyArray1::from_vec(py, w))
    }

    /// Rotational temperature `Σ I (ω − ⟨ω⟩)²/N` of rough disks; `None` for smooth ones.
    #[getter]
    pub(crate) fn rotational_temperature(&self) -> Option<f64> {
        with_engine!(&self.engine, sim => sim.rotational_temperature())
    }

    /// Mean peculiar kinetic energy per disk, `T`.
    #[getter]
    pub(crate) fn temperature(&self) -> f64 {
        with_engine!(&self.engine, sim =>
            granular_edmd::scenes::periodic::temperature_and_flatness(sim).0)
    }

    /// Number of disks.
    pub(crate) fn __len__(&self) -> usize {
        self.n
    }
}

impl PySimulation {
    pub(crate) fn column<'py>(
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
pub(crate) fn pairs(v: &Bound<'_, PyAny>) -> PyResult<Vec<[f64; 2]>> {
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
