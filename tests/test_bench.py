"""The benchmark's own pieces: the scaling maps and the target checks (the
timings themselves come from `aerotrace bench`, not from tests)."""

import numpy as np
import pytest

from aerotrace import bench, domains, gpu, scene


@pytest.fixture(scope="module")
def base():
    return scene.load().table


def test_crop_keeps_local_density(base):
    small = bench.crop(base, bench.THRESHOLD + [600.0, 0.0], 10_000)
    assert 10_000 <= len(small) < 12_000
    # Every polyline kept whole, renumbered 0..P-1, in draw order.
    assert np.array_equal(np.unique(small.polyline), np.arange(len(small.color)))
    assert np.all(np.diff(small.polyline) >= 0)
    g = domains.build(small)
    assert g.count.max() <= gpu.packing.MAX_LIST


def test_tiles_repeat_the_map(base):
    tiled = bench.tiled(base, 2, 1)
    assert len(tiled) == 2 * len(base) and len(tiled.color) == 2 * len(base.color)
    lo, hi = base.bounds()
    assert np.allclose(tiled.p1[len(base):] - tiled.p1[:len(base)], [hi[0] - lo[0] + 200.0, 0.0])
    assert tiled.polyline[len(base)] == len(base.color)


def test_scaling_sizes(base):
    assert abs(len(bench.scaling_table(base, 100_000)) - 100_000) < 5_000
    assert abs(len(bench.scaling_table(base, 1_000_000)) - 1_000_000) < 0.1 * 1_000_000


def test_standard_views_are_valid(base):
    sc = scene.load()
    views = bench.standard_views(sc)
    assert set(views) == {"overhead", "approach", "taxi", "grazing"}
    for cam in views.values():
        cam.validate()
    assert views["taxi"].eye[2] == 3.0


def test_targets_and_table():
    res = []
    for view in ("overhead", "approach", "taxi", "grazing"):
        for mode, ms in (("flat", 1.0), ("raster", 10.0), ("raster_trilinear", 5.0), ("paper", 8.0)):
            res.append({"view": view, "size": [1280, 720], "mode": mode, "ms": ms})
        res.append({"view": view, "size": [1280, 720], "mode": "smooth", "ms": 25.0, "vs_flat": 25.0,
                    "vs_raster": 2.5, "vs_raster_trilinear": 5.0, "tested_mean": 1.0, "tested_p99": 5.0,
                    "tested_max": 9.0})
    scaling = [{"segments": 10_000, "ms": 30.0, "taxi_ms": 50.0, "build_s": 0.01, "gpu_bytes": 400_000,
                "bytes_per_segment": 40.0},
               {"segments": 1_000_000, "ms": 33.0, "taxi_ms": 52.0, "build_s": 2.5, "gpu_bytes": 40_000_000,
                "bytes_per_segment": 40.0}]
    report = {"results": res, "scaling": scaling}
    report["targets"] = bench.targets(report)
    assert [t["met"] for t in report["targets"]] == [False, False, True, True, True]
    lines = bench.table_lines(report, [("approach", 400, 10.0, 1000.0)])
    assert any("100.0x" in line for line in lines) and any("MISSED" in line for line in lines)
