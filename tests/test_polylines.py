"""Normals from polylines, and the geometric faults the loader rejects."""

import numpy as np
import pytest

from aerotrace import contract
from aerotrace.map import mapfile, polylines
from aerotrace.errors import MapError


def line(points, **kw):
    return mapfile.from_dict({"format": contract.MAP_FORMAT, "polylines": [{"points": points, **kw}]}, "m.json")


def test_open_polyline_bisector_and_straight_ends():
    m = line([[0, 0], [10, 0], [20, 10]])
    s = polylines.strand(m.polylines[0], m.source, 0)
    assert np.allclose(s.v1[0], [0, 1])                      # open end: the segment normal
    assert np.allclose(s.v2[-1], [-np.sqrt(0.5), np.sqrt(0.5)])
    bis = np.array([-np.sin(np.pi / 8), np.cos(np.pi / 8)])  # 45 degree turn: the bisector
    assert np.allclose(s.v2[0], bis) and np.allclose(s.v1[1], bis)
    assert s.open_ends


def test_corner_keeps_each_side_its_own_normal():
    m = line([[0, 0], [10, 0], [10, 10]])                    # 90 degrees, beyond the default
    s = polylines.strand(m.polylines[0], m.source, 0)
    assert np.allclose(s.v2[0], [0, 1]) and np.allclose(s.v1[1], [-1, 0])
    smooth = polylines.strand(m.polylines[0], m.source, 0, corner_angle=120)
    assert np.allclose(smooth.v2[0], smooth.v1[1])


def test_per_polyline_corner_angle_overrides_the_option():
    m = line([[0, 0], [10, 0], [10, 10]], corner_angle=100)
    s = polylines.strand(m.polylines[0], m.source, 0, corner_angle=10)
    assert np.allclose(s.v2[0], s.v1[1])


def test_closed_ring_wraps_and_may_repeat_its_first_point():
    m = line([[0, 0], [4, 0], [4, 4], [0, 4], [0, 0]], closed=True, corner_angle=180)
    s = polylines.strand(m.polylines[0], m.source, 0)
    assert len(s.p1) == 4 and not s.open_ends
    assert np.allclose(s.v1[0], s.v2[-1])                    # smooth through vertex 0


def test_given_normals_pass_through():
    m = line([[0, 0], [10, 0]], normals=[[0.6, 0.8], [-0.6, 0.8]])
    s = polylines.strand(m.polylines[0], m.source, 0)
    assert np.allclose(s.v1, [[0.6, 0.8]]) and np.allclose(s.v2, [[-0.6, 0.8]])


@pytest.mark.parametrize("kw, vertex, words", [
    ({"points": [[0, 0], [1, 0], [1, 0], [2, 0]]}, 2, "repeats vertex 1"),
    ({"points": [[0, 0], [1, 0]], "normals": [[0, 1], [0, 0.5]]}, 1, "must be a unit vector"),
    ({"points": [[0, 0], [1, 0], [2, 0]], "normals": [[0, 1], [0, 1], [1, 0]]}, 2, "lies along segment 1->2"),
    ({"points": [[0, 0], [1, 0], [2, 0]], "normals": [[0, 1], [1, 1e-7], [0, 1]]}, 1, "lies along segment 1->2"),
    ({"points": [[0, 0], [1, 0], [0, 0.5]], "normals": [[0, 1], [0, 1], [0.6, 0.8]]}, 1, "a cusp"),
    ({"points": [[0, 0], [1, 0], [0, 0.5]], "normals": [[0, 1], [0, -1], [0.6, 0.8]]}, 1, "a cusp"),
])
def test_geometric_faults_name_polyline_and_vertex(kw, vertex, words):
    m = line(**kw)
    with pytest.raises(MapError) as err:
        polylines.prepare(m)
    assert err.value.polyline == 0 and err.value.vertex == vertex
    assert words in str(err.value) and "m.json" in str(err.value)


def test_corner_normals_as_arriving_and_leaving_pairs():
    m = line([[0, 0], [10, 0], [10, 10]], normals=[[0, 1], [[0, 1], [-1, 0]], [-1, 0]])
    s = polylines.strand(m.polylines[0], m.source, 0)
    assert np.allclose(s.v2[0], [0, 1]) and np.allclose(s.v1[1], [-1, 0])


def test_normals_are_lines_either_sign_gives_the_same_curve():
    """An ellipse's outward normals, inward ones, and any mixture: one curve."""
    from aerotrace.scene import segments
    t = np.linspace(0, 2 * np.pi, 7)[:-1]
    points = np.c_[10 * np.cos(t), 5 * np.sin(t)]
    outward = np.c_[np.cos(t) / 10, np.sin(t) / 5]
    outward /= np.linalg.norm(outward, axis=1)[:, None]
    tables = []
    for signs in ([1] * 6, [-1] * 6, [1, -1, -1, 1, 1, -1]):
        m = line(points.tolist(), closed=True, normals=(outward * np.array(signs)[:, None]).tolist())
        tables.append(segments.build(m))
    for table in tables[1:]:
        assert np.array_equal(table.alpha, tables[0].alpha)
        assert np.allclose(table.v1, tables[0].v1) and np.allclose(table.v2, tables[0].v2)


def test_corner_normal_pairs_take_either_sign_on_each_side():
    a = line([[0, 0], [10, 0], [10, 10]], normals=[[0, 1], [[0, 1], [1, 0]], [-1, 0]])
    b = line([[0, 0], [10, 0], [10, 10]], normals=[[0, -1], [[0, 1], [-1, 0]], [1, 0]])
    sa, sb = (polylines.strand(m.polylines[0], m.source, 0) for m in (a, b))
    assert np.allclose(sa.v1, sb.v1) and np.allclose(sa.v2, sb.v2)
    assert np.allclose(sa.v1[1], [-1, 0])
