"""Cubic Bezier curves flattened for spherical interpolation.

Each curve is split (all curves at once) into the pieces, greedily the
longest from its start, whose end points and end normals come from the Bezier
itself and whose interpolating curve stays within a tolerance of the Bezier
(checked both ways on samples), its end tangents within 90 degrees of its
chord.  Where a curve starts at a corner or at a free end of its line, the
normal there joins nothing smoothly: it is fitted to the first piece
instead (turned from the curve's own, within FREE_TURN), which matters
most where a handle lies on its node and the curvature there is unbounded
(the cubic leaves its node as y ~ x^1.5, which no circle follows).  The
same splitting with plain chords tells how many straight segments the
tolerance would need instead.
"""

import numpy as np

from aerotrace.method import geometry

SAMPLES = 12          # interior samples per piece for the deviation check
BISECTIONS = 8        # a piece's end is found to 2^-8 of the curve's parameter
FREE_TURN = np.pi / 6    # radians a fitted start normal may turn from the curve's own
FIT_SAMPLES = 32      # samples of the quick offset error a fitted normal minimises
FIT_STEPS = 16        # golden-section steps of that fit (to about 1e-3 of FREE_TURN)


def evaluate(ctrl, t):
    """Points of cubic curves ctrl (..., 4, 2) at parameters t (...)."""
    t = np.asarray(t, float)[..., None]
    s = 1 - t
    ss, tt = s * s, t * t
    return ss * s * ctrl[..., 0, :] + 3 * ss * t * ctrl[..., 1, :] + 3 * s * tt * ctrl[..., 2, :] \
        + tt * t * ctrl[..., 3, :]


def tangent(ctrl, t, eps=1e-9):
    """Unit tangents; where the derivative vanishes (a handle on its node) the
    limit direction, towards the next distinct control point."""
    t = np.asarray(t, float)[..., None]
    s = 1 - t
    d = 3 * s * s * (ctrl[..., 1, :] - ctrl[..., 0, :]) + 6 * s * t * (ctrl[..., 2, :] - ctrl[..., 1, :]) \
        + 3 * t * t * (ctrl[..., 3, :] - ctrl[..., 2, :])
    length = geometry.norm(d)
    # Limit directions at the two ends, skipping coincident control points.
    start = np.where((geometry.norm(ctrl[..., 1, :] - ctrl[..., 0, :]) > eps)[..., None],
                     ctrl[..., 1, :] - ctrl[..., 0, :],
                     np.where((geometry.norm(ctrl[..., 2, :] - ctrl[..., 0, :]) > eps)[..., None],
                              ctrl[..., 2, :] - ctrl[..., 0, :], ctrl[..., 3, :] - ctrl[..., 0, :]))
    end = np.where((geometry.norm(ctrl[..., 3, :] - ctrl[..., 2, :]) > eps)[..., None],
                   ctrl[..., 3, :] - ctrl[..., 2, :],
                   np.where((geometry.norm(ctrl[..., 3, :] - ctrl[..., 1, :]) > eps)[..., None],
                            ctrl[..., 3, :] - ctrl[..., 1, :], ctrl[..., 3, :] - ctrl[..., 0, :]))
    limit = np.where(t < 0.5, start, end)
    d = np.where((length > eps * np.maximum(geometry.norm(ctrl[..., 3, :] - ctrl[..., 0, :]), 1.0))[..., None], d, limit)
    return d / geometry.norm(d)[..., None]


def turned(v, angle):
    """Vectors v (..., 2) turned by angle (radians, anticlockwise)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


class _Piece:
    """Pieces [a, b] of curves ctrl: their end points and the curve's own end
    tangents, each evaluated once however many checks use them (start: the
    (point, tangent) at a, shared by every end a bisection tries; a start
    tangent of None: no tangents, as chords need none)."""

    def __init__(self, ctrl, a, b, start=None):
        self.ctrl, self.a, self.b = ctrl, a, b
        self.p1, self.t1 = start if start is not None else (evaluate(ctrl, a), tangent(ctrl, a))
        self.p2, self.t2 = evaluate(ctrl, b), None if self.t1 is None else tangent(ctrl, b)

    def take(self, k):
        piece = object.__new__(_Piece)
        for name in ("ctrl", "a", "b", "p1", "t1", "p2", "t2"):
            value = getattr(self, name)
            setattr(piece, name, None if value is None else value[k])
        return piece

    def normals(self, turn):
        """The piece's end normals: the curve's own, the start's turned by `turn`."""
        return turned(geometry.perp(self.t1), turn), geometry.perp(self.t2)

    def samples(self, count, ends=False):
        """count interior points of the Bezier on [a, b] (with its ends: count
        + 2 points), evenly in its parameter: the piece as a cubic in u of
        [0, 1] (its power-basis coefficients), one matrix product."""
        c = self.ctrl
        c1, c2, c3 = 3 * (c[:, 1] - c[:, 0]), 3 * (c[:, 2] - 2 * c[:, 1] + c[:, 0]), \
            c[:, 3] - 3 * c[:, 2] + 3 * c[:, 1] - c[:, 0]
        a, d = self.a[:, None], (self.b - self.a)[:, None]
        q = np.stack([self.p1, d * (c1 + a * (2 * c2 + 3 * a * c3)), d * d * (c2 + 3 * a * c3), d ** 3 * c3], axis=1)
        u = np.linspace(0, 1, count + 2)
        u = u if ends else u[1:-1]
        return np.matmul(u[:, None] ** np.arange(4), q)


def _slope_bound(c1, c2, h):
    """An upper bound of the interpolating curve's |Y'| over its chord: each
    arc's slope is largest at the chord's ends, and the blend adds
    (y2 - y1) / 2h, at most the two sagittas (each at most bulge) over 2h."""
    q = [np.sqrt(np.maximum(1 - (c * h) ** 2, 1e-12)) for c in (c1, c2)]
    return np.maximum(np.abs(c1 * h) / q[0], np.abs(c2 * h) / q[1]) + geometry.bulge(c1, c2, h) / h


def _within(piece, interpolate, turn, tolerance):
    """Whether the Bezier on [a, b] and its replacement (the interpolating
    curve, interpolate=True, or the chord) are within `tolerance` of each
    other, both ways, on samples.
    The distance from a sample of the Bezier to the curve, a function of the
    chord coordinate (23), is at most their gap along the chord's normal,
    and at least that gap over sqrt(1 + Y'^2) at its steepest: where the gap
    decides it, the costly true distance is not needed, nor the way back on
    a piece whose way there already fails."""
    on_bezier = piece.samples(SAMPLES)                                           # (n, S, 2)
    p1, p2 = piece.p1, piece.p2
    if not interpolate:
        return geometry.to_segment(on_bezier, p1[:, None], p2[:, None]).max(axis=1) <= tolerance
    v1, v2 = piece.normals(turn)
    x, y, h = geometry.chord_frame_coords(on_bezier, p1[:, None], p2[:, None])
    c1, c2, _ = geometry.circle_curvatures(p1, p2, v1, v2)
    inside = np.abs(x) <= h
    gap = np.where(inside, np.abs(y - geometry.curve_offset(c1[:, None], c2[:, None], h, x)), np.inf)
    fails = np.any(inside & (gap > tolerance * (1 + 1e-6) * np.sqrt(1 + _slope_bound(c1, c2, h[:, 0]) ** 2)[:, None]),
                   axis=1)
    ok = ~fails
    k = np.flatnonzero(ok)
    # Back: points of the interpolating curve against a dense polyline of the Bezier piece.
    curve = geometry.curve_points(p1[k, None], p2[k, None], v1[k, None], v2[k, None],
                                  np.linspace(0, 1, SAMPLES + 2)[None, 1:-1])
    dense = piece.take(k).samples(63, ends=True)
    ok[k] = _near_polyline(curve, dense, p1[k], p2[k], tolerance)
    # There: the true distance where the gap does not decide it.
    i, j = np.nonzero((gap > tolerance) & ok[:, None])
    if len(i):
        there, _ = geometry.true_distance(on_bezier[i, j], p1[i], p2[i], v1[i], v2[i], samples=17, refine=18)
        ok[i[there > tolerance]] = False
    return ok


def _near_polyline(points, vertices, p1, p2, tolerance):
    """Whether every point (n, S, 2) lies within tolerance of the polyline
    through vertices (n, V, 2), its row's: first against the few segments
    around the point's chord coordinate (p1-p2 the row's chord), where it
    usually is decided.  A polyline that is a graph over the chord, of slope
    at most L, lies at least |gap| / sqrt(1 + L^2) from a point whose gap to
    it across the chord is |gap|: where that fails, so does the row.  The
    rest against every segment."""
    x, y, h = geometry.chord_frame_coords(points, p1[:, None], p2[:, None])
    along, across, _ = geometry.chord_frame_coords(vertices, p1[:, None], p2[:, None])
    # (n, S): the vertices before each point, all rows in one search (each row
    # in a band of its own; a row that is no graph over its chord gets some
    # index of its own, which only makes the first try weaker).
    band = 8 * np.arange(len(points))[:, None]
    key = lambda v: (np.clip(v / h, -3, 3) + band).ravel()
    at = np.searchsorted(key(along), key(x)).reshape(x.shape) - band // 8 * vertices.shape[1]
    rows = np.arange(len(points))[:, None, None]
    seg = np.clip(at[:, :, None] + np.arange(-2, 1), 0, vertices.shape[1] - 2)    # (n, S, 3)
    near = _to_segments(points[:, :, None], vertices[rows, seg], vertices[rows, seg + 1]).min(axis=2) <= tolerance
    ok = near.all(axis=1)
    rest = np.flatnonzero(~ok)
    xs, ys, vx, vy = x[rest], y[rest], along[rest], across[rest]
    dx, dy = np.diff(vx, axis=1), np.diff(vy, axis=1)
    graph = (dx > 0).all(axis=1)
    slope = np.abs(dy / np.where(dx > 0, dx, 1.0)).max(axis=1, initial=0.0)
    r, s = np.arange(len(rest))[:, None], seg[rest, :, 1]            # the segment under each point
    gap = np.abs(ys - (vy[r, s] + dy[r, s] * (xs - vx[r, s]) / np.where(dx[r, s] > 0, dx[r, s], 1.0)))
    under = (vx[r, s] <= xs) & (xs <= vx[r, s + 1])
    fails = graph & np.any(under & (gap > tolerance * (1 + 1e-6) * np.sqrt(1 + slope ** 2)[:, None]), axis=1)
    rest = rest[~fails]
    ok[rest] = False
    if len(rest):
        v = vertices[rest, None]
        ok[rest] = (_to_segments(points[rest, :, None], v[:, :, :-1], v[:, :, 1:]).min(axis=2) <= tolerance).all(axis=1)
    return ok


def _to_segments(points, a, b):
    """Distance from points to the segments a-b (broadcast): geometry.to_segment's
    closest points, coordinate by coordinate (the back check's arrays, (n, S, V),
    are the import's largest)."""
    ax, ay = a[..., 0], a[..., 1]
    dx, dy = b[..., 0] - ax, b[..., 1] - ay
    px, py = points[..., 0] - ax, points[..., 1] - ay
    t = np.clip((px * dx + py * dy) / np.maximum(dx * dx + dy * dy, 1e-300), 0.0, 1.0)
    ex, ey = dx * t - px, dy * t - py
    return np.sqrt(ex * ex + ey * ey)


def _fitted_turn(piece):
    """The start normal's turn, within FREE_TURN, that a quick measure of how
    far the interpolating curve strays from the Bezier is least at (the
    measure is unimodal in the turn near its least): the largest gap between
    the two along the chord's normal at the Bezier's samples (the curve is a
    function of the chord coordinate, (23)); 1 where a sample lies beyond the
    chord's ends.  Only the start normal turns, so the samples, the chord
    frame and the end's normal are taken once."""
    q = piece.samples(FIT_SAMPLES)
    x, y, _ = geometry.chord_frame_coords(q, piece.p1[:, None], piece.p2[:, None])
    own, v2 = piece.normals(0.0)

    def error(turn):
        c1, c2, h = geometry.circle_curvatures(piece.p1, piece.p2, turned(own, turn), v2)
        gap = np.abs(y - geometry.curve_offset(c1[:, None], c2[:, None], h[:, None], x))
        return np.where(np.abs(x) > h[:, None], 1.0, gap).max(axis=1)

    n = len(piece.a)
    return geometry.golden_section(error, np.full(n, -FREE_TURN), np.full(n, FREE_TURN), FIT_STEPS)


def _valid(piece, turn):
    """The piece's end tangents lie within 90 degrees of its chord (a margin kept)."""
    d = piece.p2 - piece.p1
    length = geometry.norm(d)
    u = d / np.maximum(length, 1e-300)[:, None]
    return (length > 1e-6) & (geometry.dot(turned(piece.t1, turn), u) > 0.05) & (geometry.dot(piece.t2, u) > 0.05)


def _fits(piece, tolerance, interpolate, free):
    """Whether the piece [a, b] of each curve may be one segment, and its
    start normal's turn (fitted where `free`, else 0)."""
    turn = np.zeros(len(piece.a))
    if interpolate and free.any():
        turn[free] = _fitted_turn(piece.take(free))
    ok = _valid(piece, turn) if interpolate else np.ones(len(piece.a), bool)
    k = np.flatnonzero(ok)
    if len(k):
        ok[k] = _within(piece.take(k), interpolate, turn[k], tolerance)
    return ok, turn


def split(ctrl, tolerance, interpolate=True, free=None):
    """Parameters of the piece ends for each curve, a list of arrays
    [0, ..., 1], and the turn (radians) of each curve's start normal.
    Greedy from each curve's start, all curves at once: each piece reaches
    as far along the curve as the tolerance allows (bisection on its end,
    to 2^-BISECTIONS of the parameter), so the pieces end where the curve
    needs them rather than at halvings.  free (per curve, bool): its start
    normal joins nothing smoothly (a corner, a free end) and is fitted to
    the first piece (turned 0 elsewhere)."""
    ctrl = np.asarray(ctrl, float).reshape(-1, 4, 2)
    free = np.zeros(len(ctrl), bool) if free is None else np.asarray(free, bool)
    ends = [[0.0] for _ in range(len(ctrl))]
    turns = np.zeros(len(ctrl))
    owner = np.arange(len(ctrl))
    a = np.zeros(len(ctrl))
    first = free.copy()                    # the curves still on their first piece, with a free start
    while len(owner):
        c = ctrl[owner]
        start = (evaluate(c, a), tangent(c, a) if interpolate else None)
        whole, turn = _fits(_Piece(c, a, np.ones(len(owner)), start), tolerance, interpolate, first)
        lo = a.copy()                      # lo: the farthest end known to fit (a: none yet)
        hi = np.ones(len(owner))
        lo[whole] = 1.0
        for _ in range(BISECTIONS):
            k = np.flatnonzero(~whole)
            if not len(k):
                break
            mid = (lo[k] + hi[k]) / 2
            begin = (start[0][k], None if start[1] is None else start[1][k])
            fit, mid_turn = _fits(_Piece(c[k], a[k], mid, begin), tolerance, interpolate, first[k])
            lo[k[fit]], hi[k[~fit]] = mid[fit], mid[~fit]
            turn[k[fit]] = mid_turn[fit]
        # Where no piece fits (a handle on its node turns the tangent at the
        # very end), the shortest piece bisection reaches is taken as it is.
        reached = lo > a
        b = np.where(reached, lo, np.minimum(np.maximum(hi, a + 0.5 ** BISECTIONS), 1.0))
        turns[owner[first & reached]] = turn[first & reached]
        for i, t in zip(owner, b):
            ends[i].append(float(t))
        more = b < 1.0
        owner, a, first = owner[more], b[more], np.zeros(int(more.sum()), bool)
    return [np.array(e) for e in ends], turns
