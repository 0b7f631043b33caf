"""The classification description: the paper's domain grid (list1 / list2).

The plane is covered by square cells of side ``cell_size`` from ``origin``;
``list1`` is the cell's integer coordinates (its lower-left corner is
origin + (i, j) * cell_size), ``list2`` the segments listed for it: the
``count[c]`` entries of ``index`` from ``offset[c]``, in segment order (the
draw order), for cell c = j * nx + i.

method.md, Note on step 1: a cell lists every segment whose *curve band* can
touch it, not only those whose chord crosses it.  The band of a segment lies
within ``reach`` of its chord: the curve's bulge off the chord, plus the
half-width plus the anti-aliasing margin (times sqrt 2 for square caps).
"""

from dataclasses import dataclass

import numpy as np

from app import geometry
from app.segments import CAPS

CAP_SQUARE = CAPS["square"]

# Metres beyond the band that the smooth mode's anti-aliasing may reach: the
# shader clamps a pixel's footprint to twice this, so no fringe crosses into a
# cell that does not list its segment.
DEFAULT_AA_MARGIN = 0.5
# Colour and opacity of the domain borders when they are drawn (Fig. 1, grid view).
GRID_COLOR = (1.0, 1.0, 1.0, 0.6)


@dataclass(frozen=True)
class DomainGrid:
    origin: np.ndarray      # (2,) float64, lower-left corner of cell (0, 0)
    cell_size: float
    shape: tuple            # (nx, ny)
    offset: np.ndarray      # (nx * ny,) uint32 into index
    count: np.ndarray       # (nx * ny,) uint32
    index: np.ndarray       # (M,) uint32 segment numbers, ascending within a cell
    aa_margin: float

    @property
    def cells(self):
        return self.shape[0] * self.shape[1]

    def cell_of(self, points):
        """list1: integer cell coordinates (i, j) of points (..., 2); may lie outside the grid."""
        return np.floor((np.asarray(points, dtype=np.float64) - self.origin) / self.cell_size).astype(np.int64)

    def candidates(self, i, j):
        """list2 of cell (i, j): the segment numbers, or an empty array outside the grid."""
        nx, ny = self.shape
        if not (0 <= i < nx and 0 <= j < ny):
            return np.zeros(0, dtype=np.uint32)
        c = j * nx + i
        return self.index[self.offset[c]:self.offset[c] + self.count[c]]


def reach(table, aa_margin=DEFAULT_AA_MARGIN):
    """Distance from each chord within which its band (and its fringe) lies."""
    c1, c2, h = geometry.circle_curvatures(table.p1, table.p2, table.v1, table.v2)
    # A square cap's corner lies sqrt(2) (w + margin) from the end point.
    cap_factor = np.where(table.cap[table.polyline] == CAP_SQUARE, np.sqrt(2.0), 1.0)
    return geometry.bulge(c1, c2, h) + (table.w + aa_margin) * cap_factor


def auto_cell_size(table, reach_):
    """A cell a few segments across: about twice the median chord and four
    median reaches, but never more cells than a few per segment."""
    lo, hi = table.bounds()
    extent = np.maximum(hi - lo + 2 * reach_.max(), 1e-3)
    length = geometry.norm(table.p2 - table.p1)
    size = max(2.0 * float(np.median(length)), 4.0 * float(np.median(reach_)))
    max_cells = 4 * len(table) + 64
    if extent[0] * extent[1] / size ** 2 > max_cells:
        size = float(np.sqrt(extent[0] * extent[1] / max_cells))
    return size


def build(table, cell_size=None, aa_margin=DEFAULT_AA_MARGIN, bounds=None):
    """Vectorised build: each segment's chord, widened by its reach, is swept
    row by row over the cells; each (cell, segment) pair is then kept only if
    the cell square really lies within reach of the chord.

    bounds=(lo, hi) fixes the grid's extent (the paper's Fig. 1 grid);
    by default it covers every band."""
    r = reach(table, aa_margin)
    size = float(cell_size) if cell_size else auto_cell_size(table, r)
    if bounds is None:
        lo, hi = table.bounds()
        lo, hi = lo - r.max(), hi + r.max()
    else:
        lo, hi = (np.asarray(b, dtype=np.float64) for b in bounds)
    origin = lo
    nx, ny = (int(v) for v in np.maximum(np.ceil((hi - origin) / size - 1e-9), 1))

    p1 = (table.p1 - origin) / size     # in cell units
    p2 = (table.p2 - origin) / size
    rr = r / size
    seg = np.arange(len(table), dtype=np.int64)

    # Rows each widened chord spans.
    j0 = np.floor(np.minimum(p1[:, 1], p2[:, 1]) - rr).astype(np.int64).clip(0, ny - 1)
    j1 = np.floor(np.maximum(p1[:, 1], p2[:, 1]) + rr).astype(np.int64).clip(0, ny - 1)
    s, j = _expand(seg, j0, j1)

    # Within row j, the chord's part with y in [j - r, j + 1 + r] spans these columns.
    a, b = p1[s], p2[s]
    dy = b[:, 1] - a[:, 1]
    flat = np.abs(dy) < 1e-12
    safe = np.where(flat, 1.0, dy)
    ta = np.where(flat, 0.0, (j - rr[s] - a[:, 1]) / safe)
    tb = np.where(flat, 1.0, (j + 1 + rr[s] - a[:, 1]) / safe)
    t_lo = np.clip(np.minimum(ta, tb), 0.0, 1.0)
    t_hi = np.clip(np.maximum(ta, tb), 0.0, 1.0)
    xa = a[:, 0] + (b[:, 0] - a[:, 0]) * t_lo
    xb = a[:, 0] + (b[:, 0] - a[:, 0]) * t_hi
    i0 = np.floor(np.minimum(xa, xb) - rr[s]).astype(np.int64).clip(0, nx - 1)
    i1 = np.floor(np.maximum(xa, xb) + rr[s]).astype(np.int64).clip(0, nx - 1)
    k, i = _expand(np.arange(len(s)), i0, i1)
    s, j = s[k], j[k]

    keep = _chord_to_square(p1[s], p2[s], i, j) <= rr[s]
    s, cell = s[keep], (j * nx + i)[keep]

    key = np.sort(cell * len(table) + s)
    cell, s = key // len(table), key % len(table)
    count = np.bincount(cell, minlength=nx * ny).astype(np.uint32)
    offset = (np.cumsum(count, dtype=np.uint64) - count).astype(np.uint32)
    return DomainGrid(origin=origin, cell_size=size, shape=(nx, ny), offset=offset,
                      count=count, index=s.astype(np.uint32), aa_margin=aa_margin)


def _expand(owner, first, last):
    """Pairs (owner[k], m) for every m in first[k]..last[k]."""
    n = np.maximum(last - first + 1, 0)
    rep = np.repeat(np.arange(len(owner)), n)
    start = np.repeat(np.cumsum(n) - n, n)
    return owner[rep], first[rep] + (np.arange(len(rep)) - start)


def _chord_to_square(a, b, i, j):
    """Distance from chords a-b to the unit squares [i, i+1] x [j, j+1] (cell units)."""
    lo = np.stack([i, j], axis=-1).astype(np.float64)
    hi = lo + 1.0
    # Zero where the chord crosses the square (slab clipping).
    d = b - a
    t0 = np.zeros(len(a))
    t1 = np.ones(len(a))
    for axis in (0, 1):
        dd = d[:, axis]
        flat = np.abs(dd) < 1e-15
        inside = (a[:, axis] >= lo[:, axis]) & (a[:, axis] <= hi[:, axis])
        safe = np.where(flat, 1.0, dd)
        ta = (lo[:, axis] - a[:, axis]) / safe
        tb = (hi[:, axis] - a[:, axis]) / safe
        t0 = np.where(flat, np.where(inside, t0, 2.0), np.maximum(t0, np.minimum(ta, tb)))
        t1 = np.where(flat, np.where(inside, t1, -1.0), np.minimum(t1, np.maximum(ta, tb)))
    crosses = t0 <= t1

    def point_to_square(p):
        q = np.maximum(np.maximum(lo - p, p - hi), 0.0)
        return geometry.norm(q)

    def point_to_chord(p):
        t = np.clip(geometry.dot(p - a, d) / np.maximum(geometry.dot(d, d), 1e-300), 0.0, 1.0)
        return geometry.norm(a + d * t[:, None] - p)

    corners = [np.stack([cx[:, 0], cy[:, 1]], axis=-1) for cx in (lo, hi) for cy in (lo, hi)]
    dist = np.minimum(point_to_square(a), point_to_square(b))
    for c in corners:
        dist = np.minimum(dist, point_to_chord(c))
    return np.where(crosses, 0.0, dist)
