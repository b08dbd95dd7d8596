#!/bin/bash
# Parallel efficiency of the dam-break bench from interleaved steps (`cavisph bench
# --interleave`: one run's steps alternate between one thread and two, so both kinds see
# the same host load), N runs in a row. Reports over the runs: the one- and two-thread
# rates, and the efficiency t1 / (2 t2) from each run's median steps, its totals and its
# pairs of steps (the runs' medians and ranges), how many runs reach issue 2's bars (4 M
# particle updates/s on one thread, 85 % efficiency from the median steps), and the
# stages' efficiency from their summed times.
#
# usage: [KEEP=file] scripts/bench-interleave.sh RUNS [BINARY [STEPS [CASE]]]
#   e.g. scripts/bench-interleave.sh 20 target/release/cavisph 300 dam-break
set -euo pipefail
runs=$1 bin=${2:-target/release/cavisph} steps=${3:-300} case=${4:-dam-break}
out=${KEEP:-$(mktemp)}
[ -n "${KEEP:-}" ] || trap 'rm -f "$out"' EXIT
: >"$out"
for _ in $(seq "$runs"); do
  "$bin" bench --case "$case" --threads 2 --steps "$steps" --interleave | tail -1 >>"$out"
done
python3 - "$out" <<'PY'
import json, statistics, sys
ds = [json.loads(l) for l in open(sys.argv[1])]
med = statistics.median
def line(label, v, unit=""):
    print(f"  {label}: median {med(v):.3f}{unit}, min {min(v):.3f}, max {max(v):.3f}")
print(f"{len(ds)} interleaved runs of {ds[0]['steps_each']} + {ds[0]['steps_each']} steps, "
      f"{ds[0]['case']}, {ds[0]['particles']} particles, on {ds[0]['cpu']}:")
one = [d["particle_updates_per_s"][0] / 1e6 for d in ds]
two = [d["particle_updates_per_s"][1] / 1e6 for d in ds]
line("1 thread, M particle updates/s", one)
line("2 threads, M particle updates/s", two)
e_med = [d["efficiency"]["median_steps"] for d in ds]
e_tot = [d["efficiency"]["totals"] for d in ds]
e_pair = [d["efficiency"]["pairs"]["median"] for d in ds]
line("efficiency from the median steps", e_med)
line("efficiency from the totals", e_tot)
line("efficiency, median of the pairs", e_pair)
m1 = [d["median_step_seconds"][0] for d in ds]
rate_med = [ds[0]["particles"] * d["force_evaluations_per_step"] / t / 1e6 for d, t in zip(ds, m1)]
print(f"  runs with the one-thread median step at 4 M or more: {sum(r >= 4 for r in rate_med)} of {len(ds)}; "
      f"with 85 % or more from the median steps: {sum(e >= 0.85 for e in e_med)} of {len(ds)}")
p1 = {k: sum(d["profile_seconds"][0][k] for d in ds) for k in ds[0]["profile_seconds"][0]}
p2 = {k: sum(d["profile_seconds"][1][k] for d in ds) for k in ds[0]["profile_seconds"][1]}
print("  stages, summed over the runs (s, one / two threads, efficiency): " + ", ".join(
    f"{k} {p1[k]:.3f} / {p2[k]:.3f} {100 * p1[k] / (2 * p2[k]):.0f} %" for k in p1 if p1[k] > 0))
PY
