#!/bin/bash
# Alternating A/B runs of `cavisph bench` on a shared machine, where the speed of the same
# binary changes with the host's load in spells of seconds: runs of two binaries made one
# after the other, N rounds, and their best, upper-quartile and median rates, and the
# minimum of each stage of the bench's profile.
#
# usage: scripts/bench-ab.sh OLD_BINARY NEW_BINARY [ROUNDS [CASE [THREADS [STEPS]]]]
#   e.g. scripts/bench-ab.sh /tmp/cavisph-before target/release/cavisph 12 dam-break 1 100
set -euo pipefail
old=$1 new=$2 rounds=${3:-10} case=${4:-dam-break} threads=${5:-1} steps=${6:-100}
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for _ in $(seq "$rounds"); do
  for tag in old new; do
    bin=$old
    [ "$tag" = new ] && bin=$new
    echo "$tag $("$bin" bench --case "$case" --threads "$threads" --steps "$steps" | tail -1)" >>"$out"
  done
done
python3 - "$out" <<'PY'
import json, statistics, sys
runs = {}
for line in open(sys.argv[1]):
    tag, js = line.split(" ", 1)
    runs.setdefault(tag, []).append(json.loads(js))
for tag in ("old", "new"):
    rs = runs[tag]
    rate = sorted(r["particle_updates_per_s"] / 1e6 for r in rs)
    q75 = rate[int(0.75 * (len(rate) - 1))]
    print(f"{tag}: {len(rs)} runs, M particle updates/s best {rate[-1]:.3f} q75 {q75:.3f} "
          f"median {statistics.median(rate):.3f}")
    stages = rs[0]["profile_seconds"]
    mins = {k: min(r["profile_seconds"][k] for r in rs) for k in stages}
    print("  stage minima (s): whole %.4f; " % min(r["seconds"] for r in rs)
          + ", ".join(f"{k} {v:.4f}" for k, v in mins.items() if v > 0))
PY
