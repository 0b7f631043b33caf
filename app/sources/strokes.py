"""A stroke font for runway designators: digits and the letters L, C, R.

Glyphs are centre lines in a box 4 units wide and 9 high (1 unit = 1 m at the
9 m character height of Annex 14, Figure 5-3); curved strokes are given by a
few points and smoothed by spherical interpolation like any marking.
"""

import numpy as np


def _oval(cx, cy, rx, ry, n=10, start=90.0):
    a = np.radians(start + np.arange(n) * 360.0 / n)
    return [(cx + rx * np.cos(t), cy + ry * np.sin(t)) for t in a]


_SIX = [(3.4, 8.2), (2.5, 8.95), (1.3, 8.8), (0.5, 7.4), (0.4, 4.5), (0.5, 1.6), (1.3, 0.2), (2.7, 0.2),
        (3.5, 1.5), (3.55, 3.3), (2.8, 4.8), (1.4, 4.9), (0.45, 3.6)]

# Each glyph: list of (points, closed).
GLYPHS = {
    "0": [(_oval(2.0, 4.5, 1.6, 4.0), True)],
    "1": [([(1.0, 7.8), (2.2, 9.0), (2.2, 0.0)], False)],
    "2": [([(0.45, 7.0), (0.9, 8.4), (2.0, 9.0), (3.1, 8.5), (3.55, 7.2), (3.1, 5.6), (0.4, 0.0), (3.6, 0.0)], False)],
    "3": [([(0.4, 8.2), (1.4, 8.95), (2.7, 8.9), (3.45, 7.9), (3.3, 6.3), (2.3, 5.0), (1.3, 4.8)], False),
          ([(2.3, 5.0), (3.4, 4.0), (3.55, 1.9), (2.8, 0.3), (1.5, 0.0), (0.35, 0.8)], False)],
    "4": [([(2.9, 0.0), (2.9, 9.0), (0.3, 2.8), (3.8, 2.8)], False)],
    "5": [([(3.5, 9.0), (0.7, 9.0), (0.5, 5.0), (1.7, 5.6), (2.9, 5.4), (3.55, 4.2), (3.55, 1.6), (2.8, 0.3),
            (1.5, 0.0), (0.35, 0.8)], False)],
    "6": [(_SIX, False)],
    "7": [([(0.4, 9.0), (3.6, 9.0), (1.4, 0.0)], False)],
    "8": [(_oval(2.0, 6.85, 1.4, 2.05), True), (_oval(2.0, 2.4, 1.7, 2.4, start=-90.0), True)],
    "9": [([(4.0 - x, 9.0 - y) for x, y in _SIX], False)],
    "L": [([(0.6, 9.0), (0.6, 0.0), (3.6, 0.0)], False)],
    "C": [([(3.5, 7.6), (2.6, 8.9), (1.3, 8.85), (0.45, 7.2), (0.4, 4.5), (0.45, 1.8), (1.3, 0.15), (2.6, 0.1),
            (3.5, 1.4)], False)],
    "R": [([(0.6, 0.0), (0.6, 9.0), (2.3, 9.0), (3.3, 8.3), (3.5, 6.8), (3.0, 5.4), (2.1, 4.9), (0.6, 4.9)], False),
          ([(2.0, 4.9), (3.6, 0.0)], False)],
}
WIDTH, HEIGHT = 4.0, 9.0
# Glyph turns of up to this many degrees are smoothed; sharper ones stay corners.
CORNER_ANGLE = 60.0


def text_strokes(text, origin, right, up, height=9.0, gap=1.5):
    """Strokes of a line of glyphs, centred on `origin` across `right`, its
    baseline at origin, growing along `up` (unit vectors on the plane)."""
    scale = height / HEIGHT
    advance = (WIDTH + gap / scale)
    total = advance * len(text) - gap / scale
    origin, right, up = (np.asarray(v, float) for v in (origin, right, up))
    strokes = []
    for i, ch in enumerate(text):
        x0 = i * advance - total / 2
        for pts, closed in GLYPHS[ch]:
            p = np.array(pts, float)
            world = origin + np.outer((p[:, 0] + x0) * scale, right) + np.outer(p[:, 1] * scale, up)
            strokes.append((world, closed))
    return strokes
