#!/usr/bin/env bash
# Voxel colours (issue 11): coloured against plain voxelization time and the lossless codecs'
# bytes, for the bundled textured Spot (or MESH) at DEPTH (11 = 2048³); then the whole coloured
# build against the plain one (scripts/bench_colour_build.sh) and the frame times.
#   bash scripts/bench_colours.sh [MESH] [DEPTH] [RUNS]
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/common.sh
ensure_lavapipe bench_colours.sh
ensure_runtime_dir
echo "$(date -u +%F), $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores"
cargo run -q --release -p svdag-core --example voxel_colours -- "${1:-assets/models/spot.obj}" "${2:-11}" "${3:-3}"
# The whole build, coloured against plain, in alternated rounds.
bash scripts/bench_colour_build.sh 15 "${1:-assets/models/spot.obj}" "${2:-11}"
# Frame time with colours against without, on lavapipe, DAG and TDAG.
cargo bench -q -p svdag-gpu --bench colours 2>/dev/null
