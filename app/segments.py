"""The segment table: every polyline flattened into one set of arrays.

Segment k is ``{{p1[k], v1[k]}, {p2[k], v2[k]}}`` (method.md (1)) of polyline
``polyline[k]``; the segments of a polyline are consecutive, in the map's order,
which is the draw order.  Styles live once per polyline.
"""

from dataclasses import dataclass

import numpy as np

from app import polylines
from app.color import srgb_to_linear

START_IS_END = 1   # flags: p1 is the free end of an open polyline
END_IS_END = 2     #        p2 is the free end of an open polyline
CAPS = {"round": 0, "butt": 1, "square": 2}


@dataclass(frozen=True)
class SegmentTable:
    p1: np.ndarray          # (N, 2) float64, map metres
    p2: np.ndarray
    v1: np.ndarray          # (N, 2) unit normals at p1, p2
    v2: np.ndarray
    polyline: np.ndarray    # (N,) int32
    flags: np.ndarray       # (N,) uint8, START_IS_END | END_IS_END
    color: np.ndarray       # (P, 4) linear RGB and alpha, per polyline
    half_width: np.ndarray  # (P,) the paper's w, metres
    cap: np.ndarray         # (P,) int8, CAPS values
    background: np.ndarray  # (3,) linear RGB of the plane
    sky: np.ndarray         # (3,) linear RGB above the horizon
    name: str = ""

    def __len__(self):
        return len(self.p1)

    @property
    def w(self):
        """Half-width of each segment's band."""
        return self.half_width[self.polyline]

    def bounds(self):
        """(min xy, max xy) of all end points."""
        pts = np.concatenate([self.p1, self.p2])
        return pts.min(axis=0), pts.max(axis=0)


def linear_rgba(rgba):
    rgba = np.asarray(rgba, dtype=np.float64)
    return np.concatenate([srgb_to_linear(rgba[..., :3]), rgba[..., 3:]], axis=-1)


def build(map_, corner_angle=polylines.DEFAULT_CORNER_ANGLE):
    """Map -> segment table (validating and deriving normals on the way)."""
    strands = polylines.prepare(map_, corner_angle)
    counts = [len(s.p1) for s in strands]
    flags = []
    for s in strands:
        f = np.zeros(len(s.p1), dtype=np.uint8)
        if s.open_ends:
            f[0] |= START_IS_END
            f[-1] |= END_IS_END
        flags.append(f)
    pls = map_.polylines
    return SegmentTable(
        p1=np.concatenate([s.p1 for s in strands]),
        p2=np.concatenate([s.p2 for s in strands]),
        v1=np.concatenate([s.v1 for s in strands]),
        v2=np.concatenate([s.v2 for s in strands]),
        polyline=np.repeat(np.arange(len(strands), dtype=np.int32), counts),
        flags=np.concatenate(flags),
        color=linear_rgba([pl.color for pl in pls]),
        half_width=np.array([pl.width / 2 for pl in pls], dtype=np.float64),
        cap=np.array([CAPS[pl.cap] for pl in pls], dtype=np.int8),
        background=linear_rgba(map_.background)[:3],
        sky=linear_rgba(map_.sky)[:3],
        name=map_.name,
    )
