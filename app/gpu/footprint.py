"""Who draws a pixel's footprint on the plane: the trace, the far field, or
the trace with the far field's correction along the footprint's long side
(aerotrace.gpu.farfield says why).  The weights are farfield.glsl's far_weight
and along_weight; app/gpu/visibility.py bounds them per square of the image.
"""

import numpy as np

from aerotrace.color import LUMA

# The far field's share of a pixel: 0 up to FAR_FROM aa_margin of the footprint's short
# side, 1 from FAR_ALL (farfield.glsl far_weight); the correction along the long side: 0 up
# to ALONG_FROM aa_margin of the long side, 1 from ALONG_ALL (along_weight).  Both start
# where the trace's filter is clamped (2 aa_margin, 2 m): below it the trace filters the
# whole footprint.  Chosen by the fidelity benchmark (aerotrace.bench.fidelity,
# docs/performance.md).
FAR_FROM, FAR_ALL = 2.0, 4.0
ALONG_FROM, ALONG_ALL = 2.0, 4.0
# Taps along the long side, at most (odd: the middle one lies at the hit point): for a
# pixel the far field takes part of, and for one that takes the correction alone.  A tap's
# texels are a fraction of the spacing of taps along a long footprint, so fewer taps leave
# gaps between them: a line across the footprint falls into one, or under a tap at twice
# its share, and the middle tap (the correction's `here`) is wider than the trace's view
# of the hit point.  From 3 and 5: with the pair on a slant (below) and areas that meet
# sharing the pixel, the 600 benchmark cameras' wrong pixels went from 27 to 5
# (docs/performance.md).
FAR_MAX_TAPS, ALONG_MAX_TAPS = 5, 7
# Linear luminance: taps whose path along the long side swings this much beyond their
# range (lines across the footprint, repeated, that the trace samples) give the pixel
# their mean instead of the trace's detail.
ALIAS_SPREAD = 0.2
# How soon the correction along the long side cuts the traced detail of lines whose
# filter the trace holds to 2 aa_margin (pixel.glsl along_corrected, seen): in full from
# this share of the correction's ramp on, so that it starts without a step where the base
# pass routes pixels to the corrected variants (share above 0).
SEEN_GATE = 4.0
# Mip levels below the filter's own: for the far field's share of a pixel, with the
# offset of a tap's pair across the long axis in filter widths (farfield.glsl tap);
# for the correction along the long side, of its lone taps.  A level's texels are box
# averages under a bilinear tent as wide again: sampled 1.5 levels down, a lone tap keeps
# the lines a far pixel still resolves (high and oblique: edge error 4.4 -> 3.5 levels,
# sharpness 0.94 -> 0.98 against one level down) but shows a line finer than the pixel at
# twice its share (a wrong colour, brighter than anything the pixel's box holds); the
# pair, 1.75 levels down, keeps the sharpness and spreads the peak.  The pair lies on a
# diagonal where there are several taps: FAR_ALONG of their spacing along the axis too, so
# that the taps' positions along it are twice as many as the taps, and a line across the
# footprint is not caught by one tap or missed between two.  Chosen by the 600 benchmark
# cameras (aerotrace.bench.cameras; docs/performance.md) and the fixed views.
FAR_LOD_BIAS, FAR_ACROSS, FAR_ALONG = -1.75, 0.2, 0.2
ALONG_LOD_BIAS = -1.5


def weights(jx, jy, aa_margin, scale=1.0):
    """(far, along) of footprints with steps jx, jy (..., 2), as farfield.glsl's
    far_weight and along_weight times (1 - far): the far field's share of
    each pixel and the share of the correction along its long side; scale,
    the picture's pixel side over the sample's (far_scale)."""
    lx, ly = scale * np.linalg.norm(jx, axis=-1), scale * np.linalg.norm(jy, axis=-1)
    ramp = lambda side, lo, hi: np.clip((side / aa_margin - lo) / (hi - lo), 0.0, 1.0)
    far = ramp(np.minimum(lx, ly), FAR_FROM, FAR_ALL)
    return far, ramp(np.maximum(lx, ly), ALONG_FROM, ALONG_ALL) * (1.0 - far)


def least_width(lx, ly, dist, texel, aa_margin, scale=1.0):
    """A lower bound on the width far_mean filters a footprint at (its
    sides' lengths lx, ly, its hit point dist from the point below the eye, the
    pyramid's base texel; aa_margin and scale as for ``weights``): the sides
    as axes_of keeps them within dist; the width is the short side or the
    long side over the taps, whose count rounds long / max(short, texel) up
    to an odd number (so at most 2 more), within the most taps (fewer where
    the far field takes part of the pixel)."""
    long_side = np.minimum(np.maximum(lx, ly), dist)
    short_side = np.minimum(np.minimum(lx, ly), long_side)
    far_part = scale * np.minimum(lx, ly) > FAR_FROM * aa_margin
    taps = np.minimum(long_side / np.maximum(short_side, texel) + 2.0, np.where(far_part, FAR_MAX_TAPS, ALONG_MAX_TAPS))
    return np.maximum(short_side, long_side / taps)


def shader_defines():
    """The far field's constants as #defines for farfield.glsl."""
    return {"FAR_FROM": repr(FAR_FROM), "FAR_ALL": repr(FAR_ALL), "ALONG_FROM": repr(ALONG_FROM),
            "ALONG_ALL": repr(ALONG_ALL), "FAR_MAX_TAPS": FAR_MAX_TAPS, "ALONG_MAX_TAPS": ALONG_MAX_TAPS,
            "FAR_LOD_BIAS": repr(FAR_LOD_BIAS), "FAR_ACROSS": repr(FAR_ACROSS), "FAR_ALONG": repr(FAR_ALONG),
            "ALONG_LOD_BIAS": repr(ALONG_LOD_BIAS), "ALIAS_SPREAD": repr(ALIAS_SPREAD), "SEEN_GATE": repr(SEEN_GATE),
            "LUMINANCE": f"vec3{tuple(LUMA)}"}
