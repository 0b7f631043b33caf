"""Golden images: renders compared with tests/golden/*.png within tolerances.

``pytest --regen-golden`` rewrites them; a failure writes the actual image and
a diff picture (differences in red, amplified) to tests/out/.
"""

import numpy as np
import pytest

from aerotrace import contract
from aerotrace import gpu
from aerotrace import camera
from aerotrace.scene import build
from aerotrace.output import image
from aerotrace.bench import figures
from aerotrace.camera import Camera
from helpers import FIXTURES, check_golden, load_png

@pytest.fixture(scope="module")
def demo():
    return build.load(FIXTURES / "demo.json")


@pytest.fixture(scope="module")
def aerodrome():
    return build.load()


@pytest.mark.parametrize("mode", contract.MODES)
@pytest.mark.parametrize("view", ["approach", "threshold", "apron"])
def test_bundled_aerodrome(ctx, aerodrome, regen_golden, view, mode):
    from aerotrace.camera import top_down
    cams = {"approach": Camera(**aerodrome.map.camera),
            "threshold": top_down((-1805, 1470), (-1705, 1530)),
            "apron": Camera(eye=(-300, 200, 45), look_at=(-200, 330, 0))}
    frame = gpu.Tracer(ctx, aerodrome.table, aerodrome.grid).render(cams[view], (480, 270), mode=mode, far_field=False)
    check_golden(f"aerodrome_{view}_{mode}", frame.srgb8(), regen_golden)


def test_bundled_aerodrome_far_field(ctx, aerodrome, regen_golden):
    """The default view as `render` draws it: with the far-field pyramid."""
    frame = gpu.Tracer(ctx, aerodrome.table, aerodrome.grid).render(Camera(**aerodrome.map.camera), (480, 270),
                                                                      far_field=True)
    check_golden("aerodrome_approach_far_field", frame.srgb8(), regen_golden)


def demo_views(sc, size):
    lo, hi = sc.table.bounds()
    return {
        "default": camera.framing(lo, hi, aspect=size[0] / size[1]),
        "apron": Camera(eye=(520, -200, 40), look_at=(560, -300, 0)),
        "taxi": Camera(eye=(478, -60, 3.0), look_at=(480, -140, 0), fov=60),
    }


@pytest.mark.parametrize("mode", contract.MODES)
@pytest.mark.parametrize("view", ["default", "apron", "taxi"])
def test_demo_map(ctx, demo, regen_golden, view, mode):
    size = (480, 270)
    cam = demo_views(demo, size)[view]
    frame = gpu.Tracer(ctx, demo.table, demo.grid).render(cam, size, mode=mode, far_field=False)
    check_golden(f"demo_{view}_{mode}", frame.srgb8(), regen_golden)


def test_osmesa_matches_the_egl_golden(osmesa_ctx, demo, regen_golden):
    if regen_golden:
        pytest.skip("the EGL test writes this golden image")
    size = (480, 270)
    cam = demo_views(demo, size)["apron"]
    frame = gpu.Tracer(osmesa_ctx, demo.table, demo.grid).render(cam, size, mode="smooth", far_field=False)
    check_golden("demo_apron_smooth", frame.srgb8(), False)


def test_figures(ctx, tmp_path, regen_golden):
    written = list(figures.write_all(ctx, tmp_path, (300, 300)))
    assert sorted(p.name for p in written) == sorted(f"{f}_{m}.png" for f in figures.FIGURES for m in contract.MODES)
    for path in written:
        check_golden(path.stem, load_png(path), regen_golden)


def test_png_files_hold_the_pixels_given_rgb_and_rgba(tmp_path):
    """image.save_png's files, as another reader decodes them: the same pixels
    (RGB and RGBA, written in strips), first row first."""
    from PIL import Image
    rng = np.random.default_rng(7)
    for channels in (3, 4):
        pixels = rng.integers(0, 256, (image.STRIP_PIXELS // 300 + 5, 300, channels), dtype=np.uint8)
        image.save_png(tmp_path / f"{channels}.png", pixels, effort=1)
        assert np.array_equal(np.asarray(Image.open(tmp_path / f"{channels}.png")), pixels)


def test_the_check_fails_on_a_wrong_image(tmp_path):
    """The comparison itself: a changed picture fails and leaves its diff behind."""
    folders = {"golden": tmp_path, "out": tmp_path / "out"}
    base = np.zeros((20, 20, 3), np.uint8)
    image.save_png(tmp_path / "x.png", base)
    check_golden("x", base, False, **folders)
    changed = base.copy()
    changed[5:10, 5:10] = 200
    with pytest.raises(pytest.fail.Exception):
        check_golden("x", changed, False, **folders)
    assert (tmp_path / "out" / "x.diff.png").exists()


REAL_AIRPORTS = [("xplane", "LFPG.apt.dat"), ("xplane", "EDDM.apt.dat"), ("osm", "LFPG.overpass.json")]


@pytest.mark.parametrize("folder, name", REAL_AIRPORTS)
def test_real_airports(ctx, regen_golden, folder, name):
    """Real airports from ../shared/data: top-down on the busiest square
    kilometre and from the approach to the longest runway."""
    from aerotrace.camera import top_down
    from helpers import SHARED_DATA
    path = SHARED_DATA / folder / name
    if not path.exists():
        pytest.skip(f"{path} is absent (real aerodrome data lives beside the checkout)")
    sc = build.load(path)
    # The square kilometre with the most distinct lines in it.
    cell = np.floor((sc.table.p1 + sc.table.p2) / 2000.0)
    pairs = np.unique(np.c_[cell, sc.table.polyline], axis=0)
    cells, counts = np.unique(pairs[:, :2], axis=0, return_counts=True)
    busiest = cells[np.argmax(counts)] * 1000.0
    renderer = gpu.Tracer(ctx, sc.table, sc.grid)
    stem = f"{folder}_{name.split('.')[0]}"
    views = {"top": top_down(busiest, busiest + 1000.0), "approach": Camera(**sc.map.camera)}
    for view, cam in views.items():
        size = (400, 400) if view == "top" else (480, 270)
        frame = renderer.render(cam, size, samples=2, far_field=view == "approach")
        check_golden(f"{stem}_{view}", frame.srgb8(), regen_golden)
