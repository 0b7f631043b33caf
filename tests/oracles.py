"""Oracles that only the tests use: the winding number directly over all
edges (no grid), and how near a paper-mode pixel lies to a decision edge
(where float32 on the GPU and float64 here may decide it differently)."""

import numpy as np

from aerotrace import reference
from aerotrace.method import geometry, winding
from aerotrace.scene.segments import LINE


def winding_number(p, p1, p2, v1, v2):
    """The curve ring's winding number at p, directly over all edges (no grid):
    the oracle the cell method is tested against."""
    total = winding.chord_winding(p, p1, p2)
    for k in range(len(p1)):
        total += winding.lens(p, p1[k], p2[k], v1[k], v2[k])
    return total


FLOAT_SLACK = 2.0 ** -20   # a few float32 roundings, relative to a segment's length


def paper_edge_margin(table, grid, camera, size, curve_error=0.0):
    """For each pixel (top row first), the smallest distance in metres from its
    hit point to any edge of a paper-mode predicate of its candidates: the
    planes (2), the end circles (10) and the band edges of (24) at every ring
    radius, and the ends of dashes; for areas, an edge's chord and curve and
    the line from the cell's reference point through a vertex.  A float32
    shader may decide such a pixel the other way: its positions are relative
    to the pixel's cell, so their rounding grows with a segment's extent,
    and each candidate's distance is reduced by FLOAT_SLACK of its length;
    and by curve_error of its bulge, for a GPU whose sin (the reference
    circles' curvatures) is only that close (GLSL ES leaves it open)."""
    width, height = size
    _, t0, p0, _, _ = reference.hit_points(camera.validate(), width, height)
    t0, p0 = t0.reshape(-1), p0.reshape(-1, 2)
    pix, entry, count, cell, _ = reference.candidate_pairs(grid, t0, p0)
    marker, seg, polyline, _, _, _ = reference.decode(table, entry)
    margin = np.full(len(count), np.inf)
    edge = ~marker & (table.kind[polyline] != LINE)
    if edge.any():
        k = np.flatnonzero(edge)
        q, s = p0[pix[k]], seg[k]
        p1, p2 = table.p1[s], table.p2[s]
        qx, qy, h = geometry.chord_frame_coords(q, p1, p2)
        c1, c2, _ = geometry.circle_curvatures(p1, p2, table.v1[s], table.v2[s])
        curve = np.where(np.abs(qx) < h, np.abs(qy - geometry.curve_offset(c1, c2, h, np.clip(qx, -h, h))), np.inf)
        r = grid.reference_point(cell[pix[k]])
        d = q - r
        span = np.maximum(geometry.norm(d), 1e-300)
        to_path = np.minimum(np.abs(geometry.cross(d, p1 - r)), np.abs(geometry.cross(d, p2 - r))) / span
        slack = FLOAT_SLACK * geometry.norm(p2 - p1) + curve_error * geometry.bulge(c1, c2, h)
        np.minimum.at(margin, pix[k], np.minimum.reduce([np.abs(qy), curve, to_path]) - slack)
    line = ~marker & ~edge
    pix, seg = pix[line], seg[line]
    q = p0[pix]
    p1, p2, v1, v2 = table.p1[seg], table.p2[seg], table.v1[seg], table.v2[seg]
    pl = table.polyline[seg]
    length = geometry.norm(p2 - p1)
    f1, f2 = geometry.region_planes(q, p1, p2)
    edges = [np.abs(f1) / length, np.abs(f2) / length]
    inside = geometry.interpolation_region(q, p1, p2)
    w_guide = np.full(len(seg), np.inf)
    w_guide[inside] = geometry.guide_distance(q[inside], p1[inside], p2[inside], v1[inside], v2[inside])
    d1, d2 = geometry.norm(q - p1), geometry.norm(q - p2)
    for r in table.rings[pl].T:
        edges += [np.where(r > 0, np.abs(d - r), np.inf) for d in (d1, d2, w_guide)]
    dashed = np.flatnonzero((table.dash[pl, 0] > 0) & inside)
    if len(dashed):
        u, _, _ = geometry.chord_frame(p1[dashed], p2[dashed])
        x = geometry.dot(q[dashed] - (p1[dashed] + p2[dashed]) / 2, u)
        pattern = table.dash[pl[dashed]]
        m = np.mod(reference.arc_position(table, seg[dashed], x), pattern.sum(axis=1))
        ends = np.cumsum(pattern, axis=1)
        to_end = np.min(np.abs(m[:, None] - np.c_[np.zeros(len(m)), ends]), axis=1)
        dash_edge = np.full(len(seg), np.inf)
        dash_edge[dashed] = to_end
        edges.append(dash_edge)
    slack = FLOAT_SLACK * length + curve_error * geometry.bulge(*geometry.circle_curvatures(p1, p2, v1, v2))
    np.minimum.at(margin, pix, np.min(edges, axis=0) - slack)
    _nearest_switch(margin, pix, pl, np.where(inside, np.minimum(np.minimum(d1, d2), w_guide), np.inf), slack)
    return margin.reshape(height, width)[::-1]


def _nearest_switch(margin, pix, polyline, dist, slack):
    """The edge where a polyline's nearest segment at a pixel changes (its
    dash state and caps come from that segment): the gap between the two
    nearest of its candidates, where both are finite.  At a vertex both are
    the distance to it, and which one a float32 shader finds nearer may go
    either way."""
    if len(pix) < 2:
        return
    key = pix * (int(polyline.max(initial=0)) + 1) + polyline
    order = np.lexsort((dist, key))
    k, d = key[order], dist[order]
    second = np.flatnonzero(np.r_[False, k[1:] == k[:-1]] & np.r_[False, True, k[1:-1] != k[:-2]])
    second = second[np.isfinite(d[second])]        # the nearest is then finite too (sorted)
    s = slack[order]
    np.minimum.at(margin, pix[order][second], d[second] - d[second - 1] - s[second] - s[second - 1])
