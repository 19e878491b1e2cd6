#!/usr/bin/env bash
# Whole-run benchmarks of the svdag CLI against the anchors of the design brief: wall time
# (median of N runs) and peak memory (max RSS) of each job, as a markdown table on stdout.
#
#   bash scripts/bench.sh [RUNS]      # default 5 runs each
# Needs /usr/bin/time (Debian package `time`). Writes its large inputs to $BENCH_DIR (/tmp/svdag-bench).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-5}
dir=${BENCH_DIR:-/tmp/svdag-bench}
mkdir -p "$dir"
cargo build --release -q -p svdag-viewer
svdag=target/release/svdag
bunny=tests/fixtures/models/bunny.obj

# median_run LABEL CMD...: runs CMD $runs times, prints "| LABEL | median s | peak MB |".
median_run() {
  local label=$1; shift
  local times=() peak=0
  for _ in $(seq "$runs"); do
    /usr/bin/time -f "%e %M" -o "$dir/time.txt" "$@" >/dev/null 2>"$dir/err.txt" || { cat "$dir/err.txt"; exit 1; }
    read -r t m < "$dir/time.txt"
    times+=("$t"); [ "$m" -gt "$peak" ] && peak=$m
  done
  local median
  median=$(printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
  printf '| %s | %s s | %d MB |\n' "$label" "$median" $((peak / 1024))
}

echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, $(free -g | awk '/Mem:/ {print $2}') GB; $(date -u +%F)"
echo
echo "| job | wall (median of $runs) | peak memory |"
echo "|---|---|---|"
for d in 9 10 11; do
  median_run "bunny.obj → minimal DAG, $((1 << d))³ (stats)" $svdag stats $bunny -d $d -q
done
# The ooc file of the bunny at 2048³ (19.16 M nodes), made with our own export.
[ -f "$dir/bunny2048.octree" ] || $svdag export $bunny -d 11 -o "$dir/bunny2048" -q
median_run "import + reduce of bunny2048.octree (19.16 M nodes)" $svdag stats "$dir/bunny2048.octree" -q
median_run "same, sort reducer" $svdag stats "$dir/bunny2048.octree" -q --reducer sort
[ -f "$dir/bunny1024.octree" ] || $svdag export $bunny -d 10 -o "$dir/bunny1024" -q
median_run "import + reduce of bunny1024.octree (4.79 M nodes)" $svdag stats "$dir/bunny1024.octree" -q
median_run "bunny.obj → .svdag file, 2048³ (build)" $svdag build $bunny -d 11 -o "$dir/bunny2048.svdag" -q
median_run "verify bunny 2048³ .svdag (validate + expand + rebuild + compare)" $svdag verify "$dir/bunny2048.svdag" -q
