"""A scene: the pipeline's CPU steps run once, map file -> segment table -> domain grid."""

import time
from dataclasses import dataclass

from aerotrace.scene import camera, domains, segments
from aerotrace.map import mapfile, polylines, simplify
from aerotrace.sources import dispatch


@dataclass(frozen=True)
class Scene:
    map: mapfile.Map
    table: segments.SegmentTable
    grid: domains.DomainGrid
    grid_seconds: float     # time to build the domain grid

    def default_camera(self, aspect=16 / 9):
        """The map's own view, or one that frames the whole map from the south."""
        if self.map.camera:
            return camera.Camera(**self.map.camera)
        lo, hi = self.table.bounds()
        return camera.framing(lo, hi, aspect=aspect)


def from_map(map_, corner_angle=polylines.DEFAULT_CORNER_ANGLE, cell_size=None,
             aa_margin=domains.DEFAULT_AA_MARGIN, bounds=None, tolerance=simplify.DEFAULT_TOLERANCE):
    table = segments.build(map_, corner_angle, tolerance)
    start = time.perf_counter()
    grid = domains.build(table, cell_size=cell_size, aa_margin=aa_margin, bounds=bounds)
    return Scene(map=map_, table=table, grid=grid, grid_seconds=time.perf_counter() - start)


def load(path=None, icao=None, **options):
    """Load any map source (aerotrace.sources.dispatch): a map file, an apt.dat file, an
    airport by ICAO code, OpenStreetMap data; the bundled map when none is given."""
    return from_map(dispatch.load(path, icao), **options)
