"""``aerotrace bench --cameras N``: fidelity over the space of cameras.

The fixed views say little about cameras a user places, so N cameras are
drawn with a seed over each map: the eye anywhere over the map's bounds at
a height log-uniform from MIN_HEIGHT to MAX_HEIGHT, any heading, looking
down by a pitch uniform from MIN_PITCH to straight down, a vertical field
of view uniform in FOV.  Each camera's default picture (the far field on)
and plain trace are held against the 16 x 16 supersampled truth
(bench/fidelity.py): edge-pixel mean and 95th percentile error, sharpness,
and the wrong colours: pixels darker than the darkest or brighter than the
brightest luminance of the truth within WRONG_RADIUS pixels around them, by
more than WRONG_LEVELS (a filter with a negative lobe, or an overshoot,
draws them; a blur never does).  A camera meets the targets where its
default's edge error is at most EDGE_RATIO times the plain trace's (or at
most EDGE_FLOOR levels), its sharpness at least min(SHARP_FLOOR, the plain
trace's - SHARP_SLACK), and no pixel is a wrong colour.  The worst cameras'
pictures (``pictures``) show truth, default, plain trace and the default's
wrong colours side by side.
"""

import math

import numpy as np

from aerotrace import camera
from aerotrace.bench import fidelity
from aerotrace.output import image

MIN_HEIGHT, MAX_HEIGHT = 1.5, 2000.0     # metres
MIN_PITCH = 0.5                          # degrees below the horizon, up to 90 (straight down)
FOV = (30.0, 70.0)                       # degrees, vertical
SIZE = (240, 135)
WRONG_RADIUS = 2                         # pixels
WRONG_LEVELS = 20.0                      # luma levels
EDGE_RATIO, EDGE_FLOOR = 1.05, 1.0
SHARP_FLOOR, SHARP_SLACK = 0.95, 0.02
WORST = 10
PICTURE_SCALE = 2                        # pixels of a picture per pixel of the camera's image
WRONG_MARK = (255, 0, 40)                # the wrong-colour panel: wrong pixels, over the default dimmed
PICTURES = "worst-*.png"                 # the pictures' file names


def draw(bounds, n, seed):
    """n cameras over a map's bounds ((x0, y0), (x1, y1)), seeded."""
    rng = np.random.default_rng(seed)
    (x0, y0), (x1, y1) = bounds
    out = []
    for _ in range(n):
        x, y = rng.uniform(x0, x1), rng.uniform(y0, y1)
        z = math.exp(rng.uniform(math.log(MIN_HEIGHT), math.log(MAX_HEIGHT)))
        heading, pitch = math.radians(rng.uniform(0.0, 360.0)), math.radians(rng.uniform(MIN_PITCH, 90.0))
        forward = np.array([math.cos(heading) * math.cos(pitch), math.sin(heading) * math.cos(pitch), -math.sin(pitch)])
        up = np.array([math.cos(heading) * math.sin(pitch), math.sin(heading) * math.sin(pitch), math.cos(pitch)])
        eye = np.array([x, y, z])
        out.append(camera.Camera(eye=tuple(map(float, eye)), look_at=tuple(map(float, eye + 100.0 * forward)),
                                 up=tuple(map(float, up)), fov=float(rng.uniform(*FOV))))
    return out


def _window(lum, reduce):
    """Per pixel, reduce (np.min or np.max) over the square WRONG_RADIUS around it."""
    r = WRONG_RADIUS
    padded = np.pad(lum, r, mode="edge")
    return reduce(np.lib.stride_tricks.sliding_window_view(padded, (2 * r + 1, 2 * r + 1)), axis=(-2, -1))


def wrong_mask(lum, truth):
    """The pixels wrong_colours counts."""
    return (lum < _window(truth, np.min) - WRONG_LEVELS) | (lum > _window(truth, np.max) + WRONG_LEVELS)


def wrong_colours(lum, truth):
    """How many pixels of a luminance picture lie outside the truth's range
    around them by more than WRONG_LEVELS."""
    return int(wrong_mask(lum, truth).sum())


def _frames(renderer, cam, size):
    """The truth's, the default's and the plain trace's frames of a camera."""
    return {"truth": renderer.render(cam, size, samples=fidelity.REFERENCE_SAMPLES, far_field=False),
            "default": renderer.render(cam, size, far_field=True), "plain": renderer.render(cam, size, far_field=False)}


def camera_rows(renderer, cam, size):
    """The default's and the plain trace's figures for one camera."""
    frames = _frames(renderer, cam, size)
    truth = fidelity.luminance(frames["truth"])
    mask = np.ones(truth.shape, bool)
    rows = {}
    for variant in ("default", "plain"):
        lum = fidelity.luminance(frames[variant])
        rows[variant] = {**fidelity.compare(lum, truth, mask), "wrong": wrong_colours(lum, truth)}
    return rows


def picture(renderer, cam, size):
    """Truth, default, plain trace and the default's wrong colours side by
    side, PICTURE_SCALE times the camera's image (uint8 RGB, top row first)."""
    frames = _frames(renderer, cam, size)
    rgb = {k: f.srgb8()[..., :3] for k, f in frames.items()}
    wrong = wrong_mask(fidelity.luminance(frames["default"]), fidelity.luminance(frames["truth"]))
    marked = np.where(wrong[..., None], np.asarray(WRONG_MARK, np.uint8), rgb["default"] // 3)
    strip = np.concatenate([rgb["truth"], rgb["default"], rgb["plain"], marked], axis=1)
    return strip.repeat(PICTURE_SCALE, axis=0).repeat(PICTURE_SCALE, axis=1)


def pictures(scenes, renderer_of, report, folder, size=SIZE, replace=False):
    """The worst cameras' pictures as PNG files in folder, one a camera
    (worst-K-MAP-CAMERA.png, K from 1, the worst first), a renderer a map; their paths."""
    ranked = list(enumerate(worst(report), 1))
    paths = {}
    for name in dict.fromkeys(row["map"] for _, row in ranked):
        renderer = renderer_of(scenes[name])
        try:
            for k, row in ranked:
                if row["map"] == name:
                    view = camera.Camera(**{key: tuple(v) if isinstance(v, list) else v
                                            for key, v in row["view"].items()})
                    paths[k] = folder / PICTURES.replace("*", f"{k}-{name}-{row['camera']}")
                    image.save_png(paths[k], picture(renderer, view, size), replace=replace)
        finally:
            renderer.release()
    return [paths[k] for k, _ in ranked]


def misses(rows):
    """The targets a camera's default misses against its plain trace, of
    "wrong", "edge" and "sharpness" (edge and sharpness only where it has edges)."""
    d, p = rows["default"], rows["plain"]
    out = ["wrong"] if d["wrong"] else []
    if d["edge_mean"] is not None:
        if d["edge_mean"] > max(EDGE_RATIO * p["edge_mean"], EDGE_FLOOR):
            out.append("edge")
        if d["sharpness"] < min(SHARP_FLOOR, p["sharpness"] - SHARP_SLACK):
            out.append("sharpness")
    return out


def meets(rows):
    """Whether a camera's default meets the targets against its plain trace."""
    return not misses(rows)


def run(scenes, renderer_of, n, seed=1, size=SIZE, out=print):
    """Every camera's rows over each scene (name -> Scene); renderer_of(scene) a Tracer."""
    report = []
    for name, sc in scenes.items():
        renderer = renderer_of(sc)
        try:
            for k, cam in enumerate(draw(sc.table.bounds(), n, seed)):
                rows = camera_rows(renderer, cam, size)
                report.append({"map": name, "camera": k, "view": cam.as_dict(), **rows, "misses": misses(rows),
                               "meets": meets(rows)})
                if not report[-1]["meets"]:
                    out(f"  {name} camera {k} (height {cam.eye[2]:.1f} m): default "
                        f"{fidelity.line(rows['default'])}, {rows['default']['wrong']} wrong; plain "
                        f"{fidelity.line(rows['plain'])}, {rows['plain']['wrong']} wrong")
        finally:
            renderer.release()
    return report


def lines(report):
    """A summary per map and variant, and the worst cameras."""
    out = [f"{'map':<10} {'variant':<8} {'cameras':>7} {'edge p50':>8} {'edge max':>8} {'p95 max':>7} "
           f"{'sharp min':>9} {'wrong':>7} {'with wrong':>10} {'meet':>5}"]
    for name in dict.fromkeys(r["map"] for r in report):
        rows = [r for r in report if r["map"] == name]
        for variant in ("default", "plain"):
            v = [r[variant] for r in rows]
            edge = [x["edge_mean"] for x in v if x["edge_mean"] is not None]
            p95 = [x["edge_p95"] for x in v if x["edge_p95"] is not None]
            sharp = [x["sharpness"] for x in v if x["sharpness"] is not None]
            met = sum(r["meets"] for r in rows) if variant == "default" else ""
            out.append(f"{name:<10} {variant:<8} {len(v):>7} {np.median(edge) if edge else 0:8.2f} "
                       f"{max(edge, default=0):8.2f} {max(p95, default=0):7.0f} {min(sharp, default=1):9.2f} "
                       f"{sum(x['wrong'] for x in v):>7} {sum(x['wrong'] > 0 for x in v):>10} {met!s:>5}")
        out.append(f"{name:<10} misses by target: " + ", ".join(
            f"{target} {sum(target in r['misses'] for r in rows)}" for target in ("wrong", "edge", "sharpness")))
    out.append(f"worst {WORST} cameras (missing the targets, by wrong colours, then edge error over the plain trace's):")
    for r in worst(report):
        d, p = r["default"], r["plain"]
        out.append(f"  {r['map']} #{r['camera']} eye {tuple(round(c, 1) for c in r['view']['eye'])}: default "
                   f"{fidelity.line(d)}, {d['wrong']} wrong; plain {fidelity.line(p)}, {p['wrong']} wrong"
                   + (f" (misses: {', '.join(r['misses'])})" if r["misses"] else ""))
    return out


def worst(report):
    """The WORST cameras: those that miss the targets first, then by the
    default's wrong colours, then by how much its edge error exceeds the plain trace's."""
    def badness(r):
        d, p = r["default"], r["plain"]
        return (not r["meets"], d["wrong"], (d["edge_mean"] or 0.0) - (p["edge_mean"] or 0.0))
    return sorted(report, key=badness, reverse=True)[:WORST]
