"""The OpenStreetMap importer on small fixtures and on LFPG from ../shared/data."""

import json

import numpy as np
import pytest

from app import mapfile, markings, scene
from app.errors import MapError
from app.maps import osm, sources
from conftest import SHARED_DATA, TESTS

FIXTURES = TESTS / "fixtures"


@pytest.mark.parametrize("name", ["small.overpass.json", "small.geojson"])
def test_small_fixture(name):
    doc, rep = osm.to_map(json.loads((FIXTURES / name).read_text()), name)
    assert (rep.taxiways, rep.runways, rep.stands, rep.polygons_left) == (1, 1, 1, 1)
    assert (rep.holding_positions, rep.holding_skipped) == (1, 1)     # the second is on no taxiway
    sc = scene.from_map(mapfile.from_dict(doc, name))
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


def test_render_loads_osm_directly():
    m = sources.load(FIXTURES / "small.overpass.json")
    assert len(m.polylines) > 10 and m.camera is not None


def test_nothing_usable_is_a_clear_fault():
    with pytest.raises(MapError, match="no OpenStreetMap ways or nodes"):
        osm.to_map({"elements": []}, "empty.json")
    with pytest.raises(MapError, match="no taxiway, runway"):
        osm.to_map({"elements": [{"type": "node", "id": 1, "lat": 1.0, "lon": 2.0, "tags": {"aeroway": "gate"}}]},
                   "gates.json")


def test_real_lfpg():
    path = SHARED_DATA / "osm" / "LFPG.overpass.json"
    if not path.exists():
        pytest.skip(f"{path} is absent (real aerodrome data lives beside the checkout)")
    doc, rep = osm.to_map(json.loads(path.read_text()), str(path))
    assert rep.tags["taxiway"] == 779 and rep.taxiways == 779 + rep.tags["taxilane"]
    assert rep.stands == 526 and rep.holding_positions + rep.holding_skipped == 156
    assert rep.holding_positions >= 150
    sc = scene.from_map(mapfile.from_dict(doc, "LFPG"))
    assert len(sc.table) > 20_000
