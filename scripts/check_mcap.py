#!/usr/bin/env python3
"""Check MCAP files of `posture-cli simulate --out` with the official Python reader.

    python scripts/check_mcap.py --bin target/release/posture-cli   # simulate, then check
    python scripts/check_mcap.py run.mcap [more.mcap ...]            # check given files

Needs `pip install mcap jsonschema foxglove-schemas-protobuf protobuf`. For every file: the official reader (`mcap.reader`)
opens it, reads its summary (statistics, chunk and metadata indexes) and every message; each
channel has a JSON Schema (schema encoding `jsonschema`, message encoding `json`), every
schema is a valid JSON Schema and every message is JSON valid against its channel's schema;
log and publish times are the simulated time k dt in ns; the metadata records `posture.run`
(scenario, tool version, git revision) and `posture.summary` (summary, truncated) are there
and agree with the messages.

With --bin (and no files) it first runs the binary on a few scenarios in a temporary
directory: LQR, NQR, the nonlinear plant with torque noise, and a long run interrupted with
SIGINT (which must leave a valid file marked truncated, and no temporary file).
Exits 0 when every check passed, 1 otherwise; prints one line per file and a closing
'N passed, N failed' line.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path

import jsonschema
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from google.protobuf.json_format import ParseDict
from mcap.reader import make_reader

EXPECTED_TOPICS = {
    "/state": "posture.State",
    "/estimate": "posture.Estimate",
    "/measurement": "posture.Measurement",
    "/torque": "posture.Torque",
    "/cop": "posture.Cop",
    "/noise": "posture.Noise",
    "/solver": "posture.SolverStatus",
    "/body": "foxglove.SceneUpdate",
}
# Only in files of runs with perturbations (the scenario's `perturbation` list is not empty).
PERTURBATION_TOPIC = ("/perturbation", "posture.Perturbation")


class CheckError(Exception):
    pass


def _to_protobuf_json(o, key=None):
    """Foxglove's JSON encoding writes times and durations as {sec, nsec}; the protobuf JSON
    mapping wants RFC 3339 strings and "1.5s". Convert, so that the official descriptor can
    check every other field name and type."""
    if isinstance(o, dict):
        if set(o) == {"sec", "nsec"}:
            if key == "lifetime":
                return f"{o['sec'] + o['nsec'] * 1e-9:.9f}s"
            t = time.gmtime(o["sec"])
            return time.strftime("%Y-%m-%dT%H:%M:%S", t) + f".{o['nsec']:09d}Z"
        return {k: _to_protobuf_json(v, k) for k, v in o.items()}
    if isinstance(o, list):
        return [_to_protobuf_json(v, key) for v in o]
    return o


def check_scene_update(doc: dict, where: str) -> None:
    """The /body message must be a valid foxglove.SceneUpdate by Foxglove's own published
    schema (package foxglove-schemas-protobuf), not only by the JSON Schema we ship."""
    try:
        ParseDict(_to_protobuf_json(doc), SceneUpdate())
    except Exception as e:  # noqa: BLE001 - any parse failure is a check failure
        raise CheckError(f"{where}: not a valid foxglove.SceneUpdate ({e})") from e


def check_file(path: Path, expect_truncated: bool | None = None) -> str:
    """Check one file; return a one-line description, raise CheckError on a failure."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            raise CheckError("no summary section with statistics")
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        if "posture.run" not in metadata or "posture.summary" not in metadata:
            raise CheckError(f"metadata records {sorted(metadata)} (want posture.run, posture.summary)")
        scenario = json.loads(metadata["posture.run"].get("scenario") or "{}")
        expected = dict(EXPECTED_TOPICS)
        if scenario.get("perturbation"):
            expected[PERTURBATION_TOPIC[0]] = PERTURBATION_TOPIC[1]
        topics = {c.topic: c for c in summary.channels.values()}
        if set(topics) != set(expected):
            raise CheckError(f"channels {sorted(topics)} != {sorted(expected)}")
        validators = {}
        for cid, channel in summary.channels.items():
            schema = summary.schemas.get(channel.schema_id)
            if schema is None:
                raise CheckError(f"channel {channel.topic} has no schema")
            if schema.encoding != "jsonschema" or channel.message_encoding != "json":
                raise CheckError(
                    f"{channel.topic}: schema encoding {schema.encoding!r}, message encoding "
                    f"{channel.message_encoding!r} (want 'jsonschema', 'json')"
                )
            if schema.name != expected[channel.topic]:
                raise CheckError(f"{channel.topic}: schema {schema.name!r}")
            doc = json.loads(schema.data)
            cls = jsonschema.validators.validator_for(doc)
            cls.check_schema(doc)
            validators[cid] = cls(doc)
        for ci in summary.chunk_indexes:
            if ci.compression not in ("zstd", "lz4"):
                raise CheckError(f"chunk at {ci.chunk_start_offset} is not compressed ({ci.compression!r})")

        run = metadata["posture.run"]
        for key in ("scenario", "tool_version", "git_revision"):
            if not run.get(key):
                raise CheckError(f"posture.run has no {key}")
        scenario = json.loads(run["scenario"])
        dt_ns = round(scenario["timing"]["dt_s"] * 1e9)
        run_summary = json.loads(metadata["posture.summary"]["summary"])
        truncated = metadata["posture.summary"].get("truncated")
        if truncated not in ("true", "false") or (truncated == "true") != run_summary["truncated"]:
            raise CheckError(f"posture.summary truncated = {truncated!r}")
        if expect_truncated is not None and (truncated == "true") != expect_truncated:
            raise CheckError(f"truncated = {truncated}, expected {str(expect_truncated).lower()}")

        counts: Counter[str] = Counter()
        last_time: dict[str, int] = defaultdict(lambda: -1)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            try:
                doc = json.loads(message.data)
            except ValueError as e:
                raise CheckError(f"{channel.topic} message {message.sequence}: not JSON ({e})") from e
            errors = sorted(validators[channel.id].iter_errors(doc), key=lambda e: e.path)
            if errors:
                raise CheckError(
                    f"{channel.topic} message {message.sequence}: {errors[0].message} at "
                    f"{'/'.join(map(str, errors[0].absolute_path))}"
                )
            k = message.sequence
            if schema.name == "foxglove.SceneUpdate":
                check_scene_update(doc, f"{channel.topic} message {k}")
            if message.log_time != message.publish_time or abs(message.log_time - k * dt_ns) > 1:
                raise CheckError(
                    f"{channel.topic} message {k}: log time {message.log_time} ns, publish time "
                    f"{message.publish_time} ns, want k dt = {k * dt_ns} ns"
                )
            if "k" in doc and doc["k"] != k:
                raise CheckError(f"{channel.topic} message {k}: field k = {doc['k']}")
            if message.log_time <= last_time[channel.topic]:
                raise CheckError(f"{channel.topic}: log times not increasing at message {k}")
            last_time[channel.topic] = message.log_time
            counts[channel.topic] += 1
        steps = run_summary["steps"]
        for topic in expected:
            if counts[topic] != steps:
                raise CheckError(f"{topic}: {counts[topic]} messages, summary says {steps} steps")
        if summary.statistics.message_count != sum(counts.values()):
            raise CheckError("statistics message count disagrees with the messages read")
    return (
        f"{steps} steps, {sum(counts.values())} messages valid against their JSON Schemas, "
        f"{len(summary.chunk_indexes)} chunks, truncated={truncated}, library {header.library!r}"
    )


def simulate(binary: str, workdir: Path) -> list[tuple[Path, bool]]:
    """Write a few files with the binary; return (path, expected truncated)."""
    runs = {
        "lqr.mcap": ["--controller", "lqr", "--duration", "5", "--seed", "1"],
        "nqr.mcap": ["--duration", "2", "--horizon", "1", "--noise", "0.02"],
        "nonlinear.mcap": ["--controller", "lqr", "--plant", "nonlinear", "--noise-input", "torque",
                           "--sensor-noise", "0.001", "--duration", "3", "--initial-state", "0.02,0,0,0"],
        "perturbed.mcap": ["--controller", "lqr", "--plant", "nonlinear", "--duration", "3",
                           "--perturb", "ankle:pulse:30:1:0.2", "--perturb", "platform:sine:0.5:1.5:1:2"],
    }
    out = []
    for name, args in runs.items():
        path = workdir / name
        subprocess.run([binary, "simulate", *args, "--out", str(path)], check=True, stdout=subprocess.DEVNULL)
        out.append((path, False))
    # Interrupted: a long run, SIGINT once it is writing.
    path = workdir / "interrupted.mcap"
    proc = subprocess.Popen([binary, "simulate", "--controller", "lqr", "--duration", "86400", "--out", str(path)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    # The temporary name is `.interrupted.mcap.<hash>.<pid>.tmp` (posture_io::atomic).
    def writing() -> bool:
        return any(p.name.startswith(".interrupted.mcap.") and p.name.endswith(f".{proc.pid}.tmp")
                   for p in workdir.iterdir())
    deadline = time.monotonic() + 60
    while not writing() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.05)  # a few thousand steps: enough to check, quick to validate
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    if proc.returncode != 130:
        raise CheckError(f"interrupted run exited {proc.returncode}, want 130: {err.decode(errors='replace')}")
    left = [p.name for p in workdir.iterdir() if p.name.startswith(".") and p.name.endswith(".tmp")]
    if left:
        raise CheckError(f"temporary files left behind: {left}")
    out.append((path, True))
    return out


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="*", type=Path, help="MCAP files to check")
    ap.add_argument("--bin", help="posture-cli binary: simulate a few scenarios and check their files")
    args = ap.parse_args(argv)
    if not args.files and not args.bin:
        ap.error("give MCAP files or --bin")
    passed = failed = 0
    with tempfile.TemporaryDirectory(prefix="check_mcap_") as tmp:
        todo: list[tuple[Path, bool | None]] = [(p, None) for p in args.files]
        if args.bin and not args.files:
            try:
                todo = simulate(os.path.abspath(args.bin), Path(tmp))
            except (CheckError, subprocess.SubprocessError, OSError) as e:
                print(f"FAIL simulate: {e}")
                print("0 passed, 1 failed")
                return 1
        for path, truncated in todo:
            try:
                print(f"ok   {path.name}: {check_file(path, truncated)}")
                passed += 1
            except Exception as e:  # noqa: BLE001 - report any failure of the reader as a failed check
                print(f"FAIL {path}: {type(e).__name__}: {e}")
                failed += 1
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
