"""Centre-line paths of straight runs and circular arcs, with exact normals.

A path is driven like a vehicle (start point, heading; go straight, turn on a
radius) and written as its geometry: a straight run one segment, an arc one
segment per quarter turn at most.  Arcs carry their radial normals, which
spherical interpolation reproduces exactly (a circle through its own points
and normals).  With a vertex spacing, the path is sampled as a surveyed
marking database holds its lines.
"""

import math

import numpy as np

ARC_STEP = 90.0     # degrees of turn per segment of an arc written as its geometry


def steps(length, spacing, least=1):
    """Segments for a piece of `length` metres: `least` as geometry (spacing
    None), else one per `spacing` metres (at least `least`)."""
    return least if spacing is None else max(least, math.ceil(length / spacing))


class Path:
    def __init__(self, start, heading_deg, spacing=None):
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
        n = steps(length, self.spacing)
        start, d = self.points[-1], self._dir()
        for k in range(1, n + 1):
            self.points.append(start + d * (length * k / n))
            self.normals.append(self._left())
        return self

    def turn(self, radius, angle_deg):
        """Arc of `radius` turning left (angle > 0) or right (angle < 0)."""
        angle = math.radians(angle_deg)
        n = steps(radius * abs(angle), self.spacing, math.ceil(abs(angle_deg) / ARC_STEP))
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
