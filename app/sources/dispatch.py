"""Every map source behind one call: aerotrace map files, X-Plane apt.dat
(a file, or any airport by ICAO code), OpenStreetMap Overpass JSON and GeoJSON."""

import dataclasses
import json
from pathlib import Path

from aerotrace import cache
from aerotrace.map import mapfile, polylines
from aerotrace.errors import MapError, UserError
from aerotrace.sources import osm, world, xplane


def identity(path=None, icao=None):
    """What names a map source's content for the cache: a file's identity
    (the bundled map's where neither is given), or the world's data and the
    airport's code; None where it has none (a pipe)."""
    if path is None and icao is None:
        return cache.file_identity(mapfile.default_map_path())
    found = cache.file_identity(world.archive_path() if path is None else path)
    return None if found is None else {**found, "icao": icao.upper() if icao else None}


def xplane_doc(path=None, icao=None, tolerance=xplane.TOLERANCE):
    """(map document, report) of an airport from an apt.dat file or by ICAO
    code, from the cache where this source was imported so before."""
    return _xplane(path, icao, tolerance)[:2]


def _xplane(path, icao, tolerance):
    """xplane_doc, and the document's Map where it was imported just now
    (checked on the way, so not read again), else None."""
    if path is None and not icao:
        raise UserError("give an apt.dat file or an ICAO code")
    try:
        source = identity(path, icao)
    except OSError:               # the file cannot be looked at: the import says why
        source = None
    entry = cache.name("import", source=source, tolerance=tolerance) if source else None
    kept = cache.read(entry) if entry else None
    if kept is not None:
        doc, fields = json.loads(kept)
        return doc, xplane.Report(**{**fields, "cached": True}), None
    doc, report, map_ = _import_xplane(path, icao, tolerance)
    if entry:
        cache.write(entry, json.dumps([doc, dataclasses.asdict(report)], separators=(",", ":")).encode())
    return doc, report, map_


def _import_xplane(path, icao, tolerance):
    if path is None:
        lines, source = world.apt_lines(icao)
    else:
        lines, source = xplane.read_lines(path), str(path)
    airport = xplane.parse(lines, source, icao)
    doc, report = xplane.to_map(airport, tolerance)
    checked = loadable(doc, source)
    report.dropped, report.repaired = checked.dropped, checked.repaired
    if not checked.doc["polylines"] and not checked.doc["areas"]:
        raise MapError(source, f"airport {airport.icao} ({airport.name}) has nothing to draw: no runways, helipads, "
                               f"pavements or painted lines")
    return checked.doc, report, checked.map


def osm_doc(doc, source):
    """(map document, report) of OpenStreetMap data."""
    return _osm(doc, source)[:2]


def _osm(doc, source):
    """osm_doc, and the document's Map (checked on the way), or None where nothing is left to draw."""
    doc, report = osm.to_map(doc, source)
    checked = loadable(doc, source)
    report.dropped = checked.dropped
    return checked.doc, report, checked.map


@dataclasses.dataclass
class Loadable:
    doc: dict          # the document the loader takes
    map: mapfile.Map   # and what it makes of it (None where nothing is left to draw)
    dropped: int       # items left out: the loader refuses them
    repaired: int      # items whose own normals failed their checks, derived instead


def loadable(doc, source):
    """An imported map document as the loader takes it, so that what an
    importer writes renders: checked whole where it passes (the checks are
    item by item), else item by item, where an item (a line, an area's ring)
    whose own normals fail their checks (a cusp in the data) gets derived
    ones, and one the loader refuses even so (too few points, a repeated
    vertex) is dropped; the counts of both go into the importer's summary."""
    try:
        return Loadable(doc, _checked(doc, source), 0, 0)
    except MapError:
        pass
    empty = {**doc, "polylines": [], "areas": []}

    def passes(key, item):
        try:
            _checked({**empty, key: [item]}, source)
            return True
        except MapError:
            return False

    def without_normals(item):
        return {k: v for k, v in item.items() if k != "normals"} if isinstance(item, dict) else item

    kept, repaired = {"polylines": [], "areas": []}, 0
    for item in doc.get("polylines", []):
        ok = passes("polylines", item)
        if not ok and isinstance(item, dict) and "normals" in item and passes("polylines", without_normals(item)):
            item, ok, repaired = without_normals(item), True, repaired + 1
        if ok:
            kept["polylines"].append(item)
    for item in doc.get("areas", []):
        ok = passes("areas", item)
        if not ok and isinstance(item, dict) and isinstance(item.get("rings"), list):
            rings = []
            for ring in item["rings"]:
                if isinstance(ring, dict) and "normals" in ring and not passes("areas", {**item, "rings": [ring]}) \
                        and passes("areas", {**item, "rings": [ring.get("points")]}):
                    ring, repaired = ring.get("points"), repaired + 1
                rings.append(ring)
            item = {**item, "rings": rings}
            ok = passes("areas", item)
        if ok:
            kept["areas"].append(item)
    dropped = len(doc.get("polylines", [])) + len(doc.get("areas", [])) - len(kept["polylines"]) - len(kept["areas"])
    doc = {**doc, **kept}
    return Loadable(doc, _checked(doc, source) if kept["polylines"] or kept["areas"] else None, dropped, repaired)


def _checked(doc, source):
    """The document's Map, every line and ring given its normals on the way (MapError where one fails)."""
    whole = mapfile.from_dict(doc, source)
    polylines.prepare(whole)
    polylines.prepare_areas(whole)
    return whole


def load(path=None, icao=None):
    """A Map from any source: the bundled map when neither is given."""
    if path is None and icao is None:
        return mapfile.load(mapfile.default_map_path())
    if path is None or Path(path).suffix.lower() == ".dat":
        doc, _, fresh = _xplane(path, icao, xplane.TOLERANCE)
        return fresh or mapfile.from_dict(doc, str(path or f"{world.PACKAGE}:{icao}"))
    if icao is not None:
        raise UserError(f"{path}: --airport picks an airport of an apt.dat file or of the world's data, "
                        f"not of this map")
    doc = mapfile.read_json(path)
    if isinstance(doc, dict) and "format" not in doc and osm.recognises(doc):
        doc, _, checked = _osm(doc, str(path))
        if checked is not None:
            return checked
    return mapfile.from_dict(doc, str(path))
