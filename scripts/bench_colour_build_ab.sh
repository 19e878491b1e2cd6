#!/usr/bin/env bash
# Two `svdag` binaries' coloured builds against their geometry-only ones (issue 11's build ratio),
# side by side: each of ROUNDS rounds runs, for each binary (which goes first alternating from
# round to round), a coloured and a plain `svdag build` of MESH (the bundled textured Spot) at
# DEPTH (11 = 2048³); then each binary's medians and its per-round ratio's median and quartiles.
# What decides whether a change to the build helps: on a shared VM the speed drifts by ±15–30 %
# from minute to minute, and a change measured in one process apart need not carry to a whole
# build (BENCHMARKS.md, issue 11).
#   bash scripts/bench_colour_build_ab.sh ROUNDS SVDAG_A SVDAG_B [MESH] [DEPTH]
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/common.sh
if [ $# -lt 3 ]; then
  echo "usage: $0 ROUNDS SVDAG_A SVDAG_B [MESH] [DEPTH]" >&2
  exit 2
fi
rounds=$1
bins=("$2" "$3")
mesh=${4:-assets/models/spot.obj}
depth=${5:-11}
for b in "${bins[@]}"; do
  [ -x "$b" ] || { echo "$0: $b is not an executable" >&2; exit 2; }
done
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "$(date -u '+%F %H:%M UTC'), $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; $mesh at depth $depth, $rounds rounds"
for r in $(seq "$rounds"); do
  order=(0 1)
  [ $((r % 2)) = 0 ] && order=(1 0)
  for i in "${order[@]}"; do
    coloured=$(build_seconds "${bins[$i]}" "$mesh" "$depth" "$out/out.svdag")
    plain=$(build_seconds "${bins[$i]}" "$mesh" "$depth" "$out/out.svdag" --colours none)
    echo "$i $coloured $plain"
  done
done | awk -v a="${bins[0]}" -v b="${bins[1]}" "$AWK_QUANTILES"'
  { k = ++n[$1]; c[$1, k] = $2; g[$1, k] = $3; r[$1, k] = $2 / $3 }
  END {
    name[0] = a; name[1] = b
    for (x = 0; x < 2; x++) {
      m = n[x]
      for (i = 1; i <= m; i++) { cc[i] = c[x, i]; gg[i] = g[x, i]; rr[i] = r[x, i] }
      sort(cc, m); sort(gg, m); sort(rr, m)
      printf "%s: coloured median %.3f s, geometry %.3f s; per-round ratio median %.3f (quartiles %.3f–%.3f)\n", name[x], q(cc, m, 0.5), q(gg, m, 0.5), q(rr, m, 0.5), q(rr, m, 0.25), q(rr, m, 0.75)
    }
  }'
