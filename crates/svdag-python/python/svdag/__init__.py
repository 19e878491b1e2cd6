"""svdag: meshes to sparse voxel octrees and DAGs, from Python.

The same exact conservative voxelizer, minimal DAG and reference ray tracer as the ``svdag``
command line, through NumPy arrays::

    import svdag
    m = svdag.build("bunny.obj", depth=9)       # or build((vertices, faces), voxel_size=0.01)
    m.stats()["dag"]["bytes"]                   # the figures of `svdag stats --json`
    xyz = m.voxels()                            # (N, 3) uint32 grid coordinates
    inside = m.contains(points)                 # (N,) bool, for (N, 3) world points
    m.save("bunny.svdag"); svdag.load("bunny.svdag")

A build splits into regions that any machine can build and one merge (``build_region``,
``merge``; ``svdag.distributed.build`` maps the regions over a Dask cluster)::

    parts = [svdag.build_region("bunny.obj", (i, 8), f"part_{i}.svdag", depth=11) for i in range(8)]
    m = svdag.merge(parts)                      # the single build's DAG, word for word
    image = m.render(size=(512, 512))           # (512, 512, 4) uint8, CPU reference tracer

Grid conventions (as in the CLI's docs/conventions.md): depth ``D`` is a ``2^D`` grid whose cube
starts at ``m.origin`` and is ``m.side`` wide; voxel ``(x, y, z)`` covers
``origin + voxel_size * [c, c + 1)`` on each axis. Builds release the GIL and stop on Ctrl-C.
Errors of the core raise :class:`SvdagError` with its message.
"""

from __future__ import annotations

import json
import os
from typing import Any, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _svdag
from ._svdag import SvdagError

__all__ = ["Model", "SvdagError", "build", "build_region", "gpu_adapter", "load", "merge", "__version__"]
__version__: str = _svdag.__version__

PathLike = Union[str, "os.PathLike[str]"]
Camera = Union[None, str, Mapping[str, Any]]


def _bbox(bbox: Optional[Sequence[float]]) -> Optional[Tuple[float, ...]]:
    if bbox is None:
        return None
    box = tuple(float(c) for c in np.asarray(bbox, dtype=np.float64).reshape(-1))
    if len(box) != 6:
        raise ValueError("bbox must be (minx, miny, minz, maxx, maxy, maxz)")
    return box


def _triples(array: Any, dtype: Any, what: str) -> np.ndarray:
    a = np.asarray(array)
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{what} must be an (N, 3) array, not shape {a.shape}")
    return np.ascontiguousarray(a, dtype=np.dtype(dtype).newbyteorder("<"))


class Model:
    """A built model: the minimal DAG of a voxel grid in a world frame, with its statistics.

    Made by :func:`build` or :func:`load`; never constructed directly.
    """

    __slots__ = ("_inner",)

    def __init__(self, inner: _svdag.Model) -> None:
        self._inner = inner

    @property
    def name(self) -> str:
        """The name of the input (its path, or ``"mesh"`` for arrays)."""
        return self._inner.name

    @property
    def depth(self) -> int:
        """The grid depth ``D``: a ``2^D`` grid."""
        return self._inner.depth

    @property
    def origin(self) -> Tuple[float, float, float]:
        """The world position of the grid's minimum corner."""
        return tuple(self._inner.origin)  # type: ignore[return-value]

    @property
    def side(self) -> float:
        """The world side of the grid's cube."""
        return self._inner.side

    @property
    def voxel_size(self) -> float:
        """The world edge of one voxel."""
        return self._inner.side / (1 << self._inner.depth)

    def __len__(self) -> int:
        """The number of voxels."""
        return self._inner.voxel_count

    def __repr__(self) -> str:
        return repr(self._inner)

    def stats(self) -> dict:
        """The statistics as a dict, in the schema of ``svdag stats --json`` (docs/formats.md)."""
        return json.loads(self._inner.stats_json())

    def voxels(self) -> np.ndarray:
        """The voxels as an ``(N, 3)`` ``uint32`` array of grid coordinates ``x, y, z``, in voxel
        (Morton) order."""
        return np.frombuffer(self._inner.voxels_bytes(), dtype="<u4").reshape(-1, 3)

    def contains(self, points: Any) -> np.ndarray:
        """For each world point of the ``(N, 3)`` array ``points``, whether the voxel holding it is
        set: an ``(N,)`` bool array. Points outside the grid are not contained; a point on a face
        shared by two voxels belongs to the upper one (cells are half-open), except on the grid's
        maximum faces."""
        p = _triples(points, np.float64, "points")
        return np.frombuffer(self._inner.contains_bytes(p.tobytes()), dtype=np.bool_)

    def save(self, path: PathLike, structure: str = "dag") -> None:
        """Writes the model as an ``.svdag`` file (atomically) holding the structure ``"dag"``,
        ``"svo"`` or ``"tdag"`` and the model's colours and normals."""
        self._inner.save(os.fspath(path), structure)

    def render(
        self,
        camera: Camera = None,
        size: Tuple[int, int] = (512, 512),
        mode: str = "shaded",
        structure: str = "dag",
        colours: bool = True,
        device: str = "auto",
    ) -> np.ndarray:
        """Renders the model into an ``(height, width, 4)`` ``uint8`` RGBA array, on the GPU (the
        WGSL kernel, through wgpu) or with the CPU reference tracer, its twin.

        ``camera``: ``None`` for the default view; a dict ``{"eye": ..., "target": ...,
        "up": (0, 1, 0), "fov": 45}`` or the string ``"ex,ey,ez,tx,ty,tz,ux,uy,uz,fov"`` for a
        perspective camera in the unit cube the grid spans; an axis ``"+x"`` … ``"-z"`` for an
        orthographic view (one pixel per voxel column when ``size`` is ``2^D`` square).
        ``mode``: shaded, normals, depth, steps, shadows, ao or albedo. ``size`` is
        ``(width, height)``. ``structure``: ``"dag"``, ``"svo"`` or ``"tdag"`` (the same image).
        ``colours``: show the voxels' colours when the model has them. ``device``: ``"auto"``
        (a real GPU when there is one, else the CPU tracer), ``"gpu"`` (any adapter, a software
        one included; :class:`SvdagError` without one) or ``"cpu"``; :func:`gpu_adapter` names the
        adapter."""
        if isinstance(camera, Mapping):
            eye = camera["eye"]
            target = camera.get("target", (0.5, 0.5, 0.5))
            up = camera.get("up", (0.0, 1.0, 0.0))
            fov = camera.get("fov", 45.0)
            camera = ",".join(str(float(v)) for v in [*eye, *target, *up, fov])
        width, height = (int(s) for s in size)
        if width <= 0 or height <= 0:
            raise ValueError("size must be (width, height), both positive")
        rgba, _device = self._inner.render_bytes(width, height, camera, mode, structure, colours, device)
        return np.frombuffer(rgba, dtype=np.uint8).reshape(height, width, 4)


def build(
    source: Any,
    depth: Optional[int] = None,
    voxel_size: Optional[float] = None,
    bbox: Optional[Sequence[float]] = None,
    fill: str = "surface",
    colours: str = "auto",
    normals: bool = False,
) -> Model:
    """Voxelizes a mesh into its minimal DAG.

    ``source``: a path (``.obj``, ``.gltf``, ``.glb``, ``.ply``, ``.stl``, ``.off``, or an
    ``.octree`` / ``.svdag`` file, which keep their own grid), a ``(vertices, faces)`` pair of
    arrays (``(V, 3)`` floats, ``(F, 3)`` integer vertex indices), or any object with
    ``vertices`` and ``faces`` attributes (a ``trimesh.Trimesh``).

    ``depth``: a ``2^depth`` grid around the mesh's bounding cube (10 when neither it nor
    ``voxel_size`` is given). ``voxel_size``: instead of a depth, voxels of this world size on
    a lattice from the origin (meshes built with the same size line up). ``bbox``:
    ``(minx, miny, minz, maxx, maxy, maxz)``, the box the grid is placed around instead of the
    mesh's. ``fill``: ``"surface"`` (the voxels the surface touches, conservatively) or
    ``"solid"`` (and every voxel whose centre is inside a closed mesh). ``colours``
    (files): ``"auto"``, ``"none"``, ``"lossless"`` or ``"lossy"``. ``normals`` (files):
    make voxel normals.
    """
    bbox_ = _bbox(bbox)
    if isinstance(source, (str, os.PathLike)):
        inner = _svdag.build_path(os.fspath(source), depth, voxel_size, bbox_, fill, colours, normals)
        return Model(inner)
    if hasattr(source, "vertices") and hasattr(source, "faces"):
        vertices, faces = source.vertices, source.faces
    elif isinstance(source, (tuple, list)) and len(source) == 2:
        vertices, faces = source
    else:
        raise TypeError("source must be a path, a (vertices, faces) pair or an object with vertices and faces")
    v = _triples(vertices, np.float64, "vertices")
    f = _triples(faces, np.int64, "faces")
    inner = _svdag.build_arrays("mesh", v.tobytes(), f.tobytes(), depth, voxel_size, bbox_, fill)
    return Model(inner)


def gpu_adapter() -> Optional[str]:
    """The GPU adapter ``Model.render(device="gpu")`` runs on (name and backend), or ``None``
    when there is none."""
    return _svdag.gpu_adapter()


def load(path: PathLike) -> Model:
    """Loads an ``.svdag`` file (or an ooc_svo_builder ``.octree``) written by ``Model.save``
    or the CLI, at the depth it holds."""
    return Model(_svdag.build_path(os.fspath(path), None, None, None, "surface", "auto", False))


def _region(region: Any) -> Tuple[int, int]:
    if isinstance(region, str):
        index, _, count = region.partition("/")
        if not count:
            raise ValueError(f"region {region!r}: write it as 'i/N', e.g. '3/64'")
        return int(index), int(count)
    index, count = region
    return int(index), int(count)


def build_region(
    path: PathLike,
    region: Any,
    output: PathLike,
    depth: Optional[int] = None,
    voxel_size: Optional[float] = None,
    bbox: Optional[Sequence[float]] = None,
    colours: str = "auto",
    normals: bool = False,
) -> str:
    """Builds region ``i`` of ``N`` of the mesh file ``path`` (``N`` a power of 8: the
    Morton-ordered sub-cubes of a level; ``region`` as ``(i, N)`` or ``"i/N"``) and writes its
    part file to ``output``, as ``svdag build --region i/N`` does; returns ``output`` as a
    string. The grid is the whole mesh's, so every machine that has the mesh builds the same
    part. Colours stay lossless in parts (``colours="lossy"`` is the merge's)."""
    index, count = _region(region)
    out = os.fspath(output)
    _svdag.build_region_path(os.fspath(path), index, count, out, depth, voxel_size, _bbox(bbox), colours, normals)
    return out


def merge(parts: Sequence[PathLike], colours: str = "auto") -> Model:
    """Merges the part files of a region build (all ``N``, any order) into the whole model,
    equal word for word to the single build's; :class:`SvdagError` names missing, duplicate or
    mismatched parts. ``colours``: ``"auto"``/``"lossless"``, ``"none"`` or ``"lossy"``."""
    return Model(_svdag.merge_part_paths([os.fspath(p) for p in parts], colours))
