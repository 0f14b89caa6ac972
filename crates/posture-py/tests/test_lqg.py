"""The second paper's LQG from Python: the Pade block against python-control's ``pade()``,
the CARE with cross term against scipy's ``solve_continuous_are(..., s=...)``, the design's
poles by block, and ``Scenario(controller="lqg")`` in the closed loop."""

import numpy as np
import pytest

import posture

control = pytest.importorskip("control")
scipy_linalg = pytest.importorskip("scipy.linalg")

# The Pade block's frequency response and python-control's num/den agree to rounding
# (both are evaluated from closed-form coefficients; the state-space realization adds a
# few ulps per order).
PADE_TF_TOL = 1e-9
# Independent CARE solvers (Cayley/doubling with Newton polish here, Schur in scipy) agree
# to this relative accuracy (the bound).
CARE_TOL = 1e-8
SEPARATION_TOL = 1e-8


def pade_block(d, joint=0):
    """(A_d, B_d, C_d, D_d) of one joint's Pade block, from the extended plant: the delay
    states feed the activation row through C_d / tau_a, the command through D_d / tau_a."""
    blocks = np.array(d["blocks"])
    idx = np.flatnonzero(blocks == "delay")
    n = len(idx) // 2
    z = idx[joint * n:(joint + 1) * n]
    a, b = d["A"], d["B"]
    ia = 4 + joint
    tau = -1.0 / a[ia, ia]
    return a[np.ix_(z, z)], b[z, joint], a[ia, z] * tau, b[ia, joint] * tau


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5, 6])
def test_pade_matches_python_control(order):
    d = posture.lqg(pade_order=order)
    ad, bd, cd, dd = pade_block(d)
    assert ad.shape == (order, order)
    t_nd = 0.1 / d["time_unit_s"]  # mihelj2003: 0.1 s processing delay, no sensory delay
    num, den = control.pade(t_nd, order)
    for w in np.logspace(-2, 2, 40) / t_nd:
        s = 1j * w
        h = cd @ np.linalg.solve(s * np.eye(order) - ad, bd) + dd
        ref = np.polyval(num, s) / np.polyval(den, s)
        assert abs(h - ref) < PADE_TF_TOL * max(1.0, abs(ref)), (order, w, h, ref)
        assert abs(abs(h) - 1.0) < PADE_TF_TOL  # all-pass
    # Same poles as python-control's denominator.
    mine = np.sort_complex(np.linalg.eigvals(ad))
    theirs = np.sort_complex(np.roots(den))
    np.testing.assert_allclose(mine, theirs, rtol=1e-8)


def random_care(seed, n=6, m=2):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n))
    b = rng.normal(size=(n, m))
    g = rng.normal(size=(n + m, n + m))
    w = g @ g.T + 0.1 * np.eye(n + m)  # [[Q, S], [S', R]] positive definite
    return a, b, w[:n, :n], w[n:, n:], w[:n, n:]


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_care_with_cross_term_matches_scipy(seed):
    a, b, q, r, s = random_care(seed)
    x, k, residual = posture.care(a, b, q, r, s)
    ref = scipy_linalg.solve_continuous_are(a, b, q, r, s=s)
    assert np.max(np.abs(x - ref)) <= CARE_TOL * np.max(np.abs(ref))
    np.testing.assert_allclose(k, np.linalg.solve(r, b.T @ ref + s.T), rtol=1e-7, atol=1e-9)
    assert residual < 1e-10
    assert np.all(np.linalg.eigvals(a - b @ k).real < 0)


def test_lqg_design_matches_scipy_and_separates():
    d = posture.lqg()
    n = d["A"].shape[0]
    assert n == 14 and d["C_meas"].shape == (5, 14)
    ref = scipy_linalg.solve_continuous_are(d["A"], d["B"], d["Rxx"], d["Ruu"], s=d["Rxu"])
    assert np.max(np.abs(d["P"] - ref)) <= CARE_TOL * np.max(np.abs(ref))
    # The observer's dual CARE.
    w = d["B"] @ d["Sw"] @ d["B"].T
    sig = scipy_linalg.solve_continuous_are(d["A"].T, d["C_meas"].T, w, d["Sv"])
    assert np.max(np.abs(d["Sigma"] - sig)) <= CARE_TOL * np.max(np.abs(sig))
    beta = d["time_unit_s"]
    reg = np.sort_complex(np.linalg.eigvals(d["A"] - d["B"] @ d["K"]) / beta)
    mine = np.sort_complex(np.concatenate(list(d["poles"]["regulator"].values())))
    np.testing.assert_allclose(reg, mine, rtol=1e-9, atol=1e-9)
    assert d["separation_error"] < SEPARATION_TOL
    assert set(d["poles"]["open_loop"]) == {"pendulum", "activation", "delay"}
    assert len(d["poles"]["closed_loop"]) == 2 * n
    assert d["weights"] == {"q": 10.0, "r1": 1.0, "r2": 1.0}


def test_lqg_keywords_and_errors():
    d = posture.lqg(pade_order=2, activation_tau=0.05)
    assert d["A"].shape == (10, 10)
    assert np.isclose(-1.0 / d["A"][4, 4] * d["time_unit_s"], 0.05)
    with pytest.raises(ValueError, match="pade_order"):
        posture.lqg(pade_order=0)
    with pytest.raises(ValueError, match="activation_tau"):
        posture.lqg(activation_tau=-1.0)
    with pytest.raises(ValueError, match="S"):
        posture.care(np.eye(2), np.eye(2), np.eye(2), np.eye(2), "x")


def test_scenario_lqg_closed_loop():
    s = posture.Scenario(controller="lqg", body="mihelj2003", sensory_delay=0.0,
                         motor_delay=0.1, activation_tau=0.1, pade_order=4, duration=5.0)
    assert s.controller == "lqg"
    assert s.to_dict()["controller"]["activation_tau_s"] == 0.1
    r = posture.simulate(s)
    assert not r.fell
    assert r.solver["controller"] == "lqg"
    assert r.angles.shape == (500, 2)


def test_named_mihelj2003_is_the_lqg():
    s = posture.Scenario.named("mihelj2003")
    assert (s.controller, s.body.name, s.activation_tau, s.pade_order) == (
        "lqg", "mihelj2003", 0.1, 4)
    assert (s.sensory_delay, s.motor_delay) == (0.0, 0.1)
    d = posture.lqg(s)
    assert d["A"].shape == (14, 14)
    with pytest.raises(ValueError, match="mihelj2003"):
        posture.Scenario.named("nope")
