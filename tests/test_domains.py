"""The domain grid (list1 / list2) against brute force."""

import numpy as np
import pytest

from aerotrace import contract
from aerotrace.scene import domains, segments
from aerotrace.method import geometry
from aerotrace.map import mapfile
from aerotrace.bench.figures import fig1_scene


def random_map(rng, n_lines=40, extent=60.0):
    lines = []
    for _ in range(n_lines):
        start = rng.uniform(0, extent, 2)
        steps = rng.normal(0, 6, (rng.integers(2, 8), 2))
        pts = np.vstack([start, start + np.cumsum(steps, axis=0)])
        keep = np.r_[True, np.linalg.norm(np.diff(pts, axis=0), axis=1) > 0.5]
        if keep.sum() < 2:
            continue
        lines.append({"points": pts[keep].tolist(), "width": float(rng.uniform(0.1, 2.0)),
                      "cap": str(rng.choice(["round", "butt", "square"])),
                      "corner_angle": float(rng.uniform(0, 180))})
    return mapfile.from_dict({"format": contract.MAP_FORMAT, "polylines": lines}, "random")


@pytest.mark.parametrize("seed, cell", [(1, None), (2, 1.5), (3, 7.0), (4, 0.6)])
def test_every_band_covering_a_point_is_a_candidate(seed, cell):
    rng = np.random.default_rng(seed)
    table = segments.build(random_map(rng))
    grid = domains.build(table, cell_size=cell)
    lo, hi = table.bounds()
    pts = rng.uniform(lo - 3, hi + 3, (2000, 2))
    # Brute force: every segment whose band plus fringe (w + margin, square caps
    # reaching sqrt 2 further) comes within reach of the point, by true distance
    # to the curve (pairs far beyond the chord's bulge are skipped first).
    n = len(table)
    p0 = np.repeat(pts, n, axis=0)
    k = np.tile(np.arange(n), len(pts))
    square = table.cap[table.polyline[k]] == contract.CAPS["square"]
    limit = (table.w[k] + grid.aa_margin) * np.where(square, np.sqrt(2), 1.0)
    c1, c2, h = geometry.circle_curvatures(table.p1, table.p2, table.v1, table.v2)
    mid = (table.p1 + table.p2) / 2
    near = geometry.norm(p0 - mid[k]) <= h[k] + geometry.bulge(c1, c2, h)[k] + limit
    dist = np.full(len(k), np.inf)
    dist[near], _ = geometry.true_distance(p0[near], table.p1[k[near]], table.p2[k[near]],
                                           table.v1[k[near]], table.v2[k[near]], samples=33, refine=25)
    must = (dist <= limit).reshape(len(pts), n)
    cells = grid.cell_of(pts)
    missing = 0
    for p, (i, j) in enumerate(cells):
        listed = set(grid.candidates(i, j).tolist())
        missing += len(set(np.flatnonzero(must[p]).tolist()) - listed)
    assert must.sum() > 100          # the test sees real bands
    assert missing == 0


def test_lists_are_in_draw_order_and_consistent():
    table = segments.build(random_map(np.random.default_rng(7)))
    grid = domains.build(table)
    assert grid.count.sum() == len(grid.index)
    assert np.all(grid.offset[1:] == grid.offset[:-1] + grid.count[:-1])
    for c in np.flatnonzero(grid.count > 1):
        lst = grid.index[grid.offset[c]:grid.offset[c] + grid.count[c]]
        assert np.all(np.diff(lst.astype(np.int64)) > 0)


def test_fig1_grid_is_the_papers():
    """Fig. 1: 4 x 4 domains of side 3 over [-2, 10]^2, corners {-2, 1, 4, 7}^2."""
    grid = fig1_scene().grid
    assert grid.shape == (4, 4) and grid.cell_size == 3.0
    corners = grid.origin[0] + np.arange(4) * grid.cell_size
    assert corners.tolist() == [-2.0, 1.0, 4.0, 7.0]
    assert grid.cell_of([[-2.0, -2.0], [9.99, 9.99], [4.0, 0.5]]).tolist() == [[0, 0], [3, 3], [2, 0]]
    assert 1 <= grid.count.max() <= 5   # a few segments per domain


def test_auto_cell_size_stays_within_a_few_cells_per_segment():
    table = segments.build(random_map(np.random.default_rng(9), n_lines=300, extent=400))
    grid = domains.build(table)
    assert grid.cells <= 4 * len(table) + 64
    assert grid.count.max() < 60
