"""The paper's figures, rendered by the project (method.md, "The paper's figures").

Fig. 1: the closed nine-point polyline, straight, in its 4 x 4 grid of domains
of side 3 over [-2, 10]^2, with list1 (domain corners) and segment numbers.
Fig. 3: an ellipse (a = 4, b = 2) from six points and their normals, over the
true ellipse (red) and the six chords (grey).
Fig. 4: the interpolating curve through the nine points of Fig. 1.
"""


import numpy as np
from PIL import Image, ImageDraw, ImageFont

from aerotrace import data
from aerotrace import contract
from aerotrace import gpu
from aerotrace.output import image
from aerotrace.map import mapfile
from aerotrace.scene import build
from aerotrace.color import parse_hex
from aerotrace.camera import top_down

FIGURES = ("fig1", "fig3", "fig4")
FIG1_BOUNDS = ((-2.0, -2.0), (10.0, 10.0))
FIG1_CELL = 3.0
ELLIPSE = (4.0, 2.0)
CHORD_COLOR = "#8a8f98"
TRUE_COLOR = "#e04040"


def _with_polylines(map_, under=(), over=()):
    """The map with extra polylines drawn below and above its own."""
    return mapfile.Map(name=map_.name, background=map_.background, sky=map_.sky, source=map_.source,
                       polylines=tuple(under) + map_.polylines + tuple(over))


def _line(points, width, color, closed=True, normals=None, corner_angle=None):
    if normals is not None:
        normals = np.stack([normals, normals], axis=1)     # (arriving, leaving), the same at every vertex
    return mapfile.Polyline(points=np.asarray(points, float), normals=normals, closed=closed, width=width,
                            color=parse_hex(color), cap="round", corner_angle=corner_angle)


# The figures show the method on the segments as given (tolerance 0): their
# polylines are the paper's examples, and the true ellipse's 720 points are the
# reference the interpolated curve is drawn against.
AS_GIVEN = 0.0


def fig1_scene():
    return build.from_map(mapfile.load(data.path("fig1.json")), corner_angle=0.0,
                          cell_size=FIG1_CELL, bounds=FIG1_BOUNDS, tolerance=AS_GIVEN)


def fig3_scene():
    m = mapfile.load(data.path("fig3.json"))
    a, b = ELLIPSE
    th = np.linspace(0, 2 * np.pi, 720, endpoint=False)
    true = np.stack([a * np.cos(th), b * np.sin(th)], axis=1)
    normals = np.stack([np.cos(th) / a, np.sin(th) / b], axis=1)
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    chords = _line(m.polylines[0].points, 0.02, CHORD_COLOR, corner_angle=0.0)
    # Domains of 0.5 m: the dense true curve (720 points) stays a few dozen segments a domain.
    return build.from_map(_with_polylines(m, under=[chords], over=[_line(true, 0.02, TRUE_COLOR, normals=normals)]),
                          cell_size=0.5, tolerance=AS_GIVEN)


def fig4_scene():
    m = mapfile.load(data.path("fig1.json"))
    straight = _line(m.polylines[0].points, 0.03, CHORD_COLOR, corner_angle=0.0)
    return build.from_map(_with_polylines(m, under=[straight]), corner_angle=180.0,
                          cell_size=FIG1_CELL, bounds=FIG1_BOUNDS, tolerance=AS_GIVEN)


def _annotate_fig1(pixels, sc, cam):
    """list1 labels at each domain's lower-left corner, segment numbers beside
    each chord (outside the ring)."""
    img = Image.fromarray(pixels)
    draw = ImageDraw.Draw(img)
    w, h = img.size
    font = ImageFont.load_default(size=max(12, w // 45))
    grid = sc.grid
    corners = [grid.origin + np.array([i, j]) * grid.cell_size
               for j in range(grid.shape[1]) for i in range(grid.shape[0])]
    for corner, px in zip(corners, cam.project(np.array(corners), w, h)):
        draw.text((px[0] + 4, px[1] - 4), f"{corner[0]:g},{corner[1]:g}", font=font, fill=(190, 200, 215), anchor="lb")
    t = sc.table
    mid = (t.p1 + t.p2) / 2
    # The ring runs counter-clockwise, so its outside is to the right (-v).
    label_at = mid - 0.55 * (t.v1 + t.v2) / 2
    for k, px in enumerate(cam.project(label_at, w, h)):
        draw.text(tuple(px), str(k + 1), font=font, fill=(255, 235, 150), anchor="mm")
    return np.asarray(img)


def write_all(ctx, folder, size, samples=1, replace=False):
    """Render every figure in both modes into folder (over earlier ones with
    replace); yields the paths written."""
    builders = {"fig1": (fig1_scene, FIG1_BOUNDS, True),
                "fig3": (fig3_scene, ((-4.5, -2.5), (4.5, 2.5)), False),
                "fig4": (fig4_scene, FIG1_BOUNDS, True)}
    for name in FIGURES:
        build, (lo, hi), show_grid = builders[name]
        sc = build()
        cam = top_down(lo, hi)
        renderer = gpu.Tracer(ctx, sc.table, sc.grid)
        for mode in contract.MODES:
            pixels = renderer.render(cam, size, mode=mode, samples=samples, show_grid=show_grid, far_field=False).srgb8()
            if name == "fig1":
                pixels = _annotate_fig1(pixels, sc, cam)
            path = folder / f"{name}_{mode}.png"
            image.save_png(path, pixels, replace=replace)
            yield path
        renderer.release()
