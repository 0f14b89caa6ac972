#!/usr/bin/env bash
# The fit's speed goals (issue: a 3-parameter NQR fit of one trial with 10 seeds in at most
# 2 minutes on 2 cores, an LQR fit in at most 15 s), measured as wall-clock times beside a
# baseline measured in the same run: one evaluation (10 seeds of one 60 s run) of each
# controller, so the ratio (fit time / evaluation time) is the number of evaluations' worth
# of work the fit cost, whatever the machine.
#
#   scripts/bench_fit.sh [TRIAL]      (default: the bundled data/bds/BDS00001.txt)
#
# Run it on an idle machine: other builds or runs on the same cores change every time.
set -euo pipefail
cd "$(dirname "$0")/.."
trial=${1:-data/bds/BDS00001.txt}
cargo build --release -q -p posture-cli
bin=target/release/posture-cli
now() { date +%s.%N; }
# The LQR: the default scenario (muscle activation, its motor noise); the NQR has no muscle
# (choosing it turns the activation off) and starts from the earlier default's noise.
for ctl in lqr nqr; do
  if [ "$ctl" = lqr ]; then flags=(--controller lqr); else
    flags=(--controller nqr --noise-input torque --noise 0.0025 --noise-tau 30); fi
  t0=$(now)
  "$bin" simulate "${flags[@]}" --seeds 10 >/dev/null
  t1=$(now)
  "$bin" fit "$trial" "${flags[@]}" --params q,noise,noise_tau --seeds 10 --json > "/tmp/bench_fit_$ctl.json"
  t2=$(now)
  python3 - "$ctl" "$t0" "$t1" "$t2" "/tmp/bench_fit_$ctl.json" <<'PY'
import json, sys
ctl, t0, t1, t2, path = sys.argv[1], *map(float, sys.argv[2:5]), sys.argv[5]
r = json.load(open(path))
ev, fit = t1 - t0, t2 - t1
print(f"{ctl}: one evaluation (10 seeds x 60 s) {ev:.2f} s; fit {fit:.1f} s = {fit / ev:.1f} evaluations' time "
      f"({r['evaluations']} evaluations, {r['termination']}, objective {r['objective']:.4f})")
PY
done
