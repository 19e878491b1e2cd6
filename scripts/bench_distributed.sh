#!/usr/bin/env bash
# Region builds fanned out over Dask (issue 15): the single streaming build against N parts built
# by a LocalCluster of W worker processes and merged, with wall times and peak memory (the
# streaming build's, each worker's, the merge's), and the merged file compared byte for byte.
#   bash scripts/bench_distributed.sh [MESH] [DEPTH] [REGIONS] [WORKERS]
#   default: ../shared/models/dragon.obj 14 64 2 (the dragon at 16K³ in 64 parts)
set -euo pipefail
cd "$(dirname "$0")/.."
. scripts/common.sh
mesh=${1:-../shared/models/dragon.obj}; depth=${2:-14}; regions=${3:-64}; workers=${4:-2}
[ -f "$mesh" ] || { echo "bench_distributed.sh: $mesh not found (skipped)"; exit 0; }
mesh=$(realpath "$mesh")
cargo build --release -q -p svdag-viewer --bin svdag
svdag="$(target_dir)/release/svdag"
svdag_venv "maturin, numpy, distributed" "maturin>=1.9.4,<2" numpy "dask[distributed]"
PATH="$venv/bin:$PATH" "$venv/bin/pip" install -q --disable-pip-version-check --no-build-isolation --no-deps \
  --force-reinstall crates/svdag-python
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
echo "$(date -u '+%F %H:%M') UTC, $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; $mesh at depth $depth, $regions parts, $workers workers"
/usr/bin/time -f "single streaming build: %e s, peak %M KB" "$svdag" build "$mesh" -d "$depth" --streaming -q -o "$work/single.svdag"
# The workers are processes that import the script: it is a file, with a main guard.
cat > "$work/bench_parts.py" <<'PY'
import os, resource, sys, time
from distributed import Client, LocalCluster
import svdag

def part(mesh, depth, regions, work, i):
    t = time.perf_counter()
    out = svdag.build_region(mesh, (i, regions), os.path.join(work, f"part_{i}.svdag"), depth=depth)
    return out, time.perf_counter() - t, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, os.getpid()

def main():
    mesh, depth, regions, workers, work = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as client:
        client.run(lambda: None)  # workers up before the clock starts
        t = time.perf_counter()
        n = range(regions)
        futures = client.map(part, [mesh] * regions, [depth] * regions, [regions] * regions, [work] * regions, n, pure=False)
        results = client.gather(futures)
        wall = time.perf_counter() - t
    peaks = {}
    for _, _, rss, pid in results:
        peaks[pid] = max(peaks.get(pid, 0), rss)
    times = sorted(r[1] for r in results)
    size = sum(os.path.getsize(r[0]) for r in results)
    print(f"parts: {wall:.2f} s wall on {workers} workers; per part {times[0]:.2f}–{times[-1]:.2f} s (median {times[len(times) // 2]:.2f}); "
          f"peak per worker {', '.join(f'{p / 1024:.0f} MB' for p in sorted(peaks.values()))}; parts {size / 1e6:.1f} MB on disk")


if __name__ == "__main__":
    main()
PY
(cd "$work" && "$venv/bin/python" bench_parts.py "$mesh" "$depth" "$regions" "$workers" "$work")
/usr/bin/time -f "merge: %e s, peak %M KB" "$svdag" merge "$work"/part_*.svdag -q -o "$work/merged.svdag"
cmp "$work/single.svdag" "$work/merged.svdag" && echo "merged file = single streaming build's, byte for byte ($(stat -c %s "$work/merged.svdag") bytes)"
