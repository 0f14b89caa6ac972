import numpy as np
import pytest

import posture

X0 = [0.01, 0.0, 0.0, 0.0]


def test_plan_shapes_units_and_status():
    nqr = posture.Nqr(dt=0.01, horizon=1.0)
    assert nqr.horizon_steps == 100 and nqr.horizon == pytest.approx(1.0) and nqr.dt == 0.01
    assert nqr.weights == {"q": 10.0, "r1": 1.0, "r2": 1.0, "p": 4}
    assert nqr.cold_gain.shape == (2, 4)
    plan = nqr.solve(X0)
    assert plan["commands"].shape == (100, 2) and plan["commands_nd"].shape == (100, 2)
    assert plan["states"].shape == (101, 4) and plan["states_nd"].shape == (101, 4)
    assert plan["cop_deviation"].shape == (101,)
    np.testing.assert_allclose(plan["states"][0], X0, atol=1e-15)
    u = nqr.body.units
    np.testing.assert_allclose(plan["commands"], plan["commands_nd"] * u["torque_nm"], rtol=1e-14)
    np.testing.assert_allclose(plan["states"][:, 2:], plan["states_nd"][:, 2:] / u["beta_s"], rtol=1e-14)
    np.testing.assert_allclose(plan["cop_deviation"], plan["cop_deviation_nd"] * u["length_m"], rtol=1e-14)
    st = plan["status"]
    assert st["backend"] == "newton" and st["fell_back"] is False
    assert st["newton"]["outcome"] == "converged"
    assert plan["cost"] > 0
    # Leaning forward: the ankle pushes back (plantar-flexion torque, negative).
    assert plan["commands"][0, 0] < 0


def test_backends_agree_and_warm_start():
    nqr = posture.Nqr(horizon=0.5)
    a = nqr.solve(X0)
    c = nqr.solve(X0, backend="clarabel")
    assert c["status"]["backend"] == "clarabel" and c["status"]["clarabel"] is not None
    np.testing.assert_allclose(c["commands"], a["commands"], rtol=1e-3, atol=1e-3 * np.abs(a["commands"]).max())
    n = nqr.solve(X0, backend="newton")
    assert n["status"]["backend"] == "newton"
    w = nqr.solve(X0, warm=True)
    assert w["status"]["newton"]["warm_started"] is True
    nqr.reset()
    assert nqr.solve(X0, warm=True)["status"]["newton"]["warm_started"] is False


def test_errors():
    with pytest.raises(ValueError, match="horizon"):
        posture.Nqr(dt=0.01, horizon=0.015)
    with pytest.raises(ValueError, match="invalid p = 3"):
        posture.Nqr(p=3)
    with pytest.raises(ValueError, match="invalid p"):
        posture.Nqr(p=-2)
    with pytest.raises(ValueError, match="r2"):
        posture.Nqr(r2=-1)
    with pytest.raises(ValueError, match="invalid dt"):
        posture.Nqr(dt=0)
    nqr = posture.Nqr(horizon=0.1)
    with pytest.raises(ValueError, match="x0"):
        nqr.solve([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="x0"):
        nqr.solve([float("nan"), 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="backend"):
        nqr.solve(X0, backend="ipopt")


def test_solver_error():
    nqr = posture.Nqr(horizon=0.1)
    # A start so far out that the quartic cost would overflow is refused before the solver
    # (issue 17: states beyond 1 rad / 10 rad/s are not a standing body).
    with pytest.raises(ValueError, match=r"x0\[0\]"):
        nqr.solve([1e200, 0.0, 0.0, 0.0], backend="newton")
    assert issubclass(posture.SolverError, RuntimeError)
