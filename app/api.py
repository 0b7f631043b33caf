"""The Python API, for scripts and notebooks: load a scene, render it from a
camera into a numpy image, or keep a renderer for many frames.  Every fault
raises ``aerotrace.Error`` with the message the command line prints."""

import numpy as np

from aerotrace import context, gpu
from aerotrace import scene as scene_mod
from aerotrace.color import to_srgb8
from aerotrace.errors import UserError as Error
from aerotrace.polylines import DEFAULT_CORNER_ANGLE, check_corner_angle

MAX_SAMPLES = 16
MAX_SIDE = 65536           # pixels a side of an image


def load(source=None, *, airport=None, corner_angle=DEFAULT_CORNER_ANGLE, cell_size=None):
    """A scene from any source ``aerotrace render`` reads: a map file, an
    apt.dat file (``airport`` picks the airport in it), OpenStreetMap data,
    an airport of the world by ICAO code (``airport`` alone; needs
    bluesky-navdata), or the bundled aerodrome when neither is given."""
    check_corner_angle(corner_angle)
    if cell_size is not None and not cell_size > 0:
        raise Error(f"cell_size must be positive, got {cell_size!r}")
    return scene_mod.load(None if source is None else str(source), airport, corner_angle=corner_angle,
                          cell_size=cell_size)


def check_size(size):
    """(width, height) of an image: whole numbers from 1 to MAX_SIDE."""
    try:
        width, height = (int(v) for v in size)
    except (TypeError, ValueError):
        raise Error(f"size must be (width, height), got {size!r}") from None
    if not (1 <= width <= MAX_SIDE and 1 <= height <= MAX_SIDE):
        raise Error(f"width and height must be 1 to {MAX_SIDE}, got {width}x{height}")
    return width, height


def check_samples(samples):
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or not 1 <= samples <= MAX_SAMPLES:
        raise Error(f"samples must be a whole number from 1 to {MAX_SAMPLES}, got {samples!r}")
    return int(samples)


def check_mode(mode):
    if mode not in gpu.MODES:
        raise Error(f"mode must be one of {', '.join(gpu.MODES)}, got {mode!r}")
    return mode


class Renderer:
    """A scene on its own headless GL context (``backend`` "egl" or
    "osmesa"), for many frames; close it (or use it in a ``with`` block)
    to free the GPU memory."""

    def __init__(self, scene, backend="egl"):
        self.scene = scene if isinstance(scene, scene_mod.Scene) else load(scene)
        self.ctx = context.create(backend)
        self._gpu = gpu.Renderer(self.ctx, self.scene.table, self.scene.grid)

    def render(self, camera=None, *, size=(1280, 720), mode="smooth", samples=1, far_field=True):
        """The image as a (height, width, 3) uint8 array, sRGB, top row first;
        the map's default view when camera is None.  samples N traces N x N
        rays per pixel; far_field (smooth mode) blends in the far-field
        pyramid where a pixel spans metres of the plane."""
        width, height = check_size(size)
        camera = (camera or self.scene.default_camera(width / height)).validate()
        strips = self._gpu.strips(camera, (width, height), check_mode(mode), check_samples(samples),
                                  far_field=bool(far_field))
        return np.concatenate([to_srgb8(rgb) for rgb, _ in strips])

    def close(self):
        self._gpu.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def render(scene_or_source=None, camera=None, *, size=(1280, 720), mode="smooth", samples=1, far_field=True,
           backend="egl"):
    """One image of a scene (or of any source ``load`` takes; None: the
    bundled aerodrome), as ``Renderer.render`` gives it."""
    scene = scene_or_source if isinstance(scene_or_source, scene_mod.Scene) else load(scene_or_source)
    with Renderer(scene, backend) as renderer:
        return renderer.render(camera, size=size, mode=mode, samples=samples, far_field=far_field)
