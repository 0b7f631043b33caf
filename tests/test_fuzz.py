"""Property-based fuzzing of what users give: mutated map files, apt.dat and
OpenStreetMap inputs either load into a scene the GPU tables accept, or fail
with one UserError line that names the file; never another exception, a
warning or a partial result.  Examples are bounded (CI runs a fixed seed:
the "ci" profile in conftest.py)."""

import json
import math
import os
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from aerotrace import gpu
from aerotrace.scene import build
from aerotrace.errors import MapError, UserError
from aerotrace.sources import dispatch
from helpers import FIXTURES, MAPS

EXTREMES = [1e300, -1e300, 1e-300, 0, -1, 2 ** 63, math.nan, math.inf, -math.inf, "", "x", "#ffffff", None, True,
            [], {}, [0, 0], [[0, 0]], [1e300, 0], {"points": []}]
FIELD_EXTREMES = ["nan", "inf", "-1e999", "1e300", "-0", "91", "-181", "x", "", "99", "1e-300", "300", "-5"]
EXAMPLES = int(os.environ.get("AEROTRACE_FUZZ_EXAMPLES", 120))   # per test; more for a deeper search


def paths(doc, prefix=()):
    """Every place in a JSON document: key paths to each value."""
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for k, v in enumerate(doc):
            yield from paths(v, prefix + (k,))


def mutated(doc, path, action, value):
    """A copy of doc with the value at path replaced, deleted or duplicated."""
    doc = json.loads(json.dumps(doc))
    if not path:
        return value if action == "replace" else doc
    parent = doc
    for key in path[:-1]:
        parent = parent[key]
    key = path[-1]
    if action == "replace":
        parent[key] = value
    elif action == "delete":
        del parent[key]
    elif isinstance(parent, list):
        parent.insert(key, parent[key])
    return doc


@st.composite
def map_texts(draw, docs):
    """The text of a mutated document; some truncated, some with a key twice."""
    doc = draw(st.sampled_from(docs))
    places = list(paths(doc))
    for _ in range(draw(st.sampled_from([1, 1, 1, 2, 3]))):
        path = draw(st.sampled_from(places))
        action = draw(st.sampled_from(["replace", "replace", "delete", "duplicate"]))
        doc = mutated(doc, path, action, draw(st.sampled_from(EXTREMES)))
        places = list(paths(doc))
    text = json.dumps(doc, allow_nan=True)
    if draw(st.booleans()) and isinstance(doc, dict) and doc:
        key = draw(st.sampled_from(sorted(map(str, doc))))
        text = text[:-1] + f', {json.dumps(key)}: {json.dumps(draw(st.sampled_from(EXTREMES)))}}}'
    if draw(st.integers(0, 4)) == 0:
        text = text[:draw(st.integers(0, len(text)))]
    return text


def loads_or_says_why(path, load):
    """The property: load gives a scene whose GPU tables pack, or one UserError line naming the file."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            sc = load(path)
            gpu.pack_scene(sc.table, sc.grid)
        except UserError as exc:
            message = str(exc)
            assert message and "\n" not in message
            if isinstance(exc, MapError):
                assert str(path) in message
            return f"refused: {message.split(': ', 1)[-1][:40]}"
    assert len(sc.table) > 0 and np.isfinite(sc.table.p1).all()
    return "loaded"


FUZZ = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                             HealthCheck.too_slow])


@FUZZ
@given(text=map_texts(list(MAPS.values())))
def test_mutated_map_files(tmp_path, text):
    path = tmp_path / "fuzz.json"
    path.write_text(text)
    event(loads_or_says_why(path, build.load))


OSM_DOCS = [json.loads((FIXTURES / name).read_text()) for name in ("small.overpass.json", "small.geojson")]


@FUZZ
@given(text=map_texts(OSM_DOCS))
def test_mutated_openstreetmap_data(tmp_path, text):
    path = tmp_path / "fuzz.osm.json"
    path.write_text(text)
    event(loads_or_says_why(path, build.load))


APT_LINES = (FIXTURES / "small.apt.dat").read_text(encoding="latin-1").splitlines()


@st.composite
def apt_texts(draw):
    lines = list(APT_LINES)
    for _ in range(draw(st.integers(1, 3))):
        k = draw(st.integers(0, len(lines) - 1))
        action = draw(st.sampled_from(["field", "field", "field", "delete", "duplicate"]))
        if action == "field" and lines[k].split():
            fields = lines[k].split()
            fields[draw(st.integers(0, len(fields) - 1))] = draw(st.sampled_from(FIELD_EXTREMES))
            lines[k] = " ".join(fields)
        elif action == "delete" and len(lines) > 1:
            del lines[k]
        else:
            lines.insert(k, lines[k])
    text = "\n".join(lines) + "\n"
    if draw(st.integers(0, 4)) == 0:
        text = text[:draw(st.integers(0, len(text)))]
    return text


@FUZZ
@given(text=apt_texts())
def test_mutated_apt_dat(tmp_path, text):
    path = tmp_path / "fuzz.apt.dat"
    path.write_text(text, encoding="latin-1")
    event(loads_or_says_why(path, build.load))


@pytest.mark.parametrize("name", ["small.apt.dat", "small.overpass.json", "small.geojson"])
def test_the_unmutated_inputs_load(name):
    """The property's other side: the fixtures the mutations start from load."""
    assert loads_or_says_why(FIXTURES / name, build.load) == "loaded"


def test_the_unmutated_maps_load(tmp_path):
    for name, doc in MAPS.items():
        path = tmp_path / f"{name}.json"
        path.write_text(json.dumps(doc))
        assert loads_or_says_why(path, build.load) == "loaded"


def test_sources_reject_a_map_file_named_like_apt_dat(tmp_path):
    path = tmp_path / "map.apt.dat"
    path.write_text(json.dumps(MAPS["mixed"]))
    with pytest.raises(MapError):
        dispatch.load(path)
