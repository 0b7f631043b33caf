"""What of the map a camera's image can show, bounded on the CPU before a
frame is drawn, so that the frame leaves out what no pixel can need
(aerotrace.gpu.passes): in squares of the image where no pixel sees any
ground, all but a clear to the sky's colour; where none can be traced (the
camera sees no listed cell of the grid there, or the far field takes all it
sees), the base and trace passes; where the far field takes nothing, and in
frames where no tap can reach the map, the far field's taps.  A SIMD
software rasterizer runs such code for every pixel whether it is needed or
not (docs/performance.md); a scissored pass costs in proportion to its
pixels.

Every answer is a bound that holds for every pixel, never a sample of some
pixels: code is left out only where no pixel can need it, so the picture is
the same with and without the plan.
"""

import functools
import math
from dataclasses import dataclass

import numpy as np

from aerotrace.gpu import footprint
from aerotrace.contract import BOTH_TIERS, COARSE_TIER, FINE_TIER

SAFETY = 1e-3          # relative, for float32 on the GPU against float64 here
FINE_SAFETY = 0.25     # relative: a footprint's filter width across a square, below its corners' (fine_boxes)
TAP_CONE = math.radians(30.0) + 1e-3   # asin(1/2), and the same safety
TILE = 32              # pixels: the side of the squares whose rays are bounded together
# The far field's fine blocks (fine_boxes) are bounded over finer squares: a far square's box
# on the plane is large.  FINE_SQUARES of them along the image's longer side, of at least
# FINE_TILE pixels: about as many in any image, so the bounds cost a frame about the same.
FINE_TILE = 4
FINE_SQUARES = 80
# A lattice's squares by their corners (the last two axes: rows, columns).
CORNERS = [(..., slice(0, -1), slice(0, -1)), (..., slice(1, None), slice(0, -1)),
           (..., slice(0, -1), slice(1, None)), (..., slice(1, None), slice(1, None))]
SKY, GROUND, BASE = "sky", "ground", "base"    # what draws a rectangle of the image


@dataclass(frozen=True)
class Rect:
    """Pixels x0 .. x1 - 1 of rows y0 .. y1 - 1 (bottom-up) and what draws
    them: SKY (a clear to the sky's colour), GROUND (the ground pass) or BASE
    (the base pass, with the trace passes after it); far, with the far
    field's taps (some pixel may take part of the far field or of the
    correction along its footprint's long side); tier, which of the far
    field's tiers they read; floor, metres that every pixel's footprint is
    at least as long as (the ground's octaves no longer than that fade out
    at every pixel: fill.glsl FOOTPRINT_FLOOR)."""
    x0: int
    y0: int
    x1: int
    y1: int
    kind: str
    far: bool
    tier: int = BOTH_TIERS
    floor: float = 0.0


@dataclass(frozen=True)
class Plan:
    rects: tuple       # the image in rectangles, each pixel in one
    layers: tuple = None   # per occupancy layer, the box (x0, y0, x1, y1) of the BASE squares that may meet
                           # it, or None where none does (layers None: no occupancy, any may meet any)

    @property
    def trace_box(self):
        """(x0, y0, x1, y1) around the BASE rectangles, or None."""
        return _around([r for r in self.rects if r.kind == BASE])

    @property
    def corrected_box(self):
        """(x0, y0, x1, y1) around the BASE rectangles with the far field's
        taps (where a traced colour may take the correction along its
        footprint's long side: the later passes' corrected variants), or None."""
        return _around([r for r in self.rects if r.kind == BASE and r.far])


def _around(rects):
    """(x0, y0, x1, y1) around rectangles, or None for none."""
    if not rects:
        return None
    return (min(r.x0 for r in rects), min(r.y0 for r in rects), max(r.x1 for r in rects), max(r.y1 for r in rects))


class Occupancy:
    """What blocks of a grid list, as summed-area tables: whether a box of
    the plane can meet a block with each of some layers (for a frame, the
    trace classes of gpu.passes), in four lookups a layer; blocks keep them
    small for grids of millions of cells."""

    def __init__(self, layers, origin, side):
        """layers: (blocks down, blocks across, L) bool; the blocks' origin and side, metres."""
        nby, nbx, count = layers.shape
        # The tables flat, one of the layers and one of their union: a frame asks
        # both for boxes by the thousand, and one gather per corner is cheapest.
        table = np.zeros((nby + 1, nbx + 1, count), np.int64)
        table[1:, 1:] = layers.cumsum(axis=0).cumsum(axis=1)
        union = np.zeros((nby + 1, nbx + 1), np.int64)
        union[1:, 1:] = layers.any(axis=-1).cumsum(axis=0).cumsum(axis=1)
        self.table, self.union = table.reshape(-1, count), union.reshape(-1)
        self.origin, self.side, self.shape = np.asarray(origin, float), float(side), (nbx, nby)

    def any(self, lo, hi, union=False):
        """Per box (lo, hi: (..., 2) map coordinates), whether it meets a block
        of each layer: (..., L); union, of any layer: (...)."""
        first = np.clip(np.floor((lo - self.origin) / self.side), 0, self.shape).astype(np.int64)
        end = np.clip(np.floor((hi - self.origin) / self.side) + 1, 0, self.shape).astype(np.int64)
        row = self.shape[0] + 1
        y0, y1 = first[..., 1] * row, end[..., 1] * row
        t = self.union if union else self.table
        count = t[y1 + end[..., 0]] - t[y0 + end[..., 0]] - t[y1 + first[..., 0]] + t[y0 + first[..., 0]]
        box = (end[..., 0] > first[..., 0]) & (end[..., 1] > first[..., 1])
        return (count > 0) & (box if union else box[..., None])


def _cross(a, b):
    """The cross product of two 3-vectors, a tuple (numpy's is slow for one pair)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


# The frame's few corner rays and polygons in floats: numpy costs more per call
# than such arithmetic does.

def _corners(camera, width, height):
    """The image's corner rays in order around it, as tuples (Camera.rays:
    computed once per camera and size)."""
    dir00, ddx, ddy = (tuple(map(float, a)) for a in camera.rays(width, height))
    return [tuple(d + width * x * i + height * y * j for d, x, y in zip(dir00, ddx, ddy))
            for i, j in ((0, 0), (1, 0), (1, 1), (0, 1))]


def _dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def _lerp(p, q, t):
    return tuple(a + (b - a) * t for a, b in zip(p, q))


def _clip(polygon, side):
    """Sutherland-Hodgman: the part of a convex polygon where side(p) >= 0."""
    out = []
    for p, q in zip(polygon, polygon[1:] + polygon[:1]):
        sp, sq = side(p), side(q)
        if sp >= 0:
            out.append(p)
        if (sp >= 0) != (sq >= 0):
            out.append(_lerp(p, q, sp / (sp - sq)))
    return out


def visible_part(camera, width, height, lo, hi):
    """The part of the rectangle lo..hi of the plane z = 0 inside the image's
    frustum (the four planes through the eye and the image's edges), as a
    convex polygon of 3-D points (tuples); empty where the image shows none
    of it."""
    eye = tuple(map(float, camera.eye))
    corners = _corners(camera, width, height)
    inside = tuple(map(sum, zip(*corners)))
    (x0, y0), (x1, y1) = map(float, lo[:2]), map(float, hi[:2])
    polygon = [(x0, y0, 0.0), (x1, y0, 0.0), (x1, y1, 0.0), (x0, y1, 0.0)]
    for a, b in zip(corners, corners[1:] + corners[:1]):
        normal = _cross(a, b)
        if _dot(normal, inside) <= 0:
            normal = tuple(-c for c in normal)
        polygon = _clip(polygon, lambda p, normal=normal: _dot((p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]), normal))
        if not polygon:
            break
    return polygon


def _arc(directions):
    """(centre angle, half width) of the directions' arc (2-D tuples), or
    None where they are not all within less than a half turn of their mean."""
    mean = tuple(map(sum, zip(*directions)))
    along = [_dot(d, mean) for d in directions]
    if math.hypot(*mean) == 0.0 or min(along) <= 0.0:
        return None
    angles = [math.atan2(mean[0] * d[1] - mean[1] * d[0], a) for d, a in zip(directions, along)]
    centre = math.atan2(mean[1], mean[0]) + 0.5 * (min(angles) + max(angles))
    return centre, 0.5 * (max(angles) - min(angles))


def ground_directions(camera, width, height):
    """The horizontal directions from the eye of every hit point of the
    image, as an arc (centre, half width); None where they may go all round
    (the image shows the point below the eye), an empty list where no ray
    goes down.  The rays that go down are the cone of the corner rays below
    the horizon and the horizon crossings of the image's edges."""
    corners = _corners(camera, width, height)
    generators = []
    for a, b in zip(corners, corners[1:] + corners[:1]):
        if a[2] < 0.0:
            generators.append(a[:2])
        if (a[2] < 0.0) != (b[2] < 0.0):
            generators.append(_lerp(a, b, a[2] / (a[2] - b[2]))[:2])
    return _arc(generators) if generators else []


def taps_can_reach(camera, width, height, lo, hi):
    """Whether a far-field tap of some pixel can fall on the rectangle lo..hi
    of the plane.  farfield.glsl keeps a footprint's long side within the hit
    point's distance from below the eye, so a pixel's taps, and the box its
    test for the map spans, lie within half that distance of its hit point:
    within 30 degrees (asin 1/2) of its direction from the eye."""
    ex, ey = float(camera.eye[0]), float(camera.eye[1])
    (x0, y0), (x1, y1) = map(float, lo[:2]), map(float, hi[:2])
    if x0 <= ex <= x1 and y0 <= ey <= y1:
        return True
    seen = ground_directions(camera, width, height)
    if seen == []:
        return False
    rect = _arc([(x - ex, y - ey) for x in (x0, x1) for y in (y0, y1)])
    if seen is None or rect is None:
        return True
    apart = abs((seen[0] - rect[0] + math.pi) % (2.0 * math.pi) - math.pi)
    return apart <= seen[1] + rect[1] + TAP_CONE


def _squares(rays, eye, least_width, below, xs, ys):
    """Squares between lattice points (..., rows + 1, columns + 1) of
    pixel coordinates (rays: the camera's (dir00, ddx, ddy)): the boxes of those below the horizon that may be
    narrow, the mask of those across it, the points of their corners
    below it that may be narrow, and which squares have a corner that may
    be narrow."""
    # Each coordinate an array of its own, and the rays that meet the plane gathered.
    dir00, ddx, ddy = rays
    vx, vy, vz = (dir00[k] + xs * ddx[k] + ys * ddy[k] for k in range(3))
    down = vz < 0.0
    x, y, z = vx[down], vy[down], vz[down]
    t = eye[2] / -z
    side = lambda d: np.hypot(t * (d[0] - x * (d[2] / z)), t * (d[1] - y * (d[2] / z)))
    narrow = np.zeros_like(down)
    narrow[down] = least_width(side(ddx), side(ddy), np.hypot(x, y) * t) * (1.0 - FINE_SAFETY) < below
    hx, hy = np.zeros_like(vx), np.zeros_like(vy)
    hx[down], hy[down] = eye[0] + x * t, eye[1] + y * t
    a, b, c, d = CORNERS
    all_down = down[a] & down[b] & down[c] & down[d]
    across = (down[a] | down[b] | down[c] | down[d]) & ~all_down
    narrow_any = narrow[a] | narrow[b] | narrow[c] | narrow[d]
    keep = all_down & narrow_any
    corner_x, corner_y = [hx[e][keep] for e in CORNERS], [hy[e][keep] for e in CORNERS]
    least = lambda q: np.minimum(np.minimum(q[0], q[1]), np.minimum(q[2], q[3]))
    most = lambda q: np.maximum(np.maximum(q[0], q[1]), np.maximum(q[2], q[3]))
    boxes = (np.stack([least(corner_x), least(corner_y)], axis=-1),
             np.stack([most(corner_x), most(corner_y)], axis=-1))
    near = [across & narrow[e] for e in CORNERS]
    near_across = np.stack([np.concatenate([hx[e][m] for e, m in zip(CORNERS, near)]),
                            np.concatenate([hy[e][m] for e, m in zip(CORNERS, near)])], axis=-1)
    return boxes, across, near_across, narrow_any


def fine_boxes(camera, width, height, below, reach, least_width, region=None):
    """Boxes of the plane, (lo, hi) arrays (K, 2), where some pixel of the
    image (or of its region (x0, y0, x1, y1)) has a far-field filter that may
    be narrower than `below` metres (it reads the far field's fine window:
    gpu/farfield.py), grown by `reach`: one per square (FINE_SQUARES along
    the image's longer side, at least FINE_TILE pixels) below the horizon,
    then the same for the quarter squares of those across it, and the
    corners below the horizon of the quarters still across it.  least_width(lx, ly, dist) bounds the
    filter's width from below at rays; a square's is the least at its
    corners, less FINE_SAFETY (it changes slowly across a square, and grows
    towards the horizon; a block this misses reads the coarse pyramid
    instead, never nothing)."""
    tile = max(FINE_TILE, -(-max(width, height) // FINE_SQUARES))
    squares = functools.partial(_squares, camera.rays(width, height), np.asarray(camera.eye, float), least_width,
                                below)
    # The squares' corners, shared: pixel edges every `tile` pixels.
    x0, y0, x1, y1 = region or (0, 0, width, height)
    xs = np.minimum(np.arange(x0, x1 + tile, tile), x1).astype(float)
    ys = np.minimum(np.arange(y0, y1 + tile, tile), y1).astype(float)
    (lo, hi), across, _, narrow_corner = squares(*np.meshgrid(xs, ys))
    # Squares across the horizon with a narrow corner below it (the filter widens
    # towards the horizon), by quarters (their corners above it hit nothing).
    rows, cols = np.nonzero(across & narrow_corner)
    if not len(rows):      # (no horizon in the image, or none narrow next to it)
        return lo - reach, hi + reach
    quarters = np.linspace(0.0, 1.0, 5)
    x0, y0 = xs[cols], ys[rows]
    qx = x0[:, None, None] + (xs[cols + 1] - x0)[:, None, None] * quarters[None, None, :]
    qy = y0[:, None, None] + (ys[rows + 1] - y0)[:, None, None] * quarters[None, :, None]
    (qlo, qhi), _, points, _ = squares(*np.broadcast_arrays(qx, qy))
    return (np.concatenate([lo, qlo, points]) - reach, np.concatenate([hi, qhi, points]) + reach)


def _corner_rays(dir00, ddx, ddy, width, height):
    """Each coordinate of the rays through the corner pixel centres of every
    TILE x TILE square, an array (4, ny, nx) of its own: corners (x0, y0),
    (x1, y0), (x0, y1), (x1, y1) of each square."""
    first_x, first_y = np.arange(0, width, TILE), np.arange(0, height, TILE)
    xs = np.stack([first_x + 0.5, np.minimum(first_x + TILE, width) - 0.5])       # (2, nx) pixel centres
    ys = np.stack([first_y + 0.5, np.minimum(first_y + TILE, height) - 0.5])      # (2, ny)
    gx, gy = xs[None, :, None, :], ys[:, None, :, None]
    return tuple((dir00[k] + gx * ddx[k] + gy * ddy[k]).reshape(4, len(first_y), len(first_x)) for k in range(3))


def tile_bounds(camera, width, height):
    """Per square of TILE x TILE pixels (an array of tile rows, bottom-up, by
    tile columns), bounds over its pixel centres' rays v (pixel.glsl's
    pixel_of): hits, some ray goes down; below, all do; least, the square
    root of the footprint's area at least; longest, its long side at least,
    and most, at most; lo and hi, the box of the hit points where below (the
    corner rays' hits: the square's hit points are their convex hull).

    The footprint's sides jx, jy span a parallelogram of area
    t^2 |det(ddx, ddy, v)| / |v_z| (the pixel's solid angle times the
    squared distance, over the cosine of incidence), det(ddx, ddy, v) =
    det(ddx, ddy, dir00) = K for every ray, and t = h / |v_z|: sqrt(area) =
    h sqrt(K) / |v_z|^1.5, least at the steepest ray; it bounds the long
    side from below, and area / long side the short one.  Each side is
    t |d_xy - v_xy d_z / v_z| <= t (|d_xy| + |v_xy| |d_z| / |v_z|), most at
    the shallowest ray (inf unless all go down), and at least
    t (|v_xy| |d_z| / |v_z| - |d_xy|): t and 1 / |v_z| least at the steepest
    ray, |v_xy| at least its component along the square's mean direction,
    which is affine in the pixel, so least at a corner.  The long side is at
    least either side and sqrt(area)."""
    dir00, ddx, ddy = camera.rays(width, height)
    eye = np.asarray(camera.eye, float)
    vx, vy, vz = _corner_rays(dir00, ddx, ddy, width, height)
    lowest, highest = vz.min(axis=0), vz.max(axis=0)
    hits, below = lowest < 0.0, highest < 0.0
    k = abs(float(_dot(_cross(ddx, ddy), dir00)))
    with np.errstate(divide="ignore", invalid="ignore"):
        steep = np.where(hits, -lowest, np.nan)
        least = np.where(hits, eye[2] * math.sqrt(k) / steep ** 1.5, np.inf)
        shallow = np.where(below, -highest, 1.0)
        reach = np.hypot(vx, vy).max(axis=0)
        step_xy = max(np.hypot(*ddx[:2]), np.hypot(*ddy[:2]))
        step_z = max(abs(ddx[2]), abs(ddy[2]))
        most = np.where(below, eye[2] / shallow * (step_xy + reach * step_z / shallow), np.inf)
        t = eye[2] / np.where(below, -vz, 1.0)            # the corner rays' distances to the plane
        hx, hy = eye[0] + vx * t, eye[1] + vy * t
        mx, my = vx.sum(axis=0), vy.sum(axis=0)
        norm = np.maximum(np.hypot(mx, my), 1e-300)
        mx, my = mx / norm, my / norm
        across = np.maximum((vx * mx + vy * my).min(axis=0), 0.0)   # |v_xy| at least
        side = lambda d: np.maximum(across * abs(d[2]) / steep - np.hypot(*d[:2]), 0.0) * eye[2] / steep
        longest = np.where(hits, np.maximum(least, np.maximum(side(ddx), side(ddy))), np.inf)
    return {"hits": hits, "below": below, "least": least, "longest": longest, "most": most, "lowest": lowest,
            "lo": np.stack([hx.min(axis=0), hy.min(axis=0)], axis=-1),
            "hi": np.stack([hx.max(axis=0), hy.max(axis=0)], axis=-1)}


def sky_above(camera, width, height, paper):
    """The least ray z of a pixel with any ground in it, with float32's
    rounding on the GPU: pixel.glsl's pixel_of gives a pixel ground
    clamp(0.5 - v_z / spread) (smooth) or v_z < 0 (paper)."""
    dir00, ddx, ddy = camera.rays(width, height)
    scale = 1e-5 * (abs(dir00[2]) + width * abs(ddx[2]) + height * abs(ddy[2]))
    spread = max(abs(ddx[2]) + abs(ddy[2]), 1e-12)
    return (0.0 if paper else 0.5 * spread * (1.0 + SAFETY)) + scale


def _rects(kind, far, tier, floor):
    """Tiles of equal (kind, far, tier, floor) merged: runs along each tile
    row, then equal runs of consecutive rows, as (column, row, end column,
    end row, kind, far, tier, floor)."""
    levels, level = np.unique(floor, return_inverse=True)
    code = ((((kind == GROUND) + 2 * (kind == BASE)) * 2 + far) * 3 + tier) * len(levels) + level.reshape(floor.shape)
    rows, cols = code.shape
    change = np.ones(code.shape, bool)
    change[:, 1:] = code[:, 1:] != code[:, :-1]
    # Every run's start (row-major), and what its tiles hold, in one pass.
    run_rows, run_starts = (a.tolist() for a in np.nonzero(change))
    held = list(zip(kind[change].tolist(), far[change].tolist(), tier[change].tolist(), floor[change].tolist()))
    out, open_runs, k = [], {}, 0
    for row in range(rows):
        current = {}
        while k < len(run_rows) and run_rows[k] == row:
            c1 = run_starts[k + 1] if k + 1 < len(run_rows) and run_rows[k + 1] == row else cols
            key = (run_starts[k], c1, *held[k])
            current[key] = open_runs.pop(key, row)
            k += 1
        out += [(c0, r0, c1, row, *rest) for (c0, c1, *rest), r0 in open_runs.items()]
        open_runs = current
    return out + [(c0, r0, c1, rows, *rest) for (c0, c1, *rest), r0 in open_runs.items()]


def plan(camera, width, height, grid_box, aa_margin, far_box=None, occupancy=None, paper=False, far_texel=0.0,
         far_scale=1.0, tiers=None, waves=()):
    """The image of width x height pixels in rectangles (Plan), square by
    square: BASE where some pixel may hit a listed cell of the grid (the
    rectangle grid_box = (lo, hi); occupancy, an Occupancy whose layers
    together hold every listed block, says which boxes can list anything) that the far field (on where far_box,
    its pyramid's rectangle, is given) may not take all of; SKY where no
    pixel has any ground; GROUND elsewhere.  far: some pixel may take part of
    the far field or of the correction along its footprint's long side, in a
    frame where some tap can fall on far_box, in a square whose taps can
    reach a listed block (elsewhere the pyramid is empty, and the pixel's
    ground is the far field's colour: gpu/farfield.py; far_texel, the
    pyramid's base texel).  far_scale: the picture's pixel side over a
    sample's, by which the far field's weights scale the footprints
    (farfield.glsl far_weight).  tiers: (below, settle), for the far field's
    tiers in a frame with taps: a square reads the fine window alone where
    every pixel's filter is narrower than `below` metres (no wider than its
    long side, at most `most`); settle(lo, hi, region) makes the frame's fine
    blocks those squares' boxes (lo, hi) and what the pixels of the image's
    region (x0, y0, x1, y1) around the squares with taps need, and returns
    resident(lo, hi), whether boxes meet them; a square reads the coarse
    pyramid alone where its hit points meet none (farfield.glsl far_lod reads
    the fine window at the frame's blocks alone), either tier elsewhere.  The
    plan's layers: the box of the BASE squares that meet each of the
    occupancy's layers (its trace pass is drawn over that box alone).
    waves: the wavelengths of the ground's octaves; a square's floor is the
    longest of them that every pixel's footprint is at least as long as, 0
    where none."""
    lo, hi = (np.asarray(a, float) for a in grid_box)
    sees_grid = bool(visible_part(camera, width, height, lo, hi))
    taps = far_box is not None and bool(taps_can_reach(camera, width, height, *far_box))
    tiles = tile_bounds(camera, width, height)
    on_grid = np.all(tiles["hi"] >= lo, axis=-1) & np.all(tiles["lo"] < hi, axis=-1)
    layers = None
    if occupancy is not None:      # a square that is not all below the horizon may meet any
        layers = occupancy.any(tiles["lo"], tiles["hi"]) | ~tiles["below"][..., None]
        on_grid &= layers.any(axis=-1)
    traced = sees_grid & tiles["hits"] & (~tiles["below"] | on_grid)
    all_far, far = _far_squares(tiles, taps, aa_margin, far_scale, far_texel, occupancy)
    if far_box is not None:
        traced &= ~all_far
    sky = tiles["lowest"] >= sky_above(camera, width, height, paper)
    kind = np.where(traced, BASE, np.where(sky, SKY, GROUND))
    tier = np.full(kind.shape, BOTH_TIERS) if tiers is None else _tiers(tiles, far, tiers, width, height)
    floor = _floors(tiles["longest"], waves, kind != SKY)
    rects = [Rect(c0 * TILE, r0 * TILE, min(c1 * TILE, width), min(r1 * TILE, height), str(k), f, t, w)
             for c0, r0, c1, r1, k, f, t, w in _rects(kind, far, tier, floor)]
    met = None if layers is None else _boxes((kind == BASE)[..., None] & layers, width, height)
    return Plan(rects=tuple(sorted(rects, key=lambda r: (r.y0, r.x0))), layers=met)


def _floors(longest, waves, drawn):
    """Per square drawn, the longest of the waves that every pixel's
    footprint (its long side at least `longest`, less float32's rounding)
    is at least as long as, 0 where none; 0 where not drawn, so those merge
    with any."""
    waves = np.sort(np.asarray(waves, float))
    count = np.searchsorted(waves, np.where(drawn, longest, 0.0) * (1.0 - SAFETY), side="right")
    return np.concatenate([[0.0], waves])[count]


def _far_squares(tiles, taps, aa_margin, far_scale, far_texel, occupancy):
    """(all_far, far) per square: whether the far field takes all of every
    pixel, and whether some pixel takes the far field's taps (plan)."""
    # The far field takes all of a pixel whose footprint's short side is at least FAR_ALL
    # aa_margin (the short side is at least area / long side); the correction along the
    # long side takes part of a pixel it does not take all of, whose long side is more than
    # ALONG_FROM aa_margin; the far field part of one whose short side, so its long side,
    # is more than FAR_FROM aa_margin.
    with np.errstate(invalid="ignore"):
        all_far = far_scale * tiles["least"] ** 2 / tiles["most"] >= footprint.FAR_ALL * aa_margin * (1.0 + SAFETY)
    longer = lambda factor: taps & tiles["hits"] & (far_scale * tiles["most"] > factor * aa_margin * (1.0 - SAFETY))
    far = longer(footprint.FAR_FROM) | (longer(footprint.ALONG_FROM) & ~all_far)
    if occupancy is not None:
        # A tap lies within half the long side of its pixel's hit point and reads
        # texels within 1.5 of its level's, no larger than the filter's width (at
        # most the long side), or of the base's: within 2 most + 1.5 far_texel.
        with np.errstate(invalid="ignore"):
            reach = (2.0 * tiles["most"] + 1.5 * far_texel) * (1.0 + SAFETY)
        bounded = tiles["below"] & np.isfinite(reach)
        r = np.where(bounded, reach, 0.0)[..., None]
        far &= ~bounded | occupancy.any(tiles["lo"] - r, tiles["hi"] + r, union=True)
    return all_far, far


def _tiers(tiles, far, tiers, width, height):
    """Per square, the far field's tiers its taps read (plan's tiers)."""
    below, settle = tiers
    fine = far & tiles["below"] & (tiles["most"] * (1.0 + SAFETY) < below)
    resident = settle(tiles["lo"][fine], tiles["hi"][fine], _box(far, width, height))
    margin = SAFETY * (1.0 + np.abs(tiles["lo"]) + np.abs(tiles["hi"]))
    coarse = tiles["below"] & ~resident(tiles["lo"] - margin, tiles["hi"] + margin)
    return np.where(fine, FINE_TIER, np.where(far & coarse, COARSE_TIER, BOTH_TIERS))


def _boxes(squares, width, height):
    """The pixels' box (x0, y0, x1, y1) around each layer of a mask of
    squares (rows, columns, L), or None where it holds none, as a tuple."""
    rows, cols = squares.any(axis=1), squares.any(axis=0)      # (rows, L), (columns, L)
    first_row, last_row = rows.argmax(axis=0), len(rows) - 1 - rows[::-1].argmax(axis=0)
    first_col, last_col = cols.argmax(axis=0), len(cols) - 1 - cols[::-1].argmax(axis=0)
    return tuple((int(c0) * TILE, int(r0) * TILE, min(int(c1 + 1) * TILE, width), min(int(r1 + 1) * TILE, height))
                 if any_ else None
                 for any_, r0, r1, c0, c1 in zip(rows.any(axis=0).tolist(), first_row, last_row, first_col, last_col))


def _box(squares, width, height):
    """The pixels' box (x0, y0, x1, y1) around a mask of squares, or None."""
    return _boxes(squares[..., None], width, height)[0]
