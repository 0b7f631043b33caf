"""The oracle: the whole pipeline in float64 numpy, equation by equation.

Same inputs and same output as ``aerotrace.gpu.Tracer.render``; vectorised over
(pixel, candidate segment) pairs, but each step is the paper's: paper mode
evaluates (2)-(25) literally (reference circles by their centres, both roots
of (18), the sign rule (19)-(21)); smooth mode measures the true distance to
the curve by dense sampling and refinement instead of the shader's Newton
iteration.  Slow, and meant for small images.
"""

import numpy as np

from aerotrace.scene import domains
from aerotrace.method import geometry, surfaces, winding
from aerotrace.scene.domains import GRID_COLOR
from aerotrace.method.coverage import (band_coverage, box_filter, cut_filter, dash_coverage, dash_on, filter_below,
                                       footprint, footprint_profile, overlap, ring_coverage)
from aerotrace.frame import Frame
from aerotrace import contract, daylight
from aerotrace.scene import lights as light_model
from aerotrace.contract import CAPS, END_IS_END, LINE, START_IS_END

CHUNK = 100_000   # pairs per vectorised block
NO_HIT = np.r_[np.inf, box_filter(np.ones(1))[0], 1.0]    # a pair's (dist, filter, factor) where it covers nothing


def hit_points(camera, width, height):
    """(3)-(5) for every pixel centre of a width x height image (rows bottom-up):
    rays v, hit parameter t0 (nan where the ray does not go down), hit points p0,
    and the pixel's footprint steps jx, jy on the plane."""
    dir00, ddx, ddy = camera.rays(width, height)
    gx, gy = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
    v = dir00 + gx[..., None] * ddx + gy[..., None] * ddy          # (3)
    h = np.asarray(camera.eye, dtype=np.float64)
    down = v[..., 2] < 0
    t0 = np.where(down, -h[2] / np.where(down, v[..., 2], -1.0), np.nan)   # (4)
    p0 = h + v * t0[..., None]                                       # (5)

    def step(dv):   # d p0 / d pixel, as the shader's hit_step
        return t0[..., None] * (dv[:2] - v[..., :2] * (dv[2] / v[..., 2:3]))

    return v, t0, p0[..., :2], step(ddx), step(ddy)


def arc_position(table, seg, x):
    """Arc length along the polyline at chord coordinate x of segment seg, plus the dash phase."""
    c1, c2, h = geometry.circle_curvatures(table.p1[seg], table.p2[seg], table.v1[seg], table.v2[seg])
    return table.s0[seg] + geometry.arc_length(c1, c2, h, x) + table.dash_phase[table.polyline[seg]]


def paper_hit(table, seg, p0):
    """(25), literally.  For a plain line of half-width w, cp = pr1 and
    (|p0 - p1| < w or |p0 - p2| < w or w' < w) = pr1 and min(...) < w, so a
    segment reports that minimum inside its region (9) and inf outside; rings
    then test it against their radii.  Returns (dist, footprint, factor), the
    factor 0 where a dashed line's foot point falls off a dash."""
    p1, p2, v1, v2 = table.p1[seg], table.p2[seg], table.v1[seg], table.v2[seg]
    pl = table.polyline[seg]
    pr1 = geometry.interpolation_region(p0, p1, p2)                      # (2), (6)-(9)
    w_guide = geometry.guide_distance(p0, p1, p2, v1, v2)                # (15)-(24)
    dist = np.minimum(np.minimum(geometry.norm(p1 - p0), geometry.norm(p2 - p0)), w_guide)   # (10), pr3
    dist = np.where(pr1, dist, np.inf)
    factor = np.ones(len(seg))
    dashed = np.flatnonzero((table.dash[pl, 0] > 0) & pr1)
    if len(dashed):
        u, _, _ = geometry.chord_frame(p1[dashed], p2[dashed])
        x = geometry.dot(p0[dashed] - (p1[dashed] + p2[dashed]) / 2, u)   # the foot point (15)-(16)
        factor[dashed] = dash_on(arc_position(table, seg[dashed], x), table.dash[pl[dashed]])
    return np.column_stack([dist, box_filter(np.ones(len(seg))), factor])


def smooth_hit(table, seg, p0, jx, jy, fringe):
    """True distance to the curve piece (round ends) and the footprint's
    profile across it (cut at fringe: a pixel's is the grid's aa_margin); butt or square free ends and
    dashes (box filtered along the curve) go into the factor.  Returns (dist, filter (4), factor)."""
    p1, p2, v1, v2 = table.p1[seg], table.p2[seg], table.v1[seg], table.v2[seg]
    pl = table.polyline[seg]
    w, cap, flags = table.w[seg], table.cap[pl], table.flags[seg]
    dist, t_near = geometry.true_distance(p0, p1, p2, v1, v2)
    near = geometry.curve_points(p1, p2, v1, v2, t_near)
    u, n, _ = geometry.chord_frame(p1, p2)
    c1, c2, h = geometry.circle_curvatures(p1, p2, v1, v2)
    x_near = (t_near - 0.5) * 2 * h
    tangent = u + n * geometry.curve_slope(c1, c2, h, x_near)[:, None]
    tangent /= geometry.norm(tangent)[:, None]
    across = np.where((dist > 1e-7)[:, None], (p0 - near) / np.maximum(dist, 1e-300)[:, None],
                      geometry.perp(tangent))
    factor = np.ones(len(p0))
    for side, end, flag in ((-1.0, p1, START_IS_END), (1.0, p2, END_IS_END)):
        free = ((flags & flag) != 0) & (cap != CAPS["round"])
        if not free.any():
            continue
        slope = geometry.curve_slope(c1, c2, h, side * h)
        out_dir = side * (u + n * slope[:, None])
        out_dir /= geometry.norm(out_dir)[:, None]
        square = free & (cap == CAPS["square"])
        a = p0 - end
        along = np.clip(geometry.dot(a, out_dir), 0.0, w)
        d_ext = geometry.norm(a - out_dir * along[:, None])
        use_ext = square & (d_ext < dist)
        dist = np.where(use_ext, d_ext, dist)
        across = np.where(use_ext[:, None], geometry.perp(out_dir), across)
        limit = np.where(square, w, 0.0)
        end_filter = cut_filter(footprint_profile(jx, jy, out_dir), fringe)
        kept = filter_below(limit - geometry.dot(a, out_dir), end_filter)
        factor = np.where(free, factor * kept, factor)
    f = cut_filter(footprint_profile(jx, jy, across), fringe)
    dashed = np.flatnonzero(table.dash[pl, 0] > 0)
    if len(dashed):
        fw_s = np.maximum(footprint(jx[dashed], jy[dashed], tangent[dashed]), 1e-6)
        factor[dashed] *= dash_coverage(arc_position(table, seg[dashed], x_near[dashed]),
                                        table.dash[pl[dashed]], fw_s)
    return np.column_stack([dist, f, factor])


def candidate_pairs(grid, t0, p0):
    """list1 then list2 for every pixel: the domain of each hit point and one
    (pixel, entry) pair per entry it lists, in list order per pixel.  Pixels
    whose hit point is off the grid have no pairs."""
    cell = grid.cell_of(np.where(np.isfinite(p0), p0, 0.0))
    nx, ny = grid.shape
    on_grid = np.isfinite(t0) & (cell[:, 0] >= 0) & (cell[:, 0] < nx) & (cell[:, 1] >= 0) & (cell[:, 1] < ny)
    c = np.where(on_grid, cell[:, 1] * nx + cell[:, 0], 0)
    count = np.where(on_grid, grid.count[c], 0).astype(np.int64)
    pix = np.repeat(np.arange(len(count)), count)
    first = np.repeat(np.cumsum(count) - count, count)
    entry = grid.index[np.repeat(grid.offset[c].astype(np.int64), count) + np.arange(len(pix)) - first]
    return pix, entry, count, cell, on_grid


def decode(table, entry):
    """List entries (aerotrace.scene.domains) -> (is_marker, segment, polyline, winding at r
    for markers, r left of the chord and lens(r) for area edges)."""
    entry = entry.astype(np.int64)
    marker = entry >= contract.MARKER
    seg = np.where(marker, 0, entry & contract.SEGMENT_MASK)
    polyline = np.where(marker, (entry >> contract.MARKER_SHIFT) & contract.MARKER_POLYLINE_MASK, table.polyline[seg])
    w = np.where(marker, ((entry & contract.WINDING_MASK) ^ 0x80) - 0x80, 0)        # sign-extended int8
    return (marker, seg, polyline, w, (entry & contract.LEFT_BIT) != 0,
            ((entry >> contract.LENS_SHIFT) & 3) - 1)


def _flat_hits(camera, width, height):
    v, t0, p0, jx, jy = hit_points(camera.validate(), width, height)
    return v.reshape(-1, 3), t0.reshape(-1), p0.reshape(-1, 2), jx.reshape(-1, 2), jy.reshape(-1, 2)


def shade(table, grid, t0, p0, jx, jy, mode, fringe=None):
    """Colour of the plane at hit points p0 (K, 2) with footprint steps jx,
    jy (t0 nan: no hit): the cell's list composited over the background in
    draw order; footprints filter at most 2 fringe metres across (None: the
    grid's aa_margin, a pixel's; the far field's bake passes its own).
    Returns (colour, count, cell, on_grid)."""
    pix, entry, count, cell, on_grid = candidate_pairs(grid, t0, p0)
    marker, seg, polyline, wind, r_left, r_lens = decode(table, entry)
    edge = ~marker & (table.kind[polyline] != LINE)
    line = np.flatnonzero(~marker & ~edge)
    hits = np.tile(NO_HIT, (len(pix), 1))
    fringe = grid.aa_margin if fringe is None else fringe
    reach = domains.reach(table, fringe)
    for lo in range(0, len(line), CHUNK):
        k = line[lo:lo + CHUNK]
        hits[k] = _hits(table, reach, fringe, mode, p0[pix[k]], seg[k], jx[pix[k]], jy[pix[k]])
    edges = np.flatnonzero(edge)
    across = np.zeros((len(pix), 2))
    for lo in range(0, len(edges), CHUNK):
        k = edges[lo:lo + CHUNK]
        r = grid.reference_point(cell[pix[k]])
        wind[k], hits[k], across[k] = fill_edge(table, fringe, seg[k], r, r_left[k], r_lens[k], p0[pix[k]],
                                                jx[pix[k]], jy[pix[k]], mode)
    hit = np.isfinite(p0)
    pos, jx, jy = (np.where(hit, a, 0.0) for a in (p0, jx, jy))     # surfaces in map metres
    # A pixel whose centre misses the plane (at the horizon) shows the ground's mean.
    ground = np.where(np.isfinite(t0), surfaces.variation(table.ground, pos, jx, jy), 1.0)
    colour = table.background[None, :] * ground[:, None]
    _composite(colour, pix, polyline, hits, wind, across, table, mode, pos, jx, jy)
    return colour, count, cell, on_grid


def fill_edge(table, fringe, seg, r, r_left, r_lens, p0, jx, jy, mode):
    """An area's edge seen from p0 (aerotrace.method.winding): the change of the winding
    number along the path from the cell's reference point r, and for smooth
    mode the distance to the edge's curve (edge_distance), the footprint
    across it and the unit vector across it towards p0 (0 in paper mode)."""
    p1, p2, v1, v2 = table.p1[seg], table.p2[seg], table.v1[seg], table.v2[seg]
    delta = winding.path_crossing(r, r_left, p0, p1, p2) + winding.lens(p0, p1, p2, v1, v2) - r_lens
    hits = np.tile(NO_HIT, (len(seg), 1))
    across = np.zeros((len(seg), 2))
    if mode == contract.SMOOTH:
        dist, across = edge_distance(p0, p1, p2, v1, v2)
        hits[:, 0] = dist
        hits[:, 1:5] = cut_filter(footprint_profile(jx, jy, across), fringe)
    return delta, hits, across


def edge_distance(p0, p1, p2, v1, v2):
    """An area edge's distance for its anti-aliased border, to first order
    (as shaders/fill.glsl): |y - Y(x)| / sqrt(1 + Y'(x)^2) over the piece, in
    the chord frame, the distance to the nearer end beyond it; and the unit
    vector across the curve towards p0 (plane coordinates)."""
    u, n, _ = geometry.chord_frame(p1, p2)
    qx, qy, h = geometry.chord_frame_coords(p0, p1, p2)
    c1, c2, _ = geometry.circle_curvatures(p1, p2, v1, v2)
    x = np.clip(qx, -h, h)
    y, slope = geometry.curve_offset(c1, c2, h, x), geometry.curve_slope(c1, c2, h, x)
    scale = np.sqrt(1 + slope * slope)
    off = qy - y
    side = np.where(off < 0, -1.0, 1.0)
    across_chord = np.stack([-slope * side, side], axis=1) / scale[:, None]
    dist = np.abs(off) / scale
    beyond = np.abs(qx) > h
    end = np.stack([np.sign(qx) * h, np.zeros(len(qx))], axis=1)
    d = np.stack([qx, qy], axis=1) - end
    length = geometry.norm(d)
    dist = np.where(beyond, length, dist)
    across_chord = np.where(beyond[:, None], d / np.maximum(length, 1e-300)[:, None], across_chord)
    return dist, u * across_chord[:, :1] + n * across_chord[:, 1:]


def render(table, grid, camera, size, mode=contract.SMOOTH, samples=1, show_grid=False, light=daylight.DAY,
           lights=None):
    """Reference image for the same arguments as the GPU renderer; at dusk
    or night (light, daylight.Conditions) the LightTable `lights` lit at
    its time."""
    width, height = size
    n = int(samples)
    fw_, fh_ = width * n, height * n
    v, t0, p0, jx, jy = _flat_hits(camera, fw_, fh_)
    colour, count, cell, on_grid = shade(table, grid, t0, p0, jx, jy, mode)
    if show_grid:
        _grid_overlay(colour, on_grid, p0, cell, grid, jx, jy)

    _, ddx, ddy = camera.rays(fw_, fh_)
    spread = max(abs(ddx[2]) + abs(ddy[2]), 1e-12)
    vz = v[:, 2]
    ground = (vz < 0).astype(np.float64) if mode == contract.PAPER else np.clip(0.5 - vz / spread, 0.0, 1.0)
    rgb = conditioned(colour, ground, np.nan_to_num(t0) * np.linalg.norm(v, axis=1), light, table.sky)
    if light.lit and lights is not None and len(lights):
        rgb = rgb + lights_image(lights, camera, (fw_, fh_), light, n).reshape(-1, 3)

    rgb = rgb.reshape(fh_, fw_, 3)[::-1].reshape(height, n, width, n, 3).mean(axis=(1, 3))
    tested = count.reshape(fh_, fw_)[::-1].reshape(height, n, width, n).mean(axis=(1, 3))
    return Frame(rgb=rgb.astype(np.float32), tested=tested.astype(np.float32))


def _hits(table, reach, fringe, mode, p0, seg, jx, jy):
    """(dist, filter (4), factor) of each (pixel, segment) pair; dist inf where the
    segment cannot colour the pixel."""
    if mode == contract.PAPER:
        return paper_hit(table, seg, p0)
    # The shader's cheap rejection, conservative: beyond its reach from the
    # chord (aerotrace.scene.domains.reach, the grid's own bound) a segment covers nothing.
    p1, p2 = table.p1[seg], table.p2[seg]
    u, n, length = geometry.chord_frame(p1, p2)
    q = p0 - (p1 + p2) / 2
    along = np.maximum(np.abs(geometry.dot(q, u)) - length / 2, 0.0)
    near = np.hypot(along, geometry.dot(q, n)) <= reach[seg]
    out = np.tile(NO_HIT, (len(seg), 1))
    if near.any():
        k = np.flatnonzero(near)
        out[k] = smooth_hit(table, seg[k], p0[k], jx[k], jy[k], fringe)
    return out


def _composite(colour, pix, polyline, hits, wind, across, table, mode, pos, jx, jy):
    """Per pixel, entries group by polyline, in list order.  A line takes its
    segment nearest the pixel (the first of equals, as the shader) and lays
    border then line with their rings' coverage at that distance; an area
    sums its winding number (marker plus edges), applies its fill rule, and
    anti-aliases by its nearest edge (across: from it towards the pixel).
    Groups are laid in draw order; an area laid right over another shares
    the pixel with it by their edges (coverage.overlap, _Under)."""
    if len(pix) == 0:
        return
    new = np.r_[True, (pix[1:] != pix[:-1]) | (polyline[1:] != polyline[:-1])]
    starts = np.flatnonzero(new)
    group = np.cumsum(new) - 1
    order = np.lexsort((np.arange(len(pix)), hits[:, 0], group))
    first = order[np.r_[True, group[order][1:] != group[order][:-1]]]
    g_pix, g_pl = pix[starts], polyline[starts]
    dist, factor = hits[first, 0], hits[first, 5]
    f = hits[first, 1:5]
    finite = np.where(np.isfinite(dist), dist, 1e30)
    rings = table.rings[g_pl]
    if mode == contract.PAPER:
        cover = [((dist >= rings[:, a]) & (dist < rings[:, b])).astype(np.float64) for a, b in ((2, 3), (0, 1))]
    else:
        cover = [ring_coverage(finite, rings[:, a], rings[:, b], f) for a, b in ((2, 3), (0, 1))]
    cover = np.stack(cover, axis=1) * factor[:, None]
    paint = table.color[g_pl].copy()
    fill = np.flatnonzero(table.kind[g_pl] != LINE)
    normal = across[first]
    if len(fill):
        inside = winding.inside(np.add.reduceat(wind, starts)[fill], table.kind[g_pl[fill]])
        normal[fill] *= np.where(inside, 1.0, -1.0)[:, None]
        cover[fill, 0] = 0.0
        cover[fill, 1] = (inside.astype(np.float64) if mode == contract.PAPER
                          else filter_below(np.where(inside, finite[fill], -finite[fill]), f[fill]))
        at = g_pix[fill]
        paint[fill, :3] *= surfaces.variation(table.surface[g_pl[fill]], pos[at], jx[at], jy[at])[:, None]
    _lay_in_order(colour, g_pix, table.kind[g_pl] == LINE, cover, table.border[g_pl], paint, normal)


def _lay_in_order(colour, g_pix, is_line, cover, borders, paint, normal):
    """The groups of each pixel (g_pix, in list order) laid in turn: a line's
    border then line over what lies below, an area as _Under says."""
    pix_start = np.r_[True, g_pix[1:] != g_pix[:-1]]
    first_of_pix = np.maximum.accumulate(np.where(pix_start, np.arange(len(g_pix)), 0))
    rank = np.arange(len(g_pix)) - first_of_pix
    under = _Under(colour)
    for r in range(rank.max() + 1):
        k = np.flatnonzero((rank == r) & is_line)
        for layer, colours in ((0, borders), (1, paint)):
            a = (cover[k, layer] * colours[k, 3])[:, None]
            colour[g_pix[k]] = colour[g_pix[k]] * (1 - a) + colours[k, :3] * a
        drawn = k[np.maximum(cover[k, 0] * borders[k, 3], cover[k, 1] * paint[k, 3]) > 0]
        under.reset(g_pix[drawn], colour)
        k = np.flatnonzero((rank == r) & ~is_line)
        b = cover[k, 1] * paint[k, 3]
        k, b = k[b > 0], b[b > 0]
        under.lay(colour, g_pix[k], paint[k, :3], b, normal[k])


class _Under:
    """Per pixel, the last area laid where nothing has been laid over it
    since (shade.glsl Under): the colour under it, its paint, cover and its
    nearest edge's normal into it (0: none)."""

    def __init__(self, colour):
        self.below = colour.copy()
        self.paint = np.zeros_like(colour)
        self.cover = np.zeros(len(colour))
        self.normal = np.zeros((len(colour), 2))

    def reset(self, at, colour):
        """A line laid at pixels `at`: the next area lies over it."""
        self.below[at], self.paint[at], self.cover[at], self.normal[at] = colour[at], 0.0, 0.0, 0.0

    def lay(self, colour, at, paint, b, normal):
        """An area of paint, cover b and normal laid at pixels `at`: of the
        colour c = mix(below, A, a) the last one left, c - below (b - o) -
        A o + paint b, o their overlap."""
        o = overlap(self.cover[at], b, geometry.dot(self.normal[at], normal))
        laid = colour[at] - self.below[at] * (b - o)[:, None] - self.paint[at] * o[:, None] + paint * b[:, None]
        colour[at] = laid
        self.below[at] = (laid - paint * b[:, None]) / np.maximum(1.0 - b, 1e-6)[:, None]
        self.paint[at], self.cover[at], self.normal[at] = paint, b, normal


def _grid_overlay(colour, on_grid, p0, cell, grid, jx, jy):
    local = p0 - (grid.origin + cell * grid.cell_size)
    border = np.minimum(local, grid.cell_size - local)
    fx = np.abs(jx[:, 0]) + np.abs(jy[:, 0])
    fy = np.abs(jx[:, 1]) + np.abs(jy[:, 1])
    line = np.maximum(band_coverage(border[:, 0], 0.75 * fx, box_filter(fx)),
                      band_coverage(border[:, 1], 0.75 * fy, box_filter(fy)))
    a = np.where(on_grid, GRID_COLOR[3] * line, 0.0)[:, None]
    colour[:] = colour * (1 - a) + np.asarray(GRID_COLOR[:3]) * a


def conditioned(colour, ground, distance, light, map_sky):
    """The plane's colours and the sky at a time of day (daylight.Conditions;
    by day the ground's share of each pixel over the map's sky), rows as
    pixels: the ground scaled by the ambient light and dimmed by the
    visibility's transmittance T towards the condition's sky (the map's by
    day), which fills the rest: ground (ambient T colour + (1 - T) sky) +
    (1 - ground) sky."""
    sky = np.asarray(map_sky if light.sky is None else light.sky, float)
    t = light.transmittance(distance)
    return (ground * light.ambient * t)[:, None] * colour + (1 - ground * t)[:, None] * sky


def lights_image(lights, camera, size, light, samples=1):
    """The lights' share of a picture (aerotrace.scene.lights, steps 1-6),
    (height, width, 3) linear RGB, bottom row first, at `samples` to an
    output pixel's side (a light's image as wide in output pixels)."""
    width, height = size
    rays = camera.rays(width, height)
    e, _ = light_model.illuminance(lights, camera.eye, light.time, light)
    q, sigma, omega, front = light_model.image_of(lights, rays, camera.eye, width, height)
    sigma = sigma * samples
    out = np.zeros((height, width, 3))
    value = e / (omega[:, None] * light.white)
    for k in np.flatnonzero(front & (value.max(axis=1) >= light_model.FAINTEST)):
        (x0, y0), w = light_model.weights(q[k], sigma[k])
        add_clipped(out, x0, y0, w[..., None] * value[k])
    return out


def add_clipped(out, x0, y0, block):
    """out[y0:, x0:] += block, the parts of block outside out left out; the sum of what was added."""
    h, w = block.shape[:2]
    ya, xa = max(y0, 0), max(x0, 0)
    yb, xb = min(y0 + h, out.shape[0]), min(x0 + w, out.shape[1])
    if ya >= yb or xa >= xb:
        return 0.0
    part = block[ya - y0:yb - y0, xa - x0:xb - x0]
    out[ya:yb, xa:xb] += part
    return float(part.sum())
