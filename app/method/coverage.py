"""Coverage: how much of a pixel's footprint on the plane a band, ring or
dash pattern covers, by a box filter over the footprint (the smooth mode's
anti-aliasing, beyond the paper's binary predicates (24)-(25)).  The shader
has the same functions (shaders/method.glsl).
"""

import numpy as np

from aerotrace.method import geometry


def band_coverage(dist, w, fw):
    """(24)-(25) smooth: box filter of the band [-w, w] by a footprint of
    width fw at distance dist (the fraction of the footprint inside)."""
    return np.clip(np.minimum(dist + fw / 2, w) - np.maximum(dist - fw / 2, -w), 0.0, fw) / fw


def footprint(jx, jy, g):
    """Width of the box filter for a pixel's footprint (steps jx, jy on the
    plane) across the unit direction g: the box with the variance of the
    footprint's profile along g, the sum of boxes |jx.g| and |jy.g| wide
    (shaders/method.glsl says why not their sum)."""
    return np.hypot(geometry.dot(jx, g), geometry.dot(jy, g))


def ring_coverage(dist, r0, r1, fw):
    """Coverage of the ring r0 <= |d| < r1 (a plain line has r0 = 0)."""
    return band_coverage(dist, r1, fw) - np.where(r0 > 0, band_coverage(dist, r0, fw), 0.0)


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
