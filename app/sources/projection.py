"""WGS84 latitude/longitude to local metres about the aerodrome reference point.

An azimuthal equidistant projection on the WGS84 ellipsoid (PROJ, through
pyproj), centred on the reference point: distances from it are exact and the
scale error elsewhere grows as (rho / R)^2 / 6, about 4e-7 at 10 km, so lines
up to 10 km long are off by under 5 mm (tests/test_xplane.py holds it against
geodesic distances).
"""

import numpy as np
from pyproj import Transformer


class LocalProjection:
    def __init__(self, lat0, lon0):
        self.lat0, self.lon0 = float(lat0), float(lon0)
        self._t = Transformer.from_crs(
            "EPSG:4326", f"+proj=aeqd +lat_0={self.lat0} +lon_0={self.lon0} +ellps=WGS84 +units=m +no_defs",
            always_xy=True)

    def __call__(self, lat, lon):
        """Arrays of latitude and longitude (degrees) -> (..., 2) x east, y north in metres."""
        x, y = self._t.transform(np.asarray(lon, float), np.asarray(lat, float))
        return np.stack([x, y], axis=-1)
