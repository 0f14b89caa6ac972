"""Keywords silently ignored, refused for the wrong reason or refused without their name
(issue 32, classes 10 and 11): each is a ValueError naming the keyword."""

import threading
from pathlib import Path

import numpy as np
import pytest

import posture

from test_analyze import BDS

BDS1 = BDS / "BDS00001.txt"


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"units": "furlong"}, "units"),
        ({"units": "cm"}, "units"),
        ({"rate": 100.0}, "rate"),
        ({"cop_ap": "COPx", "cop_ml": "COPy"}, "cop_ap"),
        ({"time": "Time"}, "time"),
        ({"forces": ["a", "b", "c"], "moments": ["d", "e", "f"]}, "forces"),
        ({"plate": 1}, "plate"),
    ],
)
def test_analyze_refuses_options_a_bds_file_does_not_take(kwargs, word):
    with pytest.raises(ValueError, match=rf"invalid {word} = .*BDS00001\.txt|invalid {word} = "):
        posture.analyze(str(BDS1), **kwargs)


def test_analyze_of_a_bds_file_without_options_still_reads():
    assert posture.analyze(str(BDS1))["n"] == 6000


def test_analyze_names_a_missing_file_and_a_directory(tmp_path):
    with pytest.raises(ValueError, match=r"nope\.txt.*No such file"):
        posture.analyze(str(tmp_path / "nope.txt"))
    with pytest.raises(ValueError, match=r"is a directory"):
        posture.analyze(str(tmp_path))


def test_analyze_accepts_a_utf8_bom(tmp_path):
    f = tmp_path / "bom.txt"
    f.write_bytes(b"\xef\xbb\xbf" + BDS1.read_bytes())
    assert posture.analyze(str(f))["ap"] == posture.analyze(str(BDS1))["ap"]


@pytest.mark.parametrize(
    "value", [np.array([0.01 + 0.5j, 0, 0, 0]), [0.01j, 0.0, 0.0, 0.0], np.zeros(4, dtype=complex)]
)
def test_a_complex_initial_state_is_refused(value):
    with pytest.raises(ValueError, match="initial_state"):
        posture.Scenario(initial_state=value)


def test_other_complex_arrays_are_refused():
    with pytest.raises(ValueError, match="x0"):
        posture.Nqr().solve(np.array([0.01j, 0, 0, 0]))
    ap = np.zeros(200, dtype=complex)
    with pytest.raises(ValueError, match="source"):
        posture.analyze(ap, ml=np.zeros(200), rate=100.0)
    with pytest.raises(ValueError, match="ml"):
        posture.analyze(np.zeros(200), ml=ap, rate=100.0)


@pytest.mark.parametrize(
    "call, word",
    [
        (lambda z: posture.sway_metrics(z, np.zeros(200)), "angle_rad"),
        (lambda z: posture.sway_metrics(np.zeros(200), z), "torque_nm"),
        (lambda z: posture.cop_metrics(z), "cop_m"),
        (lambda z: posture.sdf(z, 0.01), "cop_m"),
        (lambda z: posture.fit_sdf(z, np.ones(200)), "lags_s"),
        (lambda z: posture.fit_sdf(np.ones(200), z), "msd_mm2"),
        (lambda z: posture.fit_sdf_regions(z, np.ones(200)), "lags_s"),
        (lambda z: posture.fit_sdf_regions(np.ones(200), z), "msd_mm2"),
        (lambda z: posture.fit([(z, 100.0)], budget=1, seeds=1), r"recordings\[0\]"),
        (lambda z: posture.care(z[:4].reshape(2, 2), np.eye(2), np.eye(2), np.eye(2)), "A"),
    ],
)
def test_complex_arrays_of_the_metrics_fit_and_care_are_refused(call, word):
    # numpy would drop the imaginary parts with only a ComplexWarning (issue 32, class 10).
    z = np.linspace(0.0, 1.0, 200) * (1.0 + 0.5j)
    with pytest.raises(ValueError, match="invalid " + word + " = "):
        call(z)


@pytest.mark.parametrize(
    "call, word",
    [
        (lambda: posture.fit([str(BDS1)], budget=-1), "budget"),
        (lambda: posture.fit([str(BDS1)], budget=2**70), "budget"),
        (lambda: posture.fit([str(BDS1)], seeds=-1), "seeds"),
        (lambda: posture.fit([str(BDS1)], threads=-1), "threads"),
        (lambda: posture.simulate_ensemble(posture.Scenario(duration=0.1), -1), "n"),
        (lambda: posture.simulate_ensemble(posture.Scenario(duration=0.1), 2**70), "n"),
        (lambda: posture.simulate_ensemble(posture.Scenario(duration=0.1), 2, threads=-2**70), "threads"),
        (lambda: posture.simulate_many([], threads=2**64), "threads"),
        (lambda: posture.perturb_sweep(channel="ankle", magnitudes=[1.0], seeds=2**70), "seeds"),
        (lambda: posture.reproduce(fit_budget=-1), "fit_budget"),
        (lambda: posture.reproduce(seeds=2**70), "seeds"),
        (lambda: posture.analyze(str(BDS1), plate=2**70), "plate"),
        (lambda: posture.Nqr(p=2**70), "p"),
    ],
)
def test_integer_keywords_out_of_range_are_value_errors_naming_them(call, word):
    with pytest.raises(ValueError, match=rf"invalid {word} = "):
        call()


def test_the_signatures_still_show_literal_defaults():
    import inspect

    assert "threads=0" in str(inspect.signature(posture.simulate_many))
    assert "budget=60" in str(inspect.signature(posture.fit))


def test_a_shared_nqr_is_safe_from_several_threads():
    nqr = posture.Nqr(horizon=1.0)
    x0 = np.array([0.01, -0.005, 0.0, 0.0])
    expected = nqr.solve(x0)["commands"]
    errors = []
    results = []

    def work():
        try:
            for _ in range(5):
                results.append(nqr.solve(x0)["commands"])
                nqr.reset()
        except Exception as e:  # noqa: BLE001 - the test reports any error
            errors.append(e)

    threads = [threading.Thread(target=work) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    assert len(results) == 20
    for r in results:
        np.testing.assert_array_equal(r, expected)
