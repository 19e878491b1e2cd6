"""Region builds fanned out over a Dask cluster: ``build`` maps the regions of a mesh over a
``distributed.Client`` and merges the parts.

Dask (``dask.distributed``) is the engine: it is pure Python and pip-installable, its
``LocalCluster`` runs the same code on one machine, and it reaches Slurm (``dask-jobqueue``) and
Kubernetes (``dask-kubernetes``) clusters without changes here. Ray would serve too, but is a far
heavier dependency for a map and a reduce. Each task builds one part with ``svdag.build_region``
into ``workdir``, which every worker and the caller must see (a shared folder; ``LocalCluster``
workers share the machine's). The merge runs in the caller, holding the result plus one part.
"""

from __future__ import annotations

import os
import tempfile
from typing import Any, Optional, Sequence

from . import Model, build_region, merge

__all__ = ["build"]


def build(
    path: "os.PathLike[str] | str",
    depth: int,
    client: Any,
    regions: int = 64,
    workdir: "os.PathLike[str] | str | None" = None,
    colours: str = "auto",
    normals: bool = False,
    bbox: Optional[Sequence[float]] = None,
    keep_parts: bool = False,
) -> Model:
    """Builds the mesh file ``path`` at ``depth`` in ``regions`` parts (a power of 8) on the
    workers of the Dask ``client`` and merges them here: the same model as ``svdag.build``.

    ``workdir``: where the parts are written (default: a new temporary folder, removed after the
    merge unless ``keep_parts``); it must be visible to every worker and to this process."""
    path = os.fspath(path)
    own_dir = workdir is None
    folder = tempfile.mkdtemp(prefix="svdag-parts-") if own_dir else os.fspath(workdir)
    os.makedirs(folder, exist_ok=True)
    outputs = [os.path.join(folder, f"part_{i}_of_{regions}.svdag") for i in range(regions)]
    futures = client.map(
        build_region,
        [path] * regions,
        [(i, regions) for i in range(regions)],
        outputs,
        depth=depth,
        colours="lossless" if colours == "lossy" else colours,
        normals=normals,
        bbox=bbox,
        pure=False,
    )
    parts = client.gather(futures)
    try:
        return merge(parts, colours=colours)
    finally:
        if not keep_parts:
            for p in parts:
                try:
                    os.remove(p)
                except OSError:
                    pass
            if own_dir:
                try:
                    os.rmdir(folder)
                except OSError:
                    pass
