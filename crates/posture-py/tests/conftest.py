"""Shared fixtures of the posture Python tests.

The CLI comparisons need the `posture-cli` binary: set POSTURE_CLI to its path, or have
cargo on PATH (then `cargo run -q --release -p posture-cli --` is used from the repository
root). Without either those tests are skipped.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
from pathlib import Path

import pytest

# The Ctrl-C tests need SIGINT to reach Python. A shell that starts a job in the background
# without job control (`cmd &` in a script, nohup) starts it with SIGINT ignored, and Python
# then installs no KeyboardInterrupt handler, neither here nor in the interpreters these tests
# start (an ignored signal stays ignored across exec; a handled one is reset to the default).
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

REPO_ROOT = Path(__file__).resolve().parents[3]
PKG_ROOT = Path(__file__).resolve().parents[1]


def _cli_command() -> list[str] | None:
    exe = os.environ.get("POSTURE_CLI")
    if exe:
        return [exe]
    if shutil.which("cargo") and (REPO_ROOT / "crates" / "posture-cli" / "Cargo.toml").is_file():
        return ["cargo", "run", "-q", "--release", "-p", "posture-cli", "--"]
    return None


@pytest.fixture(scope="session")
def cli():
    """Run `posture-cli ARGS... --json` and return the parsed JSON (skips without a CLI)."""
    cmd = _cli_command()
    if cmd is None:
        pytest.skip("posture-cli not available (set POSTURE_CLI or put cargo on PATH)")

    def run(*args: str):
        p = subprocess.run(
            [*cmd, *args],
            cwd=REPO_ROOT,
            capture_output=True,
            text=True,
            timeout=900,
        )
        if p.returncode != 0:
            if "unrecognized subcommand" in p.stderr or "unexpected argument" in p.stderr:
                pytest.skip(f"posture-cli does not support {args[0]!r} yet: {p.stderr.strip()}")
            raise AssertionError(f"posture-cli {' '.join(args)} failed ({p.returncode}):\n{p.stderr}")
        return json.loads(p.stdout)

    return run


# The per-step arrays of a SimulationResult (attribute names; `read_mcap` returns the same keys).
RESULT_ARRAYS = (
    "t",
    "state",
    "angles",
    "rates",
    "estimate",
    "measurement",
    "commands",
    "torques",
    "cop",
    "cop_linear",
    "process_noise",
    "sensor_noise",
    "solver_iterations",
    "solver_fell_back",
)


@pytest.fixture(scope="session")
def result_arrays() -> tuple[str, ...]:
    """The names of the per-step arrays of a `SimulationResult` (also the array keys of
    `read_mcap`), for the tests that compare two results array by array."""
    return RESULT_ARRAYS
