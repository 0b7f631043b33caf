"""The method's geometry against closed forms and against itself."""

import numpy as np
import pytest

from aerotrace import data
from aerotrace.method import coverage, geometry as g
from aerotrace.map import mapfile, polylines

rng = np.random.default_rng(20261213)


def rotate(v, angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def random_segments(n, max_tilt=1.5):
    p1 = rng.uniform(-50, 50, (n, 2))
    p2 = p1 + rng.uniform(-20, 20, (n, 2))
    _, normal, _ = g.chord_frame(p1, p2)
    side = rng.choice([-1.0, 1.0], (n, 1))   # the circle does not depend on the normal's sign
    v1 = side * rotate(normal, rng.uniform(-max_tilt, max_tilt, n))
    v2 = side * rotate(normal, rng.uniform(-max_tilt, max_tilt, n))
    return p1, p2, v1, v2


def test_closed_form_equals_literal_root_choice():
    """(18)-(22) solved literally and method.md's closed form give the same curve point."""
    p1, p2, v1, v2 = random_segments(5000)
    t = rng.uniform(0.001, 0.999, len(p1))
    _, n, length = g.chord_frame(p1, p2)
    p0 = p1 + (p2 - p1) * t[:, None] + n * rng.uniform(-10, 10, (len(p1), 1))
    literal = g.curve_point_literal(p0, p1, p2, v1, v2)
    closed = g.curve_points(p1, p2, v1, v2, t)
    assert np.abs(literal - closed).max() < 1e-9 * max(1.0, np.abs(p1).max())


def test_literal_roots_lie_on_both_circles_and_on_the_far_side():
    p1, p2, v1, v2 = random_segments(2000)
    t = rng.uniform(0.01, 0.99, len(p1))
    _, n, _ = g.chord_frame(p1, p2)
    p0 = p1 + (p2 - p1) * t[:, None] + n * rng.uniform(-1, 1, (len(p1), 1))   # inside the region (9)
    s1, s2, tt, foot = g.guide_offsets(p0, p1, p2, v1, v2)
    o1, r1, o2, r2 = g.reference_circles(p1, p2, v1, v2)
    for s, o, r in ((s1, o1, r1), (s2, o2, r2)):
        moderate = r < 200     # a huge radius loses digits to cancellation in (18)
        assert np.allclose(g.norm(foot + s - o)[moderate], r[moderate], rtol=1e-9)
        # the chosen root is on the other side of the chord from the centre: the minor arc
        assert np.all(g.dot(s, n) * g.dot(o - (p1 + p2) / 2, n) <= 1e-9)


def test_end_points_and_straight_limit():
    p1, p2, v1, v2 = random_segments(500)
    assert np.allclose(g.curve_points(p1, p2, v1, v2, np.zeros(500)), p1, atol=1e-9)
    assert np.allclose(g.curve_points(p1, p2, v1, v2, np.ones(500)), p2, atol=1e-9)
    _, n, _ = g.chord_frame(p1, p2)
    t = rng.uniform(0, 1, 500)
    straight = g.curve_points(p1, p2, n, n, t)
    assert np.allclose(straight, p1 + (p2 - p1) * t[:, None], atol=1e-9)


def test_circle_with_exact_normals_is_reproduced_exactly():
    """Points of a circle with their radial normals: every segment's two reference
    circles are the circle itself, so the curve lies on it."""
    centre, radius = np.array([3.0, -2.0]), 7.5
    angles = np.sort(rng.uniform(0, 2 * np.pi, 11))
    pts = centre + radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    normals = (pts - centre) / radius
    p1, p2 = pts, np.roll(pts, -1, axis=0)
    v1, v2 = normals, np.roll(normals, -1, axis=0)
    keep = g.dot(v1, p2 - p1) ** 2 < 0.99 * g.dot(p2 - p1, p2 - p1)   # arcs under 180 degrees
    t = np.linspace(0, 1, 101)
    curve = g.curve_points(p1[keep, None], p2[keep, None], v1[keep, None], v2[keep, None], t)
    assert np.abs(g.norm(curve - centre) - radius).max() < 1e-9


def ellipse_distance(points, a, b):
    """Distance from points to the ellipse x^2/a^2 + y^2/b^2 = 1 (dense search + Newton)."""
    th = np.linspace(0, 2 * np.pi, 3601)
    e = np.stack([a * np.cos(th), b * np.sin(th)], axis=-1)
    best = th[np.argmin(((points[:, None, :] - e[None]) ** 2).sum(-1), axis=1)]
    x, y = points[:, 0], points[:, 1]
    for _ in range(20):   # minimise |E(th) - p|^2 in th
        c, s = np.cos(best), np.sin(best)
        f = (a * c - x) * (-a * s) + (b * s - y) * (b * c)
        fp = (a * s) ** 2 + (b * c) ** 2 + (a * c - x) * (-a * c) + (b * s - y) * (-b * s)
        best = best - f / fp
    return np.hypot(a * np.cos(best) - x, b * np.sin(best) - y)


def test_fig3_ellipse_from_six_points():
    """The paper's Fig. 3: six points of the ellipse a = 4, b = 2 with its normals."""
    m = mapfile.load(data.path("fig3.json"))
    s = polylines.strand(m.polylines[0], m.source, 0)
    t = np.linspace(0, 1, 201)
    curve = g.curve_points(s.p1[:, None], s.p2[:, None], s.v1[:, None], s.v2[:, None], t).reshape(-1, 2)
    chords = (s.p1[:, None] + (s.p2 - s.p1)[:, None] * t[:, None]).reshape(-1, 2)
    curve_error = ellipse_distance(curve, 4.0, 2.0).max()
    chord_error = ellipse_distance(chords, 4.0, 2.0).max()
    assert curve_error < 0.06
    assert chord_error / curve_error > 6.5


def test_g1_at_shared_vertices():
    """Consecutive segments of a smoothed polyline meet with one tangent (C0 and C1)."""
    m = mapfile.load(data.path("fig1.json"))
    s = polylines.strand(m.polylines[0], m.source, 0, corner_angle=180.0)
    eps = 1e-6
    end = g.curve_points(s.p1, s.p2, s.v1, s.v2, np.full(len(s.p1), 1.0))
    before = g.curve_points(s.p1, s.p2, s.v1, s.v2, np.full(len(s.p1), 1.0 - eps))
    nxt = np.roll(np.arange(len(s.p1)), -1)
    start = g.curve_points(s.p1[nxt], s.p2[nxt], s.v1[nxt], s.v2[nxt], np.zeros(len(s.p1)))
    after = g.curve_points(s.p1[nxt], s.p2[nxt], s.v1[nxt], s.v2[nxt], np.full(len(s.p1), eps))
    assert np.abs(end - start).max() < 1e-12
    t_in = (end - before) / g.norm(end - before)[:, None]
    t_out = (after - start) / g.norm(after - start)[:, None]
    assert g.dot(t_in, t_out).min() > 1 - 1e-9
    # and the tangent there is perpendicular to the shared normal
    assert np.abs(g.dot(t_in, s.v2)).max() < 1e-5


def test_bulge_bounds_the_curve():
    p1, p2, v1, v2 = random_segments(2000)
    c1, c2, h = g.circle_curvatures(p1, p2, v1, v2)
    x = np.linspace(-1, 1, 201)[None, :] * h[:, None]
    offset = np.abs(g.curve_offset(c1[:, None], c2[:, None], h[:, None], x)).max(axis=1)
    assert np.all(offset <= g.bulge(c1, c2, h) * (1 + 1e-12) + 1e-12)


def test_true_distance_against_dense_sampling():
    p1, p2, v1, v2 = random_segments(300)
    p0 = (p1 + p2) / 2 + rng.uniform(-15, 15, (300, 2))
    dist, _ = g.true_distance(p0, p1, p2, v1, v2)
    dense = g.curve_points(p1[:, None], p2[:, None], v1[:, None], v2[:, None], np.linspace(0, 1, 20001))
    brute = g.norm(dense - p0[:, None]).min(axis=1)
    assert np.all(dist <= brute + 1e-8)
    assert np.abs(dist - brute).max() < 1e-5


def test_paper_predicate_on_a_straight_segment():
    """On a straight chord (25) is the slab-clipped band |y| < w, plus the end disks inside the slab."""
    p1, p2 = np.array([[0.0, 0.0]]), np.array([[10.0, 0.0]])
    n = np.array([[0.0, 1.0]])
    pts = np.array([[5, 0.09], [5, 0.11], [-0.05, 0.0], [0.05, 0.099], [10.05, 0.0]])
    got = g.paper_predicate(pts, p1, p2, n, n, 0.1)
    assert got.tolist() == [True, False, False, True, False]


@pytest.mark.parametrize("tilt", [0.3, 1.0, 1.45])
def test_guide_distance_is_at_least_true_distance(tilt):
    """(24) measures along the guide line, never shorter than the true distance."""
    p1, p2, v1, v2 = random_segments(500, max_tilt=tilt)
    t = rng.uniform(0.05, 0.95, 500)
    _, n, _ = g.chord_frame(p1, p2)
    p0 = g.curve_points(p1, p2, v1, v2, t) + n * rng.uniform(-0.5, 0.5, (500, 1))
    true, _ = g.true_distance(p0, p1, p2, v1, v2)
    assert np.all(g.guide_distance(p0, p1, p2, v1, v2) >= true - 1e-9)


def test_first_order_distance_where_the_shader_skips_newton():
    """The shader takes the foot point's first-order distance |q.y - Y| /
    sqrt(1 + Y'^2) without Newton steps where k reach^2 / 2 <= 1e-5 m
    (method.glsl, closest_on_curve): there it is within that bound of the
    true distance, for points within reach of the chord."""
    rng = np.random.default_rng(7)
    n = 400
    length = rng.uniform(0.2, 6.0, n)
    reach = rng.uniform(0.05, 0.8, n)
    k_max = 2e-5 / reach ** 2                          # curvature at the bound
    p1 = np.zeros((n, 2))
    p2 = np.stack([length, np.zeros(n)], axis=1)
    # Normals tilted so that the reference circles' curvature stays under k_max.
    tilt = np.arcsin(np.clip(rng.uniform(-1, 1, (n, 2)) * k_max[:, None] * length[:, None] / 2, -1, 1))
    v1 = np.stack([np.sin(tilt[:, 0]), np.cos(tilt[:, 0])], axis=1)
    v2 = np.stack([-np.sin(tilt[:, 1]), np.cos(tilt[:, 1])], axis=1)
    c1, c2, h = g.circle_curvatures(p1, p2, v1, v2)
    assert (np.maximum(abs(c1), abs(c2)) * reach ** 2 / 2 <= 1e-5 + 1e-12).all()
    x = rng.uniform(0.0, 1.0, n) * length
    y = rng.uniform(-1, 1, n) * reach
    p0 = np.stack([x, y], axis=1)
    xc = x - h                                          # chord frame: origin at the midpoint
    first = np.abs(y - g.curve_offset(c1, c2, h, xc)) / np.sqrt(1 + g.curve_slope(c1, c2, h, xc) ** 2)
    true, _ = g.true_distance(p0, p1, p2, v1, v2)
    assert np.abs(first - true).max() <= 1e-5


def _clipped_area(poly, n, c):
    """Area of the convex polygon poly (k, 2) where n . p <= c (Sutherland-Hodgman, one plane)."""
    out = []
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        da, db = a @ n - c, b @ n - c
        if da <= 0:
            out.append(a)
        if da * db < 0:
            out.append(a + (b - a) * da / (da - db))
    if len(out) < 3:
        return 0.0
    p = np.array(out)
    return 0.5 * abs(np.dot(p[:, 0], np.roll(p[:, 1], -1)) - np.dot(p[:, 1], np.roll(p[:, 0], -1)))


def test_a_bands_coverage_is_the_share_of_the_pixels_footprint_inside_it():
    """The smooth mode's filter is the pixel's own square: for any footprint
    (steps jx, jy) and band [-w, w] across a direction, band_coverage of the
    footprint's profile is the area of the parallelogram inside the band over
    its whole area, exactly (clipped as a polygon); cut at a reach from the
    pixel's centre, the same within that strip, and the cut's mass the
    strip's share of the parallelogram.  The box of the same variance errs
    by more than 5 % of it here."""
    worst_box = 0.0
    for _ in range(400):
        jx, jy = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
        area = abs(jx[0] * jy[1] - jx[1] * jy[0])
        if area < 0.05:
            continue
        angle = rng.uniform(0, np.pi)
        n = np.array([np.cos(angle), np.sin(angle)])
        dist, w, reach = rng.uniform(-3, 3), rng.uniform(0.01, 2), rng.uniform(0.2, 2)
        centre = dist * n            # the band about the origin, the pixel's centre dist from it
        corners = centre + np.array([-jx - jy, jx - jy, jx + jy, -jx + jy]) / 2
        between = lambda lo, hi: _clipped_area(corners, n, hi) - _clipped_area(corners, n, lo)
        profile = coverage.footprint_profile(jx, jy, n)
        whole = coverage.band_coverage(np.array(dist), w, coverage.cut_filter(profile, np.inf))
        assert whole == pytest.approx(between(-w, w) / area, abs=1e-9)
        g = coverage.cut_filter(profile, reach)
        strip = between(dist - reach, dist + reach)
        assert g[3] == pytest.approx(strip / area, abs=1e-9)
        inside = between(max(-w, dist - reach), min(w, dist + reach)) if abs(dist) < w + reach else 0.0
        assert coverage.band_coverage(np.array(dist), w, g) == pytest.approx(inside / strip, abs=1e-9)
        box = coverage.box_filter(np.array(coverage.footprint(jx, jy, n)))
        worst_box = max(worst_box, abs(coverage.band_coverage(np.array(dist), w, box) - between(-w, w) / area))
    assert worst_box > 0.05
