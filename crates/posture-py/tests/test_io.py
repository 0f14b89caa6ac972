"""Files from Python: write_mcap, read_mcap and plot (posture-io, the CLI's files)."""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import posture

# The NQR with white state noise (the solver columns are the NQR's).
SHORT = dict(duration=2.0, dt=0.01, horizon=1.0, noise=0.02, controller="nqr", noise_input="state")

FIGURES = ["cop.svg", "angles.svg", "torques.svg", "sdf.svg"]


def test_write_then_read_gives_back_the_result(tmp_path, result_arrays):
    r = posture.simulate(**SHORT, seed=3)
    path = tmp_path / "run.mcap"
    assert posture.write_mcap(r, path) is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"], "no temporary file left"
    d = posture.read_mcap(str(path))
    for name in result_arrays:
        a, b = d[name], getattr(r, name)
        assert a.shape == b.shape and a.dtype == b.dtype, name
        np.testing.assert_array_equal(a, b, err_msg=name)
    assert len(d["solver_backend"]) == r.steps and set(d["solver_backend"]) <= {"newton", "clarabel"}
    assert d["solver_time_s"].shape == (r.steps,)
    assert d["scenario"] == r.scenario.to_dict()
    want = r.to_dict()
    del want["scenario"]
    assert d["summary"] == want
    np.testing.assert_array_equal(d["sdf_lags_s"], r.sdf_lags_s)
    np.testing.assert_array_equal(d["sdf_msd_mm2"], r.sdf_msd_mm2)
    assert d["provenance"]["tool"] == "posture-py"
    assert d["provenance"]["tool_version"] == posture.__version__


def test_plot_writes_the_four_svgs_from_a_result_and_from_a_file(tmp_path):
    r = posture.simulate(**SHORT, seed=4)
    path = tmp_path / "run.mcap"
    posture.write_mcap(r, path)
    a, b = tmp_path / "a", tmp_path / "b"
    written = posture.plot(r, a)
    assert [Path(p).name for p in written] == FIGURES
    posture.plot(str(path), b)
    for name in FIGURES:
        text = (a / name).read_text()
        root = ET.fromstring(text)
        assert root.tag.endswith("svg"), name
        assert text == (b / name).read_text(), f"{name}: the result and its file draw the same figure"


def test_bad_input_is_value_error(tmp_path):
    r = posture.simulate(**SHORT, seed=5)
    with pytest.raises(ValueError, match="path"):
        posture.read_mcap(tmp_path / "missing.mcap")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file")
    with pytest.raises(ValueError, match="MCAP file"):
        posture.read_mcap(junk)
    with pytest.raises(ValueError, match="does not exist"):
        posture.write_mcap(r, tmp_path / "no" / "dir" / "run.mcap")
    with pytest.raises(ValueError, match="not a directory"):
        posture.plot(r, junk)
    with pytest.raises(ValueError, match="result_or_path"):
        posture.plot(42, tmp_path / "figs")
    with pytest.raises(ValueError, match="result_or_path"):
        posture.plot(junk, tmp_path / "figs")
    assert not (tmp_path / "figs").exists()
