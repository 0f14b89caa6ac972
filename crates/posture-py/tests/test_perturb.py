"""Perturbations from Python: Scenario(perturbations=...) and perturb_sweep (issue 13)."""

import numpy as np
import pytest

import posture


def _linear(**kw):
    return posture.Scenario(
        body="winter", controller="lqr", noise=0.0, plant="linear",
        base_of_support="ignore", estimator="exact", activation=False, duration=4.0, **kw,
    )


def test_strings_and_dicts_give_the_same_scenario():
    a = _linear(perturbations=["ankle:pulse:10:1:0.2"])
    b = _linear(perturbations=[{"kind": "pulse", "channel": "ankle", "magnitude": 10.0,
                                "start_s": 1.0, "duration_s": 0.2}])
    assert a == b
    assert a.to_dict()["perturbation"][0]["magnitude"] == 10.0
    assert "perturbation" not in posture.Scenario().to_dict()


def test_response_scales_with_magnitude_on_the_linear_plant():
    r1 = posture.simulate(_linear(perturbations=["ankle:pulse:10:1:0.2"]))
    r2 = posture.simulate(_linear(perturbations=["ankle:pulse:20:1:0.2"]))
    p1, p2 = r1.response[0], r2.response[0]
    assert p2["peak_ankle_deg"] == pytest.approx(2 * p1["peak_ankle_deg"], rel=1e-9)
    assert p2["hip_ankle_ratio"] == pytest.approx(p1["hip_ankle_ratio"], rel=1e-9)
    assert abs(p1["peak_ankle_deg"]) > 0.01
    assert posture.simulate(_linear()).response is None


@pytest.mark.parametrize("bad, needle", [
    (["knee:pulse:1:0:1"], "unknown channel"),
    (["ankle:sine:1:0:1"], "frequency_hz"),
    ([{"kind": "pulse", "channel": "ankle", "magnitude": 1.0, "start_s": -1.0,
       "duration_s": 1.0}], "start_s"),
    ([{"kind": "pulse", "channel": "ankle"}], "perturbations[0]"),
    ([3.0], "perturbations[0]"),
])
def test_bad_perturbations_are_value_errors_naming_the_field(bad, needle):
    with pytest.raises(ValueError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        posture.Scenario(perturbations=bad)


def test_perturb_sweep_returns_arrays_and_stops_at_a_fall():
    sc = posture.Scenario(duration=2.0)
    r = posture.perturb_sweep(sc, channel="ankle", magnitudes=[10, 20, 3000, 5000],
                              start=0.5, controllers=["lqr"], seeds=1)
    assert list(r["magnitude"]) == [10.0, 20.0, 3000.0]
    assert r["controller"] == ["lqr"] * 3
    assert r["fell"].dtype == bool and list(r["fell"]) == [False, False, True]
    # 3000 N m at the ankle: the COP leaves the foot on the pulse's first step (t = 0.5 s).
    assert np.isnan(r["fell_at_s"][0]) and r["fell_at_s"][2] >= 0.5
    for key in ["peak_ankle_deg", "peak_hip_deg", "peak_cop_mm", "hip_ankle_ratio"]:
        assert r[key].shape == (3,)
    again = posture.perturb_sweep(sc, channel="ankle", magnitudes=[10, 20, 3000, 5000],
                                  start=0.5, controllers=["lqr"], seeds=1, threads=1)
    assert np.array_equal(r["peak_ankle_deg"], again["peak_ankle_deg"])
    with pytest.raises(ValueError, match="controllers"):
        posture.perturb_sweep(channel="ankle", magnitudes=[1], controllers=["pid"])
    with pytest.raises(ValueError, match="magnitudes"):
        posture.perturb_sweep(channel="ankle", magnitudes=[])
