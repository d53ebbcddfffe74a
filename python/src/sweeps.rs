//! Sweeps from Python: the command line's sweep split into its plan, its tasks (each runnable on any executor, in any process) and its `collect`.

use crate::py_err;
use crate::scene::{PyScene, to_toml_value};
use granular_edmd::runner::stop::{self, Stop};
use granular_edmd::runner::sweep::{self, SweepSpec, TaskStatus};
use granular_edmd::scenes::{AnyScene, Kind, KindWork, SceneKind};
use pyo3::prelude::*;
use pyo3::types::PyString;
use std::path::{Path, PathBuf};

/// A swept key's values as the command line's `--param` writes them: a string as it
/// stands, any other value as its TOML literal.
fn literals(values: &[Bound<'_, PyAny>]) -> PyResult<Vec<String>> {
    values
        .iter()
        .map(|v| match v.cast::<PyString>() {
            Ok(s) => s.extract::<String>(),
            Err(_) => Ok(to_toml_value(v)?.to_string()),
        })
        .collect()
}

/// The sweep of `scene_toml` over `params` (keys and their values as TOML literals).
fn spec(scene_toml: &str, source_name: &str, params: Params, seeds: Option<usize>) -> SweepSpec {
    SweepSpec {
        scene_text: scene_toml.to_string(),
        source_name: source_name.into(),
        overrides: Vec::new(),
        params,
        seeds,
        task_index: None,
        task_count: None,
        jobs: 1,
        resume: true,
    }
}

/// The keys and their values as TOML literals.
type Params = Vec<(String, Vec<String>)>;

/// What [`sweep_plan`] returns: the scene's TOML, the swept keys' values as TOML literals and
/// the tasks' folder names.
type Planned = (String, Params, Vec<String>);

/// Validates every task of the sweep of `scene` over `grid` (pairs of a key and its values)
/// with `seeds` replicas, checks that `jobs` runs at once fit the memory limit, and writes
/// the task list into `out`; returns the scene's TOML, the keys' values as TOML literals and
/// the tasks' folder names. Nothing runs.
#[pyfunction]
#[pyo3(signature = (scene, grid, seeds, out, jobs))]
pub(crate) fn sweep_plan(
    scene: &PyScene,
    grid: Vec<(String, Vec<Bound<'_, PyAny>>)>,
    seeds: Option<usize>,
    out: PathBuf,
    jobs: usize,
) -> PyResult<Planned> {
    struct Plan<'a> {
        spec: &'a SweepSpec,
        out: &'a Path,
        jobs: usize,
    }
    impl KindWork for Plan<'_> {
        type Output = granular_edmd::error::Result<Vec<String>>;
        fn run<K: SceneKind>(self) -> Self::Output {
            let all = self.spec.plan::<K>(self.out, self.jobs)?;
            Ok(all.into_iter().map(|(t, _)| t.name).collect())
        }
    }
    let toml = scene.scene.to_toml().map_err(py_err)?;
    let params = grid
        .iter()
        .map(|(k, v)| Ok((k.clone(), literals(v)?)))
        .collect::<PyResult<Vec<_>>>()?;
    let spec = spec(&toml, scene.scene.name(), params.clone(), seeds);
    let names = scene
        .scene
        .kind()
        .work(Plan {
            spec: &spec,
            out: &out,
            jobs,
        })
        .map_err(py_err)?;
    Ok((toml, params, names))
}

/// Runs task `index` of the sweep that [`sweep_plan`] laid out in `out`, with the GIL
/// released, resuming it if it was stopped and keeping it if it is done; returns its status
/// (`"finished"`, `"stopped"`, `"failed"`, `"busy"` or `"not started"`) and the error of a
/// failed or busy task.
#[pyfunction]
#[pyo3(signature = (scene_toml, params, seeds, out, index))]
pub(crate) fn sweep_task(
    py: Python<'_>,
    scene_toml: &str,
    params: Params,
    seeds: Option<usize>,
    out: PathBuf,
    index: usize,
) -> PyResult<(&'static str, String)> {
    struct Task<'a> {
        spec: &'a SweepSpec,
        out: &'a Path,
        index: usize,
    }
    impl KindWork for Task<'_> {
        type Output = granular_edmd::error::Result<TaskStatus>;
        fn run<K: SceneKind>(self) -> Self::Output {
            let (task, scene) = self.spec.task::<K>(self.index)?;
            sweep::run_task(&task, &scene, self.out, true, &mut |_| {})
        }
    }
    let spec = spec(scene_toml, "<scene>", params, seeds);
    let kind = AnyScene::parse(scene_toml, "<scene>", &[])
        .map_err(py_err)?
        .kind();
    let status = py
        .detach(|| {
            kind.work(Task {
                spec: &spec,
                out: &out,
                index,
            })
        })
        .map_err(py_err)?;
    Ok(match status {
        TaskStatus::Finished => ("finished", String::new()),
        TaskStatus::Stopped => ("stopped", String::new()),
        TaskStatus::Failed(e) => ("failed", e),
        TaskStatus::Busy(e) => ("busy", e),
        TaskStatus::NotStarted => ("not started", String::new()),
    })
}

/// What [`sweep_collect`] returns: `sweep.csv`'s text, the failed tasks with their errors,
/// the stopped and the missing tasks' names.
type Collected = (String, Vec<(String, String)>, Vec<String>, Vec<String>);

/// Merges the finished tasks of the sweep in `out` as `granular-edmd sweep collect` does
/// (writing `sweep.json`, `sweep.csv` and, with replicas, `sweep-mean.csv`).
#[pyfunction]
pub(crate) fn sweep_collect(py: Python<'_>, out: PathBuf) -> PyResult<Collected> {
    struct Collect<'a>(&'a Path);
    impl KindWork for Collect<'_> {
        type Output = granular_edmd::error::Result<Collected>;
        fn run<K: SceneKind>(self) -> Self::Output {
            let o = sweep::collect::<K>(self.0)?;
            Ok((
                sweep::table(&o.runs),
                o.failed.into_iter().map(|(t, e)| (t.name, e)).collect(),
                o.stopped.into_iter().map(|t| t.name).collect(),
                o.missing.into_iter().map(|t| t.name).collect(),
            ))
        }
    }
    py.detach(|| {
        let kind: Kind = sweep::kind_in(&out)?;
        kind.work(Collect(&out))
    })
    .map_err(py_err)
}

/// Asks every run of this process to stop at its next sample boundary with a checkpoint,
/// as Ctrl-C does (tasks not yet begun do not start).
#[pyfunction]
pub(crate) fn request_stop() {
    stop::request_stop_for(Stop::Interrupt);
}

/// Withdraws a stop request, so that later runs go to their end.
#[pyfunction]
pub(crate) fn clear_stop() {
    stop::clear_stop();
}
