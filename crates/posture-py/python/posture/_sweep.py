"""``posture.sweep`` and ``posture.fit_many``: many scenarios, or one fit per trial or
subject, locally on every core or on a Dask cluster.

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

__all__ = ["FitManyError", "SweepError", "fit_many", "sweep"]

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


class FitManyError(RuntimeError):
    """A fit of :func:`fit_many` failed: the message names its position and recordings; the
    original exception is ``__cause__``.

    Attributes:
        index: position of the failed fit (of its group of recordings) in the input.
        recordings: the recordings of that fit.
    """

    def __init__(self, index: int, recordings: list[Any], cause: BaseException) -> None:
        self.index = index
        self.recordings = recordings
        super().__init__(f"fit {index} failed: {type(cause).__name__}: {cause}\n  recordings {index}: {recordings!r}")

    def __reduce__(self) -> tuple[Any, ...]:
        return (_fit_many_error, (self.index, self.recordings, self.args[0]))


def _fit_many_error(index: int, recordings: list[Any], message: str) -> FitManyError:
    """Unpickle a :class:`FitManyError` (its message keeps the cause)."""
    e = FitManyError.__new__(FitManyError)
    e.index = index
    e.recordings = recordings
    RuntimeError.__init__(e, message)
    return e


def _fit_one(recordings: list[Any], options: dict[str, Any]) -> dict[str, Any]:
    """One fit (one Dask task, or one local step)."""
    return _posture.fit(recordings, **options)


# The columns of fit_many's table besides the fitted parameters: (column, path in the fit's
# dict). Means over the trials (recorded) and over the seeds (fitted).
_TABLE_COLUMNS = [
    ("objective", ("objective",)),
    ("evaluations", ("evaluations",)),
    ("recorded_rms_mm", ("recorded", "rms_mm", "mean")),
    ("fitted_rms_mm", ("fitted", "rms_mm", "mean")),
    ("recorded_mean_speed_mm_s", ("recorded", "mean_speed_mm_s", "mean")),
    ("fitted_mean_speed_mm_s", ("fitted", "mean_speed_mm_s", "mean")),
    ("recorded_critical_time_s", ("recorded", "critical_time_s", "mean")),
    ("fitted_critical_time_s", ("fitted", "critical_time_s", "mean")),
]


def _get(d: Any, path: tuple[str, ...]) -> Any:
    for k in path:
        if d is None:
            return None
        d = d[k]
    return d


def fit_many(
    recordings: Iterable[Any],
    *,
    client: Any = None,
    progress: bool = True,
    **fit_options: Any,
) -> Any:
    """One :func:`posture.fit` per trial or per subject, and the population as a table.

    Args:
        recordings: one item per fit: a recording (a BDS path, or ``(ap_m, rate_hz)``) for
            one fit per trial, or a list of recordings (a subject's trials) for one fit per
            subject.
        client: a ``dask.distributed.Client`` (one task per fit, each fit on one worker
            thread unless ``threads`` is given), or None to fit one after another here, each
            fit using every core.
        progress: show progress (tqdm when installed, else a counter on stderr).
        **fit_options: passed to :func:`posture.fit` (``scenario``, ``params``, ``seeds``,
            ``budget``, ``bounds``, ``height``, ``mass``, ...), the same for every fit.

    Returns:
        The table, one row per fit: ``recordings`` (the files joined by ``;``), one column
        per fitted parameter, ``objective``, ``evaluations``, ``termination``, and the
        recorded against fitted means of the AP RMS, mean speed and SDF critical time: a
        pandas ``DataFrame`` when pandas is installed, else a dict of numpy arrays (and a
        list for the text columns).

    Raises:
        FitManyError: a fit failed; names its position and recordings, with the original
            exception as ``__cause__``. The other Dask futures are cancelled.
        KeyboardInterrupt: Ctrl-C (the local fit stops after its evaluation in progress; the
            Dask futures are cancelled).
    """
    groups = [list(r) if isinstance(r, list) else [r] for r in recordings]
    bar = _Progress(len(groups), progress)
    results: list[Any] = [None] * len(groups)
    try:
        if client is None:
            for i, g in enumerate(groups):
                try:
                    results[i] = _fit_one(g, fit_options)
                except (ValueError, RuntimeError) as e:
                    raise FitManyError(i, g, e) from e
                bar.update(i + 1)
        else:
            from dask.distributed import as_completed

            options = dict(fit_options)
            options.setdefault("threads", 1)
            token = uuid.uuid4().hex
            keys = [f"posture-fit-{token}-{i}" for i in range(len(groups))]
            futures = client.map(_fit_one, groups, [options] * len(groups), key=keys, pure=False)
            index = {f.key: i for i, f in enumerate(futures)}
            pending = dict(zip(keys, futures))
            try:
                for f, r in as_completed(futures, with_results=True, raise_errors=False):
                    i = index[f.key]
                    if f.status == "error":
                        raise FitManyError(i, groups[i], r[1]) from r[1]
                    results[i] = r
                    del pending[f.key]
                    bar.update(len(groups) - len(pending))
            except BaseException:
                client.cancel(list(pending.values()))
                raise
    finally:
        bar.close()
    return _table(groups, results)


def _table(groups: list[list[Any]], results: list[dict[str, Any]]) -> Any:
    import numpy as np

    names: list[str] = []
    for r in results:
        for p in r["params"]:
            if p["name"] not in names:
                names.append(p["name"])
    cols: dict[str, Any] = {"recordings": [";".join(str(x) if not isinstance(x, tuple) else "<array>" for x in g) for g in groups]}
    for n in names:
        cols[n] = np.array([next((p["value"] for p in r["params"] if p["name"] == n), np.nan) for r in results])
    for col, path in _TABLE_COLUMNS:
        vals = [_get(r, path) for r in results]
        cols[col] = np.array([np.nan if v is None else v for v in vals], dtype=float)
    cols["termination"] = [r["termination"] for r in results]
    try:
        import pandas as pd
    except ImportError:
        return cols
    return pd.DataFrame(cols)
