"""The Python package against the command line: the same summaries and fits bit for bit,
numpy dtypes and shapes, every error type, Ctrl-C during a run, the GIL released."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import granular_edmd as ge

ROOT = Path(__file__).resolve().parents[2]

# Keys that report what a run cost, not what it found: they differ between any two runs.
COST_KEYS = {"wall_seconds", "phase_seconds", "collisions_per_second", "bytes_per_particle"}

# A small run of each kind, as overrides for both the package and the command line.
SMALL = {
    "system_i": [
        ("system.n_particles", 2000),
        ("run.sampling_collisions_per_particle", 20),
        ("measure.snapshots", 4),
    ],
    "babic_case_i": [("run.duration", 2.0), ("run.profile_window", [1.0, 2.0])],
    "chute_azanza": [("run.duration", 60.0), ("run.profile_window", [30.0, 60.0])],
}


def toml_text(value) -> str:
    """A value as the command line's --set writes it."""
    if isinstance(value, list):
        return "[" + ", ".join(toml_text(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value)


def results(summary: dict) -> dict:
    """A summary without its cost keys (at any depth)."""
    if isinstance(summary, dict):
        return {k: results(v) for k, v in summary.items() if k not in COST_KEYS}
    if isinstance(summary, list):
        return [results(v) for v in summary]
    return summary


def scene(name: str) -> ge.Scene:
    s = ge.Scene.bundled(name)
    s.update(dict(SMALL[name]))
    return s


@pytest.mark.parametrize("name", sorted(SMALL))
def test_a_run_writes_the_summary_and_files_of_the_command_line(tmp_path, cli, name):
    ours = ge.run(scene(name), out=tmp_path / "py")
    args = [str(cli), "run", "--quiet", str(ROOT / "data" / "scenes" / f"{name}.toml")]
    for key, value in SMALL[name]:
        args += ["--set", f"{key}={toml_text(value)}"]
    subprocess.run(args + ["--out", str(tmp_path / "cli")], check=True, capture_output=True)
    theirs = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert set(ours.summary) == set(theirs)
    assert results(ours.summary) == results(theirs)
    # Every NPY file, bit for bit.
    cli_npy = sorted(p.relative_to(tmp_path / "cli") for p in (tmp_path / "cli").rglob("*.npy"))
    assert sorted(Path(k + ".npy") for k in ours.arrays) == cli_npy
    for rel in cli_npy:
        theirs_array = np.load(tmp_path / "cli" / rel)
        ours_array = ours.arrays[rel.with_suffix("").as_posix()]
        assert ours_array.dtype == theirs_array.dtype
        assert np.array_equal(ours_array, theirs_array, equal_nan=True), rel
    assert ours.complete and ours.out == tmp_path / "py"


def test_results_come_as_numpy_arrays_of_documented_shapes():
    r = ge.run(scene("system_i"))
    assert r.out is None
    # Every sample interval of the run: its transient and its 20 sampled ones.
    assert r.series.dtype == np.float64 and r.series.shape[1] == 3
    assert r.series[-1, 0] == pytest.approx(r.summary["collisions_per_particle"], rel=0.01)
    n = r.summary["n_particles"]
    assert len(r.snapshots) == 4
    for frame in r.snapshots:
        assert frame["positions"].shape == (n, 2) and frame["positions"].dtype == np.float64
        assert frame["velocities"].shape == (n, 2)
        assert frame["species"].shape == (n,)
    # One grid per snapshot: (snapshots, grid, grid).
    assert r.fields["temperature"].shape[0] == 4 and r.fields["temperature"].ndim == 3
    chute = ge.run(scene("chute_azanza"))
    assert chute.series.dtype.names[0] == "time"
    assert chute.profiles.dtype.names is not None


def test_a_simulation_steps_by_hand_on_numpy_arrays():
    s = ge.Scene.bundled("system_i")
    s.set("system.n_particles", 2000)
    sim = ge.Simulation(s)
    assert len(sim) == 2000 and sim.time == 0.0
    x0 = sim.positions
    assert x0.shape == (2000, 2) and x0.dtype == np.float64
    assert sim.species.dtype == np.uint32 and sim.spins is None
    sim.advance(collisions=5000)
    assert sim.collisions == 5000 and sim.time > 0.0
    # A copy per read: the earlier array is the earlier state.
    assert not np.array_equal(x0, sim.positions)
    t = sim.time
    sim.advance(time=2 * t)
    assert sim.time == pytest.approx(2 * t)
    with pytest.raises(ValueError):
        sim.advance(collisions=1, time=1.0)
    with pytest.raises(ge.SceneError, match="periodic scenes"):
        ge.Simulation(ge.Scene.bundled("babic_case_i"))


def test_rough_disks_spin_in_a_simulation_and_in_a_run():
    s = ge.Scene.bundled("system_i")
    s.update(
        {
            "system.n_particles": 2000,
            "boundary.kind": "periodic",
            "boundary.shear_velocity": 0.0,
            "collision.restitution": 1.0,
            "collision.tangential_restitution": 1.0,
        }
    )
    sim = ge.Simulation(s)
    w = sim.spins
    assert w.shape == (2000,) and w.dtype == np.float64
    # Spins start at equipartition with the initial temperature.
    assert sim.rotational_temperature == pytest.approx(sim.temperature, rel=1e-9)
    sim.advance(collisions=20000)
    assert not np.array_equal(w, sim.spins)
    with pytest.raises(ge.SceneError, match="tangential_restitution"):
        s.set("collision.tangential_restitution", 1.5)
    rough = ge.Scene.bundled("system_i")
    rough.update(
        {
            "system.n_particles": 1000,
            "collision.tangential_restitution": 0.0,
            "run.transient_collisions_per_particle": 5,
            "run.sampling_collisions_per_particle": 5,
            "measure.snapshots": 2,
            "measure.plots": False,
        }
    )
    r = ge.run(rough)
    assert r.summary["rotational_temperature"]["mean"] > 0.0
    assert r.snapshots[-1]["omegas"].shape == (1000,)
    assert "spin" in r.fields and "rotational_temperature" in r.fields


def test_fit_f1_equals_the_command_lines_fit_of_the_same_npy(tmp_path, cli):
    rng = np.random.default_rng(7)
    v = rng.normal(size=(20000, 2)) * [1.0, 0.8]
    np.save(tmp_path / "v.npy", v)
    subprocess.run(
        [str(cli), "fit", "--velocities", str(tmp_path / "v.npy"), "--out", str(tmp_path / "fit")],
        check=True,
        capture_output=True,
    )
    theirs = json.loads((tmp_path / "fit" / "fit.json").read_text())
    ours = ge.fit_f1(v, method="both")
    ours.pop("seconds"), theirs.pop("seconds")
    assert ours == theirs
    assert ge.fit_f1(v, method="mle") == theirs["mle"]
    gt = ge.fit_f1(v, method="gt")
    assert gt["b2"] == theirs["b2"] and "mle" not in gt
    # float32 reads as the command line reads a float32 file.
    np.save(tmp_path / "v32.npy", v.astype(np.float32))
    subprocess.run(
        [str(cli), "fit", "--velocities", str(tmp_path / "v32.npy"), "--method", "mle",
         "--out", str(tmp_path / "fit32")],
        check=True,
        capture_output=True,
    )
    theirs32 = json.loads((tmp_path / "fit32" / "fit.json").read_text())["mle"]
    assert ge.fit_f1(v.astype(np.float32), method="mle") == theirs32
    for bad in (np.zeros((10, 3)), np.zeros(10)):
        with pytest.raises(ValueError):
            ge.fit_f1(bad)
    with pytest.raises(TypeError):
        ge.fit_f1(np.zeros((10, 2), dtype=np.int64))


def test_bad_keys_and_values_raise_value_errors_naming_the_key():
    s = ge.Scene.bundled("system_i")
    with pytest.raises(ValueError, match="collision.restitution"):
        s.set("collision.restitution", 1.5)
    with pytest.raises(ge.SceneError, match="no_such_key"):
        s.set("collision.no_such_key", 1)
    with pytest.raises(ge.SceneError, match="name"):
        s.set("name", "../escaped")
    with pytest.raises(TypeError):
        s.set("collision.restitution", object())
    with pytest.raises(ge.SceneError, match="no bundled scene"):
        ge.Scene.bundled("nope")
    with pytest.raises(ValueError):
        ge.Scene.from_toml("this is not toml")
    # Keys that bound each other change together.
    case = ge.Scene.bundled("babic_case_i")
    with pytest.raises(ge.SceneError, match="run.profile_window"):
        case.set("run.duration", 2.0)
    case.update({"run.duration": 2.0, "run.profile_window": [1.0, 2.0]})
    # A refused value leaves the scene as it was.
    assert s == ge.Scene.bundled("system_i")
    s.set("system.box", [2.0, 1.0])
    assert "box = [2.0, 1.0]" in s.to_toml()
    assert ge.Scene.from_toml(s.to_toml()) == s
    assert {ge.Scene.bundled(n).kind for n in ge.Scene.bundled_names()} == {
        "periodic",
        "couette",
        "chute",
    }


def test_io_failures_raise_os_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        ge.Scene.load(tmp_path / "missing.toml")
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(OSError):
        ge.run(scene("system_i"), out=blocker / "run")
    with pytest.raises(ge.CheckpointError):
        ge.resume(tmp_path)


def test_a_stall_raises_a_runtime_error_with_the_engines_message():
    s = ge.Scene.bundled("system_i")
    for key, value in [
        ("system.n_particles", 2000),
        ("collision.restitution", 0.0),
        ("collision.tc", 1e-3),
    ]:
        s.set(key, value)
    with pytest.raises(RuntimeError, match="simulation stalled") as e:
        ge.run(s)
    assert isinstance(e.value, ge.StallError) and "collision.tc" in str(e.value)


def long_scene() -> ge.Scene:
    s = ge.Scene.bundled("system_i")
    for key, value in [
        ("system.n_particles", 20000),
        ("run.sampling_collisions_per_particle", 150),
        ("measure.plots", False),
    ]:
        s.set(key, value)
    return s


def test_ctrl_c_stops_the_run_with_a_checkpoint_and_raises(tmp_path):
    # Python's own Ctrl-C handler, even where the test process was started with SIGINT
    # ignored (a shell's background job inherits SIG_IGN, and Python then keeps it).
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        out = tmp_path / "run"
        timer = threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT))
        timer.start()
        start = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            ge.run(long_scene(), out=out)
        assert time.monotonic() - start < 10.0
        timer.join()
    finally:
        signal.signal(signal.SIGINT, previous)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["stopped"] == "SIGINT"
    assert any((out / "checkpoints").iterdir())
    # The request was that run's: the resumed run goes to its end.
    done = ge.resume(out)
    assert done.complete and not (out / "checkpoints").exists()


def test_the_gil_is_released_while_a_run_runs():
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.01)

    t = threading.Thread(target=tick)
    t.start()
    begin = time.monotonic()
    ge.run(long_scene())
    end = time.monotonic()
    stop.set()
    t.join()
    during = [x for x in ticks if begin + 0.2 < x < end - 0.2]
    # Ticking every 10 ms while the engine runs: at least a third of the possible ticks.
    assert len(during) > (end - begin - 0.4) / 0.01 / 3


def test_theory_matches_the_library():
    case = ge.Scene.bundled("babic_case_i")
    b = ge.theory.babic(case)
    assert 0.0 < b["w_over_ws"] < 1.0
    e = 0.9
    assert ge.theory.haff_rate(e) < 0.0
    s = ge.Scene.bundled("system_i")
    t = ge.theory.jenkins_richman_temperature(s)
    assert t > 0.0
    with pytest.raises(ge.SceneError):
        ge.theory.babic(s)


EXAMPLES = sorted(p.name for p in (ROOT / "python" / "examples").glob("*.py"))
FIGURES = {
    "system_i.py": None,
    "tutorial_periodic.py": "temperature_vs_restitution.png",
    "tutorial_couette.py": "tutorial_profiles.png",
    "tutorial_chute.py": "tutorial_profiles.png",
}


def matplotlib_present():
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.mark.parametrize("name", EXAMPLES)
def test_the_examples_and_tutorials_run(name, tmp_path):
    assert name in FIGURES, f"{name}: say which figure it draws in FIGURES"
    done = subprocess.run(
        [sys.executable, str(ROOT / "python" / "examples" / name), str(tmp_path / "ex")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    if name == "system_i.py":
        assert "likelihood fit of" in done.stdout
    if name == "tutorial_periodic.py":
        meets_jenkins_richman_near_elastic(tmp_path / "ex")
    figure = FIGURES[name]
    if figure and (matplotlib_present() or os.environ.get("GEDMD_REQUIRE_NUMPY")):
        assert (tmp_path / "ex" / figure).is_file(), done.stdout


def meets_jenkins_richman_near_elastic(folder):
    """Near e = 1 the dilute theory is within a few percent of the simulated temperature
    (2–4% at e = 0.9–0.95 for N = 2×10⁵, the periodic chapter's table); the tutorial's
    N = 2000 runs must agree as well, within 4% plus four standard errors. Below e ≈ 0.8 the
    gas clusters and the theory overestimates T: there the ratio must be below one."""
    rows = json.loads((folder / "temperature_vs_restitution.json").read_text())
    assert [r["restitution"] for r in rows] == [0.5, 0.7, 0.8, 0.9, 0.95]
    for r in rows:
        ratio, err = r["reduced_t"] / r["jenkins_richman"], r["reduced_t_err"] / r["jenkins_richman"]
        if r["restitution"] >= 0.9:
            assert abs(ratio - 1) < 0.04 + 4 * err, r
        else:
            assert ratio + 4 * err < 1, r


def test_moment_source_of_a_maxwellian_is_the_dissipation_and_bad_moments_are_errors():
    # A Maxwellian gas of spheres dissipates ½ tr χ = 2√π (1 − e²) g0 n² m D² T^{3/2} (the
    # Jenkins–Richman collisional dissipation); isotropic, so χ is diagonal.
    e, n, d, t, m, g0 = 0.8, 0.3, 1.5, 0.7, 2.0, 1.2
    chi = ge.theory.moment_source(3, e, n, d, t * np.eye(3), mass=m, g0=g0)
    assert chi.shape == (3, 3)
    expected = -4.0 * np.sqrt(np.pi) * (1 - e * e) * g0 * n * n * m * d * d * t**1.5
    assert abs(np.trace(chi) / expected - 1) < 1e-12
    assert np.allclose(chi, np.diag(np.diag(chi)), atol=1e-14 * abs(expected))
    # Disks, anisotropic: symmetric, and elastic collisions keep the energy.
    moments = np.array([[1.1, -0.3], [-0.3, 0.9]])
    chi = ge.theory.moment_source(2, 1.0, n, d, moments)
    assert chi.shape == (2, 2) and abs(chi[0, 1] - chi[1, 0]) < 1e-14 * abs(chi).max()
    assert abs(np.trace(chi)) < 1e-12 * abs(chi).max()
    with pytest.raises(ValueError, match="not positive definite"):
        ge.theory.moment_source(2, 0.9, n, d, np.array([[1.0, 2.0], [2.0, 1.0]]))
    with pytest.raises(ValueError, match="expected"):
        ge.theory.moment_source(3, 0.9, n, d, np.eye(2))


def test_chute_moments_reproduces_the_papers_azanza_profile_and_names_bad_input():
    p = ge.theory.chute_moments("azanza", dim=3)
    assert p["stop"] == "shear_free"
    y, nu, u = p["y"], p["solid_fraction"], p["velocity"]
    assert y.shape == nu.shape == u.shape and y[0] == 0.0
    # Table I's boundary values (in D and g: T = 0.145 m²/s² / (g · 3 mm)).
    assert abs(nu[0] - 0.027) < 1e-12 and abs(p["temperature"][0] * 9.81 * 3e-3 - 0.145) < 1e-12
    assert np.all(np.diff(nu) < 0) and np.all(np.diff(u) >= 0)
    # The first integrals of the momentum balances hold to round-off.
    for k in ("normal_integral", "shear_integral"):
        assert np.ptp(p[k]) < 1e-12 * p["normal_integral"][0]
    assert abs(p["b_xy"][-1]) < 1e-6
    with pytest.raises(ValueError, match="not positive definite"):
        ge.theory.chute_moments("azanza", dim=2, b_xy=-2.0)
    with pytest.raises(ValueError, match="give angle"):
        ge.theory.chute_moments(dim=2)
    # Sidewalls (2D): the plates carry part of the pull, and the invariant with their force holds.
    plain = ge.theory.chute_moments("drake", dim=2, height=4.0)
    walls = ge.theory.chute_moments("drake", dim=2, height=4.0, plate_friction=0.0375)
    assert np.ptp(walls["shear_integral"]) < 1e-12 * walls["normal_integral"][0]
    assert walls["m_xy"][-1] * walls["solid_fraction"][-1] < plain["m_xy"][-1] * plain["solid_fraction"][-1]
    with pytest.raises(ValueError, match="give the base b_xy"):
        ge.theory.chute_moments("drake", dim=2, zero_load=True, plate_friction=0.0375)
    with pytest.raises(ValueError, match="2D channel"):
        ge.theory.chute_moments("drake", dim=3, plate_friction=0.0375)


def test_fit_f1_screens_stray_velocities_and_coarse_lattices():
    rng = np.random.default_rng(11)
    c = rng.standard_normal((20000, 2))
    dirty = c.copy()
    dirty[42] = (1e5, -1e5)
    r = ge.fit_f1(dirty, method="both", bootstrap=4)
    s = r["screening"]
    assert (s["outliers"], s["used"], s["action"], s["outlier_indices"]) == (1, 19999, "dropped", [42])
    assert abs(r["mle"]["b2"][0] - 0.5) < 4 * r["mle"]["b2_err"][0]
    with pytest.raises(ValueError, match="robust standard deviations"):
        ge.fit_f1(dirty, outliers="refuse")
    with pytest.raises(ValueError, match="outliers"):
        ge.fit_f1(c, outliers="sometimes")
    with pytest.raises(ValueError, match="lattice of step"):
        ge.fit_f1(np.round(c * 2) / 2)


def test_couette_profiles_are_arrays_with_their_errors(tmp_path):
    scene = ge.Scene.bundled("babic_case_i")
    scene.update({"run.duration": 2.0, "run.profile_window": [1.0, 2.0]})
    r = ge.run(scene, out=tmp_path / "c")
    p = r.profiles
    raw = json.loads((tmp_path / "c" / "profile.json").read_text())
    strips = len(raw["y"])
    for key in ("concentration", "velocity", "transverse", "w"):
        assert p[key].shape == p[key + "_err"].shape == (strips,)
        means = np.array([np.nan if e["mean"] is None else e["mean"] for e in raw[key]])
        assert np.array_equal(p[key], means, equal_nan=True)
        assert np.all(p[key + "_err"][np.isfinite(p[key + "_err"])] >= 0)
    assert p["stress"].shape == p["stress_err"].shape == (3, strips)
    assert set(p["theory"]) == {"y", "concentration", "velocity", "w"}
    assert p.get("spin", np.zeros(0)).size == 0  # smooth disks: no spin profile
