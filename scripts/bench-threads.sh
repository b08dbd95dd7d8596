#!/bin/bash
# Parallel efficiency of the dam-break bench on a shared machine: for each binary in turn, a
# one-thread and a two-thread run, N rounds; efficiency = t1 / (2 t2) from the minima (and
# from the medians) of each set.
#
# usage: scripts/bench-threads.sh ROUNDS BINARY [BINARY ...]
#   e.g. scripts/bench-threads.sh 8 target/release/cavisph /tmp/cavisph-before
set -euo pipefail
rounds=$1
shift
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for _ in $(seq "$rounds"); do
  for bin in "$@"; do
    for t in 1 2; do
      echo "$bin $t $("$bin" bench --case dam-break --threads "$t" --steps 100 | tail -1)" >>"$out"
    done
  done
done
python3 - "$out" <<'PY'
import json, statistics, sys
runs = {}
for line in open(sys.argv[1]):
    b, t, js = line.split(" ", 2)
    r = json.loads(js)
    runs.setdefault(b, {}).setdefault(t, []).append(r["seconds"])
for b, v in runs.items():
    s1, s2 = min(v["1"]), min(v["2"])
    m1, m2 = statistics.median(v["1"]), statistics.median(v["2"])
    print(f"{b}: minima 1 thread {s1:.4f} s, 2 threads {s2:.4f} s, efficiency {100 * s1 / (2 * s2):.1f} %; "
          f"medians {m1:.4f} / {m2:.4f} s, {100 * m1 / (2 * m2):.1f} %")
PY
