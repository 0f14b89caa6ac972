"""Issue #32, class 1: the long calls that used to ignore Ctrl-C (`perturb_sweep`) or answer it
only when done (`analyze` and `sdf` of long records, 20-60 s late) raise KeyboardInterrupt
within a second, without a PanicException, and the interpreter goes on working."""

import os
import signal
import subprocess
import sys
import time

import pytest

# The bound: Python never ignores Ctrl-C for more than 1 s.
INTERRUPT_LATENCY_S = 1.0
CASE_TIMEOUT_S = 120.0

SETUP = {
    "perturb_sweep": "",
    "sdf": "import numpy as np\nx = np.cumsum(np.random.default_rng(0).standard_normal(1_000_000)) * 1e-4\n",
    "analyze": "import numpy as np\nrng = np.random.default_rng(0)\nap = np.cumsum(rng.standard_normal(2_000_000)) * 1e-2\nml = np.cumsum(rng.standard_normal(2_000_000)) * 1e-2\n",
}
CALLS = {
    # About an hour of NQR runs.
    "perturb_sweep": "posture.perturb_sweep(channel='ankle', magnitudes=[1.0, 2.0, 3.0], controllers=['nqr'], seeds=500, run_duration=60.0, threads=2)",
    # 1e6 samples x 5e5 lags: minutes.
    "sdf": "posture.sdf(x, 0.01, max_lag=5000.0)",
    # 2e6 samples at 10 kHz: the 10 s SDF has 1e5 lags, minutes.
    "analyze": "posture.analyze(ap, ml=ml, rate=10000.0)",
}


@pytest.mark.skipif(os.name != "posix", reason="SIGINT to a child process")
@pytest.mark.parametrize("name", sorted(CALLS))
def test_long_calls_raise_keyboard_interrupt_within_a_second(name):
    code = f"""
import sys
import posture
{SETUP[name]}
print("READY", flush=True)
try:
    {CALLS[name]}
except KeyboardInterrupt:
    print("CAUGHT", flush=True)
    r = posture.simulate(duration=0.1)
    print("AFTER", r.steps, flush=True)
    sys.exit(0)
print("NOT INTERRUPTED", flush=True)
sys.exit(3)
"""
    p = subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = p.stdout.readline()
        assert line.strip() == "READY", line + p.stderr.read()
        time.sleep(1.0)
        t_sig = time.monotonic()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=CASE_TIMEOUT_S)
        latency = time.monotonic() - t_sig
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    assert "PanicException" not in err, err
    assert p.returncode == 0, out + err
    assert "CAUGHT" in out and "AFTER 10" in out, out + err
    assert latency < INTERRUPT_LATENCY_S, f"{name}: stopped {latency:.2f} s after SIGINT"
