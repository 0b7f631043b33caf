"""The bundled aerodrome: a generated two-runway airport marked to Annex 14.

Layout (metres, x east, y north, origin at the aerodrome reference point):
two parallel runways 3,000 m apart and staggered (09L/27R, 3,600 m x 45 m, and
09R/27L, 2,800 m x 45 m, both precision approach), a parallel taxiway 190 m from each
(Annex 14 Table 3-1, code E separation 182.5 m, rounded up), entry taxiways at
the runway ends and along them with curved fillets and runway-holding positions
90 m from the runway centre line (Table 3-2, code 4 precision approach), two
apron taxilanes and rows of stands between them with curved lead-in lines and
stop lines.  Lines are sampled every `spacing` metres, as a surveyed marking
database holds them; curves carry their exact normals.  The seed varies the
entry positions and stand counts.
"""

import numpy as np

from app import camera, markings
from app.markings import TAXI_CENTRE, TAXI_EDGE, TAXI_EDGE_GAP, YELLOW
from app.maps.paths import Path, bar, path_line, polyline

FORMAT = "aerotrace-map/1"
TAXIWAY_WIDTH = 23.0            # Annex 14 3.9.3: code E taxiway, 23 m
FILLET_RADIUS = 50.0            # centre-line turn radius at junctions
HOLD_DISTANCE = 90.0            # Table 3-2: holding position to runway centre line, code 4 precision
PARALLEL_OFFSET = 190.0         # runway centre line to parallel taxiway centre line
STAND_PITCH = 80.0              # code E stands: 65 m wingspan plus 7.5 m clearance each side (3.13.6)
LEAD_IN_RADIUS = 30.0
TURN_OFF = 1500.0               # an entry this far from each first threshold, where the default flight leaves
STOP_LINE = (6.0, 0.3)          # length across the lead-in line, width
RED = "#d8342c"                 # stand safety lines


def _runways():
    north = dict(name=("09L", "27R"), y=1500.0, x=(-1800.0, 1800.0))
    south = dict(name=("09R", "27L"), y=-1500.0, x=(-600.0, 2200.0))
    return north, south


def _taxi(path, **kw):
    return path_line(path, width=TAXI_CENTRE, color=YELLOW, **kw)


def _edges(path, out):
    """Taxiway edge lines, double yellow, each side of a centre-line path."""
    half = TAXIWAY_WIDTH / 2
    for side in (-1, 1):
        # The outer line's outer edge on the pavement edge.
        out.append(path_line(path, offset=side * (half - TAXI_EDGE_GAP / 2 - TAXI_EDGE),
                             width=TAXI_EDGE, double=TAXI_EDGE_GAP, color=YELLOW, cap="butt"))


def _stem(x, y_from, y_to, spacing, out, hold=False):
    """A straight taxiway at x from one east-west taxiway (y_from) to another
    line (y_to: a taxiway or a runway centre line), with fillets both ways at
    each end; with hold, a runway-holding position before y_to."""
    up = np.sign(y_to - y_from)
    heading = 90.0 if up > 0 else -90.0
    r = FILLET_RADIUS
    stem = Path((x, y_from + up * r), heading, spacing).straight(abs(y_to - y_from) - 2 * r)
    out.append(_taxi(stem))
    _edges(Path((x, y_from + up * (r + TAXIWAY_WIDTH)), heading, spacing)
           .straight(abs(y_to - y_from) - 2 * r - 2 * TAXIWAY_WIDTH), out)
    for side in (-1, 1):
        # Off the first line into the stem, and out of the stem onto the second.
        turn_in = Path((x + side * r, y_from), 180.0 if side > 0 else 0.0, spacing)
        turn_in.turn(r, -90.0 * side * up)
        out.append(_taxi(turn_in))
        out.append(_taxi(Path(stem.end, heading, spacing).turn(r, 90.0 * side * -up)))
    if hold:
        out.extend(markings.holding_position((x, y_to - up * HOLD_DISTANCE), (0, up), TAXIWAY_WIDTH))


def _parallel(y, x0, x1, gaps, spacing, out):
    """A parallel taxiway's centre line, and its edges broken at each entry."""
    out.append(_taxi(Path((x0, y), 0.0, spacing).straight(x1 - x0)))
    cuts = sorted(gaps)
    a = x0
    for g in cuts + [x1 + 10 ** 6]:
        b = min(g - FILLET_RADIUS - TAXIWAY_WIDTH, x1)
        if b - a > 10:
            _edges(Path((a, y), 0.0, spacing).straight(b - a), out)
        a = g + FILLET_RADIUS + TAXIWAY_WIDTH
        if a > x1:
            break


def _stands(y_lane, facing, x0, x1, spacing, out):
    """A row of stands off an apron taxilane: curved lead-in line, stop line,
    and a red safety line around each stand."""
    count = 0
    x = x0
    depth = 70.0
    while x + STAND_PITCH / 2 <= x1:
        lead = Path((x - LEAD_IN_RADIUS, y_lane), 0.0, spacing)
        lead.turn(LEAD_IN_RADIUS, 90.0 * facing).straight(depth - LEAD_IN_RADIUS)
        out.append(_taxi(lead, cap="butt"))
        stop = np.array([x, y_lane + facing * (depth - 4.0)])
        half = np.array([STOP_LINE[0] / 2, 0.0])
        out.append(bar(stop - half, stop + half, STOP_LINE[1], color=YELLOW))
        near, far = y_lane + facing * 25.0, y_lane + facing * (depth + 6.0)
        box = [(x - STAND_PITCH / 2 + 2, near), (x + STAND_PITCH / 2 - 2, near),
               (x + STAND_PITCH / 2 - 2, far), (x - STAND_PITCH / 2 + 2, far)]
        n = max(1, int(round(STAND_PITCH / spacing)))
        dense = []
        for a, b in zip(box, box[1:] + box[:1]):
            for k in range(n):
                dense.append(np.asarray(a) + (np.asarray(b) - a) * k / n)
        out.append(polyline(dense, width=0.15, closed=True, color=RED))
        count += 1
        x += STAND_PITCH
    return count


def generate(seed=1, spacing=0.5):
    """The aerodrome as a map document (a dict in the aerotrace-map/1 format)."""
    rng = np.random.default_rng(seed)
    out = []
    north, south = _runways()
    for rw in (north, south):
        out.extend(markings.runway((rw["x"][0], rw["y"]), (rw["x"][1], rw["y"]), 45.0, rw["name"],
                                   "precision", spacing))
    stands = 0
    lane_x0, lane_x1 = -1200.0, 1200.0
    for rw, sign in ((north, -1), (south, 1)):
        y_taxi = rw["y"] + sign * PARALLEL_OFFSET
        x0, x1 = rw["x"]
        inner = np.sort(rng.uniform(x0 + 500, x1 - 500, 3 + int(rng.integers(0, 2))))
        inner = [float(round(v, 1)) for v in inner if abs(v - (x0 + TURN_OFF)) > 150]
        entries = sorted([x0 + 60.0, x0 + TURN_OFF, x1 - 60.0] + inner)
        links = [lane_x0, lane_x1]
        _parallel(y_taxi, min(x0, lane_x0) + 60.0 - FILLET_RADIUS, x1 - 60.0 + FILLET_RADIUS,
                  entries + links, spacing, out)
        for x in entries:
            _stem(x, y_taxi, rw["y"], spacing, out, hold=True)
        # Apron taxilane, linked to the parallel taxiway near both ends.
        y_lane = sign * -350.0
        out.append(_taxi(Path((lane_x0 - 2 * FILLET_RADIUS, y_lane), 0.0, spacing)
                         .straight(lane_x1 - lane_x0 + 4 * FILLET_RADIUS)))
        for x in links:
            _stem(x, y_taxi, y_lane, spacing, out)
        # Stands face the middle of the apron.
        stands += _stands(y_lane, sign, lane_x0 + 60.0 + float(rng.uniform(0, 20)), lane_x1 - 60.0, spacing, out)
    return {"format": FORMAT, "name": f"generated aerodrome (seed {seed}, {stands} stands)",
            "background": "#3b3e40", "sky": "#9cc3e6", "camera": camera.as_map_entry(camera.approach((north["x"][0], north["y"]), (north["x"][1], north["y"]))),
            "polylines": out}
