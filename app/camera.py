"""The pinhole camera: eye h, a look-at point, an up vector, a vertical field of view.

The ray through a pixel is eq. (3), p(t) = h + v t.  Its direction v is linear
in the pixel coordinates, v = dir00 + x ddx + y ddy (x right, y up, in pixels of
the whole image, pixel centres at +0.5), which is how the shader gets it and
what makes the footprint of a pixel on the plane exact (``hit_step`` in shaders/method.glsl).
"""

import functools
import json
import math
from dataclasses import asdict, dataclass

import numpy as np
from pyrr import Matrix44, vector

from aerotrace import checks, contract
from aerotrace.errors import MapError, UserError

MIN_FOV, MAX_FOV = 0.1, 179.0      # degrees, vertical
DEFAULT_FOV = 45.0                 # degrees, vertical: a camera's, a flight's and a path sample's
MIN_DISTANCE = 1e-6                # metres from the eye to the look-at point: closer gives no direction
LIMIT = (1 - 1e-9) * checks.MAX_COORDINATE     # a derived view's largest coordinate: rounding stays inside


def check_fov(fov):
    return checks.number(fov, "camera: the field of view", MIN_FOV, MAX_FOV, unit=" degrees")


@dataclass(frozen=True)
class Camera:
    eye: tuple
    look_at: tuple
    up: tuple = (0.0, 0.0, 1.0)
    fov: float = DEFAULT_FOV   # vertical, degrees

    def validate(self):
        """This camera checked (UserError on any fault), as floats with a unit up vector."""
        eye = np.array(checks.vector(self.eye, "camera: the eye", limit=checks.MAX_COORDINATE))
        target = np.array(checks.vector(self.look_at, "camera: the look-at point", limit=checks.MAX_COORDINATE))
        up = np.array(checks.vector(self.up, "camera: the up vector"))
        if eye[2] <= 0:
            raise UserError(f"camera: the eye must be above the plane z = 0, got z = {eye[2]:g}")
        fov = check_fov(self.fov)
        f = target - eye
        if np.linalg.norm(f) < MIN_DISTANCE:
            raise UserError("camera: the look-at point equals the eye")
        scale = np.abs(up).max()
        if scale == 0:
            raise UserError("camera: the up vector is zero")
        up = up / scale                        # (no overflow in its norm)
        up /= np.linalg.norm(up)
        if np.linalg.norm(np.cross(f / np.linalg.norm(f), up)) < 1e-6:
            raise UserError("camera: the up vector is parallel to the viewing direction (try --up 0,1,0)")
        return Camera(eye=tuple(map(float, eye)), look_at=tuple(map(float, target)), up=tuple(map(float, up)),
                      fov=fov)

    def basis(self):
        """Unit forward, right and up vectors, from pyrr's look-at view matrix."""
        view = np.array(Matrix44.look_at(np.array(self.eye, float), np.array(self.look_at, float),
                                         np.array(self.up, float), dtype=np.float64))
        right, up, back = view[:3, 0], view[:3, 1], view[:3, 2]
        return -back, vector.normalise(right), vector.normalise(up)

    def rays(self, width, height):
        """dir00, ddx, ddy: ray directions at pixel corner (0, 0) and their
        steps per pixel (read-only arrays: once per camera and size, as a
        frame asks several times and the basis goes through pyrr)."""
        return _rays(tuple(map(float, self.eye)), tuple(map(float, self.look_at)), tuple(map(float, self.up)),
                     float(self.fov), int(width), int(height))

    def project(self, points, width, height):
        """Pixel positions (x right, y down, image of width x height) of points
        on the plane, through pyrr's view and perspective matrices (row
        vectors: clip = p @ view @ projection)."""
        view = Matrix44.look_at(np.array(self.eye, float), np.array(self.look_at, float), np.array(self.up, float),
                                dtype=np.float64)
        projection = Matrix44.perspective_projection(self.fov, width / height, 0.1, 1e7, dtype=np.float64)
        p = np.c_[np.asarray(points, float), np.zeros(len(points)), np.ones(len(points))]
        clip = p @ np.asarray(view) @ np.asarray(projection)
        ndc = clip[:, :2] / clip[:, 3:]
        return np.stack([(ndc[:, 0] + 1) * width / 2, (1 - ndc[:, 1]) * height / 2], axis=-1)

    def as_dict(self):
        """The camera as plain data: eye, look_at and up as lists, fov, all floats."""
        return {k: [float(c) for c in v] if isinstance(v, tuple) else float(v) for k, v in asdict(self).items()}

    def to_json(self):
        """A camera file (CAMERA_FORMAT): what render --camera reads."""
        return json.dumps({"format": contract.CAMERA_FORMAT, **self.as_dict()}, indent=2)

    @classmethod
    def from_dict(cls, doc, source="<camera>"):
        """A camera file's document (format aerotrace-camera/1), checked like a map's view."""
        if not isinstance(doc, dict) or doc.get("format") != contract.CAMERA_FORMAT:
            raise UserError(f'{source}: not a camera file ("format" must be "{contract.CAMERA_FORMAT}")')
        return cls(**entry(doc, source, FILE_KEYS)).validate()


@functools.lru_cache(maxsize=16)
def _rays(eye, look_at, up, fov, width, height):
    """Camera.rays of a camera given as floats."""
    forward, right, up = Camera(eye, look_at, up, fov).basis()
    half = math.tan(math.radians(fov) / 2)
    aspect = width / height
    rays = forward - half * aspect * right - half * up, (2 * half * aspect / width) * right, (2 * half / height) * up
    for a in rays:
        a.flags.writeable = False
    return rays


def framing(lo, hi, fov=DEFAULT_FOV, elevation=50.0, aspect=16 / 9):
    """A view from the south, looking down at `elevation` degrees, at a distance
    where the box [lo, hi] of the plane fills most of the picture.  The eye
    stays within the coordinates a camera may have (checks.MAX_COORDINATE):
    a box at the south end of that range is seen from the north, and one too
    large to frame from there from as far as the limit allows."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    centre = (lo + hi) / 2
    half_x, half_y = np.maximum((hi - lo) / 2, 1.0)
    tan_v = math.tan(math.radians(fov) / 2)
    el = math.radians(elevation)
    # Across, the box's width against the horizontal field; in depth, its
    # foreshortened length against the vertical field (plus its near half).
    distance = 1.1 * max(half_x / (tan_v * aspect), half_y * math.sin(el) / tan_v + half_y * math.cos(el))
    limit = LIMIT
    south, north = limit + centre[1], limit - centre[1]           # room on either side, in y
    side = -1.0 if south >= min(north, distance * math.cos(el)) else 1.0
    distance = min(distance, limit / math.sin(el), max(south, north) / math.cos(el))
    eye = (centre[0], centre[1] + side * distance * math.cos(el), distance * math.sin(el))
    return Camera(eye=eye, look_at=(centre[0], centre[1], 0.0), fov=fov)


def inside(point):
    """A derived point moved within the coordinates a camera may have."""
    return tuple(float(np.clip(c, -LIMIT, LIMIT)) for c in point)


def top_down(lo, hi, fov=30.0, margin=1.1):
    """A camera straight down on the box [lo, hi] (square images), from no
    higher than a camera may be."""
    centre = (np.asarray(lo, float) + np.asarray(hi, float)) / 2
    half = margin * max(np.asarray(hi, float) - lo) / 2
    height = min(half / math.tan(math.radians(fov) / 2), LIMIT)
    return Camera(eye=(centre[0], centre[1], height), look_at=(centre[0], centre[1], 0.0), up=(0, 1, 0), fov=fov)


def approach(threshold, other_end, distance=350.0, glide=3.0, crossing=15.0, aim=250.0, fov=40.0):
    """On the glide path (3 degrees, 15 m over the threshold: the ILS reference
    datum height of Annex 10) `distance` metres before a threshold, looking
    `aim` metres down the runway."""
    t = np.asarray(threshold, float)
    d = np.asarray(other_end, float) - t
    d /= np.linalg.norm(d)
    height = crossing + distance * math.tan(math.radians(glide))
    eye = t - d * distance
    target = t + d * aim
    return Camera(eye=(float(eye[0]), float(eye[1]), round(height, 2)),
                  look_at=(float(target[0]), float(target[1]), 0.0), fov=fov)


def as_map_entry(cam):
    """The map file's "camera" entry for a camera."""
    return {"eye": [round(v, 3) for v in cam.eye], "look_at": [round(v, 3) for v in cam.look_at],
            "up": list(cam.up), "fov": cam.fov}


KEYS = {"eye", "look_at", "up", "fov"}       # a view's, in a map file and a camera file
FILE_KEYS = KEYS | {"format"}


def entry(value, source, allowed=KEYS):
    """A view {"eye": [x, y, z], "look_at": [x, y, z], "up": [...], "fov": deg}
    (a map's default view, or a camera file's) as Camera keywords; None stays None."""
    if value is None:
        return None
    if not isinstance(value, dict):
        raise MapError(source, '"camera" must be an object with "eye" and "look_at"')
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise MapError(source, f"unknown key {unknown[0]!r} (known: {', '.join(sorted(allowed))})")
    out = {}
    for key in ("eye", "look_at", "up"):
        if key not in value:
            if key == "up":
                continue
            raise MapError(source, f'"camera" needs "{key}"')
        v = value[key]
        if (not isinstance(v, list) or len(v) != 3
                or any(isinstance(c, bool) or not isinstance(c, (int, float)) or not math.isfinite(c)
                       or abs(c) > checks.MAX_COORDINATE for c in v)):
            raise MapError(source, f'"camera.{key}" must be three finite numbers within {checks.MAX_COORDINATE:g}, '
                                   f'got {v!r}')
        out[key] = tuple(float(c) for c in v)
    if "fov" in value:
        fov = value["fov"]
        if isinstance(fov, bool) or not isinstance(fov, (int, float)) or not math.isfinite(fov):
            raise MapError(source, f'"camera.fov" must be a finite number, got {fov!r}')
        if abs(fov) > 180:
            raise MapError(source, f'"camera.fov" is {fov:g}, beyond 180 in magnitude')
        out["fov"] = float(fov)
    try:
        Camera(**out).validate()
    except UserError as exc:
        raise MapError(source, f'"camera": {exc}') from None
    return out
