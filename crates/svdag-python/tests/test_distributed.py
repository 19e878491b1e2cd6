"""Region builds from Python (issue 15): build_region, merge and svdag.distributed.build over a
Dask LocalCluster of two worker processes, against the single build, byte for byte."""

from pathlib import Path

import pytest
from test_svdag import BUNNY, cli

import svdag
import svdag.distributed


def single_build(tmp_path: Path, depth: int) -> bytes:
    out = tmp_path / "single.svdag"
    cli("build", str(BUNNY), "-d", str(depth), "-o", str(out))
    return out.read_bytes()


def test_parts_built_and_merged_from_python_equal_the_single_cli_build(tmp_path):
    parts = [svdag.build_region(BUNNY, (i, 8), tmp_path / f"p{i}.svdag", depth=9) for i in range(8)]
    merged = svdag.merge(reversed(parts))
    merged.save(tmp_path / "merged.svdag")
    assert (tmp_path / "merged.svdag").read_bytes() == single_build(tmp_path, 9)
    assert len(merged) == len(svdag.build(BUNNY, depth=9))


def test_cli_parts_merge_in_python_and_python_parts_in_the_cli(tmp_path):
    for i in range(8):
        cli("build", str(BUNNY), "-d", "9", "--region", f"{i}/8", "-o", str(tmp_path / f"c{i}.svdag"))
        svdag.build_region(BUNNY, f"{i}/8", tmp_path / f"p{i}.svdag", depth=9)
        assert (tmp_path / f"c{i}.svdag").read_bytes() == (tmp_path / f"p{i}.svdag").read_bytes()
    cli("merge", *(str(tmp_path / f"p{i}.svdag") for i in range(8)), "-o", str(tmp_path / "m.svdag"))
    assert (tmp_path / "m.svdag").read_bytes() == single_build(tmp_path, 9)


def test_a_merge_names_what_is_missing_and_bad_regions_are_refused(tmp_path):
    parts = [svdag.build_region(BUNNY, (i, 8), tmp_path / f"p{i}.svdag", depth=9) for i in range(8)]
    with pytest.raises(svdag.SvdagError, match=r"regions 6\b"):
        svdag.merge(parts[:6] + parts[7:])
    with pytest.raises(svdag.SvdagError, match="power of 8"):
        svdag.build_region(BUNNY, (0, 10), tmp_path / "x.svdag", depth=9)
    with pytest.raises(ValueError):
        svdag.build_region(BUNNY, "3", tmp_path / "x.svdag", depth=9)


def test_distributed_build_on_a_local_dask_cluster_equals_the_single_build(tmp_path):
    import distributed  # scripts/test.sh installs it; without it this fails, it does not skip
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            model = svdag.distributed.build(BUNNY, 9, client, regions=8, workdir=tmp_path / "parts")
    model.save(tmp_path / "distributed.svdag")
    assert (tmp_path / "distributed.svdag").read_bytes() == single_build(tmp_path, 9)
    assert not list((tmp_path / "parts").glob("*.svdag")), "the parts are removed after the merge"
