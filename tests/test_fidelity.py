"""The fidelity figures: their definitions on pictures whose answers are
known, and a near trace that is as sharp as the supersampled truth."""

import math

import numpy as np
import pytest

from aerotrace import contract
from aerotrace import gpu
from aerotrace.bench import benchmark, fidelity
from aerotrace.map import mapfile
from aerotrace.scene import build
from aerotrace.camera import Camera
from aerotrace.frame import Frame


def step_picture(blur=0):
    """A vertical edge from 40 to 200 levels at column 32 of a 64 x 48
    picture, box-blurred over `blur` columns each side."""
    row = np.where(np.arange(64) < 32, 40.0, 200.0)
    if blur:
        row = np.convolve(np.pad(row, blur, mode="edge"), np.ones(2 * blur + 1) / (2 * blur + 1), mode="valid")
    return np.tile(row, (48, 1))


def test_luminance_weighs_the_srgb_levels_by_rec_709():
    rgb = np.array([[[1.0, 1.0, 1.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]]], np.float32)
    lum = fidelity.luminance(Frame(rgb=rgb, tested=np.zeros((1, 3), np.float32)))
    assert lum[0] == pytest.approx([255.0, 0.7152 * 255.0, 0.0])


def test_the_truth_against_itself_has_no_error_and_its_own_sharpness():
    truth = step_picture()
    row = fidelity.compare(truth, truth, np.ones(truth.shape, bool))
    assert row["mean"] == row["edge_mean"] == row["edge_p95"] == 0.0 and row["sharpness"] == 1.0
    assert row["edge_pixels"] == 2 * 48      # central differences: the two columns beside the step


def test_a_blurred_picture_is_less_sharp_and_its_error_sits_on_the_edges():
    truth, blurred = step_picture(), step_picture(blur=3)
    row = fidelity.compare(blurred, truth, np.ones(truth.shape, bool))
    assert row["sharpness"] == pytest.approx((160 / 7) / 80)      # the step over 7 columns, against over 2
    assert row["edge_mean"] > 0 and row["mean"] < row["edge_mean"]
    assert fidelity.compare(blurred, truth, np.zeros(truth.shape, bool))["edge_mean"] is None


def test_distances_straight_down_are_the_height_at_the_centre():
    cam = Camera(eye=(0.0, 0.0, 50.0), look_at=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov=40.0)
    d = fidelity.distances(cam, (65, 33))
    corner = 50.0 / math.cos(math.atan(math.tan(math.radians(20.0)) * math.hypot(32 / 16.5, 16 / 16.5)))
    assert d[16, 32] == pytest.approx(50.0, rel=1e-4) and d[0, 0] == pytest.approx(corner, rel=1e-3)
    level = fidelity.distances(Camera(eye=(0.0, 0.0, 50.0), look_at=(100.0, 0.0, 50.0), fov=40.0), (16, 10))
    assert np.isinf(level[:5]).all() and np.isfinite(level[5:]).all()      # top row first: the sky above


def test_the_extra_views_are_valid_and_their_regions_hold_pixels():
    sc = build.load()
    views = fidelity.views(sc, benchmark.THRESHOLD, benchmark.FAR_END)
    assert set(views) == {"runway_far", "runway_3km", "high_oblique", "apron"}
    for cam, region in views.values():
        cam.validate()
        assert fidelity.region_mask((320, 180), region).sum() > 1000


LINES = {"format": contract.MAP_FORMAT, "background": "#5d7a3c", "ground": "grass",
         "polylines": [{"points": [[x, -20], [x + 15, 20]], "width": 0.5, "color": "#ffffff"} for x in range(-30, 30, 6)]}


def test_a_near_trace_is_as_sharp_as_the_truth(ctx):
    """Top down at 6 cm a pixel, slanted lines: the trace's analytic
    anti-aliasing against the 16 x 16 box, every variant, every band."""
    sc = build.from_map(mapfile.from_dict(LINES, "lines"))
    renderer = gpu.Tracer(ctx, sc.table, sc.grid)
    cam = Camera(eye=(0.0, 0.0, 12.0), look_at=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov=40.0)
    rows = fidelity.view_rows(renderer, "lines", cam, None, (160, 90))
    assert [r["variant"] for r in rows] == list(fidelity.VARIANTS)
    for row in rows:
        assert row["edge_pixels"] > 500
        assert row["edge_mean"] < 6.0 and 0.9 < row["sharpness"] < 1.1, row
        near = [b for b in row["bands"] if b["pixels"]]
        assert len(near) == 1 and near[0]["to_m"] == fidelity.BANDS[1] and near[0]["pixels"] == 160 * 90
    renderer.release()
