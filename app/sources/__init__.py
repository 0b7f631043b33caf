"""Map sources beside the map file: the aerodrome generator and the importers."""
