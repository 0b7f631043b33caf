"""WGS84 latitude/longitude to local metres about the aerodrome reference point.

An azimuthal equidistant projection on the WGS84 ellipsoid (PROJ, through
pyproj), centred on the reference point: distances from it are exact and the
scale error elsewhere grows as (rho / R)^2 / 6, about 4e-7 at 10 km, so lines
up to 10 km long are off by under 5 mm (tests/test_xplane.py holds it against
geodesic distances).
"""

import numpy as np


class LocalProjection:
    def __init__(self, lat0, lon0):
        from pyproj import Transformer      # 0.1 s to import: only an import needs it, not a map from the cache
        self.lat0, self.lon0 = float(lat0), float(lon0)
        self._t = Transformer.from_crs(
            "EPSG:4326", f"+proj=aeqd +lat_0={self.lat0} +lon_0={self.lon0} +ellps=WGS84 +units=m +no_defs",
            always_xy=True)

    def __call__(self, lat, lon):
        """Arrays of latitude and longitude (degrees) -> (..., 2) x east, y north in metres."""
        x, y = self._t.transform(np.asarray(lon, float), np.asarray(lat, float))
        return np.stack([x, y], axis=-1)


MAX_SPAN = 50_000.0       # metres from the median of an airport's positions that any of them may lie


def wrapped(lon):
    """A longitude in [-180, 180)."""
    return (lon + 180.0) % 360.0 - 180.0


def unwrapped(lons, about):
    """Longitudes as one continuous run about `about`, so that an airport
    across the antimeridian (179.99 and -179.99) is a few metres wide, not
    a world."""
    return about + wrapped(np.asarray(lons, float) - about)


def centre(lats, lons):
    """The middle of the positions' box (the projection's centre), its
    longitudes taken about the first."""
    lats, lons = np.asarray(lats, float), unwrapped(lons, float(np.asarray(lons, float).flat[0]))
    return (lats.min() + lats.max()) / 2, wrapped((lons.min() + lons.max()) / 2)


def farthest(lats, lons):
    """(index, metres) of the position farthest from the positions' median,
    longitudes taken about the first: a mistyped coordinate lies thousands
    of kilometres from the rest of its airport."""
    lats, lons = np.asarray(lats, float), np.asarray(lons, float)
    median = LocalProjection(np.median(lats), wrapped(np.median(unwrapped(lons, lons.flat[0]))))
    distance = np.linalg.norm(median(lats, lons), axis=-1)
    k = int(np.argmax(distance))
    return k, float(distance[k])
