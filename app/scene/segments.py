"""The segment table: every polyline flattened into one set of arrays.

Segment k is ``{{p1[k], v1[k]}, {p2[k], v2[k]}}`` (method.md (1)) of polyline
``polyline[k]``.  Polylines are numbered in draw order and their segments are
consecutive, so segment order is draw order: the map's areas first (each one
"polyline" whose segments are the edges of all its rings; ``kind`` says its
fill rule), by their ``order`` then file order, then its lines likewise.
Styles live once per polyline.

Normals are stored as the angle alpha_k between v_k and the chord's normal,
quantised to 16 bits over (-90, 90) degrees; the table holds the quantised
normals, so the shader and the reference see exactly the same curve.
"""

import io
from dataclasses import dataclass, fields, replace

import numpy as np

from aerotrace import checks

from aerotrace.method import geometry
from aerotrace.map import polylines, simplify
from aerotrace.color import srgb_to_linear
from aerotrace.contract import ANGLE_STEPS, CAPS, END_IS_END, KINDS, LINE, START_IS_END, SURFACE_CODES

# SegmentTable's arrays by what a row of them is: a segment's (besides
# `polyline`, which numbers them) or a polyline's.
PER_SEGMENT = ("p1", "p2", "v1", "v2", "alpha", "s0", "flags")
PER_POLYLINE = ("color", "border", "rings", "dash", "dash_phase", "cap", "source_index", "kind", "surface")


@dataclass(frozen=True)
class SegmentTable:
    p1: np.ndarray          # (N, 2) float64, map metres
    p2: np.ndarray
    v1: np.ndarray          # (N, 2) unit normals at p1, p2 (on the chord normal's side)
    v2: np.ndarray
    alpha: np.ndarray       # (N, 2) int16: the normals' angles from the chord normal, quantised
    s0: np.ndarray          # (N,) arc length along the polyline at p1 (geometry.arc_length)
    polyline: np.ndarray    # (N,) int32, in draw order
    flags: np.ndarray       # (N,) uint8, START_IS_END | END_IS_END
    color: np.ndarray       # (P, 4) linear RGB and alpha of the line, per polyline
    border: np.ndarray      # (P, 4) linear RGB and alpha of its border (alpha 0: none)
    rings: np.ndarray       # (P, 4) |distance| bands from the centre curve: line [r0, r1), border [b0, b1)
    dash: np.ndarray        # (P, 4) on, off, on, off metres; all 0: solid
    dash_phase: np.ndarray  # (P,)
    cap: np.ndarray         # (P,) int8, CAPS values
    background: np.ndarray  # (3,) linear RGB of the plane
    sky: np.ndarray         # (3,) linear RGB above the horizon
    source_index: np.ndarray  # (P,) the polyline's index in the map file (in its areas, for a fill)
    kind: np.ndarray        # (P,) int8: LINE, or the fill rule of an area
    surface: np.ndarray     # (P,) int8: SURFACE_CODES value of an area (0 for lines)
    ground: int = 0         # SURFACE_CODES value of the background
    name: str = ""
    given: int = 0          # segments the map gave, before simplification

    def __post_init__(self):
        checks.read_only(self)

    def to_bytes(self):
        """The table as an uncompressed .npz (the cache's entry)."""
        out = io.BytesIO()
        np.savez(out, **{f.name: np.asarray(getattr(self, f.name)) for f in fields(self)})
        return out.getvalue()

    @classmethod
    def from_bytes(cls, data):
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            values = {f.name: z[f.name] for f in fields(cls)}
        return cls(**{k: v.item() if k in ("ground", "name", "given") else v for k, v in values.items()})

    def __len__(self):
        return len(self.p1)

    @property
    def half_width(self):
        """Outer radius of each polyline's painted band (the paper's w for a plain line)."""
        return np.maximum(self.rings[:, 1], self.rings[:, 3])

    @property
    def w(self):
        """Outer radius of each segment's band."""
        return self.half_width[self.polyline]

    def bounds(self):
        """(min xy, max xy) of all end points."""
        pts = np.concatenate([self.p1, self.p2])
        return pts.min(axis=0), pts.max(axis=0)

    def of_polylines(self, kept):
        """The table of the polylines `kept` (ascending numbers) alone, renumbered in that order."""
        keep = np.isin(self.polyline, kept)
        renumber = np.full(len(self.color), -1, np.int64)
        renumber[kept] = np.arange(len(kept))
        rows = {name: getattr(self, name)[keep] for name in PER_SEGMENT}
        rows.update({name: getattr(self, name)[kept] for name in PER_POLYLINE})
        return replace(self, polyline=renumber[self.polyline[keep]].astype(np.int32), **rows)

    def copies(self, shifts):
        """The table drawn again moved by each of shifts ((K, 2) metres), one copy after another."""
        shifts = np.asarray(shifts, float)
        again = lambda name: np.concatenate([getattr(self, name)] * len(shifts))
        count = len(self.color)
        return replace(self, p1=np.concatenate([self.p1 + s for s in shifts]),
                       p2=np.concatenate([self.p2 + s for s in shifts]),
                       polyline=np.concatenate([self.polyline + k * count for k in range(len(shifts))]).astype(np.int32),
                       **{name: again(name) for name in PER_SEGMENT[2:] + PER_POLYLINE})


def linear_rgba(rgba):
    rgba = np.asarray(rgba, dtype=np.float64)
    return np.concatenate([srgb_to_linear(rgba[..., :3]), rgba[..., 3:]], axis=-1)


def quantise_normals(p1, p2, v1, v2):
    """alpha_k = angle from the chord normal n to v_k (v_k flipped onto n's side),
    in 1/ANGLE_STEPS of 90 degrees; and the normals those angles give back."""
    u, n, _ = geometry.chord_frame(p1, p2)
    out_alpha, out_v = [], []
    for v in (v1, v2):
        side = np.where(geometry.dot(v, n) < 0, -1.0, 1.0)[:, None]
        v = v * side
        alpha = np.arctan2(geometry.dot(v, u), geometry.dot(v, n))
        q = np.clip(np.round(alpha / (np.pi / 2) * ANGLE_STEPS), -ANGLE_STEPS, ANGLE_STEPS).astype(np.int16)
        a = q.astype(np.float64) * (np.pi / 2) / ANGLE_STEPS
        out_alpha.append(q)
        out_v.append(n * np.cos(a)[:, None] + u * np.sin(a)[:, None])
    return np.stack(out_alpha, axis=1), out_v[0], out_v[1]


def rings_of(pl):
    """The |distance| bands of a polyline's line and border (see SegmentTable.rings)."""
    if pl.double:
        r0, r1 = pl.double / 2, pl.double / 2 + pl.width
    else:
        r0, r1 = 0.0, pl.width / 2
    b = pl.border_width
    return (r0, r1, max(r0 - b, 0.0) if b else 0.0, r1 + b if b else 0.0)


def _draw_order(items):
    return sorted(range(len(items)), key=lambda i: (items[i].order, i))


def _segments(traced):
    """The segment rows of the traced strands, a strand per polyline (an
    area's rings one after another): ends, quantised normals, the arc length
    along the given curve at each start (simplify.Simplified.s0; an area's
    rings are not dashed), the polyline's number and the free-end flags."""
    strands = [polylines.Strand(*(np.concatenate([getattr(t.strand, f) for t in ts]) for f in ("p1", "p2", "v1", "v2")),
                                open_ends=ts[0].strand.open_ends) for ts in traced]
    counts = [len(s.p1) for s in strands]
    flags = []
    for s in strands:
        f = np.zeros(len(s.p1), dtype=np.uint8)
        if s.open_ends:
            f[0] |= START_IS_END
            f[-1] |= END_IS_END
        flags.append(f)
    p1 = np.concatenate([s.p1 for s in strands])
    p2 = np.concatenate([s.p2 for s in strands])
    alpha, v1, v2 = quantise_normals(p1, p2, np.concatenate([s.v1 for s in strands]),
                                     np.concatenate([s.v2 for s in strands]))
    return {"p1": p1, "p2": p2, "v1": v1, "v2": v2, "alpha": alpha,
            "s0": np.concatenate([t.s0 for ts in traced for t in ts]),
            "polyline": np.repeat(np.arange(len(strands), dtype=np.int32), counts), "flags": np.concatenate(flags)}


def build(map_, corner_angle=polylines.DEFAULT_CORNER_ANGLE, tolerance=simplify.DEFAULT_TOLERANCE):
    """Map -> segment table (validating, deriving normals and simplifying within
    tolerance metres on the way)."""
    line_strands = polylines.prepare(map_, corner_angle)
    area_rings = polylines.prepare_areas(map_, corner_angle)
    areas_order, lines_order = _draw_order(map_.areas), _draw_order(map_.polylines)
    areas = [map_.areas[i] for i in areas_order]
    pls = [map_.polylines[i] for i in lines_order]
    # One strand per area (its rings' edges one after another), then one per line.
    groups = [area_rings[i] for i in areas_order] + [[line_strands[i]] for i in lines_order]
    flat = iter(simplify.simplify_all([s for g in groups for s in g], tolerance))
    traced = [[next(flat) for _ in g] for g in groups]
    dash = np.zeros((len(traced), 4))
    for i, pl in enumerate(pls, start=len(areas)):
        dash[i, :len(pl.dash)] = pl.dash
    none = (0.0, 0.0, 0.0, 0.0)
    return SegmentTable(
        **_segments(traced),
        color=linear_rgba([a.color for a in areas] + [pl.color for pl in pls]).reshape(-1, 4),
        border=linear_rgba([none] * len(areas) + [pl.border_color if pl.border_width else none for pl in pls]).reshape(-1, 4),
        rings=np.array([none] * len(areas) + [rings_of(pl) for pl in pls], dtype=np.float64).reshape(-1, 4),
        dash=dash,
        # The phase within one period of its pattern (float64 here): the
        # GPU's float32 keeps only a period's worth of it exact.
        dash_phase=np.array([0.0] * len(areas) + [pl.dash_phase % sum(pl.dash) if pl.dash else 0.0 for pl in pls],
                            dtype=np.float64),
        cap=np.array([0] * len(areas) + [CAPS[pl.cap] for pl in pls], dtype=np.int8),
        background=linear_rgba(map_.background)[:3],
        sky=linear_rgba(map_.sky)[:3],
        source_index=np.array(areas_order + lines_order, dtype=np.int64),
        kind=np.array([KINDS[a.fill_rule] for a in areas] + [LINE] * len(pls), dtype=np.int8),
        surface=np.array([SURFACE_CODES[a.surface] for a in areas] + [0] * len(pls), dtype=np.int8),
        ground=SURFACE_CODES[map_.ground],
        name=map_.name,
        given=sum(t.given for ts in traced for t in ts),
    )
