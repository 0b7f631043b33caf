"""Coverage: how much of a pixel's footprint on the plane a band, ring or
dash pattern covers, filtered by the pixel's own square (the smooth mode's
anti-aliasing, beyond the paper's binary predicates (24)-(25)).  The shader
has the same functions (shaders/method.glsl).

Seen across a direction g, the footprint of a pixel with steps jx, jy on the
plane is the sum of two boxes, |jx.g| and |jy.g| wide: a trapezoid (its
profile), the exact filter of a straight edge by the pixel's square.  A
box filter of the same variance, narrower than the trapezoid's support, would
show a pixel that reaches just past a line's edge as wholly inside it, and a
box as wide as that support would blur it.  The lists reach a fringe beyond
each band, so the trace cuts the profile there and renormalises it (cut_filter):
the filter is then continuous where a band leaves the lists' reach, and the
cut's mass says how much of the footprint it holds.
"""

import numpy as np

from aerotrace.method import geometry


def footprint_profile(jx, jy, g):
    """The footprint's profile across the unit direction g: (a, b), the
    widths of its two boxes, the wider first."""
    x, y = np.abs(geometry.dot(jx, g)), np.abs(geometry.dot(jy, g))
    return np.stack([np.maximum(x, y), np.minimum(x, y)], axis=-1)


def cut_filter(f, reach):
    """A profile f as the trace filters it: cut at +-reach from its centre (a
    pixel's lists reach no farther beyond a band) and renormalised, as
    (a, b, reach, mass): mass, the share of the whole profile inside the cut
    (1 where it cuts nothing)."""
    a, b = np.maximum(f[..., 0], 1e-6), f[..., 1]
    r = np.minimum(reach, (a + b) / 2)
    return np.stack([a, b, r, 2 * profile_below(r, np.stack([a, b], axis=-1)) - 1], axis=-1)   # symmetric


def box_filter(fw):
    """The filter of a box fw wide, uncut."""
    return cut_filter(np.stack([fw, np.zeros_like(fw)], axis=-1), np.inf)


def profile_below(x, f):
    """The share of profile f = (a, b) that lies below x from its centre: the
    trapezoid's cumulative distribution, quadratic over its slopes (b wide),
    linear over its top."""
    a, b = f[..., 0], f[..., 1]
    support = (a + b) / 2
    e = support - np.minimum(np.abs(x), support)          # from the support's end
    ramp = np.where(e < b, e * e / (2 * np.maximum(b, 1e-30)), e - b / 2)
    upper = 1 - ramp / a
    return np.where(x >= 0, upper, 1 - upper)


def filter_below(x, g):
    """The share of a cut filter g (cut_filter) that lies below x from its
    centre (the cut's lower part, below -reach, is (1 - mass) / 2 of the profile)."""
    r, mass = g[..., 2], g[..., 3]
    return (profile_below(np.clip(x, -r, r), g[..., :2]) - (1 - mass) / 2) / mass


def band_coverage(dist, w, g):
    """(24)-(25) smooth: the share of a filter g (cut_filter) at distance dist that
    the band [-w, w] covers."""
    r = g[..., 2]
    inside = profile_below(np.clip(dist + w, -r, r), g[..., :2]) - profile_below(np.clip(dist - w, -r, r), g[..., :2])
    return inside / g[..., 3]


# The cosine from which two areas' edges count as parallel (overlap).
PARALLEL_FROM = 0.9


def overlap(a, b, facing):
    """The part of a pixel two areas share, of their covers a and b, by the
    dot product of their nearest edges' normals into them: exact for two
    half-planes with parallel edges under one filter (max(0, a + b - 1) facing
    apart, min(a, b) facing the same way), a b for edges that cross, between
    by the angle (smoothstep from PARALLEL_FROM).  Laid one over the other
    as if independent, areas that meet at an edge leave a seam along it."""
    parallel = np.where(facing < 0, np.maximum(0.0, a + b - 1.0), np.minimum(a, b))
    t = np.clip((np.abs(facing) - PARALLEL_FROM) / (1.0 - PARALLEL_FROM), 0.0, 1.0)
    return a * b + (parallel - a * b) * (t * t * (3.0 - 2.0 * t))


def footprint(jx, jy, g):
    """Length of the box filter for the dash pattern along the unit
    direction g (the curve's tangent): the box of the profile's variance."""
    return np.hypot(geometry.dot(jx, g), geometry.dot(jy, g))


def ring_coverage(dist, r0, r1, g):
    """Coverage of the ring r0 <= |d| < r1 (a plain line has r0 = 0)."""
    return band_coverage(dist, r1, g) - np.where(r0 > 0, band_coverage(dist, r0, g), 0.0)


def dash_on_measure(s, dash):
    """Measure of the pattern's "on" part in [0, s]; dash is (..., 4): on, off, on, off."""
    period = dash.sum(axis=-1)
    turns = np.floor(s / period)
    m = s - turns * period
    return (turns * (dash[..., 0] + dash[..., 2]) + np.clip(m, 0.0, dash[..., 0])
            + np.clip(m - dash[..., 0] - dash[..., 1], 0.0, dash[..., 2]))


def dash_coverage(s, dash, fw):
    """Box filter of the dash pattern over a footprint of length fw along the curve."""
    return (dash_on_measure(s + fw / 2, dash) - dash_on_measure(s - fw / 2, dash)) / fw


def dash_on(s, dash):
    """Paper mode: whether arc length s falls on a dash."""
    m = np.mod(s, dash.sum(axis=-1))
    return (m < dash[..., 0]) | ((m >= dash[..., 0] + dash[..., 1]) & (m < dash[..., :3].sum(axis=-1)))
