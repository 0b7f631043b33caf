"""The generated aerodrome and the Annex 14 marking rules it is built from."""

import json

import numpy as np
import pytest

from aerotrace import data
from aerotrace.method import geometry, winding
from aerotrace.map import mapfile
from aerotrace.scene import build
from aerotrace.sources import markings
from aerotrace.sources import aerodrome, strokes
from aerotrace.sources.paths import Path
from oracles import winding_number


@pytest.fixture(scope="module")
def doc():
    return aerodrome.generate(1)


def test_bundled_map_is_the_generators_output(doc):
    bundled = json.loads(data.path("aerodrome.json").read_text())
    assert bundled == json.loads(json.dumps(doc, separators=(",", ":")))


def test_size_and_content(doc):
    sc = build.from_map(mapfile.from_dict(doc, "aerodrome"))
    lo, hi = sc.table.bounds()
    assert hi[0] - lo[0] >= 4000 and hi[1] - lo[1] >= 3000
    # Lines written as their geometry: about two segments a polyline, one per straight run or quarter turn.
    assert len(doc["polylines"]) >= 500 and sc.table.given <= 3 * len(doc["polylines"])
    assert len(sc.table) <= 17_000
    stop_lines = [p for p in doc["polylines"] if p.get("width") == aerodrome.STOP_LINE[1] and len(p["points"]) == 2]
    assert len(stop_lines) >= 40
    assert sc.map.camera is not None


def test_threshold_stripes_by_runway_width():
    assert [markings.threshold_stripes(w) for w in (18, 23, 30, 45, 60)] == [4, 6, 8, 12, 16]


def bars(features, width, length=None):
    def long(f):
        return length is None or abs(np.linalg.norm(np.subtract(*f["points"])) - length) < 1e-6
    return [f for f in features if f.get("width") == width and len(f["points"]) == 2 and f.get("cap") == "butt"
            and long(f)]


def test_precision_runway_markings():
    feats = markings.runway((0, 0), (3600, 0), 45.0, ("09L", "27R"))
    thresholds = bars(feats, markings.STRIPE_WIDTH, markings.THRESHOLD_LENGTH)
    assert len(thresholds) == 24                      # 12 at each end
    xs = sorted({round(min(p[0] for p in f["points"]), 3) for f in thresholds})
    assert xs == [6.0, 3600 - 36.0]                   # 6 m in, 30 m long
    aiming = bars(feats, 10.0)
    assert len(aiming) == 4 and sorted({min(p[0] for p in f["points"]) for f in aiming})[0] == 400.0
    tdz = bars(feats, markings.TDZ_STRIPE, markings.TDZ_LENGTH)
    starts = sorted({min(p[0] for p in f["points"]) for f in tdz if max(p[0] for p in f["points"]) < 1800})
    assert starts == [150.0, 300.0, 600.0, 750.0, 900.0]   # 6 pairs less the one at the aiming point
    centre = [f for f in feats if f.get("dash") == [30.0, 20.0]]
    assert len(centre) == 1 and centre[0]["width"] == 0.9
    assert len([f for f in feats if f.get("width") == markings.SIDE_STRIPE and "dash" not in f]) == 2


def test_visual_runway_has_no_touchdown_zone():
    feats = markings.runway((0, 0), (1000, 0), 23.0, ("04", "22"), "visual")
    assert not bars(feats, markings.TDZ_STRIPE, markings.TDZ_LENGTH)
    assert not bars(feats, markings.STRIPE_WIDTH, markings.THRESHOLD_LENGTH)


def test_holding_position_pattern_a():
    lines = markings.holding_position((0, 0), (0, 1), 23.0)
    assert len(lines) == 4
    assert [bool(line.get("dash")) for line in lines] == [False, False, True, True]
    ys = [line["points"][0][1] for line in lines]
    assert np.allclose(np.diff(ys), markings.HOLD_LINE + markings.HOLD_SPACING)
    assert all(abs(line["points"][1][0] - line["points"][0][0]) == 23.0 for line in lines)


def test_every_runway_entry_has_a_holding_position(doc):
    solid_holds = [p for p in doc["polylines"] if p.get("width") == markings.HOLD_LINE and len(p["points"]) == 2
                   and "dash" not in p and "double" not in p
                   and abs(np.linalg.norm(np.subtract(*p["points"])) - aerodrome.TAXIWAY_WIDTH) < 1e-6]
    # Each entry ends in two fillets onto the runway centre line (y = +-1500).
    onto_runway = [p for p in doc["polylines"] if p.get("width") == markings.TAXI_CENTRE and "double" not in p
                   and abs(abs(p["points"][-1][1]) - 1500.0) < 1e-6]
    entries = len(onto_runway) // 2
    assert entries >= 8 and len(solid_holds) == 2 * entries


def test_a_survey_density_map_traces_as_few_segments():
    dense = aerodrome.generate(1, spacing=0.5)
    sc = build.from_map(mapfile.from_dict(dense, "dense"))
    assert sc.table.given >= 100_000 and len(sc.table) <= 17_000


def test_arcs_with_their_normals_are_exact_circles():
    path = Path((0, 0), 0.0, spacing=2.0).straight(10).turn(50, 90).straight(10)
    pts, nrm = path.arrays()
    arc = slice(10, len(pts) - 10)
    p1, p2, v1, v2 = pts[arc][:-1], pts[arc][1:], nrm[arc][:-1], nrm[arc][1:]
    curve = geometry.curve_points(p1[:, None], p2[:, None], v1[:, None], v2[:, None], np.linspace(0, 1, 21))
    assert np.abs(geometry.norm(curve - np.array([10.0, 50.0])) - 50).max() < 1e-9


def test_stroke_font_has_every_designator_character():
    for ch in "0123456789LCR":
        strokes_ = strokes.text_strokes(ch, (0, 0), (1, 0), (0, 1))
        pts = np.concatenate([s for s, _ in strokes_])
        assert pts[:, 1].min() >= -0.01 and pts[:, 1].max() <= 9.01


def test_pavements_under_the_markings(doc):
    """Runways and taxiways asphalt, aprons concrete, grass between, and a
    fillet paved inside a junction's turn but not beyond its inner edge."""
    sc = build.from_map(mapfile.from_dict(doc, "aerodrome"))
    north_y, taxi_y = 1500.0, 1500.0 - aerodrome.PARALLEL_OFFSET
    x = -1800.0 + aerodrome.TURN_OFF            # an entry taxiway
    half = aerodrome.TAXIWAY_WIDTH / 2
    r_in = aerodrome.FILLET_RADIUS - half
    centre = np.array([x + aerodrome.FILLET_RADIUS, taxi_y + aerodrome.FILLET_RADIUS])
    corner = np.array([x + half, taxi_y + half])
    diagonal = (corner - centre) / np.linalg.norm(corner - centre)
    points = np.array([[0.0, north_y + 10], [0.0, taxi_y + 5], [0.0, -350.0 + 40.0], [0.0, 800.0],
                       centre + diagonal * (r_in + 2.0), centre + diagonal * (r_in - 2.0)])
    surface = {"asphalt": 1, "concrete": 2, "grass": 3}
    got = []
    for p in points:
        k = [a for a in np.flatnonzero(sc.table.kind != 0) if _inside(sc.table, a, p)]
        got.append(sc.table.surface[k[-1]] if k else sc.table.ground)     # the top one in draw order
    assert got == [surface[s] for s in ("asphalt", "asphalt", "concrete", "grass", "asphalt", "grass")]


def _inside(table, area, p):
    k = np.flatnonzero(table.polyline == area)
    w = winding_number(p[None], table.p1[k], table.p2[k], table.v1[k], table.v2[k])
    return bool(winding.inside(w, table.kind[area])[0])
