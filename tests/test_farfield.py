"""The far-field pyramid: its layout, exact averages per level, the bake
against the reference, and convergence to the footprint's average far away."""

import numpy as np
import pytest

from aerotrace import contract
from aerotrace import gpu
from aerotrace.bench import benchmark
from aerotrace import color
from aerotrace.map import mapfile
from aerotrace import reference
from aerotrace.scene import build
from aerotrace.gpu import visibility
from aerotrace.gpu import farfield
from aerotrace.camera import Camera
from aerotrace.gpu import context
from aerotrace.gpu.passes import Passes


def sequence_metrics(frames, reference_frames, masks):
    """The flicker of a sequence and of its reference, and the mean error against it."""
    return (benchmark.flicker(frames, masks), benchmark.flicker(reference_frames, masks),
            float(np.mean(benchmark.frame_errors(frames, reference_frames, masks))))


def bake(renderer, grid_layout, level=0):
    """Texels of the pyramid's level `level` baked on their own by the trace
    over the map, footprint one texel, in floats: an (h, w, 4) array, rows
    bottom-up, linear RGB premultiplied by coverage and coverage, 1 where the
    texel's cell lists anything (what baked_levels writes through the sRGB
    curve, as the reference's shade gives it)."""
    context.make_current(renderer.ctx)
    far = renderer._far
    return far.offscreen.read(Passes(renderer.ctx, single=far._bake_variant(grid_layout, level)),
                              0, 0, grid_layout.samples[0] >> level, grid_layout.samples[1] >> level)

# Fine stripes across the view, dashed lines along it and a paved area with a
# hole: what aliases at grazing angles.
STRIPES = {"format": contract.MAP_FORMAT, "background": "#5d7a3c", "ground": "grass",
           "areas": [{"rings": [[[0, -30], [600, -30], [600, 30], [0, 30]], [[200, -10], [260, -10], [260, 10],
                                                                            [200, 10]]],
                      "surface": "asphalt", "corner_angle": 0}],
           "polylines": [{"points": [[x, -25], [x, 25]], "width": 0.6, "color": "#ffffff", "cap": "butt"}
                         for x in range(10, 600, 3)]
           + [{"points": [[0, y], [600, y]], "width": 0.3, "dash": [3, 2], "color": "#f2c200"} for y in (-15, 0, 15)]}


@pytest.fixture(scope="module")
def stripes(ctx):
    sc = build.from_map(mapfile.from_dict(STRIPES, "stripes"), cell_size=4.0)
    return sc, gpu.Tracer(ctx, sc.table, sc.grid)


def test_layout_covers_the_grid_at_about_a_metre(stripes):
    sc, _ = stripes
    lay = farfield.layout(sc.grid)
    assert farfield.TEXEL_TARGET / 2 ** 0.5 <= lay.texel <= farfield.TEXEL_TARGET * 2 ** 0.5
    assert lay.texel * (1 << lay.shift) == pytest.approx(sc.grid.cell_size)
    assert lay.samples == (sc.grid.shape[0] << lay.shift, sc.grid.shape[1] << lay.shift)
    assert all(s % (1 << farfield.LEVELS) == 0 and s >= n for s, n in zip(lay.size, lay.samples))


def test_layout_coarsens_to_fit_and_gives_up_when_it_cannot(stripes):
    sc, _ = stripes
    small = farfield.layout(sc.grid, max_size=512)
    assert small.shift < farfield.layout(sc.grid).shift and max(small.size) <= 512
    assert farfield.layout(sc.grid, max_size=64) is None


def _as_held(level):
    """RGBA bytes of a level -> premultiplied linear RGB and coverage, floats."""
    rgba = level.astype(np.float32) / 255.0
    return np.concatenate([color.srgb_to_linear(rgba[..., :3]), rgba[..., 3:]], axis=-1)


def _encoded(level):
    """Premultiplied linear RGB and coverage, floats -> the RGBA bytes they round to, as ints."""
    return np.concatenate([color.to_srgb8(level[..., :3]), np.round(level[..., 3:] * 255)], axis=-1).astype(int)


def _assert_averaged(levels, base):
    """levels (RGBA bytes, rows bottom-up) hold the float bake `base` through
    the sRGB curve, and each level above the 2 x 2 average in linear light of
    the one below as it is held, each to within the 8-bit encoding's rounding."""
    assert np.abs(levels[0].astype(int) - _encoded(base)).max() <= 1
    for below, above in zip(levels, levels[1:]):
        h, w = above.shape[:2]
        mean = _as_held(below).reshape(h, 2, w, 2, 4).mean(axis=(1, 3))
        assert np.abs(above.astype(int) - _encoded(mean)).max() <= 1


def test_each_level_is_the_average_of_the_one_below(stripes):
    """baked_levels over a run of blocks (as the fine window bakes them):
    the bake as the texture holds it, and 2 x 2 averages above."""
    sc, renderer = stripes
    lay = farfield.layout(sc.grid)
    rect = (farfield.FINE_BLOCK, 0, 2 * farfield.FINE_BLOCK, farfield.FINE_BLOCK)
    levels = farfield.baked_levels(renderer._far, lay, 0, lay.coarse + 1, rect)
    assert [lv.shape for lv in levels] == [(rect[3] >> k, rect[2] >> k, 4) for k in range(lay.coarse + 1)]
    x0, y0, w, h = rect
    _assert_averaged(levels, bake(renderer, lay, 0)[y0:y0 + h, x0:x0 + w])


# Two marked squares 400 m apart: the grid between them lists nothing.
GAP = {"format": contract.MAP_FORMAT, "background": "#5d7a3c", "ground": "grass",
       "areas": [{"rings": [[[x, 0], [x + 20, 0], [x + 20, 20], [x, 20]]], "surface": "asphalt"} for x in (0, 400)],
       "polylines": [{"points": [[x + 2, 10], [x + 18, 10]], "width": 0.5, "color": "#ffffff"} for x in (0, 400)]}


@pytest.mark.parametrize("source", ["stripes", "gap"])
@pytest.mark.parametrize("coarse", [False, True])
def test_bake_agrees_with_the_reference(ctx, stripes, source, coarse):
    """Texel centres of the base or of the coarse pyramid's first level,
    footprint one texel unclamped (fringe half its diagonal), smooth mode:
    the shader's bake against the reference's shade at the same points where
    the texel's cell lists anything (coverage 1), nothing elsewhere (colour
    and coverage 0)."""
    if source == "stripes":
        sc, renderer = stripes
    else:
        sc = build.from_map(mapfile.from_dict(GAP, "gap"), cell_size=4.0)
        renderer = gpu.Tracer(ctx, sc.table, sc.grid)
    lay = farfield.layout(sc.grid)
    level = lay.coarse if coarse else 0
    assert lay.coarse > 0
    texel = lay.texel * (1 << level)
    baked = bake(renderer, lay, level)
    rng = np.random.default_rng(4)
    shape = np.asarray(lay.samples) >> level
    idx = np.stack([rng.integers(0, shape[0], 4000), rng.integers(0, shape[1], 4000)], axis=1)
    p0 = sc.grid.origin + (idx + 0.5) * texel
    step = np.zeros_like(p0)
    jx, jy = step + [texel, 0.0], step + [0.0, texel]
    want, *_ = reference.shade(sc.table, sc.grid, np.zeros(len(p0)), p0, jx, jy, "smooth", fringe=texel * 0.5 ** 0.5)
    got = baked[idx[:, 1], idx[:, 0]]
    cells = idx >> (lay.shift - level)
    listed = sc.grid.count[cells[:, 1] * sc.grid.shape[0] + cells[:, 0]] > 0
    assert listed.any() and listed.all() == (source == "stripes")    # the stripes' grid is all paved
    assert np.array_equal(got[:, 3], listed.astype(np.float32)) and (got[~listed, :3] == 0).all()
    diff = np.abs(got[listed, :3] - want[listed])
    assert diff.max() < 1e-2 and diff.mean() < 1e-4
    if source == "gap":
        renderer.release()


def test_the_exported_levels_are_the_textures_bytes_and_bake_only_listed_tiles(ctx):
    """The web export's pyramid (baked_levels over the whole map), which bakes
    only the tiles whose cells list anything (a map with an empty middle):
    its coarse levels are to the bit the renderer's coarse pyramid, its fine
    levels to the bit the fine window's blocks (baked a run at a time), the
    bake averaged above; the tiles cover every listed cell, not every cell,
    and the rest holds nothing."""
    sc = build.from_map(mapfile.from_dict(GAP, "gap"), cell_size=4.0)
    renderer = gpu.Tracer(ctx, sc.table, sc.grid)
    lay = renderer.far_field()
    nx, ny = sc.grid.shape
    covered = np.zeros((ny, nx), bool)
    for x0, y0, w, h in farfield._listed_rects(sc.grid, lay.shift):
        covered[y0 >> lay.shift:(y0 + h) >> lay.shift, x0 >> lay.shift:(x0 + w) >> lay.shift] = True
    assert covered[sc.grid.count.reshape(ny, nx) > 0].all() and not covered.all()
    coarse = farfield.baked_levels(renderer._far, lay, lay.coarse, farfield.LEVELS - lay.coarse + 1)
    renderer._far.get()
    for k, level in enumerate(coarse):
        assert np.array_equal(level, np.frombuffer(renderer._far._coarse.read(level=k), np.uint8).reshape(level.shape))
    fine = farfield.baked_levels(renderer._far, lay, 0, lay.coarse + 1)
    base = bake(renderer, lay, 0)
    (h, w), size = base.shape[:2], fine[0].shape
    _assert_averaged(fine, np.pad(base, ((0, size[0] - h), (0, size[1] - w), (0, 0))))
    block = farfield.FINE_BLOCK
    texels = np.kron(covered, np.ones((1 << lay.shift, 1 << lay.shift), bool))
    listed = fine[0][:h, :w]
    assert not listed[~texels].any() and listed[texels].any() and not fine[0][h:].any() and not fine[0][:, w:].any()
    for by, bx in zip(*np.nonzero(sc.grid.count.reshape(ny, nx)[::block >> lay.shift, ::block >> lay.shift])):
        run = farfield.baked_levels(renderer._far, lay, 0, lay.coarse + 1, (bx * block, by * block, block, block))
        for k, (got, want) in enumerate(zip(fine, run)):
            side = block >> k
            assert np.array_equal(got[by * side:(by + 1) * side, bx * side:(bx + 1) * side], want)
    renderer.release()


def test_the_coarse_pyramid_is_the_averaged_bake_and_near_the_fine_average(stripes):
    """The coarse pyramid's texture holds its first level's bake and 2 x 2
    averages above it (in linear light, to the 8-bit encoding's rounding);
    and its first level, baked with a footprint of its own texel, is close
    to the average of the base's texels under it: the trace's box filter at
    that size loses little."""
    sc, renderer = stripes
    lay = renderer.far_field()
    texture = renderer._far._coarse
    levels = [np.frombuffer(texture.read(level=k), np.uint8).reshape((texture.height >> k, texture.width >> k, 4))
              for k in range(farfield.LEVELS - lay.coarse + 1)]
    coarse = bake(renderer, lay, lay.coarse)
    h, w = coarse.shape[:2]
    _assert_averaged(levels, np.pad(coarse, ((0, levels[0].shape[0] - h), (0, levels[0].shape[1] - w), (0, 0))))
    # Over the padded level, as the texture holds it (the padding holds nothing in both).
    n, (ph, pw) = 1 << lay.coarse, levels[0].shape[:2]
    base = bake(renderer, lay)
    fine = np.pad(base, ((0, ph * n - base.shape[0]), (0, pw * n - base.shape[1]), (0, 0)))
    fine = fine.reshape(ph, n, pw, n, 4).mean(axis=(1, 3))
    error = np.abs(np.pad(coarse, ((0, ph - h), (0, pw - w), (0, 0)))[..., :3] - fine[..., :3])
    assert error.mean() < 2e-3 and np.percentile(error, 99) < 0.03


def test_over_bare_ground_the_far_field_is_the_ground_and_leaving_its_taps_out_changes_nothing(ctx, monkeypatch):
    """Low over the empty middle, looking across it: the pyramid holds
    nothing there, so the far field is the pixel's own ground (as the trace's,
    to rounding), and the frame plan, which leaves the taps out of squares
    that can reach no listed block, gives the picture of taps everywhere."""
    sc = build.from_map(mapfile.from_dict(GAP, "gap"), cell_size=4.0)
    renderer = gpu.Tracer(ctx, sc.table, sc.grid)
    cam = Camera(eye=(210.0, -60.0, 4.0), look_at=(210.0, 10.0, 0.0), fov=20)
    size = (96, 54)
    plan = gpu.plan_of(renderer, cam, *size, "smooth", renderer.far_field())
    assert any(r.far for r in plan.rects) and not all(r.far for r in plan.rects if r.kind != visibility.SKY)
    planned = renderer.render(cam, size, far_field=True).rgb
    plain = renderer.render(cam, size, far_field=False).rgb
    assert np.abs(planned - plain).max() < 1e-6
    monkeypatch.setattr(gpu, "plan_of",
                        lambda tracer, camera, width, height, mode="smooth", layout=None, samples=1, tiers=None:
                        visibility.Plan(rects=(visibility.Rect(0, 0, width, height, visibility.BASE,
                                                               True),)))
    assert np.array_equal(renderer.render(cam, size, far_field=True).rgb, planned)
    renderer.release()


LOW = [Camera(eye=(-40.0 + 1.1 * k, 0.0, 6.0), look_at=(300.0, 0.0, 0.0), fov=50) for k in range(5)]


def test_far_field_converges_to_the_footprint_average(stripes):
    """A low camera over stripes 3 m apart: against a 12 x 12 supersampled
    reference, the far field is closer than one ray per pixel and flickers
    no more than the reference does, as the camera creeps forward."""
    _, renderer = stripes
    size = (160, 90)
    srgb = lambda f: f.srgb8().astype(np.float64) / 255
    masks = [benchmark.far_half(c, size) for c in LOW]
    ref = [srgb(renderer.render(c, size, samples=12, far_field=False)) for c in LOW]
    plain = [srgb(renderer.render(c, size, far_field=False)) for c in LOW]
    far = [srgb(renderer.render(c, size, far_field=True)) for c in LOW]
    plain_flicker, ref_flicker, plain_error = sequence_metrics(plain, ref, masks)
    far_flicker, _, far_error = sequence_metrics(far, ref, masks)
    assert far_error < 0.02 and far_error < 0.5 * plain_error
    assert far_flicker <= 1.5 * ref_flicker < plain_flicker


# Grey lines on darker flat asphalt: dashed ones close side by side along x,
# solid ones across them; every pixel's truth lies between the two colours.
MARKED = {"format": contract.MAP_FORMAT, "background": "#3a3a3a",
          "polylines": [{"points": [[0, y], [600, y]], "width": 0.3, "dash": [3, 2], "color": "#c8c8c8"}
                        for y in (-15, -3, 0, 3, 15)]
          + [{"points": [[x, -40], [x, 40]], "width": 0.6, "color": "#c8c8c8", "cap": "butt"} for x in range(20, 600, 37)]}


def _below_the_horizon(eye_height, heading, pitch):
    """A camera 200 m before the marks' middle along heading (degrees),
    pitched down by pitch, its field of view ending half a degree under the horizon."""
    a, p = np.radians(heading), np.radians(pitch)
    x, y = 300.0 - 200.0 * np.cos(a), -200.0 * np.sin(a)
    return Camera(eye=(x, y, eye_height), look_at=(x + np.cos(a) * np.cos(p), y + np.sin(a) * np.cos(p),
                                                   eye_height - np.sin(p)), fov=2.0 * (pitch - 0.5))


@pytest.mark.parametrize("eye_height", [3.0, 12.0])
def test_the_default_never_draws_a_colour_the_map_lacks(ctx, eye_height):
    """Low cameras along, across and oblique to dashed lines, where a
    footprint's long side outgrows the lists and the correction along it
    takes over (finish): every pixel between the asphalt and the lines'
    colour, channel by channel (within the 8-bit rounding of the pyramid's
    texels).  Added to the trace unbounded, the taps' difference drew the
    dashes' neighbours up to 58 levels under the asphalt here."""
    sc = build.from_map(mapfile.from_dict(MARKED, "marked"))
    renderer = gpu.Tracer(ctx, sc.table, sc.grid)
    dark, light = 0x3a, 0xc8
    for heading in (0.0, 10.0, 30.0, 90.0):
        for pitch in (3.0, 12.0):
            pixels = renderer.render(_below_the_horizon(eye_height, heading, pitch), (240, 135),
                                     far_field=True).srgb8()[..., :3].astype(int)
            assert dark - 2 <= pixels.min() and pixels.max() <= light + 2, (heading, pitch)
    renderer.release()


# Views that read the fine window over different parts of the stripes.
FINE_VIEWS = [Camera(eye=(x, -20.0, 4.0), look_at=(x + 200.0, 10.0, 0.0), fov=40) for x in (-40.0, 150.0, 380.0)]


def test_a_frame_reads_the_fine_window_where_it_needs_it_as_if_the_map_were_all_baked(ctx, stripes, monkeypatch):
    """The fine blocks a frame bakes (visibility.fine_boxes) hold every tap
    that reads below the coarse pyramid: the picture is the one drawn with
    the whole map's fine levels resident."""
    sc, _ = stripes
    size = (200, 112)
    lazy = gpu.Tracer(ctx, sc.table, sc.grid)
    pictures = [lazy.render(cam, size, far_field=True).rgb for cam in FINE_VIEWS]
    assert 0 < lazy._far._shown.sum() < lazy._far._shown.size     # part of the map, not all of it
    lo, hi = sc.grid.origin - 1.0, sc.grid.origin + np.asarray(farfield.layout(sc.grid).size) * 2.0
    monkeypatch.setattr(visibility, "fine_boxes", lambda *args: (lo[None], hi[None]))
    whole = gpu.Tracer(ctx, sc.table, sc.grid)
    for cam, picture in zip(FINE_VIEWS, pictures):
        assert np.array_equal(whole.render(cam, size, far_field=True).rgb, picture)
    assert whole._far._shown.all()
    lazy.release()
    whole.release()


def test_blocks_that_list_nothing_are_left_empty_without_a_bake(ctx, monkeypatch):
    """Two patches of stripes 400 m apart and nothing between: the fine
    blocks over the gap list nothing (listed_blocks, against the cells they
    cover), the window holds them empty without a bake, and the pictures
    are the ones a window that bakes every block gives."""
    doc = {**STRIPES, "areas": [], "polylines": [{"points": [[x, -25], [x, 25]], "width": 0.6, "color": "#ffffff"}
                                                 for x in [*range(0, 60, 3), *range(460, 520, 3)]]}
    sc = build.from_map(mapfile.from_dict(doc, "patches"), cell_size=4.0)
    lay = farfield.layout(sc.grid)
    listed = farfield.listed_blocks(sc.grid, lay)
    nx, ny = sc.grid.shape
    cells = (sc.grid.count.reshape(ny, nx) > 0)
    side = farfield.FINE_BLOCK >> lay.shift          # cells per block side
    for by in range(lay.blocks[1]):
        for bx in range(lay.blocks[0]):
            assert listed[by + 1, bx + 1] == cells[by * side:(by + 1) * side, bx * side:(bx + 1) * side].any()
    assert not listed[0].any() and not listed[-1].any() and not listed[:, 0].any() and not listed[:, -1].any()
    assert 0 < listed.sum() < listed[1:-1, 1:-1].size
    views = [Camera(eye=(-30.0, -40.0, 6.0), look_at=(300.0, 0.0, 0.0), fov=40),
             Camera(eye=(560.0, 30.0, 5.0), look_at=(200.0, 0.0, 0.0), fov=50)]
    size = (200, 112)
    bakes = []
    monkeypatch.setattr(farfield, "baked_levels", lambda *args, _bake=farfield.baked_levels:
                        bakes.append(args) or _bake(*args))
    skipping = gpu.Tracer(ctx, sc.table, sc.grid)
    pictures = [skipping.render(cam, size, far_field=True).rgb for cam in views]
    skipped = len(bakes)
    bakes.clear()
    within = np.zeros_like(listed)
    within[1:-1, 1:-1] = True
    monkeypatch.setattr(farfield, "listed_blocks", lambda grid, lay: within)
    every = gpu.Tracer(ctx, sc.table, sc.grid)
    for cam, picture in zip(views, pictures):
        assert np.array_equal(every.render(cam, size, far_field=True).rgb, picture)
    assert len(bakes) > skipped      # the coarse pyramid's bake, and the fine blocks that list something
    skipping.release()
    every.release()


@pytest.mark.parametrize("max_blocks", [4, farfield.WINDOW_MAX_BLOCKS])
def test_a_picture_does_not_depend_on_what_was_drawn_before(ctx, stripes, monkeypatch, max_blocks):
    """Views in turn, back and forth, through a window that grows, wraps and
    (at 4 blocks a side, less than a view needs) evicts blocks and leaves
    some to the coarse pyramid: each view's picture is the one a renderer
    that draws nothing else gives."""
    sc, _ = stripes
    monkeypatch.setattr(farfield, "WINDOW_MAX_BLOCKS", max_blocks)
    size = (200, 112)
    alone = []
    for cam in FINE_VIEWS:
        fresh = gpu.Tracer(ctx, sc.table, sc.grid)
        alone.append(fresh.render(cam, size, far_field=True).rgb)
        fresh.release()
    shared = gpu.Tracer(ctx, sc.table, sc.grid)
    for k in (0, 2, 1, 0, 2):
        assert np.array_equal(shared.render(FINE_VIEWS[k], size, far_field=True).rgb, alone[k])
    assert max(shared._far._window.blocks) <= max_blocks
    shared.release()


def test_far_field_leaves_near_pixels_and_paper_mode_alone(stripes):
    _, renderer = stripes
    near = Camera(eye=(100, 0, 20), look_at=(100, 0, 0), up=(0, 1, 0), fov=40)
    assert np.array_equal(renderer.render(near, (96, 64), far_field=True).rgb, renderer.render(near, (96, 64), far_field=False).rgb)
    cam = LOW[0]
    assert np.array_equal(renderer.render(cam, (96, 64), mode="paper", far_field=True).rgb,
                          renderer.render(cam, (96, 64), mode="paper", far_field=False).rgb)


def test_a_grid_too_large_renders_without_the_far_field(ctx, stripes, monkeypatch):
    sc, _ = stripes
    monkeypatch.setattr(farfield, "MAX_SIDE_TEXELS", 64)
    renderer = gpu.Tracer(ctx, sc.table, sc.grid)
    assert renderer.far_field() is None
    cam = LOW[0]
    assert np.array_equal(renderer.render(cam, (64, 36), far_field=True).rgb, renderer.render(cam, (64, 36), far_field=False).rgb)
