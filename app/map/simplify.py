"""Simplification: the fewest segments whose interpolated curve stays within a
tolerance of the curve through every vertex given.

Input: one polyline with its normals (a ``polylines.Strand``).  A run of
segments between two corners is replaced, greedily from its start, by the
longest segment ``{{p_a, v_a}, {p_b, v_b}}`` (method.md (1), the normals the
strand has at those vertices) that passes the test ``fits``.  Straight runs
become one segment, a circular arc with its exact normals one segment; corners,
the ends of open polylines and the vertex where a ring without corners starts
are always kept, so caps stay exactly where they were.

``fits`` bounds, rather than estimates, the distance between the two curves
(method.md, "How the simplification keeps the tolerance"): the given curve is
sampled at most SAMPLE_SPACING apart (MAX_SAMPLES to a given segment at most,
so a segment thousands of kilometres long costs no more than one of a
kilometre: its bound is looser, and it is kept rather than merged); each
sample's offset from the candidate,
measured across the candidate's chord at the sample's chord coordinate, bounds
its distance to the candidate; between samples each curve stays within
max|Y''| d^2 / 8 of its sub-chord (``geometry.bend_bound``), so the sum bounds the
distance everywhere, both ways.  Dashes follow the arc length, so it must
agree too: at every dropped vertex the candidate's arc length and the given
curve's differ by at most the tolerance.  Each traced segment then starts
from the given curve's arc length at its first vertex (``Simplified.s0``), so
the phase error never accumulates along a polyline.
"""

from dataclasses import dataclass

import numpy as np

from aerotrace import checks
from aerotrace.method import geometry
from aerotrace.map.polylines import Strand

DEFAULT_TOLERANCE = 0.01    # metres: a tenth of a thin taxiway line's width
MAX_TOLERANCE = 1.0
SAMPLE_SPACING = 0.25       # metres between samples of the given curve
MIN_SAMPLES = 4             # per given segment
MAX_SAMPLES = 4096          # per given segment: time and memory stay bounded whatever its length
# A traced segment's normals stay within this angle of its chord's normal: its
# curve is then a gentle graph over the chord (the slope at an end is
# tan(angle)), which the shader's closest-point iteration follows.
MAX_NORMAL_ANGLE = 60.0
SMOOTH_JOIN = 1e-9          # |sin| between the two normals at a vertex that is no corner


@dataclass(frozen=True)
class Simplified:
    strand: Strand          # the traced segments
    s0: np.ndarray          # (k,) the given curve's arc length at each traced segment's start
    given: int              # how many segments were given


def check_tolerance(tolerance):
    return checks.number(tolerance, "the tolerance", 0, MAX_TOLERANCE, unit=" m")


def given_lengths(s):
    """Arc length of each given segment (geometry.arc_length, the dash rule)."""
    c1, c2, h = geometry.circle_curvatures(s.p1, s.p2, s.v1, s.v2)
    return geometry.arc_length(c1, c2, h, h)


class _Samples:
    """The given curve of one strand, sampled: points, the spacing term of each
    step and where each given vertex falls."""

    def __init__(self, s, lengths):
        c1, c2, h = geometry.circle_curvatures(s.p1, s.p2, s.v1, s.v2)
        steps = np.clip(np.ceil(lengths / SAMPLE_SPACING), MIN_SAMPLES, MAX_SAMPLES).astype(np.int64)
        self.vertex = np.concatenate([[0], np.cumsum(steps)])        # sample index of vertex j
        piece = np.repeat(np.arange(len(steps)), steps)
        t = (np.arange(self.vertex[-1]) - self.vertex[piece]) / steps[piece]
        inner = geometry.curve_points(s.p1[piece], s.p2[piece], s.v1[piece], s.v2[piece], t)
        self.points = np.concatenate([inner, s.p2[-1:]])
        gap = geometry.norm(np.diff(self.points, axis=0))
        self.gap2 = gap * gap                                          # squared chord of each step
        self.bend = geometry.bend_bound(c1, c2, h)[piece] * self.gap2 / 8       # the given curve off its sub-chords
        self.arc = np.concatenate([[0.0], np.cumsum(lengths)])         # given arc length at vertex j


def fits(s, samples, a, b, tolerance):
    """Whether segment p1[a] -> p2[b - 1], with the normals there, stays within
    tolerance of given segments a .. b - 1 (see the module docstring)."""
    p1, p2 = s.p1[a], s.p2[b - 1]
    if geometry.norm(p2 - p1) <= 0:
        return False         # a ring's whole run: no chord
    u, n, _ = geometry.chord_frame(p1, p2)
    limit = np.cos(np.radians(MAX_NORMAL_ANGLE))
    v1, v2 = s.v1[a], s.v2[b - 1]
    if abs(geometry.dot(v1, n)) < limit or abs(geometry.dot(v2, n)) < limit:
        return False
    c1, c2, h = geometry.circle_curvatures(p1, p2, v1, v2)
    lo, hi = samples.vertex[a], samples.vertex[b]
    rel = samples.points[lo:hi + 1] - (p1 + p2) / 2
    x, y = geometry.dot(rel, u), geometry.dot(rel, n)
    if np.any(np.diff(x) <= 0) or x[0] < -h * (1 + 1e-9) or x[-1] > h * (1 + 1e-9):
        return False         # the given curve is no graph over the new chord
    x = np.clip(x, -h, h)
    off = np.abs(y - geometry.curve_offset(c1, c2, h, x))
    between = samples.bend[lo:hi] + geometry.bend_bound(c1, c2, h) * samples.gap2[lo:hi] / 8
    if np.max(np.maximum(off[:-1], off[1:]) + between) > tolerance:
        return False
    at = samples.vertex[a + 1:b] - lo            # the dropped vertices
    arc = geometry.arc_length(c1, c2, h, x[at])
    return bool(np.all(np.abs(arc - (samples.arc[a + 1:b] - samples.arc[a])) <= tolerance))


def _longest(s, samples, a, end, tolerance):
    """The farthest b in (a, end] with fits(a, b): doubling, then halving."""
    good, step = a + 1, 1
    while good < end:
        probe = min(a + 2 * step, end)
        if not fits(s, samples, a, probe, tolerance):
            bad = probe
            break
        good, step = probe, 2 * step
    else:
        return good
    while bad - good > 1:
        mid = (good + bad) // 2
        if fits(s, samples, a, mid, tolerance):
            good = mid
        else:
            bad = mid
    return good


def simplify(s, tolerance=DEFAULT_TOLERANCE):
    """The traced segments of strand s (tolerance 0: every segment as given)."""
    count = len(s.p1)
    arc = np.concatenate([[0.0], np.cumsum(given_lengths(s))])
    if tolerance <= 0 or count < 2:
        return Simplified(s, arc[:-1], count)
    # Vertex j starts segment j and ends segment j - 1: a corner where their normals differ.
    corner = np.abs(geometry.cross(np.roll(s.v2, 1, axis=0), s.v1)) > SMOOTH_JOIN
    first = 0
    if s.open_ends:
        corner[0] = False
    elif corner.any():
        first = int(np.argmax(corner))           # a ring starts at a corner, where it may
    order = (np.arange(count) + first) % count
    ring = Strand(s.p1[order], s.p2[order], s.v1[order], s.v2[order], s.open_ends)
    samples = _Samples(ring, np.diff(arc)[order])
    kept, a = [], 0
    for end in np.append(np.flatnonzero(corner[order][1:]) + 1, count):
        while a < end:
            kept.append(a)
            a = _longest(ring, samples, a, end, tolerance)
    if not s.open_ends and len(kept) < 3:
        return Simplified(s, arc[:-1], count)    # a ring keeps three vertices at least
    kept = np.array(kept)
    last = np.append(kept[1:], count) - 1
    out = Strand(ring.p1[kept], ring.p2[last], ring.v1[kept], ring.v2[last], s.open_ends)
    return Simplified(out, arc[order[kept]], count)
