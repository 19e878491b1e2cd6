#!/usr/bin/env bash
# Traversal benchmark (SVO vs DAG vs TDAG, primary / shadow / AO rays, same view, 512×512, 2048³):
# the `traversal` bench of svdag-gpu, which alternates the structures round by round in one process.
#   bash scripts/bench_gpu.sh              # env: SVDAG_BENCH_DEPTH, SVDAG_BENCH_ROUNDS, SVDAG_BENCH_SIZE,
#                                          #      SVDAG_BENCH_QUICK=1 (bunny, TDAG/DAG per-round ratios)
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/common.sh
ensure_lavapipe bench_gpu.sh
ensure_runtime_dir
echo "$(date -u +%F), $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores"
cargo bench -q -p svdag-gpu --bench traversal 2>/dev/null
