"""Pickling: scenarios, bodies and run results round-trip through their serde form, also into
a fresh interpreter that has not imported posture (as on a Dask worker)."""

import pickle
import subprocess
import sys

import numpy as np
import pytest

import posture

def _roundtrip(x):
    return pickle.loads(pickle.dumps(x, protocol=pickle.HIGHEST_PROTOCOL))


@pytest.fixture(scope="module")
def run():
    return posture.simulate(duration=5.0, seed=3, noise=0.002)


def test_classes_live_in_posture():
    for cls in (posture.Body, posture.Scenario, posture.RunSummary, posture.SimulationResult, posture.Nqr):
        assert cls.__module__ == "posture", cls
        assert getattr(posture, cls.__name__) is cls


def test_body_and_scenario():
    b = posture.Body("winter")
    assert _roundtrip(b) == b
    s = posture.Scenario(
        body="mihelj2003",
        controller="lqr",
        seed=7,
        noise=0.003,
        initial_state=[0.01, -0.002, 0.0, 0.001],
        perturbations=["ankle:pulse:30:1.0:0.2"],
    )
    t = _roundtrip(s)
    assert t == s and t.to_toml() == s.to_toml()
    assert _roundtrip(s.replace(seed=8)) != s


def test_simulation_result(run, result_arrays):
    r = _roundtrip(run)
    assert type(r) is posture.SimulationResult
    assert r == run
    for name in result_arrays:
        a, b = getattr(r, name), getattr(run, name)
        assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b), name
    assert r.scenario == run.scenario
    assert r.metrics == run.metrics and r.solver == run.solver and r.to_dict() == run.to_dict()
    assert (r.sdf_lags_s is None) == (run.sdf_lags_s is None)
    if run.sdf_lags_s is not None:
        assert np.array_equal(r.sdf_lags_s, run.sdf_lags_s) and np.array_equal(r.sdf_msd_mm2, run.sdf_msd_mm2)


def test_result_with_sdf_and_response():
    # Long enough for the SDF fit, and with a perturbation (the summary's `response`).
    r = posture.simulate(duration=20.0, seed=1, perturbations=["ankle:pulse:10:2.0:0.2"])
    assert r.sdf_lags_s is not None and r.response is not None
    s = _roundtrip(r)
    assert s == r and np.array_equal(s.sdf_msd_mm2, r.sdf_msd_mm2) and s.response == r.response


def test_run_summary():
    runs = posture.simulate_ensemble(posture.Scenario(duration=5.0), 2)
    for x in runs:
        y = _roundtrip(x)
        assert type(y) is posture.RunSummary and y == x and y.to_dict() == x.to_dict()
    assert runs[0] != runs[1]


def test_equality_is_by_value_and_type(run):
    other = posture.simulate(duration=5.0, seed=4, noise=0.002)
    assert run != other
    assert run != run.scenario and run != 1
    summary = posture.simulate_ensemble(run.scenario, 1)[0]
    # Same scenario, but a summary is not a result with a trajectory.
    assert summary != run and run != summary


def test_fallen_run():
    # A fall: NaN-free but with fall fields set; the nonlinear plant falls from this tilt.
    r = posture.simulate(duration=5.0, initial_state=[0.3, 0, 0, 0], plant="nonlinear")
    assert r.fell
    assert _roundtrip(r) == r


def test_analysis_dict(run):
    ml = posture.simulate(duration=5.0, seed=9, noise=0.002).cop
    a = posture.analyze(run.cop, ml=ml, rate=100.0)
    assert isinstance(a, dict) and a
    b = _roundtrip(a)
    # As text: the dict may hold NaN (NaN != NaN), and repr keeps every float digit.
    assert b.keys() == a.keys() and repr(b) == repr(a)


def test_exceptions():
    e = _roundtrip(posture.SolverError("no stabilizing solution"))
    assert type(e) is posture.SolverError and e.args == ("no stabilizing solution",)
    sc = posture.Scenario(seed=5)
    e = _roundtrip(posture.SweepError(3, sc, ValueError("bad")))
    assert type(e) is posture.SweepError and e.index == 3 and e.scenario == sc and "scenario 3" in str(e)


def test_corrupt_state_is_a_value_error():
    with pytest.raises(ValueError, match="SimulationResult pickle state"):
        posture.SimulationResult._from_state(b"\x00\x01")


def test_fresh_interpreter(tmp_path, run):
    """Unpickling imports posture by itself (the classes' module is `posture`)."""
    path = tmp_path / "objs.pkl"
    objs = [run, run.scenario, run.scenario.body, posture.simulate_ensemble(run.scenario, 1)[0]]
    path.write_bytes(pickle.dumps(objs))
    code = (
        "import pickle, sys\n"
        f"objs = pickle.loads(open({str(path)!r}, 'rb').read())\n"
        "assert 'posture' in sys.modules\n"
        "print(' '.join(type(o).__name__ for o in objs))\n"
        "print(objs[0].cop.sum().hex(), objs[1].seed)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    names, sums = p.stdout.splitlines()
    assert names == "SimulationResult Scenario Body RunSummary"
    assert sums == f"{run.cop.sum().hex()} {run.scenario.seed}"
