"""The classification description: the paper's domain grid (list1 / list2).

The plane is covered by square cells of side ``cell_size`` from ``origin``;
``list1`` is the cell's integer coordinates (its lower-left corner is
origin + (i, j) * cell_size), ``list2`` what is listed for it: the
``count[c]`` entries of ``index`` from ``offset[c]``, in draw order, for cell
c = j * nx + i.  An entry (uint32) is one of (the bits are the contract's,
aerotrace.contract)

* a segment: its number in bits 0-27; for an edge of an area, bit 30 says
  whether the cell's reference point r lies left of the edge's chord and
  bits 28-29 hold lens(r) + 1 (aerotrace.method.winding);
* a fill marker, bit 31 set: an area (its polyline number, bits 8-30) that
  covers or crosses the cell, and in bits 0-7 (int8) its winding number at r.
  The area's edges in the cell follow it.

r sits at ``origin + ((i, j) + reference) * cell_size``; ``reference`` is the
same fraction for every cell, chosen so that no edge passes through any r.

method.md, Note on step 1: a cell lists every segment whose *curve band* can
touch it, not only those whose chord crosses it.  The band of a segment lies
within ``reach`` of its chord: the curve's bulge off the chord, plus the
half-width plus the anti-aliasing margin (times sqrt 2 for square caps).
"""

from dataclasses import dataclass

import numpy as np

from aerotrace import checks

from aerotrace.method import geometry, winding
from aerotrace.errors import UserError
from aerotrace.contract import (CAPS, LEFT_BIT, LENS_SHIFT, LINE, MARKER, MARKER_SHIFT, MAX_SIDE_CELLS, SEGMENT_BITS,
                                WINDING_MASK)

CAP_SQUARE = CAPS["square"]

# Metres beyond the band that the smooth mode's anti-aliasing may reach: the
# shader clamps a pixel's footprint to twice this, so no fringe crosses into a
# cell that does not list its segment.  The far field takes over from a
# footprint of 2 m (aerotrace.gpu.footprint), so up to there the trace filters
# the whole footprint: a narrower clamp drew lines thinner than a pixel brighter
# than their share of it (docs/performance.md, "Where the wrong colours come from").
DEFAULT_AA_MARGIN = 1.0
CELL_REACHES = 8.0       # the automatic cell's side, in median reaches
# The fringe of the reaches the automatic cell is sized by: a pixel near the eye,
# which dominates a frame's cost, filters a few centimetres and tests a segment
# only within its own fringe (shade.glsl, smooth_hit); the wider margin serves
# the far pixels, and sizing cells by it would lengthen every list.
CELL_FRINGE = 0.5
CELL_BUDGET = 1 << 20    # cells the automatic size may reach for any map (8 bytes each on the GPU)
# Colour and opacity of the domain borders when they are drawn (Fig. 1, grid view).
GRID_COLOR = (1.0, 1.0, 1.0, 0.6)


@dataclass(frozen=True)
class DomainGrid:
    origin: np.ndarray      # (2,) float64, lower-left corner of cell (0, 0)
    cell_size: float
    shape: tuple            # (nx, ny)
    offset: np.ndarray      # (nx * ny,) uint32 into index
    count: np.ndarray       # (nx * ny,) uint32
    index: np.ndarray       # (M,) uint32 list entries (see the module's docstring)
    aa_margin: float
    reference: tuple = (0.5, 0.5)   # the cells' reference point, in cell units from their corner

    def __post_init__(self):
        checks.read_only(self)

    @property
    def cells(self):
        return self.shape[0] * self.shape[1]

    def cell_of(self, points):
        """list1: integer cell coordinates (i, j) of points (..., 2); may lie outside the grid."""
        return np.floor((np.asarray(points, dtype=np.float64) - self.origin) / self.cell_size).astype(np.int64)

    def reference_point(self, cells):
        """The reference point r of cells (..., 2) (integer i, j), in map metres."""
        return self.origin + (np.asarray(cells) + np.asarray(self.reference)) * self.cell_size

    def candidates(self, i, j):
        """list2 of cell (i, j): its entries, or an empty array outside the grid."""
        nx, ny = self.shape
        if not (0 <= i < nx and 0 <= j < ny):
            return np.zeros(0, dtype=np.uint32)
        c = j * nx + i
        return self.index[self.offset[c]:self.offset[c] + self.count[c]]


def reach(table, aa_margin=DEFAULT_AA_MARGIN):
    """Distance from each chord within which its band (and its fringe) lies;
    for margins (k, 1), a row of them for each margin."""
    c1, c2, h = geometry.circle_curvatures(table.p1, table.p2, table.v1, table.v2)
    # A square cap's corner lies sqrt(2) (w + margin) from the end point.
    cap_factor = np.where(table.cap[table.polyline] == CAP_SQUARE, np.sqrt(2.0), 1.0)
    return geometry.bulge(c1, c2, h) + (table.w + aa_margin) * cap_factor


def auto_cell_size(table, reach_):
    """A cell CELL_REACHES median reaches across: a pixel then tests about two
    entries where lines are (the band of one or two lines crossing its cell),
    however long the segments; but never more cells than CELL_BUDGET or a few
    per segment, whichever is more."""
    lo, hi = table.bounds()
    extent = np.maximum(hi - lo + 2 * reach_.max(), 1e-3)
    median_reach = float(np.median(reach_))
    # Short segments (a map traced as given, at a survey's density) crowd a
    # cell's list long before the bands do: then a cell a few chords across.
    chords = 2.0 * float(np.median(geometry.norm(table.p2 - table.p1)))
    size = min(CELL_REACHES * median_reach, max(chords, 4.0 * median_reach))
    max_cells = max(4 * len(table) + 64, CELL_BUDGET)
    if extent[0] * extent[1] / size ** 2 > max_cells:
        size = float(np.sqrt(extent[0] * extent[1] / max_cells))
    return size


def build(table, cell_size=None, aa_margin=DEFAULT_AA_MARGIN, bounds=None):
    """Vectorised build: each segment's chord, widened by its reach, is swept
    row by row over the cells; each (cell, segment) pair is then kept only if
    the cell square really lies within reach of the chord.

    bounds=(lo, hi) fixes the grid's extent (the paper's Fig. 1 grid);
    by default it covers every band."""
    r, sizing = reach(table, np.array([[aa_margin], [min(aa_margin, CELL_FRINGE)]]))
    size = float(cell_size) if cell_size else auto_cell_size(table, sizing)
    if bounds is None:
        lo, hi = table.bounds()
        lo, hi = lo - r.max(), hi + r.max()
    else:
        lo, hi = (np.asarray(b, dtype=np.float64) for b in bounds)
    origin = lo
    nx, ny = (int(v) for v in np.maximum(np.ceil((hi - origin) / size - 1e-9), 1))
    if max(nx, ny) > MAX_SIDE_CELLS or nx * ny > MAX_CELLS:
        raise UserError(f"a grid of {nx} x {ny} = {nx * ny} domains of {size:g} m (at most {MAX_CELLS} domains, "
                        f"{MAX_SIDE_CELLS} a side); choose a larger --cell-size")

    p1, p2, rr, seg = _pieces(table, r, size)
    p1, p2, rr = (p1 - origin) / size, (p2 - origin) / size, rr / size     # in cell units

    s, i, j = _sweep(p1, p2, rr, nx, ny, size)
    if len(seg) > len(table):          # a curve's pieces may share cells
        s, cell = np.divmod(np.unique(seg[s] * (nx * ny) + j * nx + i), nx * ny)
        j, i = np.divmod(cell, nx)
    else:
        s = seg[s]

    cell, entry, pl, marker, reference = _entries(table, s, i, j, origin, size, (nx, ny))
    order = np.lexsort((entry, ~marker, pl, cell))      # a marker before its area's edges
    cell, entry = cell[order], entry[order]
    count = np.bincount(cell, minlength=nx * ny).astype(np.uint32)
    offset = (np.cumsum(count, dtype=np.uint64) - count).astype(np.uint32)
    return DomainGrid(origin=origin, cell_size=size, shape=(nx, ny), offset=offset,
                      count=count, index=entry, aa_margin=aa_margin, reference=reference)


def _sweep(p1, p2, rr, nx, ny, size):
    """The (chord, cell i, j) pairs of chords p1 -> p2 widened by rr (cell
    units) swept row by row over the nx x ny cells, each kept only where the
    cell's square really lies within rr of the chord."""
    # Rows each widened chord spans.
    j0 = np.floor(np.minimum(p1[:, 1], p2[:, 1]) - rr).astype(np.int64).clip(0, ny - 1)
    j1 = np.floor(np.maximum(p1[:, 1], p2[:, 1]) + rr).astype(np.int64).clip(0, ny - 1)
    _check_pairs(j1 - j0 + 1, size)
    s, j = _expand(np.arange(len(p1)), j0, j1)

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
    _check_pairs(i1 - i0 + 1, size)
    k, i = _expand(np.arange(len(s)), i0, i1)
    s, j = s[k], j[k]

    # In chunks: the temporaries stay small (fewer page faults on a cold start).
    keep = np.concatenate([_chord_to_square(p1[s[c]], p2[s[c]], i[c], j[c]) <= rr[s[c]]
                           for c in (slice(lo, lo + CHUNK) for lo in range(0, len(s), CHUNK))] or [np.zeros(0, bool)])
    return s[keep], i[keep], j[keep]


def _pieces(table, reach_, size):
    """The chords the sweep widens: a segment's own, or, where its curve bulges
    more than PIECE_BULGE cells off it, the chords of equal pieces along x, each
    within geometry.bend_bound * piece^2 / 8 of its part of the curve.  A long
    arc is then listed along its band, not over the whole lens between it and
    its chord.  Returns the pieces' end points, reaches and segment numbers."""
    c1, c2, h = geometry.circle_curvatures(table.p1, table.p2, table.v1, table.v2)
    bulge = geometry.bulge(c1, c2, h)
    bend = geometry.bend_bound(c1, c2, h)
    band = reach_ - bulge
    allowed = PIECE_BULGE * size
    pieces = np.where(bulge > allowed, np.ceil(2 * h * np.sqrt(bend / (8 * allowed))), 1).astype(np.int64)
    pieces = np.minimum(pieces, MAX_PIECES)
    seg = np.repeat(np.arange(len(table), dtype=np.int64), pieces)
    first = np.cumsum(pieces) - pieces
    k = np.arange(len(seg)) - first[seg]
    ends = [geometry.curve_points(table.p1[seg], table.p2[seg], table.v1[seg], table.v2[seg], (k + d) / pieces[seg])
            for d in (0, 1)]
    off = np.where(pieces > 1, bend * (2 * h / pieces) ** 2 / 8, bulge)[seg]
    return ends[0], ends[1], band[seg] + np.minimum(off, bulge[seg]), seg


def _check_pairs(counts, size):
    """Refuse a sweep whose (segment, cell) candidates would not fit memory."""
    total = int(counts.sum())
    if total > MAX_PAIRS:
        raise UserError(f"domains of {size:g} m give {total} (segment, domain) candidates "
                        f"(at most {MAX_PAIRS}); choose a larger --cell-size")


CHUNK = 1 << 18          # candidate pairs tested at a time
PIECE_BULGE = 0.25       # cells a curve may bulge off the chord the sweep widens
MAX_PIECES = 256         # chords per segment in the sweep
MAX_CELLS = 1 << 25      # domains in all: each costs a few words in the build and the cell table
MAX_PAIRS = 1 << 27      # (segment, domain) candidates of the sweep: each costs tens of bytes
# Reference points tried in turn (cell units): the centre, then irrational
# fractions, which a map's round or diagonal coordinates do not hit.
REFERENCES = ((0.5, 0.5), (0.38196601, 0.41421356), (0.61803399, 0.26794919), (0.58578644, 0.73205081),
              (0.23606798, 0.64575131), (0.70710678, 0.31662479))
# Closest an edge may pass to a reference point, in cell sizes.
REFERENCE_CLEARANCE = 1e-9


def _entries(table, s, i, j, origin, size, shape):
    """List entries of the (segment s, cell (i, j)) pairs plus the fill markers:
    (cell, entry, polyline, is_marker, reference fraction)."""
    if len(table) >= 1 << SEGMENT_BITS:
        raise UserError(f"{len(table)} segments (at most {(1 << SEGMENT_BITS) - 1})")
    nx, ny = shape
    pl = table.polyline[s].astype(np.int64)
    entry = s.astype(np.uint32)
    edge = table.kind[pl] != LINE
    e = np.flatnonzero(edge)
    marker = np.zeros(len(s), dtype=bool)
    if not len(e):
        return j * nx + i, entry, pl, marker, REFERENCES[0]
    p1, p2, v1, v2 = (getattr(table, f)[s[e]] for f in ("p1", "p2", "v1", "v2"))
    for reference in REFERENCES:
        r = origin + (np.stack([i[e], j[e]], axis=1) + reference) * size
        if geometry.to_segment(r, p1, p2).min() > REFERENCE_CLEARANCE * size:
            break
    else:
        raise UserError("every reference point tried lies on an area's edge; choose another --cell-size")
    left = winding.left_of_chord(r, p1, p2)
    lens = winding.lens(r, p1, p2, v1, v2)
    entry[e] |= np.where(left, np.uint32(LEFT_BIT), np.uint32(0)) | ((lens + 1).astype(np.uint32) << LENS_SHIFT)

    # Winding at r of each (cell, area): the chord polygon's, plus the lenses r lies in.
    area_cells, w = _reference_windings(table, origin, size, shape, reference)
    cell = j * nx + i
    n_pl = len(table.color)
    keys = np.concatenate([area_cells, cell[e] * n_pl + pl[e]])
    uniq, back = np.unique(keys, return_inverse=True)
    total = np.zeros(len(uniq), dtype=np.int64)
    np.add.at(total, back[:len(area_cells)], w)
    np.add.at(total, back[len(area_cells):], lens)
    has_edges = np.zeros(len(uniq), dtype=bool)
    has_edges[back[len(area_cells):]] = True
    m_cell, m_pl = uniq // n_pl, uniq % n_pl
    wanted = has_edges | winding.inside(total, table.kind[m_pl])
    if np.abs(total).max(initial=0) > 127:
        raise UserError(f"an area winds {int(np.abs(total).max())} times about a point (at most 127)")
    m_cell, m_pl, total = m_cell[wanted], m_pl[wanted], total[wanted]
    m_entry = (MARKER | (m_pl.astype(np.uint32) << MARKER_SHIFT) | (total.astype(np.int64) & WINDING_MASK).astype(np.uint32))
    return (np.concatenate([cell, m_cell]), np.concatenate([entry, m_entry.astype(np.uint32)]),
            np.concatenate([pl, m_pl]), np.concatenate([marker, np.ones(len(m_cell), dtype=bool)]), reference)


def _reference_windings(table, origin, size, shape, reference):
    """The chord polygons' winding numbers at every cell's reference point r,
    by scanlines: a row's r lie on one horizontal line, and the winding number
    at r is the signed count of edges crossing that line to its right (y in
    [y_lo, y_hi)), as aerotrace.method.winding.chord_winding.  Returns (cell * P + area,
    winding) for the nonzero ones."""
    nx, ny = shape
    k = np.flatnonzero(table.kind[table.polyline] != LINE)
    a1, a2 = table.p1[k], table.p2[k]
    lo_y, hi_y = np.minimum(a1[:, 1], a2[:, 1]), np.maximum(a1[:, 1], a2[:, 1])
    row_y = lambda jj: origin[1] + (jj + reference[1]) * size
    j0 = np.floor((lo_y - origin[1]) / size - reference[1]).astype(np.int64).clip(0, ny - 1)
    j1 = (np.floor((hi_y - origin[1]) / size - reference[1]).astype(np.int64) + 1).clip(0, ny - 1)
    e, jj = _expand(np.arange(len(k)), j0, j1)
    ry = row_y(jj)
    on = (lo_y[e] <= ry) & (ry < hi_y[e])
    e, jj, ry = e[on], jj[on], ry[on]
    b1, b2 = a1[e], a2[e]
    x = b1[:, 0] + (b2[:, 0] - b1[:, 0]) * (ry - b1[:, 1]) / (b2[:, 1] - b1[:, 1])
    up = np.where(b2[:, 1] > b1[:, 1], 1, -1)
    # Columns whose r lies left of the crossing (rx < x): 0 .. last.
    col_x = lambda ii: origin[0] + (ii + reference[0]) * size
    last = np.floor((x - origin[0]) / size - reference[0]).astype(np.int64) + 1
    last = np.where(col_x(last) < x, last, last - 1)
    last = np.where(col_x(last) < x, last, last - 1).clip(-1, nx - 1)
    area = table.polyline[k[e]].astype(np.int64)
    # Per (area, row): +up from column 0, -up after `last`; each group sums to 0,
    # so one running sum over the sorted events gives every run's winding.
    ev_area = np.concatenate([area, area])
    ev_row = np.concatenate([jj, jj])
    ev_col = np.concatenate([np.zeros(len(e), np.int64), last + 1])
    ev_val = np.concatenate([up, -up])
    order = np.lexsort((ev_col, ev_row, ev_area))
    ev_area, ev_row, ev_col, ev_val = ev_area[order], ev_row[order], ev_col[order], ev_val[order]
    run = np.cumsum(ev_val)
    nxt_col = np.r_[ev_col[1:], nx]
    same = np.r_[(ev_area[1:] == ev_area[:-1]) & (ev_row[1:] == ev_row[:-1]), False]
    end = np.where(same, nxt_col, ev_col).clip(max=nx)
    keep = (run != 0) & (end > ev_col)
    r_area, r_row, start, end, w = ev_area[keep], ev_row[keep], ev_col[keep], end[keep], run[keep]
    idx, col = _expand(np.arange(len(start)), start, end - 1)
    return (r_row[idx] * nx + col) * len(table.color) + r_area[idx], w[idx]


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

    corners = [np.stack([cx[:, 0], cy[:, 1]], axis=-1) for cx in (lo, hi) for cy in (lo, hi)]
    dist = np.minimum(point_to_square(a), point_to_square(b))
    for c in corners:
        dist = np.minimum(dist, geometry.to_segment(c, a, b))
    return np.where(crosses, 0.0, dist)
