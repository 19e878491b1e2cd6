"""Tests of the Python package `svdag` (issue 12), run by scripts/test.sh in its venv.

The CLI they compare with is `$SVDAG_CLI` (scripts/test.sh builds it and sets it) or `svdag` on
the PATH; without either the comparisons fail, they do not skip.
"""

import json
import os
import shutil
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image

import svdag

REPO = Path(__file__).resolve().parents[3]
BUNNY = REPO / "tests" / "fixtures" / "models" / "bunny.obj"


def cli(*args: str) -> subprocess.CompletedProcess:
    exe = os.environ.get("SVDAG_CLI") or shutil.which("svdag")
    assert exe, "set SVDAG_CLI to the svdag binary (scripts/test.sh does) or put svdag on the PATH"
    return subprocess.run([exe, *args], capture_output=True, text=True, check=True)


def cli_stats(*args: str) -> dict:
    return json.loads(cli("stats", *args, "--json").stdout)


def test_build_from_a_path_matches_the_cli():
    m = svdag.build(BUNNY, depth=8)
    want = cli_stats(str(BUNNY), "-d", "8")
    got = m.stats()
    assert got["voxels"] == want["voxels"] == len(m)
    assert got["dag"] == want["dag"] and got["svo"] == want["svo"] and got["levels"] == want["levels"]
    assert got["frame"] == want["frame"]
    assert m.depth == 8 and got["depth"] == 8
    assert m.voxel_size == pytest.approx(m.side / 256)


def test_trimesh_mesh_in_counts_as_the_cli():
    mesh = trimesh.load(BUNNY, process=False)
    m = svdag.build(mesh, depth=8)
    assert len(m) == cli_stats(str(BUNNY), "-d", "8")["voxels"]
    # The same voxels as the path build, not only as many.
    assert np.array_equal(m.voxels(), svdag.build(BUNNY, depth=8).voxels())


def test_voxels_and_contains_agree():
    m = svdag.build(BUNNY, depth=7)
    v = m.voxels()
    assert v.dtype == np.uint32 and v.shape == (len(m), 3) and v.flags.writeable
    assert (v < 128).all() and len(np.unique(v, axis=0)) == len(v)
    centres = np.asarray(m.origin) + (v + 0.5) * m.voxel_size
    assert m.contains(centres).all()
    # Every cell of the grid: contained exactly when it is a voxel.
    g = np.stack(np.meshgrid(*[np.arange(128)] * 3, indexing="ij"), axis=-1).reshape(-1, 3)
    dense = np.zeros((128, 128, 128), dtype=bool)
    dense[v[:, 0], v[:, 1], v[:, 2]] = True
    got = m.contains(np.asarray(m.origin) + (g + 0.5) * m.voxel_size)
    assert got.dtype == np.bool_ and np.array_equal(got, dense.reshape(-1))
    outside = np.array([[1e9, 0, 0], [np.nan, 0, 0], [-1e9, -1e9, -1e9]])
    assert not m.contains(outside).any()
    with pytest.raises(ValueError):
        m.contains(np.zeros((4, 2)))


def test_arrays_voxel_size_and_bbox():
    # A unit cube's surface as 12 triangles.
    box = trimesh.creation.box(extents=(1, 1, 1))
    v, f = np.asarray(box.vertices) + 0.5, np.asarray(box.faces)
    m = svdag.build((v, f), voxel_size=0.125)
    assert m.depth == 3 and m.voxel_size == 0.125 and m.origin == (0.0, 0.0, 0.0)
    # The closed cube [0, 1]³ touches 9 cells a side; in an 8³ grid the last cell takes the
    # maximum faces, so the whole grid's shell: 8³ − 6³.
    assert len(m) == 8**3 - 6**3
    solid = svdag.build((v, f), voxel_size=0.125, fill="solid")
    assert len(solid) == 8**3
    # Two meshes in one frame line up voxel for voxel.
    box2 = (v * 0.5, f)
    frame = (0, 0, 0, 1, 1, 1)
    a = svdag.build((v, f), depth=4, bbox=frame)
    b = svdag.build(box2, depth=4, bbox=frame)
    assert a.origin == b.origin and a.side == b.side
    shared = {tuple(p) for p in a.voxels()} & {tuple(p) for p in b.voxels()}
    assert (0, 0, 0) in shared
    with pytest.raises(ValueError):
        svdag.build((v, f[:, :2]), depth=3)
    with pytest.raises(ValueError):
        svdag.build((v, f), depth=3, voxel_size=0.1)


def test_save_load_and_structures(tmp_path):
    m = svdag.build(BUNNY, depth=7)
    for structure in ["dag", "svo", "tdag"]:
        p = tmp_path / f"b-{structure}.svdag"
        m.save(p, structure=structure)
        back = svdag.load(p)
        assert len(back) == len(m) and back.depth == 7
        assert np.array_equal(back.voxels(), m.voxels())
        assert back.origin == m.origin and back.side == m.side
    with pytest.raises(ValueError):
        m.save(tmp_path / "x.svdag", structure="octree")


def test_render_is_the_cli_render(tmp_path):
    m = svdag.build(BUNNY, depth=7)
    img = m.render(size=(64, 48))
    assert img.shape == (48, 64, 4) and img.dtype == np.uint8
    # The CLI's CPU render of the same view, pixel for pixel.
    out = tmp_path / "r.png"
    cli("render", str(BUNNY), "-d", "7", "--size", "64x48", "--cpu", "-o", str(out))
    assert np.array_equal(np.asarray(Image.open(out).convert("RGBA")), img)


def test_render_modes_and_cameras():
    m = svdag.build(BUNNY, depth=6)
    ortho = m.render(camera="-z", size=(64, 64), mode="depth")
    assert ortho.shape == (64, 64, 4)
    # One pixel per voxel column: the hit pixels are the projection of the voxels along z.
    v = m.voxels()
    covered = np.zeros((64, 64), dtype=bool)
    covered[63 - v[:, 1], v[:, 0]] = True
    background = ortho[~covered][0]
    hit = (ortho != background).any(axis=-1)
    assert np.array_equal(hit, covered)
    cam = {"eye": (1.8, 1.4, 2.0), "target": (0.5, 0.5, 0.5), "fov": 45}
    assert np.array_equal(m.render(camera=cam, size=(32, 32)), m.render(size=(32, 32)))
    for mode in ["shaded", "normals", "steps", "shadows", "ao", "albedo"]:
        assert m.render(size=(16, 16), mode=mode).shape == (16, 16, 4)
    with pytest.raises(ValueError):
        m.render(mode="glossy")
    with pytest.raises(ValueError):
        m.render(camera="1,2,3")


def test_gpu_render_matches_the_cpu_tracer():
    # GPU tests never skip silently: without an adapter this fails, unless SVDAG_SKIP_GPU=1.
    if os.environ.get("SVDAG_SKIP_GPU"):
        pytest.skip("SVDAG_SKIP_GPU is set: the GPU render is not tested")
    adapter = svdag.gpu_adapter()
    assert adapter, "no GPU adapter: install mesa-vulkan-drivers (lavapipe) or set SVDAG_SKIP_GPU=1"
    m = svdag.build(BUNNY, depth=7)
    for mode in ["shaded", "depth", "normals", "albedo"]:
        gpu = m.render(size=(96, 64), mode=mode, device="gpu").astype(int)
        cpu = m.render(size=(96, 64), mode=mode, device="cpu").astype(int)
        # The kernel and its twin hit the same voxels; shading may round differently by a level.
        close = np.abs(gpu - cpu).max(axis=-1) <= 2
        assert close.mean() >= 0.99, f"{mode} on {adapter}: {close.mean():.4f} of pixels agree"
    with pytest.raises(ValueError, match="device"):
        m.render(device="tpu")


def test_errors_are_exceptions_with_the_core_message(tmp_path):
    with pytest.raises(svdag.SvdagError, match="No such file"):
        svdag.build(tmp_path / "missing.obj", depth=5)
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    with pytest.raises(svdag.SvdagError, match="bad.obj"):
        svdag.build(bad, depth=5)
    with pytest.raises(svdag.SvdagError):
        svdag.build((np.zeros((3, 3)), np.array([[0, 1, 7]])), depth=4)
    with pytest.raises(ValueError):
        svdag.build((np.zeros((3, 3)), np.array([[0, 1, -1]])), depth=4)
    with pytest.raises(ValueError, match="fill"):
        svdag.build(BUNNY, depth=5, fill="hollow")
    with pytest.raises(TypeError):
        svdag.build(42)
    assert issubclass(svdag.SvdagError, Exception)


def test_binvox_export_reads_back_in_trimesh(tmp_path):
    out = tmp_path / "b.binvox"
    cli("export", str(BUNNY), "-d", "7", "--format", "binvox", "-o", str(out))
    grid = trimesh.load(out)
    assert isinstance(grid, trimesh.voxel.VoxelGrid) and grid.shape == (128, 128, 128)
    want = svdag.build(BUNNY, depth=7).voxels()
    got = np.asarray(grid.sparse_indices)
    assert np.array_equal(got[np.lexsort(got.T[::-1])], want[np.lexsort(want.T[::-1])])


def test_the_gil_is_released_during_builds():
    span = {}

    def work():
        span["start"] = time.perf_counter()
        svdag.build(BUNNY, depth=10)
        span["end"] = time.perf_counter()

    t = threading.Thread(target=work)
    ticks = []
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    t.join()
    start, end = span["start"], span["end"]
    assert end - start > 0.05, "the build is long enough to tell"
    middle = [x for x in ticks if start + 0.25 * (end - start) < x < end - 0.25 * (end - start)]
    assert middle, "the main thread ran while the build was in the core"


def test_ctrl_c_stops_a_build():
    script = textwrap.dedent(
        f"""
        import os, signal, threading, time, svdag
        threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
        t = time.perf_counter()
        try:
            svdag.build({str(BUNNY)!r}, depth=13)
            print("finished")
        except KeyboardInterrupt:
            print("interrupted", time.perf_counter() - t)
        """
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert out.stdout.startswith("interrupted"), out.stdout + out.stderr
    assert float(out.stdout.split()[1]) < 5.0
