"""Sweeps from Python against the command line's: the same table bit for bit in the physics
columns on a thread pool, a process pool and a Dask cluster; re-runs keep finished tasks; bad
keys fail before any task starts; a failing task is reported and the rest finish; Ctrl-C
stops with checkpoints that a re-run continues."""

import concurrent.futures as cf
import json
import multiprocessing
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import granular_edmd as ge

ROOT = Path(__file__).resolve().parents[2]
# CI sets it: the tests of pandas and Dask must run there, not be skipped.
REQUIRE = os.environ.get("GEDMD_REQUIRE_EXTRAS") == "1"

# Keys that report what a run cost, not what it found.
COST = {"wall_seconds", "collisions_per_second"}
SMALL = {
    "system.n_particles": 400,
    "run.sampling_collisions_per_particle": 20,
    "measure.snapshots": 0,
    "measure.plots": False,
}
GRID = {"collision.restitution": [0.7, 0.9]}


def extra(name):
    if REQUIRE:
        return __import__(name)
    return pytest.importorskip(name)


def small() -> ge.Scene:
    s = ge.Scene.bundled("system_i")
    s.update(SMALL)
    return s


def physics(columns):
    return {k: v for k, v in columns.items() if k not in COST}


def same(a, b):
    assert list(physics(a)) == list(physics(b))
    for k in physics(a):
        x, y = a[k], b[k]
        if x.dtype == object:
            assert list(x) == list(y), k
        else:
            assert np.array_equal(x, y, equal_nan=True), k


@pytest.fixture(scope="module")
def by_the_command_line(cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "sweep"
    args = [str(cli), "sweep", str(ROOT / "data/scenes/system_i.toml"), "--quiet"]
    for k, v in SMALL.items():
        args += ["--set", f"{k}={str(v).lower() if isinstance(v, bool) else v}"]
    for k, values in GRID.items():
        args += ["--param", f"{k}={','.join(str(v) for v in values)}"]
    args += ["--seeds", "2", "--out", str(out)]
    subprocess.run(args, check=True, capture_output=True)
    return out


def test_a_thread_pool_gives_the_command_lines_table(by_the_command_line, tmp_path):
    with cf.ThreadPoolExecutor(2) as pool:
        result = ge.sweep(small(), GRID, out=tmp_path, seeds=2, executor=pool)
    assert not result.failed and not result.missing and not result.stopped
    same(result.columns(), ge.collect_columns(by_the_command_line))
    # The same files: each task's summary equal but for its cost.
    for task in (tmp_path / "sweep-tasks.json", by_the_command_line / "sweep-tasks.json"):
        assert json.loads(task.read_text())["kind"] == "periodic"
    names = sorted(p.name for p in tmp_path.iterdir() if p.is_dir())
    assert names == sorted(p.name for p in by_the_command_line.iterdir() if p.is_dir())
    assert len(names) == 4 and "collision.restitution=0.7,seed=2" in names
    # The command line's collect reads the Python sweep's folder.
    assert (tmp_path / "sweep-mean.csv").is_file()


def test_a_process_pool_gives_the_command_lines_table(by_the_command_line, tmp_path):
    context = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(2, mp_context=context) as pool:
        result = ge.sweep(small(), GRID, out=tmp_path, seeds=2, executor=pool)
    same(result.columns(), ge.collect_columns(by_the_command_line))


def test_a_dask_cluster_gives_the_command_lines_table(by_the_command_line, tmp_path):
    distributed = extra("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        result = ge.sweep(small(), GRID, out=tmp_path, seeds=2, executor=client)
    same(result.columns(), ge.collect_columns(by_the_command_line))


def test_collect_gives_a_dataframe_of_the_command_lines_numbers(by_the_command_line):
    pd = extra("pandas")
    frame = ge.collect(by_the_command_line)
    assert isinstance(frame, pd.DataFrame) and len(frame) == 4
    assert {"collision.restitution", "seed", "temperature", "temperature_err"} <= set(frame)
    assert frame["seed"].dtype == np.int64
    # The numbers of the command line's sweep.csv, read as text, cell by cell.
    lines = (by_the_command_line / "sweep.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert list(frame.columns) == header
    for i, line in enumerate(lines[1:]):
        for name, cell in zip(header, line.split(",")):
            value = frame[name].iloc[i]
            assert value == float(cell) or (np.isnan(value) and cell == "NaN"), name
    assert frame.attrs["failed"] == {} and frame.attrs["missing"] == []


def test_a_rerun_keeps_the_finished_tasks(tmp_path):
    first = ge.sweep(small(), GRID, out=tmp_path)
    stamps = {p: p.stat().st_mtime_ns for p in tmp_path.glob("*/summary.json")}
    assert len(stamps) == 2
    start = time.monotonic()
    again = ge.sweep(small(), GRID, out=tmp_path)
    assert time.monotonic() - start < 2.0
    assert {p: p.stat().st_mtime_ns for p in tmp_path.glob("*/summary.json")} == stamps
    same(again.columns(), first.columns())
    assert np.array_equal(again.columns()["wall_seconds"], first.columns()["wall_seconds"])


def test_a_bad_key_or_value_fails_before_any_task_starts(tmp_path):
    out = tmp_path / "sweep"
    with pytest.raises(ge.SceneError, match="no_such_key"):
        ge.sweep(small(), {"collision.no_such_key": [1.0]}, out=out)
    # One bad value among good ones: nothing runs.
    with pytest.raises(ge.SceneError, match="restitution"):
        ge.sweep(small(), {"collision.restitution": [0.9, 1.5]}, out=out)
    assert not out.exists()
    with pytest.raises(ValueError, match="list of values"):
        ge.sweep(small(), {"collision.restitution": 0.9}, out=out)


def test_a_stalled_task_is_reported_and_the_others_finish(tmp_path):
    s = ge.Scene.bundled("system_i")
    s.update({"system.n_particles": 2000, "collision.tc": 1e-3, "measure.plots": False})
    with pytest.warns(RuntimeWarning, match="1 of the sweep's 2 tasks failed"):
        result = ge.sweep(s, {"collision.restitution": [0.0, 0.9]}, out=tmp_path)
    assert list(result.failed) == ["collision.restitution=0.0"]
    assert "simulation stalled" in result.failed["collision.restitution=0.0"]
    assert (tmp_path / "collision.restitution=0.0" / "error.txt").is_file()
    assert list(result.columns()["collision.restitution"]) == [0.9]


KEYS = {"system.n_particles": 10000, "run.sampling_collisions_per_particle": 100,
        "measure.plots": False}
SCRIPT = f"""
import sys, granular_edmd as ge
s = ge.Scene.bundled("system_i")
s.update({KEYS!r})
ge.sweep(s, {{"collision.restitution": [0.8, 0.9]}}, out=sys.argv[1],
         executor=__import__("concurrent.futures").futures.ThreadPoolExecutor(2))
"""


def test_ctrl_c_stops_the_sweep_with_checkpoints_that_a_rerun_continues(tmp_path):
    out = tmp_path / "sweep"
    child = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(out)],
        stderr=subprocess.PIPE,
        text=True,
        # SIGINT as a terminal's Ctrl-C delivers it, even from a background job.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 30
    while len(list(out.glob("*/scene.toml"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=30)
    assert child.returncode != 0 and "KeyboardInterrupt" in err, err
    summaries = [json.loads(p.read_text()) for p in out.glob("*/summary.json")]
    assert len(summaries) == 2 and all(s["stopped"] == "SIGINT" for s in summaries), summaries
    assert len(list(out.glob("*/checkpoints/*"))) >= 2
    assert (out / "sweep.csv").is_file()
    # The same sweep again continues both from their checkpoints, to the end.
    s = ge.Scene.bundled("system_i")
    s.update(KEYS)
    done = ge.sweep(s, {"collision.restitution": [0.8, 0.9]}, out=out)
    assert len(done.columns()["temperature"]) == 2 and not done.stopped
    assert not any(out.glob("*/checkpoints"))


def test_the_notebook_runs(tmp_path, monkeypatch):
    nbformat, nbclient = extra("nbformat"), extra("nbclient")
    extra("pandas")
    extra("matplotlib")
    path = ROOT / "python" / "examples" / "jenkins_richman.ipynb"
    notebook = nbformat.read(path, as_version=4)
    # The kernel inherits this environment: the sweep goes into the test's folder.
    monkeypatch.setenv("GEDMD_NOTEBOOK_OUT", str(tmp_path / "out"))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nbclient.NotebookClient(
        notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    assert (tmp_path / "out" / "temperature_vs_restitution.png").is_file()
    table = ge.collect_columns(tmp_path / "out")
    assert sorted(set(table["collision.restitution"])) == [0.6, 0.7, 0.8, 0.9]
    assert len(table["seed"]) == 8 and np.all(table["temperature_err"] > 0)
