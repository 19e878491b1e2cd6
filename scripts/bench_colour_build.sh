#!/usr/bin/env bash
# The coloured build against the geometry-only one (issue 11's target: at most 1.5 ×): whole
# `svdag build` processes of the bundled textured Spot (or MESH) at DEPTH (11 = 2048³), a coloured
# and a plain build back to back in each of ROUNDS rounds (so that both see the machine in the
# same state: on a shared VM its speed drifts by ±15–30 % from minute to minute), then the median
# of each and of the per-round ratios, with their quartiles.
#   bash scripts/bench_colour_build.sh [ROUNDS] [MESH] [DEPTH]
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/common.sh
rounds=${1:-15}
mesh=${2:-assets/models/spot.obj}
depth=${3:-11}
cargo build -q --release -p svdag-viewer
svdag="$(target_dir)/release/svdag"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "$(date -u '+%F %H:%M UTC'), $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; $mesh at depth $depth, $rounds rounds"
for _ in $(seq "$rounds"); do
  coloured=$(build_seconds "$svdag" "$mesh" "$depth" "$out/out.svdag")
  plain=$(build_seconds "$svdag" "$mesh" "$depth" "$out/out.svdag" --colours none)
  echo "$coloured $plain"
done | awk "$AWK_QUANTILES"'
  { c[NR] = $1; g[NR] = $2; r[NR] = $1 / $2 }
  END {
    n = NR; sort(c, n); sort(g, n); sort(r, n)
    printf "coloured   median %.3f s (%.3f–%.3f)\n", q(c, n, 0.5), c[1], c[n]
    printf "geometry   median %.3f s (%.3f–%.3f)\n", q(g, n, 0.5), g[1], g[n]
    printf "ratio of the medians %.3f; per-round ratio median %.3f (quartiles %.3f–%.3f)\n", q(c, n, 0.5) / q(g, n, 0.5), q(r, n, 0.5), q(r, n, 0.25), q(r, n, 0.75)
  }'
