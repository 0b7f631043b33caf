"""The camera-space fidelity (bench/cameras.py): its cameras follow the
stated distributions, its wrong-colour count finds what leaves the truth's
local range and nothing that a blur or the truth itself shows, and a run
gives a row per camera and variant."""

import json
import math

import numpy as np
import pytest
from PIL import Image

from aerotrace.bench import cameras, fidelity
from aerotrace.map import mapfile
from aerotrace.scene import build
from aerotrace import gpu
from helpers import FILLED, SHARED_DATA

BOUNDS = ((-300.0, -200.0), (500.0, 100.0))


def test_the_cameras_cover_the_stated_space():
    cams = cameras.draw(BOUNDS, 400, seed=3)
    assert [c.eye for c in cameras.draw(BOUNDS, 400, seed=3)] == [c.eye for c in cams]
    eye = np.array([c.eye for c in cams])
    assert (eye[:, 0] >= -300).all() and (eye[:, 0] <= 500).all() and (eye[:, 1] >= -200).all() and (eye[:, 1] <= 100).all()
    z = eye[:, 2]
    assert z.min() >= cameras.MIN_HEIGHT and z.max() <= cameras.MAX_HEIGHT
    # log-uniform: about half the eyes below the geometric mean of the range
    assert 0.4 < np.mean(z < math.sqrt(cameras.MIN_HEIGHT * cameras.MAX_HEIGHT)) < 0.6
    for c in cams:
        d = np.subtract(c.look_at, c.eye)
        d /= np.linalg.norm(d)
        pitch = math.degrees(math.asin(-d[2]))
        assert cameras.MIN_PITCH - 1e-9 <= pitch <= 90.0 + 1e-9
        assert abs(float(np.dot(d, c.up))) < 1e-9 and abs(np.linalg.norm(c.up) - 1) < 1e-9
        assert cameras.FOV[0] <= c.fov <= cameras.FOV[1]
        c.validate()


def test_wrong_colours_are_what_leaves_the_truths_range_around():
    rng = np.random.default_rng(1)
    truth = np.where(np.arange(40)[None, :] < 20, 60.0, 140.0) + np.zeros((30, 1))      # a step
    assert cameras.wrong_colours(truth, truth) == 0
    blurred = truth.copy()
    blurred[:, 18:22] = np.linspace(60, 140, 4)                                           # a blur across it
    assert cameras.wrong_colours(blurred, truth) == 0
    assert cameras.wrong_colours(truth + rng.uniform(-19.9, 19.9, truth.shape), truth) == 0
    dark = truth.copy()
    dark[5, 30] = 140.0 - cameras.WRONG_LEVELS - 1                                        # darker than all around
    dark[10, 2] = 60.0 + cameras.WRONG_LEVELS + 1                                         # brighter than all around
    assert cameras.wrong_colours(dark, truth) == 2
    near = truth.copy()
    near[5, 21] = 40.0      # beside the step: the asphalt's 60 is within the radius, 40 still 20 levels below it
    assert cameras.wrong_colours(near, truth) == 0
    near[5, 21] = 39.0
    assert cameras.wrong_colours(near, truth) == 1


def test_a_camera_meets_the_targets_by_the_stated_rules():
    row = lambda edge, sharp, wrong=0: {"edge_mean": edge, "sharpness": sharp, "wrong": wrong}
    assert cameras.meets({"default": row(0.9, 0.97), "plain": row(0.5, 0.99)})            # within a level
    assert not cameras.meets({"default": row(1.1, 0.97), "plain": row(0.5, 0.99)})
    assert not cameras.meets({"default": row(11.0, 0.97), "plain": row(10.0, 0.99)})     # 1.1 x
    assert cameras.meets({"default": row(10.4, 0.97), "plain": row(10.0, 0.99)})
    assert not cameras.meets({"default": row(1.0, 0.92), "plain": row(1.0, 0.97)})       # blurred
    assert cameras.meets({"default": row(1.0, 0.89), "plain": row(1.0, 0.91)})           # the plain trace's softness
    assert not cameras.meets({"default": row(1.0, 0.99, wrong=1), "plain": row(1.0, 0.99)})


def test_a_run_gives_each_cameras_rows(ctx, tmp_path):
    path = tmp_path / "filled.json"
    path.write_text(json.dumps(FILLED))
    sc = build.from_map(mapfile.load(path))
    report = cameras.run({"filled": sc}, lambda s: gpu.Tracer(ctx, s.table, s.grid), 3, seed=2, size=(48, 27),
                         out=lambda line: None)
    assert [r["camera"] for r in report] == [0, 1, 2]
    for r in report:
        assert set(r) == {"map", "camera", "view", "default", "plain", "misses", "meets"}
        assert r["plain"]["pixels"] == 48 * 27 and r["plain"]["wrong"] >= 0
        assert r["meets"] == (r["misses"] == [])
    lines = cameras.lines(report)
    assert lines[1].startswith("filled") and lines[3].startswith("filled     misses by target: wrong ")
    assert len(lines) == 3 + 1 + 1 + len(cameras.worst(report))
    paths = cameras.pictures({"filled": sc}, lambda s: gpu.Tracer(ctx, s.table, s.grid), report, tmp_path,
                             size=(48, 27))
    assert [p.name for p in paths] == [f"worst-{k}-filled-{r['camera']}.png"
                                       for k, r in enumerate(cameras.worst(report), 1)]
    with Image.open(paths[0]) as im:
        assert im.size == (4 * 48 * cameras.PICTURE_SCALE, 27 * cameras.PICTURE_SCALE)


def test_a_picture_shows_truth_default_plain_and_the_wrong_colours(ctx, tmp_path, monkeypatch):
    """The panels are the frames themselves, scaled, and the fourth marks
    exactly the pixels wrong_mask finds, over the default dimmed."""
    path = tmp_path / "filled.json"
    path.write_text(json.dumps(FILLED))
    sc = build.from_map(mapfile.load(path))
    r = gpu.Tracer(ctx, sc.table, sc.grid)
    try:
        cam = cameras.draw(sc.table.bounds(), 1, seed=5)[0]
        size = (40, 24)
        pixels = cameras.picture(r, cam, size)
        monkeypatch.setattr(cameras, "WRONG_LEVELS", -300.0)      # every pixel then counts as wrong
        all_wrong = cameras.picture(r, cam, size)
        monkeypatch.undo()
        truth = r.render(cam, size, samples=fidelity.REFERENCE_SAMPLES, far_field=False)
        default = r.render(cam, size, far_field=True)
    finally:
        r.release()
    s = cameras.PICTURE_SCALE
    panels = [pixels[::s, k * size[0] * s:(k + 1) * size[0] * s:s] for k in range(4)]
    assert (panels[0] == truth.srgb8()[..., :3]).all() and (panels[1] == default.srgb8()[..., :3]).all()
    wrong = cameras.wrong_mask(fidelity.luminance(default), fidelity.luminance(truth))
    marked = (panels[3] == cameras.WRONG_MARK).all(axis=-1)
    assert (marked[wrong]).all() and (panels[3][~wrong] == default.srgb8()[..., :3][~wrong] // 3).all()
    assert (all_wrong[:, 3 * size[0] * s:] == cameras.WRONG_MARK).all()


def test_misses_name_each_target_missed():
    row = lambda edge, sharp, wrong=0: {"edge_mean": edge, "sharpness": sharp, "wrong": wrong}
    assert cameras.misses({"default": row(0.9, 0.97), "plain": row(0.5, 0.99)}) == []
    assert cameras.misses({"default": row(11.0, 0.90, 3), "plain": row(10.0, 0.99)}) == ["wrong", "edge", "sharpness"]
    assert cameras.misses({"default": row(None, None, 2), "plain": row(None, None)}) == ["wrong"]
    assert fidelity.REFERENCE_SAMPLES == 16


def test_the_default_draws_no_wrong_colour_and_errs_no_more_than_the_plain_trace(ctx):
    """On cameras drawn over the bundled aerodrome (a seed the benchmark does
    not use), the parts of the targets that the default meets there: no
    wrong colour at all, and an edge error within EDGE_RATIO (or EDGE_FLOOR)
    of the plain trace's (over the benchmark's 600 cameras: no wrong colour
    on 596, the edge bound on 599, docs/performance.md).  A far field
    filtered 4.75 levels too coarse (FAR_LOD_BIAS 3) misses it on 5 of these
    cameras.  The sharpness bound the default does not meet everywhere yet
    (one of these reads 0.933 against 0.95; bench --cameras)."""
    sc = build.load()
    report = cameras.run({"bundled": sc}, lambda s: gpu.Tracer(ctx, s.table, s.grid), 24, seed=7,
                         out=lambda line: None)
    assert sum(r["default"]["edge_mean"] is not None for r in report) >= 10      # enough cameras see lines
    for r in report:
        d, p = r["default"], r["plain"]
        assert d["wrong"] == 0, r
        if d["edge_mean"] is not None:
            assert d["edge_mean"] <= max(cameras.EDGE_RATIO * p["edge_mean"], cameras.EDGE_FLOOR), r


def test_markings_across_a_long_footprint_take_their_share_of_it(ctx):
    """The benchmark's LFPG camera 176 (seed 1): 8 m over the grass, looking
    across runway markings 60-110 m off, where a pixel's footprint is 3-10 m
    long across them and the trace's filter is cut at 2 m (shade.glsl
    trace_filter).  The trace draws the markings at up to 1.6 times their
    share there (185 wrong colours); the default's correction gives them
    their share (pixel.glsl along_corrected, by the cut's mass): at most one
    wrong pixel, where a correction that kept the trace's detail whole drew 21."""
    path = SHARED_DATA / "xplane" / "LFPG.apt.dat"
    if not path.exists():
        pytest.skip(f"{path} is absent (real aerodrome data lives beside the checkout)")
    sc = build.load(str(path))
    cam = cameras.draw(sc.table.bounds(), 200, 1)[176]
    renderer = gpu.Tracer(ctx, sc.table, sc.grid)
    truth = fidelity.luminance(renderer.render(cam, cameras.SIZE, samples=fidelity.REFERENCE_SAMPLES, far_field=False))
    plain, default = (fidelity.luminance(renderer.render(cam, cameras.SIZE, far_field=far)) for far in (False, True))
    renderer.release()
    assert cameras.wrong_colours(plain, truth) > 100
    assert cameras.wrong_colours(default, truth) <= 1
