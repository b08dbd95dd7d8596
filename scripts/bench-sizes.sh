#!/bin/bash
# Whether the shared host's slow spells depend on the working set: alternated one-thread
# dam-break benches at three resolutions (coarse, about 7k particles and 2 MB of buffers;
# medium, 28k and 8 MB; fine, 113k and 31 MB), one of each per round, a round taking about
# a second. If the slow spells came from memory bandwidth or from the shared last-level
# cache, the fine run (which cannot stay in cache) would slow down more than the coarse one
# (which nearly fits in one core's L2). Reports, per resolution, the rates (M particle
# updates/s: min, quartiles, max) and the rounds slower than 0.7 of that resolution's best,
# and how many rounds were slow at all three at once.
#
# usage: [KEEP=file] scripts/bench-sizes.sh ROUNDS [BINARY]
#   e.g. scripts/bench-sizes.sh 30 target/release/cavisph
set -euo pipefail
rounds=$1
bin=${2:-target/release/cavisph}
out=${KEEP:-$(mktemp)}
[ -n "${KEEP:-}" ] || trap 'rm -f "$out"' EXIT
: >"$out"
for r in $(seq "$rounds"); do
  # steps chosen so that each run takes a third of a second or so
  for spec in "coarse 400" "medium 100" "fine 25"; do
    read -r res steps <<<"$spec"
    echo "$r $res $("$bin" bench --case dam-break --resolution "$res" --threads 1 --steps "$steps" | tail -1)" >>"$out"
  done
done
python3 - "$out" <<'EOF'
import json, statistics, sys

rates = {}
for line in open(sys.argv[1]):
    r, res, js = line.split(" ", 2)
    rates.setdefault(res, {})[int(r)] = json.loads(js)["particle_updates_per_s"] / 1e6

def q(v, f):
    v = sorted(v)
    return v[round(f * (len(v) - 1))]

slow = {}
for res, by_round in rates.items():
    v = list(by_round.values())
    best = max(v)
    slow[res] = {r for r, x in by_round.items() if x < 0.7 * best}
    print(f"{res}: M particle updates/s min {min(v):.2f}, q25 {q(v, .25):.2f}, "
          f"median {statistics.median(v):.2f}, q75 {q(v, .75):.2f}, max {best:.2f}; "
          f"rounds below 0.7 of its best: {len(slow[res])} of {len(v)}")
sets = list(slow.values())
both = set.intersection(*sets)
either = set.union(*sets)
print(f"slow at all three resolutions in the same round: {len(both)}; at any: {len(either)}")
EOF
