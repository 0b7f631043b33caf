"""Centre-line paths of straight runs and circular arcs, with exact normals.

A path is driven like a vehicle (start point, heading; go straight, turn on a
radius) and sampled at a vertex spacing, as a surveyed marking database holds
its lines.  Arcs carry their radial normals, which spherical interpolation
reproduces exactly (a circle through its own points and normals).
"""

import math

import numpy as np


class Path:
    def __init__(self, start, heading_deg, spacing=1.0):
        self.points = [np.asarray(start, dtype=np.float64)]
        self.heading = math.radians(heading_deg)
        self.normals = [self._left()]
        self.spacing = spacing

    def _left(self):
        return np.array([-math.sin(self.heading), math.cos(self.heading)])

    def _dir(self):
        return np.array([math.cos(self.heading), math.sin(self.heading)])

    @property
    def end(self):
        return self.points[-1]

    def straight(self, length):
        n = max(1, math.ceil(length / self.spacing))
        start, d = self.points[-1], self._dir()
        for k in range(1, n + 1):
            self.points.append(start + d * (length * k / n))
            self.normals.append(self._left())
        return self

    def turn(self, radius, angle_deg):
        """Arc of `radius` turning left (angle > 0) or right (angle < 0)."""
        angle = math.radians(angle_deg)
        n = max(2, math.ceil(radius * abs(angle) / self.spacing))
        side = 1.0 if angle > 0 else -1.0
        centre = self.points[-1] + self._left() * radius * side
        h0 = self.heading
        for k in range(1, n + 1):
            self.heading = h0 + angle * k / n
            self.points.append(centre - self._left() * radius * side)
            self.normals.append(self._left())
        return self

    def arrays(self, offset=0.0):
        """(points, normals); offset > 0 gives the parallel curve to the left."""
        pts, nrm = np.array(self.points), np.array(self.normals)
        return pts + nrm * offset, nrm


def polyline(points, normals=None, **style):
    """A map-file polyline entry (coordinates rounded to the millimetre)."""
    entry = {"points": np.round(np.asarray(points, float), 3).tolist()}
    if normals is not None:
        normals = np.asarray(normals, float)
        entry["normals"] = np.round(normals / np.linalg.norm(normals, axis=1)[:, None], 7).tolist()
    entry.update(style)
    return entry


def path_line(path, offset=0.0, **style):
    pts, nrm = path.arrays(offset)
    return polyline(pts, nrm, **style)


def rectangle(a, b, width, extend=(0.0, 0.0)):
    """Corners of the width-wide rectangle along a -> b (a runway's pavement),
    lengthened by extend[0] before a and extend[1] beyond b."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    u = (b - a) / np.linalg.norm(b - a)
    n = np.array([-u[1], u[0]]) * width / 2
    a, b = a - u * extend[0], b + u * extend[1]
    return [a - n, b - n, b + n, a + n]


def bar(a, b, width, **style):
    """A painted rectangle from a to b (centre line) as a butt-capped line."""
    return polyline([a, b], width=width, cap="butt", **style)
