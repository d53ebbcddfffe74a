//! `run` and `resume`: a scene's run into a folder with the GIL released, progress reported to Python, Ctrl-C checked between samples.

use crate::py_err;
use crate::scene::*;
use granular_edmd::io::checkpoint;
use granular_edmd::model::boundary::{LeesEdwards, Periodic};
use granular_edmd::runner::dispatch::Engine;
use granular_edmd::runner::stop::{self, Stop};
use granular_edmd::scenes::{AnyScene, KindWork, Progress, SceneKind};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Calls the Python progress callback and checks for Ctrl-C at most every 0.1 s, from a run
/// that released the GIL. A KeyboardInterrupt (or the callback's own error) asks the run to
/// stop at its next sample boundary; the error is kept for raising once the run is over.
pub(crate) struct Watch<'a> {
    callback: Option<&'a Py<PyAny>>,
    last: Option<Instant>,
    pending: Option<PyErr>,
}

impl Watch<'_> {
    pub(crate) fn see(&mut self, p: Progress) {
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
pub(crate) fn run_in(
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
pub(crate) fn run(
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
pub(crate) fn resume(
    py: Python<'_>,
    out: PathBuf,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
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
pub(crate) enum Stepper {
    Periodic(Engine<Periodic>),
    Sheared(Engine<LeesEdwards>),
}
