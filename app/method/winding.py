"""Winding numbers of filled areas, the way a cell of the domain grid finds them.

Random-access vector graphics (Nehab and Hoppe, 2008) store, per cell, the
winding number at one reference point r; the number at any point p of the cell
is that plus the signed crossings of the path r -> p with the cell's edges.
The path stays inside the cell (a square is convex), and every edge that can
cross it touches the cell, so the cell's own list has them all.

An area's boundary is made of curve pieces (spherical interpolation, (23)), not
chords.  The curve ring is the chord polygon plus, for each edge, the closed
loop "curve forward, chord back", so

    W_curve(p) = W_chord(p) + sum over edges of lens(p),

where lens(p) is +1 or -1 between an edge's chord and its curve (0 elsewhere);
only edges within their bulge of p (and so listed in p's cell) contribute.

Every predicate has one convention, shared with shaders/fill.glsl: in an edge's
chord frame a point with q.y >= 0 counts as left of the chord, as if it lay
an infinitesimal step to the left; vertices on a path's line count as left
of it.  Points exactly on an edge are boundary: either answer is right there.
"""

import numpy as np

from aerotrace.method import geometry
from aerotrace.contract import FILL_EVENODD


def left_of_chord(p, p1, p2):
    """True where p is left of (or on) the chord p1 -> p2."""
    return geometry.chord_frame_coords(p, p1, p2)[1] >= 0


def lens(p, p1, p2, v1, v2):
    """+1 where p lies between the chord and a curve bulging to its right,
    -1 between the chord and a curve bulging to its left, 0 elsewhere."""
    qx, qy, h = geometry.chord_frame_coords(p, p1, p2)
    c1, c2, _ = geometry.circle_curvatures(p1, p2, v1, v2)
    slab = np.abs(qx) < h
    y = geometry.curve_offset(c1, c2, h, np.clip(qx, -h, h))
    right = slab & (y < qy) & (qy < 0)
    left = slab & (qy >= 0) & (qy < y)
    return right.astype(np.int64) - left.astype(np.int64)


def path_crossing(r, r_left, p, p1, p2):
    """Change of the chord polygon's winding number along the segment r -> p
    due to the edge p1 -> p2, given which side of the chord r lies (r_left):
    +1 crossing it to the left, -1 to the right, 0 when the segments miss."""
    p_left = left_of_chord(p, p1, p2)
    d = p - r
    a_left = geometry.cross(d, p1 - r) >= 0
    b_left = geometry.cross(d, p2 - r) >= 0
    crosses = (p_left != r_left) & (a_left != b_left)
    return np.where(crosses, p_left.astype(np.int64) - np.asarray(r_left).astype(np.int64), 0)


def chord_winding(p, p1, p2):
    """Winding number of the chord polygon of edges p1 -> p2 (all of them, (M, 2))
    about points p (K, 2): a ray to +x, each edge counting on y in [y_lo, y_hi)."""
    px, py = p[:, None, 0], p[:, None, 1]
    y1, y2 = p1[None, :, 1], p2[None, :, 1]
    spans = (np.minimum(y1, y2) <= py) & (py < np.maximum(y1, y2))
    t = (py - y1) / np.where(y2 != y1, y2 - y1, 1.0)
    x = p1[None, :, 0] + (p2[None, :, 0] - p1[None, :, 0]) * t
    up = np.where(y2 > y1, 1, -1)
    return np.sum(np.where(spans & (x > px), up, 0), axis=1)


def inside(w, kind):
    """The fill rule (a polyline's kind: even-odd or nonzero) on winding numbers w."""
    return np.where(kind == FILL_EVENODD, w % 2 != 0, w != 0)
