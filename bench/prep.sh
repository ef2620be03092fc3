#!/usr/bin/env bash
# The preparation of the production surface (ocean, beams, BVH, views) for several sunshaft
# binaries on this noisy machine: `sunshaft bench --parts production --stride 32` (both
# models; the render part at 60×34 is only there to finish the job), the binaries
# interleaved, then per binary the median (and minimum) of each step over all runs.
# usage: bench/prep.sh ROUNDS BIN...
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=$1
shift
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for _ in $(seq "$rounds"); do
  for bin in "$@"; do
    # Rows "physical 131072 0.157 s (0.021, 0.040, 0.087, 0.035, 0.008 s) ...".
    "$bin" bench --parts production --stride 32 2>&1 | grep -E '^(physical|thesis) ' |
      sed 's/[(),]/ /g' | awk -v b="$bin" '{ print b, $3, $5, $6, $7, $8, $9 }' >> "$out"
  done
done
python3 - "$out" "$@" <<'PY'
import statistics as st, sys
rows = [line.split() for line in open(sys.argv[1])]
for b in sys.argv[2:]:
    r = [[float(x) for x in row[1:]] for row in rows if row[0] == b]
    col = lambda i: [x[i] for x in r]
    med = lambda i: f"{st.median(col(i)):.3f}"
    print(f"{b}: {len(r)} runs; preparation median {med(0)} s (min {min(col(0)):.3f}); "
          f"surface {med(1)}, beams {med(2)}, BVH {med(3)} (min {min(col(3)):.3f}), "
          f"views {med(4)} (beside the BVH), other {med(5)} s")
PY
