"""The codes every layer shares: what a segment table's flags, caps and
kinds hold, as the numpy code, the packing and the shaders read them."""

START_IS_END = 1   # flags: p1 is the free end of an open polyline
END_IS_END = 2     #        p2 is the free end of an open polyline
CAPS = {"round": 0, "butt": 1, "square": 2}
LINE, FILL_EVENODD, FILL_NONZERO = 0, 1, 2           # kind of a polyline
KINDS = {"evenodd": FILL_EVENODD, "nonzero": FILL_NONZERO}
# The procedural variation of an area (and of the ground), by name: the
# map file's names, the segment table's codes, method/surfaces.py's octaves.
SURFACE_CODES = {"plain": 0, "asphalt": 1, "concrete": 2, "grass": 3}
