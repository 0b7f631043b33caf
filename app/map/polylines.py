"""Polylines with normals: the geometric checks, and normals where the map has none.

Output per polyline: its segments as end points and end normals (1), ready for
``aerotrace.scene.segments``.  At a corner the two segments meeting there carry different
normals at the shared point, so the curve is not smoothed through it.
"""

from dataclasses import dataclass

import numpy as np

from aerotrace import checks
from aerotrace.errors import MapError
from aerotrace.method.geometry import dot, norm, perp

# Turns sharper than this (degrees) are corners: stand boxes and threshold bars
# (90 degrees) stay sharp, digitized curves (a few tens of degrees per vertex) are smoothed.
DEFAULT_CORNER_ANGLE = 50.0
MAX_CORNER_ANGLE = 180.0
MIN_SEGMENT = 1e-6       # metres: shorter counts as a repeated point
UNIT_TOLERANCE = 1e-3    # | |v| - 1 | allowed for a given normal
MIN_CHORD_ANGLE = 0.01   # degrees: a given normal closer to its chord is taken as along it


@dataclass(frozen=True)
class Strand:
    """The segments of one polyline: p1[j] -> p2[j] with normals v1[j], v2[j]."""

    p1: np.ndarray
    p2: np.ndarray
    v1: np.ndarray
    v2: np.ndarray
    open_ends: bool   # True: the first p1 and last p2 are ends of an open polyline


def check_corner_angle(angle):
    return checks.number(angle, "the corner angle", 0, MAX_CORNER_ANGLE, unit=" degrees")


def prepare(map_, corner_angle=DEFAULT_CORNER_ANGLE):
    """Validate every polyline of a map and give each its normals."""
    return [strand(pl, map_.source, i, corner_angle) for i, pl in enumerate(map_.polylines)]


def prepare_areas(map_, corner_angle=DEFAULT_CORNER_ANGLE):
    """Per area, its rings as closed strands (edges smoothed like lines unless
    the area's corner_angle makes every vertex a corner)."""
    return [[_strand(r.points, r.normals, True, a.corner_angle if a.corner_angle is not None else corner_angle,
                     map_.source, {"area": i, "ring": k})
             for k, r in enumerate(a.rings)] for i, a in enumerate(map_.areas)]


def strand(pl, source, index, corner_angle=DEFAULT_CORNER_ANGLE):
    angle = pl.corner_angle if pl.corner_angle is not None else corner_angle
    return _strand(pl.points, pl.normals, pl.closed, angle, source, {"polyline": index})


def _strand(points, normals, closed, corner_angle, source, where):
    """Segments and normals of one polyline or ring; `where` locates faults (MapError keywords)."""
    if closed and len(points) > 3 and norm(points[-1] - points[0]) <= MIN_SEGMENT:
        # A closed ring may repeat its first point at the end; that is no segment.
        points = points[:-1]
        normals = None if normals is None else normals[:-1]
    ends = np.roll(points, -1, axis=0) if closed else points[1:]
    starts = points if closed else points[:-1]
    lengths = norm(ends - starts)
    for j in np.flatnonzero(lengths <= MIN_SEGMENT):
        nxt = (j + 1) % len(points)
        raise MapError(source, f"repeats vertex {j} (zero-length segment {j}->{nxt})", vertex=int(nxt), **where)
    seg_normals = perp((ends - starts) / lengths[:, None])
    if normals is None:
        v1, v2 = derived_normals(seg_normals, closed, corner_angle)
    else:
        v1, v2 = given_normals(normals, seg_normals, closed, source, where)
    return Strand(p1=starts, p2=ends, v1=v1, v2=v2, open_ends=not closed)


def derived_normals(seg_normals, closed, corner_angle):
    """method.md, Note on input: the bisector of the adjacent segment normals at
    inner vertices, the segment normal at open ends and at corners."""
    v1 = seg_normals.copy()
    v2 = seg_normals.copy()
    incoming = seg_normals if closed else seg_normals[:-1]        # segment ending at the vertex
    outgoing = np.roll(seg_normals, -1, axis=0) if closed else seg_normals[1:]
    turn = np.degrees(np.arccos(np.clip(dot(incoming, outgoing), -1.0, 1.0)))
    smooth = (turn <= corner_angle) & (turn < 179.0)
    bisector = incoming + outgoing
    bisector /= np.maximum(norm(bisector), 1e-300)[:, None]
    k = np.flatnonzero(smooth)
    v2[k] = bisector[k]                       # end of segment k
    nxt = (k + 1) % len(seg_normals)
    v1[nxt] = bisector[k]                     # start of the segment after it
    return v1, v2


def given_normals(normals, seg_normals, closed, source, where):
    """The map's own normals ((n, 2, 2): arriving, leaving at each vertex).
    They are lines (method.md, (11): a centre on p_k + v_k t for any t), so
    either sign is accepted and each is turned onto its chord's normal side,
    as derived normals are.  Rejected: a normal not of unit length, one
    within MIN_CHORD_ANGLE of its chord (the tangent would turn 90 degrees
    there), and a cusp: one normal at a vertex whose arriving and leaving
    chords lie on opposite sides of it, so the curve would run back through
    the vertex."""
    length = norm(normals)
    for j, k in zip(*np.nonzero(np.abs(length - 1.0) > UNIT_TOLERANCE)):
        raise MapError(source, f"normal {normals[j, k].tolist()} has length {length[j, k]:.6g}, must be a unit vector",
                       vertex=int(j), **where)
    count = len(normals)
    n = len(seg_normals)
    v1 = normals[:n, 1]
    v2 = np.roll(normals[:, 0], -1, axis=0)[:n] if closed else normals[1:, 0]
    oriented = []
    for which, v, offset in (("start", v1, 0), ("end", v2, 1)):
        side = dot(v, seg_normals)
        bad = np.flatnonzero(np.abs(side) <= np.sin(np.radians(MIN_CHORD_ANGLE)))
        if len(bad):
            j = int(bad[0])
            raise MapError(
                source,
                f"the normal {v[j].tolist()} lies along segment {j}->{(j + 1) % count} (at its {which}); "
                f"a normal must cross its segments",
                vertex=(j + offset) % count, **where)
        oriented.append(v * np.where(side < 0, -1.0, 1.0)[:, None])
    v1, v2 = oriented
    # Vertex k joins the segment arriving (k - 1) and the one leaving (k).
    vertices = np.arange(n) if closed else np.arange(1, n)
    one_line = np.abs(normals[vertices, 0, 0] * normals[vertices, 1, 1]
                      - normals[vertices, 0, 1] * normals[vertices, 1, 0]) <= 1e-9
    cusp = one_line & (dot(v2[vertices - 1], v1[vertices]) < 0)
    if cusp.any():
        k = int(vertices[np.argmax(cusp)])
        raise MapError(
            source,
            f"a cusp: segments {(k - 1) % count}->{k} and {k}->{(k + 1) % count} run through the vertex in "
            f"opposite directions along its normal's tangent",
            vertex=k, **where)
    return v1, v2
