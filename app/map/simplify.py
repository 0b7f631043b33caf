"""Simplification: the fewest segments whose interpolated curve stays within a
tolerance of the curve through every vertex given.

Input: polylines with their normals (``polylines.Strand``s), all simplified
at once.  A run of segments between two corners is replaced, greedily from its
start, by the longest segment ``{{p_a, v_a}, {p_b, v_b}}`` (method.md (1), the normals the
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
CHUNK = 1 << 17             # samples a step of the search takes at once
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


def _joined(strands):
    """The segments of many strands one after another, as one strand."""
    return Strand(*(np.concatenate([getattr(s, f) for s in strands]) for f in ("p1", "p2", "v1", "v2")), False)


class _Samples:
    """The given curves of many strands (s: their segments one after another,
    counts: how many each has), sampled: points, the spacing term of each
    step, where each given vertex falls and the given arc length there.
    Vertex j of strand k is slot ``first[k] + k + j`` (a strand of n segments
    has n + 1 vertices)."""

    def __init__(self, s, counts, lengths):
        counts = np.asarray(counts)
        owner = np.repeat(np.arange(len(counts)), counts)
        u, n, length = geometry.chord_frame(s.p1, s.p2)
        c1, c2, h = geometry.circle_curvatures(s.p1, s.p2, s.v1, s.v2)
        steps = np.clip(np.ceil(lengths / SAMPLE_SPACING), MIN_SAMPLES, MAX_SAMPLES).astype(np.int64)
        # Each strand's samples, then its last point: one more sample per strand.
        slot_steps = np.insert(steps, np.cumsum(counts), 1)
        self.vertex = np.concatenate([[0], np.cumsum(slot_steps)])         # sample index of each slot
        self.first = np.concatenate([[0], np.cumsum(counts)[:-1]])        # each strand's first segment
        start = self.vertex[np.arange(len(steps)) + owner]                 # each segment's first sample
        self.points = np.empty((self.vertex[-1], 2))
        bend = np.zeros(len(self.points))
        bound = geometry.bend_bound(c1, c2, h)
        # geometry.curve_points, each segment's frame taken once; a straight one has no offset.
        # Segments CHUNK samples at a time, which bounds the memory.
        cut = np.searchsorted(np.cumsum(steps), np.arange(CHUNK, steps.sum(), CHUNK))
        for seg in np.split(np.arange(len(steps)), np.unique(cut)):
            piece = np.repeat(seg, steps[seg])
            within = np.arange(len(piece)) - np.repeat(np.cumsum(steps[seg]) - steps[seg], steps[seg])
            t = within / steps[piece]
            inner = start[piece] + within
            along = s.p1[piece] + u[piece] * (t * length[piece])[:, None]
            bent = np.flatnonzero(((c1 != 0) | (c2 != 0))[piece])
            pb = piece[bent]
            along[bent] += n[pb] * geometry.curve_offset(c1[pb], c2[pb], h[pb], (t[bent] - 0.5) * 2 * h[pb])[:, None]
            self.points[inner] = along
            bend[inner] = bound[piece]
        ends = self.first + counts + np.arange(len(counts))               # each strand's last slot
        self.points[self.vertex[ends]] = s.p2[self.first + counts - 1]
        gap = geometry.norm(np.diff(self.points, axis=0))
        self.gap2 = gap * gap                                              # squared chord of each step
        self.bend = bend[:-1] * self.gap2 / 8                             # the given curve off its sub-chords
        arc = np.zeros(len(lengths) + len(counts))
        arc[np.arange(len(lengths)) + owner + 1] = lengths
        arc = np.cumsum(arc)
        self.arc = arc - np.repeat(arc[self.first + np.arange(len(counts))], counts + 1)   # given arc length at each slot
        self.p1, self.p2, self.v1, self.v2 = s.p1, s.p2, s.v1, s.v2


def _ranges(lo, hi):
    """Concatenated ranges lo[i] .. hi[i] - 1, and the index i of each."""
    count = hi - lo
    which = np.repeat(np.arange(len(lo)), count)
    return lo[which] + np.arange(len(which)) - np.repeat(np.cumsum(count) - count, count), which


def fits(samples, strand, a, b, tolerance):
    """For each candidate i: whether segment p1[a] -> p2[b - 1] of strand
    strand[i] (a, b its segment numbers within the strand), with the normals
    there, stays within tolerance of given segments a .. b - 1 (see the
    module docstring).  Candidates are taken CHUNK samples at a time, which
    bounds the memory a step takes."""
    first = samples.first[strand]
    size = samples.vertex[first + b + strand] - samples.vertex[first + a + strand] + 1
    cut = np.searchsorted(np.cumsum(size), np.arange(CHUNK, size.sum(), CHUNK))
    parts = np.split(np.arange(len(a)), np.unique(cut))
    return np.concatenate([_fits(samples, strand[i], a[i], b[i], tolerance) for i in parts if len(i)] or [np.zeros(0, bool)])


def _fits(samples, strand, a, b, tolerance):
    ga, gb = samples.first[strand] + a, samples.first[strand] + b - 1      # global segment numbers
    p1, p2, v1, v2 = samples.p1[ga], samples.p2[gb], samples.v1[ga], samples.v2[gb]
    out = np.zeros(len(a), bool)
    chord = geometry.norm(p2 - p1) > 0           # else a ring's whole run: no chord
    u, n, _ = geometry.chord_frame(p1[chord], p2[chord])
    limit = np.cos(np.radians(MAX_NORMAL_ANGLE))
    steady = (np.abs(geometry.dot(v1[chord], n)) >= limit) & (np.abs(geometry.dot(v2[chord], n)) >= limit)
    k = np.flatnonzero(chord)[steady]
    u, n = u[steady], n[steady]
    p1, p2, v1, v2, ga, gb, strand = p1[k], p2[k], v1[k], v2[k], ga[k], gb[k], strand[k]
    ok = np.ones(len(k), bool)
    c1, c2, h = geometry.circle_curvatures(p1, p2, v1, v2)
    lo, hi = samples.vertex[ga + strand], samples.vertex[gb + strand + 1]
    at, which = _ranges(lo, hi + 1)
    rel = samples.points[at] - ((p1 + p2) / 2)[which]
    x, y = geometry.dot(rel, u[which]), geometry.dot(rel, n[which])
    # The given curve must be a graph over the new chord.
    backwards = (np.diff(x) <= 0) & (which[1:] == which[:-1])
    ok[which[1:][backwards]] = False
    first, last = np.cumsum(hi - lo + 1) - (hi - lo + 1), np.cumsum(hi - lo + 1) - 1
    ok &= (x[first] >= -h * (1 + 1e-9)) & (x[last] <= h * (1 + 1e-9))
    x = np.clip(x, -h[which], h[which])
    off = np.abs(y - geometry.curve_offset(c1[which], c2[which], h[which], x))
    step = np.ones(len(at), bool)
    step[last] = False
    step = np.flatnonzero(step)                  # each candidate's steps, MIN_SAMPLES at least
    between = samples.bend[at[step]] + geometry.bend_bound(c1, c2, h)[which[step]] * samples.gap2[at[step]] / 8
    ok &= np.maximum.reduceat(np.maximum(off[step], off[step + 1]) + between, first - np.arange(len(k))) <= tolerance
    # Dashes: the arc lengths at the dropped vertices.
    dropped, of = _ranges(ga + strand + 1, gb + strand + 1)
    arc = geometry.arc_length(c1[of], c2[of], h[of], x[first[of] + samples.vertex[dropped] - lo[of]])
    wrong = np.abs(arc - (samples.arc[dropped] - samples.arc[(ga + strand)[of]])) > tolerance
    ok[of[wrong]] = False
    out[k] = ok
    return out


def _runs(strands, tolerance):
    """Per strand: the order its segments are walked in (a ring from a corner
    where it has one) and the runs between corners, as (strand, start, end)."""
    orders, runs = [], []
    for i, s in enumerate(strands):
        count = len(s.p1)
        # Vertex j starts segment j and ends segment j - 1: a corner where their normals differ.
        corner = np.abs(geometry.cross(np.roll(s.v2, 1, axis=0), s.v1)) > SMOOTH_JOIN
        first = 0
        if s.open_ends:
            corner[0] = False
        elif corner.any():
            first = int(np.argmax(corner))           # a ring starts at a corner, where it may
        order = (np.arange(count) + first) % count
        orders.append(order)
        bounds = np.concatenate([[0], np.flatnonzero(corner[order][1:]) + 1, [count]])
        runs.extend((i, a, b) for a, b in zip(bounds[:-1], bounds[1:]))
    return orders, np.array(runs, dtype=np.int64).reshape(-1, 3)


def _kept(samples, count, tolerance):
    """The first segment of each traced segment, run by run (count: each
    run's segments, samples: theirs): greedily from the run's start the
    farthest b with fits(a, b), by doubling then halving; all runs advance
    together, one call of fits per step."""
    run, end = np.arange(len(count)), np.asarray(count)
    a = np.zeros(len(run), np.int64)
    kept_run, kept = [run], [a.copy()]
    good, step, bad = a + 1, np.ones(len(a), np.int64), np.zeros(len(a), np.int64)
    halving = np.zeros(len(a), bool)
    live = np.ones(len(a), bool)
    while True:
        # A run whose piece is found takes its next piece, or is done.
        found = live & np.where(halving, bad - good <= 1, good >= end)
        if found.any():
            a[found] = good[found]
            live &= ~(found & (a >= end))
            again = found & live
            kept_run.append(run[again])
            kept.append(a[again])
            good[again], step[again], halving[again] = a[again] + 1, 1, False
            continue
        i = np.flatnonzero(live)
        if not len(i):
            break
        probe = np.where(halving[i], (good[i] + bad[i]) // 2, np.minimum(a[i] + 2 * step[i], end[i]))
        fit = fits(samples, run[i], a[i], probe, tolerance)
        good[i[fit]] = probe[fit]
        step[i[fit & ~halving[i]]] *= 2
        bad[i[~fit]] = probe[~fit]
        halving[i[~fit]] = True
    run, kept = np.concatenate(kept_run), np.concatenate(kept)
    order = np.lexsort((kept, run))
    return np.split(kept[order], np.cumsum(np.bincount(run, minlength=len(count)))[:-1])


def simplify(s, tolerance=DEFAULT_TOLERANCE):
    """The traced segments of strand s (tolerance 0: every segment as given)."""
    return simplify_all([s], tolerance)[0]


def simplify_all(strands, tolerance=DEFAULT_TOLERANCE):
    """The traced segments of each strand, all strands at once."""
    counts = np.array([len(s.p1) for s in strands], dtype=np.int64)
    lengths = given_lengths(_joined(strands)) if len(strands) else np.zeros(0)
    arcs = [np.concatenate([[0.0], np.cumsum(part)]) for part in np.split(lengths, np.cumsum(counts)[:-1])]
    out = [Simplified(s, arc[:-1], len(s.p1)) for s, arc in zip(strands, arcs)]
    todo = [i for i, s in enumerate(strands) if tolerance > 0 and len(s.p1) >= 2]
    if not todo:
        return out
    orders, runs = _runs([strands[i] for i in todo], tolerance)
    rings = [Strand(*(getattr(strands[i], f)[o] for f in ("p1", "p2", "v1", "v2")), strands[i].open_ends)
             for i, o in zip(todo, orders)]
    joined = _joined(rings)
    first = np.concatenate([[0], np.cumsum(counts[todo])[:-1]])
    # Only runs of two segments or more have anything to merge: only they are sampled.
    size = runs[:, 2] - runs[:, 1]
    long = np.flatnonzero(size >= 2)
    seg, _ = _ranges(first[runs[long, 0]] + runs[long, 1], first[runs[long, 0]] + runs[long, 2])
    walked = np.concatenate([np.diff(arcs[i])[o] for i, o in zip(todo, orders)])
    samples = _Samples(Strand(joined.p1[seg], joined.p2[seg], joined.v1[seg], joined.v2[seg], False), size[long],
                       walked[seg])
    starts = [np.array([a]) for a in runs[:, 1]]
    for r, kept in zip(long, _kept(samples, size[long], tolerance)):
        starts[r] = runs[r, 1] + kept
    per_strand = np.split(np.arange(len(runs)), np.cumsum(np.bincount(runs[:, 0], minlength=len(todo)))[:-1])
    for i, ring, order, which in zip(todo, rings, orders, per_strand):
        kept = np.concatenate([starts[r] for r in which])
        s, count = strands[i], len(strands[i].p1)
        if not s.open_ends and len(kept) < 3:
            continue                                 # a ring keeps three vertices at least
        last = np.append(kept[1:], count) - 1
        out[i] = Simplified(Strand(ring.p1[kept], ring.p2[last], ring.v1[kept], ring.v2[last], s.open_ends),
                            arcs[i][order[kept]], count)
    return out
