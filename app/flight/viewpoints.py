"""The viewer's numbered viewpoints for any scene."""

import numpy as np

from aerotrace import camera

PILOT_EYE = 4.0          # metres: a medium jet's cockpit over the taxiway
TOWER = 60.0             # metres


def _taxi(sc):
    """Along the longest yellow line, at a pilot's eye height."""
    t = sc.table
    yellow = (t.color[:, 0] > 0.4) & (t.color[:, 1] > 0.2) & (t.color[:, 2] < 0.1)
    lengths = np.bincount(t.polyline, weights=np.linalg.norm(t.p2 - t.p1, axis=1), minlength=len(t.color))
    candidates = np.flatnonzero(yellow)
    pl = candidates[np.argmax(lengths[candidates])] if len(candidates) else int(np.argmax(lengths))
    segs = np.flatnonzero(t.polyline == pl)
    k = segs[len(segs) // 5]
    d = t.p2[k] - t.p1[k]
    d /= np.linalg.norm(d)
    eye = t.p1[k]
    ahead = eye + d * 100.0
    return camera.Camera(eye=(eye[0], eye[1], PILOT_EYE), look_at=camera.inside((ahead[0], ahead[1], 0.0)), fov=60.0)


def viewpoints(sc, aspect=16 / 9):
    """1 approach, 2 taxi, 3 tower (over the middle of the map, where the
    terminal area usually is, looking south), 4 overhead (north up)."""
    lo, hi = sc.table.bounds()
    centre = (lo + hi) / 2
    tower = camera.Camera(eye=(centre[0], centre[1], TOWER), look_at=camera.inside((centre[0], centre[1] - 400.0, 0.0)),
                          fov=50.0)
    above = camera.top_down(lo, hi)
    # Nudged north so that the flying camera, which keeps a heading, sees north up.
    # (At the north end of the coordinates a camera may have, the eye moves south instead.)
    nudge = 1e-3 * above.eye[2]
    y_eye, y_at = (centre[1], centre[1] + nudge) if centre[1] + nudge <= camera.LIMIT else (centre[1] - nudge, centre[1])
    overhead = camera.Camera(eye=(centre[0], y_eye, above.eye[2]), look_at=(centre[0], y_at, 0.0), fov=above.fov)
    return {1: sc.default_camera(aspect), 2: _taxi(sc), 3: tower, 4: overhead}
