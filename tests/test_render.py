"""The GLSL shader against the numpy reference, pixel by pixel, and the
renderer's own invariants (tiles, supersampling, backends)."""

import numpy as np
import pytest

from aerotrace import contract
from aerotrace import gpu
from aerotrace.map import mapfile
from aerotrace import reference
from aerotrace.scene import build
from aerotrace.camera import Camera
from helpers import CAMERAS, EDGE, MAPS, MIXED
from oracles import paper_edge_margin

SIZE = (160, 96)
SMOOTH_MAX = 1e-2    # linear RGB: float32 hit points near the horizon, Newton against sampling
SMOOTH_MEAN = 1e-5


@pytest.fixture(scope="module")
def mixed():
    return build.from_map(mapfile.from_dict(MIXED, "mixed"), cell_size=3.0)


@pytest.fixture(scope="module")
def renderer(ctx, mixed):
    return gpu.Tracer(ctx, mixed.table, mixed.grid)


@pytest.fixture(scope="module", params=list(MAPS))
def both(request, ctx):
    """Each test map with its renderer."""
    sc = build.from_map(mapfile.from_dict(MAPS[request.param], request.param), cell_size=3.0)
    return sc, gpu.Tracer(ctx, sc.table, sc.grid)


def shader_and_reference(both, view, mode):
    sc, renderer = both
    cam = CAMERAS[view]
    return sc, renderer.render(cam, SIZE, mode=mode, far_field=False), reference.render(sc.table, sc.grid, cam, SIZE, mode=mode)


@pytest.mark.parametrize("view", CAMERAS)
def test_paper_mode_agrees_pixel_for_pixel(both, view):
    sc, got, want = shader_and_reference(both, view, "paper")
    margin = paper_edge_margin(sc.table, sc.grid, CAMERAS[view], SIZE)
    differs = np.abs(got.rgb - want.rgb).max(axis=-1) > 1e-5
    painted = (np.abs(want.rgb - sc.table.background).max(axis=-1) > 1e-3) & \
              (np.abs(want.rgb - sc.table.sky).max(axis=-1) > 1e-3)
    assert painted.sum() > 50   # lines are in view
    assert not (differs & (margin >= EDGE)).any()
    assert np.array_equal(got.tested, want.tested)


@pytest.mark.parametrize("view", CAMERAS)
def test_smooth_mode_agrees_within_tolerance(both, view):
    _, got, want = shader_and_reference(both, view, "smooth")
    diff = np.abs(got.rgb - want.rgb)
    assert diff.max() <= SMOOTH_MAX
    assert diff.mean() <= SMOOTH_MEAN


def test_smooth_mode_is_antialiased_and_paper_mode_is_binary(renderer, mixed):
    cam = CAMERAS["oblique"]
    paper = renderer.render(cam, SIZE, mode="paper", far_field=False).rgb
    smooth = renderer.render(cam, SIZE, mode="smooth", far_field=False).rgb
    palette = {tuple(np.round(c, 4)) for c in paper.reshape(-1, 3)}
    assert len(palette) <= 8                # background, sky and the line colours (and blends of the alpha line)
    assert len({tuple(np.round(c, 4)) for c in smooth.reshape(-1, 3)}) > 100


def test_smooth_mode_has_no_notch_at_a_bend(renderer, mixed):
    """The outer corner of the square (10, -2): round join in smooth mode, notch in paper mode."""
    cam = Camera(eye=(10, -2, 4), look_at=(10, -2, 0), up=(0, 1, 0), fov=10)
    # The pixel at the outer diagonal, 0.1 m from the corner (inside the 0.15 m half-width).
    size = (101, 101)
    px = cam.project(np.array([[10.07, -2.07]]), *size)[0].astype(int)
    smooth = renderer.render(cam, size, mode="smooth", far_field=False).rgb[px[1], px[0]]
    paper = renderer.render(cam, size, mode="paper", far_field=False).rgb[px[1], px[0]]
    white = mixed.table.color[1, :3]
    assert np.allclose(smooth, white, atol=0.02)
    assert np.allclose(paper, mixed.table.background, atol=1e-6)


def test_tiles_and_supersampling_equal_the_whole_image(ctx, mixed, renderer):
    cam = CAMERAS["oblique"]
    whole = renderer.render(cam, SIZE, samples=2, far_field=False)
    tiled = gpu.Tracer(ctx, mixed.table, mixed.grid, tile=50).render(cam, SIZE, samples=2, far_field=False)
    assert np.abs(whole.rgb - tiled.rgb).max() < 1e-6
    big = renderer.render(cam, (SIZE[0] * 2, SIZE[1] * 2), far_field=False)
    down = big.rgb.reshape(SIZE[1], 2, SIZE[0], 2, 3).mean(axis=(1, 3))
    assert np.abs(whole.rgb - down).max() < 1e-6


def test_supersampled_reference_agrees(renderer, mixed):
    cam = CAMERAS["low"]
    got = renderer.render(cam, (64, 40), samples=3, far_field=False)
    want = reference.render(mixed.table, mixed.grid, cam, (64, 40), samples=3)
    assert np.abs(got.rgb - want.rgb).max() <= SMOOTH_MAX


@pytest.mark.parametrize("name", ["mixed", "filled"])
def test_egl_and_osmesa_give_the_same_image(ctx, osmesa_ctx, name):
    sc = build.from_map(mapfile.from_dict(MAPS[name], name), cell_size=3.0)
    cam = CAMERAS["oblique"]
    for mode in contract.MODES:
        a = gpu.Tracer(ctx, sc.table, sc.grid).render(cam, SIZE, mode=mode, far_field=False)
        b = gpu.Tracer(osmesa_ctx, sc.table, sc.grid).render(cam, SIZE, mode=mode, far_field=False)
        assert np.abs(a.srgb8().astype(int) - b.srgb8().astype(int)).max() <= 1


def test_far_from_the_origin_stays_exact(ctx):
    """The same map shifted 300 km away renders the same picture (cell-relative coordinates)."""
    shift = np.array([300_000.0, -200_000.0])
    moved = {**MIXED, "polylines": [{**p, "points": (np.array(p["points"]) + shift).tolist()} for p in MIXED["polylines"]]}
    cam = CAMERAS["low"]
    far_cam = Camera(eye=tuple(np.r_[np.array(cam.eye[:2]) + shift, cam.eye[2]]),
                     look_at=tuple(np.r_[np.array(cam.look_at[:2]) + shift, 0.0]), fov=cam.fov)
    near = build.from_map(mapfile.from_dict(MIXED, "near"), cell_size=3.0)
    far = build.from_map(mapfile.from_dict(moved, "far"), cell_size=3.0)
    a = gpu.Tracer(ctx, near.table, near.grid).render(cam, SIZE, far_field=False).rgb
    b = gpu.Tracer(ctx, far.table, far.grid).render(far_cam, SIZE, far_field=False).rgb
    assert np.abs(a - b).max() < 0.02


def test_sky_above_the_horizon_and_background_off_the_grid(renderer, mixed):
    cam = Camera(eye=(-500, -500, 10), look_at=(-1000, -1000, 10))   # looking away, level
    frame = renderer.render(cam, (40, 30), mode="paper", far_field=False)
    assert np.allclose(frame.rgb[:10], mixed.table.sky, atol=1e-6)
    assert np.allclose(frame.rgb[-10:], mixed.table.background, atol=1e-6)
    assert frame.tested.max() == 0


@pytest.mark.parametrize("mode", ["smooth", "paper"])
def test_base_and_trace_passes_equal_one_pass(ctx, both, mode):
    """The frame in passes (gpu/passes.py) against the single pass that walks
    every pixel's list, with and without the far field: the same picture and
    the same segments tested."""
    sc, renderer = both
    plain = ctx.framebuffer(color_attachments=[ctx.renderbuffer(SIZE, 4, dtype="f4")])
    target = renderer.target(SIZE)
    read = lambda fbo: np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32).reshape(SIZE[1], SIZE[0], 4)
    for cam in CAMERAS.values():
        for far in (False, True):
            renderer.draw(target, cam, SIZE, mode, far_field=far)
            renderer.draw(plain, cam, SIZE, mode, far_field=far)
            a, b = read(target.fbo), read(plain)
            assert np.abs(a[..., :3] - b[..., :3]).max() < 1e-5
            assert np.array_equal(a[..., 3], b[..., 3])
    target.release()
    plain.release()
