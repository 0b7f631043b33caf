"""The X-Plane importer: rows, beziers flattened for spherical interpolation,
styles, the projection, and the real airports in ../shared/data."""

import json
import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from pyproj import Geod

from aerotrace import contract, gpu
from aerotrace import reference
from aerotrace.method import geometry
from aerotrace.map import mapfile
from aerotrace.scene import build, segments
from aerotrace.errors import MapError
from aerotrace.sources import bezier, dispatch, markings, xplane
from aerotrace.sources.projection import LocalProjection
from helpers import FIXTURES, SHARED_DATA

FIXTURE = FIXTURES / "small.apt.dat"
REAL = {"LFPG": 954, "EDDM": 507}    # painted linear features (rows 120) in each file
TRACED = {"LFPG": (5_000, 15_000), "EDDM": (2_000, 8_000)}    # the whole airport, in the fewest segments


@pytest.fixture(scope="module")
def small():
    return xplane.parse(xplane.read_lines(FIXTURE), FIXTURE)


def test_every_row_type_is_read(small):
    assert (small.icao, small.name, small.datum) == ("XTST", "Test Field", (50.0, 8.0))
    assert [rw["width"] for rw in small.runways] == [45.0, 23.0]
    assert small.runways[0]["ends"][0][:1] == ("09",) and small.runways[0]["ends"][1][3] == 2
    assert len(small.pavements) == 1 and [len(r.nodes) for r in small.pavements[0]["rings"]] == [4, 3]
    assert all(r.closed for r in small.pavements[0]["rings"])
    assert [len(f["chains"][0].nodes) for f in small.features] == [2, 2, 3, 5, 3]
    assert small.features[2]["chains"][0].closed and not small.features[0]["chains"][0].closed
    assert small.features[4]["chains"][0].closed and small.features[4]["chains"][0].nodes[-1].row == 113
    assert [r["name"] for r in small.ramps] == ["Stand 1", "Stand 2"]
    node = small.features[1]["chains"][0].nodes[0]
    assert node.ctrl == (49.9967, 8.0105) and node.line == 2


def true_bezier(airport, feature, closed=False, pieces=None):
    """Dense points of a feature's curve (its first pieces), straight from the apt.dat definition."""
    project = LocalProjection(*airport.datum)
    nodes = airport.features[feature]["chains"][0].nodes
    pairs = list(zip(nodes, nodes[1:] + ([nodes[0]] if closed else [])))[:pieces]
    out = []
    for a, b in pairs:
        p0, p3 = project([a.lat, b.lat], [a.lon, b.lon])
        p1 = project(*a.ctrl) if a.ctrl else p0
        p2 = 2 * p3 - project(*b.ctrl) if b.ctrl else p3
        out.append(bezier.evaluate(np.array([p0, p1, p2, p3]), np.linspace(0, 1, 400)))
    return np.concatenate(out)


def rendered_distance(doc, index, points):
    """Distance from points to the interpolating curves of one map polyline."""
    m = mapfile.from_dict({**doc, "polylines": [doc["polylines"][index]]}, "one")
    t = segments.build(m)
    n = len(t)
    p = np.repeat(points, n, axis=0)
    k = np.tile(np.arange(n), len(points))
    d, _ = geometry.true_distance(p, t.p1[k], t.p2[k], t.v1[k], t.v2[k], samples=33, refine=30)
    return d.reshape(len(points), n).min(axis=1)


@pytest.mark.parametrize("feature, closed, pieces", [(1, False, None), (2, True, None), (3, False, 3)])
def test_beziers_are_rebuilt_within_the_tolerance(small, feature, closed, pieces):
    doc, _ = xplane.to_map(small)
    lines = [i for i, p in enumerate(doc["polylines"]) if p.get("normals")]
    # The features' lines come after the runway markings, in file order; feature 3's
    # first three pieces are one line (type 1), its last one the hold line.
    index = lines[feature]
    assert doc["polylines"][index].get("closed", False) == closed
    curve = true_bezier(small, feature, closed, pieces)
    assert rendered_distance(doc, index, curve).max() < xplane.TOLERANCE * 1.05


def test_g1_through_bezier_nodes_and_corners_at_plain_nodes(small):
    doc, _ = xplane.to_map(small)
    lines = [p for p in doc["polylines"] if p.get("normals")]
    loop = lines[2]
    assert loop["closed"] and all(not isinstance(n[0], list) for n in loop["normals"])   # smooth all round
    middle = lines[3]
    pairs = [i for i, n in enumerate(middle["normals"]) if isinstance(n[0], list)]
    assert len(pairs) == 1            # only the plain node between the curve and the last piece is a corner


def piece_deviation(ctrl, ts, start_turn):
    """Largest distance, densely sampled both ways, between a cubic and the
    interpolating curves of its pieces ts (the first piece's start normal
    turned by start_turn)."""
    worst = 0.0
    for k, (a, b) in enumerate(zip(ts[:-1], ts[1:])):
        p1, p2 = bezier.evaluate(ctrl, a), bezier.evaluate(ctrl, b)
        v1 = bezier.turned(geometry.perp(bezier.tangent(ctrl, a)), start_turn if k == 0 else 0.0)
        v2 = geometry.perp(bezier.tangent(ctrl, b))
        on_bezier = bezier.evaluate(ctrl, np.linspace(a, b, 201))
        rep = lambda v: np.repeat(v[None], len(on_bezier), axis=0)
        there, _ = geometry.true_distance(on_bezier, rep(p1), rep(p2), rep(v1), rep(v2), samples=129, refine=40)
        curve = geometry.curve_points(p1, p2, v1, v2, np.linspace(0.0, 1.0, 201))
        dense = bezier.evaluate(ctrl, np.linspace(a, b, 2001))
        back = geometry.to_segment(curve[:, None], dense[None, :-1], dense[None, 1:]).min(axis=1)
        worst = max(worst, there.max(), back.max())
    return worst


def test_a_normal_at_a_corner_is_fitted_within_the_tolerance():
    """A cubic leaving its node with the handle on it (curvature unbounded
    there: no circle follows it) needs fewer pieces where that normal joins
    nothing smoothly and may be fitted; both stay within the tolerance,
    sampled densely, and the fitted normal turns no more than FREE_TURN."""
    ctrl = np.array([[[0.0, 0.0], [0.0, 0.0], [30.0, 0.0], [40.0, 25.0]],
                     [[0.0, 0.0], [0.0, 0.0], [60.0, 10.0], [80.0, 60.0]]])
    own, zero = bezier.split(ctrl, xplane.TOLERANCE)
    fitted, turn = bezier.split(ctrl, xplane.TOLERANCE, free=[True, True])
    assert not zero.any() and 0 < np.abs(turn).max() <= bezier.FREE_TURN
    assert sum(len(t) for t in fitted) < sum(len(t) for t in own)
    for c, ts, t in [*zip(ctrl, own, zero), *zip(ctrl, fitted, turn)]:
        assert piece_deviation(c, ts, t) < xplane.TOLERANCE * 1.05


def test_only_corners_and_free_ends_take_fitted_normals(small):
    """In the importer's lines, a normal differs from the curve's own only
    at a corner or a free end: a bezier node stays smooth (one normal, the
    curve's), and a corner keeps two, the straight piece's its chord's."""
    doc, _ = xplane.to_map(small)
    middle = [p for p in doc["polylines"] if p.get("normals")][3]   # 111 (handle on it), 112, 111, 111, 115
    project = LocalProjection(*small.datum)
    nodes = small.features[3]["chains"][0].nodes
    p = [project(n.lat, n.lon) for n in nodes[:3]]
    handle = project(*nodes[1].ctrl)
    cubics = np.array([[p[0], p[0], 2 * p[1] - handle, p[1]], [p[1], handle, p[2], p[2]]])
    angle = lambda a, b: np.degrees(np.arccos(np.clip(np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)))
    points, normals = [np.array(q) for q in middle["points"]], middle["normals"]
    own_start = geometry.perp(bezier.tangent(cubics[0], 0.0))
    assert 0.01 < angle(normals[0], own_start) <= np.degrees(bezier.FREE_TURN)       # the free end: fitted
    corner = next(k for k, q in enumerate(points) if np.linalg.norm(q - p[2]) < 1e-3)
    assert isinstance(normals[corner][0], list)                                     # the corner keeps two
    chord = project(nodes[3].lat, nodes[3].lon) - p[2]
    assert angle(normals[corner][1], geometry.perp(chord)) < 1e-3                  # leaving: straight
    arriving = geometry.perp(bezier.tangent(cubics[1], 1.0))
    assert 0.01 < angle(normals[corner][0], arriving) <= np.degrees(bezier.FREE_TURN)               # fitted
    node = next(k for k, q in enumerate(points) if np.linalg.norm(q - p[1]) < 1e-3)   # the bezier node: smooth
    assert not isinstance(normals[node][0], list)
    assert angle(normals[node], geometry.perp(bezier.tangent(cubics[1], 0.0))) < 1e-3
    for k in range(1, corner):        # every vertex between the ends: the curve's own normal
        assert not isinstance(normals[k][0], list)


def test_interpolation_needs_fewer_segments_than_chords(small):
    _, rep = xplane.to_map(small)
    assert rep.bezier_pieces == 6 and rep.segments < rep.chords / 4


def test_line_types_map_to_styles(small):
    doc, _ = xplane.to_map(small)
    lines = [p for p in doc["polylines"] if p.get("normals")]
    assert lines[1].get("dash") == [0.9, 0.9]                         # type 2, broken yellow
    assert lines[2]["border"] == xplane.BORDER                        # type 51, bordered
    hold = lines[4:6]                                                 # type 4: two double lines, one dashed
    assert [h.get("double") for h in hold] == [0.15, 0.15] and [bool(h.get("dash")) for h in hold] == [False, True]
    plain_loop = lines[6]                                             # type 3 closed with 113: a double ring
    assert plain_loop["closed"] and plain_loop["double"] == 0.15
    assert sum(isinstance(n[0], list) for n in plain_loop["normals"]) == 3    # three plain corners


def test_runways_are_marked_by_their_marking_codes(small):
    doc, _ = xplane.to_map(small)
    white = [p for p in doc["polylines"] if p["color"] == "#f4f4f0"]
    assert len(white) > 20
    assert doc["camera"]["eye"][2] > 15


def test_projection_against_geodesics():
    """Local metres within 1 cm of WGS84 geodesic distances over 10 km."""
    lat0, lon0 = 49.0097, 2.5479
    project = LocalProjection(lat0, lon0)
    geod = Geod(ellps="WGS84")
    rng = np.random.default_rng(3)
    az = rng.uniform(0, 360, 400)
    dist = rng.uniform(0, 7000, 400)
    lon, lat, _ = geod.fwd(np.full(400, lon0), np.full(400, lat0), az, dist)
    xy = project(lat, lon)
    a, b = np.arange(0, 400, 2), np.arange(1, 400, 2)
    _, _, true = geod.inv(lon[a], lat[a], lon[b], lat[b])
    assert np.abs(np.linalg.norm(xy[a] - xy[b], axis=1) - true).max() < 0.01
    assert true.max() > 8000


@pytest.mark.parametrize("text, words", [
    ("1 0 0 0 XBAD Bad\n100 45 1\n", "line 2: row 100"),
    ("1 0 0 0 XBAD Bad\n111 50.0 8.0\n", "outside a pavement"),
    ("1 0 0 0 XBAD Bad\n120 x\n112 50.0 8.0 nope 8.0\n", "line 3: row 112"),
])
def test_malformed_rows_name_their_line(tmp_path, text, words):
    path = tmp_path / "bad.apt.dat"
    path.write_text(text, encoding="latin-1")
    with pytest.raises(MapError) as err:
        xplane.parse(xplane.read_lines(path), path)
    assert words in str(err.value) and str(path) in str(err.value)


def test_airport_selection_and_faults(tmp_path):
    with pytest.raises(MapError, match="no airport 'ZZZZ'"):
        xplane.parse(xplane.read_lines(FIXTURE), FIXTURE, "ZZZZ")
    bare = tmp_path / "bare.apt.dat"
    bare.write_text("1 0 0 0 XNOL No lines\n1302 city Nowhere\n99\n")
    with pytest.raises(MapError, match=r"airport XNOL \(No lines\) has nothing to draw"):
        dispatch.xplane_doc(bare, "XNOL")
    # A runway of transparent surface (15) with no markings: nothing drawn either.
    bare.write_text("1 0 0 0 XNOL No lines\n100 30 15 0 0 0 0 0 09 50 8 0 0 0 0 0 0 27 50 8.01 0 0 0 0 0 0\n99\n")
    with pytest.raises(MapError, match=r"airport XNOL \(No lines\) has nothing to draw: no runways"):
        dispatch.xplane_doc(bare, "XNOL")


RUNWAY = "100 30 1 0 0 0 0 0 09 50 8 0 0 1 0 0 0 27 50 8.01 0 0 1 0 0 0"


@pytest.mark.parametrize("rows, words", [
    ([RUNWAY], "line 2: the file ends inside airport XBAD without the closing 99 row"),
    ([RUNWAY.replace(" 50 8 ", " 91 8 "), "99"], "line 2: row 100: latitude 91 is outside -90 to 90"),
    ([RUNWAY.replace(" 50 8.01 ", " 50 -181 "), "99"], "line 2: row 100: longitude -181 is outside -180 to 180"),
    ([RUNWAY.replace("100 30 ", "100 nan "), "99"], "line 2: row 100: width nan is not a finite number"),
    ([RUNWAY.replace("100 30 ", "100 1e300 "), "99"], "width 1e300 is outside above 0 to 10000 metres"),
    (["120 line", "111 50.0 1e999 1", "115 50.0 8.0 1", "99"], "line 3: row 111: longitude 1e999 is not a finite"),
    (["120 line", "112 50.0 8.0 -95 8 1", "115 50.0 8.0 1", "99"], "line 3: row 112: latitude -95 is outside"),
    (["1302 datum_lat 123", "99"], "line 2: row 1302: latitude 123 is outside"),
    # A mistyped latitude: a line 5,500 km long, and a map of half a continent.
    ([RUNWAY, "120 line", "111 50.0 8.0 1", "111 0 8.0 1", "115 50.0 8.005 1", "99"],
     "line 5: row 111: the position 0, 8 lies 5,541 km from the rest of airport XBAD"),
    ([RUNWAY, "120 line", "112 50.0 8.0 50.0 9.0 1", "115 50.0 8.005 1", "99"],
     "line 4: row 112: the position 50, 9 lies 71 km from the rest"),
])
def test_apt_dat_faults_name_the_line(tmp_path, rows, words):
    path = tmp_path / "bad.apt.dat"
    path.write_text("\n".join(["1 0 0 0 XBAD Faults", *rows]) + "\n")
    with pytest.raises(MapError) as err:
        xplane.parse(xplane.read_lines(path), path)
    assert words in str(err.value) and str(path) in str(err.value)


def test_an_airport_on_the_antimeridian_stays_whole(tmp_path):
    """Longitudes 179.995 and -179.995 lie 1.1 km apart, not half the Earth."""
    path = tmp_path / "fiji.apt.dat"
    path.write_text("1 0 0 0 XFJI Antimeridian\n100 30 1 0 0 0 0 0 09 -16.8 179.995 0 0 1 0 0 0 27 -16.8 -179.995 0 0 "
                    "1 0 0 0\n120 line\n111 -16.801 179.999 1\n115 -16.801 -179.999 1\n99\n")
    airport = xplane.parse(xplane.read_lines(path), path)
    assert len(airport.positions) == 4


def test_an_airport_across_the_antimeridian_is_projected_about_itself(tmp_path):
    """A 2,226 m runway from 179.99 to -179.99 on the equator: its map
    length is its geodesic length (it was 5x that, projected from a centre
    a quarter of the world away)."""
    path = tmp_path / "dateline.apt.dat"
    path.write_text("1 0 0 0 XDAT Dateline\n100 45 1 0 0 0 0 0 09 0 179.99 0 0 3 0 0 0 27 0 -179.99 0 0 3 0 0 0\n99\n")
    doc, _ = dispatch.xplane_doc(path)
    ring = np.array(doc["areas"][0]["rings"][0])
    length = np.linalg.norm(ring[1] - ring[0])
    geodesic = Geod(ellps="WGS84").inv(179.99, 0, -179.99, 0)[2]
    assert length == pytest.approx(geodesic, abs=0.01) and 2225 < geodesic < 2227
    assert np.abs(ring).max() < 1200


def _airport(tmp_path, *rows, name="XONE"):
    path = tmp_path / f"{name}.apt.dat"
    path.write_text(f"I\n1000 Version\n1 0 0 0 {name} Test\n" + "\n".join(rows) + "\n99\n")
    return dispatch.xplane_doc(path)


def test_a_runway_only_airport_draws_its_runway(tmp_path):
    doc, report = _airport(tmp_path, "100 30 1 0 0 0 0 0 09 50 8 0 0 3 0 0 0 27 50 8.03 0 0 3 0 0 0")
    assert report.runways == 1 and report.features == 0
    assert [a["surface"] for a in doc["areas"]] == ["asphalt"]
    assert len(doc["polylines"]) > 20          # threshold stripes, designators, centre line, touchdown zone...
    assert doc["camera"]["eye"][2] > 0 and build.load(_write(tmp_path, doc)).table is not None


def _write(tmp_path, doc):
    path = tmp_path / "map.json"
    path.write_text(json.dumps(doc))
    return path


def test_a_helipad_gets_its_annex_14_volume_ii_markings(tmp_path):
    """Row 102: a 20 x 16 m concrete TLOF turned 30 degrees: its perimeter
    line inside its edge, the yellow circle of inner diameter 0.5 D (D = 16),
    and the H (3 m, 1.8 m, 0.4 m) upright along the pad."""
    doc, report = _airport(tmp_path, "102 H1 50.0 8.0 30.0 20.0 16.0 2 0 0 0.25 0", name="XHEL")
    assert report.helipads == 1 and [a["surface"] for a in doc["areas"]] == ["concrete"]
    lines = doc["polylines"]
    perimeter = np.array(lines[0]["points"])
    centre = perimeter.mean(axis=0)
    h = np.radians(30.0)
    along, across = np.array([np.sin(h), np.cos(h)]), np.array([np.cos(h), -np.sin(h)])
    local = np.stack([(perimeter - centre) @ along, (perimeter - centre) @ across], axis=1)
    assert np.allclose(np.abs(local), [10 - 0.15, 8 - 0.15], atol=1e-3) and lines[0]["closed"]
    circle = next(p for p in lines if p["color"] == markings.YELLOW)
    radii = np.linalg.norm(np.array(circle["points"]) - centre, axis=1)
    assert np.allclose(radii, 0.5 * 16 / 2 + 0.25, atol=1e-3) and circle["width"] == 0.5
    bars = [np.array(p["points"]) - centre for p in lines[2:]]
    assert len(bars) == 3 and all(p["width"] == pytest.approx(0.4) for p in lines[2:])
    legs = [b for b in bars if abs((b[1] - b[0]) @ along) > 1]
    assert [round(float(np.linalg.norm(b[1] - b[0])), 3) for b in legs] == [3.0, 3.0]
    assert sorted(round(float(b.mean(axis=0) @ across), 3) for b in legs) == [-0.7, 0.7]


def test_a_water_runway_is_its_extent_with_its_buoys(tmp_path):
    """Row 101: a 60 m wide lane of about 1,430 m, buoys along its sides
    and ends about 100 m apart; without buoys, its extent alone."""
    row = "101 60.0 {} 06 61.6166 -149.3233 24 61.6173 -149.2961"
    doc, report = _airport(tmp_path, row.format(1), name="XSEA")
    assert report.water_runways == 1 and doc["areas"][0]["color"] == xplane.SURFACE_TYPES[xplane.WATER][1]
    ring = np.array(doc["areas"][0]["rings"][0])
    sides = np.linalg.norm(np.roll(ring, -1, axis=0) - ring, axis=1)
    buoys = [p for p in doc["polylines"] if p["color"] == xplane.BUOY_COLOUR]
    assert len(buoys) == int(sum(np.ceil(sides / xplane.BUOY_SPACING)))
    for b in buoys:                             # each on the lane's edge
        p = np.array(b["points"][0])
        distance = min(abs(geometry.cross(ring[(k + 1) % 4] - ring[k], p - ring[k])) / sides[k] for k in range(4))
        assert distance < 1e-2
    doc, _ = _airport(tmp_path, row.format(0), name="XSEA")
    assert doc["polylines"] == [] and len(doc["areas"]) == 1


# Airports of the world with nothing but runways, helipads, a water runway,
# and painted lines (where bluesky-navdata is installed).
WORLD_SAMPLE = {"EKKA": "runways", "EBSW": "helipads", "6MA8": "water_runways", "EDDM": "features"}


@pytest.mark.parametrize("icao, what", WORLD_SAMPLE.items())
def test_airports_of_every_kind_open_and_draw(ctx, icao, what):
    pytest.importorskip("bluesky", reason="the world's airports need the optional bluesky-navdata package")
    doc, report = dispatch.xplane_doc(icao=icao)
    assert getattr(report, what) > 0 and (doc["polylines"] or doc["areas"])
    sc = build.load(None, icao)
    frame = gpu.Tracer(ctx, sc.table, sc.grid).render(sc.default_camera(), (64, 36), far_field=False).srgb8()
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10        # more than the sky and the ground


def test_a_byte_order_mark_is_no_fault(tmp_path):
    path = tmp_path / "bom.apt.dat"
    path.write_bytes(b"\xef\xbb\xbf" + FIXTURE.read_bytes())
    assert xplane.parse(xplane.read_lines(path), path).icao == xplane.parse(xplane.read_lines(FIXTURE), FIXTURE).icao


def run(*args, env=None):
    return subprocess.run([sys.executable, "-m", "aerotrace", *map(str, args)], capture_output=True, text=True,
                          timeout=300, env=env)


def test_cli_import_and_direct_render(tmp_path):
    out = tmp_path / "small.json"
    res = run("import-xplane", FIXTURE, "--out", out)
    assert res.returncode == 0, res.stderr
    assert "interpolated segments" in res.stdout and "straight chords would need" in res.stdout
    assert build.load(out).table is not None
    assert run("render", FIXTURE, "--out", tmp_path / "s.png", "--size", "64x36").returncode == 0


def test_any_airport_by_icao_code(tmp_path):
    """--airport and --icao through a package laid out like bluesky-navdata."""
    pkg = tmp_path / "site" / "bluesky" / "resources" / "navdata"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    text = "I\n1000 Version\n\n1 10 0 0 XAAA First\n99\n" + FIXTURE.read_text(encoding="latin-1")
    with zipfile.ZipFile(pkg / "apt.zip", "w") as z:
        z.writestr("apt.dat", text.encode("latin-1"))
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site")}
    res = run("render", "--airport", "xtst", "--out", tmp_path / "a.png", "--size", "64x36", env=env)
    assert res.returncode == 0, res.stderr
    res = run("import-xplane", "--airport", "XTST", "--out", tmp_path / "a.json", env=env)
    assert res.returncode == 0 and json.loads((tmp_path / "a.json").read_text())["name"].startswith("XTST")
    res = run("import-xplane", "--icao", "XTST", "--out", tmp_path / "a.json", "--force", env=env)
    assert res.returncode == 0 and json.loads((tmp_path / "a.json").read_text())["name"].startswith("XTST")
    res = run("render", "--airport", "QQQQ", "--out", tmp_path / "b.png", env=env)
    assert res.returncode == 2 and "no airport QQQQ" in res.stderr


def test_missing_world_package_is_named(monkeypatch):
    from aerotrace.errors import UserError
    from aerotrace.sources import world
    monkeypatch.setattr(world, "MODULE", "aerotrace_no_such_package.navdata")
    with pytest.raises(UserError, match=r"bluesky-navdata: pip install bluesky-navdata"):
        world.apt_lines("KSEA")


def test_pavements_and_runways_become_filled_areas():
    doc, rep = dispatch.xplane_doc(FIXTURE)
    runways = [a for a in doc["areas"] if a["order"] == 1]
    pavement = [a for a in doc["areas"] if a["order"] == 0]
    assert len(runways) == 2 and all(a["surface"] == "asphalt" for a in runways)
    assert len(pavement) == 1 and len(pavement[0]["rings"]) == 2 and pavement[0]["surface"] == "asphalt"
    assert doc["ground"] == "grass" and rep.pavement_segments >= 7
    sc = build.from_map(mapfile.from_dict(doc, "small"))
    outer, hole = (np.array(r["points"] if isinstance(r, dict) else r) for r in pavement[0]["rings"])
    centre = hole.mean(axis=0)
    near_corner = outer[0] + 10.0 * np.sign(outer.mean(axis=0) - outer[0])
    colour, *_ = reference.shade(sc.table, sc.grid, np.zeros(2), np.array([centre, near_corner]), np.zeros((2, 2)),
                                 np.zeros((2, 2)), "paper")
    green = colour[:, 1] / colour[:, 2]
    assert green[0] > 3 and abs(green[1] - 1) < 0.2      # grass in the hole, asphalt around it
    # The 45 m runway's rectangle: 45 m across.
    ring = np.array(runways[0]["rings"][0])
    assert abs(np.linalg.norm(ring[1] - ring[2]) - 45.0) < 1e-3


@pytest.mark.parametrize("icao", REAL)
def test_real_airports_import_whole(icao):
    path = SHARED_DATA / "xplane" / f"{icao}.apt.dat"
    if not path.exists():
        pytest.skip(f"{path} is absent (real aerodrome data lives beside the checkout)")
    doc, rep = dispatch.xplane_doc(path)
    assert rep.features == REAL[icao] and not rep.unknown_types
    assert rep.segments < rep.chords / 4
    sc = build.from_map(mapfile.from_dict(doc, icao))      # no validation fault anywhere
    least, most = TRACED[icao]
    assert least < len(sc.table) <= most
    assert len(doc["areas"]) >= 50 and int((sc.table.kind != contract.LINE).sum()) == len(doc["areas"])
