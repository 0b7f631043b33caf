"""Filled areas: the grid's winding numbers (reference point + crossings)
against the direct winding number, fill rules, holes, cells fully inside,
edges on cell borders, self-touching rings; shader against reference."""

import numpy as np
import pytest

from aerotrace import contract, gpu
from aerotrace.scene import build
from aerotrace import reference
from aerotrace.method import geometry, winding
from aerotrace.map import mapfile
from aerotrace.camera import Camera
from aerotrace.errors import MapError
from oracles import paper_edge_margin, winding_number

RED, BLUE, BACK = "#ff0000", "#0000ff", "#000000"
SQUARE = [[0, 0], [12, 0], [12, 9], [0, 9]]
HOLE = [[3, 3], [7, 3], [7, 6], [3, 6]]
# One ring visiting (6, 4.5) twice: two squares touching at a corner.
TOUCHING = [[0, 0], [6, 0], [6, 4.5], [12, 4.5], [12, 9], [6, 9], [6, 4.5], [0, 4.5]]
OCTAGON = [[6 + 5 * np.cos(a), 4.5 + 4 * np.sin(a)] for a in np.linspace(0, 2 * np.pi, 9)[:-1]]

CASES = {
    "evenodd hole": [{"rings": [SQUARE, HOLE], "corner_angle": 0}],
    "nonzero reversed hole": [{"rings": [SQUARE, HOLE[::-1]], "fill_rule": "nonzero", "corner_angle": 0}],
    "nonzero same-way hole": [{"rings": [SQUARE, HOLE], "fill_rule": "nonzero", "corner_angle": 0}],
    "self-touching": [{"rings": [TOUCHING], "corner_angle": 0}],
    "smoothed": [{"rings": [[p.tolist() for p in np.array(OCTAGON)], HOLE], "corner_angle": 60}],
    "overlapping areas": [{"rings": [SQUARE], "corner_angle": 0},
                          {"rings": [[[8, -2], [14, 4], [8, 10]]], "corner_angle": 0, "color": BLUE}],
    # Two halves of the square meeting at x = 6.1 (through a pixel of TOP, off its centre), and a
    # rectangle inside the square sharing its lower edge.
    "meeting areas": [{"rings": [[[0, 0], [6.1, 0], [6.1, 9], [0, 9]]], "corner_angle": 0},
                      {"rings": [[[6.1, 0], [12, 0], [12, 9], [6.1, 9]]], "corner_angle": 0, "color": BLUE}],
    "nested areas": [{"rings": [SQUARE], "corner_angle": 0},
                     {"rings": [[[3, 0], [9, 0], [9, 5], [3, 5]]], "corner_angle": 0, "color": BLUE}],
}


def fill_map(areas, polylines=()):
    return mapfile.from_dict({"format": contract.MAP_FORMAT, "background": BACK,
                              "areas": [{"color": RED, **a} for a in areas], "polylines": list(polylines)}, "fills")


def expected_colour(table, points):
    """The direct answer: areas in draw order, each painted where its rings'
    winding number passes its fill rule."""
    colour = np.repeat(table.background[None], len(points), axis=0)
    for area in np.flatnonzero(table.kind != contract.LINE):
        k = np.flatnonzero(table.polyline == area)
        w = winding_number(points, table.p1[k], table.p2[k], table.v1[k], table.v2[k])
        colour[winding.inside(w, table.kind[area])] = table.color[area, :3]
    return colour


def boundary_distance(table, points):
    """Distance from each point to the nearest edge curve of any area."""
    d = np.full(len(points), np.inf)
    for k in np.flatnonzero(table.kind[table.polyline] != contract.LINE):
        ends = (np.repeat(getattr(table, f)[k:k + 1], len(points), axis=0) for f in ("p1", "p2", "v1", "v2"))
        dist, _ = geometry.true_distance(points, *ends)
        d = np.minimum(d, dist)
    return d


def paper_colour(sc, points):
    t0 = np.zeros(len(points))
    colour, *_ = reference.shade(sc.table, sc.grid, t0, points, np.zeros_like(points), np.zeros_like(points), "paper")
    return colour


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("cell_size", [1.5, 4.0])
def test_cell_method_equals_the_direct_winding_number(case, cell_size):
    sc = build.from_map(fill_map(CASES[case]), cell_size=cell_size)
    rng = np.random.default_rng(7)
    points = rng.uniform([-3, -3], [16, 12], (3000, 2))
    away = boundary_distance(sc.table, points) > 1e-6
    got, want = paper_colour(sc, points), expected_colour(sc.table, points)
    assert np.allclose(got[away], want[away])
    assert len({tuple(c) for c in want}) >= 2       # both inside and outside were tried


def test_fill_rules_and_holes():
    points = np.array([[1.0, 1.0], [5.0, 4.5], [20.0, 20.0]])     # in the square, in the hole, outside
    red = np.array([1.0, 0.0, 0.0])
    for case, hole_filled in (("evenodd hole", False), ("nonzero reversed hole", False),
                              ("nonzero same-way hole", True)):
        sc = build.from_map(fill_map(CASES[case]), cell_size=1.5)
        c = paper_colour(sc, points)
        assert np.allclose(c[0], red) and np.allclose(c[2], 0.0)
        assert np.allclose(c[1], red if hole_filled else 0.0), case


def test_edges_exactly_on_cell_borders():
    """Cell borders on the integers; the square's and hole's edges lie on them,
    and points on borders (inside, outside, on the hole's edge lines) agree."""
    sc = build.from_map(fill_map(CASES["evenodd hole"]), cell_size=1.0, bounds=((-2, -2), (14, 11)))
    assert np.allclose(sc.grid.origin, [-2, -2])
    xs = np.arange(-1.0, 13.5, 0.5)
    points = np.array([(x, y) for x in xs for y in (1.0, 2.5, 4.0, 4.5, 8.0, 10.0)])
    away = boundary_distance(sc.table, points) > 1e-9
    assert np.allclose(paper_colour(sc, points)[away], expected_colour(sc.table, points[away]))


def test_cells_fully_inside_list_just_the_marker():
    sc = build.from_map(fill_map([{"rings": [[[0, 0], [100, 0], [100, 80], [0, 80]]], "corner_angle": 0}]),
                        cell_size=2.0)
    g = sc.grid
    only_marker = (g.count == 1) & (g.index[np.minimum(g.offset, len(g.index) - 1)] >= contract.MARKER)
    assert only_marker.sum() > 1500        # the interior, without a single edge
    inner = g.cell_of(np.array([[50.0, 40.0]]))[0]
    entries = g.candidates(*inner)
    assert len(entries) == 1 and entries[0] >> 31 == 1 and np.int8(entries[0] & 0xFF) == 1


def test_reference_point_avoids_edges():
    """A square whose edges pass through every cell's centre: the grid picks another reference point."""
    sc = build.from_map(fill_map([{"rings": [[[0.5, 0.5], [8.5, 0.5], [8.5, 6.5], [0.5, 6.5]]],
                                   "corner_angle": 0}]), cell_size=1.0, bounds=((-2, -2), (11, 9)))
    assert sc.grid.reference != (0.5, 0.5)
    points = np.random.default_rng(3).uniform([-1, -1], [10, 8], (2000, 2))
    away = boundary_distance(sc.table, points) > 1e-6
    assert np.allclose(paper_colour(sc, points)[away], expected_colour(sc.table, points)[away])


def test_areas_draw_below_lines_and_in_their_order():
    line = {"points": [[-2, 4.5], [16, 4.5]], "width": 1.0, "color": "#00ff00"}
    sc = build.from_map(fill_map(CASES["overlapping areas"], [line]), cell_size=2.0)
    c = paper_colour(sc, np.array([[10.0, 4.5], [10.0, 2.0], [1.0, 1.0]]))
    assert np.allclose(c, [[0, 1, 0], [0, 0, 1], [1, 0, 0]])    # line over both; blue over red


TOP = Camera(eye=(6, 4.5, 30), look_at=(6, 4.5, 0), up=(0, 1, 0), fov=45)
OBLIQUE = Camera(eye=(-4, -8, 6), look_at=(6, 4, 0), fov=60)


@pytest.mark.parametrize("case", ["evenodd hole", "self-touching", "smoothed", "overlapping areas", "meeting areas",
                                  "nested areas"])
@pytest.mark.parametrize("cam", [TOP, OBLIQUE], ids=["top", "oblique"])
def test_shader_fills_like_the_reference(ctx, case, cam):
    sc = build.from_map(fill_map(CASES[case]), cell_size=1.5)
    r = gpu.Tracer(ctx, sc.table, sc.grid)
    size = (120, 90)
    got = r.render(cam, size, mode="paper", far_field=False)
    want = reference.render(sc.table, sc.grid, cam, size, mode="paper")
    margin = paper_edge_margin(sc.table, sc.grid, cam, size)
    differs = np.abs(got.rgb - want.rgb).max(axis=-1) > 1e-5
    assert not (differs & (margin >= 1e-4)).any()
    smooth, smooth_ref = r.render(cam, size, far_field=False), reference.render(sc.table, sc.grid, cam, size)
    assert np.abs(smooth.rgb - smooth_ref.rgb).max() < 1e-2
    assert np.abs(smooth.rgb - smooth_ref.rgb).mean() < 1e-5


@pytest.mark.parametrize("renderer", ["gpu", "reference"])
def test_areas_that_meet_at_an_edge_leave_no_seam(ctx, renderer):
    """Laid one over the other as if independent, two areas that meet show
    a quarter of the ground between them along their shared edge, at any
    distance; an area inside another shows the outer one's colour along
    the edge they share.  Their edges are parallel, so the pixel is
    exactly shared."""
    size = (120, 90)
    render = ((lambda sc: gpu.Tracer(ctx, sc.table, sc.grid).render(TOP, size, far_field=False).rgb)
              if renderer == "gpu" else (lambda sc: reference.render(sc.table, sc.grid, TOP, size).rgb))
    p0 = reference.hit_points(TOP, *size)[2][::-1]                       # image rows top-down
    x, y = p0[..., 0], p0[..., 1]
    meeting = render(build.from_map(fill_map(CASES["meeting areas"]), cell_size=1.5))
    inner = (x > 1) & (x < 11) & (y > 1) & (y < 8)
    assert np.abs(meeting[..., 0] + meeting[..., 2] - 1.0)[inner].max() < 2e-3   # red and blue share every pixel
    assert ((meeting[..., 0] > 0.2) & (meeting[..., 0] < 0.8) & inner).any()    # and the edge halves some
    nested = render(build.from_map(fill_map(CASES["nested areas"]), cell_size=1.5))
    shared = (x > 4) & (x < 8) & (nested[..., 2] > 0.02) & (nested[..., 2] < 0.98) & (y < 2.5)
    assert shared.any() and nested[..., 0][shared].max() < 2e-3            # no red along the shared edge


def test_smooth_fill_edges_are_antialiased(ctx):
    sc = build.from_map(fill_map(CASES["evenodd hole"]), cell_size=1.5)
    r = gpu.Tracer(ctx, sc.table, sc.grid)
    paper, smooth = r.render(TOP, (120, 90), mode="paper", far_field=False).rgb, r.render(TOP, (120, 90), far_field=False).rgb
    assert len(np.unique(paper[..., 0])) == 2
    partial = (smooth[..., 0] > 0.02) & (smooth[..., 0] < 0.98)
    assert partial.sum() > 100 and abs(smooth[..., 0].mean() - paper[..., 0].mean()) < 0.01


@pytest.mark.parametrize("surface", ["asphalt", "concrete", "grass"])
def test_surface_variation_is_subtle_and_averages_out(ctx, surface):
    big = [[0, 0], [60, 0], [60, 60], [0, 60]]
    sc = build.from_map(fill_map([{"rings": [big], "surface": surface, "color": "#808080", "corner_angle": 0}]),
                        cell_size=4.0)
    cam = Camera(eye=(30, 30, 12), look_at=(30, 30, 0), up=(0, 1, 0), fov=60)
    got = gpu.Tracer(ctx, sc.table, sc.grid).render(cam, (96, 96), far_field=False).rgb[..., 1]
    grey = sc.table.color[0, 1]
    assert got.std() > 0.005 * grey                  # visible texture
    assert np.abs(got / grey - 1).max() < 0.4        # but subtle
    assert abs(got.mean() / grey - 1) < 0.06


@pytest.mark.parametrize("doc, words, where", [
    ({"areas": [{"rings": [[[0, 0], [1, 0]]]}]}, "at least 3 points", {"area": 0, "ring": 0}),
    ({"areas": [{"rings": [SQUARE, [[0, 0], [1, 0], "x"]]}]}, "pair of numbers", {"area": 0, "ring": 1, "vertex": 2}),
    ({"areas": [{"rings": [[[0, 0], [1, 0], [1, 0], [0, 1]]]}]}, "repeats vertex 1", {"area": 0, "ring": 0}),
    ({"areas": [{"rings": [SQUARE], "surface": "lava"}]}, "surface", {"area": 0}),
    ({"areas": [{"rings": [SQUARE], "fill_rule": "odd"}]}, "fill_rule", {"area": 0}),
    ({"areas": [{"rings": []}]}, "non-empty list of rings", {"area": 0}),
    ({"areas": [{"ring": [SQUARE]}]}, "unknown key 'ring'", {"area": 0}),
    ({"areas": [], "polylines": []}, "nothing to draw", {}),
    ({"areas": [{"rings": [SQUARE]}], "ground": "sand"}, '"ground"', {}),
])
def test_bad_areas_are_named(doc, words, where):
    with pytest.raises(MapError) as err:
        build.from_map(mapfile.from_dict({"format": contract.MAP_FORMAT, **doc}, "bad.json"))
    assert words in str(err.value)
    for key, value in where.items():
        assert getattr(err.value, key) == value
    assert str(err.value).startswith("bad.json")
