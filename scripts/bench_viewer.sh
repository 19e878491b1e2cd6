#!/usr/bin/env bash
# Viewer overhead: the real window under Xvfb (default model, depth 9, 1280×800 window, 60 frames,
# continuous repaint) against a headless `svdag render` of the same view at the viewport's size
# (in colour, with smooth normals, as the viewer shows the default model).
#   bash scripts/bench_viewer.sh [RUNS]
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/common.sh
ensure_lavapipe bench_viewer.sh
ensure_runtime_dir
runs=${1:-3}
cargo build --release -q -p svdag-viewer
out=$(mktemp -d)
echo "$(date -u +%F), $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores"
for i in $(seq "$runs"); do
  xvfb-run -a -s "-screen 0 1280x800x24" target/release/svdag --screenshot "$out/v.png" --frames 60 2>&1 | grep 'svdag viewer'
done
size=$(xvfb-run -a -s "-screen 0 1280x800x24" target/release/svdag --screenshot "$out/v.png" --frames 5 2>&1 \
  | sed -n 's/.*viewport \([0-9]*\)×\([0-9]*\).*/\1x\2/p')
for i in $(seq "$runs"); do
  target/release/svdag render -d 9 --normals --size "$size" -o "$out/h.png" --timings --frames 20 -q 2>/dev/null
done
