#!/usr/bin/env bash
# A/B timing of two sunshaft binaries on this noisy machine: the production view of
# bench/frame-131k.toml at 320×180 on one thread, interleaved runs, minimum wall time of each.
# usage: bench/ab.sh BIN_A BIN_B [RUNS=3] [extra --set overrides, e.g. --set water.model=thesis]
set -euo pipefail
cd "$(dirname "$0")/.."
a=$1 b=$2 n=${3:-3}
shift $(($# < 3 ? $# : 3))
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for _ in $(seq "$n"); do
  for bin in "$a" "$b"; do
    /usr/bin/time -f "$bin %e" "$bin" render bench/frame-131k.toml --set camera.width=320 \
      --set camera.height=180 --threads 1 "$@" -o "$out/ab.exr" --no-png -q 2>&1 | tail -1
  done
done | awk '{ if (!($1 in m) || $2 < m[$1]) m[$1] = $2 } END { for (k in m) print k, m[k] " s" }'
