#!/usr/bin/env bash
# Traversal benchmark: the same view and image size (512×512), SVO vs DAG, for primary (shaded),
# shadow and ambient-occlusion rays, on the bunny (bundled) and the dragon (../shared, when
# present) at 2048³. Prints a markdown table; frame times are GPU timestamps where the adapter
# has them (`svdag render --timings`).
#
#   bash scripts/bench_gpu.sh [FRAMES] [DEPTH]
set -euo pipefail
cd "$(dirname "$0")/.."
frames=${1:-5}
depth=${2:-11}
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}
cargo build --release -q -p svdag-viewer
svdag=target/release/svdag
models=("tests/fixtures/models/bunny.obj")
[ -f ../shared/models/dragon.obj ] && models+=("../shared/models/dragon.obj")
camera="1.8,1.4,2.0,0.5,0.5,0.5,0,1,0,45"
out=$(mktemp -d)
echo "adapter: $($svdag render tests/fixtures/octree/bunny64_1.octree --size 8 -o "$out/probe.png" -q 2>&1 | sed -n 's/.* on \(.*\): [0-9]* of .*/\1/p')"
echo "$(date -u +%F), $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; depth $depth ($((1 << depth))³), 512×512, camera $camera, $frames frames each"
echo
echo "| model | rays | SVO ms/frame | DAG ms/frame | DAG/SVO time | SVO MRays/s | DAG MRays/s | SVO bytes | DAG bytes |"
echo "|---|---|---|---|---|---|---|---|---|"
for model in "${models[@]}"; do
  for mode in shaded shadows ao; do
    declare -A ms mr by
    for s in svo dag; do
      line=$($svdag render "$model" -d "$depth" --structure $s --size 512x512 --mode $mode --camera "$camera" \
        -o "$out/$s.png" --timings --frames "$frames" -q 2>/dev/null)
      ms[$s]=$(echo "$line" | sed -n 's/.*: \([0-9.]*\) ms\/frame.*/\1/p')
      mr[$s]=$(echo "$line" | sed -n 's/.* \([0-9.]*\) MRays\/s.*/\1/p')
      by[$s]=$(echo "$line" | sed -n 's/.* \([0-9]*\) bytes on.*/\1/p')
    done
    cmp -s "$out/svo.png" "$out/dag.png" || { echo "SVO and DAG images differ for $model $mode" >&2; exit 1; }
    ratio=$(awk -v a="${ms[dag]}" -v b="${ms[svo]}" 'BEGIN {printf "%.3f", a / b}')
    label=$mode; [ $mode = shaded ] && label="primary"; [ $mode = ao ] && label="AO (8 rays)"
    echo "| $(basename "$model") | $label | ${ms[svo]} | ${ms[dag]} | $ratio | ${mr[svo]} | ${mr[dag]} | ${by[svo]} | ${by[dag]} |"
  done
done
