#!/usr/bin/env bash
# Scale benchmarks (issue 5): mesh → minimal DAG per model and depth, with the time of each step,
# peak memory, SVO and DAG nodes, bytes and bits per voxel, against the anchors of the design
# brief. Rewrites the part of BENCHMARKS.md between the "scale" markers (prints it too).
#
#   bash scripts/bench_scale.sh            # bunny 2048³–8192³, dragon 2048³–16K³
#   SVDAG_BENCH_DEPTHS_DRAGON="11 14 16" bash scripts/bench_scale.sh   # add dragon 64K³ (~10 min)
# The dragon comes from ../shared/models (skipped, and said so, when absent).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p svdag-viewer
svdag=target/release/svdag
tmp=$(mktemp -d)
bunny=tests/fixtures/models/bunny.obj
dragon=../shared/models/dragon.obj
declare -A depths=([bunny]="${SVDAG_BENCH_DEPTHS_BUNNY:-11 12 13}" [dragon]="${SVDAG_BENCH_DEPTHS_DRAGON:-11 14}")
declare -A files=([bunny]=$bunny [dragon]=$dragon)

row() { # model depth: the median of 3 runs (1 run from 16K³ on)
  local m=$1 d=$2 f=${files[$1]} reps=3
  [ "$d" -ge 14 ] && reps=1
  for r in $(seq $reps); do
    /usr/bin/time -f "%e %M" -o "$tmp/t$r" $svdag stats "$f" -d "$d" -q --json > "$tmp/s$r.json"
  done
  python3 - "$tmp" "$reps" "$m" "$d" <<'PY'
import json, sys
tmp, reps, m, d = sys.argv[1], int(sys.argv[2]), sys.argv[3], int(sys.argv[4])
runs = []
for r in range(1, reps + 1):
    wall, kb = open(f"{tmp}/t{r}").read().split()
    runs.append((float(wall), int(kb), json.load(open(f"{tmp}/s{r}.json"))))
runs.sort(key=lambda x: x[0])
wall, kb, s = runs[len(runs) // 2]
t = s["timings_ms"]; path = "streaming" if t["build_svo"] == 0 else "in memory"
ratio = s["dag"]["nodes"] / s["svo"]["nodes"]
print(f"| {m} | {s['grid']}³ | {path} | {wall:.2f} s ({'median of ' + str(reps) if reps > 1 else '1 run'}) | {max(r[1] for r in runs)/1024/1024:.2f} GB | {t['load']/1e3:.2f} / {t['voxelize']/1e3:.2f} / {t['build_svo']/1e3:.2f} / {t['reduce']/1e3:.2f} / {t['encode']/1e3:.2f} s "
      f"| {s['voxels']:,} | {s['svo']['nodes']:,} | {s['dag']['nodes']:,} | {ratio:.4f} | {s['svo']['bytes']/1e6:,.1f} MB | {s['dag']['bytes']/1e6:,.1f} MB | {s['dag_bits_per_voxel']:.3f} |")
PY
}

{
  echo "<!-- scale:begin (written by scripts/bench_scale.sh; edit the script, not this part) -->"
  echo "Generated $(date -u +%F) on $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, $(free -g | awk '/Mem:/ {print $2}') GB (machine M1)."
  echo
  echo "| model | grid | path | wall | peak | load / voxelize / SVO / reduce / encode | voxels | SVO nodes | DAG nodes | DAG/SVO nodes | SVO bytes | DAG bytes | DAG bit/voxel |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
  for m in bunny dragon; do
    if [ ! -f "${files[$m]}" ]; then echo "| $m | — | skipped: ${files[$m]} is absent | | | | | | | | | | |"; continue; fi
    for d in ${depths[$m]}; do row "$m" "$d"; done
  done
  echo "<!-- scale:end -->"
} > "$tmp/section.md"
cat "$tmp/section.md"
python3 - "$tmp/section.md" <<'PY'
import re, sys
section = open(sys.argv[1]).read().strip()
text = open("BENCHMARKS.md").read()
pattern = re.compile(r"<!-- scale:begin.*?<!-- scale:end -->", re.S)
text = pattern.sub(lambda _: section, text) if pattern.search(text) else text.rstrip() + "\n\n" + section + "\n"
open("BENCHMARKS.md", "w").write(text)
PY
