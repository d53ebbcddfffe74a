"""Sweeps: one scene over a grid of key values and seed replicas, task by task on any
``concurrent.futures`` executor (threads, processes, a Dask cluster), and their results as
one table. The same folders and files as ``granular-edmd sweep``: either side's
``collect`` reads the other's."""

from __future__ import annotations

import concurrent.futures as cf
import os
import sys
import warnings
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core

PathLike = Union[str, "os.PathLike[str]"]


class SweepResult:
    """What a sweep ended with, read from its folder.

    Attributes:
        out: the sweep folder.
        failed: the failed tasks' folder names with their errors (each also in its folder's
            ``error.txt``).
        stopped: tasks stopped with a checkpoint (Ctrl-C, ``run.max_wall_minutes``): running
            the same sweep again continues them.
        missing: tasks with no complete run (not run yet, busy elsewhere, or killed).
        busy: tasks this sweep left alone because another run held their folders, with the
            error naming the holder.
    """

    def __init__(self, out: Path, csv: str, failed, stopped, missing) -> None:
        self.out = out
        self._csv = csv
        self.failed: Dict[str, str] = dict(failed)
        self.stopped: List[str] = list(stopped)
        self.missing: List[str] = list(missing)
        self.busy: Dict[str, str] = {}

    def columns(self) -> Dict[str, np.ndarray]:
        """The table as a dict of numpy columns (see :func:`collect_columns`)."""
        return _columns(self._csv)

    def table(self):
        """The table as a pandas DataFrame (see :func:`collect`)."""
        return _frame(self._csv, self)

    def __repr__(self) -> str:
        done = max(len(self._csv.splitlines()) - 1, 0)
        return (
            f"SweepResult({str(self.out)!r}: {done} finished, {len(self.failed)} failed, "
            f"{len(self.stopped)} stopped, {len(self.missing)} missing)"
        )


def _read(out: PathLike) -> SweepResult:
    csv, failed, stopped, missing = _core.sweep_collect(os.fspath(out))
    return SweepResult(Path(out), csv, failed, stopped, missing)


def _value(text: str) -> Any:
    """A cell of ``sweep.csv``: a number, or a TOML string literal's text."""
    try:
        return float(text)
    except ValueError:
        return text[1:-1] if len(text) >= 2 and text[0] == text[-1] == '"' else text


def _columns(csv: str) -> Dict[str, np.ndarray]:
    lines = csv.splitlines()
    if not lines:
        return {}
    names = lines[0].split(",")
    rows = [line.split(",") for line in lines[1:]]
    out: Dict[str, np.ndarray] = {}
    for c, name in enumerate(names):
        cells = [_value(r[c]) for r in rows]
        if name == "seed":
            out[name] = np.asarray(cells, dtype=np.int64)
        elif all(isinstance(x, float) for x in cells):
            out[name] = np.asarray(cells, dtype=np.float64)
        else:
            out[name] = np.asarray(cells, dtype=object)
    return out


def _frame(csv: str, result: SweepResult):
    try:
        import pandas as pd
    except ImportError:
        raise ImportError(
            "collect() makes a pandas DataFrame: pip install pandas (or the package's "
            "`table` extra: pip install './python[table]'); collect_columns() gives the same "
            "table as a dict of numpy columns without it"
        ) from None
    frame = pd.DataFrame(_columns(csv))
    frame.attrs["failed"] = dict(result.failed)
    frame.attrs["stopped"] = list(result.stopped)
    frame.attrs["missing"] = list(result.missing)
    return frame


def collect(out: PathLike):
    """The finished tasks of the sweep in ``out`` (run from Python or by ``granular-edmd
    sweep``, in any number of processes) as a pandas DataFrame, one row per task: the swept
    keys, ``seed`` (with replicas), every scalar result with its standard error (``temperature``,
    ``temperature_err``, …), the run's length, ``wall_seconds`` and ``collisions_per_second``;
    the numbers of ``granular-edmd sweep collect``, which also writes ``sweep.json``,
    ``sweep.csv`` and ``sweep-mean.csv`` there. ``frame.attrs`` holds ``failed`` (task:
    error), ``stopped`` and ``missing``. Needs pandas (``pip install pandas``); see
    :func:`collect_columns` without it."""
    result = _read(out)
    return result.table()


def collect_columns(out: PathLike) -> Dict[str, np.ndarray]:
    """The table of :func:`collect` as a dict of numpy arrays (float64 numbers, int64 seeds,
    object arrays of text), without pandas."""
    return _read(out).columns()


def _task(scene_toml: str, params, seeds, out: str, index: int) -> Tuple[str, str]:
    """One task of a sweep (module level, so that process pools and Dask can ship it)."""
    return _core.sweep_task(scene_toml, params, seeds, out, index)


def _executor_of(executor: Any) -> Any:
    """A ``concurrent.futures`` executor for ``executor``: a ``dask.distributed.Client``
    gives its own (tasks not cached, each run again when submitted again)."""
    if hasattr(executor, "get_executor") and hasattr(executor, "scheduler_info"):
        return executor.get_executor(pure=False)
    return executor


class _TaskBar:
    """Tasks done out of all: tqdm if installed, else a plain line on standard error."""

    def __init__(self, total: int) -> None:
        self.total = total
        self.done = 0
        try:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, unit="task")
        except ImportError:
            self.bar = None
        self.show()

    def step(self) -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.update(1)
        self.show()

    def show(self) -> None:
        if self.bar is None:
            sys.stderr.write(f"\rsweep {self.done}/{self.total} tasks")
            sys.stderr.flush()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        else:
            sys.stderr.write("\n")


def sweep(
    scene: "_core.Scene",
    grid: Mapping[str, Sequence[Any]],
    seeds: Optional[int] = None,
    out: Optional[PathLike] = None,
    executor: Any = None,
    progress: bool = False,
) -> SweepResult:
    """Runs ``scene`` at every combination of the values in ``grid`` (a mapping from scene
    keys, dotted or a bare name found in one table, to their values; the first key varies
    slowest) and, with ``seeds=K``, K replicas of each with the scene's seed counted up, as
    ``granular-edmd sweep SCENE --param key=v1,v2 [--seeds K] --resume --out OUT`` does: one
    folder per task under ``out``, then ``sweep.json``, ``sweep.csv`` and ``sweep-mean.csv``.
    ``seeds=None`` (the default) is one run per point at the scene's own seed, as without
    ``--seeds`` (folders without ``seed=``); ``out=None`` is the command line's default folder,
    ``out/<scene name>-sweep``.

    ``executor``: any ``concurrent.futures.Executor`` (a ``ThreadPoolExecutor``, a
    ``ProcessPoolExecutor``), or a ``dask.distributed.Client``; by default a thread pool with
    one thread per core (runs release the GIL). Its workers must see ``out`` and have the
    package installed. Every key and value is checked before any task starts (a
    ``SceneError`` names the key), and the memory limit for as many runs at once as the
    executor has workers.

    Running the same sweep again keeps the finished tasks, continues the stopped ones from
    their checkpoints and runs the rest. A task that fails (a stall, a collapse) is recorded
    in ``failed`` (and its folder's ``error.txt``) with a warning; the others go on.
    Ctrl-C stops the runs of this process at their next sample boundary with checkpoints,
    cancels tasks not yet begun, writes the tables of what finished, and is raised.
    ``progress=True`` shows the tasks done.
    """
    if not isinstance(scene, _core.Scene):
        raise TypeError(f"sweep() takes a Scene, not {type(scene).__name__}")
    if not isinstance(grid, Mapping) or not grid:
        raise ValueError(
            "grid: a mapping from scene keys to lists of values, e.g. "
            "{'collision.restitution': [0.5, 0.9]}"
        )
    items = []
    for key, values in grid.items():
        if isinstance(values, (str, bytes)) or not isinstance(values, (Sequence, np.ndarray)):
            raise ValueError(f"grid[{key!r}]: a list of values, not {values!r}")
        items.append((str(key), list(values)))
    own = executor is None
    if own:
        executor = cf.ThreadPoolExecutor(max_workers=os.cpu_count() or 1)
    executor = _executor_of(executor)
    jobs = getattr(executor, "_max_workers", 1)
    out = os.fspath(out if out is not None else Path("out") / f"{scene.name}-sweep")
    try:
        toml, params, names = _core.sweep_plan(scene, items, seeds, out, jobs)
        failures: Dict[str, str] = {}
        busy: Dict[str, str] = {}
        bar = _TaskBar(len(names)) if progress else None
        futures = {
            executor.submit(_task, toml, params, seeds, out, i): name
            for i, name in enumerate(names)
        }
        try:
            for f in cf.as_completed(futures):
                try:
                    status, error = f.result()
                except Exception as e:  # a worker lost, or an error outside the run
                    status, error = "failed", f"{type(e).__name__}: {e}"
                if status == "failed":
                    failures[futures[f]] = error
                elif status == "busy":
                    busy[futures[f]] = error
                if bar is not None:
                    bar.step()
        except KeyboardInterrupt:
            _core.request_stop()
            for f in futures:
                f.cancel()
            cf.wait(list(futures))
            _core.clear_stop()
            _read(out)
            raise
        finally:
            if bar is not None:
                bar.close()
    finally:
        if own:
            executor.shutdown(wait=True)
    result = _read(out)
    for name, error in failures.items():
        result.failed.setdefault(name, error)
    result.busy = busy
    if result.failed:
        lines = "\n".join(f"  {k}: {v}" for k, v in sorted(result.failed.items()))
        warnings.warn(
            f"{len(result.failed)} of the sweep's {len(names)} tasks failed (the others "
            f"finished or were kept):\n{lines}",
            RuntimeWarning,
            stacklevel=2,
        )
    return result
