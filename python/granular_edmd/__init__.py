"""Event-driven molecular dynamics of inelastic hard disks, with the analysis of granular
flows built in, on numpy arrays.

Scenes (``Scene``), runs of any scene kind (``run``, ``resume``), stepping by hand
(``Simulation``), sweeps on any executor and their table (``sweep``, ``collect``), the f1 fits (``fit_f1``, ``fit_run``) and the kinetic theory
(``granular_edmd.theory``). The engine is the Rust library ``granular-edmd``; a run from
Python is the command line's run: the same files, the same ``summary.json``.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Tuple, Union

import numpy as np

from . import _core
from ._core import (
    CheckpointError,
    CollapseError,
    EngineError,
    FolderInUseError,
    Scene,
    SceneError,
    Simulation,
    StallError,
)
from . import theory
from .sweeps import SweepResult, collect, collect_columns, sweep

__version__ = _core.__version__

__all__ = [
    "Scene",
    "Simulation",
    "Result",
    "run",
    "resume",
    "fit_f1",
    "fit_run",
    "sweep",
    "SweepResult",
    "collect",
    "collect_columns",
    "theory",
    "SceneError",
    "CheckpointError",
    "EngineError",
    "StallError",
    "CollapseError",
    "FolderInUseError",
]

PathLike = Union[str, "os.PathLike[str]"]


class Result:
    """A run's results, read from its folder.

    Attributes:
        summary: ``summary.json`` as a dict, with exactly its keys (numbers that are not
            finite, written ``null`` there, are ``None``).
        out: the run folder, or ``None`` for a run given no folder (its files were read,
            then removed).
        arrays: every NPY file of the folder by its path inside it without ``.npy``
            (``"timeseries"``, ``"fields/temperature"``, ``"snapshots/000_positions"``).
        tables: every CSV file (chute runs) as a structured numpy array, by its name
            without ``.csv`` (``"series"``, ``"profile"``), columns named by the header.
        documents: the other JSON files (``"columns"``, ``"profile"``,
            ``"snapshots/species"``), parsed.
    """

    def __init__(
        self,
        summary: Dict[str, Any],
        out: Optional[Path],
        arrays: Dict[str, np.ndarray],
        tables: Dict[str, np.ndarray],
        documents: Dict[str, Any],
    ) -> None:
        self.summary = summary
        self.out = out
        self.arrays = arrays
        self.tables = tables
        self.documents = documents

    @classmethod
    def read(cls, folder: PathLike, summary_text: Optional[str] = None) -> "Result":
        """The results in a run folder (``summary_text``: its summary, if already read)."""
        folder = Path(folder)
        if summary_text is None:
            summary_text = (folder / "summary.json").read_text()
        arrays: Dict[str, np.ndarray] = {}
        tables: Dict[str, np.ndarray] = {}
        documents: Dict[str, Any] = {}
        for path in sorted(folder.rglob("*")):
            rel = path.relative_to(folder)
            if rel.parts[0] == "checkpoints" or not path.is_file():
                continue
            name = rel.with_suffix("").as_posix()
            if path.suffix == ".npy":
                arrays[name] = np.load(path)
            elif path.suffix == ".csv":
                tables[name] = np.genfromtxt(path, delimiter=",", names=True)
            elif path.suffix == ".json" and name != "summary":
                documents[name] = json.loads(path.read_text())
        return cls(json.loads(summary_text), folder, arrays, tables, documents)

    @property
    def complete(self) -> bool:
        """Whether the run reached its end (``summary["complete"]``)."""
        return bool(self.summary["complete"])

    @property
    def series(self) -> Optional[np.ndarray]:
        """The run's time series: periodic runs ``(K, 3)`` of collisions per particle, T and
        flatness; Couette runs ``series.npy`` ``(K, 6)``; chute runs the ``series`` table."""
        for name in ("timeseries", "series"):
            if name in self.arrays:
                return self.arrays[name]
        return self.tables.get("series")

    @property
    def profiles(self) -> Optional[Any]:
        """Profiles across the flow: periodic runs ``profiles.npy`` (columns in
        ``documents["columns"]``), Couette runs the strip profile (a dict of arrays), chute
        runs the ``profile`` table. In the Couette dict a list of estimates becomes two
        arrays, its means under the key and their standard errors under ``key + "_err"``
        (``stress``: shape ``(3, strips)``); ``theory`` is a dict of arrays."""
        if "profiles" in self.arrays:
            return self.arrays["profiles"]
        if "profile" in self.tables:
            return self.tables["profile"]
        profile = self.documents.get("profile")
        return _profile_arrays(profile) if isinstance(profile, dict) else profile

    @property
    def fields(self) -> Dict[str, np.ndarray]:
        """The coarse-grained fields of a measured periodic run, by name (``"temperature"``,
        ``"density"``, …): one grid per snapshot, ``(snapshots, grid, grid)`` (vector and
        tensor fields with their components last)."""
        return {
            k[len("fields/") :]: v for k, v in self.arrays.items() if k.startswith("fields/")
        }

    @property
    def snapshots(self) -> List[Dict[str, np.ndarray]]:
        """The snapshots of a measured periodic run, in time order: dicts of ``positions``
        ``(N, 2)``, ``velocities`` ``(N, 2)`` and ``species`` ``(N,)``."""
        frames: Dict[str, Dict[str, np.ndarray]] = {}
        for k, v in self.arrays.items():
            if k.startswith("snapshots/") and "_" in k:
                index, what = k[len("snapshots/") :].split("_", 1)
                if index.isdigit():
                    frames.setdefault(index, {})[what] = v
        return [frames[k] for k in sorted(frames)]

    def __repr__(self) -> str:
        state = "complete" if self.complete else "stopped"
        return f"Result({self.summary.get('scene')!r}, {state}, out={self.out!s})"


class _Progress:
    """A progress bar: tqdm if it is installed, a plain line on standard error otherwise."""

    def __init__(self) -> None:
        self.bar = None
        self.plain = False
        self.last = 0.0

    def __call__(self, done: float, total: float, phase: str) -> None:
        if self.bar is None and not self.plain:
            try:
                from tqdm.auto import tqdm

                self.bar = tqdm(total=total, unit_scale=True, dynamic_ncols=True)
            except ImportError:
                self.plain = True
        if self.bar is not None:
            self.bar.total = total
            self.bar.set_description(phase, refresh=False)
            self.bar.update(done - self.bar.n)
        else:
            now = time.monotonic()
            if now - self.last >= 0.5 or done >= total:
                self.last = now
                share = 100.0 * done / total if total else 100.0
                sys.stderr.write(f"\r{phase:>9} {share:5.1f}%  {done:.4g}/{total:.4g}")
                sys.stderr.flush()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.plain:
            sys.stderr.write("\n")


def _is_estimate(v: Any) -> bool:
    return isinstance(v, dict) and "mean" in v and "stderr" in v


def _leaf(v: Any) -> Any:
    while isinstance(v, list) and v:
        v = v[0]
    return v


def _estimate_part(v: Any, part: str) -> Any:
    """``v`` (estimates in nested lists) with each estimate replaced by its ``part``."""
    if isinstance(v, list):
        return [_estimate_part(x, part) for x in v]
    value = v[part]
    return np.nan if value is None else value


def _profile_arrays(profile: Dict[str, Any]) -> Dict[str, Any]:
    """A Couette ``profile.json`` as numpy arrays: estimates split into means and errors."""
    out: Dict[str, Any] = {}
    for k, v in profile.items():
        if isinstance(v, dict):
            out[k] = _profile_arrays(v)
        elif isinstance(v, list) and _is_estimate(_leaf(v)):
            out[k] = np.asarray(_estimate_part(v, "mean"), dtype=float)
            out[k + "_err"] = np.asarray(_estimate_part(v, "stderr"), dtype=float)
        elif isinstance(v, list):
            out[k] = np.asarray([np.nan if x is None else x for x in v], dtype=float)
        else:
            out[k] = v
    return out


def _with_progress(progress: bool, work: Callable[[Optional[_Progress]], str]) -> str:
    bar = _Progress() if progress else None
    try:
        return work(bar)
    finally:
        if bar is not None:
            bar.close()


def run(scene: Scene, out: Optional[PathLike] = None, progress: bool = False) -> Result:
    """Runs a scene of any kind, as ``granular-edmd run`` does, and returns its results.

    With ``out``, every output file goes into that folder (created if need be), with
    checkpoints as the scene asks; ``resume(out)`` continues a stopped run. Without it, the
    run goes into a temporary folder that is read and removed. The GIL is released while the
    engine runs. ``progress=True`` shows a bar (tqdm if installed, else a plain line).

    Ctrl-C (KeyboardInterrupt) stops the run at its next sample boundary, writing a
    checkpoint when ``out`` is given, and is raised. A stop by a signal or by
    ``run.max_wall_minutes`` returns a result with ``complete`` False.
    """
    if not isinstance(scene, Scene):
        raise TypeError(f"run() takes a Scene, not {type(scene).__name__}")
    if out is not None:
        text = _with_progress(progress, lambda bar: _core.run(scene, os.fspath(out), bar))
        return Result.read(out, text)
    folder = tempfile.mkdtemp(prefix="granular-edmd-")
    try:
        text = _with_progress(progress, lambda bar: _core.run(scene, folder, bar))
        result = Result.read(folder, text)
        result.out = None
        return result
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def resume(out: PathLike, progress: bool = False) -> Result:
    """Continues the run in ``out`` from its newest checkpoint, as
    ``granular-edmd run --resume OUT`` does (a complete run is read as it is)."""
    text = _with_progress(progress, lambda bar: _core.resume(os.fspath(out), bar))
    return Result.read(out, text)


def _block(report: Dict[str, Any], method: str) -> Dict[str, Any]:
    if method == "mle":
        return report["mle"]
    if method == "gt":
        return {
            k: v
            for k, v in report.items()
            if k not in ("lead", "window", "mle", "seconds", "warnings")
        }
    return report


def fit_f1(
    velocities: Any,
    method: str = "both",
    harmonics: Optional[int] = None,
    speed_window: Optional[Tuple[float, float]] = None,
    bootstrap: int = 16,
    outliers: str = "auto",
) -> Dict[str, Any]:
    """Fits f1 = exp(−b0 − b1 v − b2 v²) to fluctuating velocities, an ``(M, 2)`` float32 or
    float64 array, as ``granular-edmd fit --velocities`` does.

    ``method``: ``"mle"`` (maximum likelihood), ``"gt"`` (Goldhirsch–Tan) or ``"both"``.
    Returns that estimator's block of ``fit.json`` as a dict: ``"mle"`` the likelihood fit
    (``fit.json["mle"]``), ``"gt"`` the Goldhirsch–Tan coefficients (``fit.json``'s top
    level), ``"both"`` the whole of ``fit.json``. ``harmonics``: the likelihood fit's
    Fourier harmonics (default: chosen by BIC); ``speed_window``: ``(vmin, vmax)`` of a
    truncated likelihood; ``bootstrap``: Goldhirsch–Tan's replicates for its errors;
    ``outliers``: velocities farther than 10 robust standard deviations from the median,
    ``"auto"`` (drop up to 0.1% of them with a warning, refuse more), ``"refuse"``,
    ``"drop"`` or ``"keep"``. The whole ``fit.json`` (``method="both"``) has the screen's
    findings under ``"screening"``; velocities on a lattice too coarse for a continuum fit
    raise ``ValueError`` naming its step.
    """
    if not isinstance(velocities, np.ndarray):
        velocities = np.asarray(velocities, dtype=np.float64)
    if velocities.ndim != 2:
        raise ValueError(f"velocities of shape {velocities.shape}: expected (M, 2)")
    if velocities.dtype not in (np.float32, np.float64):
        raise TypeError(f"velocities of dtype {velocities.dtype}: float32 or float64")
    text = _core.fit_f1(velocities, method, harmonics, speed_window, bootstrap, outliers)
    return _block(json.loads(text), method)


def fit_run(
    out: PathLike,
    density: Tuple[float, float],
    temperature: Tuple[float, float],
    grid: int = 100,
    method: str = "both",
    harmonics: Optional[int] = None,
    speed_window: Optional[Tuple[float, float]] = None,
    bootstrap: int = 16,
    outliers: str = "auto",
) -> Dict[str, Any]:
    """Fits f1 to the cells of a measured periodic run (its folder ``out``) inside the
    density and temperature windows, each ``(centre, half_width)``, on a ``grid`` × ``grid``
    coarse-graining, as ``granular-edmd fit --run`` does; returns what ``fit_f1`` does."""
    text = _core.fit_run(
        os.fspath(out), density, temperature, grid, method, harmonics, speed_window, bootstrap,
        outliers,
    )
    return _block(json.loads(text), method)
