#!/bin/bash
# Single-thread rate and parallel efficiency of the dam-break bench on a shared machine: for
# each binary in turn, a one-thread and a two-thread run, N rounds. Reports, per binary:
#  - the one-thread rates (M particle updates/s: min, quartiles, max) and how many runs reach
#    issue 2's 4 M;
#  - the efficiency t1 / (2 t2) from the minima and from the medians of each set, and per
#    round (the two runs of a round are seconds apart, so they see much the same host load),
#    with how many rounds reach issue 2's 85 %;
#  - whether the set's medians (one-thread rate, per-round efficiency) meet both bars;
#  - the minimum of each stage of the bench's profile, for one and for two threads;
#  - with PAIR=1, the host's own ceiling: each round also runs two one-thread benches of the
#    first binary at once, as two processes that share nothing, and reports per round
#    t1 / mean(pair) (the two cores' throughput against one core alone: what a job with no
#    synchronisation and perfect balance would reach) and t1 / max(pair) (both jobs done),
#    t1 being that binary's one-thread run of the round.
# The raw JSON lines are kept in the file named by KEEP (if set).
#
# usage: [KEEP=file] [PAIR=1] scripts/bench-threads.sh ROUNDS BINARY [BINARY ...]
#   e.g. scripts/bench-threads.sh 30 target/release/cavisph /tmp/cavisph-before
set -euo pipefail
rounds=$1
shift
out=${KEEP:-$(mktemp)}
[ -n "${KEEP:-}" ] || trap 'rm -f "$out"' EXIT
: >"$out"
for r in $(seq "$rounds"); do
  for bin in "$@"; do
    for t in 1 2; do
      echo "$bin $r $t $("$bin" bench --case dam-break --threads "$t" --steps 100 | tail -1)" >>"$out"
    done
  done
  if [ "${PAIR:-0}" = 1 ]; then
    pa=$(mktemp) pb=$(mktemp)
    "$1" bench --case dam-break --threads 1 --steps 100 | tail -1 >"$pa" &
    "$1" bench --case dam-break --threads 1 --steps 100 | tail -1 >"$pb" &
    wait
    echo "$1 $r pa $(cat "$pa")" >>"$out"
    echo "$1 $r pb $(cat "$pb")" >>"$out"
    rm -f "$pa" "$pb"
  fi
done
python3 - "$out" <<'PY'
import json, statistics, sys
runs, pairs = {}, {}
for line in open(sys.argv[1]):
    b, r, t, js = line.split(" ", 3)
    if t in ("pa", "pb"):
        pairs.setdefault(b, {}).setdefault(int(r), []).append(json.loads(js)["seconds"])
        continue
    runs.setdefault(b, []).append((int(r), int(t), json.loads(js)))
def q(v, f):
    # quartile f (0.25 or 0.75), interpolated as statistics.quantiles does (inclusive)
    if len(v) < 2:
        return v[0]
    return statistics.quantiles(v, n=4, method="inclusive")[round(4 * f) - 1]
for b, rs in runs.items():
    one = [d for _, t, d in rs if t == 1]
    two = [d for _, t, d in rs if t == 2]
    print(f"{b} on {one[0].get('cpu', 'an unnamed processor')}:")
    rate = [d["particle_updates_per_s"] / 1e6 for d in one]
    print(f"  1 thread, M particle updates/s: min {min(rate):.2f}, q25 {q(rate, .25):.2f}, "
          f"median {statistics.median(rate):.2f}, q75 {q(rate, .75):.2f}, max {max(rate):.2f}; "
          f">= 4 in {sum(x >= 4 for x in rate)} of {len(rate)} runs")
    s1 = [d["seconds"] for d in one]
    s2 = [d["seconds"] for d in two]
    per_round = []
    for r in sorted({r for r, _, _ in rs}):
        a = [d["seconds"] for rr, t, d in rs if rr == r and t == 1]
        c = [d["seconds"] for rr, t, d in rs if rr == r and t == 2]
        if a and c:
            per_round.append(100 * a[0] / (2 * c[0]))
    print(f"  2-thread efficiency: at the minima {100 * min(s1) / (2 * min(s2)):.1f} %, at the medians "
          f"{100 * statistics.median(s1) / (2 * statistics.median(s2)):.1f} %; per round median "
          f"{statistics.median(per_round):.1f} % (q25 {q(per_round, .25):.1f}, q75 {q(per_round, .75):.1f}), "
          f">= 85 % in {sum(x >= 85 for x in per_round)} of {len(per_round)} rounds")
    # issue 2's acceptance, as the project reads it since session 18: both bars met by one
    # set's medians (one-thread rate over the runs, efficiency over the rounds)
    m1, m2 = statistics.median(rate), statistics.median(per_round)
    verdict = lambda ok: "met" if ok else "missed"
    print(f"  issue 2's bars as this set's medians: one thread {m1:.2f} M/s (>= 4: "
          f"{verdict(m1 >= 4)}), two threads {m2:.1f} % per round (>= 85 %: {verdict(m2 >= 85)})")
    for label, ds in (("1 thread", one), ("2 threads", two)):
        stages = {k: min(d["profile_seconds"][k] for d in ds) for k in ds[0]["profile_seconds"]}
        print(f"  stage minima, {label} (s): " + ", ".join(
            f"{k} {v:.4f}" for k, v in stages.items() if v > 0))
    if b in pairs:
        alone = {r: d["seconds"] for r, t, d in rs if t == 1}
        mean = [100 * alone[r] / statistics.mean(p) for r, p in pairs[b].items() if len(p) == 2]
        worst = [100 * alone[r] / max(p) for r, p in pairs[b].items() if len(p) == 2]
        for label, v in (("t1 / mean(pair)", mean), ("t1 / max(pair)", worst)):
            print(f"  host ceiling, two one-thread processes at once, {label}: per round median "
                  f"{statistics.median(v):.1f} % (q25 {q(v, .25):.1f}, q75 {q(v, .75):.1f}), "
                  f">= 85 % in {sum(x >= 85 for x in v)} of {len(v)} rounds")
PY
