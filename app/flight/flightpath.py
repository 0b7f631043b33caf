"""Flight paths: the camera over time, recorded, replayed and flown headless.

A path is a list of samples (time, eye, heading, pitch, fov), format
``aerotrace-path/1``; between samples the camera moves linearly (heading the
short way round).  A path's clock starts at its first sample, whatever its
time (a path from t = 100 to 101 lasts one second, as one from -5 to -4).
``approach_and_taxi`` builds the bundled aerodrome's
default path: a 3 degree approach to runway 09L, touchdown at the aiming
point, roll-out, the turn-off and taxiing along the parallel taxiway.
"""

import itertools
import json
import math
from dataclasses import dataclass, field

import numpy as np

from aerotrace import checks, contract
from aerotrace import camera
from aerotrace.map import mapfile
from aerotrace.errors import UserError
from aerotrace.flight.controls import MAX_PITCH, MOUSE_DEGREES, Flight, Inputs
from aerotrace.sources import aerodrome

BUNDLED = "approach-taxi.path.json"    # the bundled aerodrome's path (approach_and_taxi's), in the package's data


@dataclass
class FlightPath:
    samples: list = field(default_factory=list)   # (t, (x, y, z), heading, pitch, fov)
    # The samples' times as an array, with the count they were taken from: at()
    # looks a time up in it, and a path recorded on meanwhile makes it anew.
    _times: tuple = field(default=(0, None), init=False, repr=False, compare=False)

    @property
    def duration(self):
        return self.samples[-1][0] - self.samples[0][0] if self.samples else 0.0

    def record(self, t, flight):
        self.samples.append((float(t), tuple(float(v) for v in flight.position), float(flight.heading),
                             float(flight.pitch), float(flight.fov)))

    def times(self):
        if self._times[0] != len(self.samples):
            self._times = (len(self.samples), np.array([s[0] for s in self.samples]))
        return self._times[1]

    def at(self, t):
        """The flight t seconds after the path's start (clamped to the path)."""
        times = self.times()
        t = min(max(times[0] + t, times[0]), times[-1])
        k = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)) if len(times) > 1 else 0
        a = self.samples[k]
        b = self.samples[min(k + 1, len(self.samples) - 1)]
        f = 0.0 if b[0] == a[0] else (t - a[0]) / (b[0] - a[0])
        pos = tuple(float(p + (q - p) * f) for p, q in zip(a[1], b[1]))
        turn = (b[2] - a[2] + 180.0) % 360.0 - 180.0
        return Flight(position=pos, heading=(a[2] + turn * f) % 360.0, pitch=a[3] + (b[3] - a[3]) * f,
                      fov=a[4] + (b[4] - a[4]) * f)

    def to_json(self):
        return json.dumps({"format": contract.PATH_FORMAT, "samples": [
            {"t": round(t, 4), "eye": [round(v, 4) for v in eye], "heading": round(h, 4), "pitch": round(p, 4),
             "fov": round(fov, 4)} for t, eye, h, p, fov in self.samples]}, indent=None)

    @classmethod
    def load(cls, path):
        doc = mapfile.read_json(path)
        if not isinstance(doc, dict) or doc.get("format") != contract.PATH_FORMAT:
            raise UserError(f'{path}: not a flight path ("format" must be "{contract.PATH_FORMAT}")')
        out = cls()
        last = -math.inf
        samples = doc.get("samples", [])
        if not isinstance(samples, list):
            raise UserError(f'{path}: "samples" must be a list')
        rows = _checked_at_once(samples)
        if rows is not None:
            out.samples = [(t, (x, y, z), h, p, f) for t, x, y, z, h, p, f in rows]
        else:                         # one at a time, for the message that names the first fault
            for i, s in enumerate(samples):
                out.samples.append(_sample(s, f"{path}: sample {i}", last))
                last = out.samples[-1][0]
        if not out.samples:
            raise UserError(f"{path}: a flight path needs at least one sample")
        return out


MAX_TIME = 1.0e7          # seconds of flight (116 days)
MAX_HEADING = 1.0e6       # degrees either way: a heading wound up that far is still exact in float64


def _checked_at_once(samples):
    """Every sample as a row (t, x, y, z, heading, pitch, fov) where all of
    them pass _sample's checks, tested as arrays (a path of a million
    samples loads in seconds); None where any may not."""
    try:
        rows = [(s["t"], *s["eye"], s["heading"], s["pitch"], s.get("fov", camera.DEFAULT_FOV)) for s in samples]
    except (KeyError, TypeError, AttributeError):
        return None
    if not rows or not set(map(type, itertools.chain.from_iterable(rows))) <= {int, float}:   # bool is no number
        return None
    try:
        a = np.array(rows, dtype=np.float64)
    except (OverflowError, ValueError):       # an integer past float's range; an eye of other than 3 numbers
        return None
    if a.ndim != 2 or a.shape[1] != 7:
        return None
    t, eye, heading, pitch, fov = a[:, 0], a[:, 1:4], a[:, 4], a[:, 5], a[:, 6]
    fine = (np.isfinite(a).all() and (np.abs(t) <= MAX_TIME).all() and (np.abs(eye) <= checks.MAX_COORDINATE).all()
            and (np.abs(heading) <= MAX_HEADING).all() and (np.abs(pitch) <= MAX_PITCH).all()
            and ((fov >= camera.MIN_FOV) & (fov <= camera.MAX_FOV)).all() and (np.diff(t) >= 0).all()
            and (eye[:, 2] > 0).all())
    return a.tolist() if fine else None


def _sample(s, where, last):
    """One sample of a path file as (t, eye, heading, pitch, fov), checked."""
    if not isinstance(s, dict) or not all(k in s for k in ("t", "eye", "heading", "pitch")):
        raise UserError(f"{where}: needs t, eye [x, y, z], heading, pitch")
    try:
        t = checks.number(s["t"], "t", -MAX_TIME, MAX_TIME)
        eye = checks.vector(s["eye"], "eye", limit=checks.MAX_COORDINATE)
        heading = checks.number(s["heading"], "heading", -MAX_HEADING, MAX_HEADING, unit=" degrees")
        pitch = checks.number(s["pitch"], "pitch", -MAX_PITCH, MAX_PITCH, unit=" degrees")
        fov = camera.check_fov(s.get("fov", camera.DEFAULT_FOV))
    except UserError as exc:
        raise UserError(f"{where}: {exc}") from None
    if t < last:
        raise UserError(f"{where}: times must not decrease")
    if eye[2] <= 0:
        raise UserError(f"{where}: the eye must be above the plane")
    return t, eye, heading, pitch, fov


def approach_and_taxi(dt=0.5):
    """The bundled aerodrome's default path (see the module docstring)."""
    x0, y = aerodrome.THRESHOLD_09L
    eye, glide = 4.0, math.radians(3.0)
    legs = []                                  # (x, y, z, heading) along the way, densely

    def add(x, yy, z, heading):
        legs.append((x, yy, z, heading))

    for d in np.arange(-2000.0, 0.0, 10.0):     # on the glide path, 15 m over the threshold
        add(x0 + d, y, 15.0 - d * math.tan(glide) + eye, 0.0)
    touchdown = 400.0
    for d in np.arange(0.0, touchdown, 10.0):   # flare to the aiming point
        f = d / touchdown
        add(x0 + d, y, eye + 15.0 * (1 - f) ** 2, 0.0)
    turn_x = x0 + aerodrome.TURN_OFF
    r = aerodrome.FILLET_RADIUS
    for d in np.arange(x0 + touchdown, turn_x - r, 10.0):
        add(d, y, eye, 0.0)
    for a in np.linspace(0, 90, 19)[1:]:        # right turn off the runway
        t = math.radians(a)
        add(turn_x - r + r * math.sin(t), y - r + r * math.cos(t), eye, -a)
    y_taxi = y - aerodrome.PARALLEL_OFFSET
    for yy in np.arange(y - r, y_taxi + r, -10.0):
        add(turn_x, yy, eye, -90.0)
    for a in np.linspace(0, 90, 19)[1:]:        # right again, west along the parallel taxiway
        t = math.radians(a)
        add(turn_x - r + r * math.cos(t), y_taxi + r - r * math.sin(t), eye, -90.0 - a)
    for x in np.arange(turn_x - r, turn_x - r - 400.0, -10.0):
        add(x, y_taxi, eye, 180.0)
    # Speeds: 70 m/s on approach, slowing to 15 m/s on the runway, 10 m/s taxiing.
    pts = np.array([(x, yy, z) for x, yy, z, _ in legs])
    dist = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))]
    runway_end = np.searchsorted(pts[:, 0] >= turn_x - r, True)
    speed = np.interp(dist, [0.0, dist[len(np.arange(-2000.0, 0.0, 10.0))] + touchdown, dist[runway_end], dist[-1]],
                      [70.0, 60.0, 12.0, 10.0])
    times = np.r_[0.0, np.cumsum(np.diff(dist) / ((speed[1:] + speed[:-1]) / 2))]
    path = FlightPath()
    for t in np.arange(0.0, times[-1], dt):
        k = min(int(np.searchsorted(times, t, side="right")) - 1, len(times) - 2)
        f = (t - times[k]) / (times[k + 1] - times[k])
        p = pts[k] + (pts[k + 1] - pts[k]) * f
        heading = legs[k][3] + ((legs[k + 1][3] - legs[k][3] + 180) % 360 - 180) * f
        pitch = -3.0 if p[2] > eye + 0.5 else -2.0
        path.record(t, Flight(position=tuple(p), heading=heading % 360, pitch=pitch, fov=50.0))
    return path


def forward_from(camera, seconds=8.0, dt=0.25, turn=2.0):
    """A flight from a camera holding W (forward at the height-scaled speed)
    and turning slowly, `turn` degrees per second: a viewpoint's path for
    timing the window while it moves."""
    flight = Flight.from_camera(camera)
    path = FlightPath()
    for k in range(int(round(seconds / dt)) + 1):
        path.record(k * dt, flight)
        flight = flight.step(dt, Inputs(forward=1.0, look_dx=-turn * dt / MOUSE_DEGREES))
    return path
