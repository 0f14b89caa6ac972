"""The long calls release the GIL: Python threads run simulations in parallel."""

import hashlib
import threading
import time

import pytest

import posture


def _scenario(duration):
    # Low noise: the run goes to its end (no divergence stops it early).
    # The NQR: a run long enough to measure (the default LQR takes microseconds a step).
    return posture.Scenario(duration=duration, horizon=4.0, noise=0.001, seed=1, controller="nqr")


def _time(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def _in_two_threads(fn):
    ts = [threading.Thread(target=fn) for _ in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()


def test_python_runs_while_a_simulation_runs():
    sc = _scenario(10.0)
    done = threading.Event()
    ticks = 0

    def work():
        posture.simulate(sc)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    # Had the run held the GIL, this loop could not have ticked while it ran.
    assert ticks > 5


def test_two_threads_take_clearly_less_than_twice_one():
    # Calibrate: each run should take about one second.
    probe = _time(lambda: posture.simulate(_scenario(5.0)))
    sc = _scenario(round(min(600.0, max(5.0, 5.0 / max(probe, 1e-3))), 1))
    sim = lambda: posture.simulate(sc)  # noqa: E731
    # Control experiment: hashing a large buffer releases the GIL too, so two hashing threads
    # show how much parallelism the (possibly shared) machine offers right now.
    buf = bytes(64 << 20)
    reps = max(1, round(_time(sim) / max(_time(lambda: hashlib.sha256(buf).digest()), 1e-3)))
    hashing = lambda: [hashlib.sha256(buf).digest() for _ in range(reps)]  # noqa: E731
    ratios, controls = [], []
    for _ in range(4):
        one = _time(sim)
        ratios.append(_time(lambda: _in_two_threads(sim)) / one)
        if ratios[-1] < 1.6:
            return
        h1 = _time(hashing)
        controls.append(_time(lambda: _in_two_threads(hashing)) / h1)
    if min(controls) >= 1.6:
        pytest.skip(f"the machine has no two free cores now (control ratios {controls}; ours {ratios})")
    pytest.fail(f"two simulations in two threads took {ratios} x one ({one:.2f} s); control {controls}")
