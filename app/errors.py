"""Errors the user can act on: they carry where the fault is, never a traceback."""


class UserError(Exception):
    """A fault in what the user gave; the CLI prints it and exits with status 2."""

    exit_status = 2


class MapError(UserError):
    """A fault in a map file, located by file, polyline and vertex where known."""

    def __init__(self, source, message, polyline=None, vertex=None):
        self.source = str(source)
        self.polyline = polyline
        self.vertex = vertex
        self.detail = message
        where = [self.source]
        if polyline is not None:
            where.append(f"polyline {polyline}")
        if vertex is not None:
            where.append(f"vertex {vertex}")
        super().__init__(": ".join([", ".join(where), message]))
