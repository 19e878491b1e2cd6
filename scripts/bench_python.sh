#!/usr/bin/env bash
# The Python package against the CLI (issue 12): building MESH (the bundled bunny) at DEPTH
# (11 = 2048³) in-process and as a whole `python -c` run against `svdag stats` (the same work:
# build and statistics), and `Model.contains` over a million random points of the grid's box.
#   bash scripts/bench_python.sh [MESH] [DEPTH] [RUNS]
set -euo pipefail
cd "$(dirname "$0")/.."
mesh=${1:-tests/fixtures/models/bunny.obj}; depth=${2:-11}; runs=${3:-5}
echo "$(date -u +%F), $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores"
. scripts/common.sh
svdag_venv "maturin, numpy" "maturin>=1.9.4,<2" numpy
PATH="$venv/bin:$PATH" "$venv/bin/pip" install -q --no-build-isolation --no-deps --force-reinstall crates/svdag-python
cargo build -q --release -p svdag-viewer
cli="$(target_dir)/release/svdag"
SVDAG_CLI="$cli" "$venv/bin/python" - "$mesh" "$depth" "$runs" <<'PY'
import statistics, subprocess, sys, time, os
import numpy as np
import svdag

mesh, depth, runs = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
cli = os.environ["SVDAG_CLI"]

def median_time(f):
    times = []
    for _ in range(runs):
        t = time.perf_counter(); f(); times.append(time.perf_counter() - t)
    return statistics.median(times), min(times)

cli_run = median_time(lambda: subprocess.run([cli, "stats", mesh, "-d", str(depth), "--json"], check=True, stdout=subprocess.DEVNULL))
py_in = median_time(lambda: svdag.build(mesh, depth=depth))
py_proc = median_time(lambda: subprocess.run([sys.executable, "-c", f"import svdag; svdag.build({mesh!r}, depth={depth})"], check=True))
print(f"{mesh} at depth {depth}, median (min) of {runs}:")
print(f"  svdag stats (CLI process)      {cli_run[0]:.3f} s ({cli_run[1]:.3f})")
print(f"  svdag.build (in process)       {py_in[0]:.3f} s ({py_in[1]:.3f})   {py_in[0] / cli_run[0]:.2f} x the CLI")
print(f"  python -c 'svdag.build' (proc) {py_proc[0]:.3f} s ({py_proc[1]:.3f})   {py_proc[0] / cli_run[0]:.2f} x the CLI")

m = svdag.build(mesh, depth=depth)
rng = np.random.default_rng(1)
points = np.asarray(m.origin) + rng.random((1_000_000, 3)) * m.side
# Half the points on voxels, so that both answers are walked to the bottom.
v = m.voxels()
points[::2] = np.asarray(m.origin) + (v[rng.integers(0, len(v), 500_000)] + 0.5) * m.voxel_size
t = median_time(lambda: m.contains(points))
inside = m.contains(points)
print(f"  contains, 1 M points           {t[0] * 1e3:.1f} ms ({t[1] * 1e3:.1f})   {inside.sum()} inside")
PY
