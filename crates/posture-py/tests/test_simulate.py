import pickle

import numpy as np
import pytest

import posture

SHORT = dict(duration=1.0, dt=0.01, horizon=1.0)
JOINT_KEYS = {"mean_abs_deg", "l2_over_n_deg", "max_abs_deg", "rms_deg", "energy_j", "sd_deg"}


def test_shapes_and_units():
    # White state noise, no muscle: the acting torque is exactly the delayed command (torque
    # noise adds; the muscle lags it, see test_the_muscle_lags_the_delayed_command).
    r = posture.simulate(**SHORT, seed=1, plant="linear", noise_input="state", activation=False)
    n = 100
    assert isinstance(r, posture.SimulationResult) and isinstance(r, posture.RunSummary)
    assert r.steps == n and not r.fell and r.fell_at_s is None and r.fall_reason is None
    assert r.t.shape == (n,)
    np.testing.assert_allclose(r.t, 0.01 * np.arange(n), rtol=1e-12, atol=1e-15)
    for name, shape in {
        "state": (n, 4),
        "angles": (n, 2),
        "rates": (n, 2),
        "estimate": (n, 4),
        "measurement": (n, 4),
        "torques": (n, 2),
        "commands": (n, 2),
        "process_noise": (n, 4),
        "sensor_noise": (n, 4),
    }.items():
        a = getattr(r, name)
        assert a.shape == shape and a.dtype == np.float64, name
    assert r.cop.shape == (n,) and r.cop_linear.shape == (n,)
    assert r.solver_iterations.shape == (n,) and r.solver_fell_back.dtype == np.bool_
    np.testing.assert_array_equal(r.angles, r.state[:, :2])
    np.testing.assert_array_equal(r.rates, r.state[:, 2:])
    # Linear plant: the plant COP is the linearized one.
    np.testing.assert_array_equal(r.cop, r.cop_linear)
    # Motor delay 0.1 s: the torque is the command issued 10 steps earlier, zero before.
    np.testing.assert_array_equal(r.torques[:10], 0.0)
    np.testing.assert_array_equal(r.torques[10:], r.commands[:-10])


def test_the_muscle_lags_the_delayed_command():
    # The default's muscle (white state noise, so no motor noise on the command): the recorded
    # torque a(k) follows a(k+1) = alpha a(k) + (1 - alpha) u_c(k - n_a), alpha = exp(-dt/tau).
    r = posture.simulate(**SHORT, seed=1, plant="linear", noise_input="state")
    s = posture.Scenario(**SHORT, plant="linear", noise_input="state")
    assert s.activation and s.activation_tau == 0.4
    alpha = np.exp(-0.01 / 0.4)
    ud = np.vstack([np.zeros((10, 2)), r.commands[:-10]])
    np.testing.assert_allclose(
        r.torques[1:], alpha * r.torques[:-1] + (1 - alpha) * ud[:-1], rtol=1e-12, atol=1e-12
    )
    assert np.abs(r.torques - ud).max() > 0.1 * np.abs(ud).max()


def test_metrics_and_solver_dicts():
    r = posture.simulate(**SHORT, seed=2, controller="nqr")
    m = r.metrics
    assert set(m) == {"ankle", "hip", "cop", "sdf"}
    assert set(m["ankle"]) == JOINT_KEYS and set(m["hip"]) == JOINT_KEYS
    assert set(m["cop"]) == {"rms_mm", "range_mm", "mean_speed_mm_s", "mean_freq_hz"}
    assert m["ankle"] == posture.sway_metrics(r.angles[:, 0], r.torques[:, 0])
    assert m["hip"] == posture.sway_metrics(r.angles[:, 1], r.torques[:, 1])
    assert {k: m["cop"][k] for k in ("rms_mm", "range_mm")} == posture.cop_metrics(r.cop)
    lags, msd = posture.sdf(r.cop, 0.01, 0.5)
    np.testing.assert_array_equal(lags, r.sdf_lags_s)
    np.testing.assert_array_equal(msd, r.sdf_msd_mm2)
    s = r.solver
    assert s["controller"] == "nqr"
    assert set(s) == {"controller", "newton_iterations_mean", "fallbacks", "time_per_step_us", "max_time_per_step_us"}
    assert s["newton_iterations_mean"] > 0
    d = r.to_dict()
    assert set(d) == {
        "fell", "fell_at_s", "fall_kind", "fall_reason", "metrics_until_s", "predictability_floor_deg",
        "floor_verdict", "base_of_support", "left_small_angle_range_at_s", "truncated", "steps", "metrics",
        "solver", "scenario",
    }
    assert set(d["predictability_floor_deg"]) == {"ankle", "hip"}
    assert d["scenario"] == r.scenario.to_dict()


def test_determinism_by_seed():
    a = posture.simulate(**SHORT, seed=7)
    b = posture.simulate(posture.Scenario(**SHORT, seed=7))
    c = posture.simulate(**SHORT, seed=8)
    for name in ["state", "estimate", "measurement", "commands", "torques", "cop", "process_noise"]:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.metrics == b.metrics
    assert not np.array_equal(a.state, c.state)
    assert not np.array_equal(a.process_noise, c.process_noise)


def test_lqr_controller_and_estimators():
    r = posture.simulate(**SHORT, controller="lqr", estimator="exact", activation=False, sensor_noise=0.001, noise_input="torque")
    assert r.solver["controller"] == "lqr"
    assert r.scenario.controller == "lqr" and r.scenario.estimator == "exact"
    assert np.any(r.sensor_noise != 0)
    np.testing.assert_array_equal(r.process_noise[:, 2:], 0.0)


def test_nonlinear_plant_falls():
    r = posture.simulate(duration=5.0, horizon=0.5, plant="nonlinear", initial_state=[0.3, 0.0, 0.0, 0.0], noise=0.0)
    assert r.fell and r.fell_at_s is not None and r.fall_reason
    assert r.steps < 500 and r.t.shape == (r.steps,) and r.cop.shape == (r.steps,)
    assert r.t[-1] == pytest.approx(r.fell_at_s)


def test_scenario_fields_and_replace():
    s = posture.Scenario(delay=0.05, dt=0.01, body="winter", seed=3, initial_state=np.array([0.01, 0, 0, 0]))
    assert s.sensory_delay == s.motor_delay == 0.05
    assert s.body == posture.Body("winter") and s.seed == 3
    assert s.initial_state == (0.01, 0.0, 0.0, 0.0)
    assert s.steps == 6000 and s.horizon_steps == 400
    t = s.replace(motor_delay=0.1, controller="lqr")
    assert t.sensory_delay == 0.05 and t.motor_delay == 0.1 and t.controller == "lqr"
    assert s.controller == "lqr"
    assert posture.Scenario.from_toml(t.to_toml()) == t
    assert pickle.loads(pickle.dumps(t)) == t
    d = posture.Scenario().to_dict()
    assert d["timing"]["dt_s"] == 0.01 and d["timing"]["duration_s"] == 60.0
    # The default young adult (fitted to the shared recordings, see the README).
    assert d["controller"]["kind"] == "lqr"
    assert d["controller"]["q"] == 0.02 and d["controller"]["cop_power"] == 4
    assert d["controller"]["activation"] is True and d["controller"]["activation_tau_s"] == 0.4
    assert d["noise"]["sigma"] == 0.002 and d["noise"]["input"] == "torque"
    assert d["noise"]["tau_s"] == 2.0 and d["plant"]["kind"] == "nonlinear"
    assert posture.Scenario().activation and not posture.Scenario(controller="nqr").activation
    with pytest.raises(ValueError, match="controller.activation"):
        posture.Scenario(controller="nqr", activation=True)
    with pytest.raises(ValueError, match="estimator"):
        posture.Scenario(estimator="exact")
    li = posture.Scenario.named("li2012").to_dict()
    assert li["controller"]["kind"] == "nqr" and li["controller"]["q"] == 10.0
    assert li["noise"]["sigma"] == 0.01 and li["noise"]["input"] == "state"


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(delay=0.015), "invalid sensory_delay = 0.015 s: not a multiple of dt = 0.01 s"),
        (dict(motor_delay=0.105), "motor_delay"),
        (dict(dt=0.0), "invalid timing.dt_s"),
        (dict(duration=-1.0), "invalid timing.duration_s"),
        (dict(noise=-0.1), "invalid noise"),
        (dict(noise=float("nan")), "invalid noise"),
        (dict(sensor_noise=-1.0), "invalid noise.sensor_sigma"),
        (dict(q=-1.0), "invalid controller.q"),
        (dict(r1=0.0), "invalid controller.r1"),
        (dict(r2=float("inf")), "invalid r2 = inf"),
        (dict(cop_power=3), "invalid controller.cop_power = 3"),
        (dict(cop_power=-4), "invalid cop_power = -4"),
        (dict(horizon=0.015, controller="nqr"), "invalid controller.horizon_s"),
        (dict(seed=-1), "invalid seed = -1"),
        (dict(controller="pid"), "invalid controller = 'pid'"),
        (dict(plant="rigid"), "invalid plant"),
        (dict(estimator="ekf"), "invalid estimator"),
        (dict(noise_input="sensor"), "invalid noise_input"),
        (dict(initial_state=[0.0, 0.0, 0.0]), "invalid initial_state"),
        (dict(initial_state=[2.0, 0.0, 0.0, 0.0]), "initial_state\\[0\\]"),
        (dict(body="nobody"), "unknown body preset"),
    ],
)
def test_invalid_scenarios(kwargs, message):
    with pytest.raises(ValueError, match=message):
        posture.Scenario(**kwargs)
    with pytest.raises(ValueError, match=message):
        posture.simulate(**kwargs)
    with pytest.raises(ValueError, match=message):
        posture.Scenario().replace(**kwargs)


def test_type_errors():
    with pytest.raises(TypeError):
        posture.Scenario(bogus=1)
    with pytest.raises(TypeError):
        posture.Scenario(body=1.5)
    with pytest.raises(TypeError):
        posture.simulate_many(["not a scenario"])
    with pytest.raises(TypeError):
        posture.simulate("not a scenario")


def test_simulate_many_in_order_and_equal_to_single_runs():
    scs = [posture.Scenario(**SHORT, seed=s) for s in (5, 3, 9)]
    runs = posture.simulate_many(scs, threads=2)
    assert [r.scenario.seed for r in runs] == [5, 3, 9]
    for sc, r in zip(scs, runs):
        single = posture.simulate(sc)
        assert r.metrics == single.metrics and r.steps == single.steps
        assert type(r) is posture.SimulationResult
        np.testing.assert_array_equal(r.angles, single.angles)
        np.testing.assert_array_equal(r.cop, single.cop)
    assert [r.metrics for r in posture.simulate_many(scs, threads=1)] == [r.metrics for r in runs]
    with pytest.raises(ValueError, match="threads"):
        posture.simulate_many(scs, threads=-1)


def test_simulate_ensemble_and_stats():
    sc = posture.Scenario(**SHORT, seed=10)
    runs = posture.simulate_ensemble(sc, 3)
    assert [r.scenario.seed for r in runs] == [10, 11, 12]
    assert runs[1].metrics == posture.simulate(sc.replace(seed=11)).metrics
    st = posture.ensemble_stats(runs)
    assert st["runs"] == 3 and st["fell"] == 0
    vals = [r.metrics["cop"]["rms_mm"] for r in runs]
    assert st["mean"]["cop"]["rms_mm"] == pytest.approx(np.mean(vals), rel=1e-12)
    assert st["std"]["cop"]["rms_mm"] == pytest.approx(np.std(vals, ddof=1), rel=1e-9)
    with pytest.raises(ValueError, match=r"invalid n = 0: an integer in \[1, 10000\]"):
        posture.simulate_ensemble(sc, 0)
    with pytest.raises(ValueError, match="invalid n"):
        posture.simulate_ensemble(sc, -1)
