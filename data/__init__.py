"""Files shipped with the package: the default map, the paper's figures'
maps and the bundled aerodrome's flight path."""

from importlib import resources
from pathlib import Path


def path(name):
    """The path of a file of this folder."""
    return Path(str(resources.files(__name__).joinpath(name)))
