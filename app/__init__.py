"""aerotrace: aerodrome markings rendered as vector textures by reverse tracing.

Data flows one way, and the package is a stack of layers (docs/architecture.md):
map file -> polylines with normals -> segment table -> domain grid -> GPU textures
-> fragment shader -> image.  ``aerotrace.reference`` runs the same steps in numpy.

The API (``aerotrace.api``)::

    import aerotrace
    scene = aerotrace.load()                  # the bundled aerodrome
    image = aerotrace.render(scene, aerotrace.Camera(eye=(-2300, 1500, 40), look_at=(-1500, 1500, 0)))
"""

import importlib

__version__ = "0.1.0"
# The API's names, each imported when first used: the command imports this
# package before anything else, and must set its signal handlers before
# numpy and OpenGL load (aerotrace.launch).
_API = {"Camera": "aerotrace.camera", "Error": "aerotrace.api", "Renderer": "aerotrace.api",
        "load": "aerotrace.api", "render": "aerotrace.api"}
__all__ = sorted(_API)


def __getattr__(name):
    if name not in _API:
        raise AttributeError(f"module 'aerotrace' has no attribute {name!r}")
    return getattr(importlib.import_module(_API[name]), name)


def __dir__():
    return [*globals(), *_API]
