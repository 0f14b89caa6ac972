"""Issue 32, classes 8 and 9 in Python: no meaningless result is returned as a result, and
values that would fail later as a solver failure are ValueErrors naming the setting."""


import numpy as np
import pytest

import posture


def test_a_motionless_recording_is_not_fitted():
    still = (np.full(2000, 0.01), 100.0)
    with pytest.raises(ValueError, match="motionless"):
        posture.fit([still], posture.Scenario(dt=0.01), seeds=1, budget=2)


def test_a_perturbation_after_the_run_is_refused():
    with pytest.raises(ValueError, match="start_s"):
        posture.perturb_sweep(
            channel="ankle", magnitudes=[10.0], start=1.0, run_duration=0.5, controllers=["lqr"]
        )


def test_one_seed_has_no_standard_deviation():
    runs = posture.simulate_ensemble(posture.Scenario(duration=0.5), 1)
    st = posture.ensemble_stats(runs)
    # Undefined with one seed: None in Python (null in JSON, n/a in the CLI's tables), never 0.
    assert st["std"]["cop"]["rms_mm"] is None
    assert st["mean"]["cop"]["rms_mm"] > 0


def test_ensemble_seeds_do_not_wrap():
    with pytest.raises(ValueError, match="seed"):
        posture.simulate_ensemble(posture.Scenario(duration=0.1, seed=2**64 - 1), 2)


@pytest.mark.parametrize(
    "kw, word",
    [
        (dict(q=1e-320), "controller.q"),
        (dict(activation_tau=1e-320), "activation_tau_s"),
        (dict(controller="lqg", activation_tau=1e-6), "activation_tau_s"),
        (dict(dt=1.0, delay=0.0), "dt_s"),
        (dict(controller="lqg", pade_order=10, delay=2.0), "pade_order"),
    ],
)
def test_values_that_failed_as_solver_failures_are_value_errors(kw, word):
    with pytest.raises(ValueError, match=word):
        posture.simulate(duration=0.05, **kw)
