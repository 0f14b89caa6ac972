import numpy as np
import pytest

import posture


def test_sway_metrics_definitions():
    phi = np.array([0.1, -0.1, 0.0, 0.2])
    u = np.array([1.0, 2.0, -1.0])
    m = posture.sway_metrics(phi, u)
    assert set(m) == {"mean_abs_deg", "l2_over_n_deg", "max_abs_deg", "rms_deg", "energy_j", "sd_deg"}
    assert m["sd_deg"] == pytest.approx(np.degrees(np.std(phi)))
    assert m["mean_abs_deg"] == pytest.approx(np.degrees(np.abs(phi).mean()))
    assert m["l2_over_n_deg"] == pytest.approx(np.degrees(np.linalg.norm(phi) / 4))
    assert m["max_abs_deg"] == pytest.approx(np.degrees(0.2))
    assert m["rms_deg"] == pytest.approx(np.degrees(np.sqrt(np.mean(phi**2))))
    assert m["energy_j"] == pytest.approx(abs(1 * -0.2) + abs(2 * 0.1) + abs(-1 * 0.2))
    # Lists work too, and a torque per angle sample (the last one does no work).
    assert posture.sway_metrics(list(phi), list(u) + [5.0]) == m


def test_cop_metrics():
    m = posture.cop_metrics([0.010, 0.012])
    assert m["rms_mm"] == pytest.approx(1.0)
    assert m["range_mm"] == pytest.approx(2.0)


def test_sdf_and_fit():
    rng = np.random.default_rng(0)
    dt = 0.01
    cop = 1e-3 * np.cumsum(rng.standard_normal(3000)) * 0.1
    lags, msd = posture.sdf(cop, dt, max_lag=2.0)
    assert lags.shape == msd.shape == (201,)
    assert lags[0] == 0 and msd[0] == 0 and lags[-1] == pytest.approx(2.0)
    lag = 50
    assert msd[lag] == pytest.approx(1e6 * np.mean((cop[lag:] - cop[:-lag]) ** 2), rel=1e-10)
    fit = posture.fit_sdf(lags, msd)
    assert set(fit) == {
        "critical_time_s",
        "critical_msd_mm2",
        "d_short_mm2_s",
        "d_long_mm2_s",
        "short_term",
        "long_term",
        "sse_mm4",
        "n_points",
    }
    assert set(fit["short_term"]) == {"slope_mm2_s", "intercept_mm2", "start_s", "end_s"}
    assert 0 < fit["critical_time_s"] < 2.0
    assert fit["n_points"] == 200
    f2 = posture.fit_sdf(lags, msd, fit_max_lag=1.0, breakpoint_min=0.2, min_points_per_region=5)
    assert f2["n_points"] == 100 and f2["critical_time_s"] >= 0.2
    # Default max_lag is 10 s.
    assert posture.sdf(np.zeros(2001), dt)[0][-1] == pytest.approx(10.0)


def test_errors():
    with pytest.raises(ValueError, match="phi"):
        posture.sway_metrics([], [])
    with pytest.raises(ValueError, match="invalid u"):
        posture.sway_metrics([0.0, 0.1, 0.2], [1.0])
    with pytest.raises(ValueError, match=r"phi\[1\]"):
        posture.sway_metrics([0.0, float("nan")], [0.0])
    with pytest.raises(ValueError, match="cop"):
        posture.cop_metrics([])
    with pytest.raises(ValueError, match=r"cop\[2\]"):
        posture.cop_metrics([0.0, 0.0, float("inf")])
    with pytest.raises(ValueError, match="invalid dt"):
        posture.sdf(np.zeros(100), 0.0)
    with pytest.raises(ValueError, match="invalid max_lag"):
        posture.sdf(np.zeros(100), 0.01, max_lag=5.0)
    with pytest.raises(ValueError, match="msd_mm2"):
        posture.fit_sdf([0.0, 0.1, 0.2], [0.0, 1.0])
    with pytest.raises(ValueError, match="min_points_per_region"):
        posture.fit_sdf(np.arange(10.0), np.arange(10.0), min_points_per_region=1)
    with pytest.raises(ValueError, match="min_points_per_region"):
        posture.fit_sdf(np.arange(10.0), np.arange(10.0), min_points_per_region=-1)
    with pytest.raises((TypeError, ValueError)):
        posture.cop_metrics(np.zeros((3, 2)))


def test_fit_sdf_regions_is_the_fit_simulate_reports():
    # Exact two lines meeting at 1.7 s, between the classic regions (0, 1] and [2.5, 10] s.
    lags = np.arange(1001) * 0.01
    msd = np.where(lags <= 1.7, 30.0 + 20.0 * (lags - 1.7), 30.0 + 2.0 * (lags - 1.7))
    fit = posture.fit_sdf_regions(lags, msd)
    assert fit["critical_time_s"] == pytest.approx(1.7, abs=1e-9)
    assert fit["d_short_mm2_s"] == pytest.approx(10.0, rel=1e-9)
    assert fit["d_long_mm2_s"] == pytest.approx(1.0, rel=1e-9)
    assert fit["n_points"] == 100 + 751
    with pytest.raises(ValueError, match="long_min_s"):
        posture.fit_sdf_regions(lags, msd, long_min=0.5)
    # The simulated run's ``sdf`` is this fit of its own SDF curve.
    r = posture.simulate(posture.Scenario(controller="lqr", duration=30.0), seed=1)
    got = posture.fit_sdf_regions(r.sdf_lags_s, r.sdf_msd_mm2)
    assert r.metrics["sdf"]["critical_time_s"] == pytest.approx(got["critical_time_s"], rel=1e-12)
