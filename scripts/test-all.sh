#!/usr/bin/env bash
# Runs every test of the project: the Rust workspace (unit, integration, doc tests) and the
# Python package's pytest suite against the release wheel, installed into a fresh virtual
# environment whose PATH has no Rust toolchain.
#
#   scripts/test-all.sh
#
# Needs: cargo, python3 (>= 3.10) with venv and pip. Everything else (maturin, ziglang,
# auditwheel, numpy, pytest, dask, mcap) is installed into .venv-* by this script from the
# package registries.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Rust: cargo test --workspace =="
cargo test --workspace --release

# The CLI for the Python tests that compare with it (POSTURE_CLI: cargo is not on their PATH)
# and for the MCAP check below.
cargo build --release -q -p posture-cli
cli="$PWD/target/release/posture-cli"

if [ -f crates/posture-py/pyproject.toml ]; then
  echo "== Python: build the abi3 manylinux2014 wheel once (maturin --zig), check it with auditwheel =="
  bvenv=.venv-build
  [ -x "$bvenv/bin/python" ] || python3 -m venv "$bvenv"
  "$bvenv/bin/python" -m pip install --quiet --upgrade pip
  "$bvenv/bin/python" -m pip install --quiet -r crates/posture-py/requirements-build.txt
  wheels=target/wheels
  rm -f "$wheels"/posture_sim-*.whl
  # maturin runs zig as `python -m ziglang` with the python first on PATH: the build venv's.
  PATH="$PWD/$bvenv/bin:$PATH" "$bvenv/bin/maturin" build --release --zig \
    --compatibility manylinux2014 -m crates/posture-py/Cargo.toml --out "$wheels"
  shopt -s nullglob
  found=("$wheels"/posture_sim-*-cp310-abi3-*manylinux_2_17_x86_64*.whl)
  shopt -u nullglob
  if [ "${#found[@]}" -ne 1 ]; then
    echo "expected one abi3 manylinux_2_17 wheel in $wheels, found: $(ls "$wheels")" >&2
    exit 1
  fi
  wheel="$PWD/${found[0]}"
  audit=$("$bvenv/bin/auditwheel" show "$wheel")
  echo "$audit"
  if ! tr -s ' \n' ' ' <<<"$audit" | grep -q 'consistent with the following platform tag: "manylinux_2_17_x86_64"'; then
    echo "auditwheel: $wheel is not manylinux_2_17 (manylinux2014)" >&2
    exit 1
  fi
  echo "wheel: $(basename "$wheel"), $(du -k "$wheel" | cut -f1) KiB"

  echo "== Python: install the wheel into a fresh venv without Rust on PATH, run pytest =="
  venv=.venv-test
  rm -rf "$venv"
  python3 -m venv "$venv"
  # PATH without any directory that holds cargo or rustc: the wheel must not need them.
  norust=""
  IFS=: read -r -a dirs <<<"$PATH"
  for d in "${dirs[@]}"; do
    if [ -n "$d" ] && [ ! -e "$d/cargo" ] && [ ! -e "$d/rustc" ]; then
      norust="${norust:+$norust:}$d"
    fi
  done
  vbin="$PWD/$venv/bin"   # absolute: the pytest call below runs from crates/posture-py
  run_norust() { env PATH="$vbin:$norust" POSTURE_CLI="$cli" POSTURE_REQUIRE_DASK=1 "$@"; }
  if run_norust sh -c 'command -v cargo || command -v rustc' >/dev/null; then
    echo "cargo or rustc still on the test PATH" >&2
    exit 1
  fi
  run_norust python -m pip install --quiet --upgrade pip
  run_norust python -m pip install --quiet -r crates/posture-py/requirements-test.txt
  # The wheel file itself, with the [dask] extra; --only-binary: never a source build.
  run_norust python -m pip install --quiet --only-binary posture-sim "$wheel[dask]"
  run_norust python -c 'import sys; assert sys.prefix != sys.base_prefix, sys.prefix'   # the venv's python
  (cd crates/posture-py && run_norust python -m pytest -q tests)
fi

echo "== MCAP: files from simulate read by the official Python reader, validated against their schemas =="
mvenv=.venv-mcap
[ -x "$mvenv/bin/python" ] || python3 -m venv "$mvenv"
"$mvenv/bin/python" -m pip install --quiet mcap jsonschema foxglove-schemas-protobuf protobuf
"$mvenv/bin/python" scripts/check_mcap.py --bin "$cli"
