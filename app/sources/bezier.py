"""Cubic Bezier curves flattened for spherical interpolation.

Each curve is split (all curves at once) into the pieces, greedily the
longest from its start, whose end points and end normals come from the Bezier
itself and whose interpolating curve stays within a tolerance of the Bezier
(checked both ways on samples), its end tangents within 90 degrees of its
chord.  The same splitting with plain chords tells how many straight
segments the tolerance would need instead.
"""

import numpy as np

from aerotrace.method import geometry

SAMPLES = 12          # interior samples per piece for the deviation check
BISECTIONS = 8        # a piece's end is found to 2^-8 of the curve's parameter


def evaluate(ctrl, t):
    """Points of cubic curves ctrl (..., 4, 2) at parameters t (...)."""
    t = np.asarray(t, float)[..., None]
    s = 1 - t
    return (s ** 3 * ctrl[..., 0, :] + 3 * s * s * t * ctrl[..., 1, :]
            + 3 * s * t * t * ctrl[..., 2, :] + t ** 3 * ctrl[..., 3, :])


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


def _deviation(ctrl, a, b, interpolate):
    """Largest distance between the Bezier on [a, b] and its replacement:
    the interpolating curve (interpolate=True) or the chord."""
    ts = a[:, None] + (b - a)[:, None] * np.linspace(0, 1, SAMPLES + 2)[None, 1:-1]
    on_bezier = evaluate(ctrl[:, None], ts)                                     # (n, S, 2)
    p1, p2 = evaluate(ctrl, a), evaluate(ctrl, b)
    if not interpolate:
        return geometry.to_segment(on_bezier, p1[:, None], p2[:, None]).max(axis=1)
    v1, v2 = geometry.perp(tangent(ctrl, a)), geometry.perp(tangent(ctrl, b))
    rep = lambda x: np.repeat(x, SAMPLES, axis=0)
    there, _ = geometry.true_distance(on_bezier.reshape(-1, 2), rep(p1), rep(p2), rep(v1), rep(v2),
                                      samples=17, refine=18)
    # Back: points of the interpolating curve against a dense polyline of the Bezier piece.
    curve = geometry.curve_points(p1[:, None], p2[:, None], v1[:, None], v2[:, None],
                                  np.linspace(0, 1, SAMPLES + 2)[None, 1:-1])
    dense = evaluate(ctrl[:, None], a[:, None] + (b - a)[:, None] * np.linspace(0, 1, 65)[None])
    back = _to_polyline(curve, dense)
    return np.maximum(there.reshape(-1, SAMPLES).max(axis=1), back.max(axis=1))


def _to_polyline(points, vertices):
    """Distance from points (n, S, 2) to the polylines through vertices (n, V, 2)."""
    return geometry.to_segment(points[:, :, None], vertices[:, None, :-1], vertices[:, None, 1:]).min(axis=2)


def _valid(ctrl, a, b):
    """The piece's end tangents lie within 90 degrees of its chord (a margin kept)."""
    p1, p2 = evaluate(ctrl, a), evaluate(ctrl, b)
    d = p2 - p1
    length = geometry.norm(d)
    u = d / np.maximum(length, 1e-300)[:, None]
    return (length > 1e-6) & (geometry.dot(tangent(ctrl, a), u) > 0.05) & (geometry.dot(tangent(ctrl, b), u) > 0.05)


def _fits(ctrl, a, b, tolerance, interpolate):
    """Whether the piece [a, b] of each curve may be one segment."""
    ok = _valid(ctrl, a, b) if interpolate else np.ones(len(a), bool)
    k = np.flatnonzero(ok)
    if len(k):
        ok[k] = _deviation(ctrl[k], a[k], b[k], interpolate) <= tolerance
    return ok


def split(ctrl, tolerance, interpolate=True):
    """Parameters of the piece ends for each curve: a list of arrays [0, ..., 1].
    Greedy from each curve's start, all curves at once: each piece reaches as
    far along the curve as the tolerance allows (bisection on its end, to
    2^-BISECTIONS of the parameter), so the pieces end where the curve needs
    them rather than at halvings."""
    ctrl = np.asarray(ctrl, float).reshape(-1, 4, 2)
    ends = [[0.0] for _ in range(len(ctrl))]
    owner = np.arange(len(ctrl))
    a = np.zeros(len(ctrl))
    while len(owner):
        c = ctrl[owner]
        whole = _fits(c, a, np.ones(len(owner)), tolerance, interpolate)
        lo = a.copy()                      # lo: the farthest end known to fit (a: none yet)
        hi = np.ones(len(owner))
        lo[whole] = 1.0
        for _ in range(BISECTIONS):
            k = np.flatnonzero(~whole)
            if not len(k):
                break
            mid = (lo[k] + hi[k]) / 2
            fit = _fits(c[k], a[k], mid, tolerance, interpolate)
            lo[k[fit]], hi[k[~fit]] = mid[fit], mid[~fit]
        # Where no piece fits (a handle on its node turns the tangent at the
        # very end), the shortest piece bisection reaches is taken as it is.
        b = np.where(lo > a, lo, np.minimum(np.maximum(hi, a + 0.5 ** BISECTIONS), 1.0))
        for i, t in zip(owner, b):
            ends[i].append(float(t))
        more = b < 1.0
        owner, a = owner[more], b[more]
    return [np.array(e) for e in ends]
