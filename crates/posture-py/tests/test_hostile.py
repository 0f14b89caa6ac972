"""Hostile input (issue 17): absurd sizes are ValueError before any allocation, never a
PanicException or an abort; Ctrl-C during a long call is a KeyboardInterrupt, promptly."""

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import posture

# How long a Ctrl-C may take to stop a call, s (the binding checks signals every 50 ms; the
# closed loop stops after its current step).
INTERRUPT_LATENCY_S = 5.0
# Upper bound on a whole subprocess case, s, so that a regression cannot hang CI.
CASE_TIMEOUT_S = 120.0


@pytest.mark.parametrize(
    "call, word",
    [
        (lambda: posture.simulate_ensemble(posture.Scenario(duration=0.1), 2**63 - 1), "n"),
        (lambda: posture.simulate_ensemble(posture.Scenario(duration=0.1), 10**9), "n"),
        (lambda: posture.simulate_ensemble(posture.Scenario(duration=0.1), 2, threads=10**6), "threads"),
        (lambda: posture.lqr(sensory_delay=1e4), "sensory_delay"),
        (lambda: posture.lqr(sensory_delay=1.0, motor_delay=1.0), "augmented"),
        (lambda: posture.augmented_system(sensory_delay=100, motor_delay=100), "sensory_delay"),
        (lambda: posture.simulate(delay=1e7), "sensory_delay"),
        (lambda: posture.Nqr(horizon=1e6), "horizon"),
        (lambda: posture.simulate(duration=1e6, controller="lqr"), "duration_s"),
        (lambda: posture.simulate(duration=0.005), "duration_s"),
        (lambda: posture.simulate(dt=1e-300), "dt_s"),
        (lambda: posture.simulate(q=1e308), "q"),
        (lambda: posture.simulate(sensor_noise=1e308), "sensor_sigma"),
        (lambda: posture.Nqr(p=34), "p"),
        (lambda: posture.Nqr(q=1e308), "q"),
        (lambda: posture.Nqr().solve([1e3, 0, 0, 0]), "x0"),
        (lambda: posture.sway_metrics([1e308, -1e308], [0.0, 0.0]), "phi"),
        (lambda: posture.linearize(dt=50), "dt"),
        (lambda: posture.Body.from_toml("[trunk]\nmass = 1e300"), "trunk.mass"),
    ],
)
def test_absurd_values_are_value_errors(call, word):
    t0 = time.monotonic()
    with pytest.raises(ValueError) as e:
        call()
    assert word in str(e.value)
    assert "0000000000" not in str(e.value), str(e.value)
    assert time.monotonic() - t0 < 10.0


def test_values_at_the_limits_still_run():
    r = posture.simulate(duration=0.01, dt=0.01, horizon=0.1, delay=0.0)
    assert r.steps == 1
    s = posture.sway_metrics(np.array([0.01, -0.01]), np.array([1.0, 1.0]))
    assert all(v is not None for v in s.values())


def _interrupted(code: str) -> subprocess.CompletedProcess:
    """Run `code` in a fresh interpreter that prints READY before its long call, send it
    SIGINT half a second later, and return what it did."""
    p = subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = p.stdout.readline()
        assert line.strip() == "READY", line + p.stderr.read()
        time.sleep(0.5)
        t_sig = time.monotonic()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=CASE_TIMEOUT_S)
        latency = time.monotonic() - t_sig
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    assert latency < INTERRUPT_LATENCY_S, f"stopped {latency:.1f} s after SIGINT; {err}"
    return subprocess.CompletedProcess(p.args, p.returncode, line + out, err)


@pytest.mark.skipif(os.name != "posix", reason="SIGINT to a child process")
@pytest.mark.parametrize(
    "call",
    [
        "posture.simulate(duration=3600.0, controller='nqr')",
        "posture.simulate_ensemble(posture.Scenario(duration=600.0, controller='nqr'), 4, threads=2)",
        "posture.simulate_many([posture.Scenario(duration=600.0, seed=s, controller='nqr') for s in range(4)], threads=2)",
    ],
)
def test_ctrl_c_is_a_prompt_keyboard_interrupt(call):
    # A fresh interpreter: its first numpy array comes after the interrupt (the case that was
    # a PanicException about numpy's API capsule).
    code = f"""
import sys
import posture
print("READY", flush=True)
try:
    {call}
except KeyboardInterrupt:
    print("CAUGHT", flush=True)
    r = posture.simulate(duration=0.1)
    print("AFTER", r.steps, r.cop.shape, flush=True)
    sys.exit(0)
print("NOT INTERRUPTED", flush=True)
sys.exit(3)
"""
    r = _interrupted(code)
    assert "PanicException" not in r.stderr, r.stderr
    assert r.returncode == 0, r.stdout + r.stderr
    assert "CAUGHT" in r.stdout and "AFTER 10 (10,)" in r.stdout, r.stdout + r.stderr


@pytest.mark.skipif(os.name != "posix", reason="SIGINT to a child process")
def test_ctrl_c_uncaught_ends_the_interpreter_as_keyboard_interrupt():
    r = _interrupted(
        'import posture\nprint("READY", flush=True)\nposture.simulate(duration=3600.0, controller="nqr")\n'
    )
    assert "KeyboardInterrupt" in r.stderr, r.stderr
    assert "PanicException" not in r.stderr, r.stderr
    assert r.returncode != 0


def test_devices_fifos_and_links_are_never_replaced(tmp_path):
    r = posture.simulate(duration=0.1)
    # An MCAP file is written with seeks: a device is refused (and stays a device).
    with pytest.raises(ValueError) as e:
        posture.write_mcap(r, "/dev/full")
    assert "regular file" in str(e.value)
    assert os.path.exists("/dev/full") and not os.path.isfile("/dev/full")
    fifo = tmp_path / "pipe.mcap"
    os.mkfifo(fifo)
    with pytest.raises(ValueError):
        posture.write_mcap(r, fifo)
    assert not os.path.isfile(fifo) and os.path.exists(fifo)
    # A symbolic link to a regular file: the target is written, the link stays.
    target = tmp_path / "target.mcap"
    target.write_bytes(b"old")
    link = tmp_path / "link.mcap"
    link.symlink_to(target)
    posture.write_mcap(r, link)
    assert link.is_symlink()
    assert posture.read_mcap(target)["t"].shape == (10,)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.mcap", "pipe.mcap", "target.mcap"]
