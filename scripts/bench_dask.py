#!/usr/bin/env python3
"""Benchmark of posture.sweep on a Dask LocalCluster: 1 worker against 2 workers, and the
per-task overhead against a local simulate_many. Not a test (timings depend on the machine
and its load); README "Python: sweeps on Dask" quotes its output.

    pip install "posture-sim[dask]"           # or the wheel: "posture_sim-...whl[dask]"
    python scripts/bench_dask.py              # 200 scenarios of 20 s (NQR), workers 1 and 2
    python scripts/bench_dask.py --n 200 --duration 60 --workers 1 2 4

For each worker count W it times ``posture.sweep(scenarios, client=Client(LocalCluster(
n_workers=W, threads_per_worker=1, processes=True)))`` after a warm-up sweep (so the workers
have imported posture), and ``simulate_many(scenarios, threads=W)`` on this process, and
reports:

- speedup: time on 1 worker / time on W workers;
- overhead per task: (sweep on W workers - simulate_many on W threads) * W / n, the wall-clock
  cost that Dask adds per scenario on one worker (scheduling, pickling the scenario and the
  result, transfer), next to the run time per scenario;
- the same from Dask's task stream, less sensitive to other load: wall-clock time per task
  on one worker (sweep time * W / n) minus the mean time the workers spent computing a task.

The results of every sweep are checked to equal the serial runs bit for bit (the COP arrays).
The load average is printed before and after: on a shared machine, compare only runs made
under the same load.
"""

from __future__ import annotations

import argparse
import os
import time

import posture


def _scenarios(n: int, duration: float) -> list[posture.Scenario]:
    # NQR runs (the workload of a population fit: about 0.5 s per 60 s run), white state noise.
    return [
        posture.Scenario(duration=duration, seed=i, noise=0.0006 * (1 + i % 4), controller="nqr", noise_input="state")
        for i in range(n)
    ]


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=200, help="scenarios (default 200)")
    ap.add_argument("--duration", type=float, default=20.0, help="simulated time per run, s (default 20)")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="worker counts (default 1 2)")
    args = ap.parse_args()

    from dask.distributed import Client, LocalCluster, get_task_stream

    scs = _scenarios(args.n, args.duration)
    print(f"posture {posture.__version__}: {args.n} scenarios, {args.duration} s each (NQR), cpus {os.cpu_count()}")
    print(f"load average before: {os.getloadavg()}")

    t_serial, serial = _timed(lambda: posture.simulate_many(scs, threads=1))
    print(f"simulate_many threads=1: {t_serial:.2f} s ({1e3 * t_serial / args.n:.1f} ms per run)")
    reference = [r.cop.tobytes() for r in serial]
    del serial

    rows = []
    for w in args.workers:
        t_local, _ = _timed(lambda: posture.simulate_many(scs, threads=w))
        with LocalCluster(
            n_workers=w, threads_per_worker=1, processes=True, dashboard_address=None, memory_limit=0
        ) as cluster, Client(cluster) as client:
            posture.sweep(_scenarios(2 * w, 1.0), client=client, progress=False)  # warm-up
            with get_task_stream(client) as stream:
                t_dask, got = _timed(lambda: posture.sweep(scs, client=client, progress=False))
        assert [r.cop.tobytes() for r in got] == reference, "results differ from the serial runs"
        del got
        computes = [
            ss["stop"] - ss["start"]
            for task in stream.data
            if str(task["key"]).startswith("posture-sweep-")
            for ss in task["startstops"]
            if ss["action"] == "compute"
        ]
        compute_ms = 1e3 * sum(computes) / max(len(computes), 1)
        overhead_ms = 1e3 * (t_dask - t_local) * w / args.n
        stream_ms = 1e3 * t_dask * w / args.n - compute_ms
        rows.append((w, t_local, t_dask, overhead_ms))
        print(
            f"workers={w}: sweep {t_dask:.2f} s, simulate_many threads={w} {t_local:.2f} s, "
            f"overhead per task {overhead_ms:.1f} ms; task stream: {len(computes)} tasks, "
            f"compute {compute_ms:.1f} ms per task, overhead {stream_ms:.1f} ms per task"
        )

    base = next((r for r in rows if r[0] == 1), None)
    if base is not None:
        for w, _, t_dask, _ in rows:
            if w != 1:
                print(f"speedup {w} workers vs 1: {base[2] / t_dask:.2f}x")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
