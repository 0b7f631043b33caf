"""The benchmark's own pieces: the scaling maps and the target checks (the
timings themselves come from `aerotrace bench`, not from tests)."""

import numpy as np
import pytest

from aerotrace import contract
from aerotrace import gpu
from aerotrace.bench import benchmark
from aerotrace.scene import domains, build


@pytest.fixture(scope="module")
def survey():
    return benchmark.survey_scene()


@pytest.fixture(scope="module")
def base(survey):
    return survey.table


def test_crop_keeps_local_density(base):
    small = benchmark.crop(base, benchmark.SCALING_CENTRE, 10_000, passing=True)
    longest = np.bincount(base.polyline).max()
    assert 10_000 <= len(small) < 10_000 + longest
    # Every polyline kept whole, renumbered 0..P-1, in draw order.
    assert np.array_equal(np.unique(small.polyline), np.arange(len(small.color)))
    assert np.all(np.diff(small.polyline) >= 0)
    g = domains.build(small)
    assert g.count.max() <= contract.LONG_LIST


def test_every_array_of_the_segment_table_is_a_segment_s_or_a_polyline_s(base):
    """segments.PER_SEGMENT and PER_POLYLINE name every array of a table
    (beside `polyline` and the scene's own), with as many rows as they say, so
    a sub-table or its copies (crop, tiled) carry every field."""
    from dataclasses import fields
    from aerotrace.scene import segments
    arrays = {f.name for f in fields(base) if isinstance(getattr(base, f.name), np.ndarray)}
    assert arrays == {*segments.PER_SEGMENT, *segments.PER_POLYLINE, "polyline", "background", "sky"}
    assert all(len(getattr(base, name)) == len(base) for name in segments.PER_SEGMENT)
    assert all(len(getattr(base, name)) == len(base.color) for name in segments.PER_POLYLINE)
    two = base.of_polylines(np.array([3, 7]))
    for name in segments.PER_SEGMENT:
        assert np.array_equal(getattr(two, name), getattr(base, name)[np.isin(base.polyline, [3, 7])])
    assert np.array_equal(np.unique(two.polyline), [0, 1]) and np.array_equal(two.cap, base.cap[[3, 7]])


def test_tiles_repeat_the_map(base):
    tiled = benchmark.tiled(base, 2, 1)
    assert len(tiled) == 2 * len(base) and len(tiled.color) == 2 * len(base.color)
    lo, hi = base.bounds()
    assert np.allclose(tiled.p1[len(base):] - tiled.p1[:len(base)], [hi[0] - lo[0] + 200.0, 0.0])
    assert tiled.polyline[len(base)] == len(base.color)


def test_scaling_maps_hold_the_same_map_in_view(ctx, survey, base):
    """The scaling maps: copies of one crop, the first where it was, about
    the sizes asked for; the scaling view shows the same picture in each."""
    small = benchmark.scaling_table(base, 10_000)
    assert abs(len(benchmark.scaling_table(base, 1_000_000)) - 1_000_000) < 0.1 * 1_000_000
    big = benchmark.scaling_table(base, 100_000)
    assert abs(len(big) - 100_000) < 0.1 * 100_000 and len(big) % len(small) == 0
    assert np.array_equal(big.p1[:len(small)], small.p1)
    cell = survey.grid.cell_size
    pictures = [gpu.Tracer(ctx, t, domains.build(t, cell_size=cell)).render(benchmark.scaling_view(), (160, 90), far_field=False)
                for t in (small, big)]
    assert pictures[0].tested.max() > 0
    assert np.array_equal(pictures[0].rgb, pictures[1].rgb)


def test_standard_views_are_valid(base):
    sc = build.load()
    views = benchmark.standard_views(sc)
    assert set(views) == set(benchmark.VIEWS)
    for cam in views.values():
        cam.validate()
    assert views["taxi"].eye[2] == 3.0
    from aerotrace import reference
    _, _, p0, _, _ = reference.hit_points(views["empty"], 64, 36)      # nothing listed anywhere in view
    ground = np.isfinite(p0).all(axis=-1)
    cells = sc.grid.cell_of(p0[ground])
    on = (cells >= 0).all(axis=1) & (cells < sc.grid.shape).all(axis=1)
    assert ground.any() and (sc.grid.count[cells[on, 1] * sc.grid.shape[0] + cells[on, 0]] == 0).all()


def test_targets_and_table():
    res = []
    ratios = {"overhead": 1.2, "approach": 3.0, "taxi": 2.0, "grazing": 2.4, "empty": 1.2}   # default / trilinear
    for view in benchmark.VIEWS:
        for mode, ms in (("flat", 1.0), ("raster", 10.0), ("raster_trilinear", 5.0), ("paper", 8.0)):
            res.append({"view": view, "size": [1280, 720], "mode": mode, "ms": ms})
        for mode, ms in (("smooth", 25.0), ("default", 5.0 * ratios[view])):
            res.append({"view": view, "size": [1280, 720], "mode": mode, "ms": ms, "vs_flat": ms,
                        "vs_raster": ms / 10.0, "vs_raster_trilinear": ms / 5.0, "tested_mean": 1.0,
                        "tested_p99": 5.0, "tested_max": 9.0})
    scaling = [{"segments": 10_000, "ms": 30.0, "approach_ms": 20.0, "taxi_ms": 50.0, "build_s": 0.01,
                "gpu_bytes": 400_000, "bytes_per_segment": 40.0, "same_picture": True},
               {"segments": 1_000_000, "ms": 33.0, "approach_ms": 21.0, "taxi_ms": 52.0, "build_s": 2.5,
                "gpu_bytes": 40_000_000, "bytes_per_segment": 40.0, "same_picture": True}]
    farfield = [{"variant": "default", "flicker": 0.001, "reference_flicker": 0.002, "mean_error": 0.01, "ms": 20.0}]
    viewer = [{"view": "taxi", "size": [1280, 720], "frames": 100, "fps": 19.0, "ms_p50": 50.0, "ms_p95": 60.0,
               "scale_mean": 0.5}]
    figures = lambda edge, sharpness: {"mean": 1.0, "edge_mean": edge, "edge_p95": 9.0, "sharpness": sharpness}
    fidelity = [{"view": "taxi", "variant": "default", "size": [1280, 720], **figures(2.0, 0.97)},
                {"view": "taxi", "variant": "plain", "size": [1280, 720], **figures(3.0, 1.0)},
                {"view": "apron", "variant": "default", "size": [1280, 720], **figures(4.0, 0.9)},
                {"view": "apron", "variant": "plain", "size": [1280, 720], **figures(3.0, 1.0)},
                {"view": "empty", "variant": "default", "size": [1280, 720], **figures(None, None)},
                {"view": "empty", "variant": "plain", "size": [1280, 720], **figures(None, None)}]
    report = {"results": res, "scaling": scaling, "farfield": farfield, "viewer": viewer, "fidelity": fidelity}
    report["targets"] = benchmark.targets(report)
    met = {t["target"]: t["met"] for t in report["targets"]}
    assert met == {"default <= 2x raster trilinear, approach, 1280x720": False,
                   "default <= 1.3x raster trilinear, overhead, 1280x720": True,
                   "default <= 1.8x raster trilinear, grazing, 1280x720": False,
                   "default <= 2.5x raster trilinear, taxi, 1280x720": True,
                   "default <= 1x raster trilinear, empty, 1280x720": False,
                   "taxi: <= 1 segment tested per pixel on average, 1280x720": True,
                   "taxi: <= 4 segments tested per pixel at the 99th percentile, 1280x720": False,
                   "frame time at 1000000 segments <= 1.3x that at 10000 (the same picture)": True,
                   "grid build for 1000000 segments < 3 s": True,
                   "default: flicker <= 1.5x the 16x16 reference's": True,
                   "default: mean error < 2% of full scale": True,
                   "fidelity, taxi: default's edge error <= the plain trace's (3.00 levels)": True,
                   "fidelity, taxi: default's sharpness >= 0.95": True,
                   "fidelity, apron: default's edge error <= the plain trace's (3.00 levels)": False,
                   "fidelity, apron: default's sharpness >= 0.95": False,
                   "window >= 20 fps, taxi, 1280x720": False,
                   "GPU memory <= 48 bytes per segment, grid included": True}
    lines = benchmark.table_lines(report, [("approach", 400, 10.0, 1000.0)])
    assert any("100.0x" in line for line in lines) and any("MISSED" in line for line in lines)
    assert any(line.startswith("empty") for line in lines) and any("window, taxi" in line for line in lines)
    assert any(line.split()[:2] == ["apron", "default"] and line.split()[3] == "4.00" for line in lines)
