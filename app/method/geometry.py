"""The method's equations on numpy arrays (method.md, equations (2)-(25)).

Every function broadcasts over leading axes: points and vectors are arrays of
shape (..., 2) on the plane z = 0.  Two families live here:

* the literal steps, (2) to (24) one by one, used by ``aerotrace.reference`` as the
  oracle;
* the closed form of the curve offset (method.md, "Closed form"), which the
  shader uses and the tests hold against the literal root choice.

A segment is ``pv = {{p1, v1}, {p2, v2}}`` (1): end points and unit normals.
"""

import numpy as np

# A normal this close to perpendicular to the chord makes the reference circle's
# centre run off to infinity (11)-(12): that circle is the chord itself.
STRAIGHT_EPS = 1e-12


def dot(a, b):
    """Dot product of plane vectors (..., 2), written out: much faster than a reduction."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]


def cross(a, b):
    """z of the 3D cross product of plane vectors: > 0 where b lies left of a."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def perp(v):
    """Rotate by +90 degrees: the left normal of a direction."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


def norm(v):
    return np.hypot(v[..., 0], v[..., 1])


def closest_on_segment(p, a, b):
    """The point of each segment a-b nearest p (arrays (..., 2), broadcast)."""
    d = b - a
    t = np.clip(dot(p - a, d) / np.maximum(dot(d, d), 1e-300), 0.0, 1.0)
    return a + d * t[..., None]


def to_segment(p, a, b):
    """Distance from p to the segments a-b."""
    return norm(closest_on_segment(p, a, b) - p)


def chord_frame(p1, p2):
    """Unit chord direction u, its left normal n, and chord length L."""
    d = p2 - p1
    length = norm(d)
    u = d / length[..., None]
    return u, perp(u), length


def chord_frame_coords(p, p1, p2):
    """p in a segment's chord frame: q = ((p - p12).u, (p - p12).n), and the half chord h."""
    u, n, length = chord_frame(p1, p2)
    d = p - (p1 + p2) / 2
    return dot(d, u), dot(d, n), length / 2


# ---------------------------------------------------------------- literal steps

def region_planes(r, p1, p2):
    """(2): f1(r) = (r - p1).(p2 - p1), f2(r) = (r - p2).(p2 - p1)."""
    d = p2 - p1
    return dot(r - p1, d), dot(r - p2, d)


def interpolation_region(p0, p1, p2):
    """(6)-(9): pr1, true where p0 lies strictly inside the slab of the segment."""
    p12 = (p1 + p2) / 2                                   # (6)
    fe1, fe2 = (np.sign(f) for f in region_planes(p12, p1, p2))   # (7)
    f01, f02 = (np.sign(f) for f in region_planes(p0, p1, p2))    # (8)
    return (f01 == fe1) & (f02 == fe2)                    # (9)


def end_disks(p0, p1, p2, w):
    """(10): pr2, true where p0 is closer than w to an end point."""
    return (norm(p1 - p0) < w) | (norm(p2 - p0) < w)


def reference_circles(p1, p2, v1, v2):
    """(11)-(13): centres o1, o2 and radii R1, R2 of the two reference circles.

    The centre of circle k is where the normal line p_k + v_k t_k (11) meets the
    perpendicular bisector plane f12 (12):  t_k = (p12 - p_k).(p2 - p1) / v_k.(p2 - p1).
    A normal perpendicular to the chord gives t_k = inf: that circle is the
    chord (centre at infinity), reported with R = inf.
    """
    d = p2 - p1
    p12 = (p1 + p2) / 2
    out = []
    for p, v in ((p1, v1), (p2, v2)):
        vd = dot(v, d)
        straight = np.abs(vd) <= STRAIGHT_EPS * dot(d, d)
        t = np.where(straight, np.inf, dot(p12 - p, d) / np.where(straight, 1.0, vd))
        o = np.where(straight[..., None], np.inf, p + v * np.where(straight, 0.0, t)[..., None])
        radius = np.where(straight, np.inf, norm(p - np.where(straight[..., None], 0.0, o)))   # (13)
        out.append((o, radius))
    (o1, r1), (o2, r2) = out
    return o1, r1, o2, r2


def guide_line(p0, p1, p2):
    """(15)-(17): the foot point p(t) of p0 on the chord, its parameter t, and the
    guide direction p0 - p(t) (the chord's normal where p0 lies on the chord)."""
    d = p2 - p1
    t = dot(p0 - p1, d) / dot(d, d)                       # (15) with (16)
    foot = p1 + d * t[..., None]                          # (16)
    g = p0 - foot                                         # (17): p(tau) = foot + g tau
    on_chord = norm(g) <= 1e-12 * norm(d)
    g = np.where(on_chord[..., None], perp(d), g)
    return t, foot, g


def circle_roots(foot, g, o, radius):
    """(18): both roots tau of |foot + g tau - o| = R, as points on the guide line."""
    q = foot - o
    a = dot(g, g)
    b = 2 * dot(g, q)
    c = dot(q, q) - radius * radius
    root = np.sqrt(np.maximum(b * b - 4 * a * c, 0.0))
    tau_a = (-b - root) / (2 * a)
    tau_b = (-b + root) / (2 * a)
    return foot + g * tau_a[..., None], foot + g * tau_b[..., None]


def guide_offsets(p0, p1, p2, v1, v2):
    """(15)-(22): the offsets s1, s2 from the foot point to each reference circle
    along the guide line, with the paper's root choice (19)-(21); also returns t
    and the foot point.  A straight circle (R = inf) contributes s = 0."""
    t, foot, g = guide_line(p0, p1, p2)
    o1, r1, o2, r2 = reference_circles(p1, p2, v1, v2)
    p12 = (p1 + p2) / 2
    # (19): vo1 = o1 - p12.  Only its direction along the bisector matters for the
    # signs (21); where circle 1 is straight, circle 2's centre (or n) gives it.
    fin1 = np.isfinite(r1)[..., None]
    fin2 = np.isfinite(r2)[..., None]
    vo1 = np.where(fin1, np.where(fin1, o1, 0.0) - p12,
                   np.where(fin2, np.where(fin2, o2, 0.0) - p12, perp(p2 - p1)))

    def pl(r):                                            # (20)
        return dot(r - p12, vo1)

    offsets = []
    for o, radius, fin in ((o1, r1, fin1), (o2, r2, fin2)):
        o_safe = np.where(fin, o, 0.0)
        r_safe = np.where(fin[..., 0], radius, 1.0)
        root_a, root_b = circle_roots(foot, g, o_safe, r_safe)       # (18)
        so = np.sign(pl(o_safe))                                       # (21)
        keep_a = (np.sign(pl(root_a)) == -so)[..., None]
        chosen = np.where(keep_a, root_a, root_b)
        offsets.append(np.where(fin, chosen - foot, 0.0))             # (22)
    return offsets[0], offsets[1], t, foot


def curve_point_literal(p0, p1, p2, v1, v2):
    """(23): r(t) = p(t) + s1 (1 - t) + s2 t, for the t of p0's guide line."""
    s1, s2, t, foot = guide_offsets(p0, p1, p2, v1, v2)
    return foot + s1 * (1 - t)[..., None] + s2 * t[..., None]


def guide_distance(p0, p1, p2, v1, v2):
    """(24): w' = |r(t) - p0|, the paper's distance measured along the guide line."""
    return norm(curve_point_literal(p0, p1, p2, v1, v2) - p0)


def paper_predicate(p0, p1, p2, v1, v2, w):
    """(25): cp = pr1 and (pr2 or pr3), with pr3 = (w' < w)."""
    pr1 = interpolation_region(p0, p1, p2)
    pr2 = end_disks(p0, p1, p2, w)
    pr3 = guide_distance(p0, p1, p2, v1, v2) < w
    return pr1 & (pr2 | pr3)


# ---------------------------------------------------------------- closed form

def circle_curvatures(p1, p2, v1, v2):
    """Signed curvatures c1, c2 of the reference circles (11)-(14), and the half chord h.

    In the chord frame (u, n) write v_k = (a_k, b_k).  Solving (11) with (12)
    puts the centre of circle k at signed distance d_1 = h b_1 / a_1 and
    d_2 = -h b_2 / a_2 along n (p2 looks back along the chord), with
    R_k = h / |a_k|.  c_k = sign(d_k) / R_k is finite for every normal the loader
    accepts, 0 for a straight circle, and c_k > 0 bulges the arc towards -n.
    """
    u, n, length = chord_frame(p1, p2)
    h = length / 2
    c = [side * dot(v, u) * np.where(dot(v, n) < 0, -1.0, 1.0) / h for side, v in ((1.0, v1), (-1.0, v2))]
    return c[0], c[1], h


def arc_offset(c, h, x):
    """Offset along n of the minor arc of a circle of signed curvature c through
    (+-h, 0), at chord coordinate x: method.md's closed form
    (x^2 - h^2) / (d + sign(d) sqrt(d^2 + h^2 - x^2)) multiplied through by c = sign(d)/R."""
    q_end = np.sqrt(np.maximum(1 - c * c * h * h, 0.0))
    q_x = np.sqrt(np.maximum(1 - c * c * x * x, 0.0))
    return c * (x * x - h * h) / (q_end + q_x)


def arc_slope(c, x):
    """d/dx of arc_offset: the circle's slope, c x / sqrt(1 - c^2 x^2)."""
    return c * x / np.sqrt(np.maximum(1 - c * c * x * x, 1e-300))


def curve_offset(c1, c2, h, x):
    """(23) in closed form: offset Y(x) = (1 - t) y1(x) + t y2(x), t = x / 2h + 1/2."""
    t = x / (2 * h) + 0.5
    return (1 - t) * arc_offset(c1, h, x) + t * arc_offset(c2, h, x)


def curve_slope(c1, c2, h, x):
    t = x / (2 * h) + 0.5
    y1, y2 = arc_offset(c1, h, x), arc_offset(c2, h, x)
    return (1 - t) * arc_slope(c1, x) + t * arc_slope(c2, x) + (y2 - y1) / (2 * h)


# 5-point Gauss-Legendre nodes and weights on [-1, 1].
_GL_X = np.array([-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831, 0.9061798459386640])
_GL_W = np.array([0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665,
                  0.2369268850561891])


def arc_length(c1, c2, h, x):
    """Length of the curve from its start (chord coordinate -h) to x, by 5-point
    Gauss-Legendre quadrature of sqrt(1 + Y'^2).  This rule *defines* the arc
    length for dashes (segment tables accumulate it, the shader repeats it), so
    dashes run continuously through vertices."""
    c1, c2, h, x = (np.asarray(a, dtype=np.float64) for a in (c1, c2, h, x))
    mid, half = (x - h) / 2, (x + h) / 2
    total = 0.0
    for xi, wi in zip(_GL_X, _GL_W):
        slope = curve_slope(c1, c2, h, mid + half * xi)
        total = total + wi * np.sqrt(1 + slope * slope)
    return total * half


def curve_points(p1, p2, v1, v2, t):
    """Points r(t) of the interpolating curve for parameters t (broadcast)."""
    u, n, length = chord_frame(p1, p2)
    c1, c2, h = circle_curvatures(p1, p2, v1, v2)
    x = (t - 0.5) * 2 * h
    y = curve_offset(c1, c2, h, x)
    return p1 + u * (t * length)[..., None] + n * y[..., None]


def bulge(c1, c2, h):
    """Largest |Y(x)| over the chord: Y is a convex blend of the two arcs, each of
    which is farthest from the chord at its middle (its sagitta)."""
    return np.maximum(np.abs(arc_offset(c1, h, 0.0)), np.abs(arc_offset(c2, h, 0.0)))


def bend_bound(c1, c2, h):
    """An upper bound of |Y''| over a segment's chord (method.md (23) in closed
    form): Y'' = (1 - t) y1'' + t y2'' + (y2' - y1') / h, where each arc's
    |y_k''| = |c_k| / q^3 and |y_k'| = |c_k x| / q, q = sqrt(1 - c_k^2 x^2),
    are largest at the chord's ends."""
    q1 = np.sqrt(np.maximum(1 - (c1 * h) ** 2, 1e-12))
    q2 = np.sqrt(np.maximum(1 - (c2 * h) ** 2, 1e-12))
    return np.maximum(np.abs(c1) / q1 ** 3, np.abs(c2) / q2 ** 3) + (np.abs(c1) / q1 + np.abs(c2) / q2)


def true_distance(p0, p1, p2, v1, v2, samples=65, refine=40):
    """Euclidean distance from p0 to the curve piece t in [0, 1], and the closest t.

    Dense sampling of r(t) and golden-section refinement around the best sample:
    slow and independent of the shader's Newton iteration, which is the point.
    """
    ts = np.linspace(0.0, 1.0, samples)
    pts = curve_points(p1[..., None, :], p2[..., None, :], v1[..., None, :], v2[..., None, :], ts)
    dist2 = np.sum((pts - p0[..., None, :]) ** 2, axis=-1)
    best = np.argmin(dist2, axis=-1)
    lo = ts[np.maximum(best - 1, 0)]
    hi = ts[np.minimum(best + 1, samples - 1)]

    def dist_at(t):
        return norm(curve_points(p1, p2, v1, v2, t) - p0)

    t_best = golden_section(dist_at, lo, hi, refine)
    return dist_at(t_best), t_best


def golden_section(f, lo, hi, steps):
    """Where f, unimodal on each interval [lo, hi] (arrays, elementwise), is
    least: golden-section search, `steps` shrinkings of the bracket."""
    ratio = (np.sqrt(5) - 1) / 2
    a, b = np.asarray(lo, float), np.asarray(hi, float)
    if steps < 1:
        return (a + b) / 2
    x1, x2 = b - ratio * (b - a), a + ratio * (b - a)
    f1, f2 = f(x1), f(x2)
    for _ in range(steps - 1):
        # The inner point kept is the next bracket's other one: one new value a step.
        left = f1 < f2                      # the least lies in [a, x2]
        a, b = np.where(left, a, x1), np.where(left, x2, b)
        x1, x2 = np.where(left, b - ratio * (b - a), x2), np.where(left, x1, a + ratio * (b - a))
        fresh = f(np.where(left, x1, x2))
        f1, f2 = np.where(left, fresh, f2), np.where(left, f1, fresh)
    left = f1 < f2
    a, b = np.where(left, a, x1), np.where(left, x2, b)
    return (a + b) / 2
