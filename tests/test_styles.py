"""Marking styles: dashes along the curve, double lines, borders, caps, draw order."""

import numpy as np
import pytest

from aerotrace import contract
from aerotrace import gpu
from aerotrace import reference
from aerotrace.method import geometry
from aerotrace.map import mapfile
from aerotrace.scene import build
from aerotrace.camera import Camera


def make(polylines, **kw):
    return build.from_map(mapfile.from_dict({"format": contract.MAP_FORMAT, "background": "#000000",
                                             "polylines": polylines}, "styles"), **kw)


def top(x, y, half=4.0):
    """A camera straight down on (x, y) seeing about 2 half metres across."""
    return Camera(eye=(x, y, half / np.tan(np.radians(15))), look_at=(x, y, 0), up=(0, 1, 0), fov=30)


def centre_pixel(ctx, sc, x, y, mode="smooth", half=4.0, size=81):
    frame = gpu.Tracer(ctx, sc.table, sc.grid).render(top(x, y, half), (size, size), mode=mode, far_field=False)
    return frame.rgb[size // 2, size // 2]


def test_arc_length_rule_against_dense_integration():
    rng = np.random.default_rng(5)
    p1 = rng.uniform(-5, 5, (200, 2))
    p2 = p1 + rng.uniform(-8, 8, (200, 2))
    _, n, _ = geometry.chord_frame(p1, p2)
    tilt = lambda a: np.stack([np.cos(a) * n[:, 0] - np.sin(a) * n[:, 1], np.sin(a) * n[:, 0] + np.cos(a) * n[:, 1]], 1)
    v1, v2 = tilt(rng.uniform(-0.6, 0.6, 200)), tilt(rng.uniform(-0.6, 0.6, 200))
    pts = geometry.curve_points(p1[:, None], p2[:, None], v1[:, None], v2[:, None], np.linspace(0, 1, 20001))
    dense = geometry.norm(np.diff(pts, axis=1)).sum(axis=1)
    c1, c2, h = geometry.circle_curvatures(p1, p2, v1, v2)
    assert np.abs(geometry.arc_length(c1, c2, h, h) - dense).max() < 1e-4 * dense.max()


def test_arc_length_accumulates_along_each_polyline():
    sc = make([{"points": [[0, 0], [5, 1], [9, 4], [11, 9]], "dash": [1, 1]},
               {"points": [[0, 5], [3, 5]], "dash": [1, 1]}])
    t = sc.table
    c1, c2, h = geometry.circle_curvatures(t.p1, t.p2, t.v1, t.v2)
    length = geometry.arc_length(c1, c2, h, h)
    assert t.s0[0] == 0 and t.s0[3] == 0
    assert np.allclose(t.s0[1:3], np.cumsum(length[:2]))


def test_dashes_run_through_vertices_with_their_lengths():
    """Points on a smoothed, dashed polyline: measured along the curve, the on and
    off runs have the pattern's lengths, across segment ends as well."""
    on, off, phase = 2.0, 1.0, 0.5
    sc = make([{"points": [[0, 0], [4, 1], [7, 3], [9, 6], [10, 10]], "dash": [on, off], "dash_phase": phase,
                "corner_angle": 180}])
    t = sc.table
    ts = np.linspace(0, 1, 4001)[:-1]
    seg = np.repeat(np.arange(len(t)), len(ts))
    tt = np.tile(ts, len(t))
    pts = geometry.curve_points(t.p1[seg], t.p2[seg], t.v1[seg], t.v2[seg], tt)
    _, _, h = geometry.circle_curvatures(t.p1[seg], t.p2[seg], t.v1[seg], t.v2[seg])
    s = reference.arc_position(sc.table, seg, (tt - 0.5) * 2 * h)
    assert np.all(np.diff(s) > 0)                          # continuous and increasing through vertices
    is_on = reference.paper_hit(sc.table, seg, pts + 1e-9)[:, -1] > 0
    edges = np.flatnonzero(np.diff(is_on.astype(int)))
    runs = np.diff(s[edges])
    assert np.allclose(runs[0::2], runs[0], atol=0.01) and np.allclose(runs[1::2], runs[1], atol=0.01)
    assert sorted([runs[0], runs[1]]) == pytest.approx(sorted([on, off]), abs=0.01)
    # the first dash ends (on - phase) metres along the curve; s counts the phase too
    assert s[edges[0]] - s[0] == pytest.approx(on - phase, abs=0.01)


def test_double_line_has_its_gap(ctx):
    sc = make([{"points": [[-20, 0], [20, 0]], "width": 0.2, "double": 0.3, "color": "#ffffff"}])
    for mode in contract.MODES:
        assert centre_pixel(ctx, sc, 0, 0, mode, half=0.2).max() < 0.01            # the gap
        assert centre_pixel(ctx, sc, 0, 0.25, mode, half=0.2).min() > 0.99         # a line: 0.15 .. 0.35
        assert centre_pixel(ctx, sc, 0, 0.45, mode, half=0.2).max() < 0.01         # outside


def test_bordered_line_shows_its_border(ctx):
    sc = make([{"points": [[-20, 0], [20, 0]], "width": 0.4, "border": {"width": 0.1, "color": "#ff0000"},
                "color": "#00ff00"}])
    for mode in contract.MODES:
        core = centre_pixel(ctx, sc, 0, 0.1, mode, half=0.1)
        border = centre_pixel(ctx, sc, 0, 0.25, mode, half=0.1)
        assert core[1] > 0.99 and core[0] < 0.01
        assert border[0] > 0.99 and border[1] < 0.01


@pytest.mark.parametrize("cap, beyond", [("butt", False), ("round", True), ("square", True)])
def test_caps(ctx, cap, beyond):
    sc = make([{"points": [[-20, 0], [0, 0]], "width": 0.4, "cap": cap, "color": "#ffffff"}])
    value = centre_pixel(ctx, sc, 0.1, 0.0, half=0.05).max()
    assert (value > 0.99) if beyond else (value < 0.01)
    corner = centre_pixel(ctx, sc, 0.17, 0.17, half=0.05).max()     # beyond the round cap, inside the square
    assert (corner > 0.99) == (cap == "square")


def test_draw_order_before_file_order(ctx):
    sc = make([{"points": [[-5, 0], [5, 0]], "width": 1.0, "color": "#ff0000", "order": 1},
               {"points": [[0, -5], [0, 5]], "width": 1.0, "color": "#00ff00"}])
    assert sc.table.source_index.tolist() == [1, 0]
    crossing = centre_pixel(ctx, sc, 0, 0, half=0.2)
    assert crossing[0] > 0.99 and crossing[1] < 0.01


@pytest.mark.parametrize("bad, words", [
    ({"dash": [1]}, '"dash" must be a list of 2 or 4'),
    ({"dash": [1, -1]}, '"dash" must be a list of 2 or 4'),
    ({"double": -0.1}, "must not be negative"),
    ({"border": {"width": 0}}, '"border.width" must be positive'),
    ({"border": {"width": 0.1, "colour": "#000000"}}, "unknown key 'colour'"),
    ({"order": 1.5}, '"order" must be a whole number'),
])
def test_style_faults(bad, words):
    with pytest.raises(mapfile.MapError) as err:
        mapfile.from_dict({"format": contract.MAP_FORMAT, "polylines": [{"points": [[0, 0], [1, 0]], **bad}]}, "m")
    assert words in str(err.value) and err.value.polyline == 0
