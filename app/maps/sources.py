"""Every map source behind one call: aerotrace map files, X-Plane apt.dat
(a file, or any airport by ICAO code), OpenStreetMap Overpass JSON and GeoJSON."""

from pathlib import Path

from aerotrace import mapfile
from aerotrace.errors import MapError, UserError
from aerotrace.maps import osm, world, xplane


def xplane_doc(path=None, icao=None, tolerance=xplane.TOLERANCE):
    """(map document, report) of an airport from an apt.dat file or by ICAO code."""
    if path is None:
        if not icao:
            raise UserError("give an apt.dat file or an ICAO code")
        lines, source = world.apt_lines(icao)
    else:
        lines, source = xplane.read_lines(path), str(path)
    airport = xplane.parse(lines, source, icao)
    if not any(n.line for f in airport.features for c in f["chains"] for n in c.nodes):
        raise MapError(source, f"airport {airport.icao} ({airport.name}) has no painted lines")
    return xplane.to_map(airport, tolerance)


def load(path=None, icao=None):
    """A Map from any source: the bundled map when neither is given."""
    if path is None and icao is None:
        return mapfile.load(mapfile.default_map_path())
    if path is None or Path(path).suffix.lower() == ".dat":
        doc, _ = xplane_doc(path, icao)
        return mapfile.from_dict(doc, str(path or f"{world.PACKAGE}:{icao}"))
    doc = mapfile.read_json(path)
    if isinstance(doc, dict) and "format" not in doc and osm.recognises(doc):
        doc, _ = osm.to_map(doc, str(path))
    return mapfile.from_dict(doc, str(path))
