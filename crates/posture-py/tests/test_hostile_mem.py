"""Issue 32, classes 3 to 5 from Python: recordings without a size, long kept trajectories,
a C3D parser panic printed on stderr, MCAP files of runs with undefined metrics."""

import time
from pathlib import Path

import pytest

import posture

REPO_ROOT = Path(__file__).resolve().parents[3]
C3D_FIXTURES = REPO_ROOT / "crates/posture-io/tests/fixtures/c3d"


def test_dev_zero_as_bds_is_a_value_error_at_once():
    # Was killed for memory at 23.8 GB.
    t0 = time.monotonic()
    with pytest.raises(ValueError, match="MAX_LINE_BYTES"):
        posture.analyze("/dev/zero", format="bds")
    assert time.monotonic() - t0 < 5.0


def test_a_day_long_kept_trajectory_is_refused_naming_duration():
    # simulate(duration=86400) took 4.3 GB.
    t0 = time.monotonic()
    with pytest.raises(ValueError, match="duration") as e:
        posture.simulate(duration=86400)
    assert "MAX_KEPT_STEPS" in str(e.value) and "86400" in str(e.value)
    with pytest.raises(ValueError, match="MAX_KEPT_STEPS"):
        posture.simulate_many([posture.Scenario(duration=86400)])
    assert time.monotonic() - t0 < 5.0


def test_damaged_c3d_prints_no_panic(tmp_path, capfd):
    data = bytearray((C3D_FIXTURES / "bds00001_type2.c3d").read_bytes())
    data[651] = 127
    path = tmp_path / "damaged.c3d"
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="damaged.c3d"):
        posture.analyze(path)
    err = capfd.readouterr().err
    assert "panicked" not in err, err


@pytest.mark.parametrize(
    "kwargs",
    [dict(duration=0.01), dict(duration=1.0, initial_state=[0.6, 0.0, 0.0, 0.0])],
)
def test_mcap_of_a_run_with_undefined_metrics_reads_back(tmp_path, kwargs):
    r = posture.simulate(**kwargs)
    path = tmp_path / "run.mcap"
    posture.write_mcap(r, path)
    d = posture.read_mcap(str(path))
    cop = d["summary"]["metrics"]["cop"]
    if kwargs["duration"] == 0.01:
        assert cop["mean_speed_mm_s"] is None and cop["mean_freq_hz"] is None
    else:
        assert d["summary"]["fell"]
    posture.plot(str(path), str(tmp_path / "figs"))
    assert len(list((tmp_path / "figs").iterdir())) == 4
