"""Type stubs of the extension module behind `svdag` (crates/svdag-python/src/lib.rs). Arrays
cross as little-endian bytes; `svdag/__init__.py` is the API to use."""

from typing import Optional, Tuple

__version__: str

class SvdagError(Exception):
    """An error of svdag's core, with its message."""

class Model:
    @property
    def name(self) -> str: ...
    @property
    def depth(self) -> int: ...
    @property
    def voxel_count(self) -> int: ...
    @property
    def origin(self) -> Tuple[float, float, float]: ...
    @property
    def side(self) -> float: ...
    def stats_json(self) -> str: ...
    def voxels_bytes(self) -> bytearray: ...
    def contains_bytes(self, points: bytes) -> bytearray: ...
    def save(self, path: str, structure: str = "dag") -> None: ...
    def render_bytes(
        self,
        width: int,
        height: int,
        camera: Optional[str] = None,
        mode: str = "shaded",
        structure: str = "dag",
        colours: bool = True,
        device: str = "auto",
    ) -> Tuple[bytearray, str]: ...

def gpu_adapter() -> Optional[str]: ...
def build_path(
    path: str,
    depth: Optional[int] = None,
    voxel_size: Optional[float] = None,
    bbox: Optional[Tuple[float, float, float, float, float, float]] = None,
    fill: str = "surface",
    colours: str = "auto",
    normals: bool = False,
) -> Model: ...
def build_arrays(
    name: str,
    vertices: bytes,
    faces: bytes,
    depth: Optional[int] = None,
    voxel_size: Optional[float] = None,
    bbox: Optional[Tuple[float, float, float, float, float, float]] = None,
    fill: str = "surface",
) -> Model: ...
def build_region_path(
    path: str,
    index: int,
    count: int,
    output: str,
    depth: Optional[int] = None,
    voxel_size: Optional[float] = None,
    bbox: Optional[Tuple[float, ...]] = None,
    colours: str = "auto",
    normals: bool = False,
) -> int: ...
def merge_part_paths(paths: Sequence[str], colours: str = "auto") -> Model: ...
