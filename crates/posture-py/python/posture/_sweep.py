"""``posture.sweep``: many scenarios, locally on every core or on a Dask cluster.

A thin layer: every run is :func:`posture.simulate` of one :class:`~posture.Scenario` (the
numerics are the Rust library's); this module only distributes the scenarios, keeps the
results in input order, names the scenario of a failure and shows progress.

Dask is optional (``pip install "posture-sim[dask]"``): it is imported only when a
``client`` is given.
"""

from __future__ import annotations

import sys
import time
import uuid
from collections.abc import Callable, Iterable
from typing import Any

from . import _posture
from ._posture import Scenario, SimulationResult

__all__ = ["SweepError", "sweep"]

# The plain progress counter redraws at most this often (s): often enough to look alive,
# rarely enough to cost nothing next to runs of a tenth of a second or more.
_COUNTER_INTERVAL_S = 0.5


class SweepError(RuntimeError):
    """A scenario of :func:`sweep` failed.

    The message names the scenario's position and its parameters; the original exception
    (``ValueError``, :class:`~posture.SolverError`, or whatever the task raised on a Dask
    worker) is ``__cause__``.

    Attributes:
        index: position of the failed scenario in the input.
        scenario: the :class:`~posture.Scenario` that failed.
    """

    def __init__(self, index: int, scenario: Scenario, cause: BaseException) -> None:
        self.index = index
        self.scenario = scenario
        super().__init__(
            f"scenario {index} failed: {type(cause).__name__}: {cause}\n"
            f"  scenario {index}: {scenario!r}"
        )

    def __reduce__(self) -> tuple[Any, ...]:
        return (_sweep_error, (self.index, self.scenario, self.args[0]))


def _sweep_error(index: int, scenario: Scenario, message: str) -> SweepError:
    """Unpickle a :class:`SweepError` (its cause is not pickled, its message keeps it)."""
    e = SweepError.__new__(SweepError)
    e.index = index
    e.scenario = scenario
    RuntimeError.__init__(e, message)
    return e


class _Progress:
    """tqdm when it is installed, else a plain counter on stderr; nothing when disabled."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total = total
        self.done = 0
        self._bar = None
        self._plain = False
        self._last = 0.0
        if not enabled or total == 0:
            return
        try:
            from tqdm.auto import tqdm
        except ImportError:
            self._plain = True
        else:
            self._bar = tqdm(total=total, desc="posture.sweep", unit="run")

    def update(self, done: int) -> None:
        if done <= self.done:
            return
        if self._bar is not None:
            self._bar.update(done - self.done)
        self.done = done
        if self._plain:
            now = time.monotonic()
            if now - self._last >= _COUNTER_INTERVAL_S or done == self.total:
                self._last = now
                sys.stderr.write(f"\rposture.sweep: {done}/{self.total} runs")
                if done == self.total:
                    sys.stderr.write("\n")
                sys.stderr.flush()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        elif self._plain and 0 < self.done < self.total:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _run_one(scenario: Scenario) -> SimulationResult:
    """One task of a Dask sweep: one scenario, one thread (the worker's thread pool is the
    parallelism)."""
    return _posture.simulate(scenario)


def sweep(
    scenarios: Iterable[Scenario],
    *,
    client: Any = None,
    progress: bool = True,
) -> list[SimulationResult]:
    """Run every scenario and return one :class:`~posture.SimulationResult` per scenario, in
    input order (the same runs, bit for bit, as :func:`~posture.simulate_many`).

    Without ``client``: locally, on one thread per core with the GIL released.

    With ``client`` (a ``dask.distributed.Client``): one Dask task per scenario, each running
    :func:`~posture.simulate` on one worker thread; the results are gathered back. One task
    per scenario rather than per chunk: a run costs tenths of a second (about 0.5 s for a 60 s
    NQR run) against a few milliseconds of Dask overhead per task (measured by
    ``scripts/bench_dask.py``), and single tasks balance the load across workers, let the
    progress count every run and let a failure name its scenario exactly. For very short
    runs (well under 0.1 s each) the overhead starts to show; group them into fewer,
    longer scenarios, or run them locally.

    The client decides where the work runs: a ``LocalCluster``, a scheduler address
    (``Client("tcp://host:8786")``) or a dask-jobqueue cluster (``Client(SLURMCluster(...))``);
    the workers need this package installed (the same version).

    Args:
        scenarios: :class:`~posture.Scenario` objects (any iterable).
        client: a ``dask.distributed.Client``, or None to run locally.
        progress: show progress: a tqdm bar when tqdm is installed, else a counter on stderr.

    Returns:
        list of :class:`~posture.SimulationResult`, one per scenario, in input order.

    Raises:
        TypeError: an item is not a Scenario (the message names its position).
        SweepError: a run failed; names the scenario's position and parameters, with the
            original exception as ``__cause__``. The other runs are stopped (locally) or
            their futures cancelled (Dask).
        KeyboardInterrupt: Ctrl-C; the local runs stop after their current step, the Dask
            futures are cancelled.
    """
    scs = list(scenarios)
    for i, s in enumerate(scs):
        if not isinstance(s, Scenario):
            raise TypeError(f"sweep: scenarios[{i}] is a {type(s).__name__}, expected a posture.Scenario")
    bar = _Progress(len(scs), progress)
    try:
        if client is None:
            return _local(scs, bar.update)
        return _dask(scs, client, bar.update)
    finally:
        bar.close()


def _local(scs: list[Scenario], update: Callable[[int], None]) -> list[SimulationResult]:
    try:
        out = _posture._simulate_indexed(scs, 0, update)
    except (ValueError, RuntimeError) as e:
        i = getattr(e, "scenario_index", None)
        if i is None:
            raise
        raise SweepError(i, scs[i], e) from e
    update(len(scs))
    return out


def _dask(scs: list[Scenario], client: Any, update: Callable[[int], None]) -> list[SimulationResult]:
    from dask.distributed import as_completed

    # Unique keys: the runs are deterministic, but two sweeps of the same scenarios must not
    # share (or cancel) each other's futures.
    token = uuid.uuid4().hex
    keys = [f"posture-sweep-{token}-{i}" for i in range(len(scs))]
    futures = client.map(_run_one, scs, key=keys, pure=False)
    index = {f.key: i for i, f in enumerate(futures)}
    pending = dict(zip(keys, futures))
    results: list[Any] = [None] * len(scs)
    # Results come back as they finish (the transfers overlap the runs), and each future is
    # dropped once its result is here, so that the cluster frees its memory.
    finished = as_completed(futures, with_results=True, raise_errors=False)
    del futures
    try:
        for f, r in finished:
            i = index[f.key]
            if f.status == "error":
                cause = r[1]
                raise SweepError(i, scs[i], cause) from cause
            results[i] = r
            del pending[f.key]
            update(len(scs) - len(pending))
        return results
    except BaseException:
        client.cancel(list(pending.values()))
        raise
