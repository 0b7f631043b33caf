"""The OpenStreetMap importer on small fixtures and on LFPG from ../shared/data."""

import json

import numpy as np
import pytest

from aerotrace.map import mapfile
from aerotrace import reference
from aerotrace.scene import build
from aerotrace.sources import markings
from aerotrace.errors import MapError
from aerotrace.sources import osm, dispatch
from helpers import FIXTURES, SHARED_DATA


@pytest.mark.parametrize("name", ["small.overpass.json", "small.geojson"])
def test_small_fixture(name):
    doc, rep = osm.to_map(json.loads((FIXTURES / name).read_text()), name)
    assert (rep.taxiways, rep.runways, rep.stands, rep.areas, rep.bands) == (1, 1, 1, 3, 1)
    assert (rep.holding_positions, rep.holding_skipped) == (1, 1)     # the second is on no taxiway
    sc = build.from_map(mapfile.from_dict(doc, name))
    assert len(sc.table) > 100
    holds = [p for p in doc["polylines"] if p.get("width") == markings.HOLD_LINE and len(p["points"]) == 2]
    assert len(holds) == 4
    # The dashed lines lie on the runway side (the runway is north, y > 0 here).
    dashed = np.mean([p["points"][0][1] for p in holds if p.get("dash")])
    solid = np.mean([p["points"][0][1] for p in holds if not p.get("dash")])
    assert dashed > solid


def test_both_formats_give_the_same_map():
    a, _ = osm.to_map(json.loads((FIXTURES / "small.overpass.json").read_text()))
    b, _ = osm.to_map(json.loads((FIXTURES / "small.geojson").read_text()))
    assert a["polylines"] == b["polylines"]
    assert sorted((x["surface"], len(x["rings"])) for x in a["areas"]) == \
        sorted((x["surface"], len(x["rings"])) for x in b["areas"])


def _shoelace(ring):
    x, y = np.array(ring).T
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


@pytest.mark.parametrize("name", ["small.overpass.json", "small.geojson"])
def test_pavements_become_filled_areas(name):
    """The apron polygon (concrete), the split multipolygon joined into one
    ring with its hole (asphalt), the runway's rectangle; a taxiway band."""
    doc, _ = osm.to_map(json.loads((FIXTURES / name).read_text()), name)
    by_rings = sorted(doc["areas"], key=lambda a: len(a["rings"]))
    apron, runway, hangar = sorted(by_rings[:2], key=lambda a: a["order"]) + [by_rings[2]]
    assert apron["surface"] == "concrete" and runway["surface"] == "asphalt" and runway["order"] == 1
    outer, hole = hangar["rings"]
    assert hangar["surface"] == "asphalt" and len(outer) == 4 and len(hole) == 4
    assert abs(_shoelace(outer) - 288.4 * 111.2) < 300          # 0.004 deg lon x 0.001 deg lat at 50 N
    assert abs(_shoelace(runway["rings"][0]) - 45 * 2866) < 2000
    sc = build.from_map(mapfile.from_dict(doc, name))
    centre = np.mean(np.array(hole), axis=0)
    inside_outer = np.array(outer[0]) + 5.0 * np.sign(centre - np.array(outer[0]))
    t0 = np.zeros(2)
    colour, *_ = reference.shade(sc.table, sc.grid, t0, np.array([centre, inside_outer]), np.zeros((2, 2)),
                                 np.zeros((2, 2)), "paper")
    green = colour[:, 1] / colour[:, 2]
    assert green[0] > 3 and abs(green[1] - 1) < 0.2                # grass in the hole, grey pavement around
    bands = [p for p in doc["polylines"] if p.get("order") == osm.BAND_ORDER]
    assert len(bands) == 1 and bands[0]["width"] == osm.DEFAULT_TAXIWAY_WIDTH


def test_render_loads_osm_directly():
    m = dispatch.load(FIXTURES / "small.overpass.json")
    assert len(m.polylines) > 10 and m.camera is not None


def test_nothing_usable_is_a_clear_fault():
    with pytest.raises(MapError, match="no OpenStreetMap ways or nodes"):
        osm.to_map({"elements": []}, "empty.json")
    with pytest.raises(MapError, match="no taxiway, runway"):
        osm.to_map({"elements": [{"type": "node", "id": 1, "lat": 1.0, "lon": 2.0, "tags": {"aeroway": "gate"}}]},
                   "gates.json")


def _runway(lon1, lon2, lat=0.0):
    return {"type": "way", "id": 2, "geometry": [{"lat": lat, "lon": lon1}, {"lat": lat, "lon": lon2}],
            "tags": {"aeroway": "runway", "ref": "09/27", "width": "45"}}


def test_a_stray_way_far_off_is_refused():
    """One way 12,000 km from the rest would make a map of a hemisphere."""
    doc = json.loads((FIXTURES / "small.overpass.json").read_text())
    doc["elements"].append({"type": "way", "id": 99, "geometry": [{"lat": -40.0, "lon": 150.0},
                                                                   {"lat": -40.001, "lon": 150.0}],
                            "tags": {"aeroway": "taxiway"}})
    with pytest.raises(MapError, match=r"the position -40\.\d*, 150 lies 1\d,\d{3} km from the rest"):
        osm.to_map(doc, "stray.json")


def test_data_across_the_antimeridian_is_projected_about_itself():
    doc, _ = osm.to_map({"elements": [_runway(179.99, -179.99)]}, "dateline.json")
    lines = [np.array(p["points"]) for p in doc["polylines"]]
    extent = np.ptp(np.concatenate(lines), axis=0)
    assert 2200 < extent[0] < 2227 and np.abs(np.concatenate(lines)).max() < 1200


def test_real_lfpg():
    path = SHARED_DATA / "osm" / "LFPG.overpass.json"
    if not path.exists():
        pytest.skip(f"{path} is absent (real aerodrome data lives beside the checkout)")
    doc, rep = osm.to_map(json.loads(path.read_text()), str(path))
    assert rep.tags["taxiway"] == 779 and rep.taxiways == 779 + rep.tags["taxilane"]
    assert rep.stands == 526 and rep.holding_positions + rep.holding_skipped == 156
    assert rep.holding_positions >= 150
    sc = build.from_map(mapfile.from_dict(doc, "LFPG"))
    # The whole airport; its ways' straight runs traced as fewer segments than given.
    assert 15_000 < len(sc.table) < sc.table.given
