"""Simplification: the fewest traced segments, within the tolerance of the
curve through every vertex given (measured by dense sampling, not by the
bound the simplification itself uses)."""

import math

import numpy as np
import pytest

from aerotrace import contract
from aerotrace.scene import domains, segments
from aerotrace.method import geometry
from aerotrace.map import mapfile, polylines, simplify
from aerotrace.errors import UserError


def strand_of(points, normals=None, closed=False, corner_angle=polylines.DEFAULT_CORNER_ANGLE):
    normals = None if normals is None else np.repeat(np.asarray(normals, float)[:, None], 2, axis=1)
    return polylines._strand(np.asarray(points, float), normals, closed, corner_angle, "t.json", {"polyline": 0})


def arc(radius, start_deg, end_deg, count):
    t = np.radians(np.linspace(start_deg, end_deg, count))
    return np.c_[radius * np.cos(t), radius * np.sin(t)], np.c_[np.cos(t), np.sin(t)]


def curve_samples(s, per_segment=400):
    t = np.linspace(0.0, 1.0, per_segment)
    return geometry.curve_points(s.p1[:, None], s.p2[:, None], s.v1[:, None], s.v2[:, None], t).reshape(-1, 2)


def distance_to_curve(points, s):
    """Distance from each point to the curve of strand s: true distance to the
    pieces whose chords could hold the nearest point."""
    chord = geometry.to_segment(points[:, None], s.p1[None], s.p2[None])
    c1, c2, h = geometry.circle_curvatures(s.p1, s.p2, s.v1, s.v2)
    near = chord <= chord.min(axis=1, keepdims=True) + 2 * geometry.bulge(c1, c2, h).max() + 1e-6
    k, j = np.nonzero(near)
    d, _ = geometry.true_distance(points[k], s.p1[j], s.p2[j], s.v1[j], s.v2[j])
    out = np.full(len(points), np.inf)
    np.minimum.at(out, k, d)
    return out


def hausdorff(a, b):
    return max(distance_to_curve(curve_samples(a), b).max(), distance_to_curve(curve_samples(b), a).max())


def test_a_straight_run_is_one_segment():
    s = strand_of(np.c_[np.arange(0, 100.01, 0.5), np.zeros(201)])
    out = simplify.simplify(s)
    assert out.given == 200 and len(out.strand.p1) == 1
    assert np.array_equal(out.strand.p1[0], [0, 0]) and np.array_equal(out.strand.p2[0], [100, 0])


def test_an_arc_with_its_exact_normals_is_one_segment():
    """A 90 degree fillet sampled every half metre, its radial normals given."""
    points, normals = arc(50.0, 0.0, 90.0, 158)
    out = simplify.simplify(strand_of(points, normals))
    assert len(out.strand.p1) == 1
    assert hausdorff(out.strand, strand_of(points, normals)) < 1e-6


def test_corners_and_ends_stay_exactly():
    edge = np.arange(0, 10, 0.5)
    square = np.concatenate([np.c_[edge, 0 * edge], np.c_[10 + 0 * edge, edge], np.c_[10 - edge, 10 + 0 * edge],
                             np.c_[0 * edge, 10 - edge]])
    out = simplify.simplify(strand_of(square, closed=True))
    assert sorted(map(tuple, out.strand.p1)) == [(0, 0), (0, 10), (10, 0), (10, 10)]
    zigzag = [[0, 0], [5, 0], [5, 5], [10, 5]]
    assert len(simplify.simplify(strand_of(zigzag)).strand.p1) == 3


def test_a_ring_without_corners_keeps_three_segments_at_least():
    points, _ = arc(30.0, 0.0, 360.0, 401)
    out = simplify.simplify(strand_of(points[:-1], closed=True))
    assert 3 <= len(out.strand.p1) <= 8 and not out.strand.open_ends
    assert np.allclose(out.strand.p2, np.roll(out.strand.p1, -1, axis=0))


@pytest.mark.parametrize("tolerance", [0.001, 0.01, 0.05])
@pytest.mark.parametrize("shape", ["sine", "spiral", "bezier"])
def test_the_tolerance_holds_under_dense_sampling(shape, tolerance):
    x = np.arange(0.0, 120.0, 0.5)
    if shape == "sine":
        points = np.c_[x, 6 * np.sin(x / 14)]
    elif shape == "spiral":
        t = x / 40
        points = np.c_[(20 + 8 * t) * np.cos(t), (20 + 8 * t) * np.sin(t)]
    else:
        t = np.linspace(0, 1, 241)[:, None]
        c = np.array([[0, 0], [40, 60], [80, -50], [120, 10]], float)
        points = (1 - t) ** 3 * c[0] + 3 * (1 - t) ** 2 * t * c[1] + 3 * (1 - t) * t ** 2 * c[2] + t ** 3 * c[3]
    given = strand_of(points)
    out = simplify.simplify(given, tolerance)
    assert len(out.strand.p1) < len(given.p1) / 4
    assert hausdorff(out.strand, given) <= tolerance * 1.02      # the samples' own spacing, 2 %


def test_a_segment_thousands_of_kilometres_long_costs_a_bounded_sampling():
    """A mistyped coordinate makes a line 5,000 km long (a latitude of 0 in an
    airport at 50 degrees): its curve is sampled MAX_SAMPLES times, not every
    quarter metre (20 million samples, seconds and gigabytes), and its bound,
    looser for it, still holds under dense sampling."""
    points = np.array([[0.0, 0.0], [40.0, 1.0], [80.0, 0.0], [5.0e6, 3.0e3]])
    given = strand_of(points)
    lengths = simplify.given_lengths(given)
    samples = simplify._Samples(given, [len(given.p1)], lengths)
    assert len(samples.points) <= 2 * simplify.MAX_SAMPLES + 2 * lengths[:2].sum() / simplify.SAMPLE_SPACING + 1
    out = simplify.simplify(given, 0.01)
    assert np.array_equal(out.strand.p2[-1], points[-1])
    assert hausdorff(out.strand, given) <= 0.01 * 1.02


def test_dashes_keep_their_phase_along_the_given_curve():
    x = np.arange(0.0, 150.0, 0.5)
    given = strand_of(np.c_[x, 8 * np.sin(x / 20)])
    tolerance = 0.01
    out = simplify.simplify(given, tolerance)
    lengths = simplify.given_lengths(given)
    arc_given = np.concatenate([[0.0], np.cumsum(lengths)])
    kept = [int(np.flatnonzero(np.all(given.p1 == p, axis=1))[0]) for p in out.strand.p1]
    assert np.allclose(out.s0, arc_given[kept])                      # each traced segment starts in phase
    # At every dropped vertex the traced curve's arc length is the given one's, within the tolerance.
    s = out.strand
    for k, start in enumerate(kept):
        end = kept[k + 1] if k + 1 < len(kept) else len(given.p1)
        u, n, _ = geometry.chord_frame(s.p1[k], s.p2[k])
        c1, c2, h = geometry.circle_curvatures(s.p1[k], s.p2[k], s.v1[k], s.v2[k])
        x_at = geometry.dot(given.p1[start + 1:end] - (s.p1[k] + s.p2[k]) / 2, u)
        along = out.s0[k] + geometry.arc_length(c1, c2, h, x_at)
        assert np.all(np.abs(along - arc_given[start + 1:end]) <= tolerance)


def test_tolerance_zero_keeps_every_segment():
    given = strand_of(np.c_[np.arange(0, 10.01, 0.5), np.zeros(21)])
    assert len(simplify.simplify(given, 0.0).strand.p1) == 20


@pytest.mark.parametrize("bad", [-0.01, 2.0, math.nan, "1", True])
def test_a_wrong_tolerance_is_refused(bad):
    with pytest.raises(UserError, match="tolerance"):
        simplify.check_tolerance(bad)


def _map(polylines_):
    return mapfile.from_dict({"format": contract.MAP_FORMAT, "polylines": polylines_}, "m.json")


def test_the_table_counts_given_and_traced_segments():
    straight = {"points": [[float(x), 0.0] for x in range(0, 101)], "width": 0.3}
    table = segments.build(_map([straight, {"points": [[0, 5], [10, 5], [10, 15]], "width": 0.3}]))
    assert table.given == 102 and len(table) == 3
    assert len(segments.build(_map([straight]), tolerance=0.0)) == 100


def test_a_long_arc_is_listed_along_its_band_not_over_its_lens():
    """A quarter circle of 200 m as one segment: its chord lies 58 m from the
    curve's middle, so widening the chord by the bulge would list thousands of
    cells the band never reaches."""
    points, normals = arc(200.0, 0.0, 90.0, 2)
    m = _map([{"points": points.tolist(), "normals": np.repeat(normals[:, None], 2, axis=1).tolist(), "width": 1.0}])
    table = segments.build(m)
    grid = domains.build(table, cell_size=2.0)
    reach = float(domains.reach(table)[0] - geometry.bulge(*geometry.circle_curvatures(
        table.p1, table.p2, table.v1, table.v2))[0])
    nx, ny = grid.shape
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    centres = grid.origin + (np.c_[i.ravel(), j.ravel()] + 0.5) * grid.cell_size
    d = np.abs(geometry.norm(centres) - 200.0)
    angle = np.degrees(np.arctan2(centres[:, 1], centres[:, 0]))
    d = np.where((angle >= 0) & (angle <= 90), d, np.minimum(geometry.norm(centres - points[0]),
                                                            geometry.norm(centres - points[1])))
    listed = grid.count[j.ravel() * nx + i.ravel()] > 0
    half_diagonal = grid.cell_size / math.sqrt(2)
    assert listed[d <= reach].all()                                   # every cell the band reaches
    # Beyond the band, a cell's centre by half its diagonal, and its pieces' sub-chords by their bulge
    # bound twice: the sweep widens a sub-chord by it, and the sub-chord itself lies that far off the arc.
    assert not listed[d > reach + half_diagonal + 2 * domains.PIECE_BULGE * grid.cell_size].any()


@pytest.fixture(scope="module")
def survey_and_traced():
    """The aerodrome at a survey's density (a vertex every 0.5 m) as given, and
    simplified at the default tolerance, each on the grid it gets by itself."""
    from aerotrace.scene import build
    from aerotrace.sources import aerodrome
    m = mapfile.from_dict(aerodrome.generate(spacing=0.5), "survey")
    return build.from_map(m, tolerance=0.0), build.from_map(m)


def test_simplified_and_given_maps_draw_the_same_pictures(ctx, survey_and_traced):
    from aerotrace import gpu
    from aerotrace.bench import benchmark
    given, traced = survey_and_traced
    assert given.table.given == len(given.table) > 100_000 and len(traced.table) <= 17_000
    size = (320, 180)
    renderers = [gpu.Tracer(ctx, sc.table, sc.grid) for sc in (given, traced)]
    try:
        for name, cam in benchmark.standard_views(given).items():
            a, b = (r.render(cam, size, far_field=True).srgb8().astype(np.int64) for r in renderers)
            diff = np.abs(a - b).max(axis=-1)
            assert diff.mean() <= 0.5 and np.mean(diff > 24) <= 0.002, (name, diff.mean(), np.mean(diff > 24))
    finally:
        for r in renderers:
            r.release()
